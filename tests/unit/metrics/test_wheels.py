"""Per-wheel maxima from constructed histories with known extremes."""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.metrics.wheels import wheel_columns, wheel_maxima


def _histories():
    t = np.linspace(0.0, 1.0, 101)
    return {
        "time_s": t,
        "v1_ws1_left_Q_kN": 100.0 + 20.0 * np.sin(2 * np.pi * t),   # max 120 kN
        "v1_ws1_right_Q_kN": 100.0 - 20.0 * np.sin(2 * np.pi * t),
        "v1_ws1_left_Y_kN": np.full_like(t, 5.0),
        "v1_ws1_right_Y_kN": 40.0 * t,                              # flange on the right rail
    }


def test_maxima_of_constructed_histories():
    h = _histories()
    d = 20.0 * h["time_s"]  # 20 m/s
    left, right = wheel_maxima(h, distance_m=d, outer_side="right")
    assert (left["side"], right["side"]) == ("left", "right")
    assert right["outer"] is True and left["outer"] is False
    assert left["max_Q_kN"] == pytest.approx(120.0)
    assert right["max_Y_kN"] == pytest.approx(40.0)
    # right wheel: Y/Q = 40 t / (100 - 20 sin 2 pi t): largest at t = 1, 0.4
    assert right["max_derailment_coefficient"] == pytest.approx(0.4)
    # left wheel: rail pushes it left (+5 kN), so its climbing ratio is negative
    assert left["max_derailment_coefficient"] < 0.0
    # unloading: (Qbar - Q)/Qbar with Qbar = 100 kN: 20 % at the trough
    assert right["max_unloading_rate"] == pytest.approx(0.2, abs=1e-3)
    # 2 m window at 20 m/s = 0.1 s = 11 samples: the mean of a rising ramp near t=1 is lower
    assert right["max_derailment_coefficient_2m"] < right["max_derailment_coefficient"]


def test_incomplete_wheel_is_named():
    h = _histories()
    del h["v1_ws1_left_Y_kN"]
    with pytest.raises(InputError, match="v1_ws1_left has only a Q column"):
        wheel_columns(h)


def test_50ms_mean_of_a_single_sample_spike_and_its_absence_on_a_coarse_record():
    # 5 ms samples, Q 100 kN on both wheels, the right wheel's Y/Q 0.1 everywhere but one
    # sample of 0.9: a centred 50 ms window at 5 ms holds 11 samples, so its largest mean is
    # (10 x 0.1 + 0.9) / 11 (closed form), far below the raw 0.9
    t = np.arange(0.0, 0.5 + 1e-12, 0.005)
    y = np.full_like(t, 10.0)
    y[50] = 90.0
    h = {"time_s": t, "v1_ws1_left_Q_kN": np.full_like(t, 100.0),
         "v1_ws1_right_Q_kN": np.full_like(t, 100.0), "v1_ws1_left_Y_kN": np.full_like(t, 5.0),
         "v1_ws1_right_Y_kN": y}
    right = wheel_maxima(h)[1]
    assert right["max_derailment_coefficient"] == pytest.approx(0.9)
    assert right["max_derailment_coefficient_50ms"] == pytest.approx((10 * 0.1 + 0.9) / 11)
    # sampled every 0.1 s a 50 ms window holds one sample: the metric is not given
    coarse = {k: v[::20] for k, v in h.items()}
    assert "max_derailment_coefficient_50ms" not in wheel_maxima(coarse)[1]
