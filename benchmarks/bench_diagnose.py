"""Benchmark of ``diagnose``: a 206-vehicle, 30-minute run with all candidates.

Runs the disclosed sample (206 vehicles, 1858 s, a control-log offset) and a synthetic run of
the same train and route hiding a running-resistance error; prints run, vehicles, duration,
candidates, simulations (fitting-step + solver-step), wall seconds, CPU seconds (this process
and its worker processes) and the chosen cause, and the load average before and after.
Target: under 1 minute of wall time each on the project machine (2 cores) when it is quiet;
on a shared machine the CPU seconds are the figure that predicts it (the quiet-machine wall
time has been about CPU / 1.6 with two worker processes).

After each run a table gives the simulations per step (``fit``: the fitting step, ``fine``:
the solver's own step) and per what was simulated (the nominal model, a cause, or a cause on
top of the chosen one): their number, how many restarted from a saved nominal state (zone
causes: :func:`trainsim3d.validation.replay.replay`), their CPU seconds (in whichever process
ran them) and the record seconds actually integrated.

``--profile``: the first run once more in one process under cProfile (the 20 functions of
largest cumulative time).

    .venv/bin/python benchmarks/bench_diagnose.py [--only sample] [--profile]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from trainsim3d.validation.diagnose import DEFAULT_CANDIDATES, diagnose
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.synthetic import make_synthetic_run

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "tests" / "data" / "measured-runs" / "sample-offset"


def cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the worker pools)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("sample", "synthetic"), default=None)
    parser.add_argument("--profile", action="store_true",
                        help="profile the first run in one process (cProfile)")
    args = parser.parse_args()
    base = load_measured_run(SAMPLE)
    # warm the numba cache so that compilation is not timed
    from trainsim3d.validation.replay import replay

    replay(base, (), dt_s=0.02, until_s=5.0)
    runs = []
    if args.only in (None, "sample"):
        runs.append(("sample-offset", base))
    tmp = tempfile.TemporaryDirectory()
    if args.only in (None, "synthetic"):
        path = make_synthetic_run(base, Path(tmp.name) / "resistance", seed=1,
                                  hidden=[Extension("running_resistance",
                                                    {"resistance_scale": 1.25})],
                                  name="synthetic-resistance-1.25")
        runs.append(("synthetic-resistance-1.25", load_measured_run(path)))
    header = ("run", "vehicles", "duration_s", "candidates", "simulations", "fit_sims",
              "solver_step_sims", "wall_s", "cpu_s", "load_before", "load_after", "cause",
              "parameters")
    rows = []
    for name, run in runs:
        load_before = os.getloadavg()[0]
        start, cpu0 = time.perf_counter(), cpu_s()
        d = diagnose(run)
        wall = time.perf_counter() - start
        cpu = cpu_s() - cpu0
        load_after = os.getloadavg()[0]
        data = d.as_dict()
        rows.append((name, run.vehicle_count, f"{run.recorded['time_s'][-1]:.0f}",
                     len(DEFAULT_CANDIDATES), d.simulations,
                     d.simulations - d.fine_simulations, d.fine_simulations, f"{wall:.1f}",
                     f"{cpu:.1f}", f"{load_before:.1f}", f"{load_after:.1f}", d.cause, ", ".join(f"{k}={v:.4g}" for k, v in data["parameters"].items())))
        print(f"{name}: {d.cause} {data['parameters']}; speed RMSE "
              f"{data['baseline']['speed_rmse_kmh']:.3f} -> {data['extended']['speed_rmse_kmh']:.3f}"
              f" km/h, coupler_A {data['baseline']['coupler_A_rmse_kN']:.1f} -> "
              f"{data['extended']['coupler_A_rmse_kN']:.1f} kN, gain {data['gain_pct']:.1f} %",
              flush=True)
        print_simulation_log(d.simulation_log)
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    for r in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)))
    if args.profile and runs:
        import cProfile
        import pstats

        profile = cProfile.Profile()
        cpu0 = time.process_time()
        profile.enable()
        d = diagnose(runs[0][1], workers=1)
        profile.disable()
        print(f"\nprofile of {runs[0][0]} in one process: {time.process_time() - cpu0:.1f} CPU s, "
              f"load {os.getloadavg()[0]:.1f}")
        print_simulation_log(d.simulation_log)
        pstats.Stats(profile).sort_stats("cumulative").print_stats(20)
    tmp.cleanup()


def print_simulation_log(log: dict) -> None:
    """Simulations per step and per what was simulated (Diagnosis.simulation_log)."""
    header = ("step", "simulated", "sims", "restarted", "cpu_s", "cpu_s_per_sim",
              "record_s_integrated")
    rows = [(step, what, v[0], v[1], f"{v[2]:.1f}", f"{v[2] / max(v[0], 1):.2f}", f"{v[3]:.0f}")
            for (step, what), v in sorted(log.items())]
    for step in ("fit", "fine"):
        part = [v for (s, _), v in log.items() if s == step]
        rows.append((step, "all", sum(v[0] for v in part), sum(v[1] for v in part),
                     f"{sum(v[2] for v in part):.1f}",
                     f"{sum(v[2] for v in part) / max(sum(v[0] for v in part), 1):.2f}",
                     f"{sum(v[3] for v in part):.0f}"))
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    print("  " + "  ".join(h.ljust(w) for h, w in zip(header, widths)))
    for r in rows:
        print("  " + "  ".join(str(c).ljust(w) for c, w in zip(r, widths)))


if __name__ == "__main__":
    main()
