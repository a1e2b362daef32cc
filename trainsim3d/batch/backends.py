"""Where the runs of a batch execute (one registry, ``BACKENDS``).

* ``serial``: one after the other in the calling process;
* ``processes``: a pool of worker processes (``concurrent.futures``), one per core unless
  ``workers`` says otherwise, that stays up for the whole batch;
* ``dask``: Dask distributed, on a ``LocalCluster`` of ``workers`` single-threaded worker
  processes started on 127.0.0.1, or on a running cluster whose scheduler address
  (``tcp://HOST:PORT``) is given. Workers of a remote cluster must see the output folder at the
  same path (a shared file system) and have trainsim3d installed.

Local workers (the pool's and the LocalCluster's) are forked from one fork server
(multiprocessing's ``forkserver`` start method) that has imported the run path and loaded the
compiled kernels once (:mod:`trainsim3d.batch.preload`), so a worker's start-up costs a fork,
not an interpreter start, the imports and numba's set-up (see :func:`worker_context`). The
fork server is single-threaded, so forking it is safe where forking the caller (threads of a
progress bar, a Dask client) would not be. Each worker takes the caller's environment at the
time the pool starts (the fork server's is that of its own start).

Each backend is a context manager with ``workers`` (how many runs go at once), ``imap(tasks)``
yielding ``(task, outcome or exception)`` as runs finish, and ``cancel()`` for what has not
started.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator

from trainsim3d.batch.execute import RunTask, execute_run
from trainsim3d.errors import InputError, unknown_name_error


PRELOAD = "trainsim3d.batch.preload"


def worker_context(*, preload: tuple[str, ...] = ()):
    """The multiprocessing context local workers are started with: ``forkserver`` with
    :data:`PRELOAD` (and *preload*) imported in the server, which is started here so that its
    warm-up overlaps the caller's set-up; ``spawn`` where there is no fork server.

    The fork server is one per Python process and keeps the preload of its first start."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():  # pragma: no cover
        return multiprocessing.get_context("spawn")
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([*preload, PRELOAD])
    forkserver.ensure_running()
    return context


def adopt_environment(environ: dict) -> None:
    """Pool initializer: the worker's environment becomes *environ* (the caller's)."""
    os.environ.clear()
    os.environ.update(environ)


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class SerialBackend:
    """Runs in the calling process, in order."""

    name = "serial"

    def __init__(self, *, workers: int | None = None, scheduler: str | None = None):
        if scheduler:
            raise InputError("--scheduler goes with --backend dask")
        self.workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def imap(self, tasks: Iterable[RunTask]) -> Iterator[tuple[RunTask, object]]:
        for task in tasks:
            try:
                yield task, execute_run(task)
            except Exception as exc:  # noqa: BLE001 - reported as that run's failure
                yield task, exc

    def cancel(self) -> None:
        return None


class ProcessBackend:
    """A process pool (forked from the warm fork server), one worker per core by default.

    When a worker process dies (killed, out of memory), the pool breaks and every run still in
    it fails with ``BrokenProcessPool``; those runs are given to a new pool, at most
    ``MAX_RESTARTS`` times per batch. Runs that had finished are in the store and are skipped
    there, not recomputed.
    """

    name = "processes"
    MAX_RESTARTS = 3

    def __init__(self, *, workers: int | None = None, scheduler: str | None = None):
        if scheduler:
            raise InputError("--scheduler goes with --backend dask")
        self.workers = workers or cores()
        self._pool = None
        self._futures: dict = {}
        self.restarts = 0

    def _new_pool(self):
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=self.workers, mp_context=worker_context(),
                                   initializer=adopt_environment,
                                   initargs=(dict(os.environ),))

    def __enter__(self):
        self._pool = self._new_pool()
        return self

    def __exit__(self, *exc):
        self._pool.shutdown(wait=True, cancel_futures=True)
        return False

    def imap(self, tasks: Iterable[RunTask]) -> Iterator[tuple[RunTask, object]]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        pending = list(tasks)
        while pending:
            self._futures = {self._pool.submit(execute_run, task): task for task in pending}
            broken = []
            for future in as_completed(self._futures):
                exc = future.exception() if not future.cancelled() else None
                if future.cancelled():
                    continue
                if isinstance(exc, BrokenProcessPool) and self.restarts < self.MAX_RESTARTS:
                    broken.append(self._futures[future])
                    continue
                yield self._futures[future], exc if exc is not None else future.result()
            pending = broken
            if pending:
                self.restarts += 1
                self._pool.shutdown(wait=True, cancel_futures=True)
                self._pool = self._new_pool()

    def cancel(self) -> None:
        for future in self._futures:
            future.cancel()


class DaskBackend:
    """Dask distributed: a LocalCluster on loopback, or the cluster at ``scheduler``."""

    name = "dask"

    def __init__(self, *, workers: int | None = None, scheduler: str | None = None):
        self.scheduler = scheduler
        self.workers = workers or cores()
        self._cluster = None
        self._client = None
        self._config = None
        self._futures: list = []

    def __enter__(self):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - a dependency in pyproject
            raise InputError(f"--backend dask needs dask[distributed]: {exc}") from None
        if self.scheduler:
            try:
                self._client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise InputError(f"--scheduler {self.scheduler}: cannot connect ({exc})") from None
            self._client.wait_for_workers(1, timeout=60)
            self.workers = sum(w.get("nthreads", 1)
                               for w in self._client.scheduler_info()["workers"].values())
        else:
            import dask

            # the nannies start their workers from the warm fork server (worker_context)
            worker_context(preload=("distributed",))
            self._config = dask.config.set({"distributed.worker.multiprocessing-method":
                                            "forkserver"})
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                         processes=True, host="127.0.0.1",
                                         dashboard_address=None, env=dict(os.environ))
            self._client = Client(self._cluster)
        return self

    def __exit__(self, *exc):
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        if self._config is not None:
            self._config.__exit__(None, None, None)
        return False

    def imap(self, tasks: Iterable[RunTask]) -> Iterator[tuple[RunTask, object]]:
        from distributed import as_completed

        tasks = list(tasks)
        if not tasks:
            return
        self._futures = self._client.map(execute_run, tasks, pure=False,
                                         key=[f"trainsim3d-run-{t.run_id}-{os.getpid()}"
                                              for t in tasks])
        by_key = {f.key: t for f, t in zip(self._futures, tasks)}
        for future in as_completed(self._futures):
            task = by_key[future.key]
            try:
                yield task, future.result()
            except Exception as exc:  # noqa: BLE001 - the run's (or its worker's) failure
                yield task, exc

    def cancel(self) -> None:
        if self._futures:
            self._client.cancel(self._futures)


BACKENDS = {"serial": SerialBackend, "processes": ProcessBackend, "dask": DaskBackend}


def open_backend(name: str, *, workers: int | None = None, scheduler: str | None = None):
    """The backend registered as *name* (not yet entered)."""
    if name not in BACKENDS:
        raise unknown_name_error("backend", name, BACKENDS, where="--backend")
    if workers is not None and workers < 1:
        raise InputError(f"--workers: expected an integer >= 1, got {workers}")
    return BACKENDS[name](workers=workers, scheduler=scheduler)
