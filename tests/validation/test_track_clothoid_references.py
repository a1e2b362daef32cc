"""Route geometry against the published formulas: the standard clothoid series and TRAIN_TRACK_2016
§4.4.

References
----------
TRAIN_TRACK_2016
"""

import numpy as np
import pytest

from trainsim3d.track import load_route


def test_r400_transition_follows_the_standard_clothoid():
    """Clothoid series: curvature s/(R L); x = s - s^5/(40 A^4), y = s^3/(6 A^2) - s^7/(336 A^6)."""
    route = load_route("curve_r400_h100_l80")
    radius, length = 400.0, 80.0
    a2 = radius * length
    start = route.element_start_m[1]
    s = np.linspace(0, length, 9)
    xyz = route.position(start + s)
    x_ref = s - s ** 5 / (40 * a2 ** 2)
    y_ref = s ** 3 / (6 * a2) - s ** 7 / (336 * a2 ** 3)
    # the series is truncated after two terms: the next ones are s^9/(3456 A^8) in x and
    # s^11/(42240 A^10) in y, 3.9e-5 m and 1.2e-7 m at s = L
    assert np.allclose(xyz[:, 0] - xyz[0, 0], x_ref, atol=4e-5)
    assert np.allclose(xyz[:, 1] - xyz[0, 1], y_ref, atol=2e-7)
    assert np.allclose(route.curvature(start + s), s / (radius * length), atol=1e-16)
    # linear superelevation run-off: cant proportional to curvature (TRAIN_TRACK_2016 s.4.4)
    assert np.allclose(route.cant(start + s), 0.1 * s / length, atol=1e-15)


def test_deflection_angles_of_seeds001():
    """TRAIN_TRACK_2016 s.4.4: each transition turns the track by theta_tc = l_h / (2R); the
    circular curve by theta_cc = l_c / R; the exit transition continues from the rotated frame.

    References
    ----------
    TRAIN_TRACK_2016
    """
    route = load_route("curve_r400_h100_l80")
    starts = route.element_start_m
    theta_tc = 80.0 / (2 * 400.0)
    theta_cc = 300.0 / 400.0
    assert route.heading(starts[2]) == pytest.approx(theta_tc, rel=1e-14)
    assert route.heading(starts[3]) == pytest.approx(theta_tc + theta_cc, rel=1e-14)
    assert route.heading(starts[4]) == pytest.approx(2 * theta_tc + theta_cc, rel=1e-14)
    # the exit transition is the entry transition mirrored: the chord from the end of the curve
    # to the end of the exit spiral equals the entry spiral's chord
    p = route.position(starts)
    assert np.linalg.norm(p[4] - p[3]) == pytest.approx(np.linalg.norm(p[2] - p[1]), rel=1e-12)
