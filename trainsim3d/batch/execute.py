"""One run of a batch, as a worker executes it: skip it if its folder is whole, else compute it
into a temporary folder and rename that into place (see :mod:`trainsim3d.batch.store`).

A run is a 1-D run (:func:`trainsim3d.batch.adapter.run_1d`) or, for fidelity "3d" and
"mixed", a run with 3-D vehicles (:func:`trainsim3d.batch.adapter.run_3d`). A run that raises
(bad input, a diverged solve, any exception) is recorded as failed with its reason. With a
time limit the run is computed in a forked child process that is killed when the limit passes
(recorded as failed, kind "timeout"); a child that dies (e.g. killed by a signal) is recorded
as failed too. Without a limit the run is computed in the worker itself. Before its first fork
a worker solves a short piece of a 1-D run itself, so that the compiled kernels are in its
memory and each child inherits them instead of loading them again (which would count against
the child's limit).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from trainsim3d.batch import store


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (plain, picklable)."""

    run_id: str
    outdir: str
    scenario_path: str
    overrides: dict
    varied: dict
    index: int
    sample: int | None
    code_version: str
    fidelity: str = "1d"
    timeout_s: float | None = None
    run_report: bool = True
    criteria: tuple = ()  # criteria judged on runs with 3-D vehicles (empty: all registered)


def _inputs(task: RunTask) -> dict:
    from trainsim3d.batch.adapter import resolved_inputs

    data = {"run_id": task.run_id, "scenario_file": task.scenario_path,
            "overrides": task.overrides, "varied": task.varied, "index": task.index,
            "sample": task.sample, "code_version": task.code_version}
    try:
        data["resolved"] = resolved_inputs(Path(task.scenario_path), task.overrides)
    except Exception as exc:  # recorded as the failure itself below
        data["resolved"] = f"not resolved: {exc}"
    return data


def _error_text(exc: BaseException) -> tuple[str, str]:
    from trainsim3d.errors import InputError, SolverError

    if isinstance(exc, SolverError):
        return "diverged", str(exc)
    if isinstance(exc, InputError):
        return "input", str(exc)
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" (at {Path(where.filename).name}:{where.lineno})" if where else ""
    return "exception", f"{type(exc).__name__}: {exc}{at}"


def _compute_1d(task: RunTask, folder: Path, inputs: dict, cpu_before_s: float) -> None:
    from trainsim3d.batch.adapter import run_1d

    result, scalars, summary = run_1d(Path(task.scenario_path), task.overrides)
    store.write_timeseries(folder / "timeseries.parquet", result)
    store.write_json(folder / "inputs.json", inputs)
    store.write_json(folder / "settings.json", result.settings)
    store.write_json(folder / "metrics.json", {
        "run_id": task.run_id, "status": "done", "fidelity": task.fidelity,
        "code_version": task.code_version, "scalars": scalars,
        "worst_tension": summary["worst_tension"],
        "worst_compression": summary["worst_compression"],
        "top_couplers": summary["top_couplers"], "energy_j": summary["energy_j"],
        "wall_s": summary["wall_s"], "cpu_s": summary["cpu_s"], "steps": summary["steps"],
        "dt_s": summary["dt_s"], **_worker(cpu_before_s)})
    if task.run_report:
        from trainsim3d.report.run_report import write_run_report

        summary["provenance"]["git"] = task.code_version
        store.write_json(folder / "summary.json", summary)
        write_run_report(summary, [], folder)


def _compute_3d(task: RunTask, folder: Path, inputs: dict, cpu_before_s: float) -> None:
    """A run with 3-D vehicles: histories, settings, the run's metrics with the batch's
    criteria and their maxima as scalars; with ``run_report`` the run's own folder (report,
    plots, wheels.csv; no 3-D scene) under ``run/``."""
    from trainsim3d.batch.adapter import run_3d

    run, scalars, metrics = run_3d(Path(task.scenario_path), task.overrides,
                                   criteria=task.criteria)
    store.write_histories(folder / "timeseries.parquet", run.result.histories)
    mixed = metrics.get("fidelity") == "mixed"
    if mixed:
        store.write_timeseries(folder / "timeseries_1d.parquet", run.result.one_d)
    store.write_json(folder / "inputs.json", inputs)
    store.write_json(folder / "settings.json", {
        "track3d": metrics.get("settings"), "duration_s": metrics.get("duration_s"),
        "settle_s": metrics.get("settle_s"), "span_s": metrics.get("span_s"),
        "coupling": metrics.get("coupling")})
    own = {k: v for k, v in metrics.items() if k not in ("inputs", "settings")}
    store.write_json(folder / "metrics.json", {
        **own, "run_id": task.run_id, "status": "done", "fidelity": task.fidelity,
        "code_version": task.code_version, "run_code_version": metrics.get("code_version"),
        "scalars": scalars, **_worker(cpu_before_s)})
    if task.run_report:
        if mixed:
            from trainsim3d.report.mixed_report import write_mixed_run

            write_mixed_run(folder / "run", run.result.histories, metrics,
                            one_d=run.result.one_d, coupling=run.result.coupling,
                            window=run.result.window, meshes=None, plots=True)
        else:
            from trainsim3d.report.run3d import write_3d_run

            write_3d_run(folder / "run", run.result.histories, metrics, meshes=None,
                         plots=True)


