"""Track profile as the 1-D train sees it, against hand-computed integrals."""

import numpy as np
import pytest

from trainsim3d.longitudinal.profile import profile_from_breakpoints


def _ramp():
    # sin(theta): 0 up to 100 m, rising linearly to 0.01 at 200 m, constant after; a step of
    # curvature 1/500 -> 1/250 at 150 m (repeated breakpoint)
    s = [0.0, 100.0, 150.0, 150.0, 200.0, 1000.0]
    g = [0.0, 0.0, 0.005, 0.005, 0.01, 0.01]
    c = [0.0, 0.0, 0.002, 0.004, 0.004, 0.004]
    return profile_from_breakpoints(s, g, c)


def test_values_means_and_elevation_match_closed_forms():
    p = _ramp()
    assert p.sin_grade_at(125.0) == pytest.approx(0.0025)
    assert p.curvature_at(150.0) == pytest.approx(0.004)  # right of the step
    assert p.curvature_at(149.999) == pytest.approx(0.002, rel=1e-4)
    # mean of a linear ramp over [100, 200]: 0.005; over [140, 160] of the curvature step:
    # (10 m * (0.0016..0.002 mean 0.0018) + 10 m * 0.004) / 20 m
    assert p.sin_grade_at(150.0, half_length_m=50.0) == pytest.approx(0.005)
    assert p.curvature_at(150.0, half_length_m=10.0) == pytest.approx((0.0018 + 0.004) / 2)
    # elevation: integral of the ramp = 0.5 m at 200 m, then 0.01 m per m
    assert p.elevation_m(200.0) == pytest.approx(0.5)
    np.testing.assert_allclose(p.elevation_m(np.array([0.0, 150.0, 600.0])),
                               [0.0, 0.125, 0.5 + 4.0], rtol=1e-12, atol=1e-15)
    # beyond the ends the end values are held
    assert p.elevation_m(-50.0) == pytest.approx(0.0)
    assert p.sin_grade_at(5000.0) == pytest.approx(0.01)
