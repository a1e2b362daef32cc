"""Cost of a 3-D window: three loaded C80 on the R 300 m curve, with contact and track masses.

Run: ``.venv/bin/python benchmarks/bench_mbs.py [--fast] [--duration S] [--support NAME]
[--element generic|connectors|all]``.
Builds with :func:`trainsim3d.mbs.build_consist` three loaded C80 (33 vehicle bodies: per
wagon a car body, 2 bolsters, 4 side frames, 4 wheelsets), 24 wheel-rail contacts (LM on CHN60
1:40, contact table with yaw, Shen-Hedrick-Elkins creep, compiled kernel), the track masses
of the ``zhai_ballasted`` support under each wheel, neighbours joined by the plain
longitudinal spring-dampers, the speed held by the PI controller, in the circular part of the
R 300 m curve at 60 km/h; runs the settle and the run and prints bodies, contacts, step,
integrator, wall seconds per simulated second (settle included: it costs the same per step)
and the share of CPU time inside the contact elements' user functions (timed around each
call with ``process_time``). ``--element`` chooses how the contacts enter Exudyn
(:data:`trainsim3d.mbs.wheel_rail.ELEMENTS`: one generic element with a compiled Jacobian,
the default, or the per-wheelset / per-wheel connectors). ``--fast`` loads Exudyn's build without range checks (``sys.exudynFast``).

Target (issue 10): at most 2 s of wall time per simulated second on one core, aim 1 s. The
machine is shared by several engineers: timings are inflated by their load; the load average
is printed with the result.

Measured 2026-12-22, contact elements, CPU s per simulated second at load averages 14-17
(runs interleaved; the first run after an edit of the contact module compiles and is left out):

| support        | bodies | connectors  | generic | Newton it./step | Jacobians/step | calls/step |
|----------------|--------|-------------|---------|-----------------|----------------|------------|
| rigid          | 33     | 3.29, 3.22  | 2.59    | 2.76            | 0.031          | 50 -> 3.8  |
| zhai_ballasted | 105    | 8.80, 8.08  | 6.34    | 3.16            | 0.082          | 149 -> 4.2 |

At load 9-11 an hour earlier: rigid generic 2.29-2.96, connectors 2.48-3.20. On a quiet
machine the connectors took 2.11 (below); the generic element's 20 % less would put it near
1.7 (not measured quiet). Where the rest goes: see the module docstring of
trainsim3d.mbs.wheel_rail (Exudyn's other connectors about 40 %, Python pre-step hooks about
24 %, the contact element 6-8 %).

Measured 2026-12-21 on the shared 2-core machine at load averages 5-7 (other engineers' test
suites), ``main`` at d32857c and this version run one after the other, CPU seconds per
simulated second (wall times were about twice the CPU times at that load; on a free core they
would be about equal):

| support        | bodies | main CPU | now CPU | Newton it./step | Jacobians/step | contact calls |
|----------------|--------|----------|---------|-----------------|----------------|---------------|
| rigid          | 33     | 5.06     | 2.11    | 2.76 (3.7)      | 0.031 (0.019)  | 150k (184k)   |
| rigid, --fast  | 33     |          | 2.17    | 2.76            | 0.031          | 150k          |
| zhai_ballasted | 105    | 10.03    | 6.86    | 3.16            | 0.082          | 448k (465k)   |

(main's values in brackets; on an idle machine main took 12.34 CPU s per simulated second on
zhai_ballasted.) What changed, measured one at a time in one process on rigid track: the
wedges, centre plates and side bearings as Exudyn symbolic user functions instead of Python
ones (-28 %: 8-14 us per Python evaluation with Exudyn's argument conversion against 1.5-3 us),
the per-step hooks (rails, settle dampers) from one coordinate read in vectorised/compiled
code (rails 0.8 -> 0.25 s/s, settle dampers 0.8 -> 0.3 s/s), one compiled call per contact
connector (22 -> 14 us per call), Newton's Jacobian-update threshold 0.2 (3.7 -> 2.7
iterations per step; trainsim3d.mbs.consist). Results unchanged: the lead wheel's Q and Y
equal to 7 digits before the Newton change, within 5e-5 after it.

Earlier the same day at load 13-20: rigid 9.46 -> 3.5-4.4, zhai_ballasted 13.97 -> 9.67.
Not met: about 2.1 CPU s per simulated second on rigid track against the limit of 2 (so about
2 s of wall time on a free core, the limit itself; target 1 not met), 6.9 with track masses.
``--fast`` (Exudyn without range checks) made no difference measurable at this load. Where
the rest goes (rigid, Exudyn's timers and hook timers, measured at load 8-11): the 12 contact
connectors' Python user functions and Exudyn's conversion of their arguments (about a third),
the symbolic suspension elements (1.5-3 us per evaluation, about 150 evaluations per step:
their expression trees re-evaluate shared sub-expressions such as the centre plate's vertical
force), the Python pre-step hooks (about a quarter: rails, settle dampers, speed controller,
samplers), the rest Exudyn's own residual and Jacobian work. On zhai_ballasted the 24
per-wheel contact connectors between two bodies cost 25 calls per Jacobian each, and Jacobians
are 2.6 times as frequent. Next levers then: the contact as one generic ODE2 element (done
2026-12-22, table at the top), shorter symbolic trees, fewer Python hooks (not done).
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
    parser.add_argument("--element", default="generic",
                        help="contact element: generic | connectors | all (one run each, then "
                             "a table of the alternatives)")
    args = parser.parse_args()
    if args.fast:
        sys.exudynFast = True
    from trainsim3d.mbs.wheel_rail import ELEMENTS

    elements = ELEMENTS if args.element == "all" else (args.element,)
    table = [_run(args, element) for element in elements]
    if len(table) > 1:
        keys = list(table[0])
        width = max(len(k) for k in keys)
        print("\nalternatives (same model, run one after the other):")
        for key in keys:
            print(f"{key:<{width}}  " + "  ".join(f"{row[key]:>12}" for row in table))
    return 0


def _run(args, element: str) -> dict[str, str]:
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
                            speed_mps=60.0 / 3.6, contact_element=element)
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
        ("contact element", element),
        ("step", f"{settings.step_s:g} s, fixed"),
        ("integrator", "generalized-alpha (rho_inf 0.8), EigenSparse, 1 thread"
         + (", exudynFast" if args.fast else "")),
        ("simulated", f"{simulated:g} s ({args.settle:g} s settle + {args.duration:g} s run)"),
        ("build", f"{built:.1f} s (contact table cached after the first build)"),
        ("wall per simulated second", f"{wall / simulated:.2f} s (limit 2, target 1)"),
        ("CPU per simulated second", f"{cpu / simulated:.2f} s (this process; the wall time "
         "above includes waiting for a core on a loaded machine)"),
        ("share in contact user functions", f"{in_contact / cpu:.0%} of CPU ({calls} calls, "
         f"{1e6 * in_contact / max(calls, 1):.1f} us CPU each)"),
        ("Newton iterations per step", f"{stats['newton_iterations'] / steps:.2f}"),
        ("Jacobian updates per step", f"{stats['jacobians'] / steps:.3f} "
         f"({stats['jacobians']} in {stats['steps']} steps)"),
        ("final speed", f"{histories['v1_speed_kmh'][-1]:.2f} km/h"),
        ("load average (1 min)", f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"),
    ]
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    print()
    lead = "v1_ws1_left_Q_kN"
    return {"element": element, "CPU s/s": f"{cpu / simulated:.2f}",
            "wall s/s": f"{wall / simulated:.2f}",
            "calls/step": f"{calls / steps:.1f}",
            "contact CPU": f"{in_contact / cpu:.0%}",
            "Newton it./step": f"{stats['newton_iterations'] / steps:.2f}",
            "Jacobians/step": f"{stats['jacobians'] / steps:.3f}",
            "lead Q kN": f"{histories[lead][-1]:.3f}",
            "load avg": f"{os.getloadavg()[0]:.1f}"}


if __name__ == "__main__":
    raise SystemExit(main())
