"""Hertz ellipse against the exact m, n values (complete elliptic integrals) and closed forms."""

import numpy as np
import pytest

from trainsim3d.contact.hertz import hertz_ellipse, hertz_m_n, hertz_normal_force, hertz_stiffness
from trainsim3d.errors import InputError


def test_m_n_against_references_section_2():
    # [derived, elliptic integrals]: theta -> m / n given to 3-4 significant digits, so the
    # tolerance is half a unit of the last digit given
    m, n = hertz_m_n(np.radians([30.0, 50.0, 70.0, 90.0]))
    assert m == pytest.approx([2.731, 1.754, 1.285, 1.0], abs=5e-4)
    assert n == pytest.approx([0.493, 0.641, 0.800, 1.0], abs=5e-4)


def test_sphere_closed_form():
    # equal curvatures: a = b = (3 N R / (4 E*))^(1/3), delta = a^2 / R, R = 1/(A + B)
    # (Johnson eq. 4.22-4.23); exact, so 1e-9 relative
    a_c = b_c = 1.0
    force, g, nu = 1e4, 82e9, 0.28
    e_star = g / (1 - nu)
    radius = 1 / (a_c + b_c)
    a, b, delta = hertz_ellipse(a_c, b_c, normal_force_n=force, shear_modulus_pa=g, poisson=nu)
    expect = (3 * force * radius / (4 * e_star)) ** (1 / 3)
    assert a == pytest.approx(expect, rel=1e-9) and b == pytest.approx(expect, rel=1e-9)
    assert delta == pytest.approx(expect ** 2 / radius, rel=1e-9)


def test_axes_scale_and_stiffness_consistent():
    # a ~ N^(1/3) and N = K delta^1.5 by Hertz's similarity: exact to the bisection accuracy
    a1, b1, d1 = hertz_ellipse(1.087, 0.376, normal_force_n=1e4)
    a8, b8, d8 = hertz_ellipse(1.087, 0.376, normal_force_n=8e4)
    assert a8 / a1 == pytest.approx(2.0, rel=1e-9) and b8 / b1 == pytest.approx(2.0, rel=1e-9)
    k = hertz_stiffness(1.087, 0.376)
    assert hertz_normal_force(d8, stiffness=k) == pytest.approx(8e4, rel=1e-9)
    # the larger curvature (A here) goes with the smaller semi-axis
    assert a1 < b1


def test_hunt_crossley_damping_vanishes_at_separation():
    k = 1e10
    assert hertz_normal_force(0.0, stiffness=k, penetration_rate_mps=1.0,
                              damping_s_per_m=0.5) == 0.0
    base = hertz_normal_force(1e-4, stiffness=k)
    loading = hertz_normal_force(1e-4, stiffness=k, penetration_rate_mps=0.1, damping_s_per_m=0.5)
    assert loading == pytest.approx(base * 1.05, rel=1e-12)
    # fast separation never pulls
    assert hertz_normal_force(1e-4, stiffness=k, penetration_rate_mps=-10.0,
                              damping_s_per_m=0.5) == 0.0


def test_bad_input():
    with pytest.raises(InputError, match="normal_force_n"):
        hertz_ellipse(1.0, 1.0, normal_force_n=-1.0)
    with pytest.raises(InputError, match="curvatures"):
        hertz_ellipse(-1.0, 1.0, normal_force_n=1.0)
