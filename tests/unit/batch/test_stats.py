"""Exceedance statistics against closed forms and the exact binomial coverage."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from trainsim3d.batch import Limit, load_batch
from trainsim3d.batch.stats import (clopper_pearson, convergence, exact_coverage, exceedance,
                                    interval_narrow_enough)
from trainsim3d.errors import InputError

ROOT = Path(__file__).resolve().parents[3]


def test_clopper_pearson_closed_forms():
    # k = 0 and k = n have closed forms: upper = 1 - (a/2)^(1/n), lower = (a/2)^(1/n)
    n, a = 30, 0.05
    assert clopper_pearson(0, n, confidence=1 - a) == pytest.approx((0.0, 1 - (a / 2) ** (1 / n)),
                                                                    rel=1e-12)
    assert clopper_pearson(n, n, confidence=1 - a) == pytest.approx(((a / 2) ** (1 / n), 1.0),
                                                                    rel=1e-12)
    # interior k: each bound is where the one-sided binomial tail equals a/2
    lo, hi = clopper_pearson(7, n, confidence=1 - a)
    assert sps.binom.sf(6, n, lo) == pytest.approx(a / 2, rel=1e-9)   # P(X >= 7 | lo)
    assert sps.binom.cdf(7, n, hi) == pytest.approx(a / 2, rel=1e-9)  # P(X <= 7 | hi)
    with pytest.raises(InputError, match="0 <= k <= n"):
        clopper_pearson(5, 3)


def test_exact_coverage_is_at_least_nominal():
    # the interval is exact (conservative): its coverage is >= 95 % for every p
    for p in (0.01, 0.05, 0.2, 0.5, 0.77):
        assert exact_coverage(p, 40) >= 0.95


def test_convergence_and_stopping_rule():
    exceeded = np.arange(400) % 10 == 0  # p = 0.1 exactly in every block of 10
    steps = convergence(exceeded, counts=[10, 100, 400])
    widths = [s["width"] for s in steps]
    assert widths[0] > widths[1] > widths[2]
    assert steps[-1]["probability"] == pytest.approx(0.1)
    # the width shrinks like 1/sqrt(n): 2 * 1.96 * sqrt(p (1 - p) / n) = 0.059 at n = 400;
    # Clopper-Pearson is a little wider than the normal approximation (within 20 % here)
    assert widths[2] == pytest.approx(2 * 1.96 * np.sqrt(0.09 / 400), rel=0.2)
    assert interval_narrow_enough(steps[2], target_width=0.07)
    assert not interval_narrow_enough(steps[1], target_width=0.07)


def test_sampled_exceedance_recovered_within_its_interval(tmp_path):
    """A synthetic metric with a known distribution: the batch's sampled value itself.

    Each of 300 batches (seeds 0..299) draws n = 50 samples of the start speed from
    N(60, 2) km/h through the batch file's [sample] machinery; the metric exceeds 62 km/h with
    p = 1 - Phi(1) = 0.1587. The 95 % Clopper-Pearson interval must contain p in at least 95 %
    of the batches. The exact coverage for n = 50 at this p is computed from the binomial
    distribution (>= 0.95 by construction); the observed fraction of 300 batches is a binomial
    sample of it: it must agree with the exact value within 3 standard errors."""
    p_true = float(sps.norm.sf(1.0))
    n, batches = 50, 300
    exact = exact_coverage(p_true, n)
    assert exact >= 0.95
    limit = Limit(metric="scenario.start_speed_kmh", value=62.0)
    template = (f'[meta]\nname = "synthetic"\n[batch]\nscenario = '
                f'"{ROOT / "scenarios" / "short_braking_7.toml"}"\n[sample]\ncount = {n}\n'
                'seed = SEED\n"scenario.start_speed_kmh" = '
                '{distribution = "normal", mean = 60.0, std = 2.0}\n')
    path = tmp_path / "s.toml"
    path.write_text(template.replace("SEED", "0"))
    spec = load_batch(path)
    # the expansion draws its runs' values with spec.sample (checked here on the first batch)
    assert [r.varied for r in spec.runs()] == [spec.sample(i) for i in range(n)]
    covered = 0
    for seed in range(batches):
        batch = replace(spec, sample_seed=seed)
        values = [batch.sample(i)[limit.metric] for i in range(n)]
        estimate = exceedance(limit.exceeded(values))
        covered += estimate["lower"] <= p_true <= estimate["upper"]
    observed = covered / batches
    standard_error = np.sqrt(exact * (1 - exact) / batches)
    # the observed coverage is a binomial sample of the exact one (3 standard errors), and
    # (seeded, so deterministic) at least the nominal 95 %
    assert abs(observed - exact) <= 3 * standard_error, (observed, exact)
    assert observed >= 0.95, (observed, exact)
