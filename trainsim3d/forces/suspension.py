"""Force laws of the three-piece freight bogie's suspension (pure functions, no Exudyn).

The 3-D wagon builders (:mod:`trainsim3d.mbs.bogie`) evaluate these laws inside their
connectors; they live here so that they can be tested against hand calculations on their own.
Each law is written once over the elementary functions of a :class:`ScalarOps` (``sqrt``,
``maximum``, ``minimum``, ``where``): with :data:`FLOAT_OPS` (the default) it is plain Python
arithmetic, with :data:`NUMPY_OPS` element-wise on arrays, and the 3-D elements call the very
same functions once on Exudyn's symbolic scalars to compile them (no second copy of a law).

Friction wedge (variable-friction snubber)
    A massless wedge sits between the bolster's sloped pocket face (angle ``theta`` from the
    vertical) and the side frame's vertical column face. Its control spring pushes it up with
    ``F_s``. With limiting friction on both faces (``mu_c`` on the column, ``mu_s`` on the slope,
    each opposing the slip on its face), the two force balances of the wedge give the column
    normal force in closed form::

        loading (bolster moving down):
            N = F_s (1 - mu_s tan t) / (tan t + mu_s - mu_c (1 - mu_s tan t))
        unloading (bolster moving up):
            N = F_s (1 + mu_s tan t) / (tan t - mu_s + mu_c (1 + mu_s tan t))

    (derivation: column force ``(N, +-mu_c N)``, slope force ``N_s`` along the slope normal
    ``(-cos t, -sin t)`` plus ``+-mu_s N_s`` along the slope; horizontal and vertical sums zero).
    The friction on the column is ``F_f = mu_c N``; the bolster carries ``F_s + F_f`` on loading
    and ``F_s - F_f`` on unloading. Because the control spring is compressed with the load
    springs, ``F_s`` and so the damping rise with the load, which is the point of the design.
    With ``mu_s = 0`` this is the common textbook form ``N = F_s / (tan t -+ mu_c)``.

Regularised Coulomb friction
    ``f = -F_max v / sqrt(v^2 + v_eps^2)``: odd, smooth, within ``v_eps`` of the sliding value
    for ``|v| >> v_eps`` and a steep viscous branch (slope ``F_max / v_eps``) through stick, so an
    implicit integrator needs no event handling. Energy per cycle of a sinusoidal slip of
    amplitude ``A`` tends to the Coulomb value ``4 F_max A`` as ``v_eps / (A omega) -> 0``.

Centre plate
    Flat disc of radius ``R`` under uniform pressure carrying ``F_v``: the sliding friction
    moment against relative yaw is ``M = (2/3) mu F_v R`` (integral of ``mu p r dA`` with
    ``p = F_v / (pi R^2)``); the plate's friction, in the plane and in yaw, is the per-step
    stick/slip law of :mod:`trainsim3d.forces.stick_slip` with these limits. The plate transmits a rocking (roll or pitch) moment only up to
    ``F_v R``: beyond it the body tips onto the rim (the rocking stop), so the elastic tilt
    moment ``k phi`` is clipped at ``+- F_v R``. Horizontally the bowl has a radial clearance
    ``c``: no force while the radial offset ``r <= c``, ``k_r (r - c)`` beyond it.

Constant-contact side bearing
    A preloaded elastic element: ``F = max(0, P_0 + k delta)`` with ``delta`` the compression
    from the installed height (the bearing lifts off at ``delta = -P_0 / k``). Its friction
    opposes the sliding of the body over the bearing; with bearings at ``+- y_sb`` the yaw
    moment against the bogie's yaw rate is ``-mu (F_left + F_right) y_sb sign(omega)``.

References
----------
TRAIN_TRACK_2016, section 4 (three-piece bogie: side frames, bolster, wedges, side bearings).
CURVING_BRAKING, section 3 (C80 wagons on ZK6 three-piece bogies in SIMPACK: rubber pads,
    coil springs, friction wedges, side bearings).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError


@dataclass(frozen=True)
class ScalarOps:
    """The elementary functions the laws below are written in.

    Each law is written once over these, so that the same formula runs on Python floats
    (:data:`FLOAT_OPS`), on numpy arrays (:data:`NUMPY_OPS`) and on the symbolic scalars from
    which :mod:`trainsim3d.mbs` compiles its elements' fast path (Exudyn's symbolic user
    functions, evaluated without Python). ``where(condition, a, b)`` is ``a`` where the
    condition holds, else ``b``.
    """

    sqrt: Callable
    maximum: Callable
    minimum: Callable
    where: Callable


def _where_float(condition, a, b):
    return a if condition else b


FLOAT_OPS = ScalarOps(sqrt=math.sqrt, maximum=max, minimum=min, where=_where_float)
"""Plain Python floats (the reference path)."""
NUMPY_OPS = ScalarOps(sqrt=np.sqrt, maximum=np.maximum, minimum=np.minimum, where=np.where)
"""Element-wise on numpy arrays."""


def _ops_for(*values) -> ScalarOps:
    """:data:`NUMPY_OPS` if any value is an array, else :data:`FLOAT_OPS`."""
    if any(isinstance(v, np.ndarray) and v.ndim > 0 for v in values):
        return NUMPY_OPS
    return FLOAT_OPS


def regularised_coulomb_force_n(slip_velocity_mps, *, force_limit_n,
                                regularisation_speed_mps: float,
                                ops: ScalarOps | None = None):
    """Friction force opposing slip: ``-F_max v / sqrt(v^2 + v_eps^2)`` (N).

    Works on scalars and arrays (or on *ops*' scalars); ``force_limit_n`` >= 0 is the Coulomb
    value ``mu N``.
    """
    if ops is None:
        ops = _ops_for(slip_velocity_mps, force_limit_n)
        if ops is NUMPY_OPS:
            slip_velocity_mps = np.asarray(slip_velocity_mps, dtype=float)
            force_limit_n = np.asarray(force_limit_n, dtype=float)
    v = slip_velocity_mps
    return -force_limit_n * v / ops.sqrt(v * v + regularisation_speed_mps ** 2)


def regularised_coulomb_2d_n(velocity_a_mps, velocity_b_mps, *, force_limit_n,
                             regularisation_speed_mps: float,
                             ops: ScalarOps = FLOAT_OPS) -> tuple:
    """Friction force opposing a slip in a plane: ``-F_max v / sqrt(|v|^2 + v_eps^2)`` (N).

    The two components of the slip velocity in, the two of the force out (same axes). A
    negative ``force_limit_n`` (a contact in tension) is taken as 0.
    """
    limit = ops.maximum(force_limit_n, 0.0)
    scale = -limit / ops.sqrt(velocity_a_mps * velocity_a_mps
                              + velocity_b_mps * velocity_b_mps
                              + regularisation_speed_mps * regularisation_speed_mps)
    return scale * velocity_a_mps, scale * velocity_b_mps


def _wedge_factors(wedge_angle_rad: float, column_friction: float,
                   slope_friction: float) -> tuple[float, float]:
    """``N / F_s`` of the loading and the unloading balance (module docstring), or InputError."""
    tan_t = math.tan(wedge_angle_rad)
    mu_c, mu_s = column_friction, slope_friction
    num_load, num_unload = 1.0 - mu_s * tan_t, 1.0 + mu_s * tan_t
    den_load = tan_t + mu_s - mu_c * num_load
    den_unload = tan_t - mu_s + mu_c * num_unload
    if num_load <= 0.0 or den_load <= 0.0 or den_unload <= 0.0:
        raise InputError(f"friction wedge: angle {math.degrees(wedge_angle_rad):.1f} deg with "
                         f"column friction {mu_c} and slope friction {mu_s} self-locks "
                         "(the wedge force balance has no positive solution)")
    return num_load / den_load, num_unload / den_unload


def wedge_column_normal_force_n(control_force_n, *, wedge_angle_rad: float,
                                column_friction: float, slope_friction: float,
                                loading: bool) -> float:
    """Normal force of the side-frame column on one wedge, closed form (see module docstring).

    ``control_force_n`` is the control spring's force ``F_s`` (>= 0), ``wedge_angle_rad`` the
    slope angle from the vertical, ``loading`` True while the bolster moves down relative to the
    side frame. Raises :class:`InputError` for a self-locking geometry (denominator <= 0).
    """
    load, unload = _wedge_factors(wedge_angle_rad, column_friction, slope_friction)
    return control_force_n * (load if loading else unload)


def wedge_friction_force_n(vertical_velocity_mps, control_force_n, *, wedge_angle_rad: float,
                           column_friction: float, slope_friction: float,
                           regularisation_speed_mps: float,
                           lateral_velocity_mps=0.0,
                           ops: ScalarOps = FLOAT_OPS) -> tuple:
    """Friction force of one wedge on the bolster, ``(lateral, vertical)`` in N.

    ``vertical_velocity_mps`` is the bolster's velocity relative to the side frame (negative:
    loading), ``lateral_velocity_mps`` its lateral slip along the column face. The column normal
    force is the loading balance's for ``v_z << -v_eps`` and the unloading one's for
    ``v_z >> v_eps``, blended in between by ``s = v_z / sqrt(v_z^2 + v_eps^2)``;
    the friction ``mu_c N`` opposes the slip on the column face, regularised as in
    :func:`regularised_coulomb_force_n` over the slip speed ``sqrt(v_y^2 + v_z^2)``. It is
    continuous through zero slip and proportional to the control-spring force (a negative
    control force is taken as 0).
    """
    if ops is FLOAT_OPS:
        vertical_velocity_mps = float(vertical_velocity_mps)
        lateral_velocity_mps = float(lateral_velocity_mps)
        control_force_n = float(control_force_n)
    vz, vy = vertical_velocity_mps, lateral_velocity_mps
    load, unload = _wedge_factors(wedge_angle_rad, column_friction, slope_friction)
    control = ops.maximum(control_force_n, 0.0)
    eps = regularisation_speed_mps
    # the normal force passes from the unloading to the loading balance across the same
    # regularisation band (a jump at v = 0 stalled Newton at the turning points of a bounce)
    s_z = vz / ops.sqrt(vz * vz + eps * eps)
    normal = control * (0.5 * (load + unload) - 0.5 * (load - unload) * s_z)
    return regularised_coulomb_2d_n(vy, vz, force_limit_n=column_friction * normal,
                                    regularisation_speed_mps=eps, ops=ops)


def centre_plate_rocking_moment_nm(tilt_rad, *, vertical_force_n, radius_m: float,
                                   tilt_stiffness_nm_per_rad: float,
                                   ops: ScalarOps = FLOAT_OPS):
    """Restoring moment of the centre plate against relative roll or pitch (N m).

    ``-k phi`` clipped at ``+- F_v R``: beyond it the body rocks on the plate's rim.
    """
    if ops is FLOAT_OPS:
        vertical_force_n = float(vertical_force_n)
        tilt_rad = float(tilt_rad)
    limit = ops.maximum(vertical_force_n, 0.0) * radius_m
    return -ops.minimum(ops.maximum(tilt_stiffness_nm_per_rad * tilt_rad, -limit), limit)


def centre_plate_clearance_force_n(offset_x_m, offset_y_m, *, clearance_m: float,
                                   stiffness_n_per_m: float,
                                   ops: ScalarOps = FLOAT_OPS) -> tuple:
    """Horizontal force of the centre bowl's rim (N, x and y) for a radial offset of the plate.

    Zero while ``r = sqrt(x^2 + y^2) <= c``; ``-k (r - c)`` along the offset beyond it.
    """
    r = ops.sqrt(offset_x_m * offset_x_m + offset_y_m * offset_y_m)
    # r > c >= 0 wherever the second branch is taken, so its division is safe
    scale = ops.where(r > clearance_m,
                      -stiffness_n_per_m * (r - clearance_m) / ops.maximum(r, 1e-300), 0.0)
    return scale * offset_x_m, scale * offset_y_m


def side_bearing_force_n(compression_m, *, preload_n: float, stiffness_n_per_m: float,
                         ops: ScalarOps = FLOAT_OPS):
    """Vertical force of a constant-contact side bearing (N, compressive >= 0).

    ``max(0, P_0 + k delta)``, ``delta`` the compression from the installed height.
    """
    if ops is FLOAT_OPS:
        compression_m = float(compression_m)
    return ops.maximum(0.0, preload_n + stiffness_n_per_m * compression_m)


def side_bearing_yaw_moment_nm(relative_yaw_rate_radps, *, normal_forces_n, half_spacing_m: float,
                               friction: float, regularisation_speed_mps: float) -> float:
    """Friction yaw moment of a pair of side bearings at ``+- y_sb`` on the bogie (N m).

    Each bearing slides at ``|omega| y_sb``; the moment is
    ``-mu (F_left + F_right) y_sb s(omega y_sb)`` with the regularised sign ``s``.
    """
    total = float(sum(max(float(f), 0.0) for f in normal_forces_n))
    slip = float(relative_yaw_rate_radps) * half_spacing_m
    return half_spacing_m * regularised_coulomb_force_n(
        slip, force_limit_n=friction * total, regularisation_speed_mps=regularisation_speed_mps)
