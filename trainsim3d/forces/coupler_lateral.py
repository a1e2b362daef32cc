"""Lateral and rotary laws of a coupler between two car bodies (plan view), pure functions.

The two coupled couplers are taken as one rigid bar between the front car's rear draft key K1
and the rear car's front draft key K2 (no relative rotation of the two heads). In plan:

* **swing angles**: at each key, the angle from the car's outward centre line (backwards at
  the front car's rear key, forwards at the rear car's front key) to the bar pointing away from
  that car, counter-clockwise seen from above positive (:func:`swing_angles_rad`);
* **steady curve** (closed form, :func:`steady_curve_swing_angle_rad`): two equal cars whose
  bogie centres lie on a circle of radius R (half bogie distance ``b``), draft keys ``a`` from
  the car centre, bar length ``Lc``. The keys lie on the circle of radius
  ``rk = sqrt(R^2 - b^2 + a^2)`` and the bar is a chord of it, so by symmetry
  ``theta = atan(a / sqrt(R^2 - b^2)) + asin(Lc / (2 rk))``  (about ``(a + Lc/2)/R``);
* **rotary stop** (eq. 3 of the curving-under-braking study): no moment while
  ``|alpha| <= theta_max``, ``k_b (alpha - sign(alpha) theta_max)`` beyond it;
* **tail friction** (its eq. 4): the coupler tail's convex face rubbing in the follower under the
  compressive force ``Fc``: a stick spring-damper ``c s + d v`` while it holds
  (``|v| <= v_switch`` and ``|f| <= mu_stick Fc``), sliding friction ``sign(v) mu_slip Fc``
  otherwise, nothing in tension (:func:`tail_friction_n`). Its branches jump (at
  ``|v| = v_switch`` and at ``v = 0`` while slipping), which an implicit solver cannot
  iterate through: the 3-D model uses the **regularised** form
  (:func:`tail_friction_regularised_n`, :func:`tail_friction_update`: a reset-integrator
  stick spring, eq. 4's branch chosen once per step, a continuous law inside the step);
* **forces at the draft keys** (force equilibrium of the bar, the 2016 VSD model's eq. 9): the
  bar carries its axial force ``F`` (tension positive) and, from the moments ``M1``, ``M2`` the
  cars apply to it at the keys (counter-clockwise positive), a shear ``(M1 + M2) / Lc``
  perpendicular to it. Resolved on each car's left axis:
  ``H1 = -F sin(theta_1) + (M1 + M2)/Lc cos(theta_1)`` on the front car,
  ``H2 = +F sin(theta_2) - (M1 + M2)/Lc cos(theta_2)`` on the rear car; in a global frame the
  two forces are equal and opposite (the bar is massless).

References
----------
CURVING_BRAKING, eqs. 3-4.
TRAIN_TRACK_2016, eqs. 6-9.
HAESSIG_FRIEDLAND_1991 (the reset-integrator friction model behind the regularised tail law).
"""

from __future__ import annotations

import math

import numpy as np

from trainsim3d.errors import InputError


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def swing_angles_rad(front_heading_rad: float, rear_heading_rad: float, key_front_xy,
                     key_rear_xy) -> tuple[float, float]:
    """Swing angles ``(theta_1, theta_2)`` of the bar from the front car's rear key K1 to the
    rear car's front key K2, each against that car's outward centre line (CCW positive)."""
    dx = float(key_rear_xy[0]) - float(key_front_xy[0])
    dy = float(key_rear_xy[1]) - float(key_front_xy[1])
    if dx == 0.0 and dy == 0.0:
        raise InputError("coupler bar of zero length: the draft keys coincide")
    bar = math.atan2(dy, dx)  # K1 -> K2, pointing away from the front car
    theta_front = _wrap(bar - (front_heading_rad + math.pi))
    theta_rear = _wrap((bar + math.pi) - rear_heading_rad)
    return theta_front, theta_rear


