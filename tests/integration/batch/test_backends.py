"""A batch of 20 short 1-D runs is bit-identical serially, on the process pool, on a Dask
LocalCluster and on a Dask scheduler + worker started here as separate processes; failed runs
are recorded alike on the cluster."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys

import pytest

from trainsim3d.batch import load_batch, run_batch, store

from .helpers import (TWENTY, assert_bit_identical, run_arrays, write_batch,
                      write_failing_batch)


@pytest.fixture(scope="module")
def twenty(tmp_path_factory):
    root = tmp_path_factory.mktemp("twenty")
    spec = load_batch(write_batch(root / "twenty.toml", vary=TWENTY))
    serial = root / "serial"
    outcome = run_batch(spec, serial, backend="serial", progress=False, run_report=False)
    assert outcome.total == 20 and outcome.computed == 20 and not outcome.failed
    return spec, root, run_arrays(serial)


def test_twenty_runs_serial_processes_localcluster_bit_identical(twenty):
    spec, root, reference = twenty
    # the runs differ from each other (the overrides reach the solver)
    assert len({s["final_speed_kmh"] for s, _ in reference.values()}) == 20
    for backend in ("processes", "dask"):
        out = root / backend
        outcome = run_batch(spec, out, backend=backend, workers=2, progress=False,
                            run_report=False)
        assert outcome.computed == 20 and not outcome.failed, outcome.failed
        assert_bit_identical(reference, run_arrays(out))
        assert len(store.read_index(out)) == 20


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_dask_scheduler_and_worker_processes(twenty, tmp_path):
    spec, _, reference = twenty
    port = _free_port()
    bindir = os.path.dirname(sys.executable)
    dask = os.path.join(bindir, "dask")
    common = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                  str(port), "--no-dashboard"], **common)
    worker = None
    try:
        address = f"tcp://127.0.0.1:{port}"
        worker = subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads",
                                   "1", "--no-dashboard", "--host", "127.0.0.1"], **common)
        out = tmp_path / "cluster"
        outcome = run_batch(spec, out, backend="dask", scheduler=address, progress=False,
                            run_report=False)
        assert outcome.computed == 20 and not outcome.failed, outcome.failed
        assert_bit_identical(reference, run_arrays(out))
        # the runs were computed in the worker processes, not in this one
        pids = {store.read_json(out / "runs" / r / "metrics.json").get("pid")
                for r in reference}
        assert os.getpid() not in pids
        # failed runs (diverged, bad input, over the time limit in a Dask worker thread) are
        # recorded as they are serially
        failing = load_batch(write_failing_batch(tmp_path / "failing.toml"))
        records = {}
        for name, kwargs in (("serial", {"backend": "serial"}),
                             ("cluster", {"backend": "dask", "scheduler": address})):
            out = tmp_path / f"failing-{name}"
            outcome = run_batch(failing, out, timeout_s=1.0, progress=False, run_report=False,
                                **kwargs)
            assert outcome.total == 6 and len(outcome.failed) == 5
            records[name] = {r["run_id"]: (r["status"], r["error"])
                             for r in store.read_index(out)}
        assert records["serial"] == records["cluster"]
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                _stop(proc)
    assert scheduler.poll() is not None and worker.poll() is not None


def test_pool_workers_start_warm_from_the_fork_server(tmp_path):
    """A pool worker is forked from the fork server that imported the run path and loaded the
    compiled kernels: its CPU time before its first run is a fraction of what a spawned
    interpreter spent on imports and numba's set-up (about 2 CPU s, measured before)."""
    spec = load_batch(write_batch(tmp_path / "b.toml", vary='"scenario.start_speed_kmh" = '
                                  '[40.0, 50.0, 60.0, 70.0]',
                                  fixed='"scenario.duration_s" = 2.0'))
    out = tmp_path / "out"
    outcome = run_batch(spec, out, backend="processes", workers=2, progress=False,
                        run_report=False)
    assert outcome.done == 4
    metrics = [store.read_json(p / "metrics.json") for p in store.runs_dir(out).iterdir()]
    first = {}
    for m in metrics:
        first[m["pid"]] = min(first.get(m["pid"], 1e9), m["worker_cpu_before_s"])
    assert os.getpid() not in first
    # CPU seconds, not wall: the machine's load does not enter
    assert all(cpu < 0.3 for cpu in first.values()), first
