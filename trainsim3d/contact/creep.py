"""Creep-force laws of wheel-rail rolling contact (plain reference implementations).

Conventions (Kalker's): ``x`` is the rolling direction, ``y`` lateral in the contact plane,
``z`` the contact normal; ``a_m`` is the semi-axis along ``x``, ``b_m`` along ``y``. Creepages
are those of the **wheel relative to the rail** (rigid slip velocity over the rolling speed):
``creepage_x`` (xi), ``creepage_y`` (eta), ``spin_per_m`` (phi, 1/m). The returned forces
``(Fx, Fy, Mz)`` act **on the wheel** (exerted by the rail) in the same contact axes, so in the
linear regime ``Fx = -G a b C11 xi`` (Kalker 1990, eq. (1.2) and Table E.3); the rail receives
the opposite forces.

Laws (select by name in :func:`creep_forces` or pass a callable with the same keywords):

``kalker_linear``
    ``Fx = -G c^2 C11 xi``, ``Fy = -G c^2 C22 eta - G c^3 C23 phi``,
    ``Mz = G c^3 C23 eta - G c^4 C33 phi``, ``c^2 = a b`` (Kalker 1990, Table E.3;
    ``C33`` from the simplified theory, see :func:`spin_moment_coefficient`).
``shen_hedrick_elkins``
    Kalker's linear forces scaled so that their resultant ``F`` becomes
    ``mu N [u - u^2/3 + u^3/27]`` with ``u = F / (mu N)`` for ``u < 3``, else ``mu N``
    (Shen, Hedrick & Elkins, VSD 12 (1983) 79-83).
``fastsim``
    Kalker's simplified theory (Kalker, VSD 11 (1982) 1-13), flexibilities
    ``L1 = 8a/(3 C11 G)``, ``L2 = 8a/(3 C22 G)``, ``L3 = pi a sqrt(a/b)/(4 C23 G)``, traction
    bound ``mu p(x, y)`` with the Hertzian (elliptic) pressure by default or the original
    parabolic one; velocity-dependent friction optional.
``polach``
    Polach's method (VSD Suppl. 33 (1999) 728-739; Wear 258 (2005) 992-1000):
    ``F = 2 mu N / pi [kA eps/(1 + (kA eps)^2) + atan(kS eps)]``,
    ``eps = (2/3) C pi a^2 b s / (mu N)``, spin lateral force with ``K_M``, and friction
    ``mu = mu0 [(1 - A) exp(-B w) + A]`` with ``w`` the slip velocity (MA_BAOSHEN eqs. 17-18).
``falling_friction``
    Shen-Hedrick-Elkins with friction falling with the slip velocity,
    ``mu = mu_s [(1 - A) exp(-B w) + A]`` (``A = mu_kin / mu_s``), as TRAIN_TRACK_2016 section 4.1
    eq. (2) does (there ``mu_s`` 0.45 dry, 0.25 wet).

References
----------
KALKER_1990
SHEN_HEDRICK_ELKINS_1983
KALKER_1982
POLACH_1999
POLACH_2005
MA_BAOSHEN
TRAIN_TRACK_2016
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from trainsim3d.errors import InputError, unknown_name_error

# Kalker 1990, Table E.3 (as tabulated in CONTACT's m_hertz.f90, Vollebregt, Apache-2.0).
# Index [side, row, coefficient, nu]: side 0 for a/b = g <= 1, side 1 for b/a = g <= 1;
# row i for g = 0.1 (i + 1); coefficient C11, C22, C23; nu = 0, 0.25, 0.5.
_G_NODES = np.round(np.arange(1, 11) * 0.1, 10)
_NU_NODES = np.array([0.0, 0.25, 0.5])
KALKER_TABLE = np.array([
    [[[2.51, 3.31, 4.85], [2.51, 2.52, 2.53], [.334, .473, .731]],
     [[2.59, 3.37, 4.81], [2.59, 2.63, 2.66], [.483, .603, .809]],
     [[2.68, 3.44, 4.80], [2.68, 2.75, 2.81], [.607, .715, .889]],
     [[2.78, 3.53, 4.82], [2.78, 2.88, 2.98], [.720, .823, .977]],
     [[2.88, 3.62, 4.83], [2.88, 3.01, 3.14], [.827, .929, 1.07]],
     [[2.98, 3.72, 4.91], [2.98, 3.14, 3.31], [.930, 1.03, 1.18]],
     [[3.09, 3.81, 4.97], [3.09, 3.28, 3.48], [1.03, 1.14, 1.29]],
     [[3.19, 3.91, 5.05], [3.19, 3.41, 3.65], [1.13, 1.25, 1.40]],
     [[3.29, 4.01, 5.12], [3.29, 3.54, 3.82], [1.23, 1.36, 1.51]],
     [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63]]],
    [[[10.7, 11.7, 12.9], [10.7, 12.8, 16.0], [12.2, 14.6, 18.0]],
     [[6.96, 7.78, 8.82], [6.96, 8.14, 9.79], [5.72, 6.63, 7.89]],
     [[5.57, 6.34, 7.34], [5.57, 6.40, 7.51], [3.79, 4.32, 5.01]],
     [[4.84, 5.57, 6.57], [4.84, 5.48, 6.31], [2.88, 3.24, 3.70]],
     [[4.37, 5.10, 6.11], [4.37, 4.90, 5.56], [2.35, 2.62, 2.96]],
     [[4.06, 4.78, 5.80], [4.06, 4.50, 5.04], [2.01, 2.23, 2.50]],
     [[3.82, 4.54, 5.58], [3.82, 4.21, 4.67], [1.76, 1.95, 2.18]],
     [[3.65, 4.36, 5.42], [3.65, 3.99, 4.39], [1.58, 1.75, 1.94]],
     [[3.51, 4.22, 5.30], [3.51, 3.81, 4.16], [1.44, 1.59, 1.77]],
     [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63]]],
])


def _nu_weights(poisson: float) -> np.ndarray:
    """Quadratic Lagrange weights on the nodes nu = 0, 0.25, 0.5 (exact at the nodes)."""
    nu = poisson
    return np.array([(nu - 0.25) * (nu - 0.5) / ((0.0 - 0.25) * (0.0 - 0.5)),
                     (nu - 0.0) * (nu - 0.5) / ((0.25 - 0.0) * (0.25 - 0.5)),
                     (nu - 0.0) * (nu - 0.25) / ((0.5 - 0.0) * (0.5 - 0.25))])


def _asymptotes(g: np.ndarray, nu: float, side: np.ndarray) -> np.ndarray:
    """Kalker's asymptotic coefficients for g -> 0 (Kalker 1990, Table E.3 footnotes).

    a/b = g -> 0: C11 = pi^2 / (4 (1 - nu)), C22 = pi^2 / 4,
    C23 = pi sqrt(g) / (3 (1 - nu)) [1 + nu (ln(16/g) - 5)].
    b/a = g -> 0, L = ln(16/g^2): C11 = 2 pi / ((L - 2 nu) g) [1 + (3 - ln 4)/(L - 2 nu)],
    C22 = 2 pi / g [1 + (1 - nu)(3 - ln 4)/((1 - nu) L + 2 nu)] / ((1 - nu) L + 2 nu),
    C23 = 2 pi / (3 g^1.5 ((1 - nu) L - 2 + 4 nu)).

    References
    ----------
    KALKER_1990
    """
    out = np.empty(g.shape + (3,))
    narrow = side == 0
    gn = g[narrow]
    out[narrow, 0] = math.pi ** 2 / (4.0 * (1.0 - nu))
    out[narrow, 1] = math.pi ** 2 / 4.0
    out[narrow, 2] = (math.pi * np.sqrt(gn) / (3.0 * (1.0 - nu))
                      * (1.0 + nu * (np.log(16.0 / gn) - 5.0)))
    gl = g[~narrow]
    big_l = np.log(16.0 / gl ** 2)
    ln4 = math.log(4.0)
    out[~narrow, 0] = 2 * math.pi / ((big_l - 2 * nu) * gl) * (1 + (3 - ln4) / (big_l - 2 * nu))
    den = (1.0 - nu) * big_l + 2.0 * nu
    out[~narrow, 1] = 2 * math.pi / gl * (1 + (1 - nu) * (3 - ln4) / den) / den
    out[~narrow, 2] = 2 * math.pi / (3 * gl ** 1.5 * ((1 - nu) * big_l - 2 + 4 * nu))
    return out


def kalker_coefficients(a_over_b: np.ndarray | float, poisson: float = 0.28
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kalker's creepage coefficients C11, C22, C23 of the linear theory.

    Parameters
    ----------
    a_over_b : array_like
        Semi-axis ratio ``a/b`` (``a`` along the rolling direction); values above 1 use the
        table's ``b/a`` side with ``b/a = 1 / a_over_b``.
    poisson : float
        Poisson's ratio in [0, 0.5].

    Notes
    -----
    Kalker 1990, *Three-dimensional elastic bodies in rolling contact*, Table E.3: linear
    interpolation in ``g = min(a/b, b/a)`` between the table rows (g = 0.1 ... 1), quadratic
    Lagrange interpolation over nu = 0, 0.25, 0.5, and Kalker's asymptotes below g = 0.1.

    References
    ----------
    KALKER_1990
    """
    if not 0.0 <= poisson <= 0.5:
        raise InputError(f"Kalker coefficients: poisson must be in [0, 0.5], got {poisson!r}")
    ratio = np.asarray(a_over_b, dtype=float)
    if np.any(~(ratio > 0.0)) or np.any(~np.isfinite(ratio)):
        raise InputError(f"Kalker coefficients: a_over_b must be positive and finite, got "
                         f"{a_over_b!r}")
    shape = ratio.shape
    ratio = ratio.ravel()
    side = (ratio > 1.0).astype(int)
    g = np.where(side == 1, 1.0 / ratio, ratio)
    weights = _nu_weights(poisson)
    table_nu = KALKER_TABLE @ weights  # [side, row, coef]
    pos = np.clip(g * 10.0 - 1.0, 0.0, 9.0)
    row = np.minimum(np.floor(pos).astype(int), 8)
    frac = pos - row
    coef = ((1.0 - frac)[:, None] * table_nu[side, row]
            + frac[:, None] * table_nu[side, row + 1])
    small = g < 0.1
    if small.any():
        coef[small] = _asymptotes(g[small], poisson, side[small])
    c11, c22, c23 = (coef[:, k].reshape(shape) for k in range(3))
    return c11, c22, c23


