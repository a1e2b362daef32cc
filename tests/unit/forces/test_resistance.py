"""Running, grade and curve resistance against hand computation of the printed formulas.

Sources: CHOU_XIA_2007 eq. 2 and Table 1 (Davis form), TB/T 1407 loaded
freight wagon 0.92 + 0.0048 V + 0.000125 V^2 N/kN (TBT_1407; MA_BAOSHEN eq. 6),
600/R N/kN curve resistance, CHOU_XIA_2007 curve resistance 0.004 D m with D = 0.5 w / R.
Hand values below are worked out in the comments; rounding only (1e-12 relative).

References
----------
CHOU_XIA_2007
TBT_1407
MA_BAOSHEN
"""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.forces import resistance as rs


def test_davis_chou_xia_wagon_by_hand():
    # Table 1 wagon at 20 m/s: (6.3625e-3 + 1.08e-4*20 + 1.4918e-5*400) N/kg * 101 090 kg
    # = (6.3625e-3 + 2.16e-3 + 5.9672e-3) * 101090 = 14.4897e-3 * 101090 = 1464.764... N
    r = rs.davis_resistance_n(20.0, mass_kg=101090.0, c0_n_per_kg=6.3625e-3,
                              cv_ns_per_m_kg=1.08e-4, ca_ns2_per_m2_kg=1.4918e-5)
    assert r == pytest.approx(14.4897e-3 * 101090.0, rel=1e-12)
    # opposes motion in either direction: the magnitude is even in v
    assert rs.davis_resistance_n(-20.0, mass_kg=101090.0, c0_n_per_kg=6.3625e-3,
                                 cv_ns_per_m_kg=1.08e-4, ca_ns2_per_m2_kg=1.4918e-5) == r


def test_tbt1407_loaded_freight_by_hand():
    # V = 60 km/h: w = 0.92 + 0.0048*60 + 0.000125*3600 = 0.92 + 0.288 + 0.45 = 1.658 N/kN;
    # 100 t weigh 981 kN (g = 9.81): R = 1.658 * 981 = 1626.498 N
    v = 60 / 3.6
    r = rs.tbt1407_resistance_n(v, mass_kg=100e3, a_n_per_kn=0.92, b_n_per_kn_kmh=0.0048,
                                c_n_per_kn_kmh2=0.000125)
    assert r == pytest.approx(1626.498, rel=1e-12)
    a, b, c = rs.tbt1407_to_abc(mass_kg=100e3, a_n_per_kn=0.92, b_n_per_kn_kmh=0.0048,
                                c_n_per_kn_kmh2=0.000125)
    assert a + b * v + c * v * v == pytest.approx(1626.498, rel=1e-12)
    # MA_BAOSHEN eq. 8 (re-identified): 0.785 + 4.153e-3*60 + 1.551e-6*3600 = 1.0397... N/kN
    r8 = rs.tbt1407_resistance_n(v, mass_kg=100e3, a_n_per_kn=0.785,
                                 b_n_per_kn_kmh=4.153e-3, c_n_per_kn_kmh2=1.551e-6)
    assert r8 == pytest.approx((0.785 + 0.24918 + 0.0055836) * 981.0, rel=1e-12)


def test_grade_and_curve_resistance_by_hand():
    # 12 permille uphill, 100 t: -m g sin(atan 0.012) = -981000 * 0.012 / sqrt(1.000144)
    assert rs.grade_force_n(0.012, mass_kg=100e3) == pytest.approx(
        -981000.0 * 0.012 / 1.000071997, rel=1e-9)
    assert rs.grade_force_n(-0.012, mass_kg=100e3) == pytest.approx(
        981000.0 * 0.012 / 1.000071997, rel=1e-9)
    # 600/R on R = 400 m: 1.5 N/kN * 981 kN = 1471.5 N
    assert rs.curve_resistance_600_over_r_n(1 / 400, mass_kg=100e3) == pytest.approx(
        1471.5, rel=1e-12)
    # Chou & Xia: 0.004 * (0.5 * 8.31 / 400) * 101090 = 0.004 * 0.0103875 * 101090 = 4.2003 N
    assert rs.curve_resistance_chou_xia_n(-1 / 400, mass_kg=101090.0, wheelbase_m=8.31) \
        == pytest.approx(0.004 * 0.0103875 * 101090.0, rel=1e-12)
    for law, expect in (("600_over_R", 0.6 * 981000.0), ("chou_xia", 0.004 * 0.5 * 8.31 * 1e5),
                        ("none", 0.0)):
        k = rs.curve_resistance_coefficient_n_m(law, mass_kg=1e5, wheelbase_m=8.31)
        assert k == pytest.approx(expect, rel=1e-12)
    with pytest.raises(ValueError, match="600_over_R"):
        rs.curve_resistance_coefficient_n_m("600/R", mass_kg=1e5, wheelbase_m=8.31)


def test_vectorised_over_speeds():
    v = np.array([0.0, 10.0, 20.0])
    r = rs.davis_resistance_n(v, mass_kg=1000.0, c0_n_per_kg=0.01, cv_ns_per_m_kg=0.001)
    np.testing.assert_allclose(r, [10.0, 20.0, 30.0], rtol=1e-12)
