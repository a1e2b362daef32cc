"""Exceedance statistics of a sampled batch: the probability that a metric exceeds a
criterion's limit, its exact (Clopper-Pearson) confidence interval, how the estimate converges
with the number of runs, and the stopping rule.

With k exceedances in n independent runs, the two-sided interval at confidence 1 - a is

    lower = B^-1(a/2; k, n - k + 1)        (0 when k = 0)
    upper = B^-1(1 - a/2; k + 1, n - k)    (1 when k = n)

with B^-1 the inverse of the regularised incomplete beta function (the beta distribution's
quantile). Its coverage is at least 1 - a for every true probability (it is the inversion of
two one-sided exact binomial tests), which :func:`exact_coverage` computes.

The stopping rule runs rounds of samples until every interval is narrower than the target
width or the budget is spent. Deciding n from the data in this way leaves the interval's
coverage close to, but not exactly at, its fixed-n value; use a fixed count (no target width)
where the exact guarantee matters.

References
----------
CLOPPER_PEARSON_1934
"""

from __future__ import annotations

import numpy as np

from trainsim3d.errors import InputError


def clopper_pearson(k: int, n: int, *, confidence: float = 0.95) -> tuple[float, float]:
    """Exact two-sided interval (lower, upper) of a binomial probability from k of n."""
    if not (isinstance(n, (int, np.integer)) and n >= 1 and 0 <= k <= n):
        raise InputError(f"clopper_pearson: expected 0 <= k <= n and n >= 1, got k={k}, n={n}")
    if not 0.0 < confidence < 1.0:
        raise InputError(f"clopper_pearson: confidence must be in (0, 1), got {confidence}")
    from scipy import stats as sps  # here, not at import: batch workers never need it

    alpha = 1.0 - confidence
    lower = 0.0 if k == 0 else float(sps.beta.ppf(alpha / 2.0, k, n - k + 1))
    upper = 1.0 if k == n else float(sps.beta.ppf(1.0 - alpha / 2.0, k + 1, n - k))
    return lower, upper


def exceedance(exceeded: np.ndarray, *, confidence: float = 0.95) -> dict:
    """Estimate and interval from a boolean array (True: the run exceeded the limit)."""
    exceeded = np.asarray(exceeded, dtype=bool)
    n, k = int(exceeded.size), int(exceeded.sum())
    if n == 0:
        return {"n": 0, "k": 0, "probability": None, "lower": 0.0, "upper": 1.0, "width": 1.0,
                "confidence": confidence}
    lower, upper = clopper_pearson(k, n, confidence=confidence)
    return {"n": n, "k": k, "probability": k / n, "lower": lower, "upper": upper,
            "width": upper - lower, "confidence": confidence}


def convergence(exceeded: np.ndarray, *, confidence: float = 0.95,
                counts: list[int] | None = None) -> list[dict]:
    """The estimate and interval after the first n runs, for each n in *counts* (default
    every n from 1 to all); runs are taken in the order given (the sample order)."""
    exceeded = np.asarray(exceeded, dtype=bool)
    counts = counts if counts is not None else list(range(1, exceeded.size + 1))
    return [exceedance(exceeded[:n], confidence=confidence) for n in counts]


def interval_narrow_enough(estimate: dict, *, target_width: float | None) -> bool:
    """Stopping test of one metric/limit pair: the interval is narrower than asked."""
    return target_width is None or (estimate["n"] > 0 and estimate["width"] <= target_width)


def exact_coverage(probability: float, n: int, *, confidence: float = 0.95) -> float:
    """Probability that the Clopper-Pearson interval from n runs contains *probability*:
    sum over k of the binomial pmf of k for which lower(k) <= p <= upper(k)."""
    from scipy import stats as sps

    ks = np.arange(n + 1)
    covered = np.array([lo <= probability <= hi for lo, hi in
                        (clopper_pearson(int(k), n, confidence=confidence) for k in ks)])
    return float(np.sum(sps.binom.pmf(ks, n, probability)[covered]))


def metric_distribution(values: np.ndarray) -> dict:
    """Summary of a metric over the runs: count, mean, std, min, quantiles, max."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"n": 0}
    q = np.quantile(values, [0.05, 0.5, 0.95])
    return {"n": int(values.size), "mean": float(values.mean()),
            "std": float(values.std(ddof=1)) if values.size > 1 else 0.0,
            "min": float(values.min()), "p05": float(q[0]), "median": float(q[1]),
            "p95": float(q[2]), "max": float(values.max())}


def batch_statistics(rows: list[dict], limits, *, confidence: float,
                     sample_order: dict[str, int] | None = None) -> list[dict]:
    """For each limit: the metric's distribution over the finished runs, the exceedance
    estimate with its interval, and its convergence with n (runs in sample order)."""
    done = [r for r in rows if r.get("status") == "done"]
    if sample_order:
        done.sort(key=lambda r: sample_order.get(r["run_id"], 1 << 62))
    failed = sum(1 for r in rows if r.get("status") == "failed")
    out = []
    for limit in limits:
        values = np.array([r.get(limit.metric, np.nan) for r in done], dtype=float)
        finite = np.isfinite(values)
        exceeded = limit.exceeded(values[finite])
        out.append({"metric": limit.metric, "limit": limit.value, "direction": limit.direction,
                    "source": limit.source, "failed_runs_excluded": failed,
                    "runs_without_metric": int((~finite).sum()),
                    "distribution": metric_distribution(values),
                    "exceedance": exceedance(exceeded, confidence=confidence),
                    "convergence": convergence(exceeded, confidence=confidence)})
    return out