def steady_curve_swing_angle_rad(radius_m: float, *, half_bogie_distance_m: float,
                                 key_offset_m: float, bar_length_m: float) -> float:
    """Swing angle of the bar between two equal cars on a circular curve (closed form)."""
    r, b, a, lc = radius_m, half_bogie_distance_m, key_offset_m, bar_length_m
    if not (r > b > 0.0 and a > 0.0 and lc > 0.0):
        raise InputError("steady-curve swing angle: expected R > half bogie distance > 0 and "
                         "positive key offset and bar length")
    d = math.sqrt(r * r - b * b)
    rk = math.sqrt(d * d + a * a)
    if lc > 2.0 * rk:
        raise InputError("steady-curve swing angle: the bar is longer than the key circle")
    return math.atan(a / d) + math.asin(lc / (2.0 * rk))


def rotary_stop_moment_nm(angle_rad, *, free_angle_rad: float, stiffness_nm_per_rad: float):
    """Restoring moment of the rotary stop, ``k_b (alpha - sign(alpha) theta_max)`` beyond the
    free angle, zero within it (acts against the swing: the caller applies ``-moment``)."""
    if not (free_angle_rad >= 0.0 and stiffness_nm_per_rad >= 0.0):
        raise InputError("rotary stop: free angle and stiffness must be >= 0")
    if isinstance(angle_rad, float):  # scalar path (the 3-D element calls it per iteration)
        excess = abs(angle_rad) - free_angle_rad
        return math.copysign(stiffness_nm_per_rad * excess, angle_rad) if excess > 0.0 else 0.0
    a = np.asarray(angle_rad, dtype=float)
    excess = np.abs(a) - free_angle_rad
    return np.where(excess > 0.0, stiffness_nm_per_rad * np.sign(a) * excess, 0.0)


def tail_friction_n(compression_n: float, slip_m: float, slip_rate_mps: float, *,
                    stick_stiffness_n_per_m: float, stick_damping_ns_per_m: float,
                    switch_speed_mps: float, mu_stick: float, mu_slip: float
                    ) -> tuple[float, bool]:
    """Friction force of the coupler tail and whether it sticks.

    ``compression_n`` is the compressive force in the coupler (>= 0; tension gives no
    friction), ``slip_m`` the tail's displacement since it last stuck, ``slip_rate_mps`` its
    rate. The force opposes the motion: ``-(c s + d v)`` when sticking, ``-sign(v) mu_slip Fc``
    when slipping. The caller resets ``slip_m`` to 0 when the tail re-sticks after slipping.
    """
    if compression_n <= 0.0:
        return 0.0, False
    stick = stick_stiffness_n_per_m * slip_m + stick_damping_ns_per_m * slip_rate_mps
    if abs(slip_rate_mps) <= switch_speed_mps and abs(stick) <= mu_stick * compression_n:
        return -stick, True
    direction = math.copysign(1.0, slip_rate_mps if slip_rate_mps != 0.0 else stick)
    return -direction * mu_slip * compression_n, False


def tail_friction_regularised_n(compression_n: float, elastic_m: float, slip_rate_mps: float,
                                *, stick_stiffness_n_per_m: float,
                                stick_damping_ns_per_m: float, mu_limit: float) -> float:
    """Tail friction force inside one time step, continuous in the displacement and the rate.

    ``f = -clamp(c z + d v, -mu_lim Fc, +mu_lim Fc)`` with ``z`` the stick spring's extension
    (the tail's displacement since its anchor), ``v`` its rate, ``Fc`` the compressive force
    (``f = 0`` in tension) and ``mu_lim`` the limit of the branch eq. 4 chose at the start of
    the step (:func:`tail_friction_update`: ``mu_stick`` while sticking, ``mu_slip`` while
    slipping). Below the limit this is eq. 4's stick force ``-(c s + d v)``; at the limit it
    is its slip force ``-sign(v) mu Fc``. Unlike eq. 4 it has no jump at ``|v| = v_switch`` or
    at ``v = 0``: a reversal while slipping unloads the stick spring over ``2 mu Fc / c`` of
    travel (the contact's compliance) instead of flipping the force at once. Measured: eq. 4
    itself, evaluated in every Newton iteration, stopped the 3-D solve of three C70 on R 500 m
    when a compressed tail's rate hovered at ``v_switch`` (the force alternating between its
    stick and slip values from one iteration to the next: 551 evaluations in the failing step,
    against 5-30 in the steps before).

    References
    ----------
    CURVING_BRAKING, eq. 4.
    HAESSIG_FRIEDLAND_1991 (reset-integrator model).
    """
    if compression_n <= 0.0:
        return 0.0
    limit = mu_limit * compression_n
    trial = stick_stiffness_n_per_m * elastic_m + stick_damping_ns_per_m * slip_rate_mps
    return -min(max(trial, -limit), limit)


