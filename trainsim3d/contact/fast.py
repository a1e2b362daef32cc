"""Compiled (numba) creep-force path for time integration.

The same formulas as the reference implementations in :mod:`trainsim3d.contact.creep`, written
as scalar loops over contacts and compiled with numba; ``tests/unit/contact/test_fast.py``
checks them against the reference on a grid of inputs. Use :func:`creep_forces_fast` with the
same keywords as :func:`trainsim3d.contact.creep.creep_forces`.

Compiled callers (a numba kernel of the multibody contact element) call :func:`creep_kernel`
directly, with the law's number from :func:`law_code` and the Kalker table from
:func:`kalker_table`; :func:`creep_forces_fast` is the checked Python entry to the same kernel.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from trainsim3d.contact.creep import (KALKER_TABLE, _nu_weights, check_contact_inputs)
from trainsim3d.errors import InputError, unknown_name_error

# the number of each law inside the compiled kernel (its ``code`` argument)
LAW_CODES = {"kalker_linear": 0, "shen_hedrick_elkins": 1, "falling_friction": 2, "polach": 3,
             "fastsim": 4}
FAST_LAWS = tuple(LAW_CODES)


def law_code(law: str) -> int:
    """The kernel's number of creep law *law* (one of :data:`FAST_LAWS`)."""
    if law not in LAW_CODES:
        raise unknown_name_error("fast creep law", law, LAW_CODES, where="compiled creep forces")
    return LAW_CODES[law]


@numba.njit(cache=True)
def _kalker(ratio, nu, table):
    """C11, C22, C23 for a/b = ratio; ``table[side, row, coef]`` already interpolated in nu."""
    side = 1 if ratio > 1.0 else 0
    g = 1.0 / ratio if side == 1 else ratio
    if g >= 0.1:
        pos = min(max(g * 10.0 - 1.0, 0.0), 9.0)
        row = min(int(math.floor(pos)), 8)
        frac = pos - row
        c11 = (1.0 - frac) * table[side, row, 0] + frac * table[side, row + 1, 0]
        c22 = (1.0 - frac) * table[side, row, 1] + frac * table[side, row + 1, 1]
        c23 = (1.0 - frac) * table[side, row, 2] + frac * table[side, row + 1, 2]
        return c11, c22, c23
    if side == 0:
        c11 = math.pi ** 2 / (4.0 * (1.0 - nu))
        c22 = math.pi ** 2 / 4.0
        c23 = math.pi * math.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (math.log(16.0 / g) - 5.0))
        return c11, c22, c23
    big_l = math.log(16.0 / (g * g))
    ln4 = math.log(4.0)
    c11 = 2 * math.pi / ((big_l - 2 * nu) * g) * (1 + (3 - ln4) / (big_l - 2 * nu))
    den = (1.0 - nu) * big_l + 2.0 * nu
    c22 = 2 * math.pi / g * (1 + (1 - nu) * (3 - ln4) / den) / den
    c23 = 2 * math.pi / (3 * g ** 1.5 * ((1 - nu) * big_l - 2 + 4 * nu))
    return c11, c22, c23


@numba.njit(cache=True)
def _linear(xi, eta, phi, a, b, shear, c11, c22, c23):
    c2 = a * b
    c = math.sqrt(c2)
    c33 = 32.0 * c23 * (b / a) ** 1.5 / (15.0 * math.pi)
    fx = -shear * c2 * c11 * xi
    fy = -shear * c2 * c22 * eta - shear * c2 * c * c23 * phi
    mz = shear * c2 * c * c23 * eta - shear * c2 * c2 * c33 * phi
    return fx, fy, mz


@numba.njit(cache=True)
def _she(fx, fy, mz, limit):
    res = math.hypot(fx, fy)
    if res <= 0.0:
        return fx, fy, mz
    u = res / limit
    sat = u - u * u / 3.0 + u ** 3 / 27.0 if u < 3.0 else 1.0
    eps = limit * sat / res
    return fx * eps, fy * eps, mz * eps


@numba.njit(cache=True)
def _falling(mu0, w, kin_ratio, decay):
    return mu0 * ((1.0 - kin_ratio) * math.exp(-decay * abs(w)) + kin_ratio)


