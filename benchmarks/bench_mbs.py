"""Cost of a 3-D window: three loaded C80 on the R 300 m curve, with contact and track masses.

Run: ``.venv/bin/python benchmarks/bench_mbs.py [--fast] [--duration S] [--support NAME]``.
Builds with :func:`trainsim3d.mbs.build_consist` three loaded C80 (33 vehicle bodies: per
wagon a car body, 2 bolsters, 4 side frames, 4 wheelsets), 24 wheel-rail contacts (LM on CHN60
1:40, contact table with yaw, Shen-Hedrick-Elkins creep, compiled kernel), the track masses
of the ``zhai_ballasted`` support under each wheel, neighbours joined by the plain
longitudinal spring-dampers, the speed held by the PI controller, in the circular part of the
R 300 m curve at 60 km/h; runs the settle and the run and prints bodies, contacts, step,
integrator, wall seconds per simulated second (settle included: it costs the same per step)
and the share of wall time inside the contact elements' user functions (timed around each
call). ``--fast`` loads Exudyn's build without range checks (``sys.exudynFast``).

Target (issue 10): at most 2 s of wall time per simulated second on one core, aim 1 s. The
machine is shared by several engineers: timings are inflated by their load; the load average
is printed with the result.

Measured 2026-12-15 (shared 2-core machine, load average 3-4, so inflated), per simulated s:

| support        | bodies | wall (s) | CPU (s) | in contact user functions     |
|----------------|--------|----------|---------|-------------------------------|
| zhai_ballasted | 105    | 8.0      | 7.0     | 11 % of wall, 2.7 us per call |
| rigid          | 33     | 5.8      | 4.0     | 14 % of wall, 6.8 us per call |

Not met: 2-4x the limit in CPU time. The contact elements are a small share; Exudyn's residual
evaluations (every Python user-function element of the suspension and the contact, called in
each of about 3 Newton iterations per step) and the numerical Jacobians of those elements are
most of it. Newton's relative tolerance was raised to 1e-4 for consists (6.1 -> 3.3 iterations
per step, 9.4 -> 6.5 CPU s on zhai_ballasted; see trainsim3d.mbs.consist).
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="Exudyn without range checks")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated s after settle")
    parser.add_argument("--settle", type=float, default=0.5, help="settle s")
    parser.add_argument("--support", default="zhai_ballasted", help="track support model")
    parser.add_argument("--wagons", type=int, default=3)
    args = parser.parse_args()
    if args.fast:
        sys.exudynFast = True
    from trainsim3d.mbs import ConsistVehicle, build_consist
    from trainsim3d.params.mbs import load_mbs_wagon
    from trainsim3d.params.track3d import track3d_from_table
    from trainsim3d.params.vehicles import load_vehicle
    from trainsim3d.track import load_route

    route = load_route("curve_r300")
    settings = track3d_from_table({"track_model": args.support, "settle_s": args.settle,
                                   "output_interval_s": 0.01}, where="bench_mbs [track3d]")
    vehicle = ConsistVehicle(name="c80", wagon=load_mbs_wagon("c80"),
                             length_m=load_vehicle("c80").length_m)
    t0 = time.perf_counter()
    consist = build_consist([vehicle] * args.wagons, route, settings=settings, start_s_m=3300.0,
                            speed_mps=60.0 / 3.6)
    built = time.perf_counter() - t0
    contact_time = consist.time_contacts()
    simulated = args.settle + args.duration
    t1 = time.perf_counter()
    c1 = time.process_time()
    histories = consist.run(args.duration, output_interval_s=settings.output_interval_s)
    wall = time.perf_counter() - t1
    cpu = time.process_time() - c1
    calls, in_contact = contact_time()
    stats = consist.model.solver_statistics()
    steps = max(stats["steps"], 1)
    vehicle_bodies = sum(1 for name in consist.model.bodies if "_rail" not in name
                         and "sleeper" not in name and "ballast" not in name)
    rows = [
        ("wagons", f"{args.wagons} loaded C80, R 300 m curve, 60 km/h"),
        ("bodies (vehicle / all)", f"{vehicle_bodies} / {consist.n_bodies}"),
        ("wheel-rail contacts", f"{consist.n_contacts} ({settings.creep_law}, LM/CHN60 1:40)"),
        ("track support", args.support),
        ("step", f"{settings.step_s:g} s, fixed"),
        ("integrator", "generalized-alpha (rho_inf 0.8), EigenSparse, 1 thread"
         + (", exudynFast" if args.fast else "")),
        ("simulated", f"{simulated:g} s ({args.settle:g} s settle + {args.duration:g} s run)"),
        ("build", f"{built:.1f} s (contact table cached after the first build)"),
        ("wall per simulated second", f"{wall / simulated:.2f} s (limit 2, target 1)"),
        ("CPU per simulated second", f"{cpu / simulated:.2f} s (this process; the wall time "
         "above includes waiting for a core on a loaded machine)"),
        ("share in contact user functions", f"{in_contact / wall:.0%} of wall ({calls} calls, "
         f"{1e6 * in_contact / max(calls, 1):.1f} us each)"),
        ("Newton iterations per step", f"{stats['newton_iterations'] / steps:.2f}"),
        ("Jacobian updates per step", f"{stats['jacobians'] / steps:.3f} "
         f"({stats['jacobians']} in {stats['steps']} steps)"),
        ("final speed", f"{histories['v1_speed_kmh'][-1]:.2f} km/h"),
        ("load average (1 min)", f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"),
    ]
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
