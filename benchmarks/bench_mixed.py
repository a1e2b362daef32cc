"""Cost of the mixed 1-D/3-D run: the curving-under-braking scenario (212 vehicles, 3-wagon
window) against the same 3-D window alone over the same span.

Run: ``.venv/bin/python benchmarks/bench_mixed.py [--span S] [--no-alone]``.

Runs ``scenarios/curving_under_braking_r300.toml`` with ``fidelity = "mixed"`` (1-D pass of
40 s, 1-D stepping to the window start, 3-D build, settle and ``--span`` seconds coupled; the
scenario's span is 30 s) and prints where the wall time goes: the 1-D pass, the 1-D stepping
to the window, the 3-D build, the mixed run, and inside it the wheel-rail contact elements'
user functions and the 1-D exchange (timed around each call). Then (unless ``--no-alone``) it
builds the same three wagons (3-D couplers, brake shoes at a fixed full-service application,
speed held) without the 1-D train and runs the same settle and span: the ratio of the two
mixed-run times is the coupling's cost.

Targets (issue 12): the whole scenario under 3 minutes (target 1 minute); the mixed run at
most 1.3 times the 3-D window alone. The machine is shared by several engineers: timings are
inflated by their load; the load average is printed with the result.

Measured 2026-12-15 with ``--span 0.5`` after merging the branch of the 3-D couplers and brake
shoes (load average 4.4 on 2 cores): 1-D pass 0.8 s, 1-D stepping to the window start 0.6 s,
3-D build 5.5 s, mixed run (1 s settle + 0.5 s) 16.1 s = 10.7 s per simulated second, of it
1.5 s in the contact user functions and 0.13 s in the 1-D exchange (1000 exchanges); the 3-D
window alone 13.2 s for the same settle and span (8.8 s per simulated second): ratio 1.22
(limit 1.3). Extrapolated to the scenario's 30 s span: about 5.5 minutes, above the 3-minute
limit. (Before that merge, at load 7.2, the mixed run cost 109 s per simulated second, about
45 % of it in the brake shoes' ``numpy.cross`` calls.)

Measured 2026-12-22 with ``--span 1`` (centre plate as a stick/slip law; load average 16 on 2
cores, so CPU time is the measure): 1-D pass 0.53 CPU s, 1-D stepping to the window 0.37, 3-D
build 6.6, mixed run (1 s settle + 1 s) 14.3 CPU s = 7.1 CPU s per simulated second, of it
4.9 s (wall, timed around each call) in the contact user functions and 1.2 s in the 1-D
exchange; the 3-D window alone 15.1 CPU s (7.5 per simulated second): ratio 0.95 in CPU time
(limit 1.3). The main job (5 s span) measured 9.6 CPU s per simulated second over its 6 s;
the 30 s span at 7-10 CPU s per simulated second is 3.8-5.2 CPU minutes: above the 3-minute
limit (target 1 minute) even on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--span", type=float, default=30.0, help="simulated s in 3-D")
    parser.add_argument("--no-alone", action="store_true", help="skip the 3-D-alone run")
    args = parser.parse_args()
    import trainsim3d.mixed as mixed
    from trainsim3d.run_mixed import run_mixed_scenario
    from trainsim3d.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / "curving_under_braking_r300.toml",
                       overrides={"window.end_s": 5.0 + args.span})
    timers = {"exchange": [0, 0.0], "contacts": None}
    original = mixed.BoundaryCoupling.exchange

    def timed_exchange(self, *a, **k):
        t0 = time.perf_counter()
        out = original(self, *a, **k)
        timers["exchange"][0] += 1
        timers["exchange"][1] += time.perf_counter() - t0
        return out

    mixed.BoundaryCoupling.exchange = timed_exchange
    original_build = mixed.build_mixed_3d

    def timed_build(*a, **k):
        built = original_build(*a, **k)
        timers["contacts"] = built.consist.time_contacts()
        return built

    import trainsim3d.run_mixed as rm

    rm.build_mixed_3d = timed_build
    started, cpu_started = time.perf_counter(), time.process_time()
    run = run_mixed_scenario(sc, plots=False)
    total, cpu_total = time.perf_counter() - started, time.process_time() - cpu_started
    m = run.metrics
    split, cpu = m["wall_split_s"], m["cpu_split_s"]
    calls, contact_s = timers["contacts"]()
    n_ex, ex_s = timers["exchange"]
    simulated = m["settle_s"] + m["duration_s"]
    print(f"curving_under_braking_r300: {m['vehicles_1d']} vehicles, window "
          f"{m['window']['vehicles']}, {m['duration_s']:g} s in 3-D after a "
          f"{m['settle_s']:g} s settle; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    print(f"{'part':34s} {'wall s':>9s} {'CPU s':>9s}")
    for name, key in (("1-D pass (whole run)", "1d_pass"),
                      ("1-D stepping to the window start", "1d_to_window"),
                      ("3-D build", "build_3d"), ("mixed run (settle + span)", "mixed_run")):
        print(f"{name:34s} {split[key]:9.2f} {cpu[key]:9.2f}")
    print(f"{'  of it: contact user functions':34s} {contact_s:9.2f}   ({calls} calls; timed "
          "around each call, wall)")
    print(f"{'  of it: 1-D exchange':34s} {ex_s:9.2f}   ({n_ex} exchanges, wall)")
    print(f"{'total (limit 180, target 60)':34s} {total:9.2f} {cpu_total:9.2f}")
    print(f"mixed run: {split['mixed_run'] / simulated:.2f} s wall, "
          f"{cpu['mixed_run'] / simulated:.2f} CPU s per simulated s; load average now "
          f"{os.getloadavg()[0]:.1f}")
    if args.no_alone:
        return 0
    from trainsim3d.mbs import build_consist
    from trainsim3d.mbs.brake_shoe import BrakeSignal
    from trainsim3d.run3d import consist_vehicles
    from trainsim3d.run_mixed import _shoe_brakes

    places = m["window"]["vehicles"]
    settings = sc.track3d
    first, last = places[0] - 1, places[-1] - 1
    brakes = []
    for place, shoe in zip(places, _shoe_brakes(sc, places)):
        b = sc.model.vehicles[place - 1].brake
        brakes.append((shoe, BrakeSignal.from_brake_spec(b, [(0.0, 0.6)])))
    t0 = time.perf_counter()
    consist = build_consist(consist_vehicles(sc, places), sc.route, settings=settings,
                            start_s_m=float(run.one_d.position_m[0, first]),
                            speed_mps=sc.start_speed_mps,
                            couplers=list(sc.model.connections[first:last]),
                            first_coupler=first + 1, brakes=brakes)
    t1, c1 = time.perf_counter(), time.process_time()
    consist.run(m["duration_s"], output_interval_s=settings.output_interval_s)
    alone, cpu_alone = time.perf_counter() - t1, time.process_time() - c1
    print(f"3-D window alone: build {t1 - t0:.2f} s, settle + span {alone:.2f} s wall, "
          f"{cpu_alone:.2f} CPU s ({cpu_alone / simulated:.2f} CPU s per simulated s)")
    print(f"mixed / alone: {split['mixed_run'] / alone:.2f} wall, "
          f"{cpu['mixed_run'] / cpu_alone:.2f} CPU (limit 1.3); load average now "
          f"{os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
