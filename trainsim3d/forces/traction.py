"""Traction and dynamic-brake effort of locomotives, and the adhesion limit.

Scalar functions compiled with numba so that the 1-D solver kernel and Python callers use the
same code; wrap them with ``numpy.vectorize`` for arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from trainsim3d.units import G_MPS2

MIN_POWER_SPEED_MPS = 1.0
"""Below this speed the power limit is evaluated at this speed (no infinite force at rest)."""

DYNAMIC_BRAKE_FADE_MPS = 2.8
"""Dynamic brake fades linearly to zero below this speed."""


@njit(cache=True, inline="always")
def power_limited_traction_n(speed_mps, notch_fraction, max_force_n, max_power_w):
    """Tractive effort ``(n/N) * min(F_max, P_max / max(|v|, 1 m/s))``.

    The usual constant-force / constant-power envelope of an electric locomotive (Chou & Xia
    2007, Fig. 1; the declared model of ``docs/measured-run-format.md``), scaled linearly by
    the notch fraction ``n/N`` in [0, 1]. Returns a force along the direction of travel (N).

    References
    ----------
    CHOU_XIA_2007
    """
    if notch_fraction <= 0.0:
        return 0.0
    speed = max(abs(speed_mps), MIN_POWER_SPEED_MPS)
    return notch_fraction * min(max_force_n, max_power_w / speed)


@njit(cache=True, inline="always")
def dynamic_brake_fade(speed_mps):
    """Fade of the dynamic brake at low speed, ``min(1, |v| / 2.8 m/s)`` (format's declared
    model): full above 2.8 m/s, linear to zero at standstill."""
    return min(1.0, abs(speed_mps) / DYNAMIC_BRAKE_FADE_MPS)


@njit(cache=True, inline="always")
def power_limited_dynamic_brake_n(speed_mps, notch_fraction, max_force_n, max_power_w):
    """Dynamic-brake effort magnitude ``(n/N) min(F, P/max(v,1)) min(1, v/2.8 m/s)`` (N, >= 0).

    Same envelope as traction, faded to zero at standstill (format's declared model).
    """
    if notch_fraction <= 0.0:
        return 0.0
    speed = abs(speed_mps)
    fade = dynamic_brake_fade(speed_mps)
    return notch_fraction * min(max_force_n, max_power_w / max(speed, MIN_POWER_SPEED_MPS)) * fade


@njit(cache=True, error_model="numpy")
def notch_table_effort_n(speed_mps, notch_fraction, speeds_mps, forces_n, i, count, rows):
    """Effort from notch-speed tables (Chou & Xia 2007, Fig. 1; TRAIN_TRACK_2016 section 4.2).

    ``forces_n[i, r, :count]`` is the effort at notch ``r + 1`` against ``speeds_mps[i,
    :count]`` (ascending; held constant beyond the ends). With ``rows == 1`` the single row is
    the full-notch curve and the effort scales with ``n/N``; with ``rows == N`` (the number of
    notches) each notch has its own curve and a fractional notch interpolates linearly between the two
    neighbouring notch curves (notch 0 giving zero). Returns a force magnitude (N).

    References
    ----------
    CHOU_XIA_2007
    TRAIN_TRACK_2016
    """
    if notch_fraction <= 0.0 or count == 0:
        return 0.0
    v = abs(speed_mps)
    j = 0
    while j < count - 2 and speeds_mps[i, j + 1] < v:
        j += 1
    if count == 1:
        w = 0.0
        j1 = 0
    else:
        j1 = j + 1
        w = (v - speeds_mps[i, j]) / (speeds_mps[i, j1] - speeds_mps[i, j])
        w = min(max(w, 0.0), 1.0)
    if rows == 1:
        return notch_fraction * (forces_n[i, 0, j] + w * (forces_n[i, 0, j1] - forces_n[i, 0, j]))
    notch = min(notch_fraction, 1.0) * rows
    lo = min(int(notch), rows)
    frac = notch - lo
    f_lo = 0.0
    if lo >= 1:
        f_lo = forces_n[i, lo - 1, j] + w * (forces_n[i, lo - 1, j1] - forces_n[i, lo - 1, j])
    f_hi = f_lo
    if lo < rows:
        f_hi = forces_n[i, lo, j] + w * (forces_n[i, lo, j1] - forces_n[i, lo, j])
    return f_lo + frac * (f_hi - f_lo)


@njit(cache=True, inline="always")
def adhesion_limit_n(mass_kg, adhesion_coefficient):
    """Largest wheel-rail tangential force of a locomotive, ``mu * m * g`` (N)."""
    return adhesion_coefficient * mass_kg * G_MPS2


def tractive_effort_curve(speeds_mps, *, max_force_n, max_power_w, notch_fraction=1.0):
    """Vectorised :func:`power_limited_traction_n` for plotting and tests."""
    f = np.vectorize(lambda v: power_limited_traction_n(v, notch_fraction, max_force_n,
                                                        max_power_w))
    return f(np.asarray(speeds_mps, dtype=float))


def locomotive_effort_n(traction, *, speed_mps: float, notch_fraction: float) -> float:
    """Signed wheel-rail effort of a locomotive: traction positive, dynamic brake negative (N).

    *traction* is a vehicle's :class:`~trainsim3d.params.specs.TractionSpec`; the notch
    fraction ``n/N`` is in [-1, 1] (negative: dynamic brake). The envelope is the one the 1-D
    kernel evaluates for that law (:func:`power_limited_traction_n`,
    :func:`power_limited_dynamic_brake_n`, or :func:`notch_table_effort_n` with the
    dynamic-brake table faded by :func:`dynamic_brake_fade`); the adhesion cap of the 1-D engine
    is not applied here (a 3-D model gets its adhesion limit from the wheel-rail contact).

    References
    ----------
    CHOU_XIA_2007
    TRAIN_TRACK_2016
    """
    nf = float(notch_fraction)
    if nf == 0.0:
        return 0.0
    v = float(speed_mps)
    if traction.law == "power_limited":
        if nf > 0.0:
            return float(power_limited_traction_n(v, nf, traction.max_force_n,
                                                  traction.max_power_w))
        return -float(power_limited_dynamic_brake_n(v, -nf, traction.max_dynamic_brake_n,
                                                    traction.max_dynamic_brake_power_w))
    speeds, forces = ((traction.table_speed_mps, traction.table_force_n) if nf > 0.0
                      else (traction.db_table_speed_mps, traction.db_table_force_n))
    if not speeds:
        return 0.0
    rows = np.atleast_2d(np.asarray(forces, dtype=float))
    effort = float(notch_table_effort_n(v, abs(nf), np.asarray(speeds, dtype=float)[None, :],
                                        rows[None, :, :], 0, len(speeds), rows.shape[0]))
    return effort if nf > 0.0 else -effort * float(dynamic_brake_fade(v))