def spin_moment_coefficient(a_m: np.ndarray, b_m: np.ndarray, c23: np.ndarray) -> np.ndarray:
    """``C33`` of ``Mz = -G (ab)^2 C33 phi`` from the simplified theory's spin flexibility.

    With the parabolic traction of the simplified theory and ``L3`` as in FASTSIM, the spin
    moment is ``-8 a^2 b^3 phi / (15 L3)`` (integral of ``-y p_x`` over the ellipse), i.e.
    ``C33 = 32 C23 b^1.5 / (15 pi a^1.5)``. Kalker's exact C33 is not in Table E.3 as
    tabulated here; this keeps the spin moment consistent with FASTSIM.
    """
    return 32.0 * c23 * (b_m / a_m) ** 1.5 / (15.0 * math.pi)


# --------------------------------------------------------------------------------------------
# input checks


def check_contact_inputs(*, normal_force_n, a_m, b_m, friction, shear_modulus_pa, poisson,
                         where: str = "creep forces") -> tuple[np.ndarray, ...]:
    """Validate the common inputs; return them as float arrays. Bad values raise InputError."""
    force = np.asarray(normal_force_n, dtype=float)
    if np.any(~np.isfinite(force)) or np.any(force < 0.0):
        bad = force[~(np.isfinite(force) & (force >= 0.0))].ravel()[0]
        raise InputError(f"{where}: normal_force_n must be finite and >= 0 N, got {bad!r}")
    fric = np.asarray(friction, dtype=float)
    if np.any(~(fric > 0.0)) or np.any(fric > 1.0):
        bad = fric[~((fric > 0.0) & (fric <= 1.0))].ravel()[0]
        raise InputError(f"{where}: friction must be in (0, 1], got {bad!r}")
    a_arr = np.asarray(a_m, dtype=float)
    b_arr = np.asarray(b_m, dtype=float)
    for label, arr in (("a_m", a_arr), ("b_m", b_arr)):
        if np.any(~(arr > 0.0)) or np.any(~np.isfinite(arr)):
            bad = arr[~((arr > 0.0) & np.isfinite(arr))].ravel()[0]
            raise InputError(f"{where}: {label} must be a positive finite semi-axis in m, got "
                             f"{bad!r}")
    if not shear_modulus_pa > 0.0:
        raise InputError(f"{where}: shear_modulus_pa must be positive, got {shear_modulus_pa!r}")
    if not 0.0 <= poisson <= 0.5:
        raise InputError(f"{where}: poisson must be in [0, 0.5], got {poisson!r}")
    return force, a_arr, b_arr, fric


