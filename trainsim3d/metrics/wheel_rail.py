"""Wheel-rail safety and wear indices from force histories (pure, vectorised, SI units).

Sign conventions follow the 3-D outputs: ``Q`` is the rail's force on the wheel normal to the
track plane (positive up, i.e. the wheel load), ``Y`` the rail's force on the wheel along the
track's lateral axis (positive to the left). The derailment coefficient is a magnitude ratio
``|Y|/Q``; for the flange-climb check of a particular wheel the sign that pushes that wheel's
flange against its rail matters, and :func:`derailment_coefficient` offers it (``side``).

References
----------
NADAL_1908 (the flange-climb limit).
PRUDHOMME_1967 (the track-shift limit).
EN_14363 (2 m sliding means of Y/Q and sum Y).
AAR_MSRP, Section C, M-1001, Chapter XI (50 ms windows).
CURVING_BRAKING, eq. 5 (the traction ratio).
"""

from __future__ import annotations

import math

import numpy as np

from trainsim3d.errors import InputError


def _as_array(name: str, value, *, allow_inf: bool = False) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    good = ~np.isnan(a) if allow_inf else np.isfinite(a)
    if a.size and not np.all(good):
        bad = int(np.flatnonzero(~good.ravel())[0])
        raise InputError(f"{name}: sample {bad} is not finite ({a.ravel()[bad]!r})")
    return a


def derailment_coefficient(y_n, q_n, *, min_load_n: float = 1000.0, side: str | None = None
                           ) -> np.ndarray:
    """Derailment coefficient ``Y/Q`` of one wheel, sample by sample.

    ``|Y|/Q`` when ``side`` is None. For the flange-climb ratio of a named wheel the sign
    matters: the left wheel's flange touches the left rail when the wheelset moves left, and
    the rail then pushes the wheel to the right (``Y < 0``), so its ratio is ``-Y/Q``; for the
    right wheel it is ``+Y/Q``. Where the wheel is (nearly) lifted, ``Q < min_load_n``, the
    ratio has no meaning and the result is ``inf``: a lifted wheel is flagged, never hidden as
    a small number.
    """
    y = _as_array("Y", y_n)
    q = _as_array("Q", q_n)
    if y.shape != q.shape:
        raise InputError(f"Y and Q have different shapes {y.shape} and {q.shape}")
    if side not in (None, "left", "right"):
        raise InputError(f"wheel side '{side}' is not valid; valid: left, right")
    num = np.abs(y) if side is None else (-y if side == "left" else y)
    out = np.full(q.shape, np.inf)
    ok = q >= min_load_n
    out[ok] = num[ok] / q[ok]
    return out


def sliding_mean_distance(values, distance_m, *, window_m: float = 2.0) -> np.ndarray:
    """Sliding mean over a travelled distance window (EN 14363: 2 m), centred, per sample.

    ``distance_m`` must be non-decreasing. The mean of the samples whose distance lies within
    ``[d - w/2, d + w/2]`` is given at each sample (the window is clipped at the record's ends).
    An infinite sample (a lifted wheel's Y/Q) makes every window that holds it infinite.

    References
    ----------
    EN_14363
    """
    v = _as_array("values", values, allow_inf=True)
    d = _as_array("distance_m", distance_m)
    if v.shape != d.shape or v.ndim != 1:
        raise InputError("sliding mean: values and distance_m must be 1-D of the same length")
    if not (window_m > 0.0):
        raise InputError(f"sliding mean window {window_m!r} m; expected > 0")
    if np.any(np.diff(d) < 0.0):
        raise InputError("sliding mean: distance_m must not decrease")
    finite = np.where(np.isfinite(v), v, 0.0)
    csum = np.concatenate([[0.0], np.cumsum(finite)])
    # edges widened by a rounding allowance, so that a sample lying on an edge on paper (a
    # uniform grid) is always inside: the window holds the same count of samples everywhere
    half = 0.5 * window_m + 1e-9 * window_m + 8.0 * np.finfo(float).eps * float(np.abs(d).max(
        initial=0.0))
    lo = np.searchsorted(d, d - half, side="left")
    hi = np.searchsorted(d, d + half, side="right")
    mean = (csum[hi] - csum[lo]) / (hi - lo)
    inf_count = np.concatenate([[0], np.cumsum(~np.isfinite(v))])
    mean[(inf_count[hi] - inf_count[lo]) > 0] = np.inf
    return mean


def sliding_mean_time(values, time_s, *, window_s: float = 0.05) -> np.ndarray:
    """Sliding mean over a time window (AAR M-1001: 50 ms), centred, per sample.

    References
    ----------
    AAR_MSRP
    """
    return sliding_mean_distance(values, time_s, window_m=window_s)


