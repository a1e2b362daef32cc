"""Traction envelope, dynamic brake and adhesion limit against the closed-form envelope.

Constant force F up to the corner speed P/F, constant power P beyond (Chou & Xia 2007 Fig. 1;
the declared model of docs/measured-run-format.md), scaled by notch/N. HXD-type numbers
(760 kN, 9.6 MW: corner 12.63 m/s = 45.5 km/h) are only inputs; the references are the formulas.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.forces import traction as tr

F, P = 760e3, 9.6e6


def test_envelope_constant_force_then_constant_power():
    corner = P / F
    assert corner == pytest.approx(12.631578947, rel=1e-9)
    v = np.array([0.0, 0.5, 5.0, 0.999 * corner, corner, 1.001 * corner, 20.0, 30.0])
    got = tr.tractive_effort_curve(v, max_force_n=F, max_power_w=P)
    expect = np.where(v <= corner, F, P / np.maximum(v, 1.0))
    np.testing.assert_allclose(got, expect, rtol=1e-12)
    # power above the corner is exactly P; continuous at the corner (both sides within 0.1 %)
    assert got[6] * 20.0 == pytest.approx(P, rel=1e-12)
    assert abs(got[5] - got[3]) / F < 2e-3
    # notch scaling and idle
    assert tr.power_limited_traction_n(20.0, 0.5, F, P) == pytest.approx(0.5 * P / 20.0)
    assert tr.power_limited_traction_n(20.0, 0.0, F, P) == 0.0
    # below 1 m/s the power limit is taken at 1 m/s (no infinite force at rest)
    assert tr.power_limited_traction_n(0.2, 1.0, 20e6, P) == pytest.approx(P / 1.0)


def test_dynamic_brake_fades_below_2_8_mps():
    fdb, pdb = 461e3, 9.6e6
    assert tr.power_limited_dynamic_brake_n(10.0, 1.0, fdb, pdb) == pytest.approx(fdb)
    assert tr.power_limited_dynamic_brake_n(30.0, 1.0, fdb, pdb) == pytest.approx(pdb / 30.0)
    assert tr.power_limited_dynamic_brake_n(1.4, 1.0, fdb, pdb) == pytest.approx(0.5 * fdb)
    assert tr.power_limited_dynamic_brake_n(0.0, 1.0, fdb, pdb) == 0.0
    assert tr.power_limited_dynamic_brake_n(10.0, 0.25, fdb, pdb) == pytest.approx(0.25 * fdb)


def test_table_effort_interpolates_and_holds():
    speeds = np.array([[0.0, 10.0, 20.0, 0.0]])
    forces = np.array([[[500e3, 400e3, 200e3, 0.0]]])
    # one row: the full-notch curve, scaled by n/N
    assert tr.notch_table_effort_n(15.0, 1.0, speeds, forces, 0, 3, 1) == pytest.approx(300e3)
    assert tr.notch_table_effort_n(25.0, 0.5, speeds, forces, 0, 3, 1) == pytest.approx(100e3)
    assert tr.notch_table_effort_n(-5.0, 1.0, speeds, forces, 0, 3, 1) == pytest.approx(450e3)
    assert tr.notch_table_effort_n(5.0, 1.0, speeds, forces, 0, 0, 1) == 0.0


def test_per_notch_tables_interpolate_between_notches():
    # 4 notches, each its own curve against (0, 10, 20) m/s: notch k gives k * 100 kN at
    # 0 m/s falling to k * 50 kN at 20 m/s
    speeds = np.array([[0.0, 10.0, 20.0]])
    forces = np.array([[[k * 100e3, k * 75e3, k * 50e3] for k in range(1, 5)]])
    # notch 2 of 4 exactly, at 10 m/s: row 2 -> 150 kN
    assert tr.notch_table_effort_n(10.0, 0.5, speeds, forces, 0, 3, 4) == pytest.approx(150e3)
    # notch 2.5 at 10 m/s: halfway between 150 and 225 kN
    assert tr.notch_table_effort_n(10.0, 0.625, speeds, forces, 0, 3, 4) == pytest.approx(187.5e3)
    # notch 0.5: halfway between 0 and notch 1 (75 kN at 10 m/s)
    assert tr.notch_table_effort_n(10.0, 0.125, speeds, forces, 0, 3, 4) == pytest.approx(37.5e3)
    # full notch at 5 m/s: 400 -> 300 kN halfway
    assert tr.notch_table_effort_n(5.0, 1.0, speeds, forces, 0, 3, 4) == pytest.approx(350e3)


def test_adhesion_limit():
    # mu m g: 0.35 * 200 t * 9.81 = 686.7 kN
    assert tr.adhesion_limit_n(200e3, 0.35) == pytest.approx(686.7e3, rel=1e-12)


def _spec(**kw):
    from trainsim3d.params.specs import TractionSpec
    base = dict(notches=12, continuous_notch=True, law="power_limited", max_force_n=F,
                max_power_w=P, max_dynamic_brake_n=461e3, max_dynamic_brake_power_w=P)
    base.update(kw)
    return TractionSpec(**base)


def test_locomotive_effort_signed_envelope_against_closed_form():
    """The 3-D motors' signed effort: +(n/N) min(F, P/max(v, 1)) in traction, and
    -(n/N) min(F_db, P_db/max(v, 1)) min(1, v/2.8) in dynamic brake (the 1-D kernel's law)."""
    spec = _spec()
    for v in (0.0, 0.5, 2.0, 10.0, 12.0, 20.0, 30.0):
        for nf in (0.25, 1.0):
            expect = nf * min(F, P / max(v, 1.0))
            assert tr.locomotive_effort_n(spec, speed_mps=v, notch_fraction=nf) == \
                pytest.approx(expect, rel=1e-12)
            brake = nf * min(461e3, P / max(v, 1.0)) * min(1.0, v / 2.8)
            assert tr.locomotive_effort_n(spec, speed_mps=v, notch_fraction=-nf) == \
                pytest.approx(-brake, rel=1e-12, abs=1e-9)
    assert tr.locomotive_effort_n(spec, speed_mps=10.0, notch_fraction=0.0) == 0.0


def test_locomotive_effort_table_law_interpolates_and_fades():
    """Table law: one full-notch row scaled by n/N, linear between the speeds; the
    dynamic-brake table faded below 2.8 m/s (hand interpolation)."""
    spec = _spec(law="table", table_speed_mps=(0.0, 10.0, 20.0),
                 table_force_n=((600e3, 500e3, 300e3),), db_table_speed_mps=(0.0, 20.0),
                 db_table_force_n=((400e3, 200e3),))
    assert tr.locomotive_effort_n(spec, speed_mps=15.0, notch_fraction=0.5) == \
        pytest.approx(0.5 * 400e3, rel=1e-12)
    # brake at 1.4 m/s: table 400 - 200 * 1.4 / 20 = 386 kN, faded by 1.4 / 2.8
    assert tr.locomotive_effort_n(spec, speed_mps=1.4, notch_fraction=-1.0) == \
        pytest.approx(-386e3 * 0.5, rel=1e-12)
