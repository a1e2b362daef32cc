"""Three-piece bogie suspension laws against hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.forces import suspension as su


def test_wedge_normal_force_by_hand_at_45_degrees():
    """theta = 45 deg, mu_c = 0.3, mu_s = 0.2, F_s = 10 kN, balances written out by hand.

    Loading: N = 10 (1 - 0.2) / (1 + 0.2 - 0.3 * 0.8) = 8 / 0.96 = 8.3333 kN.
    Unloading: N = 10 (1 + 0.2) / (1 - 0.2 + 0.3 * 1.2) = 12 / 1.16 = 10.3448 kN.
    Exact arithmetic, so the tolerance is round-off only.
    """
    kw = dict(wedge_angle_rad=math.radians(45.0), column_friction=0.3, slope_friction=0.2)
    assert su.wedge_column_normal_force_n(1e4, loading=True, **kw) == pytest.approx(8e4 / 9.6)
    assert su.wedge_column_normal_force_n(1e4, loading=False, **kw) == pytest.approx(1.2e5 / 11.6)


@pytest.mark.parametrize("loading", [True, False])
def test_wedge_closed_form_satisfies_both_force_balances(loading):
    """Put the forces back on the wedge: the horizontal and vertical sums must vanish.

    Independent check of the closed form: the balance is re-assembled from the free-body picture
    (column force (N, +-mu_c N); slope normal N_s (-cos t, -sin t) and friction +-mu_s N_s along
    (sin t, -cos t); spring (0, F_s)). Residuals are round-off (1e-9 of F_s).
    """
    t, mu_c, mu_s, f_s = math.radians(38.0), 0.35, 0.15, 12e3
    n = su.wedge_column_normal_force_n(f_s, wedge_angle_rad=t, column_friction=mu_c,
                                       slope_friction=mu_s, loading=loading)
    sign = 1.0 if loading else -1.0  # loading: column friction up, slope friction along +t
    n_s = n / (math.cos(t) - sign * mu_s * math.sin(t))  # from the horizontal balance
    fx = n - n_s * math.cos(t) + sign * mu_s * n_s * math.sin(t)
    fz = f_s + sign * mu_c * n - n_s * math.sin(t) - sign * mu_s * n_s * math.cos(t)
    assert abs(fx) < 1e-9 * f_s and abs(fz) < 1e-9 * f_s
    # without slope friction: the textbook N = F_s / (tan t -+ mu_c)
    n0 = su.wedge_column_normal_force_n(f_s, wedge_angle_rad=t, column_friction=mu_c,
                                        slope_friction=0.0, loading=loading)
    assert n0 == pytest.approx(f_s / (math.tan(t) - sign * mu_c), rel=1e-12)


def test_self_locking_wedge_is_refused():
    with pytest.raises(InputError, match="self-locks"):
        su.wedge_column_normal_force_n(1e3, wedge_angle_rad=math.radians(15.0),
                                       column_friction=0.5, slope_friction=0.1, loading=True)


def test_wedge_friction_is_proportional_to_the_control_spring_force():
    """Friction rises with load: doubling F_s doubles the sliding friction (exactly, linear law)."""
    kw = dict(wedge_angle_rad=math.radians(40.0), column_friction=0.3, slope_friction=0.2,
              regularisation_speed_mps=1e-3)
    f1 = su.wedge_friction_force_n(-0.1, 5e3, **kw)[1]
    f2 = su.wedge_friction_force_n(-0.1, 10e3, **kw)[1]
    assert f1 > 0.0  # bolster moving down: friction pushes it up
    assert f2 == pytest.approx(2.0 * f1, rel=1e-12)
    n = su.wedge_column_normal_force_n(5e3, wedge_angle_rad=math.radians(40.0),
                                       column_friction=0.3, slope_friction=0.2, loading=True)
    # at 100 v_eps the regularised law is within 1/(2 * 100^2) = 5e-5 of mu_c N
    assert f1 == pytest.approx(0.3 * n, rel=6e-5)
    # sliding along the face at 45 deg between lateral and vertical: same magnitude, split
    fy, fz = su.wedge_friction_force_n(-0.1, 5e3, lateral_velocity_mps=0.1, **kw)
    assert math.hypot(fy, fz) == pytest.approx(0.3 * n, rel=6e-5) and fy == pytest.approx(-fz)


def test_energy_per_cycle_is_four_f_a_for_coulomb_friction():
    """E = closed integral of f dx over one cycle of x = A sin(w t) -> 4 F_f A (Coulomb).

    With unequal loading and unloading normal forces the cycle gives 2 A (F_load + F_unload).
    The regularisation removes about (v_eps / (A w))^2 log-terms: with v_eps = 1e-4 m/s and a peak
    slip speed of 0.126 m/s the shortfall is below 1e-4; 20 000 trapezoid steps add < 1e-6.
    """
    amp, omega = 0.01, 2.0 * math.pi * 2.0
    t = np.linspace(0.0, 2.0 * math.pi / omega, 20001)
    v = amp * omega * np.cos(omega * t)
    f = su.regularised_coulomb_force_n(v, force_limit_n=3e3, regularisation_speed_mps=1e-4)
    energy = -np.trapezoid(f * v, t)
    assert energy == pytest.approx(4.0 * 3e3 * amp, rel=1e-3)
    kw = dict(wedge_angle_rad=math.radians(40.0), column_friction=0.3, slope_friction=0.2,
              regularisation_speed_mps=1e-4)
    fw = np.array([su.wedge_friction_force_n(vi, 8e3, **kw)[1] for vi in v])
    energy_w = -np.trapezoid(fw * v, t)
    n_load = su.wedge_column_normal_force_n(8e3, wedge_angle_rad=math.radians(40.0),
                                            column_friction=0.3, slope_friction=0.2, loading=True)
    n_unload = su.wedge_column_normal_force_n(8e3, wedge_angle_rad=math.radians(40.0),
                                              column_friction=0.3, slope_friction=0.2,
                                              loading=False)
    assert energy_w == pytest.approx(2.0 * amp * 0.3 * (n_load + n_unload), rel=1e-3)


def test_centre_plate_rocking_moment_by_hand():
    """Rocking limit F R: F = 200 kN, R = 0.1875 m; k phi below it."""
    kw = dict(vertical_force_n=2e5, radius_m=0.1875, tilt_stiffness_nm_per_rad=5e7)
    assert su.centre_plate_rocking_moment_nm(1e-4, **kw) == pytest.approx(-5000.0)
    assert su.centre_plate_rocking_moment_nm(0.01, **kw) == pytest.approx(-2e5 * 0.1875)
    assert su.centre_plate_rocking_moment_nm(-0.01, **kw) == pytest.approx(2e5 * 0.1875)


def test_centre_plate_clearance_and_side_bearing_by_hand():
    fx, fy = su.centre_plate_clearance_force_n(0.002, 0.0, clearance_m=0.003,
                                               stiffness_n_per_m=1e8)
    assert (fx, fy) == (0.0, 0.0)
    fx, fy = su.centre_plate_clearance_force_n(0.003, 0.004, clearance_m=0.003,
                                               stiffness_n_per_m=1e8)
    # r = 5 mm, 2 mm into the rim: 200 kN along -(0.6, 0.8)
    assert fx == pytest.approx(-1.2e5) and fy == pytest.approx(-1.6e5)
    assert su.side_bearing_force_n(0.002, preload_n=2e4, stiffness_n_per_m=1e6) == 2.2e4
    assert su.side_bearing_force_n(-0.03, preload_n=2e4, stiffness_n_per_m=1e6) == 0.0
    m = su.side_bearing_yaw_moment_nm(0.1, normal_forces_n=(2e4, 3e4), half_spacing_m=0.76,
                                      friction=0.3, regularisation_speed_mps=1e-4)
    # -0.3 * 50 kN * 0.76 m; slip 0.076 m/s = 760 eps: 1e-6 off
    assert m == pytest.approx(-0.3 * 5e4 * 0.76, rel=2e-6)


def test_planar_regularised_friction_by_hand():
    """Slip (3, 4) m/s, F_max 10 kN, v_eps 1e-3: force -10 kN along (0.6, 0.8) within 2e-8;
    a contact in tension (negative limit) gives no friction."""
    fa, fb = su.regularised_coulomb_2d_n(3.0, 4.0, force_limit_n=1e4,
                                         regularisation_speed_mps=1e-3)
    assert (fa, fb) == pytest.approx((-6e3, -8e3), rel=1e-7)
    assert su.regularised_coulomb_2d_n(3.0, 4.0, force_limit_n=-5.0,
                                       regularisation_speed_mps=1e-3) == (0.0, 0.0)