def nadal_limit(flange_angle_rad, friction) -> np.ndarray:
    """Nadal's flange-climb limit ``(tan g - mu) / (1 + mu tan g)``.

    The ratio Y/Q at which the flange contact, at angle ``g`` to the horizontal with friction
    ``mu``, is in limiting equilibrium with the wheel sliding down the flange.

    References
    ----------
    NADAL_1908
    """
    g = _as_array("flange angle", flange_angle_rad)
    mu = _as_array("friction", friction)
    if np.any((g <= 0.0) | (g >= 0.5 * math.pi)) or np.any(mu < 0.0):
        raise InputError("Nadal limit: flange angle must lie in (0, 90) deg and friction >= 0")
    t = np.tan(g)
    return (t - mu) / (1.0 + mu * t)


def unloading_rate(q_wheel_n, q_other_wheel_n=None, *, static_load_n: float | None = None
                   ) -> np.ndarray:
    """Wheel unloading rate ``dQ/Qbar`` of one wheel.

    With ``static_load_n`` (the wheel's static load, GB/T 5599's reference):
    ``(Q_static - Q) / Q_static``. Otherwise the instantaneous mean of the wheelset's two wheels
    is the reference: ``(Qbar - Q)/Qbar`` with ``Qbar = (Q + Q_other)/2``. Positive means
    unloaded; 1 means lifted.

    References
    ----------
    GB_T_5599
    """
    q = _as_array("Q", q_wheel_n)
    if static_load_n is not None:
        if not (static_load_n > 0.0):
            raise InputError(f"static wheel load {static_load_n!r} N; expected > 0")
        return (static_load_n - q) / static_load_n
    if q_other_wheel_n is None:
        raise InputError("unloading rate needs the other wheel's load or the static load")
    qo = _as_array("Q of the other wheel", q_other_wheel_n)
    mean = 0.5 * (q + qo)
    out = np.full(q.shape, np.nan)
    ok = mean > 0.0
    out[ok] = (mean[ok] - q[ok]) / mean[ok]
    return out


def wheelset_lateral_force_n(y_left_n, y_right_n) -> np.ndarray:
    """Wheelset lateral force ``H = Y_left + Y_right`` (sum Y on the axle, track frame)."""
    return _as_array("Y left", y_left_n) + _as_array("Y right", y_right_n)


def prudhomme_limit_n(axle_load_n, *, alpha: float = 0.85) -> np.ndarray:
    """Prud'homme's track-shift limit ``alpha (10 kN + P/3)`` for an axle load P (N).

    ``alpha = 1`` in the original; railways use 0.85 for freight wagons.

    References
    ----------
    PRUDHOMME_1967
    """
    p = _as_array("axle load", axle_load_n)
    return alpha * (10e3 + p / 3.0)


def wear_number_n(creep_force_x_n, creepage_x, creep_force_y_n, creepage_y,
                  spin_moment_nm=None, spin_per_m=None) -> np.ndarray:
    """Wear number ``T gamma = Tx gx + Ty gy (+ Mz phi)`` (J/m = N).

    Creep forces and creepages must be defined in the same frame with the same sign
    convention (force opposing slip gives a non-negative product).
    """
    out = (np.abs(_as_array("Tx", creep_force_x_n) * _as_array("gx", creepage_x))
           + np.abs(_as_array("Ty", creep_force_y_n) * _as_array("gy", creepage_y)))
    if spin_moment_nm is not None and spin_per_m is not None:
        out = out + np.abs(_as_array("Mz", spin_moment_nm) * _as_array("spin", spin_per_m))
    return out


def wear_power_w(wear_number, speed_mps) -> np.ndarray:
    """Wear power ``P = T gamma V`` (W): the frictional power dissipated in the contact."""
    return _as_array("wear number", wear_number) * _as_array("speed", speed_mps)


def traction_ratio(creep_force_x_n, creep_force_y_n, normal_force_n, *,
                   min_load_n: float = 1000.0) -> np.ndarray:
    """Traction ratio ``T/N = sqrt(Tx^2 + Ty^2) / N`` (curving under braking study, eq. 5)."""
    tx = _as_array("Tx", creep_force_x_n)
    ty = _as_array("Ty", creep_force_y_n)
    n = _as_array("N", normal_force_n)
    out = np.full(n.shape, np.inf)
    ok = n >= min_load_n
    out[ok] = np.hypot(tx[ok], ty[ok]) / n[ok]
    return out
