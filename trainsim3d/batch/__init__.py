"""Scenario batches: batch files expanded into concrete runs (:mod:`.spec`), executed on a
backend (:mod:`.backends`), stored run by run (:mod:`.store`), with exceedance statistics
(:mod:`.stats`). Nothing in the physics packages imports this package."""

from trainsim3d.batch.runner import BatchOutcome, run_batch
from trainsim3d.batch.spec import BatchSpec, Limit, RunSpec, load_batch

__all__ = ["BatchOutcome", "BatchSpec", "Limit", "RunSpec", "load_batch", "run_batch"]
