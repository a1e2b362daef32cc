"""``trainsim3d run SCENARIO.toml -o OUTDIR``: run a scenario and write its results and report."""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

from trainsim3d import __version__


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario file (or a name in "
                        "scenarios/)")
    parser.add_argument("-o", "--output-dir", required=True, metavar="OUTDIR")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")


def _git_revision() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).resolve().parent, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run(args: argparse.Namespace) -> int:
    from trainsim3d.longitudinal.solver import solve
    from trainsim3d.longitudinal.worst import worst_couplers, write_worst_table
    from trainsim3d.params.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if scenario.fidelity == "3d":
        return _run_3d(scenario, args)
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    result = solve(scenario.model, scenario.controls, duration_s=scenario.duration_s,
                   start_position_m=scenario.start_position_m,
                   start_speed_mps=scenario.start_speed_mps, dt_s=scenario.dt_s,
                   output_interval_s=scenario.output_interval_s,
                   progress=not args.no_progress)
    wall = time.perf_counter() - started
    worst = worst_couplers(result)
    result.write_csv(out)
    result.save_npz(out / "longitudinal.npz")
    write_worst_table(worst, out / "worst_couplers.csv")
    plots = [] if args.no_plots else [str(p) for p in
                                      _plots(result, worst, out, scenario.name)]
    lead_end = float(result.position_m[-1, 0])
    summary = {
        "scenario": scenario.name, "scenario_file": str(scenario.path),
        "source": scenario.source, "route": str(scenario.route_path),
        "vehicles": scenario.model.n_vehicles,
        "train_mass_t": scenario.model.total_mass_kg / 1000.0,
        "train_length_m": scenario.model.length_m,
        "duration_s": scenario.duration_s, "dt_s": result.dt_s, "steps": result.steps,
        "wall_s": wall,
        "final_lead_speed_kmh": float(result.speed_mps[-1, 0] * 3.6),
        "lead_distance_m": lead_end - scenario.start_position_m,
        "lead_left_route": bool(lead_end > scenario.route.end_m),
        "worst_tension": worst["tension"].as_dict() if worst["tension"] else None,
        "worst_compression": worst["compression"].as_dict() if worst["compression"] else None,
        "top_couplers": worst["ranking"][:10],
        "energy_j": result.energy_j,
        "outputs": ["speeds.csv", "positions.csv", "couplers.csv", "worst_couplers.csv",
                    "longitudinal.npz", "summary.json", "report.html",
                    *[Path(p).name for p in plots]],
        "provenance": {"trainsim3d": __version__, "git": _git_revision(),
                       "python": platform.python_version(), "settings": result.settings,
                       "inputs": scenario.raw},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    from trainsim3d.report.run_report import write_run_report

    report = write_run_report(summary, plots, out)
    t, c = worst["tension"], worst["compression"]
    print(f"{scenario.name}: {scenario.model.n_vehicles} vehicles, {scenario.duration_s:g} s "
          f"simulated in {wall:.1f} s ({result.steps} steps of {result.dt_s * 1e3:.2f} ms)")
    if t is not None:
        print(f"  largest tension     {t.force_n / 1e3:9.1f} kN at coupler {t.coupler} "
              f"({t.front_vehicle} | {t.rear_vehicle}), t = {t.time_s:.1f} s, "
              f"km {t.position_m / 1e3:.3f}")
        print(f"  largest compression {c.force_n / 1e3:9.1f} kN at coupler {c.coupler} "
              f"({c.front_vehicle} | {c.rear_vehicle}), t = {c.time_s:.1f} s, "
              f"km {c.position_m / 1e3:.3f}")
    print(f"  results in {out} (report: {report.name})")
    return 0


def _run_3d(scenario, args: argparse.Namespace) -> int:
    from trainsim3d.run3d import run_3d

    result = run_3d(scenario, output_dir=args.output_dir, progress=not args.no_progress,
                    plots=not args.no_plots)
    m = result.metrics
    print(f"{scenario.name}: {m['vehicles']} vehicle(s) in 3-D ({m['bodies']} bodies, "
          f"{m['contacts']} contacts), {m['duration_s']:g} s simulated after a "
          f"{m['settle_s']:g} s settle in {m['wall_s']:.1f} s")
    outer = [w for w in m["wheels"] if w["outer"]] or m["wheels"]
    worst = max(outer, key=lambda w: w["max_derailment_coefficient"])
    print(f"  largest Y/Q {worst['max_derailment_coefficient']:.3f} at v{worst['vehicle']} "
          f"ws{worst['wheelset']} {worst['side']} (max Y {worst['max_Y_kN']:.1f} kN, "
          f"max Q {worst['max_Q_kN']:.1f} kN)")
    print(f"  results in {result.output_dir}")
    return 0


def _plots(result, worst, out, title):
    from trainsim3d.report.longitudinal_plots import plot_longitudinal

    return plot_longitudinal(result, worst, out, title=title)
