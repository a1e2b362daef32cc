"""Run a batch: expand it, skip the runs already whole in the store, execute the rest on a
backend with a progress bar, record failures, rebuild the index; for a statistics batch, run
rounds of samples until the stopping rule is met."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from trainsim3d.batch import store
from trainsim3d.batch.backends import open_backend
from trainsim3d.batch.execute import RunTask
from trainsim3d.provenance import code_version
from trainsim3d.batch.spec import BatchSpec, RunSpec
from trainsim3d.batch.stats import batch_statistics, interval_narrow_enough


@dataclass
class BatchOutcome:
    """What a batch did: run counts, the failed runs (id, error), where the index is."""

    outdir: Path
    total: int = 0
    computed: int = 0
    skipped: int = 0
    failed: list = field(default_factory=list)
    stopped_early: bool = False
    statistics: list | None = None
    wall_s: float = 0.0
    done: int = 0  # runs of the batch whose folder is whole and done at the end
    results: list = field(default_factory=list)  # the workers' outcome dicts, as they came


def _tasks(spec: BatchSpec, runs: list[RunSpec], outdir: Path, *, timeout_s: float | None,
           run_report: bool) -> list[RunTask]:
    version = code_version()
    return [RunTask(run_id=r.run_id, outdir=str(outdir), scenario_path=str(spec.scenario_path),
                    overrides=r.overrides, varied=r.varied, index=r.index, sample=r.sample,
                    code_version=version, fidelity=spec.fidelity, timeout_s=timeout_s,
                    run_report=run_report, criteria=spec.criteria) for r in runs]


def _write_batch_json(spec: BatchSpec, runs: list[RunSpec], outdir: Path) -> None:
    store.write_json(outdir / "batch.json", {
        "batch_file": str(spec.path), "name": spec.name, "source": spec.source,
        "description": spec.description, "scenario": str(spec.scenario_path),
        "fidelity": spec.fidelity, "criteria": list(spec.criteria),
        "code_version": code_version(), "fixed": spec.fixed,
        "varied_keys": spec.varied_keys, "sampled_keys": list(spec.samples),
        "limits": [vars(limit) for limit in spec.limits], "statistics": spec.statistics,
        "runs": [{"run_id": r.run_id, "index": r.index, "sample": r.sample, "varied": r.varied}
                 for r in runs]})


class _Progress:
    """tqdm bar over the runs with done / failed / running in its postfix."""

    def __init__(self, total: int, initial: int, *, workers: int, enabled: bool):
        from tqdm import tqdm

        self.bar = tqdm(total=total, initial=initial, unit="run", disable=not enabled,
                        dynamic_ncols=True, desc="batch")
        self.done, self.failed, self.workers = initial, 0, workers
        self.pending = total - initial

    def update(self, status: str) -> None:
        self.pending -= 1
        if status == "done":
            self.done += 1
        else:
            self.failed += 1
        self.bar.set_postfix(done=self.done, failed=self.failed,
                             running=min(self.workers, self.pending), refresh=False)
        self.bar.update(1)

    def grow(self, new: int, todo: int) -> None:
        """A further round of samples: *new* runs of which *todo* are not yet done."""
        self.bar.total += new
        self.pending += todo
        self.done += new - todo
        self.bar.update(new - todo)

    def close(self) -> None:
        self.bar.close()


def _execute(backend, tasks: list[RunTask], outdir: Path, outcome: BatchOutcome,
             progress: _Progress, *, fail_fast: bool) -> bool:
    """Run the tasks; return False if fail-fast stopped the batch."""
    for task, result in backend.imap(tasks):
        if isinstance(result, BaseException):
            error = f"worker failed: {type(result).__name__}: {result}"
            status = store.write_failure(outdir, task.run_id, error=error, kind="worker",
                                         inputs={"run_id": task.run_id,
                                                 "overrides": task.overrides,
                                                 "varied": task.varied,
                                                 "code_version": task.code_version})
            result = {"run_id": task.run_id, "status": status, "error": error}
        outcome.computed += 1
        outcome.results.append(result)
        if result["status"] != "done":
            outcome.failed.append((task.run_id, result["error"]))
        progress.update(result["status"])
        if fail_fast and result["status"] != "done":
            backend.cancel()
            return False
    return True


def run_batch(spec: BatchSpec, outdir: str | Path, *, backend: str = "processes",
              workers: int | None = None, scheduler: str | None = None,
              fail_fast: bool = False, timeout_s: float | None = None, progress: bool = True,
              run_report: bool = True) -> BatchOutcome:
    """Execute the batch into *outdir* and return what happened.

    Runs whose folder is already whole (done) are not recomputed; failed ones are tried again.
    ``timeout_s`` (else the batch file's ``timeout_s``) limits each run. With ``fail_fast``
    the batch stops at the first failed run (``outcome.stopped_early``).
    """
    started = time.perf_counter()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    store.runs_dir(outdir).mkdir(exist_ok=True)
    store.clean_temporary(outdir)
    limit_s = timeout_s if timeout_s is not None else spec.timeout_s
    stats_cfg = spec.statistics
    n_samples = min(stats_cfg["first"], spec.sample_count) if stats_cfg else None
    runs = spec.runs(n_samples)
    outcome = BatchOutcome(outdir=outdir)
    with open_backend(backend, workers=workers, scheduler=scheduler) as engine:
        bar = None
        seen: set[str] = set()
        while True:
            fresh = [r for r in runs if r.run_id not in seen]
            seen.update(r.run_id for r in fresh)
            todo = [r for r in fresh if store.run_status(outdir, r.run_id) != "done"]
            outcome.skipped += len(fresh) - len(todo)
            outcome.total = len(runs)
            if bar is None:
                bar = _Progress(len(runs), len(runs) - len(todo), workers=engine.workers,
                                enabled=progress)
            else:
                bar.grow(len(fresh), len(todo))
            _write_batch_json(spec, runs, outdir)
            finished = _execute(engine, _tasks(spec, todo, outdir, timeout_s=limit_s,
                                               run_report=run_report),
                                outdir, outcome, bar, fail_fast=fail_fast)
            if not finished:
                outcome.stopped_early = True
                break
            if not stats_cfg or n_samples >= spec.sample_count:
                break
            rows = store.read_records(outdir)
            ids = {r.run_id for r in runs}
            estimates = batch_statistics([r for r in rows if r["run_id"] in ids], spec.limits,
                                         confidence=stats_cfg["confidence"])
            if all(interval_narrow_enough(e["exceedance"], target_width=stats_cfg[
                    "target_width"]) for e in estimates):
                break
            n_samples = min(n_samples + stats_cfg["step"], spec.sample_count)
            runs = spec.runs(n_samples)
        bar.close()
    store.rebuild_index(outdir)
    outcome.done = sum(store.run_status(outdir, r.run_id) == "done" for r in runs)
    if stats_cfg:
        order = {r.run_id: i for i, r in enumerate(runs)}
        rows = [r for r in store.read_records(outdir) if r["run_id"] in order]
        outcome.statistics = batch_statistics(rows, spec.limits,
                                              confidence=stats_cfg["confidence"],
                                              sample_order=order)
        store.write_json(outdir / "statistics.json", outcome.statistics)
    outcome.wall_s = time.perf_counter() - started
    return outcome