@numba.njit(cache=True)
def _polach(n, xi, eta, phi, a, b, mu0, shear, c11, c22, c23, speed, k_a, k_s, kin_ratio, decay):
    eta_c = eta + phi * a if abs(eta + phi * a) > abs(eta) else eta
    s_c = math.hypot(xi, eta_c)
    s = math.hypot(xi, eta)
    mu = _falling(mu0, speed * s_c, kin_ratio, decay) if kin_ratio < 1.0 else mu0
    limit = mu * n
    stiff = 3.0 * shear / (8.0 * a) * math.sqrt((c11 * xi) ** 2 + (c22 * eta) ** 2)
    eps = 2.0 / 3.0 * stiff * math.pi * a * a * b / limit
    force = 2.0 * limit / math.pi * (k_a * eps / (1.0 + (k_a * eps) ** 2) + math.atan(k_s * eps))
    fx = 0.0
    fy = 0.0
    if s > 0.0:
        fx = -force * xi / s
        fy = -force * eta / s
    if s_c > 0.0:
        growth = 1.0 + 6.3 * (1.0 - math.exp(-a / b))
        eps_m = 8.0 / 3.0 * shear * b * math.sqrt(a * b) / limit * c23 * s_c / growth
        delta = (eps_m ** 2 - 1.0) / (eps_m ** 2 + 1.0)
        k_m = (abs(eps_m) * (delta ** 3 / 3.0 - delta ** 2 / 2.0 + 1.0 / 6.0)
               - math.sqrt((1.0 - delta ** 2) ** 3) / 3.0)
        fy += 9.0 / 16.0 * a * limit * k_m * growth * phi / s_c
    lx, ly, lmz = _linear(xi, eta, phi, a, b, shear, c11, c22, c23)
    lin = math.hypot(lx, ly)
    ratio = math.hypot(fx, fy) / lin if lin > 0.0 else 1.0
    return fx, fy, lmz * ratio


@numba.njit(cache=True)
def _fastsim(n, xi, eta, phi, a, b, mu0, shear, c11, c22, c23, speed, kin_ratio, decay,
             elliptic, n_x, n_y):
    l1 = 8.0 * a / (3.0 * c11 * shear)
    l2 = 8.0 * a / (3.0 * c22 * shear)
    l3 = math.pi * a * math.sqrt(a / b) / (4.0 * c23 * shear)
    dy = 2.0 * b / n_y
    fx = 0.0
    fy = 0.0
    mz = 0.0
    falling = kin_ratio < 1.0
    for j in range(n_y):
        y = -b + (j + 0.5) * dy
        aj = a * math.sqrt(max(0.0, 1.0 - (y / b) ** 2))
        dx = 2.0 * aj / n_x
        px = 0.0
        py = 0.0
        for i in range(n_x):
            x = aj - (i + 0.5) * dx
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
                if falling:
                    for _ in range(6):
                        scale = bound / mag
                        slip = speed / dx * math.hypot(l1 * (scale - 1.0) * tx,
                                                       l2 * (scale - 1.0) * ty)
                        bound = mu0 * pn * ((1.0 - kin_ratio) * math.exp(-decay * slip)
                                            + kin_ratio)
                scale = bound / mag
                tx *= scale
                ty *= scale
            px = tx
            py = ty
            area = dx * dy
            fx += px * area
            fy += py * area
            mz += (x * py - y * px) * area
    return fx, fy, mz


@numba.njit(cache=True)
def creep_kernel(code, n, xi, eta, phi, a, b, mu, speed, shear, nu, table, k_a, k_s, kin_ratio,
                 decay, elliptic, n_x, n_y, out):
    """Creep forces of ``n.size`` contacts into ``out`` (shape ``(3, n)``: F_x, F_y in N, M_z
    in N m); compiled, callable from other numba kernels. Nothing is checked here.

    ``code`` is :func:`law_code` of the law; per contact: normal force ``n`` (N; ``<= 0`` gives
    zero forces), creepages ``xi``, ``eta`` (-), spin ``phi`` (1/m), semi-axes ``a``, ``b`` (m),
    friction ``mu``, rolling speed ``speed`` (m/s); shared: shear modulus ``shear`` (Pa),
    Poisson's ratio ``nu``, ``table`` = :func:`kalker_table` (``nu``), Polach's ``k_a``,
    ``k_s``, the falling-friction ``kin_ratio`` (mu_inf/mu_0) and ``decay`` (s/m), FASTSIM's
    ``elliptic`` bound and grid ``n_x`` x ``n_y``. The laws are those of
    :func:`trainsim3d.contact.creep.creep_forces` (Kalker linear with the coefficients
    C11, C22, C23 of a/b, Shen-Hedrick-Elkins saturation, falling friction
    mu = mu_0 ((1 - A) exp(-B w) + A), Polach, FASTSIM), cited in that order.

    References
    ----------
    KALKER_1990
    SHEN_HEDRICK_ELKINS_1983
    POLACH_2005
    POLACH_1999
    KALKER_1982
    """
    for k in range(n.size):
        if n[k] <= 0.0:
            out[0, k] = 0.0
            out[1, k] = 0.0
            out[2, k] = 0.0
            continue
        c11, c22, c23 = _kalker(a[k] / b[k], nu, table)
        if code == 0:
            fx, fy, mz = _linear(xi[k], eta[k], phi[k], a[k], b[k], shear, c11, c22, c23)
        elif code == 1 or code == 2:
            mu_k = mu[k]
            if code == 2:
                mu_k = _falling(mu[k], speed[k] * math.hypot(xi[k], eta[k]), kin_ratio, decay)
            fx, fy, mz = _linear(xi[k], eta[k], phi[k], a[k], b[k], shear, c11, c22, c23)
            fx, fy, mz = _she(fx, fy, mz, mu_k * n[k])
        elif code == 3:
            fx, fy, mz = _polach(n[k], xi[k], eta[k], phi[k], a[k], b[k], mu[k], shear, c11, c22,
                                 c23, speed[k], k_a, k_s, kin_ratio, decay)
        else:
            fx, fy, mz = _fastsim(n[k], xi[k], eta[k], phi[k], a[k], b[k], mu[k], shear, c11,
                                  c22, c23, speed[k], kin_ratio, decay, elliptic, n_x, n_y)
        out[0, k] = fx
        out[1, k] = fy
        out[2, k] = mz


