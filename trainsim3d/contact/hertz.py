"""Hertz normal contact: ellipse from curvatures, penetration-based normal force.

Gap between the undeformed surfaces near the contact point (Kalker's convention):
``h(x, y) = A x^2 + B y^2 - penetration``, ``A = (1/R1x + 1/R2x) / 2`` along the rolling
direction ``x`` and ``B = (1/R1y + 1/R2y) / 2`` laterally (1/m, both positive for a convex pair).

For identical elastic materials ``E* = G / (1 - nu)`` (with ``1/E* = sum (1 - nu_i^2) / E_i``).
Semi-axes from Hertz's solution (Johnson, *Contact Mechanics*, 1985, section 4.2,
eqs. 4.39-4.41), with ``e^2 = 1 - g^2`` and ``g`` the ratio of the minor to the major semi-axis:

* ``A_min / A_max = (K(e) - E(e)) / (E(e)/g^2 - K(e))`` (curvature ratio fixes ``g``),
* ``a_major^3 = 3 N (K - E) / (2 pi E* e^2 A_min)``, ``a_minor = g a_major``,
* approach ``delta = 3 N K(e) / (2 pi E* a_major)``;

K and E are the complete elliptic integrals of the first and second kind of modulus ``e``.
Hertz's coefficients ``m, n`` are the semi-axes over ``(3 N / (4 E* (A + B)))^(1/3)`` as
functions of ``cos(theta) = |A - B| / (A + B)``.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ellipe, ellipk

from trainsim3d.errors import InputError


def _curvature_ratio(g: np.ndarray) -> np.ndarray:
    """``A_min / A_max`` as a function of the semi-axis ratio ``g`` in (0, 1]."""
    m = 1.0 - g * g  # parameter m = e^2 (scipy convention)
    k_int = ellipk(m)
    e_int = ellipe(m)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = (k_int - e_int) / (e_int / (g * g) - k_int)
    return np.where(g >= 1.0 - 1e-12, 1.0, ratio)


def semi_axis_ratio(curvature_ratio: np.ndarray | float) -> np.ndarray:
    """Solve the minor/major semi-axis ratio ``g`` from ``A_min / A_max`` in (0, 1].

    Bisection on ``log g`` (the ratio is monotonic in ``g``), 60 halvings: relative accuracy
    about 1e-15 in ``g`` for ratios down to 1e-8.
    """
    ratio = np.asarray(curvature_ratio, dtype=float)
    lo = np.full(ratio.shape, np.log(1e-6))
    hi = np.zeros(ratio.shape)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        too_round = _curvature_ratio(np.exp(mid)) > ratio
        hi = np.where(too_round, mid, hi)
        lo = np.where(too_round, lo, mid)
    return np.exp(0.5 * (lo + hi))


def effective_modulus_pa(shear_modulus_pa: float, poisson: float) -> float:
    """``E* = G / (1 - nu)`` for wheel and rail of the same steel (Johnson eq. 4.22)."""
    return shear_modulus_pa / (1.0 - poisson)


def hertz_ellipse(curvature_x_per_m: np.ndarray | float, curvature_y_per_m: np.ndarray | float,
                  *, normal_force_n: np.ndarray | float, shear_modulus_pa: float = 82e9,
                  poisson: float = 0.28) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hertz contact ellipse and approach from the curvature sums.

    Parameters
    ----------
    curvature_x_per_m, curvature_y_per_m : array_like
        ``A`` and ``B`` of the gap ``A x^2 + B y^2`` (half the curvature sums), 1/m, > 0.
    normal_force_n : array_like
        Normal force N >= 0.

    Returns
    -------
    a_m, b_m, approach_m : numpy.ndarray
        Semi-axis along ``x`` (rolling), along ``y`` (lateral), and the elastic approach.
    """
    a_curv = np.asarray(curvature_x_per_m, dtype=float)
    b_curv = np.asarray(curvature_y_per_m, dtype=float)
    force = np.asarray(normal_force_n, dtype=float)
    if np.any(~(a_curv > 0.0)) or np.any(~(b_curv > 0.0)):
        raise InputError("Hertz contact: curvatures A and B must be positive (convex pair), got "
                         f"A={a_curv!r}, B={b_curv!r} 1/m")
    if np.any(force < 0.0) or np.any(~np.isfinite(force)):
        raise InputError(f"Hertz contact: normal_force_n must be >= 0, got {force!r}")
    e_star = effective_modulus_pa(shear_modulus_pa, poisson)
    a_min = np.minimum(a_curv, b_curv)
    a_max = np.maximum(a_curv, b_curv)
    g = semi_axis_ratio(a_min / a_max)
    m = 1.0 - g * g
    k_int, e_int = ellipk(m), ellipe(m)
    # (K - E)/e^2 -> pi/4 as e -> 0 (circle); use the series to avoid 0/0
    with np.errstate(invalid="ignore", divide="ignore"):
        k_minus_e_over_m = np.where(m > 1e-8, (k_int - e_int) / m, np.pi / 4.0 * (1 + 0.375 * m))
    major = (3.0 * force * k_minus_e_over_m / (2.0 * np.pi * e_star * a_min)) ** (1.0 / 3.0)
    minor = g * major
    with np.errstate(invalid="ignore", divide="ignore"):
        approach = np.where(major > 0.0, 3.0 * force * k_int / (2.0 * np.pi * e_star * major), 0.0)
    # the major axis lies along the direction of the smaller curvature
    a_m = np.where(a_curv <= b_curv, major, minor)
    b_m = np.where(a_curv <= b_curv, minor, major)
    return a_m, b_m, approach


