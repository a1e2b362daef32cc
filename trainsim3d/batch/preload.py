"""What a batch worker needs in memory before its first run, loaded once per batch in the
fork server that the process pool (and a Dask ``LocalCluster``) fork their workers from.

Importing this module imports the run path of a worker (:mod:`trainsim3d.batch.execute`, the
scenario loader, the 1-D solver, numba) and solves a shipped 1-D scenario over 0.1 s, which
loads every compiled 1-D kernel from numba's on-disk cache. A worker forked from a process
that did this starts with all of it in its memory: measured on this machine, a spawned worker
spent about 1 s of CPU importing and 0.6 s loading the kernels (numba's first-use set-up of its
CPU target) before its first run; a forked one spends neither.

Nothing fails here: a warm-up that raises leaves the worker to load what it needs itself (a
fork server whose preload raised would take the whole pool down).
"""

from __future__ import annotations

WARM_SCENARIO = "short_braking_7"
"""A shipped 1-D scenario (HXD2 + 6 C80): any 1-D run calls the same kernels."""


def warm_kernels() -> bool:
    """Solve :data:`WARM_SCENARIO` over 0.1 s in this process; True if it ran."""
    try:
        from trainsim3d.batch import execute  # noqa: F401 - the worker's imports
        from trainsim3d.scenario import find_scenario_file, run_scenario

        run_scenario(find_scenario_file(WARM_SCENARIO), plots=False,
                     overrides={"scenario.duration_s": 0.1, "scenario.output_interval_s": 0.05})
        import pyarrow.parquet  # noqa: F401 - the store's writer of time histories
        return True
    except Exception:  # noqa: BLE001 - only a warm-up (see the module docstring)
        return False


WARMED = warm_kernels()
