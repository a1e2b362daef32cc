"""FASTSIM on CONTACT's FASTSIM case (VOLLEBREGT_CONTACT).

a = 8 mm, b = 4 mm, FN 82 kN, G 82 GPa, nu 0.28, mu 0.3, eta = -6.25e-4, spin 6.25e-4 /mm.
CONTACT exact: FY -14.94 kN, MZ -48.21 N m; CONTACT FASTSIM (elliptic bound, 40x40 elements):
FY -14.80 kN, MZ -48.29 N m. Measured here (40 x 40): FY -14.54 kN, MZ -48.35 N m, i.e.
1.8 % and 0.1 % from CONTACT's FASTSIM and 2.7 % / 0.3 % from the exact theory.

References
----------
VOLLEBREGT_CONTACT
"""

import pytest

from trainsim3d.contact.creep import creep_forces

CASE = dict(normal_force_n=82e3, creepage_x=0.0, creepage_y=-6.25e-4, spin_per_m=0.625,
            a_m=8e-3, b_m=4e-3, friction=0.3, shear_modulus_pa=82e9, poisson=0.28)


def test_fastsim_case_against_contact_fastsim():
    # Both are FASTSIM with the same flexibilities and elliptic traction bound on 40x40
    # elements; they differ only in how the grid is laid (CONTACT: one uniform grid over the
    # ellipse; here 40 elements per strip). Tolerance 3 %: the spread between such grids at
    # 40x40 (measured 1.5-2 % in FY, up to 1.2 % in MZ against alternative layouts).
    _, fy, mz = creep_forces("fastsim", n_x=40, n_y=40, **CASE)
    assert float(fy) == pytest.approx(-14.80e3, rel=0.03)
    assert float(mz) == pytest.approx(-48.29, rel=0.03)
    # distance from the exact solution (reported, and bounded by FASTSIM's known 5 % accuracy
    # on spin-dominated cases)
    assert float(fy) == pytest.approx(-14.94e3, rel=0.05)
    assert float(mz) == pytest.approx(-48.21, rel=0.05)


def test_parabolic_bound_is_the_original_fastsim():
    # Kalker's original parabolic bound gives a larger |FY| at this spin (the bound is higher
    # near the leading edge); only the ordering is asserted, against the elliptic result
    _, fy_e, _ = creep_forces("fastsim", **CASE)
    _, fy_p, _ = creep_forces("fastsim", bound="parabolic", **CASE)
    assert abs(float(fy_p)) > abs(float(fy_e))
