"""Cost of the 3-D window with couplers and brake shoes against the same window with joins.

Run: ``.venv/bin/python benchmarks/bench_mbs_train.py [--duration S] [--settle S]
[--element generic|connectors]``.
Three loaded C80 in the circular part of the R 300 m curve at 60 km/h on rigid track, 24
wheel-rail contacts (as ``bench_mbs.py``), in two variants run one after the other:

- ``joins``: neighbours joined by the plain longitudinal spring-dampers, speed held;
- ``couplers + shoes``: the 3-D couplers of :mod:`trainsim3d.mbs.coupler` (two bars with the
  C80's MT-2 draft-gear row, rotary stops, tail and vertical friction) and 24 brake shoes
  (:mod:`trainsim3d.mbs.brake_shoe`) with a full-service command at t = 0, no speed holding.

Prints per variant the bodies, wall and CPU seconds per simulated second (settle included)
and the final coupler force and swing angles. Target (issue 11): the window with couplers and
brake shoes within 2 s of wall time per simulated second, aim 1 s. The machine is shared:
timings are inflated by the load, printed with the result.

Measured 2026-12-21, CPU s per simulated second (main d32857c and this version one after the
other at load 5-6; wall times 1.05-2 times the CPU times):

| variant          | main d32857c | now  |
|------------------|--------------|------|
| joins            | 5.33         | 2.51 |
| couplers + shoes | 8.78         | 5.18 |

Measured 2026-12-22 at load 16 (contact elements, ``--element``): joins 2.67 with the
connectors, 2.21 with the generic element; couplers + shoes 5.51 and 4.63 (Newton 2.76
iterations per step either way).

Not met: the window with couplers and shoes costs about twice the window with joins, itself
at the limit. The suspension and the shoes' elements are compiled (symbolic user functions);
what is left of the difference: the shoes' pre-step update (per wheelset, four output reads
per shoe and the law in Python each step) and the couplers' Python elements and hooks.
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def _run(variant: str, settle_s: float, duration_s: float, element: str) -> dict[str, str]:
    from trainsim3d.longitudinal.model import build_connections
    from trainsim3d.mbs import ConsistVehicle, build_consist
    from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake
    from trainsim3d.params.mbs import load_mbs_wagon
    from trainsim3d.params.track3d import track3d_from_table
    from trainsim3d.params.vehicles import load_vehicle
    from trainsim3d.track import load_route

    route = load_route("curve_r300")
    spec = load_vehicle("c80")
    train = variant != "joins"
    settings = track3d_from_table({"settle_s": settle_s, "output_interval_s": 0.01,
                                   "speed_control": not train}, where="bench [track3d]")
    vehicle = ConsistVehicle(name="c80", wagon=load_mbs_wagon("c80"), length_m=spec.length_m)
    extra = {}
    if train:
        b = spec.brake
        shoe = ShoeBrake(block_force_max_n=b.block_force_max_n, blocks=b.blocks,
                         friction_law=b.block_friction,
                         friction_constant=b.block_friction_constant)
        extra = dict(couplers=list(build_connections([spec] * 3)),
                     brakes=[(shoe, BrakeSignal([(0.0, 1.0)], apply_rate_per_s=1 / b.fill_time_s,
                                                release_rate_per_s=1 / b.release_time_s,
                                                filling_curve=b.filling_curve))] * 3)
    t0 = time.perf_counter()
    consist = build_consist([vehicle] * 3, route, settings=settings, start_s_m=3310.0,
                            speed_mps=60.0 / 3.6, contact_element=element, **extra)
    built = time.perf_counter() - t0
    t1, c1 = time.perf_counter(), time.process_time()
    h = consist.run(duration_s, output_interval_s=0.01)
    wall, cpu = time.perf_counter() - t1, time.process_time() - c1
    simulated = settle_s + duration_s
    stats = consist.model.solver_statistics()
    steps = max(stats["steps"], 1)
    row = {"variant": variant, "contact element": element, "bodies": str(consist.n_bodies),
           "contacts": str(consist.n_contacts),
           "step, integrator": f"{settings.step_s:g} s gen-alpha",
           "build s": f"{built:.1f}",
           "wall s/s": f"{wall / simulated:.2f}", "CPU s/s": f"{cpu / simulated:.2f}",
           "Newton it./step": f"{stats['newton_iterations'] / steps:.2f}",
           "Jacobians/step": f"{stats['jacobians'] / steps:.3f}",
           "v1 speed km/h": f"{h['v1_speed_kmh'][-1]:.2f}"}
    if train:
        row["c1 kN"] = f"{h['c1_force_kN'][-1]:.1f}"
        row["c1 swing deg"] = (f"{h['c1_swing_front_deg'][-1]:.2f} / "
                               f"{h['c1_swing_rear_deg'][-1]:.2f}")
        row["v1_ws1 brake kNm"] = f"{h['v1_ws1_brake_moment_kNm'][-1]:.2f}"
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated s after settle")
    parser.add_argument("--settle", type=float, default=0.5, help="settle s")
    parser.add_argument("--fast", action="store_true", help="Exudyn without range checks")
    parser.add_argument("--element", default="generic",
                        help="contact element: generic | connectors (trainsim3d.mbs.wheel_rail)")
    args = parser.parse_args()
    if args.fast:
        sys.exudynFast = True
    rows = [_run(v, args.settle, args.duration, args.element) for v in ("joins", "couplers + shoes")]
    keys = list(dict.fromkeys(k for r in rows for k in r))
    width = max(len(k) for k in keys)
    for key in keys:
        print(f"{key:<{width}}  " + "  ".join(f"{r.get(key, '-'):>18}" for r in rows))
    print(f"{'load average (1 min)':<{width}}  {os.getloadavg()[0]:.1f} on {os.cpu_count()} "
          "cores (timings inflated by the other engineers' load)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