def friction_falling_with_slip(static_friction, slip_velocity_mps, *, kinetic_ratio: float,
                               decay_s_per_m: float) -> np.ndarray:
    """``mu = mu_s [(1 - A) exp(-B w) + A]`` (Polach, Wear 258 (2005) eq. 15; MA_BAOSHEN eq. 17).

    ``A = mu_inf / mu_s`` (``kinetic_ratio``), ``B`` (``decay_s_per_m``), ``w`` the magnitude of
    the slip velocity (m/s). With ``A = mu_kin / mu_s`` this is the exponential law
    ``mu = mu_kin + (mu_s - mu_kin) exp(-B w)`` of TRAIN_TRACK_2016 eq. (2).

    References
    ----------
    POLACH_2005
    MA_BAOSHEN
    TRAIN_TRACK_2016
    """
    if not 0.0 < kinetic_ratio <= 1.0:
        raise InputError(f"falling friction: kinetic_ratio A must be in (0, 1], got "
                         f"{kinetic_ratio!r}")
    if decay_s_per_m < 0.0:
        raise InputError(f"falling friction: decay_s_per_m B must be >= 0, got {decay_s_per_m!r}")
    w = np.abs(np.asarray(slip_velocity_mps, dtype=float))
    return np.asarray(static_friction) * ((1.0 - kinetic_ratio) * np.exp(-decay_s_per_m * w)
                                          + kinetic_ratio)