def tail_friction_update(compression_n: float, elastic_m: float, slip_rate_mps: float, *,
                         stick_stiffness_n_per_m: float, stick_damping_ns_per_m: float,
                         switch_speed_mps: float, mu_stick: float, mu_slip: float
                         ) -> tuple[float, float]:
    """Eq. 4's branch on a converged state: the stick spring's extension and the friction
    limit for the next step, ``(z_next, mu_lim)``.

    Sticking (eq. 4: ``|v| <= v_switch`` and ``|c z + d v| <= mu_stick Fc``): ``z`` kept,
    limit ``mu_stick``. Slipping: limit ``mu_slip`` and the spring reset to hold the slip force,
    ``z = sign(v) mu_slip Fc / c`` (the reset integrator: the tail slides and the spring's
    extension stops growing). In tension, or without a stick spring: ``z = 0``, limit
    ``mu_stick`` (the tail re-sticks where it is when it is loaded again).

    References
    ----------
    CURVING_BRAKING, eq. 4.
    HAESSIG_FRIEDLAND_1991 (reset-integrator model).
    """
    if compression_n <= 0.0 or stick_stiffness_n_per_m <= 0.0:
        return 0.0, mu_stick
    _, sticking = tail_friction_n(
        compression_n, elastic_m, slip_rate_mps, stick_stiffness_n_per_m=stick_stiffness_n_per_m,
        stick_damping_ns_per_m=stick_damping_ns_per_m, switch_speed_mps=switch_speed_mps,
        mu_stick=mu_stick, mu_slip=mu_slip)
    if sticking:
        return elastic_m, mu_stick
    trial = stick_stiffness_n_per_m * elastic_m + stick_damping_ns_per_m * slip_rate_mps
    direction = math.copysign(1.0, slip_rate_mps if slip_rate_mps != 0.0 else trial)
    return direction * mu_slip * compression_n / stick_stiffness_n_per_m, mu_slip


def draft_key_lateral_forces_n(axial_force_n: float, theta_front_rad: float,
                               theta_rear_rad: float, *, moment_front_nm: float = 0.0,
                               moment_rear_nm: float = 0.0, bar_length_m: float
                               ) -> tuple[float, float]:
    """Lateral forces ``(H1, H2)`` the bar applies to the front and the rear car at their keys,
    each along that car's left axis (N); formulas in the module docstring."""
    if not bar_length_m > 0.0:
        raise InputError("coupler bar length must be > 0")
    shear = (moment_front_nm + moment_rear_nm) / bar_length_m
    front = -axial_force_n * math.sin(theta_front_rad) + shear * math.cos(theta_front_rad)
    rear = axial_force_n * math.sin(theta_rear_rad) - shear * math.cos(theta_rear_rad)
    return front, rear


def coupler_vertical_friction_n(axial_force_n: float, relative_speed_mps: float, *,
                                gear_engaged: bool, mu_static: float, mu_dynamic: float,
                                switch_speed_mps: float) -> float:
    """Vertical friction between the coupled heads (the 2016 VSD model's eqs. 10-12), in N.

    Zero while the connection is inside its slack (``gear_engaged`` False: the heads do not
    bear on each other). Otherwise, with ``N = |F|`` the axial force and ``v`` the relative
    vertical speed of the two heads: below the switching speed ``v_r`` the friction grows
    linearly, ``-mu_0 N v / v_r`` (static branch), above it ``-mu_d N sign(v)`` (dynamic
    branch). The result opposes ``v`` (a force on the moving head).
    """
    if not (switch_speed_mps > 0.0 and mu_static >= 0.0 and mu_dynamic >= 0.0):
        raise InputError("coupler vertical friction: expected switch speed > 0 and "
                         "friction coefficients >= 0")
    if not gear_engaged:
        return 0.0
    normal = abs(axial_force_n)
    if abs(relative_speed_mps) < switch_speed_mps:
        return -mu_static * normal * relative_speed_mps / switch_speed_mps
    return -math.copysign(mu_dynamic * normal, relative_speed_mps)
