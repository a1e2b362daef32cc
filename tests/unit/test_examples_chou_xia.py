"""Fast, reduced run of examples/chou_xia_sampling_damping.py: the direction of the two
findings of CHOU_XIA_2007 (sections 3.5-3.6) on the sample measured run.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_PATH = Path(__file__).resolve().parents[2] / "examples" / "chou_xia_sampling_damping.py"
_spec = importlib.util.spec_from_file_location("chou_xia_example", _PATH)
ex = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ex)

DURATION_S = 60.0
SAMPLING_DURATION_S = 120.0  # includes the notch change at km 13.02 (t ~ 65 s)


def test_sampling_time_hurts_force_more_than_speed():
    run = ex.load_measured_run(ex.SAMPLE)
    model, events = ex.build_replay_model(run, [ex.OFFSET])
    rows = ex.sampling_study(model, events, ex._start(run), duration_s=SAMPLING_DURATION_S,
                             coupler=run.coupler_a - 1, sampling=(0.1, 1.0))
    (_, _, f01, _, rv01, rf01), (_, _, f1, _, rv1, rf1) = rows
    # the force error grows with the sampling time (measured over 120 s: 55 -> 134 kN RMS)
    assert f1 > 1.3 * f01
    # relative to each signal's RMS, the force suffers far more than the speed ("velocity
    # change is a slow dynamic"): measured 25 % vs 1.0 % at 1 s (ratio 25), required 3
    assert rf1 > 3.0 * rv1


def test_damping_below_one_percent_of_k_makes_forces_jitter():
    run = ex.load_measured_run(ex.SAMPLE)
    rows = {frac: rms for frac, rms, _, _ in ex.damping_study(run, ex._start(run),
                                                               duration_s=DURATION_S)}
    # below 0.01 k the high-pass in-train force is several times larger (measured ~6x and
    # ~4x at 120 s); at and above 0.01 k it is small and about the same (robust)
    assert rows[0.0] > 3.0 * rows[1e-2]
    assert rows[1e-4] > 2.0 * rows[1e-2]
    assert 0.5 * rows[1e-2] < rows[1.0] < 1.5 * rows[1e-2]


def test_discrete_time_model_sampling_finding():
    """CHOU_XIA_2007 section 3.5 with a discrete-time model advanced once per t_s: the speed is
    insensitive to t_s, the in-train force is not, and 1 s departs from the record far more
    than 0.5 s does. Against the record, not against the model itself.

    References
    ----------
    CHOU_XIA_2007
    """
    run = ex.load_measured_run(ex.SAMPLE)
    model, events = ex.build_replay_model(run, [ex.OFFSET])
    rows, engine = ex.discrete_sampling_study(run, model, events, ex._start(run),
                                              duration_s=300.0)
    (_, _, v01, f01, j01, _), (_, _, v05, f05, j05, _), (_, _, v1, f1, j1, _) = rows
    # speed: every t_s tracks the record within 1 km/h (the naive replay misses by ~11 km/h;
    # measured 0.40 / 0.44 / 0.53 km/h over 300 s, 0.34 / 0.36 / 0.42 over 600 s)
    assert max(v01, v05, v1) < 1.0
    assert max(v01, v05, v1) - min(v01, v05, v1) < 0.3
    # force: the error and the jitter grow with t_s, and the step from 0.5 s to 1 s costs more
    # than the five-fold step from 0.1 s to 0.5 s (measured over 300 s: 52 / 72 / 124 kN RMSE,
    # jitter 15 / 24 / 65 kN; over 600 s 39 / 54 / 92 kN): "1 s too coarse"
    assert f01 < f05 < f1 and j01 < j05 < j1
    assert f1 - f05 > f05 - f01
    assert f1 > 1.8 * f01
    # at 0.1 s the discrete-time model is close to the engine's own replay (39.8 kN over 300 s)
    assert f01 < 1.5 * engine[1]
