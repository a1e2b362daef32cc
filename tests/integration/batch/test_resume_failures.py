"""Resuming a killed batch and recording failed runs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from trainsim3d.batch import load_batch, run_batch, store
from trainsim3d.cli import main

from .helpers import ROOT, TWENTY, write_batch, write_failing_batch


def _done_ids(outdir) -> set[str]:
    root = store.runs_dir(outdir)
    if not root.is_dir():
        return set()
    return {p.name for p in root.iterdir() if not p.name.startswith(".")
            and store.folder_status(p) == "done"}


def test_killed_batch_resumes_without_recomputing(tmp_path):
    # 20 runs of 40 s simulated (about 0.1-0.2 s each, serially): long enough to kill half-way
    batch = write_batch(tmp_path / "b.toml", vary=TWENTY, fixed='"scenario.duration_s" = 40.0')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "trainsim3d", "batch", str(batch), "-o",
                             str(out), "--backend", "serial", "--no-progress", "--no-report"],
                            cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(_done_ids(out)) < 5 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _done_ids(out)
    assert 5 <= len(before) < 20, f"not killed half-way: {len(before)} runs done"
    stamps = {r: os.stat(out / "runs" / r / "metrics.json").st_mtime_ns for r in before}
    outcome = run_batch(load_batch(batch), out, backend="serial", progress=False,
                        run_report=False)
    # finished runs were skipped, the others computed: nothing twice, nothing missing
    assert outcome.skipped == len(before)
    assert outcome.computed == 20 - len(before) and not outcome.failed
    assert all(os.stat(out / "runs" / r / "metrics.json").st_mtime_ns == stamps[r]
               for r in before)
    rows = store.read_index(out)
    ids = [row["run_id"] for row in rows]
    assert len(ids) == 20 == len(set(ids)) and all(row["status"] == "done" for row in rows)
    assert all(row["current"] for row in rows)
    assert {r.run_id for r in load_batch(batch).runs()} == set(ids)
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]
    # a third pass computes nothing
    again = run_batch(load_batch(batch), out, backend="serial", progress=False)
    assert again.computed == 0 and again.skipped == 20


@pytest.fixture()
def failing_batch(tmp_path):
    return write_failing_batch(tmp_path / "f.toml")


def test_failed_runs_are_recorded_and_the_batch_goes_on(failing_batch, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["batch", str(failing_batch), "-o", str(out), "--backend", "serial",
                   "--timeout-s", "1.0", "--no-progress"])
    assert status == 1  # some runs failed: non-zero at the end, after all runs
    rows = {(r["scenario.duration_s"], r["vehicles.hxd2.vehicle.mass_kg"]): r
            for r in store.read_index(out)}
    assert len(rows) == 6
    assert rows[(4.0, 126000.0)]["status"] == "done"
    assert "diverged" in rows[(4.0, 500.0)]["error"]
    assert "mass_kg" in rows[(4.0, -1.0)]["error"] and "out of range" in rows[(4.0, -1.0)]["error"]
    assert "timed out after 1 s" in rows[(400.0, 126000.0)]["error"]
    assert all(r["status"] == "failed" for k, r in rows.items() if k != (4.0, 126000.0))
    kinds = {store.read_json(out / "runs" / r["run_id"] / "failure.json")["kind"]
             for r in rows.values() if r["status"] == "failed"}
    assert kinds == {"diverged", "input", "timeout"}
    err = capsys.readouterr().err
    assert "5 run(s) failed" in err
    assert (out / "report.html").is_file()


def test_fail_fast_stops_at_the_first_failure(failing_batch, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["batch", str(failing_batch), "-o", str(out), "--backend", "serial",
                   "--fail-fast", "--no-progress", "--no-report", "--timeout-s", "1.0"])
    assert status == 1
    rows = store.read_index(out)
    # grid order: the first run (4 s, 500 kg) diverges and stops the batch
    assert len(rows) < 6 and sum(r["status"] == "failed" for r in rows) == 1
    captured = capsys.readouterr()
    assert "6 runs, 0 done" in captured.out and "--fail-fast" in captured.err



def test_killed_pool_worker_loses_nothing(tmp_path):
    """SIGKILL one process-pool worker half-way: its run and the pool's queue go to a new
    pool, finished runs stay, every run ends done once."""
    import threading

    batch = write_batch(tmp_path / "b.toml", vary=TWENTY, fixed='"scenario.duration_s" = 40.0')
    out = tmp_path / "out"
    killed = {}

    def kill_a_worker():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            done = _done_ids(out)
            if len(done) >= 3:
                pid = store.read_json(out / "runs" / sorted(done)[0] / "metrics.json")["pid"]
                killed["done_before"] = len(done)
                os.kill(pid, signal.SIGKILL)
                killed["pid"] = pid
                return
            time.sleep(0.01)

    watcher = threading.Thread(target=kill_a_worker)
    watcher.start()
    outcome = run_batch(load_batch(batch), out, backend="processes", workers=2,
                        progress=False, run_report=False)
    watcher.join()
    assert "pid" in killed and killed["done_before"] < 20
    assert outcome.total == 20 and not outcome.failed, outcome.failed
    rows = store.read_index(out)
    assert len(rows) == 20 == len({r["run_id"] for r in rows})
    assert all(r["status"] == "done" for r in rows)
    # the runs after the kill were computed by other processes than the killed one
    pids = {store.read_json(out / "runs" / r["run_id"] / "metrics.json")["pid"] for r in rows}
    assert len(pids) >= 3  # two first workers and at least one of the new pool
