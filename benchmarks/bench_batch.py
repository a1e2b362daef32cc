"""Throughput of a batch of 1-D runs: serial vs process pool vs Dask LocalCluster.

    .venv/bin/python benchmarks/bench_batch.py [--runs 16] [--duration-s 500] [--wagons 60]
                                               [--workers 2] [--backends serial,processes,dask]

Each run is the short braking scenario with an HXD2 and ``wagons`` C80 (61 vehicles by default)
over ``duration_s`` simulated seconds, with a different start speed (40, 41, ... km/h); the
service application at 1 s stops the train within a minute, the solver steps on to the end.
Every backend computes the same runs into a fresh store (time histories, metrics, run report).

Printed per backend: the wall time, the speed-up over serial, the start-up (a batch of one 1 s
run per worker: pool or cluster start, run, shut-down; for the first pool of the process this
includes starting the fork server, which imports the run path and loads the compiled kernels
once, trainsim3d.batch.preload; with dask among the backends it is started first with Dask's
preload too, as `trainsim3d batch --backend dask` starts it), and the CPU-time accounting,
which does not depend on the machine's load: the solve's CPU per run (inside the run), the
worker's CPU per run (solve, store writes, run report), each worker's CPU before its first run
(its start-up), the calling process's CPU (for Dask it holds the scheduler and the nannies),
and from these the backend's overhead per run and the speed-up they predict on idle cores.

The workers' overhead per run is what a run costs them beyond its solve, against serial's, plus
their start-up spread over the runs:

    ov = ((worker CPU - solve CPU) - (serial CPU - serial solve CPU)) per run
         + workers' start-up CPU / runs

with the solve's CPU taken as serial's (the same code on the same inputs; on a loaded machine
the measured solve CPU of the backends differs by several per cent from contention for caches
and cores, not from the backend). On ``W`` idle cores with ``s`` the serial CPU per run the
batch then takes ``runs (s + ov) / W`` plus what the caller's CPU adds: at most all of it
(``bound``: the caller's CPU as if none of it overlapped the runs), and about its share of the
cores (``est.``: the caller's CPU per second of wall time, r, taken from the cores:
``runs (s + ov) / (W - r)``). Both speed-ups are printed; the overhead column is ``ov`` plus the
caller's CPU per run. Targets on 2 idle cores: >= 1.8x serial with processes, >= 1.6x with
Dask.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from trainsim3d.batch import load_batch, run_batch, store

ROOT = Path(__file__).resolve().parents[1]
DEFAULTS = {"runs": 16, "duration_s": 500.0, "wagons": 60, "workers": 2}
BACKENDS = ("serial", "processes", "dask")


def batch_file(folder: Path, *, runs: int, duration_s: float, wagons: int) -> Path:
    """The benchmark's batch file in *folder*: ``runs`` start speeds from 40 km/h up."""
    path = folder / f"bench-{runs}-{duration_s:g}-{wagons}.toml"
    path.write_text(f"""[meta]
name = "bench"
[batch]
scenario = "{ROOT / 'scenarios' / 'short_braking_7.toml'}"
[fixed]
"scenario.duration_s" = {duration_s}
"scenario.output_interval_s" = 0.5
"consist.2.count" = {wagons}
[vary]
"scenario.start_speed_kmh" = {{start = 40.0, stop = {40.0 + runs - 1}, step = 1.0}}
""")
    return path


def _startup_s(folder: Path, backend: str, workers: int, wagons: int) -> float:
    """Wall time of a batch of ``workers`` runs of 1 s simulated: start the workers, run,
    stop."""
    spec = load_batch(batch_file(folder, runs=workers, duration_s=1.0, wagons=wagons))
    started = time.perf_counter()
    run_batch(spec, folder / f"startup-{backend}", backend=backend, workers=workers,
              progress=False)
    return time.perf_counter() - started


