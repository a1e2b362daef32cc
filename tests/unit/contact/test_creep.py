"""Creep laws: Kalker table, linear limits, saturation, conventions, input checks."""

import numpy as np
import pytest

from trainsim3d.contact.creep import (CREEP_LAWS, KALKER_TABLE, creep_forces,
                                      friction_falling_with_slip, kalker_coefficients)
from trainsim3d.errors import InputError

# KALKER_1990 Table E.3 (nu = 0.25), a/b = 0.1 ... 1.0
C11 = [3.31, 3.37, 3.44, 3.53, 3.62, 3.72, 3.81, 3.91, 4.01, 4.12]
C22 = [2.52, 2.63, 2.75, 2.88, 3.01, 3.14, 3.28, 3.41, 3.54, 3.67]
C23 = [.473, .603, .715, .823, .929, 1.03, 1.14, 1.25, 1.36, 1.47]
BASE = dict(normal_force_n=82e3, a_m=8e-3, b_m=4e-3, friction=0.3, shear_modulus_pa=82e9,
            poisson=0.28)


def test_kalker_table_nodes_references_section_2():
    # at the nodes the interpolation must return the table exactly (values given to 3 digits)
    ratio = np.arange(1, 11) / 10
    c11, c22, c23 = kalker_coefficients(ratio, 0.25)
    assert c11 == pytest.approx(C11, abs=1e-12)
    assert c22 == pytest.approx(C22, abs=1e-12)
    assert c23 == pytest.approx(C23, abs=1e-12)
    assert [float(c) for c in kalker_coefficients(2.0, 0.25)] == pytest.approx([5.10, 4.90, 2.62])
    assert [float(c) for c in kalker_coefficients(1.0, 0.5)] == pytest.approx([5.20, 3.98, 1.63])


def test_kalker_interpolation_between_nodes_is_sensible():
    # between nodes: within the bracket of the two nodes, monotonic like the table, and close to
    # the mean (the table is smooth: second differences below 0.02, so linear interpolation is
    # good to about 0.005)
    fine = np.linspace(0.1, 1.0, 181)
    c11, c22, c23 = kalker_coefficients(fine, 0.25)
    for coef in (c11, c22, c23):
        assert np.all(np.diff(coef) > 0)
    mid = kalker_coefficients(0.55, 0.25)
    for value, table in zip(mid, (C11, C22, C23)):
        assert min(table[4], table[5]) <= float(value) <= max(table[4], table[5])
    # continuity with Kalker's asymptotes below a/b = 0.1 (table row 0.1 vs asymptote at 0.0999)
    below = kalker_coefficients(0.0999, 0.25)
    for value, table in zip(below, (C11, C22, C23)):
        assert float(value) == pytest.approx(table[0], rel=0.05)
    # the two sides meet at a/b = 1
    left = kalker_coefficients(1 - 1e-9, 0.28)
    right = kalker_coefficients(1 + 1e-9, 0.28)
    assert [float(v) for v in left] == pytest.approx([float(v) for v in right], rel=1e-6)
    # the nu-interpolation is exact at the nu nodes of the table (b/a side, nu = 0)
    assert float(kalker_coefficients(2.0, 0.0)[0]) == pytest.approx(KALKER_TABLE[1, 4, 0, 0])


@pytest.mark.parametrize("law", sorted(CREEP_LAWS))
@pytest.mark.parametrize("xi,eta", [(1e-7, 0.0), (0.0, -2e-7)])
def test_small_creepage_limit_is_kalker_linear(law, xi, eta):
    # every law must reduce to Kalker's linear theory for creepage far below saturation
    # (forces of 1e-4 mu N). 3 % covers FASTSIM's 40x40 discretisation (its first traction
    # point one element in from the leading edge makes it 2.5 % stiff; it converges to the
    # exact C11, C22 as the grid is refined); the others to their own saturation term. (Polach's force
    # follows the creepage direction, so it is checked with one creepage at a time.)
    kw = dict(BASE, creepage_x=xi, creepage_y=eta, spin_per_m=0.0, speed_mps=10.0)
    lin = creep_forces("kalker_linear", **kw)
    got = creep_forces(law, **kw)
    tol = 0.03 if law == "fastsim" else 1e-4  # SHE: F/F_lin = 1 - u/3, u = 6e-5
    assert float(got[0]) == pytest.approx(float(lin[0]), rel=tol, abs=1e-12)
    assert float(got[1]) == pytest.approx(float(lin[1]), rel=tol, abs=1e-12)