def _worker(cpu_before_s: float) -> dict:
    """Where the run was computed (pid, host) and the process's CPU time before the run
    started (for a worker's first run: what the process spent starting up; about 0 in a
    forked child of a time-limited run)."""
    return {"pid": os.getpid(), "host": socket.gethostname(),
            "worker_cpu_before_s": cpu_before_s}


def compute_into(task: RunTask, folder: Path) -> None:
    """Compute the run and write its files into *folder* (done or failed, with manifest)."""
    cpu_before_s = time.process_time()
    inputs = _inputs(task)
    try:
        if task.fidelity == "1d":
            _compute_1d(task, folder, inputs, cpu_before_s)
        else:
            _compute_3d(task, folder, inputs, cpu_before_s)
        store.finish_manifest(folder, run_id=task.run_id, status="done")
    except Exception as exc:
        for path in folder.iterdir():  # a part-written run: files and the run/ folder
            if path.is_dir():
                shutil.rmtree(path)
            else:
                path.unlink()
        kind, error = _error_text(exc)
        store.write_json(folder / "failure.json", {"run_id": task.run_id, "status": "failed",
                                                   "error": error, "kind": kind})
        store.write_json(folder / "inputs.json", inputs)
        store.finish_manifest(folder, run_id=task.run_id, status="failed")


def _outcome(task: RunTask, status: str, *, started: float, cpu_started: float,
             skipped: bool = False, error: str = "") -> dict:
    if status == "failed" and not error:
        folder = store.runs_dir(Path(task.outdir)) / task.run_id
        try:
            error = store.read_json(folder / "failure.json")["error"]
        except (OSError, ValueError, KeyError):
            error = "failed (no failure record)"
    return {"run_id": task.run_id, "status": status, "error": error, "skipped": skipped,
            "wall_s": time.perf_counter() - started, "cpu_s": time.process_time() - cpu_started,
            "pid": os.getpid()}


_WARM = False


def _warm_up(task: RunTask) -> None:
    """Once per process: solve the run's scenario over one output interval in this process
    (errors ignored: the real run reports them)."""
    global _WARM
    if _WARM or task.fidelity != "1d":  # 3-D runs: no compiled 1-D kernels to share
        return
    _WARM = True
    from trainsim3d.batch.adapter import run_1d

    try:
        run_1d(Path(task.scenario_path), {**task.overrides, "scenario.duration_s": 0.1,
                                          "scenario.output_interval_s": 0.05})
    except Exception:  # noqa: BLE001 - only a warm-up
        pass


def _in_child(task: RunTask, folder: Path, limit_s: float) -> tuple[str, str] | None:
    """Compute in a forked child; return (kind, error) if it timed out or died."""
    _warm_up(task)
    pid = os.fork()
    if pid == 0:  # child: compute, then leave without running the parent's exit handlers
        code = 0
        try:
            compute_into(task, folder)
        except BaseException:  # noqa: BLE001 - anything left is a crash of the child
            code = 3
        os._exit(code)
    deadline = time.monotonic() + limit_s
    delay = 0.002
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "timeout", f"timed out after {limit_s:g} s (run killed)"
        time.sleep(delay)
        delay = min(delay * 1.5, 0.05)
    if os.WIFSIGNALED(status):
        return "crash", f"run process killed by signal {os.WTERMSIG(status)}"
    if os.WEXITSTATUS(status) != 0:
        return "crash", f"run process exited with status {os.WEXITSTATUS(status)}"
    return None


def execute_run(task: RunTask) -> dict:
    """Run one task unless its folder is already whole; return a small outcome dict
    (run_id, status "done"/"failed", error, skipped, wall_s, cpu_s: this process's CPU time
    for it (without a forked child's), pid)."""
    started, cpu_started = time.perf_counter(), time.process_time()
    outdir = Path(task.outdir)
    status = store.run_status(outdir, task.run_id)
    if status == "done":
        return _outcome(task, "done", started=started, cpu_started=cpu_started, skipped=True)
    tmp = store.new_tmp_dir(outdir, task.run_id)
    if task.timeout_s is None:
        compute_into(task, tmp)
    else:
        failure = _in_child(task, tmp, task.timeout_s)
        if failure is not None:
            shutil.rmtree(tmp, ignore_errors=True)
            kind, error = failure
            status = store.write_failure(outdir, task.run_id, error=error, kind=kind,
                                         inputs=_inputs(task))
            return _outcome(task, status, started=started, cpu_started=cpu_started,
                            error=error if status != "done" else "")
    status = store.commit(tmp, outdir, run_id=task.run_id)
    return _outcome(task, status, started=started, cpu_started=cpu_started)

