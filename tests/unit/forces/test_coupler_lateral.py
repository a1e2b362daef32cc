"""Coupler plan-view laws against closed-form geometry and the bar's equilibrium."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.forces.coupler_lateral import (coupler_vertical_friction_n,
                                               draft_key_lateral_forces_n,
                                               rotary_stop_moment_nm, steady_curve_swing_angle_rad,
                                               swing_angles_rad, tail_friction_n,
                                               tail_friction_regularised_n,
                                               tail_friction_update)


def _car_on_circle(radius, centre_angle, half_bogie):
    """A car whose bogie centres lie on a circle (CCW travel): centre point and heading."""
    d = math.sqrt(radius ** 2 - half_bogie ** 2)
    centre = np.array([d * math.cos(centre_angle), d * math.sin(centre_angle)])
    heading = centre_angle + math.pi / 2  # travelling counter-clockwise (a left curve)
    return centre, heading


@pytest.mark.parametrize("radius", [300.0, 500.0, 1200.0])
def test_swing_angles_equal_the_chord_geometry_of_a_steady_curve(radius):
    """Two C80-like cars (bogie centres 8.2 m, keys 6.0 m from the centre, bar 1.0 m) placed on
    the circle exactly: the angles from positions equal the closed form to round-off."""
    b, a, lc = 4.1, 6.0, 1.0
    theta = steady_curve_swing_angle_rad(radius, half_bogie_distance_m=b, key_offset_m=a,
                                         bar_length_m=lc)
    d = math.sqrt(radius ** 2 - b ** 2)
    rk = math.sqrt(d ** 2 + a ** 2)
    phi_key = math.atan(a / d)
    gap = 2 * math.asin(lc / (2 * rk))
    front_c = 0.3
    rear_c = front_c - 2 * phi_key - gap  # the rear car is behind (clockwise)
    (c1, h1), (c2, h2) = _car_on_circle(radius, front_c, b), _car_on_circle(radius, rear_c, b)
    k1 = c1 - a * np.array([math.cos(h1), math.sin(h1)])
    k2 = c2 + a * np.array([math.cos(h2), math.sin(h2)])
    assert np.linalg.norm(k2 - k1) == pytest.approx(lc, rel=1e-12)
    t1, t2 = swing_angles_rad(h1, h2, k1, k2)
    assert abs(t1) == pytest.approx(theta, rel=1e-10)
    assert abs(t2) == pytest.approx(theta, rel=1e-10)
    assert theta == pytest.approx((a + lc / 2) / radius, rel=0.01)  # small-angle form


def test_lateral_forces_are_f_sin_theta_and_balance_globally():
    f, t1, t2 = -1.5e6, math.radians(2.0), math.radians(-1.5)
    h1, h2 = draft_key_lateral_forces_n(f, t1, t2, bar_length_m=1.0)
    assert h1 == pytest.approx(-f * math.sin(t1))
    assert h2 == pytest.approx(f * math.sin(t2))
    # global balance with restoring moments: put the front car heading 0, the rear car so that
    # the bar direction is consistent, then rotate both car-frame forces (with their axial
    # parts) into the global frame
    h1_heading, bar = 0.0, math.pi + t1
    h2_heading = bar + math.pi - t2
    m1, m2 = 2e4, -5e3
    h1, h2 = draft_key_lateral_forces_n(f, t1, t2, moment_front_nm=m1, moment_rear_nm=m2,
                                        bar_length_m=0.9)
    b = np.array([math.cos(bar), math.sin(bar)])
    shear = (m1 + m2) / 0.9
    nb = np.array([-b[1], b[0]])
    on_front = f * b - shear * nb
    on_rear = -f * b + shear * nb
    left1 = np.array([-math.sin(h1_heading), math.cos(h1_heading)])
    left2 = np.array([-math.sin(h2_heading), math.cos(h2_heading)])
    assert on_front @ left1 == pytest.approx(h1, rel=1e-12)
    assert on_rear @ left2 == pytest.approx(h2, rel=1e-12)
    assert np.allclose(on_front + on_rear, 0.0)


def test_rotary_stop_follows_eq3():
    k, tmax = 5e6, math.radians(6.0)
    a = np.radians([-8.0, -6.0, 0.0, 5.9, 7.0])
    m = rotary_stop_moment_nm(a, free_angle_rad=tmax, stiffness_nm_per_rad=k)
    assert m == pytest.approx([k * (a[0] + tmax), 0.0, 0.0, 0.0, k * (a[4] - tmax)])
    with pytest.raises(InputError):
        rotary_stop_moment_nm(0.1, free_angle_rad=-1.0, stiffness_nm_per_rad=k)


def test_tail_friction_sticks_then_slips_at_mu_fc():
    kw = dict(stick_stiffness_n_per_m=1e7, stick_damping_ns_per_m=1e4, switch_speed_mps=1e-3,
              mu_stick=0.2, mu_slip=0.15)
    assert tail_friction_n(-1e5, 1e-3, 0.0, **kw) == (0.0, False)  # tension: none
    f, stick = tail_friction_n(1e6, 1e-3, 0.0, **kw)
    assert stick and f == pytest.approx(-1e4)
    f, stick = tail_friction_n(1e6, 0.05, 0.0, **kw)  # spring force beyond mu_stick Fc
    assert not stick and f == pytest.approx(-0.15e6)
    f, stick = tail_friction_n(1e6, 0.0, -0.01, **kw)  # fast: slipping against the motion
    assert not stick and f == pytest.approx(0.15e6)


TAIL = dict(stick_stiffness_n_per_m=1e7, stick_damping_ns_per_m=1e4)
SWITCH = dict(switch_speed_mps=1e-3, mu_stick=0.2, mu_slip=0.15)


def test_regularised_tail_friction_is_eq4_inside_each_branch():
    """Below its limit the regularised law is eq. 4's stick force -(c s + d v); at the slip
    limit it is eq. 4's slip force -sign(v) mu_slip Fc; nothing in tension."""
    fc = 1e6
    for s, v in ((1e-3, 0.0), (-5e-3, 5e-4), (2e-3, -1e-3)):
        eq4, stick = tail_friction_n(fc, s, v, **TAIL, **SWITCH)
        assert stick
        assert tail_friction_regularised_n(fc, s, v, **TAIL, mu_limit=0.2) == pytest.approx(eq4)
    for v in (-0.01, 0.02):  # sliding: the spring held at the slip force (the update's reset)
        z, mu = tail_friction_update(fc, 0.0, v, **TAIL, **SWITCH)
        assert mu == 0.15 and z == pytest.approx(math.copysign(0.15 * fc / 1e7, v))
        eq4, stick = tail_friction_n(fc, 0.0, v, **TAIL, **SWITCH)
        assert not stick
        assert tail_friction_regularised_n(fc, z, v, **TAIL, mu_limit=mu) == pytest.approx(eq4)
    assert tail_friction_regularised_n(-1e5, 1e-3, 0.0, **TAIL, mu_limit=0.2) == 0.0
    assert tail_friction_update(-1e5, 1e-3, 0.0, **TAIL, **SWITCH) == (0.0, 0.2)