def measure(spec, out: Path, backend: str, workers: int) -> dict:
    """Run the batch on *backend*; wall time and the CPU-time accounting (module docstring)."""
    started, cpu_started = time.perf_counter(), time.process_time()
    outcome = run_batch(spec, out, backend=backend, workers=workers, progress=False)
    wall, caller_cpu = time.perf_counter() - started, time.process_time() - cpu_started
    assert outcome.computed == spec.size() and not outcome.failed, outcome.failed
    metrics = {p.name: store.read_json(p / "metrics.json") for p in store.runs_dir(out).iterdir()}
    per_worker: dict[int, dict] = {}
    for result in outcome.results:
        m = metrics[result["run_id"]]
        w = per_worker.setdefault(result["pid"], {"start": m["worker_cpu_before_s"], "end": 0.0})
        w["start"] = min(w["start"], m["worker_cpu_before_s"])
        w["end"] = max(w["end"], m["worker_cpu_before_s"] + result["cpu_s"])
    runs = len(outcome.results)
    if backend == "serial":  # runs in the caller: its CPU is the batch's
        worker_cpu, startup_cpu = caller_cpu, 0.0
    else:
        worker_cpu = sum(w["end"] for w in per_worker.values())
        startup_cpu = sum(w["start"] for w in per_worker.values())
    return {"backend": backend, "workers": workers, "wall_s": wall, "caller_cpu_s": caller_cpu,
            "solve_cpu_s": statistics.mean(m["cpu_s"] for m in metrics.values()),
            "run_cpu_s": statistics.mean(r["cpu_s"] for r in outcome.results),
            "worker_cpu_s": worker_cpu, "startup_cpu_s": startup_cpu,
            "startup_cpu_per_worker_s": startup_cpu / max(len(per_worker), 1),
            "worker_processes": len(per_worker), "runs": runs}


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=DEFAULTS["runs"])
    parser.add_argument("--duration-s", type=float, default=DEFAULTS["duration_s"])
    parser.add_argument("--wagons", type=int, default=DEFAULTS["wagons"])
    parser.add_argument("--workers", type=int, default=DEFAULTS["workers"])
    parser.add_argument("--backends", default=",".join(BACKENDS),
                        help="comma-separated, serial first (the reference)")
    args = parser.parse_args(argv)
    backends = args.backends.split(",")
    if backends[0] != "serial" or not set(backends) <= set(BACKENDS):
        parser.error(f"--backends: serial first, then any of {', '.join(BACKENDS[1:])}")
    if "dask" in backends:  # the fork server as `trainsim3d batch --backend dask` starts it
        from trainsim3d.batch.backends import worker_context

        worker_context(preload=("distributed",))
    with tempfile.TemporaryDirectory() as tmp:
        spec = load_batch(batch_file(Path(tmp), runs=args.runs, duration_s=args.duration_s,
                                     wagons=args.wagons))
        warm = Path(tmp) / "warm"  # compile / load the numba cache once before timing
        run_batch(spec, warm, backend="serial", progress=False)
        rows = []
        for backend in backends:
            workers = 1 if backend == "serial" else args.workers
            startup = _startup_s(Path(tmp), backend, workers, args.wagons)
            row = measure(spec, Path(tmp) / backend, backend, workers)
            row["startup_wall_s"] = startup
            rows.append(row)
    serial = rows[0]
    serial_cpu_per_run = serial["worker_cpu_s"] / serial["runs"]
    serial_extra = serial_cpu_per_run - serial["solve_cpu_s"]  # store, report, loading
    load = os.getloadavg()
    print(f"{args.runs} runs of {args.duration_s:g} s simulated (HXD2 + {args.wagons} C80), "
          f"{args.workers} workers, {len(os.sched_getaffinity(0))} cores; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1, 5, 15 min) at the end")
    print(f"{'backend':<10} {'wall s':>7} {'speed-up':>8} {'start-up s':>10} "
          f"{'solve cpu/run':>13} {'worker cpu/run':>14} {'start cpu/worker':>16} "
          f"{'caller cpu s':>12} {'overhead cpu/run':>16} {'idle x bound':>12} "
          f"{'idle x est.':>11}")
    for r in rows:
        per_run = (r["worker_cpu_s"] - r["startup_cpu_s"]) / r["runs"]
        caller = r["caller_cpu_s"] if r["backend"] != "serial" else 0.0
        ov = per_run - r["solve_cpu_s"] - serial_extra + r["startup_cpu_s"] / r["runs"]
        work = r["runs"] * (serial_cpu_per_run + ov)
        serial_total = r["runs"] * serial_cpu_per_run
        bound = serial_total / (work / r["workers"] + caller)
        estimate = serial_total / (work / (r["workers"] - caller / r["wall_s"]))
        r.update(speed_up=serial["wall_s"] / r["wall_s"], idle_speed_up_bound=bound,
                 idle_speed_up_estimate=estimate,
                 overhead_cpu_per_run_s=ov + caller / r["runs"])
        print(f"{r['backend']:<10} {r['wall_s']:>7.2f} {r['speed_up']:>7.2f}x "
              f"{r['startup_wall_s']:>10.2f} {r['solve_cpu_s']:>13.3f} {per_run:>14.3f} "
              f"{r['startup_cpu_per_worker_s']:>16.3f} {r['caller_cpu_s']:>12.2f} "
              f"{r['overhead_cpu_per_run_s']:>16.3f} {bound:>11.2f}x {estimate:>10.2f}x")
    return rows


if __name__ == "__main__":
    main()