def hertz_m_n(theta_rad: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Hertz coefficients ``m`` (major) and ``n`` (minor) for ``cos(theta) = |A-B|/(A+B)``."""
    theta = np.asarray(theta_rad, dtype=float)
    cos_t = np.cos(theta)
    a_sum = 1.0
    a_min = 0.5 * a_sum * (1.0 - cos_t)
    a_max = 0.5 * a_sum * (1.0 + cos_t)
    e_star = 1.0
    force = 1.0
    a_m, b_m, _ = hertz_ellipse(a_max, a_min, normal_force_n=force,
                                shear_modulus_pa=e_star * (1 - 0.25), poisson=0.25)
    scale = (3.0 * force / (4.0 * e_star * a_sum)) ** (1.0 / 3.0)
    return np.maximum(a_m, b_m) / scale, np.minimum(a_m, b_m) / scale


def hertz_stiffness(curvature_x_per_m: np.ndarray | float, curvature_y_per_m: np.ndarray | float,
                    *, shear_modulus_pa: float = 82e9, poisson: float = 0.28) -> np.ndarray:
    """``K_H`` of ``N = K_H * delta^(3/2)`` for the given curvatures (N/m^1.5).

    From :func:`hertz_ellipse` at unit force: ``delta ∝ N^(2/3)``, so ``K_H = delta_1^(-3/2)``.
    """
    _, _, approach = hertz_ellipse(curvature_x_per_m, curvature_y_per_m, normal_force_n=1.0,
                                   shear_modulus_pa=shear_modulus_pa, poisson=poisson)
    return approach ** -1.5


def hertz_normal_force(penetration_m: np.ndarray | float, *, stiffness: np.ndarray | float,
                       penetration_rate_mps: np.ndarray | float = 0.0,
                       damping_s_per_m: float = 0.0) -> np.ndarray:
    """Normal force from penetration for multibody integration (Hunt & Crossley damping).

    ``N = K_H delta^(3/2) (1 + chi * d(delta)/dt)`` for ``delta > 0``, else 0, and never
    negative (Hunt & Crossley, J. Appl. Mech. 42 (1975) 440-445): the damping term vanishes
    with the penetration, so the force is continuous at first contact and at separation.
    ``chi`` (s/m) relates to the coefficient of restitution ``e`` at impact speed ``v0`` by
    ``chi ≈ 3 (1 - e) / (2 v0)``.

    References
    ----------
    HUNT_CROSSLEY_1975
    """
    delta = np.asarray(penetration_m, dtype=float)
    rate = np.asarray(penetration_rate_mps, dtype=float)
    if damping_s_per_m < 0.0:
        raise InputError(f"Hertz normal force: damping_s_per_m must be >= 0, got "
                         f"{damping_s_per_m!r}")
    pos = np.maximum(delta, 0.0)
    force = np.asarray(stiffness) * pos ** 1.5 * (1.0 + damping_s_per_m * rate)
    return np.maximum(force, 0.0)
