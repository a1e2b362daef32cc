"""Throughput of a batch of 1-D runs: serial vs process pool vs Dask LocalCluster.

    .venv/bin/python benchmarks/bench_batch.py [--runs 16] [--duration-s 1200] [--workers 2]

Each run is the short braking scenario (HXD2 + 6 C80) over ``duration_s`` simulated seconds,
with a different start speed. Every backend computes the same runs into a fresh store (time
histories, metrics, run report). The table gives the wall time, the speed-up over serial, the
backend's start-up (a batch of one 1 s run per worker: spawn, imports, kernel cache load, run,
shut-down), the mean wall and CPU time of a
solve measured inside the runs (on a loaded machine the in-run wall time exceeds the CPU time:
the runs wait for a core), and the per-run overhead of the backend: wall time x workers / runs
minus the mean in-run wall time (start-up, transfer, store writes, report). Targets on 2 idle
cores: >= 1.8x serial with processes, >= 1.6x with Dask.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from trainsim3d.batch import load_batch, run_batch, store

ROOT = Path(__file__).resolve().parents[1]


def _batch_file(folder: Path, runs: int, duration_s: float) -> Path:
    path = folder / "bench.toml"
    path.write_text(f"""[meta]
name = "bench"
[batch]
scenario = "{ROOT / 'scenarios' / 'short_braking_7.toml'}"
[fixed]
"scenario.duration_s" = {duration_s}
"scenario.output_interval_s" = 0.5
[vary]
"scenario.start_speed_kmh" = {{start = 40.0, stop = {40.0 + runs - 1}, step = 1.0}}
""")
    return path


def _startup_s(folder: Path, backend: str, workers: int) -> float:
    """Wall time of a batch of ``workers`` runs of 1 s simulated: start the workers (spawn,
    imports, compiled-kernel cache load), run, stop."""
    spec = load_batch(_batch_file(folder, workers, 1.0))
    started = time.perf_counter()
    run_batch(spec, folder / f"startup-{backend}", backend=backend, workers=workers,
              progress=False)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--duration-s", type=float, default=1200.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_batch(_batch_file(Path(tmp), args.runs, args.duration_s))
        warm = Path(tmp) / "warm"  # compile / load the numba cache once before timing
        run_batch(spec, warm, backend="serial", progress=False)
        rows = []
        for backend in ("serial", "processes", "dask"):
            workers = 1 if backend == "serial" else args.workers
            startup = _startup_s(Path(tmp), backend, workers)
            out = Path(tmp) / backend
            started = time.perf_counter()
            outcome = run_batch(spec, out, backend=backend, workers=workers, progress=False)
            wall = time.perf_counter() - started
            assert outcome.computed == args.runs and not outcome.failed, outcome.failed
            metrics = [store.read_json(p / "metrics.json") for p in store.runs_dir(out).iterdir()]
            solve_s = statistics.mean(m["wall_s"] for m in metrics)
            cpu_s = statistics.mean(m["cpu_s"] for m in metrics)
            rows.append((backend, workers, wall, startup, solve_s, cpu_s,
                         (wall * workers / args.runs - solve_s) * 1e3))
    serial_wall = rows[0][2]
    load = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"
    print(f"{args.runs} runs of {args.duration_s:g} s simulated (HXD2 + 6 C80); load average "
          f"at the end {load}")
    print(f"{'backend':<10} {'workers':>7} {'wall s':>8} {'runs/s':>7} {'speed-up':>9} "
          f"{'start-up s':>10} {'solve wall s':>12} {'solve cpu s':>11} {'overhead ms/run':>16}")
    for backend, workers, wall, startup, solve_s, cpu_s, overhead in rows:
        print(f"{backend:<10} {workers:>7} {wall:>8.2f} {args.runs / wall:>7.2f} "
              f"{serial_wall / wall:>8.2f}x {startup:>10.2f} {solve_s:>12.3f} {cpu_s:>11.3f} "
              f"{overhead:>16.0f}")


if __name__ == "__main__":
    main()
