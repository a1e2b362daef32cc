"""Traction curve of CONTACT's tractcurv case (tests/data/contact/).

R 625 mm, Q 106.7 kN, V 10 m/s, a/b 0.5 (CONTACT examples/tractcurv.inp: A1 = 1/(2R),
a/b = 0.5 -> a = 6.30 mm, b = 12.61 mm by Hertz), G 82 GPa, nu 0.28. Series: 1 exact Coulomb
mu 0.33; 2 exact with falling friction and interface layer; 3 FASTSIM original (parabolic
bound); 4 modified FASTSIM with falling friction mu = 0.36 [(1 - 0.38) e^(-0.7 w) + 0.38].

Error table (max |F - F_ref| / (mu Q) over the series; measured when this test was written):

=========================  =======================  ========  =================================
law                        reference                max err   remark
=========================  =======================  ========  =================================
shen_hedrick_elkins        1 exact Coulomb          3.8 %     no calibration
fastsim (elliptic)         1 exact Coulomb          4.6 %     40x40
polach (kA = kS = 1)       1 exact Coulomb          6.1 %     no calibration
fastsim (parabolic)        3 CONTACT FASTSIM        0.8 %     same algorithm
falling_friction (SHE)     2 exact falling, xi>=2%  6.7 %     no slope reduction: 57 % at 0.3 %
fastsim falling            2 exact falling, xi>=2%  6.9 %     no slope reduction: 59 % at 0.2 %
polach falling, fitted     2 exact falling, all     3.1 %     kA 0.31, kS 0.24, mu0 0.367 fitted
=========================  =======================  ========  =================================

Reading: without a reduction of the initial slope (CONTACT's interface layer, Polach's kA/kS),
the laws overestimate the falling-friction curve at small creepage by up to 60 % of mu Q; at
large creepage, where sliding dominates, they agree within 7-9 %. Polach's two reduction factors
reproduce the whole curve once calibrated (which is how Polach's method is meant to be used).

References
----------
VOLLEBREGT_CONTACT
"""

import csv
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.contact.creep import creep_forces
from trainsim3d.contact.hertz import _curvature_ratio, hertz_ellipse

REF = Path(__file__).resolve().parents[1] / "data" / "contact" / "contact_tractcurv_ref.csv"
FN = 106.7e3


def _series():
    out: dict[int, list[tuple[float, float]]] = {}
    with REF.open() as handle:
        for row in csv.DictReader(handle):
            out.setdefault(int(row["series"]), []).append((float(row["cksi"]),
                                                          float(row["FX_N"])))
    return {k: (np.array([c for c, _ in v]), np.array([f for _, f in v])) for k, v in out.items()}


def _ellipse():
    a_curv = 1.0 / (2 * 0.625)
    b_curv = a_curv * float(_curvature_ratio(np.array(0.5)))  # a/b = 0.5: a along x minor
    a, b, _ = hertz_ellipse(a_curv, b_curv, normal_force_n=FN)
    return float(a), float(b)


def _errors(law, series, mu_ref, mask=None, **kw):
    xi, ref = _series()[series]
    a, b = _ellipse()
    fx, _, _ = creep_forces(law, normal_force_n=FN, creepage_x=xi, creepage_y=0.0,
                            spin_per_m=0.0, a_m=a, b_m=b, shear_modulus_pa=82e9, poisson=0.28,
                            speed_mps=10.0, **kw)
    err = np.abs(fx - ref) / (mu_ref * FN)
    return err if mask is None else err[mask(xi)]


def test_saturation_equals_mu_q():
    # CONTACT case: saturation at 35.21 kN = mu Q; the data's plateau must equal it (to 4 digits)
    xi, ref = _series()[1]
    assert ref[-1] == pytest.approx(-0.33 * FN, rel=1e-3)
    a, b = _ellipse()
    assert a / b == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("law,options,tol", [
    # tolerances: 1.3 x the measured error (table above), rounded up to a whole percent,
    # so a change of the implementation that worsens the agreement fails
    ("shen_hedrick_elkins", {}, 0.05),
    ("fastsim", {}, 0.06),
    ("polach", {}, 0.08),
])
def test_coulomb_laws_against_exact(law, options, tol):
    assert _errors(law, 1, 0.33, friction=0.33, **options).max() < tol


def test_fastsim_against_contact_fastsim():
    # same algorithm (parabolic bound); differences are grid layout only: 1 %
    assert _errors("fastsim", 3, 0.33, friction=0.33, bound="parabolic").max() < 0.01


FALLING = dict(friction=0.36, kinetic_ratio=0.38, decay_s_per_m=0.7)


@pytest.mark.parametrize("law", ["falling_friction", "fastsim", "polach"])
def test_falling_friction_at_large_creepage(law):
    # where the contact slides (creepage >= 2 %), mu(w) N governs: within 9 % of CONTACT's exact
    # falling-friction curve (measured 6.7-6.9 %; the rest is CONTACT's interface layer and
    # local slip-velocity distribution, which no simplified law has)
    assert _errors(law, 2, 0.36, mask=lambda xi: xi >= 0.02, **FALLING).max() < 0.09


def test_falling_friction_without_slope_reduction_overshoots_small_creepage():
    # documents the limitation stated in the table: at 0.2-0.3 % creepage the laws without a
    # slope reduction are 50-60 % of mu Q above CONTACT's interface-layer curve
    err = _errors("falling_friction", 2, 0.36, mask=lambda xi: xi <= 0.004, **FALLING)
    assert 0.4 < err.max() < 0.7


def test_polach_calibrated_reproduces_falling_curve():
    # kA, kS, mu0 fitted once to series 2 (least squares, values frozen here); the shape of
    # Polach's law then follows the whole curve within 4 % of mu Q (measured 3.1 %)
    err = _errors("polach", 2, 0.36, friction=0.367, kinetic_ratio=0.38, decay_s_per_m=0.7,
                  k_a=0.31, k_s=0.24)
    assert err.max() < 0.04
