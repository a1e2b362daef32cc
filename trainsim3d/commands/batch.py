"""``trainsim3d batch BATCH.toml -o OUTDIR``: run a scenario batch into a results store and
write its report.

Exit status: 0 when every run is done; 1 when a run failed (the batch goes on to the end and
prints a summary of the failures; with ``--fail-fast`` it stops at the first one); 2 on bad
input (batch file, options); 130 when interrupted. Running the same command again computes only
the runs that are not done yet (failed ones are tried again).
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("batch", metavar="BATCH.toml", help="batch file (or a name in "
                        "scenarios/)")
    parser.add_argument("-o", "--output-dir", required=True, metavar="OUTDIR")
    parser.add_argument("--backend", default="processes",
                        help="serial | processes (default: one process per core) | dask")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes (processes, dask LocalCluster)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="a running Dask scheduler, tcp://HOST:PORT (with --backend dask)")
    parser.add_argument("--fail-fast", action="store_true", help="stop at the first failed run")
    parser.add_argument("--timeout-s", type=float, default=None, metavar="T",
                        help="limit of each run's wall time (a run over it is failed)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-report", action="store_true",
                        help="skip the batch report and the runs' own reports")


def run(args: argparse.Namespace) -> int:
    from trainsim3d.batch import load_batch, run_batch
    from trainsim3d.commands.report import write_report
    from trainsim3d.errors import InputError

    if args.timeout_s is not None and args.timeout_s <= 0:
        raise InputError(f"--timeout-s: expected a positive number of seconds, got "
                         f"{args.timeout_s}")
    if args.scheduler and args.backend != "dask":
        raise InputError("--scheduler goes with --backend dask")
    spec = load_batch(args.batch)
    outcome = run_batch(spec, args.output_dir, backend=args.backend, workers=args.workers,
                        scheduler=args.scheduler, fail_fast=args.fail_fast,
                        timeout_s=args.timeout_s, progress=not args.no_progress,
                        run_report=not args.no_report)
    report = None if args.no_report else write_report(args.output_dir)
    print(f"{spec.name}: {outcome.total} runs, {outcome.done} done "
          f"({outcome.skipped} already in the store), {len(outcome.failed)} failed, "
          f"{outcome.wall_s:.1f} s")
    for estimate in outcome.statistics or []:
        e = estimate["exceedance"]
        print(f"  P({estimate['metric']} {'>' if estimate['direction'] == 'above' else '<'} "
              f"{estimate['limit']:g}) = {e['k']}/{e['n']}, {e['confidence']:.0%} interval "
              f"[{e['lower']:.4f}, {e['upper']:.4f}]")
    print(f"  index {outcome.outdir / 'index.parquet'}" + (f", report {report}" if report else ""))
    if outcome.failed:
        stop = " (stopped at the first failure: --fail-fast)" if outcome.stopped_early else ""
        print(f"trainsim3d batch: {len(outcome.failed)} run(s) failed{stop}:", file=sys.stderr)
        for run_id, error in outcome.failed[:20]:
            print(f"  {run_id}: {error}", file=sys.stderr)
        if len(outcome.failed) > 20:
            print(f"  ... and {len(outcome.failed) - 20} more (see index.parquet)",
                  file=sys.stderr)
        return 1
    return 0
