"""Coulomb friction as a per-step stick/slip law (a reset-integrator bristle), pure functions.

A dry contact that must hold a force below ``mu N`` (stick) and slide at ``mu N`` (slip) is
written, for an implicit integrator with a fixed step, in two parts:

* **inside a step** (every Newton iteration), a stick spring-damper from an *anchor* that is
  held fixed over the step, clamped at the friction limit ``L = mu N``::

      trial = k z + c v              z = x - anchor (the spring's extension), v = dx/dt
      f     = -trial                 if |trial| <= L           (stick)
      f     = -L trial / |trial|     otherwise                 (slip)

  In the plane (two components) the clamp acts on the length of the trial vector. The force
  is continuous in ``x`` and ``v`` (no regularisation band in the speed: a sliding speed that
  reverses inside the step unloads the spring over ``2 L / k`` of travel instead of flipping
  the force), so Newton sees one smooth branch per step.
* **once per accepted step** (:func:`stick_slip_update` / :func:`stick_slip_update_2d`, on the
  converged state), the anchor is moved so that the spring's own force ``k z`` lies within the
  limit: ``z <- z min(1, L / (k |z|))`` (the return mapping of an elastic, perfectly plastic
  element). While the contact slides the anchor follows it at ``L / k`` behind, the spring
  holds ``L`` and the contact dissipates ``L`` times the distance slid; while it sticks the
  anchor stays and the creep is bounded by ``L / k``.

``L`` is taken from the normal force committed at the start of the step (one step of lag, the
same as the coupler tail's), so inside the step the law is piecewise linear in ``z`` and ``v``.
Every function is written over a :class:`~trainsim3d.forces.suspension.ScalarOps` where it is
evaluated inside Newton, so that the 3-D elements compile the very same expression.

References
----------
HAESSIG_FRIEDLAND_1991 (reset-integrator friction model: a stick spring whose anchor is reset
    when the force reaches the sliding value).
"""

from __future__ import annotations

import math

from trainsim3d.errors import InputError
from trainsim3d.forces.suspension import FLOAT_OPS, ScalarOps

TINY_N = 1e-9
"""Added (squared) under the root of the trial force's length so that a zero trial vector has
a defined derivative (1e-9 N: far below any friction force of interest)."""


def _check(stiffness: float, damping: float) -> None:
    if not (stiffness > 0.0 and damping >= 0.0 and math.isfinite(stiffness)
            and math.isfinite(damping)):
        raise InputError(f"stick/slip friction: stiffness {stiffness!r} N/m must be > 0 and "
                         f"damping {damping!r} N s/m >= 0")


def stick_slip_force_n(elastic_m, rate_mps, *, stiffness_n_per_m: float,
                       damping_ns_per_m: float, force_limit_n, ops: ScalarOps = FLOAT_OPS):
    """Friction force inside a step, one direction: ``-clamp(k z + c v, -L, L)`` (N).

    ``elastic_m`` is ``z`` (displacement since the anchor), ``rate_mps`` its rate,
    ``force_limit_n`` the limit ``L`` (a negative limit is taken as 0).
    """
    limit = ops.maximum(force_limit_n, 0.0)
    trial = stiffness_n_per_m * elastic_m + damping_ns_per_m * rate_mps
    return -ops.minimum(ops.maximum(trial, -limit), limit)


def stick_slip_force_2d_n(elastic_a_m, elastic_b_m, rate_a_mps, rate_b_mps, *,
                          stiffness_n_per_m: float, damping_ns_per_m: float, force_limit_n,
                          ops: ScalarOps = FLOAT_OPS) -> tuple:
    """Friction force inside a step in a plane, ``(f_a, f_b)`` (N): the trial vector
    ``k z + c v`` scaled to length ``L`` where it is longer, with the sign that opposes it."""
    limit = ops.maximum(force_limit_n, 0.0)
    ta = stiffness_n_per_m * elastic_a_m + damping_ns_per_m * rate_a_mps
    tb = stiffness_n_per_m * elastic_b_m + damping_ns_per_m * rate_b_mps
    length = ops.sqrt(ta * ta + tb * tb + TINY_N * TINY_N)
    scale = ops.minimum(1.0, limit / length)
    return -scale * ta, -scale * tb


def stick_slip_update(elastic_m: float, *, stiffness_n_per_m: float,
                      force_limit_n: float) -> float:
    """The spring's extension kept for the next step: ``z`` clipped to ``+- L / k``.

    Called once per accepted step on the converged ``z``; the caller moves its anchor to
    ``x - z_next``.
    """
    _check(stiffness_n_per_m, 0.0)
    reach = max(float(force_limit_n), 0.0) / stiffness_n_per_m
    return min(max(float(elastic_m), -reach), reach)


def stick_slip_update_2d(elastic_a_m: float, elastic_b_m: float, *, stiffness_n_per_m: float,
                         force_limit_n: float) -> tuple[float, float]:
    """In the plane: ``z`` scaled back onto the disc ``|z| <= L / k`` where it lies outside."""
    _check(stiffness_n_per_m, 0.0)
    reach = max(float(force_limit_n), 0.0) / stiffness_n_per_m
    za, zb = float(elastic_a_m), float(elastic_b_m)
    length = math.hypot(za, zb)
    if length <= reach:
        return za, zb
    scale = reach / length
    return za * scale, zb * scale


class StickSlipAxis:
    """The committed state of one stick/slip direction (or plane): its anchor, plus the
    friction limit of the current step. Plain Python floats; the 3-D elements mirror them in
    their compiled expressions' named leaves."""

    def __init__(self, *, stiffness_n_per_m: float, damping_ns_per_m: float,
                 dimensions: int) -> None:
        _check(stiffness_n_per_m, damping_ns_per_m)
        if dimensions not in (1, 2):
            raise InputError(f"stick/slip friction: {dimensions} dimensions; valid: 1, 2")
        self.stiffness_n_per_m = float(stiffness_n_per_m)
        self.damping_ns_per_m = float(damping_ns_per_m)
        self.anchor = [0.0] * dimensions
        self.limit_n = 0.0

    def commit(self, position, limit_n: float) -> None:
        """On the converged state of an accepted step: move the anchor (return mapping with
        the limit that held over the step), then take ``limit_n`` for the next step."""
        k = self.stiffness_n_per_m
        if len(self.anchor) == 1:
            x = float(position[0])
            z = stick_slip_update(x - self.anchor[0], stiffness_n_per_m=k,
                                  force_limit_n=self.limit_n)
            self.anchor = [x - z]
        else:
            xa, xb = float(position[0]), float(position[1])
            za, zb = stick_slip_update_2d(xa - self.anchor[0], xb - self.anchor[1],
                                          stiffness_n_per_m=k, force_limit_n=self.limit_n)
            self.anchor = [xa - za, xb - zb]
        self.limit_n = max(float(limit_n), 0.0)
