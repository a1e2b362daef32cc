"""``trainsim3d run SCENARIO.toml -o OUTDIR [--set KEY=VALUE ...]``: run a scenario and write
its results and report (a thin layer over :func:`trainsim3d.scenario.run_scenario`)."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (or a name in "
                        "scenarios/)")
    parser.add_argument("-o", "--output-dir", required=True, metavar="OUTDIR")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        dest="overrides",
                        help="override a value of the scenario before validation, e.g. "
                        "scenario.start_speed_kmh=60, consist.2.count=10, "
                        "vehicles.c80.vehicle.mass_kg=90000 (values as TOML; repeatable)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")


def run(args: argparse.Namespace) -> int:
    from trainsim3d.params.overrides import parse_assignments
    from trainsim3d.scenario import run_scenario

    overrides = parse_assignments(args.overrides)
    done = run_scenario(args.scenario, overrides=overrides, output_dir=args.output_dir,
                        progress=not args.no_progress, plots=not args.no_plots)
    scenario, result, summary = done.scenario, done.result, done.summary
    if scenario.fidelity == "3d":
        return _print_3d(done)
    if scenario.fidelity == "mixed":
        return _print_mixed(done)
    print(f"{scenario.name}: {scenario.model.n_vehicles} vehicles, {summary['simulated_s']:g} s "
          f"simulated in {done.wall_s:.1f} s ({result.steps} steps of "
          f"{result.dt_s * 1e3:.2f} ms)")
    t, c = done.worst["tension"], done.worst["compression"]
    if t is not None:
        print(f"  largest tension     {t.force_n / 1e3:9.1f} kN at coupler {t.coupler} "
              f"({t.front_vehicle} | {t.rear_vehicle}), t = {t.time_s:.1f} s, "
              f"km {t.position_m / 1e3:.3f}")
        print(f"  largest compression {c.force_n / 1e3:9.1f} kN at coupler {c.coupler} "
              f"({c.front_vehicle} | {c.rear_vehicle}), t = {c.time_s:.1f} s, "
              f"km {c.position_m / 1e3:.3f}")
        print(f"  (at the {result.settings['output_interval_s']:.3g} s output samples: "
              f"{summary['sampled_max_tension_kN']:.1f} / "
              f"{summary['sampled_max_compression_kN']:.1f} kN; the lines above look at every "
              "solver step)")
    else:
        print("  a single vehicle: no coupler forces")
    print(f"  results in {done.output_dir} (report: report.html)")
    return 0


def _print_3d(done) -> int:
    m = done.summary
    print(f"{done.scenario.name}: {m['vehicles']} vehicle(s) in 3-D ({m['bodies']} bodies, "
          f"{m['contacts']} contacts), {m['duration_s']:g} s simulated after a "
          f"{m['settle_s']:g} s settle in {m['wall_s']:.1f} s")
    outer = [w for w in m["wheels"] if w["outer"]] or m["wheels"]
    worst = max(outer, key=lambda w: w["max_derailment_coefficient"])
    print(f"  largest Y/Q {worst['max_derailment_coefficient']:.3f} at v{worst['vehicle']} "
          f"ws{worst['wheelset']} {worst['side']} (max Y {worst['max_Y_kN']:.1f} kN, "
          f"max Q {worst['max_Q_kN']:.1f} kN)")
    print(f"  results in {done.output_dir}")
    return 0


def _print_mixed(done) -> int:
    m = done.summary
    w = m["window"]
    print(f"{done.scenario.name}: {m['vehicles_1d']} vehicles in 1-D, window {w['vehicles']} in "
          f"3-D ({w['reason']}), {m['span_s'][0]:g}-{m['span_s'][1]:g} s, in "
          f"{m['wall_s']:.1f} s")
    judged = [c for c in m["criteria"] if c["pass"] is not None]
    failed = [c["name"] for c in judged if not c["pass"]]
    print(f"  criteria: {len(judged) - len(failed)} of {len(judged)} limits pass"
          + (f" (failed: {', '.join(failed)})" if failed else ""))
    print(f"  results in {done.output_dir}")
    return 0