@pytest.mark.parametrize("law", ["shen_hedrick_elkins", "fastsim", "polach", "falling_friction"])
def test_full_sliding_saturates_at_mu_n_opposite_to_slip(law):
    # pure sliding (creepage 0.5): |F| -> mu(w) N and the force opposes the creepage of the
    # wheel (Kalker's sign convention). Polach's arctan law reaches 2/pi (pi/2 - 1/eps) mu N:
    # 0.6 % below; FASTSIM's bound at element centres 1 %; falling friction at w = 5 m/s
    kw = dict(BASE, creepage_x=0.3, creepage_y=0.4, spin_per_m=0.0, speed_mps=10.0)
    fx, fy, _ = creep_forces(law, **kw)
    mu = 0.3
    if law == "falling_friction":
        mu = float(friction_falling_with_slip(0.3, 5.0, kinetic_ratio=0.4, decay_s_per_m=0.6))
    assert np.hypot(fx, fy) == pytest.approx(mu * 82e3, rel=0.01)
    assert fx < 0 and fy < 0
    # direction: Polach's force opposes the creepage; SHE and FASTSIM keep the direction of
    # Kalker's linear force (C22 eta, C11 xi) even in full sliding, a known property of both
    from trainsim3d.contact.creep import kalker_coefficients
    c11, c22, _ = kalker_coefficients(2.0, 0.28)
    expect = 0.4 / 0.3 if law == "polach" else float(c22 * 0.4 / (c11 * 0.3))
    assert float(fy / fx) == pytest.approx(expect, rel=0.01)


def test_she_formula_point():
    # Shen-Hedrick-Elkins: u = F_lin / (mu N) = 1.5 -> F = mu N (1.5 - 0.75 + 0.125) = 0.875 mu N
    lin = creep_forces("kalker_linear", **BASE, creepage_x=1e-3, creepage_y=0.0, spin_per_m=0.0)
    xi = 1.5 * 0.3 * 82e3 / abs(float(lin[0])) * 1e-3
    fx, _, _ = creep_forces("shen_hedrick_elkins", **BASE, creepage_x=xi, creepage_y=0.0,
                            spin_per_m=0.0)
    assert float(fx) == pytest.approx(-0.875 * 0.3 * 82e3, rel=1e-12)


def test_falling_friction_forms_agree():
    # mu_s [(1-A) e^(-Bw) + A] equals mu_k + (mu_s - mu_k) e^(-Bw) with A = mu_k / mu_s
    w = np.linspace(0, 5, 11)
    a = friction_falling_with_slip(0.45, w, kinetic_ratio=0.25 / 0.45, decay_s_per_m=0.7)
    assert a == pytest.approx(0.25 + 0.20 * np.exp(-0.7 * w), rel=1e-12)


def test_zero_load_gives_zero_and_callable_law():
    out = creep_forces("polach", **dict(BASE, normal_force_n=0.0), creepage_x=0.01,
                       creepage_y=0.0, spin_per_m=1.0)
    assert all(float(v) == 0.0 for v in out)

    def viscous(*, normal_force_n, creepage_x, creepage_y, spin_per_m, **_):
        return -1e6 * creepage_x, -1e6 * creepage_y, 0.0 * spin_per_m
    fx, fy, mz = creep_forces(viscous, **BASE, creepage_x=1e-3, creepage_y=0.0, spin_per_m=0.0)
    assert float(fx) == -1e3


def test_bad_input_messages():
    good = dict(BASE, creepage_x=0.0, creepage_y=0.0, spin_per_m=0.0)
    with pytest.raises(InputError, match="unknown creep law 'polac'.*did you mean 'polach'"):
        creep_forces("polac", **good)
    with pytest.raises(InputError, match="normal_force_n must be finite and >= 0"):
        creep_forces("polach", **dict(good, normal_force_n=-5.0))
    with pytest.raises(InputError, match=r"friction must be in \(0, 1\]"):
        creep_forces("polach", **dict(good, friction=1.5))
    with pytest.raises(InputError, match="speed_mps"):
        creep_forces("falling_friction", **good)
    with pytest.raises(InputError, match="a_m must be a positive"):
        creep_forces("fastsim", **dict(good, a_m=0.0))
