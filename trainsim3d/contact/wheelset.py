"""Wheel-rail forces of a rigid wheelset on its track from contact geometry and a creep law.

Used for the Manchester benchmark comparisons and as the quasi-static force model of a
wheelset. Frame of the results (CONTACT's track frame): ``x`` forward, ``Y`` to the right,
``Z`` **down**; forces are those **on the rails** (the wheels receive the opposite).

Per contact patch ``i`` of a wheel (see :mod:`trainsim3d.contact.geometry`):

* normal penetration ``(d - g_i) cos(delta_i)`` for a common vertical approach ``d`` of the
  wheel, Hertz normal force ``N_i = K_i pen^1.5`` (:func:`hertz.hertz_stiffness`); ``d`` is
  found so that the vertical force on the rail equals the prescribed wheel load;
* creepages of the wheel relative to the rail in the patch axes (``x`` forward, ``y`` in the
  contact plane towards the field side, ``z`` into the rail), for forward speed ``V``, pitch
  rate ``w`` (rad/s, positive rolling forward) and yaw ``psi`` (positive: nose to the right)::

      xi = (V cos(psi) - w r_i) / V,   eta = -/+ sin(psi) / cos(delta_i),   phi = sin(delta_i) / r_i

  (upper sign right wheel). ``1/cos(delta)`` in ``eta``: with yaw the contact point leads the
  axle by ``r tan(delta) psi``; the wheel's rotation there adds ``V psi tan(delta) sin(delta)``
  to the horizontal slip ``V psi cos(delta)`` in the contact plane. The spin sign is the one
  for which an inward-leaning contact normal pushes the wheel towards the track centre, as
  CONTACT's centred-wheelset result shows. The contact points are found at the wheelset's
  yaw (:meth:`ContactGeometry.solve` with ``yaw_rad``; contact locus of the yawed wheel), unless
  ``yaw_in_contact_search=False`` (the former 2-D search at zero yaw; yaw then enters only the
  creepages).

References
----------
MANCHESTER_CONTACT_BENCHMARK
VOLLEBREGT_CONTACT
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from trainsim3d.contact.creep import creep_forces
from trainsim3d.contact.geometry import ContactGeometry, ContactPoint
from trainsim3d.contact.hertz import hertz_ellipse, hertz_stiffness
from trainsim3d.errors import InputError


@dataclass(frozen=True)
class WheelForces:
    """Total forces on one rail (N) in the track frame (x fwd, Y right, Z down)."""

    fx_n: float
    fy_n: float
    fz_n: float
    normal_forces_n: tuple[float, ...]
    semi_axes_m: tuple[tuple[float, float], ...]
    contact_angles_rad: tuple[float, ...]


def _wheel(points: tuple[ContactPoint, ...], sign: float, *, load_n: float, speed_mps: float,
           pitch_rate_radps: float, yaw_rad: float, law: str, friction: float,
           shear_modulus_pa: float, poisson: float, options: dict) -> WheelForces:
    gaps = np.array([p.gap_m for p in points])
    angles = np.array([p.contact_angle_rad for p in points])
    radii = np.array([p.rolling_radius_m for p in points])
    ax = np.array([p.curvature_x_per_m for p in points])
    bx = np.array([p.curvature_y_per_m for p in points])
    stiff = hertz_stiffness(ax, bx, shear_modulus_pa=shear_modulus_pa, poisson=poisson)
    xi = (speed_mps * math.cos(yaw_rad) - pitch_rate_radps * radii) / speed_mps
    eta = -sign * math.sin(yaw_rad) / np.cos(angles)
    phi = np.sin(angles) / radii
    cos_d, sin_d = np.cos(angles), np.sin(angles)

    def patches(approach: float):
        pen = np.maximum(approach - gaps, 0.0) * cos_d
        normal = stiff * pen ** 1.5
        on = normal > 0.0
        a = np.ones_like(normal) * 1e-3
        b = np.ones_like(normal) * 1e-3
        if on.any():
            a[on], b[on], _ = hertz_ellipse(ax[on], bx[on], normal_force_n=normal[on],
                                            shear_modulus_pa=shear_modulus_pa, poisson=poisson)
        fx, fy, _ = creep_forces(law, normal_force_n=normal, creepage_x=xi, creepage_y=eta,
                                 spin_per_m=phi, a_m=a, b_m=b, friction=friction,
                                 shear_modulus_pa=shear_modulus_pa, poisson=poisson, **options)
        return normal, a, b, fx, fy

    def vertical(approach: float) -> float:
        normal, _, _, _, fy = patches(approach)
        return float(np.sum(normal * cos_d + fy * sin_d)) - load_n

    upper = 1e-5
    while vertical(upper) < 0.0:
        upper *= 2.0
        if upper > 1e-2:
            raise InputError("wheelset forces: no approach carries the wheel load")
    approach = brentq(vertical, 0.0, upper, xtol=1e-13)
    normal, a, b, fx, fy = patches(approach)
    # force on the wheel: fx t_x + fy t_y + N n; on the rail: minus that
    f_y = float(np.sum(sign * (normal * sin_d - fy * cos_d)))
    f_z = float(np.sum(normal * cos_d + fy * sin_d))
    return WheelForces(fx_n=float(-np.sum(fx)), fy_n=f_y, fz_n=f_z,
                       normal_forces_n=tuple(float(v) for v in normal),
                       semi_axes_m=tuple((float(p), float(q)) for p, q in zip(a, b)),
                       contact_angles_rad=tuple(float(v) for v in angles))


def wheelset_rail_forces(geometry: ContactGeometry, *, y_m: float, yaw_rad: float,
                         wheel_load_n: float, speed_mps: float, friction: float,
                         law: str = "fastsim", pitch_rate_radps: float | None = None,
                         shear_modulus_pa: float = 82e9, poisson: float = 0.28,
                         yaw_in_contact_search: bool = True,
                         **options) -> tuple[WheelForces, WheelForces, float]:
    """Forces on the left and right rails for a wheelset at shift ``y_m`` and yaw ``yaw_rad``.

    ``pitch_rate_radps`` defaults to ``2 V / (r_left + r_right)`` (free rolling on the mean
    rolling radius of the first contacts). Returns ``(left, right, pitch_rate)``.
    """
    if not wheel_load_n > 0.0:
        raise InputError(f"wheelset forces: wheel_load_n must be positive, got "
                         f"{wheel_load_n!r}")
    if not speed_mps > 0.0:
        raise InputError(f"wheelset forces: speed_mps must be positive, got {speed_mps!r}")
    sol = geometry.solve(y_m, yaw_rad=yaw_rad if yaw_in_contact_search else 0.0)
    if pitch_rate_radps is None:
        pitch_rate_radps = 2.0 * speed_mps / (sol.left[0].rolling_radius_m
                                              + sol.right[0].rolling_radius_m)
    common = dict(load_n=wheel_load_n, speed_mps=speed_mps, pitch_rate_radps=pitch_rate_radps,
                  yaw_rad=yaw_rad, law=law, friction=friction,
                  shear_modulus_pa=shear_modulus_pa, poisson=poisson, options=options)
    left = _wheel(sol.left, -1.0, **common)
    right = _wheel(sol.right, 1.0, **common)
    return left, right, pitch_rate_radps
