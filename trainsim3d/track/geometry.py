"""Pure, vectorised track-geometry functions: plan elements, run-off shapes, vertical profile, frames.

Conventions (binding for the whole ``trainsim3d.track`` package)
----------------------------------------------------------------
- ``s`` is the route kilometre point in metres, measured in plan (chainage). The 3-D length of a
  graded piece exceeds its chainage by the factor ``sqrt(1 + gradient**2)``.
- Plan coordinates ``x, y`` are right-handed with ``z`` up. The heading ``psi`` is measured
  counter-clockwise from the ``x`` axis.
- Curvature ``kappa = d psi / d s`` is **positive for a left curve** (the track turns
  counter-clockwise seen from above) and negative for a right curve.
- Cant is signed: **positive cant raises the right rail** above the left one (by ``cant_m``,
  measured over the rail spacing), so normal superelevation has the sign of the curvature.
  The track rolls about its centre line: the centre line stays on the vertical profile.
- Gradient is ``dz/ds`` (rise over run, uphill positive in the direction of increasing ``s``).

Sources: the element sequence, spiral (clothoid) transitions with linear superelevation run-off
and the vertical curve follow TRAIN_TRACK_2016, section 4.4, eqs. 13-16. The clothoid is
evaluated exactly with Fresnel integrals; the standard two-term series is its Taylor expansion
and serves as a test reference only.

References
----------
TRAIN_TRACK_2016
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit
from scipy.special import fresnel

from trainsim3d.errors import unknown_name_error

# Below this heading change due to the curvature variation along an element (rad), a
# "clothoid" is evaluated as a circular arc of its mean curvature: the position error is then
# below 1e-12 * length, far below round-off of the Fresnel route.
_CLOTHOID_AS_ARC_RAD = 1e-12
# Above this phase k0^2 / (4|c|) (rad) the Fresnel form loses digits to cancellation (its
# error is about 2e-16 * phase * L); such nearly-circular spirals use the arc of the start
# curvature plus a Gauss-Legendre quadrature of the small remainder.
_FRESNEL_MAX_PHASE_RAD = 1e3
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)


def arc_offset(s_m, *, heading0_rad, curvature_1pm):
    """Plan displacement along a circular arc (a tangent when the curvature is 0).

    ``dx + i dy = (2/kappa) sin(kappa s / 2) exp(i (psi0 + kappa s / 2))``, the chord of the arc,
    written with ``sinc`` so that ``kappa = 0`` gives the straight line without a division.

    Parameters
    ----------
    s_m : array_like
        Distance from the element start (m).
    heading0_rad, curvature_1pm : array_like
        Heading at the element start (rad) and constant signed curvature (1/m).

    Returns
    -------
    dx_m, dy_m : ndarray
    """
    s_m = np.asarray(s_m, dtype=float)
    half = 0.5 * curvature_1pm * s_m
    chord = s_m * np.sinc(half / np.pi)
    direction = heading0_rad + half
    return chord * np.cos(direction), chord * np.sin(direction)


def clothoid_offset(s_m, *, heading0_rad, curvature0_1pm, curvature1_1pm, length_m):
    """Plan displacement along a clothoid whose curvature runs linearly over ``length_m``.

    The curvature is ``kappa(s) = k0 + (k1 - k0) s / L`` and the heading
    ``psi(s) = psi0 + k0 s + c s^2`` with ``c = (k1 - k0) / (2 L)``. Completing the square,
    ``psi = phi0 + c u^2`` with ``u = s + k0 / (2c)`` and ``phi0 = psi0 - k0^2 / (4c)``, so

    ``dx + i dy = exp(i phi0) sqrt(pi / (2|c|)) [C(t) - C(t0) + i sgn(c) (S(t) - S(t0))]``,
    ``t = u sqrt(2|c|/pi)``,

    with the Fresnel integrals ``C, S`` (exact, no series). For ``k0 = 0`` this is the standard
    spiral ``x = A sqrt(pi) C(s / (A sqrt(pi))), y = A sqrt(pi) S(...)`` with ``A^2 = R L``
    (TRAIN_TRACK_2016 eq. 14 in closed form). Curvature may change sign inside the element (a
    reverse spiral). Elements whose heading change from the curvature variation is negligible fall
    back to :func:`arc_offset` with the mean curvature.

    Parameters
    ----------
    s_m : array_like
        Distance from the element start (m), ``0 <= s <= L``.
    heading0_rad, curvature0_1pm, curvature1_1pm, length_m : array_like
        Start heading (rad), start and end signed curvature (1/m), element length (m); arrays
        broadcast with ``s_m``.

    Returns
    -------
    dx_m, dy_m : ndarray

    References
    ----------
    TRAIN_TRACK_2016
    """
    s_m, psi0, k0, k1, length = np.broadcast_arrays(
        np.asarray(s_m, dtype=float), np.asarray(heading0_rad, dtype=float),
        np.asarray(curvature0_1pm, dtype=float), np.asarray(curvature1_1pm, dtype=float),
        np.asarray(length_m, dtype=float))
    dx = np.empty(s_m.shape)
    dy = np.empty(s_m.shape)
    c = (k1 - k0) / (2.0 * length)
    spiral = np.abs(c) * length * length > _CLOTHOID_AS_ARC_RAD
    arc = ~spiral
    if np.any(arc):
        dx[arc], dy[arc] = arc_offset(s_m[arc], heading0_rad=psi0[arc],
                                      curvature_1pm=0.5 * (k0[arc] + k1[arc]))
    safe_c = np.where(spiral, np.abs(c), 1.0)
    near_arc = spiral & (k0 * k0 / (4.0 * safe_c) > _FRESNEL_MAX_PHASE_RAD)
    if np.any(near_arc):
        dx[near_arc], dy[near_arc] = _near_arc_spiral(s_m[near_arc], psi0[near_arc],
                                                      k0[near_arc], c[near_arc])
        spiral &= ~near_arc
    if np.any(spiral):
        cs, k0s, ss, psis = c[spiral], k0[spiral], s_m[spiral], psi0[spiral]
        abs_c = np.abs(cs)
        scale = np.sqrt(2.0 * abs_c / np.pi)
        shift = k0s / (2.0 * cs)
        f_s1, f_c1 = fresnel((ss + shift) * scale)
        f_s0, f_c0 = fresnel(shift * scale)
        delta_c = (f_c1 - f_c0) / scale
        delta_s = np.sign(cs) * (f_s1 - f_s0) / scale
        phi0 = psis - k0s * shift * 0.5
        cos0, sin0 = np.cos(phi0), np.sin(phi0)
        dx[spiral] = cos0 * delta_c - sin0 * delta_s
        dy[spiral] = sin0 * delta_c + cos0 * delta_s
    return dx, dy


def _near_arc_spiral(s_m, psi0, k0, c):
    """``int_0^s exp(i(psi0 + k0 u + c u^2)) du`` for small ``c``: exact arc of curvature ``k0``
    plus 16-point Gauss-Legendre quadrature of ``exp(i(psi0 + k0 u)) (exp(i c u^2) - 1)``, a
    remainder of size ``<= |c| s^3 / 3``."""
    dx, dy = arc_offset(s_m, heading0_rad=psi0, curvature_1pm=k0)
    u = 0.5 * s_m[:, None] * (1.0 + _GL_NODES[None, :])
    w = 0.5 * s_m[:, None] * _GL_WEIGHTS[None, :]
    base = psi0[:, None] + k0[:, None] * u
    extra = c[:, None] * u * u
    # exp(i extra) - 1 without cancellation: (cos - 1) = -2 sin^2(extra/2)
    re = -2.0 * np.sin(0.5 * extra) ** 2
    im = np.sin(extra)
    cb, sb = np.cos(base), np.sin(base)
    return (dx + np.sum(w * (cb * re - sb * im), axis=1),
            dy + np.sum(w * (sb * re + cb * im), axis=1))


def linear_curvature(s_m, *, curvature0_1pm, curvature1_1pm, length_m):
    """Curvature along an element with linear variation, ``k0 + (k1 - k0) s / L`` (1/m)."""
    return curvature0_1pm + (curvature1_1pm - curvature0_1pm) * (np.asarray(s_m) / length_m)


def linear_curvature_heading(s_m, *, heading0_rad, curvature0_1pm, curvature1_1pm, length_m):
    """Heading for a linearly varying curvature, ``psi0 + k0 s + (k1 - k0) s^2 / (2L)`` (rad)."""
    s_m = np.asarray(s_m, dtype=float)
    return heading0_rad + s_m * (curvature0_1pm
                                 + 0.5 * (curvature1_1pm - curvature0_1pm) * s_m / length_m)


# --- superelevation run-off shapes: fraction of the cant change at normalised position t ---

def runoff_linear(t):
    """Linear run-off ``f(t) = t``: cant proportional to the clothoid curvature (TRAIN_TRACK_2016
    §4.4).

    References
    ----------
    TRAIN_TRACK_2016
    """
    return np.asarray(t, dtype=float)


def runoff_cosine(t):
    """Half-cosine (S-shaped) run-off ``f(t) = (1 - cos(pi t)) / 2``: zero cant rate at both ends."""
    return 0.5 * (1.0 - np.cos(np.pi * np.asarray(t, dtype=float)))


def runoff_bloss(t):
    """Bloss run-off ``f(t) = 3 t^2 - 2 t^3`` (the cubic of Bloss's transition, 1936)."""
    t = np.asarray(t, dtype=float)
    return t * t * (3.0 - 2.0 * t)


RUNOFF_SHAPES: dict[str, Callable] = {
    "linear": runoff_linear,
    "cosine": runoff_cosine,
    "bloss": runoff_bloss,
}
"""Registered superelevation run-off shapes, ``f: [0, 1] -> [0, 1]``, ``f(0) = 0, f(1) = 1``."""


def runoff_shape(name: str, *, where: str = "") -> Callable:
    """The run-off function registered under *name*; an unknown name lists the valid ones."""
    try:
        return RUNOFF_SHAPES[name]
    except KeyError:
        raise unknown_name_error("run-off shape", name, RUNOFF_SHAPES, where=where) from None


# --- vertical profile ---

def vertical_curve_tangent_length(radius_m, grade_change):
    """Tangent length ``T = R |delta i| / 2`` of a vertical curve (TRAIN_TRACK_2016 §4.4, eq. 13).

    The curve is ``2T`` long and centred on the point of gradient change; ``delta i`` is the
    change of gradient as a fraction (rise over run).

    References
    ----------
    TRAIN_TRACK_2016
    """
    return 0.5 * np.asarray(radius_m, dtype=float) * np.abs(grade_change)


def parabolic_profile(s_m, *, start_m, elevation0_m, gradient0, grade_rate_1pm):
    """Elevation and gradient on a profile piece with linearly varying gradient.

    ``i(s) = i0 + r (s - s0)`` and ``z(s) = z0 + i0 (s - s0) + r (s - s0)^2 / 2``, where
    ``r = -1/R`` on a convex (crest) and ``+1/R`` on a concave (sag) vertical curve of radius
    ``R`` and ``r = 0`` on a constant gradient: eq. 13 of TRAIN_TRACK_2016 with ``x = s - s0`` (the
    usual parabolic approximation of the circular vertical curve, exact to ``O(i^2)``).

    Returns
    -------
    elevation_m, gradient : ndarray

    References
    ----------
    TRAIN_TRACK_2016
    """
    ds = np.asarray(s_m, dtype=float) - start_m
    return (elevation0_m + ds * (gradient0 + 0.5 * grade_rate_1pm * ds),
            gradient0 + grade_rate_1pm * ds)


# --- track frame ---

def cant_roll_angle(cant_m, *, rail_spacing_m):
    """Roll angle of the track from its cant, ``phi = arcsin(cant / rail_spacing)`` (rad).

    Positive cant (right rail higher) gives positive ``phi``: the track banks towards the left.
    """
    return np.arcsin(np.asarray(cant_m, dtype=float) / rail_spacing_m)


def track_frame(heading_rad, gradient, roll_rad):
    """Unit vectors (tangent, lateral, up) of the track, shape ``(..., 3)`` each.

    ``t = (cos psi, sin psi, i) / sqrt(1 + i^2)`` along the track; before roll, the lateral
    vector ``l0 = (-sin psi, cos psi, 0)`` points to the left and ``u0 = t x l0`` up. The cant
    rolls both about ``t`` by ``phi``: ``l = cos phi l0 - sin phi u0``, ``u = cos phi u0 +
    sin phi l0``, which lifts the right rail (at ``-l * spacing/2``) by ``spacing sin phi``
    relative to the left one. The triad is right-handed: ``t x l = u``.
    """
    psi = np.asarray(heading_rad, dtype=float)
    grad = np.asarray(gradient, dtype=float)
    phi = np.asarray(roll_rad, dtype=float)
    shape = np.broadcast_shapes(psi.shape, grad.shape, phi.shape)
    inv_n = 1.0 / np.sqrt(1.0 + grad * grad)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    cphi, sphi = np.cos(phi), np.sin(phi)
    tangent = np.empty(shape + (3,))
    lateral = np.empty(shape + (3,))
    up = np.empty(shape + (3,))
    tangent[..., 0] = cpsi * inv_n
    tangent[..., 1] = spsi * inv_n
    tangent[..., 2] = grad * inv_n
    # u0 = (-i cos psi, -i sin psi, 1) / n ; l0 = (-sin psi, cos psi, 0)
    gi = grad * inv_n
    lateral[..., 0] = -cphi * spsi + sphi * gi * cpsi
    lateral[..., 1] = cphi * cpsi + sphi * gi * spsi
    lateral[..., 2] = -sphi * inv_n
    up[..., 0] = -cphi * gi * cpsi - sphi * spsi
    up[..., 1] = -cphi * gi * spsi + sphi * cpsi
    up[..., 2] = cphi * inv_n
    return tangent, lateral, up


@njit(cache=True)
def _track_frame_kernel(heading_rad, gradient, roll_rad, tangent, lateral, up):  # pragma: no cover
    for n in range(heading_rad.size):
        grad = gradient[n]
        inv_n = 1.0 / np.sqrt(1.0 + grad * grad)
        gi = grad * inv_n
        cpsi, spsi = np.cos(heading_rad[n]), np.sin(heading_rad[n])
        cphi, sphi = np.cos(roll_rad[n]), np.sin(roll_rad[n])
        tangent[n, 0] = cpsi * inv_n
        tangent[n, 1] = spsi * inv_n
        tangent[n, 2] = gi
        lateral[n, 0] = -cphi * spsi + sphi * gi * cpsi
        lateral[n, 1] = cphi * cpsi + sphi * gi * spsi
        lateral[n, 2] = -sphi * inv_n
        up[n, 0] = -cphi * gi * cpsi - sphi * spsi
        up[n, 1] = -cphi * gi * spsi + sphi * cpsi
        up[n, 2] = cphi * inv_n


def track_frame_fast(heading_rad, gradient, roll_rad):
    """:func:`track_frame` as one compiled loop (same formulas; tested against it)."""
    psi, grad, phi = np.broadcast_arrays(np.asarray(heading_rad, dtype=float),
                                         np.asarray(gradient, dtype=float),
                                         np.asarray(roll_rad, dtype=float))
    shape = psi.shape
    flat = [np.ascontiguousarray(a).reshape(-1) for a in (psi, grad, phi)]
    out = [np.empty((flat[0].size, 3)) for _ in range(3)]
    _track_frame_kernel(*flat, *out)
    return tuple(a.reshape(shape + (3,)) for a in out)
