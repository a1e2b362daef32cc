"""Running, grade and curve resistance (pure, vectorised).

Sign convention: the functions return the *magnitude* of a resistance (N, >= 0) unless the name
says ``force``; the solver applies it against the direction of motion. ``grade_force_n`` is a
signed force along the direction of travel (negative uphill).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from trainsim3d.params.resistance_coefficients import (  # noqa: F401  (re-exported)
    CURVE_RESISTANCE_LAWS, curve_resistance_coefficient_n_m, tbt1407_to_abc)
from trainsim3d.units import G_MPS2, KMH_PER_MPS


def davis_resistance_n(speed_mps, *, mass_kg, c0_n_per_kg, cv_ns_per_m_kg, ca_ns2_per_m2_kg=0.0):
    """Davis-form running resistance ``R = (c0 + cv*|v| + ca*v^2) * m``.

    Chou & Xia (2007), eq. 2, with the per-kilogram coefficients of their Table 1.

    References
    ----------
    CHOU_XIA_2007
    """
    v = np.abs(np.asarray(speed_mps, dtype=float))
    return (c0_n_per_kg + cv_ns_per_m_kg * v + ca_ns2_per_m2_kg * v * v) * mass_kg


def tbt1407_resistance_n(speed_mps, *, mass_kg, a_n_per_kn, b_n_per_kn_kmh, c_n_per_kn_kmh2):
    """Unit running resistance in N per kN of weight, ``w = a + b*V + c*V^2`` (V in km/h).

    TB/T 1407 form, as used in MA_BAOSHEN eqs. 6-8 (loaded C80: a 0.92, b 0.0048,
    c 0.000125) and CURVING_BRAKING eq. 2. Returns newtons.

    References
    ----------
    TBT_1407
    MA_BAOSHEN
    CURVING_BRAKING
    """
    v_kmh = np.abs(np.asarray(speed_mps, dtype=float)) * KMH_PER_MPS
    unit_n_per_kn = a_n_per_kn + b_n_per_kn_kmh * v_kmh + c_n_per_kn_kmh2 * v_kmh * v_kmh
    return unit_n_per_kn * mass_kg * G_MPS2 / 1000.0


def grade_force_n(grade, *, mass_kg):
    """Gravity force along the track, ``-m g sin(theta)`` with ``tan(theta) = grade``.

    ``grade`` is rise over run (uphill positive), so the force is negative uphill.
    """
    grade = np.asarray(grade, dtype=float)
    return -mass_kg * G_MPS2 * grade / np.sqrt(1.0 + grade * grade)


def curve_resistance_600_over_r_n(curvature_per_m, *, mass_kg):
    """Curve resistance ``600/R`` N per kN of weight (R in m); TB/T 1407, CURVING_BRAKING eq. 2.

    References
    ----------
    TBT_1407
    CURVING_BRAKING
    """
    return 0.6 * np.abs(np.asarray(curvature_per_m, dtype=float)) * mass_kg * G_MPS2


def curve_resistance_chou_xia_n(curvature_per_m, *, mass_kg, wheelbase_m):
    """Curve resistance of Chou & Xia (2007) eq. 3: ``0.004 * D * m`` with ``D = 0.5 w / R``.

    Taken as printed (after Garg & Dukkipati 1984), D from the wheelbase ``w`` and radius R.

    References
    ----------
    CHOU_XIA_2007
    GARG_DUKKIPATI_1984
    """
    degree = 0.5 * wheelbase_m * np.abs(np.asarray(curvature_per_m, dtype=float))
    return 0.004 * degree * mass_kg


# ---- scalar forms compiled for the 1-D kernel (the same laws, per-vehicle coefficients) ------

@njit(cache=True, inline="always")
def davis_abc_n(speed_mps, a_n, b_ns_per_m, c_ns2_per_m2):
    """Running resistance ``R = A + B |v| + C v^2`` (N) with a vehicle's coefficients (the
    Davis form of :func:`davis_resistance_n` times the mass, or :func:`tbt1407_to_abc`)."""
    return a_n + b_ns_per_m * abs(speed_mps) + c_ns2_per_m2 * speed_mps * speed_mps


@njit(cache=True, inline="always")
def curve_resistance_k_n(k_n_m, abs_curvature_per_m):
    """Curve resistance ``K |curvature|`` (N) with the coefficient of
    :func:`curve_resistance_coefficient_n_m` (600/R: ``K = 0.6 m g``)."""
    return k_n_m * abs_curvature_per_m


@njit(cache=True, inline="always")
def grade_force_sin_n(mass_kg, sin_grade):
    """Gravity along the track from the sine of the gradient, ``-m g sin(theta)`` (N), the
    form of :func:`grade_force_n` for a profile that stores ``sin(theta)``."""
    return -mass_kg * G_MPS2 * sin_grade
