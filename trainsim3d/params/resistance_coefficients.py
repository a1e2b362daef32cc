"""Coefficients of the running- and curve-resistance laws from a vehicle file's numbers.

The vehicle loader turns a file's resistance block into the coefficients of the Davis form
``R = A + B |v| + C v^2`` (N, N s/m, N s^2/m^2) and of ``R_curve = K |curvature|`` (N m); the
laws that use them are :mod:`trainsim3d.forces.resistance` (which re-exports these functions)
and the 1-D kernel. They live here, below ``forces`` in the layering, so that ``params``
imports no force module.

References
----------
TBT_1407 (unit resistance ``w = a + b V + c V^2``, N/kN, V in km/h; the ``600/R`` curve law).
MA_BAOSHEN, eqs. 6-8 (TB/T 1407 as used there).
CURVING_BRAKING, eq. 2.
CHOU_XIA_2007, eq. 3 (the ``chou_xia`` curve law).
GARG_DUKKIPATI_1984 (the source of CHOU_XIA_2007 eq. 3).
"""

from __future__ import annotations

from trainsim3d.errors import unknown_name_error
from trainsim3d.units import G_MPS2, KMH_PER_MPS


def tbt1407_to_abc(*, mass_kg, a_n_per_kn, b_n_per_kn_kmh, c_n_per_kn_kmh2):
    """Convert TB/T 1407 coefficients to ``R = A + B*|v| + C*v^2`` with v in m/s (N, N s/m, ...).

    References
    ----------
    TBT_1407
    """
    weight_kn = mass_kg * G_MPS2 / 1000.0
    return (a_n_per_kn * weight_kn, b_n_per_kn_kmh * weight_kn * KMH_PER_MPS,
            c_n_per_kn_kmh2 * weight_kn * KMH_PER_MPS ** 2)


CURVE_RESISTANCE_LAWS = ("600_over_R", "chou_xia", "none")


def curve_resistance_coefficient_n_m(law: str, *, mass_kg: float, wheelbase_m: float) -> float:
    """Coefficient K of a curve law written as ``R_curve = K * |curvature|`` (N m)."""
    if law == "600_over_R":
        return 0.6 * mass_kg * G_MPS2
    if law == "chou_xia":
        return 0.004 * 0.5 * wheelbase_m * mass_kg
    if law == "none":
        return 0.0
    raise unknown_name_error("curve resistance law", law, CURVE_RESISTANCE_LAWS)
