"""Wheel-rail indices against closed forms and hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.metrics import (derailment_coefficient, nadal_limit, prudhomme_limit_n,
                                sliding_mean_distance, sliding_mean_time, traction_ratio,
                                unloading_rate, wear_number_n, wear_power_w,
                                wheelset_lateral_force_n)


def test_nadal_limit_published_values():
    """(tan 70 deg - mu)/(1 + mu tan 70 deg): 1.342 at mu 0.3 and 1.200 at mu 0.36 (derived)."""
    g = math.radians(70.0)
    assert nadal_limit(g, 0.3) == pytest.approx(1.342, abs=5e-4)
    assert nadal_limit(g, 0.36) == pytest.approx(1.200, abs=5e-4)
    # frictionless flange: the limit is the flange slope itself
    assert nadal_limit(g, 0.0) == pytest.approx(math.tan(g))
    with pytest.raises(InputError, match="flange angle"):
        nadal_limit(math.radians(95.0), 0.3)


def test_derailment_coefficient_signs_and_lifted_wheel():
    y = np.array([-30e3, 30e3, -60e3])
    q = np.array([100e3, 100e3, 500.0])
    assert derailment_coefficient(y, q)[:2] == pytest.approx([0.3, 0.3])
    left = derailment_coefficient(y, q, side="left")
    right = derailment_coefficient(y, q, side="right")
    assert left[:2] == pytest.approx([0.3, -0.3])  # rail pushes the left flange to the right
    assert right[:2] == pytest.approx([-0.3, 0.3])
    assert np.isinf(left[2]) and np.isinf(right[2])  # lifted wheel flagged
    with pytest.raises(InputError, match="not finite"):
        derailment_coefficient([float("nan")], [1e5])


def test_sliding_mean_of_a_short_peak_over_2_m():
    """A 0.5 m long Y/Q peak (50 samples) of 1.0 on a 0.2 base, sampled every 0.01 m: the 2 m
    window holds 201 samples (both edges inclusive), so the mean at the peak is exactly
    0.2 + 0.8 * 50/201 (about 0.4, the continuous value 0.2 + 0.8 * 0.5/2)."""
    d = np.arange(0.0, 10.0, 0.01)
    v = np.where((d >= 4.75) & (d < 5.25), 1.0, 0.2)
    m = sliding_mean_distance(v, d, window_m=2.0)
    assert m.max() == pytest.approx(0.2 + 0.8 * 50 / 201, abs=1e-12)
    # a linear ramp's centred mean is the ramp itself away from the ends (symmetric window)
    ramp = sliding_mean_distance(3.0 * d, d, window_m=2.0)
    assert ramp[200:800] == pytest.approx(3.0 * d[200:800], abs=1e-9)
    with pytest.raises(InputError, match="must not decrease"):
        sliding_mean_distance(v, d[::-1])


def test_sliding_mean_time_50_ms_and_infinite_samples():
    t = np.arange(0.0, 1.0, 1e-3)
    v = np.sin(2 * math.pi * 5.0 * t)
    m = sliding_mean_time(v, t, window_s=0.05)
    # mean of n = 51 equally spaced samples (50 ms window, 1 ms step, edges inclusive) of a
    # sine centred on t: sin(wt) * sin(n w h / 2) / (n sin(w h / 2)) (Dirichlet kernel)
    n, omega, h = 51, 2 * math.pi * 5.0, 1e-3
    gain = math.sin(n * omega * h / 2) / (n * math.sin(omega * h / 2))
    assert m[100:900] == pytest.approx(gain * v[100:900], abs=1e-12)
    v2 = v.copy()
    v2[500] = np.inf
    assert np.isinf(sliding_mean_time(v2, t)[490:511]).all()


def test_unloading_rate_and_lateral_force():
    assert unloading_rate(60e3, 100e3) == pytest.approx(0.25)  # mean 80 kN, 20 kN unloaded
    assert unloading_rate(50e3, static_load_n=125e3) == pytest.approx(0.6)
    with pytest.raises(InputError, match="other wheel"):
        unloading_rate(50e3)
    assert wheelset_lateral_force_n(-40e3, 15e3) == pytest.approx(-25e3)


def test_prudhomme_limit_for_a_25_t_axle():
    """0.85 (10 + 245.25/3) kN = 77.99 kN for a 25 t axle (P = 25 000 * 9.81 N)."""
    assert prudhomme_limit_n(25e3 * 9.81) == pytest.approx(0.85 * (10e3 + 25e3 * 9.81 / 3))
    assert prudhomme_limit_n(25e3 * 9.81) == pytest.approx(77.99e3, abs=10.0)


def test_wear_number_power_and_traction_ratio():
    tn = wear_number_n(10e3, 0.002, -5e3, -0.001)
    assert tn == pytest.approx(25.0)
    assert wear_power_w(tn, 20.0) == pytest.approx(500.0)
    assert traction_ratio(3e3, 4e3, 50e3) == pytest.approx(0.1)
    assert np.isinf(traction_ratio(3e3, 4e3, 0.0))
