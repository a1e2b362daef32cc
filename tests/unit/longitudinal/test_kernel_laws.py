"""The 1-D kernel uses the force laws of ``trainsim3d.forces`` (no copies of its own).

The scalar compiled forms the kernel calls are checked on a grid against the vectorised laws
of ``forces`` and their closed forms; and the kernel's source is checked for the calls and for
the absence of inlined law constants.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from trainsim3d.forces import resistance as rs
from trainsim3d.forces import traction as tr
from trainsim3d.longitudinal import kernel
from trainsim3d.units import G_MPS2

SPEEDS = np.concatenate([-np.geomspace(1e-3, 60.0, 40), [0.0], np.geomspace(1e-3, 60.0, 40)])


def test_davis_abc_equals_the_davis_law_times_the_mass():
    # (c0 + cv v + ca v^2) m against c0 m + cv m |v| + ca m v^2: the same sum, distributed; the
    # two roundings differ by a few ulps of the largest term, 1e-14 relative
    m, c0, cv, ca = 80e3, 7.6e-3, 1.1e-4, 6e-6
    law = rs.davis_resistance_n(SPEEDS, mass_kg=m, c0_n_per_kg=c0, cv_ns_per_m_kg=cv,
                                ca_ns2_per_m2_kg=ca)
    kern = np.array([rs.davis_abc_n(v, c0 * m, cv * m, ca * m) for v in SPEEDS])
    np.testing.assert_allclose(kern, law, rtol=1e-14)


def test_davis_abc_with_tbt1407_coefficients_equals_the_tbt1407_law():
    # TB/T 1407 in N/kN with V in km/h, converted once to A, B, C: equal to rounding (1e-13,
    # the km/h factors 3.6 and 3.6^2 applied to the coefficients instead of the speed)
    kw = dict(a_n_per_kn=0.92, b_n_per_kn_kmh=0.0048, c_n_per_kn_kmh2=0.000125)
    a, b, c = rs.tbt1407_to_abc(mass_kg=100e3, **kw)
    law = rs.tbt1407_resistance_n(SPEEDS, mass_kg=100e3, **kw)
    kern = np.array([rs.davis_abc_n(v, a, b, c) for v in SPEEDS])
    np.testing.assert_allclose(kern, law, rtol=1e-13)


@pytest.mark.parametrize("law", ["600_over_R", "chou_xia", "none"])
def test_curve_resistance_k_equals_the_curve_laws(law):
    curv = np.linspace(0.0, 1 / 150.0, 31)
    m, w = 100e3, 8.31
    k = rs.curve_resistance_coefficient_n_m(law, mass_kg=m, wheelbase_m=w)
    kern = np.array([rs.curve_resistance_k_n(k, c) for c in curv])
    if law == "600_over_R":
        ref = rs.curve_resistance_600_over_r_n(curv, mass_kg=m)
    elif law == "chou_xia":
        ref = rs.curve_resistance_chou_xia_n(curv, mass_kg=m, wheelbase_m=w)
    else:
        ref = np.zeros_like(curv)
    np.testing.assert_allclose(kern, ref, rtol=1e-14, atol=0.0)


def test_grade_force_from_the_sine_equals_the_grade_law():
    grades = np.linspace(-0.04, 0.04, 41)
    sines = grades / np.sqrt(1 + grades ** 2)
    kern = np.array([rs.grade_force_sin_n(90e3, s) for s in sines])
    np.testing.assert_allclose(kern, rs.grade_force_n(grades, mass_kg=90e3), rtol=1e-14,
                               atol=1e-9)


def test_dynamic_brake_fade_and_adhesion_limit_closed_forms():
    fade = np.array([tr.dynamic_brake_fade(v) for v in SPEEDS])
    np.testing.assert_array_equal(fade, np.minimum(1.0, np.abs(SPEEDS) / 2.8))
    # the power-limited dynamic brake is its envelope times the same fade
    for v in SPEEDS:
        envelope = min(400e3, 5e6 / max(abs(v), 1.0))
        assert tr.power_limited_dynamic_brake_n(v, 0.5, 400e3, 5e6) == pytest.approx(
            0.5 * envelope * min(1.0, abs(v) / 2.8), rel=1e-15)
    assert tr.adhesion_limit_n(120e3, 0.3) == pytest.approx(0.3 * 120e3 * G_MPS2, rel=1e-15)


def test_the_kernel_calls_the_laws_and_has_no_copies():
    source = inspect.getsource(kernel.advance.py_func)
    for name in ("davis_abc_n(", "curve_resistance_k_n(", "grade_force_sin_n(",
                 "adhesion_limit_n(", "dynamic_brake_fade(", "power_limited_traction_n(",
                 "power_limited_dynamic_brake_n(", "notch_table_effort_n(", "block_friction(",
                 "slew_toward(", "fill_toward(", "chain_forces_n("):
        assert name in source, name
    for copy in ("2.8", "G_MPS2", "abs(vi) / 2.8", "* vi * vi"):
        assert copy not in source, copy