_TABLE_CACHE: dict[float, np.ndarray] = {}


def kalker_table(poisson: float) -> np.ndarray:
    """Kalker's coefficients C11, C22, C23 against a/b at Poisson's ratio *poisson* (the
    reference table interpolated in nu once and cached), as :func:`creep_kernel` reads it."""
    table = _TABLE_CACHE.get(poisson)
    if table is None:
        table = np.ascontiguousarray(KALKER_TABLE @ _nu_weights(poisson))
        _TABLE_CACHE[poisson] = table
    return table


def creep_forces_fast(law: str, *, normal_force_n, creepage_x, creepage_y, spin_per_m, a_m,
                      b_m, friction, shear_modulus_pa: float = 82e9, poisson: float = 0.28,
                      speed_mps=None, kinetic_ratio: float | None = None,
                      decay_s_per_m: float | None = None, k_a: float = 1.0, k_s: float = 1.0,
                      bound: str = "elliptic", n_x: int = 40, n_y: int = 40,
                      out: np.ndarray | None = None, check: bool = True
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compiled creep forces for 1-D arrays of contacts; same meaning as ``creep_forces``.

    ``check=False`` skips the input validation (for a solver loop that has checked its
    parameters once); ``out`` (shape ``(3, n)``) avoids an allocation per call. Defaults of
    ``kinetic_ratio``/``decay_s_per_m`` follow the reference laws (``falling_friction``:
    0.4 / 0.6 s/m; the others: Coulomb).
    """
    code = law_code(law)
    if kinetic_ratio is None:
        kinetic_ratio = 0.4 if law == "falling_friction" else 1.0
    if decay_s_per_m is None:
        decay_s_per_m = 0.6 if law == "falling_friction" else 0.0
    n = np.ascontiguousarray(normal_force_n, dtype=float).ravel()
    size = n.size

    def vec(value):
        arr = np.asarray(value, dtype=float)
        if arr.size == size:
            return np.ascontiguousarray(arr.ravel())
        return np.full(size, float(arr.ravel()[0])) if arr.size == 1 else arr.ravel()

    xi, eta, phi, a, b, mu = (vec(v) for v in (creepage_x, creepage_y, spin_per_m, a_m, b_m,
                                                friction))
    needs_speed = code == 2 or kinetic_ratio < 1.0
    if check:
        check_contact_inputs(normal_force_n=n, a_m=a, b_m=b, friction=mu,
                             shear_modulus_pa=shear_modulus_pa, poisson=poisson,
                             where="compiled creep forces")
        if bound not in ("elliptic", "parabolic"):
            raise unknown_name_error("FASTSIM traction bound", bound, ("elliptic", "parabolic"),
                                     where="compiled creep forces")
        if needs_speed and (speed_mps is None or not np.all(np.asarray(speed_mps) > 0.0)):
            raise InputError(f"compiled creep forces: {law} with falling friction needs speed_mps "
                             f"> 0, got {speed_mps!r}")
        if any(v.size != size for v in (xi, eta, phi, a, b, mu)):
            raise InputError("compiled creep forces: all contact arrays must have the length of "
                             f"normal_force_n ({size})")
    speed = vec(speed_mps if speed_mps is not None else 0.0)
    if out is None:
        out = np.empty((3, size))
    creep_kernel(code, n, xi, eta, phi, a, b, mu, speed, float(shear_modulus_pa),
                 float(poisson), kalker_table(float(poisson)), float(k_a), float(k_s),
                 float(kinetic_ratio), float(decay_s_per_m), bound == "elliptic", int(n_x),
                 int(n_y), out)
    return out[0], out[1], out[2]