def test_regularised_tail_friction_has_no_jump_where_eq4_jumps():
    """Eq. 4 jumps at |v| = v_switch (stick force to slip force) and, slipping, at v = 0
    (sign flip); inside a step the regularised law is Lipschitz in v with constant d (the
    stick damping), so a Newton iteration never meets a jump."""
    fc, eps = 1e6, 1e-9
    below, _ = tail_friction_n(fc, 1e-4, 1e-3 - eps, **TAIL, **SWITCH)
    above, _ = tail_friction_n(fc, 1e-4, 1e-3 + eps, **TAIL, **SWITCH)
    assert abs(above - below) > 1e5  # eq. 4: from -1010 N to -150 kN
    for mu in (0.2, 0.15):
        for v0, z in ((1e-3, 1e-4), (0.0, 0.15 * fc / 1e7)):
            lo = tail_friction_regularised_n(fc, z, v0 - eps, **TAIL, mu_limit=mu)
            hi = tail_friction_regularised_n(fc, z, v0 + eps, **TAIL, mu_limit=mu)
            assert abs(hi - lo) <= 1e4 * 2 * eps * 1.000001
    # a reversal while slipping: the force passes through zero over 2 mu Fc / c of travel
    z, mu = tail_friction_update(fc, 0.0, 0.01, **TAIL, **SWITCH)
    travel = np.linspace(0.0, -2.0 * 0.15 * fc / 1e7, 5)
    forces = [tail_friction_regularised_n(fc, z + dz, 0.0, **TAIL, mu_limit=mu) for dz in travel]
    assert forces == pytest.approx([-1.5e5, -7.5e4, 0.0, 7.5e4, 1.5e5])


def test_rotary_stop_scalar_path_equals_the_array_path():
    """The scalar shortcut (used per Newton iteration in 3-D) gives eq. 3 exactly as the
    vectorised form does, on both sides of the free angle and both signs."""
    angles = [-0.2, -0.05, -0.01, 0.0, 0.01, 0.05, 0.2]
    array = rotary_stop_moment_nm(np.array(angles), free_angle_rad=0.04,
                                  stiffness_nm_per_rad=2e7)
    for angle, expected in zip(angles, array):
        assert rotary_stop_moment_nm(angle, free_angle_rad=0.04,
                                     stiffness_nm_per_rad=2e7) == pytest.approx(expected,
                                                                              abs=1e-6)
    assert rotary_stop_moment_nm(0.2, free_angle_rad=0.04,
                                 stiffness_nm_per_rad=2e7) == pytest.approx(2e7 * 0.16)


def test_vertical_friction_branches():
    """Eqs. 10-12 as built: nothing inside the slack; below the switching speed the static
    branch mu_0 |F| v / v_r; above it mu_d |F|; always against the relative speed."""
    kw = dict(mu_static=0.2, mu_dynamic=0.15, switch_speed_mps=0.05)
    assert coupler_vertical_friction_n(-1e6, 0.01, gear_engaged=False, **kw) == 0.0
    assert coupler_vertical_friction_n(-1e6, 0.01, gear_engaged=True, **kw) == \
        pytest.approx(-0.2 * 1e6 * 0.01 / 0.05)
    assert coupler_vertical_friction_n(5e5, -0.2, gear_engaged=True, **kw) == \
        pytest.approx(0.15 * 5e5)
    with pytest.raises(InputError, match="switch speed"):
        coupler_vertical_friction_n(1.0, 0.0, gear_engaged=True, mu_static=0.2,
                                    mu_dynamic=0.1, switch_speed_mps=0.0)
