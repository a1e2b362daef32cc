"""``trainsim3d report OUTDIR``: (re)write the HTML report of a batch from its results store
(the index is rebuilt from the run folders first)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("outdir", metavar="OUTDIR", help="output folder of `trainsim3d batch`")


def write_report(outdir: str | Path) -> Path:
    from trainsim3d.batch import store
    from trainsim3d.batch.spec import Limit
    from trainsim3d.batch.stats import batch_statistics
    from trainsim3d.errors import InputError
    from trainsim3d.report.batch_report import write_batch_report

    outdir = Path(outdir)
    if not (outdir / "batch.json").is_file():
        raise InputError(f"{outdir}: not a batch output folder (no batch.json)")
    batch = store.read_json(outdir / "batch.json")
    store.rebuild_index(outdir)
    listed = {r["run_id"]: i for i, r in enumerate(batch["runs"])}
    rows = [r for r in store.read_index(outdir) if r["run_id"] in listed]
    statistics = None
    if batch.get("statistics"):
        limits = [Limit(**lim) for lim in batch["limits"]]
        statistics = batch_statistics(rows, limits,
                                      confidence=batch["statistics"]["confidence"],
                                      sample_order=listed)
    return write_batch_report(outdir, batch=batch, rows=rows, statistics=statistics)


def run(args: argparse.Namespace) -> int:
    path = write_report(args.outdir)
    print(f"batch report: {path}")
    return 0