def _need_speed(speed_mps, law: str) -> float:
    if speed_mps is None or not np.all(np.asarray(speed_mps) > 0.0):
        raise InputError(f"{law}: speed_mps (rolling speed, > 0) is needed for friction falling "
                         f"with slip velocity, got {speed_mps!r}")
    return speed_mps


# --------------------------------------------------------------------------------------------
# laws (reference implementations, numpy)


def _linear_coefficients(a, b, shear, poisson):
    c11, c22, c23 = kalker_coefficients(a / b, poisson)
    c2 = a * b
    c = np.sqrt(c2)
    f11 = shear * c2 * c11
    f22 = shear * c2 * c22
    f23 = shear * c2 * c * c23
    f33 = shear * c2 * c2 * spin_moment_coefficient(a, b, c23)
    return f11, f22, f23, f33


def kalker_linear(*, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m, friction,
                  shear_modulus_pa, poisson, **_ignored):
    """Kalker's linear theory (no saturation): see the module docstring."""
    a, b = np.asarray(a_m, float), np.asarray(b_m, float)
    f11, f22, f23, f33 = _linear_coefficients(a, b, shear_modulus_pa, poisson)
    xi, eta, phi = (np.asarray(v, float) for v in (creepage_x, creepage_y, spin_per_m))
    on = np.asarray(normal_force_n, float) > 0.0
    fx = np.where(on, -f11 * xi, 0.0)
    fy = np.where(on, -f22 * eta - f23 * phi, 0.0)
    mz = np.where(on, f23 * eta - f33 * phi, 0.0)
    return fx, fy, mz


def _she_factor(resultant, limit):
    """Shen-Hedrick-Elkins reduction ``F'/F`` for a linear resultant F and limit mu N.

    References
    ----------
    SHEN_HEDRICK_ELKINS_1983
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        u = resultant / limit
        sat = np.where(u < 3.0, u - u * u / 3.0 + u ** 3 / 27.0, 1.0)
        factor = np.where(resultant > 0.0, limit * sat / resultant, 1.0)
    return np.where(limit > 0.0, factor, 0.0)


def shen_hedrick_elkins(*, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m,
                        friction, shear_modulus_pa, poisson, **_ignored):
    """Shen-Hedrick-Elkins saturation of Kalker's linear forces (VSD 12, 1983).

    References
    ----------
    SHEN_HEDRICK_ELKINS_1983
    """
    fx, fy, mz = kalker_linear(normal_force_n=normal_force_n, creepage_x=creepage_x,
                               creepage_y=creepage_y, spin_per_m=spin_per_m, a_m=a_m, b_m=b_m,
                               friction=friction, shear_modulus_pa=shear_modulus_pa,
                               poisson=poisson)
    limit = np.asarray(friction, float) * np.asarray(normal_force_n, float)
    eps = _she_factor(np.hypot(fx, fy), limit)
    return fx * eps, fy * eps, mz * eps


def falling_friction(*, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m, friction,
                     shear_modulus_pa, poisson, speed_mps=None, kinetic_ratio: float = 0.4,
                     decay_s_per_m: float = 0.6, **_ignored):
    """Shen-Hedrick-Elkins with friction falling with slip velocity (TRAIN_TRACK_2016 section 4.1).

    ``friction`` is the static value mu_s; the slip velocity is ``w = V sqrt(xi^2 + eta^2)``.
    Defaults A = 0.4, B = 0.6 s/m are Polach's dry-rail values (POLACH_2005;
    recalled, not checked against the paper); TRAIN_TRACK_2016 gives mu_s 0.45 dry and 0.25 wet but
    not A and B.

    References
    ----------
    SHEN_HEDRICK_ELKINS_1983
    TRAIN_TRACK_2016
    POLACH_2005
    """
    speed = _need_speed(speed_mps, "falling_friction")
    slip = speed * np.hypot(creepage_x, creepage_y)
    mu = friction_falling_with_slip(friction, slip, kinetic_ratio=kinetic_ratio,
                                    decay_s_per_m=decay_s_per_m)
    return shen_hedrick_elkins(normal_force_n=normal_force_n, creepage_x=creepage_x,
                               creepage_y=creepage_y, spin_per_m=spin_per_m, a_m=a_m, b_m=b_m,
                               friction=mu, shear_modulus_pa=shear_modulus_pa, poisson=poisson)


def polach(*, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m, friction,
           shear_modulus_pa, poisson, speed_mps=None, k_a: float = 1.0, k_s: float = 1.0,
           kinetic_ratio: float = 1.0, decay_s_per_m: float = 0.0, **_ignored):
    """Polach's method (1999, extended 2005) with friction falling with slip velocity.

    Longitudinal/lateral (Polach 1999 eqs. 1-9, 2005 eq. 12)::

        s = sqrt(xi^2 + eta^2),  C = 3 G / (8 a) sqrt((C11 xi)^2 + (C22 eta)^2) / s
        eps = (2/3) C pi a^2 b s / (mu N)
        F = 2 mu N / pi [kA eps / (1 + (kA eps)^2) + atan(kS eps)]

    Spin (Polach 1999 eqs. 11-16), with ``s_C = sqrt(xi^2 + eta_C^2)``,
    ``eta_C = eta + phi a`` if ``|eta + phi a| > |eta|`` else ``eta``::

        eps_M = 8/3 G b sqrt(ab) / (mu N) C23 s_C / (1 + 6.3 (1 - exp(-a/b)))
        delta = (eps_M^2 - 1) / (eps_M^2 + 1)
        K_M = |eps_M| (delta^3/3 - delta^2/2 + 1/6) - sqrt((1 - delta^2)^3) / 3
        F_yS = 9/16 a mu N K_M [1 + 6.3 (1 - exp(-a/b))] phi / s_C   (K_M < 0: F_yS opposes phi)

    Friction ``mu = mu0 [(1 - A) exp(-B w) + A]`` with ``w = V s_C`` (needs ``speed_mps`` when
    ``A < 1``). ``kA = kS = 1``, ``A = 1`` is the original 1999 method. ``Mz`` is the linear
    moment scaled by the ratio of Polach's to Kalker's resultant force (an approximation:
    Polach gives no spin moment).

    References
    ----------
    POLACH_1999
    POLACH_2005
    """
    n = np.asarray(normal_force_n, float)
    a, b = np.asarray(a_m, float), np.asarray(b_m, float)
    xi, eta, phi = (np.asarray(v, float) for v in (creepage_x, creepage_y, spin_per_m))
    if not (0.0 < k_a <= 1.0 and 0.0 < k_s <= 1.0):
        raise InputError(f"Polach creep law: k_a and k_s must be in (0, 1], got {k_a!r}, {k_s!r}")
    c11, c22, c23 = kalker_coefficients(a / b, poisson)
    eta_c = np.where(np.abs(eta + phi * a) > np.abs(eta), eta + phi * a, eta)
    s_c = np.hypot(xi, eta_c)
    s = np.hypot(xi, eta)
    if kinetic_ratio < 1.0:
        speed = _need_speed(speed_mps, "polach")
        mu = friction_falling_with_slip(friction, speed * s_c, kinetic_ratio=kinetic_ratio,
                                        decay_s_per_m=decay_s_per_m)
    else:
        mu = np.broadcast_to(np.asarray(friction, float), s.shape)
    limit = mu * n
    with np.errstate(invalid="ignore", divide="ignore"):
        stiff = 3.0 * shear_modulus_pa / (8.0 * a) * np.sqrt((c11 * xi) ** 2 + (c22 * eta) ** 2)
        eps = 2.0 / 3.0 * stiff * math.pi * a * a * b / limit
        force = 2.0 * limit / math.pi * (k_a * eps / (1.0 + (k_a * eps) ** 2)
                                         + np.arctan(k_s * eps))
        unit_x = np.where(s > 0.0, xi / s, 0.0)
        unit_y = np.where(s > 0.0, eta / s, 0.0)
        growth = 1.0 + 6.3 * (1.0 - np.exp(-a / b))
        eps_m = (8.0 / 3.0 * shear_modulus_pa * b * np.sqrt(a * b) / limit * c23 * s_c
                 / growth)
        delta = (eps_m ** 2 - 1.0) / (eps_m ** 2 + 1.0)
        k_m = (np.abs(eps_m) * (delta ** 3 / 3.0 - delta ** 2 / 2.0 + 1.0 / 6.0)
               - np.sqrt((1.0 - delta ** 2) ** 3) / 3.0)
        f_spin = np.where(s_c > 0.0, 9.0 / 16.0 * a * limit * k_m * growth * phi / s_c, 0.0)
    on = limit > 0.0
    fx = np.where(on, -force * unit_x, 0.0)
    fy = np.where(on, -force * unit_y + f_spin, 0.0)
    fy = np.where(on & (s == 0.0) & (phi == 0.0), 0.0, fy)
    lx, ly, lmz = kalker_linear(normal_force_n=n, creepage_x=xi, creepage_y=eta,
                                spin_per_m=phi, a_m=a, b_m=b, friction=friction,
                                shear_modulus_pa=shear_modulus_pa, poisson=poisson)
    with np.errstate(invalid="ignore", divide="ignore"):
        lin = np.hypot(lx, ly)
        ratio = np.where(lin > 0.0, np.hypot(fx, fy) / lin, 1.0)
    return fx, fy, np.where(on, lmz * ratio, 0.0)


def fastsim(*, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m, friction,
            shear_modulus_pa, poisson, speed_mps=None, kinetic_ratio: float = 1.0,
            decay_s_per_m: float = 0.0, bound: str = "elliptic", n_x: int = 40, n_y: int = 40,
            **_ignored):
    """Kalker's FASTSIM (simplified theory) on ``n_y`` strips of ``n_x`` elements.

    Each strip ``y_j`` (centres of ``n_y`` equal strips) runs from the leading edge
    ``x = a_j = a sqrt(1 - y_j^2/b^2)`` to ``-a_j``; the traction follows
    ``p(x - dx) = p(x) - dx (W / L)`` with rigid slip ``W = (xi - phi y, eta + phi x)`` and is
    limited to the traction bound ``mu p_n``: elliptic ``3N/(2 pi a b) sqrt(1 - x^2/a^2 -
    y^2/b^2)`` (Hertz pressure) or parabolic ``2N/(pi a b) (1 - x^2/a^2 - y^2/b^2)`` (Kalker's
    original). With falling friction the local ``mu`` depends on the local slip velocity
    ``V |L (p_new - p_trial)| / dx``, solved by fixed-point iteration per element.
    Forces and the moment ``Mz = sum (x p_y - y p_x) dA`` are summed with the midpoint rule.
    """
    if bound not in ("elliptic", "parabolic"):
        raise unknown_name_error("FASTSIM traction bound", bound, ("elliptic", "parabolic"),
                                 where="FASTSIM")
    arrays = np.broadcast_arrays(*(np.asarray(v, float) for v in (
        normal_force_n, creepage_x, creepage_y, spin_per_m, a_m, b_m, friction)))
    shape = arrays[0].shape
    flat = [arr.ravel() for arr in arrays]
    speed = None
    if kinetic_ratio < 1.0:
        speed = np.broadcast_to(np.asarray(_need_speed(speed_mps, "fastsim"), float),
                                shape).ravel()
    out = np.zeros((3, flat[0].size))
    for k in range(flat[0].size):
        n, xi, eta, phi, a, b, mu0 = (arr[k] for arr in flat)
        if n <= 0.0:
            continue
        out[:, k] = _fastsim_one(n, xi, eta, phi, a, b, mu0, shear_modulus_pa, poisson,
                                 None if speed is None else speed[k], kinetic_ratio,
                                 decay_s_per_m, bound == "elliptic", n_x, n_y)
    return tuple(out[i].reshape(shape) for i in range(3))


def _fastsim_one(n, xi, eta, phi, a, b, mu0, shear, poisson, speed, kin_ratio, decay,
                 elliptic, n_x, n_y):
    c11, c22, c23 = (float(c) for c in kalker_coefficients(a / b, poisson))
    l1 = 8.0 * a / (3.0 * c11 * shear)
    l2 = 8.0 * a / (3.0 * c22 * shear)
    l3 = math.pi * a * math.sqrt(a / b) / (4.0 * c23 * shear)
    dy = 2.0 * b / n_y
    fx = fy = mz = 0.0
    for j in range(n_y):
        y = -b + (j + 0.5) * dy
        aj = a * math.sqrt(max(0.0, 1.0 - (y / b) ** 2))
        dx = 2.0 * aj / n_x
        px = py = 0.0
        for i in range(n_x):
            x = aj - (i + 0.5) * dx  # element centre, from the leading edge
            tx = px - dx * (xi / l1 - phi * y / l3)
            ty = py - dx * (eta / l2 + phi * x / l3)
            rho = 1.0 - (x / a) ** 2 - (y / b) ** 2
            if elliptic:
                pn = 1.5 * n / (math.pi * a * b) * math.sqrt(max(rho, 0.0))
            else:
                pn = 2.0 * n / (math.pi * a * b) * max(rho, 0.0)
            mag = math.hypot(tx, ty)
            bound = mu0 * pn
            if mag > bound:
                if speed is not None:
                    for _ in range(6):
                        scale = bound / mag
                        slip = speed / dx * math.hypot(l1 * (scale - 1.0) * tx,
                                                       l2 * (scale - 1.0) * ty)
                        bound = mu0 * pn * ((1.0 - kin_ratio) * math.exp(-decay * slip)
                                            + kin_ratio)
                scale = bound / mag
                tx *= scale
                ty *= scale
            px, py = tx, ty
            area = dx * dy
            fx += px * area
            fy += py * area
            mz += (x * py - y * px) * area
    return fx, fy, mz


CREEP_LAWS: dict[str, Callable] = {
    "kalker_linear": kalker_linear,
    "shen_hedrick_elkins": shen_hedrick_elkins,
    "fastsim": fastsim,
    "polach": polach,
    "falling_friction": falling_friction,
}


def creep_forces(law: str | Callable, *, normal_force_n, creepage_x, creepage_y, spin_per_m,
                 a_m, b_m, friction, shear_modulus_pa: float = 82e9, poisson: float = 0.28,
                 **options) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Creep forces ``(Fx, Fy, Mz)`` in N and N·m **on the wheel**, in contact axes.

    Parameters
    ----------
    law : str or callable
        One of ``kalker_linear``, ``shen_hedrick_elkins``, ``fastsim``, ``polach``,
        ``falling_friction``, or a callable taking the same keyword arguments.
    normal_force_n : array_like
        Normal force N >= 0 (zero gives zero forces).
    creepage_x, creepage_y, spin_per_m : array_like
        Creepages of the wheel relative to the rail: longitudinal (along ``a``), lateral
        (along ``b``), spin (1/m). Kalker's convention: ``Fx = -G a b C11 xi`` when linear.
    a_m, b_m : array_like
        Contact-ellipse semi-axes along the rolling direction and laterally (m).
    friction : array_like
        Coulomb (or static) friction coefficient in (0, 1].
    shear_modulus_pa, poisson : float
        Combined material constants of wheel and rail (same steel).
    **options
        Law-specific: ``speed_mps`` (rolling speed, for friction falling with slip velocity),
        ``kinetic_ratio`` and ``decay_s_per_m`` (A, B of ``mu = mu0 [(1 - A) e^(-B w) + A]``),
        ``k_a`` / ``k_s`` (Polach), ``bound``, ``n_x``, ``n_y`` (FASTSIM).
    """
    if callable(law):
        func = law
    else:
        if law not in CREEP_LAWS:
            raise unknown_name_error("creep law", law, CREEP_LAWS, where="creep forces")
        func = CREEP_LAWS[law]
    force, a_arr, b_arr, fric = check_contact_inputs(
        normal_force_n=normal_force_n, a_m=a_m, b_m=b_m, friction=friction,
        shear_modulus_pa=shear_modulus_pa, poisson=poisson)
    for label, value in (("creepage_x", creepage_x), ("creepage_y", creepage_y),
                         ("spin_per_m", spin_per_m)):
        if not np.all(np.isfinite(np.asarray(value, float))):
            raise InputError(f"creep forces: {label} must be finite, got {value!r}")
    result = func(normal_force_n=force, creepage_x=creepage_x, creepage_y=creepage_y,
                  spin_per_m=spin_per_m, a_m=a_arr, b_m=b_arr, friction=fric,
                  shear_modulus_pa=shear_modulus_pa, poisson=poisson, **options)
    return tuple(np.asarray(r, dtype=float) for r in result)
