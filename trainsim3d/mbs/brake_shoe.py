"""Brake shoes on the wheel treads of a 3-D wagon: braking moment and wheelset restraint.

Tread braking of a three-piece bogie: one shoe per wheel on a brake beam between the two
wheelsets of the bogie, pushed onto the tread from inside to outside (from the bogie centre
outwards), the beam hanging in the side frames. Per wheel, one six-axis element between the
side frame of that side (marker 0) and the wheelset (marker 1), at the wheelset centre, in
axle axes (x forward, y down, z along the axle: the spin stays on the free z rotation). The
shoe touches the tread at ``r_s = s_in r x + side b z`` from the centre (``s_in = -1`` for the
bogie's front wheelset, whose shoe is behind it, ``+1`` for the rear one; ``b`` the tread's
half spacing, ``r`` the rolling radius).

* **Normal force** per shoe, the block force of the 1-D engine: ``N0 = beta c K_max`` (``c``
  the signal's level, 1 in service, the emergency cylinder level in emergency) with the
  application fraction ``beta`` of the brake signal (:class:`BrakeSignal`, the 1-D engine's
  filling law :func:`trainsim3d.forces.brakes.fill_toward`) and ``K_max`` the vehicle's
  ``[brake] block_force_max_n`` (the rigging and cylinder of the curving-under-braking study's
  eq. 1 and the 2016 VSD model's eq. 4, as the 1-D loader computes it).
* **Beam restraint** (curving-under-braking study, section 3 and its Figure 6): the lever
  pushes the beam with a constant force ``2 N0``; the beam floats along the track, its ends
  guided by the two side frames. When the tread points move toward their shoes by different
  amounts ``a_l``, ``a_r`` relative to the side frames (the wheelset yawing by ``psi`` against
  them: ``a = -+ s_in b psi``), the two shoes share ``2 N0`` unequally through their contact
  stiffness ``k_c``: ``N_l,r = N0 +- k_c (a_l - a_r) / 2``, each kept in ``[0, 2 N0]``. That
  gives the yaw moment ``-2 k_c b^2 psi`` while both shoes bear (a restraint in proportion to
  the shoe force, capped at ``2 N0 b``), and pushes the wheelset outward with ``2 N0``
  against its primary suspension (the closing of the longitudinal gap of Figure 6). The share
  is taken from the state at the start of each step and held over it (explicit: the two
  shoes are separate elements; at ``omega h`` = 0.09 for the shoes' yaw stiffness on a
  wheelset the lag is negligible). Measured: taking each shoe's yaw against its own side
  frame instead unloaded one shoe entirely on the R 300 m curve (the bogie's warp).
* **Friction**: ``phi N`` with ``phi`` the block friction law of the vehicle
  (:func:`trainsim3d.forces.brakes.block_friction`, on the force per block in kN and the
  sliding speed in km/h), against the sliding velocity ``v_t`` of the wheel's surface over the
  shoe (in the shoe's tangent plane), regularised linearly below ``v_reg``:
  ``F_t = -phi N v_t / max(|v_t|, v_reg)``. Its moment about the axle is the braking moment
  ``M = phi N r`` per shoe (the 2016 VSD model's eq. 12 / the curving study's eq. 1 per wheel).
* **Reaction**: the element applies the opposite force and moment to the side frame.

Energy: the shoes' dissipated work ``W = sum -F_t . v_t dt`` is accumulated once per step with
the trapezoidal rule (:attr:`BrakeShoeHandle.work_j`), for the work balance of a braking run.

References
----------
CURVING_BRAKING, eq. 1, section 3, Fig. 6.
TRAIN_TRACK_2016, eqs. 4 and 12.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii

from trainsim3d.errors import InputError
from trainsim3d.forces.brakes import BLOCK_FRICTION_LAWS, FILLING_CURVES, block_friction, \
    fill_toward
from trainsim3d.forces.suspension import FLOAT_OPS
from trainsim3d.mbs.bogie import SIDES, axle_frame
from trainsim3d.mbs.connectors import compiled_user_function
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.mbs.wheelset import WheelsetHandle
from trainsim3d.params.mbs import BrakeShoeData


@dataclass(frozen=True)
class ShoeBrake:
    """A vehicle's block-brake data (its ``[brake]`` section, as the 1-D engine reads it)."""

    block_force_max_n: float
    blocks: int
    friction_law: str = "constant"
    friction_constant: float = 0.3

    @classmethod
    def from_brake_spec(cls, brake) -> "ShoeBrake":
        """The block data of a vehicle's :class:`~trainsim3d.params.specs.BrakeSpec`."""
        return cls(block_force_max_n=brake.block_force_max_n, blocks=brake.blocks,
                   friction_law=brake.block_friction,
                   friction_constant=brake.block_friction_constant)

    def __post_init__(self) -> None:
        if not (self.block_force_max_n >= 0.0 and math.isfinite(self.block_force_max_n)):
            raise InputError(f"brake shoes: block_force_max_n = {self.block_force_max_n!r}; "
                             "expected >= 0 N")
        if self.friction_law not in BLOCK_FRICTION_LAWS:
            raise InputError(f"brake shoes: block friction law '{self.friction_law}'; valid: "
                             f"{', '.join(BLOCK_FRICTION_LAWS)}")


class BrakeSignal:
    """Application fraction of one vehicle's brake, stepped as the 1-D engine steps it.

    ``events`` are ``(t_s, target)`` commands at the brake valve (target 0..1, emergency
    levels above 1 allowed); they reach the vehicle ``delay_s`` later, and the fraction moves
    toward the latest arrived target by :func:`~trainsim3d.forces.brakes.fill_toward` at
    ``apply_rate_per_s`` / ``release_rate_per_s`` (1 / fill time, 1 / release time).
    ``level`` scales the block force as the 1-D engine's emergency cylinder level does.
    """

    def __init__(self, events: Sequence[tuple[float, float]], *, delay_s: float = 0.0,
                 apply_rate_per_s: float, release_rate_per_s: float,
                 filling_curve: str = "linear", level: float = 1.0) -> None:
        if filling_curve not in FILLING_CURVES:
            raise InputError(f"brake signal: filling curve '{filling_curve}'; valid: "
                             f"{', '.join(FILLING_CURVES)}")
        if not (apply_rate_per_s > 0.0 and release_rate_per_s > 0.0 and delay_s >= 0.0):
            raise InputError("brake signal: expected apply and release rates > 0 (1/s) and a "
                             "delay >= 0 s")
        self.events = sorted((float(t), float(v)) for t, v in events)
        for t, v in self.events:
            if not (math.isfinite(t) and math.isfinite(v) and v >= 0.0):
                raise InputError(f"brake signal: event ({t}, {v}); expected a finite time and "
                                 "a target >= 0")
        if not (level > 0.0 and math.isfinite(level)):
            raise InputError(f"brake signal: level {level!r}; expected > 0 (1 for service, the "
                             "vehicle's emergency_level in emergency)")
        self.level = float(level)
        self.delay_s = float(delay_s)
        self.apply_rate_per_s = float(apply_rate_per_s)
        self.release_rate_per_s = float(release_rate_per_s)
        self.curve = FILLING_CURVES[filling_curve]
        self.filling_curve = filling_curve
        self.fraction = 0.0
        self._last_t = -math.inf

    @classmethod
    def from_brake_spec(cls, brake, events: Sequence[tuple[float, float]], *,
                        emergency: bool = False, delay_s: float = 0.0) -> "BrakeSignal":
        """The signal of a vehicle's :class:`~trainsim3d.params.specs.BrakeSpec` for
        *events*: its service (or emergency) fill time, release time, filling curve and, in
        emergency, its cylinder level, as the 1-D engine uses them."""
        fill = brake.emergency_fill_time_s if emergency else brake.fill_time_s
        return cls(events, delay_s=delay_s, apply_rate_per_s=1.0 / fill,
                   release_rate_per_s=1.0 / brake.release_time_s,
                   filling_curve=brake.filling_curve,
                   level=brake.emergency_level if emergency else 1.0)

    def delayed(self, extra_s: float) -> "BrakeSignal":
        """A fresh signal whose commands arrive *extra_s* later (a settle before t = 0)."""
        return BrakeSignal(self.events, delay_s=self.delay_s + extra_s,
                           apply_rate_per_s=self.apply_rate_per_s,
                           release_rate_per_s=self.release_rate_per_s,
                           filling_curve=self.filling_curve, level=self.level)

    def target(self, t_s: float) -> float:
        target = 0.0
        for t, v in self.events:
            if t + self.delay_s <= t_s + 1e-12:
                target = v
        return target

    def step(self, t_s: float, dt_s: float) -> float:
        """Advance over ``[t_s, t_s + dt_s]``; return the fraction for that step (the wheelsets
        of a vehicle share one signal: later calls for the same step return the same)."""
        if t_s <= self._last_t:
            return self.fraction
        self._last_t = t_s
        self.fraction = float(fill_toward(self.curve, self.fraction, self.target(t_s + dt_s),
                                          self.apply_rate_per_s, self.release_rate_per_s,
                                          dt_s))
        return self.fraction


class _ShoeState:
    def __init__(self) -> None:
        self.normal_n = 0.0  # N0 of the current step
        self.mu = 0.0        # block friction of the current step
        self.share_n = 0.0   # N_left - N0 = N0 - N_right of the current step
        self.power_w = 0.0   # dissipation at the start of the step
        self.work_j = 0.0


class _SymbolicShoeState:
    """The per-step values of :class:`_ShoeState` as named leaves of Exudyn's symbolic
    expressions: the compiled shoe elements read them, :meth:`copy_from` sets them each step."""

    def __init__(self, name: str) -> None:
        real = exu.symbolic.Real
        self.normal_n = real(f"{name}_normal_n", 0.0)
        self.share_n = real(f"{name}_share_n", 0.0)
        self.mu = real(f"{name}_mu", 0.0)

    def copy_from(self, state: _ShoeState) -> None:
        self.normal_n.SetValue(state.normal_n)
        self.share_n.SetValue(state.share_n)
        self.mu.SetValue(state.mu)


@dataclass(frozen=True)
class BrakeShoeHandle:
    """The shoes of one wheelset (``v{V}_ws{W}``)."""

    wheelset: WheelsetHandle
    side_frames: tuple[BodyHandle, BodyHandle]
    inward_sign: float
    _elements: tuple[int, int] = field(repr=False)
    _laws: tuple = field(repr=False)
    _state: _ShoeState = field(repr=False)

    @property
    def work_j(self) -> float:
        """Work dissipated by the shoe friction since t = 0 (J), to the start of this step."""
        return self._state.work_j

    def shoe_forces_n(self, model: MbsModel) -> dict[str, tuple[float, float]]:
        """``{side: (normal N, friction |F_t|)}`` in the current configuration."""
        out = {}
        for (side, _), law, obj in zip(SIDES, self._laws, self._elements):
            d, phi, v, omega = _kinematics(model, obj)
            normal, friction, _ = law.forces(d, phi, v, omega)
            out[side] = (normal, math.hypot(friction[1], friction[2]))
        return out

    def braking_moment_nm(self, model: MbsModel) -> float:
        """Moment of the shoe friction on the wheelset about its axle, against the spin (N m,
        positive while braking a forward-rolling wheelset)."""
        total = 0.0
        for law, obj in zip(self._laws, self._elements):
            d, phi, v, omega = _kinematics(model, obj)
            _, friction, arm = law.forces(d, phi, v, omega)
            moment = arm[0] * friction[1] - arm[1] * friction[0]
            spin = omega[2]
            total += -math.copysign(1.0, spin) * moment if spin != 0.0 else abs(moment)
        return float(total)

    def sample(self, model: MbsModel) -> dict[str, float]:
        """``v{V}_ws{W}_brake_moment_kNm`` and per side ``..._{side}_shoe_N_kN`` (normal) and
        ``..._{side}_shoe_F_kN`` (friction)."""
        prefix = f"v{self.wheelset.vehicle}_ws{self.wheelset.index}"
        out = {f"{prefix}_brake_moment_kNm": 1e-3 * self.braking_moment_nm(model)}
        for side, (normal, friction) in self.shoe_forces_n(model).items():
            out[f"{prefix}_{side}_shoe_N_kN"] = 1e-3 * normal
            out[f"{prefix}_{side}_shoe_F_kN"] = 1e-3 * friction
        return out


def _kinematics(model: MbsModel, obj: int):
    model.assemble()
    get = model.mbs.GetObjectOutput
    t = exu.OutputVariableType
    return (np.asarray(get(obj, t.DisplacementLocal)), np.asarray(get(obj, t.Rotation)),
            np.asarray(get(obj, t.VelocityLocal)), np.asarray(get(obj, t.AngularVelocityLocal)))


class _ShoeLaw:
    """Forces of one shoe in the element's axle axes (x forward, y down, z axle left)."""

    def __init__(self, state: _ShoeState, *, side_sign: float, inward_sign: float,
                 radius_m: float, half_spacing_m: float, data: BrakeShoeData) -> None:
        self.state = state
        self.side_sign = side_sign
        self.inward_sign = inward_sign
        self.arm = (inward_sign * radius_m, 0.0, side_sign * half_spacing_m)
        self.k_c = data.beam_contact_stiffness_n_per_m
        self.half_spacing_m = half_spacing_m
        self.v_reg = data.regularisation_speed_mps

    def forces(self, d, phi, v, omega, ops=FLOAT_OPS, state=None):
        """``(normal N, friction vector on the wheel, arm)`` (N, N, m) in element axes.

        ``state`` holds the step's ``normal_n``, ``share_n`` and ``mu`` (this shoe's
        :class:`_ShoeState` if None; the symbolic leaves for the compiled element, with
        ``ops`` :data:`~trainsim3d.mbs.connectors.SYMBOLIC_OPS`). Plain scalar arithmetic (no
        numpy per call). Without shoe force (``N0 = 0``, and then ``|share| <= N0`` is 0) the
        normal force and the friction are zero.
        """
        state = self.state if state is None else state
        if ops is FLOAT_OPS:
            v = [float(x) for x in v]
            omega = [float(x) for x in omega]
        normal = state.normal_n + self.side_sign * state.share_n  # the beam's split, per step
        # sliding of the wheel surface at the shoe, in the shoe's tangent plane (y, z): the
        # normal is along x, so the x component is left out
        ax, _, az = self.arm
        wx, wy, wz = omega[0], omega[1], omega[2]
        sy = v[1] + wz * ax - wx * az
        sz = v[2] - wy * ax
        speed = ops.sqrt(sy * sy + sz * sz)
        scale = -state.mu * normal / ops.maximum(speed, self.v_reg)
        return normal, (0.0, scale * sy, scale * sz), self.arm

    def approach_m(self, d, phi) -> float:
        """How far the tread point at this shoe has moved toward the shoe since built,
        relative to this side's side frame (which guides the beam's end), m."""
        along = float(d[0]) + self.side_sign * self.half_spacing_m * float(phi[1])
        return self.inward_sign * along

    def element_law(self, d, phi, v, omega, ops=FLOAT_OPS, state=None):
        normal, (_, fy, fz), (ax, ay, az) = self.forces(d, phi, v, omega, ops, state)
        # force on the wheel: the normal pushes it outward (-s_in x) plus the friction;
        # the wheelset (marker 1) receives minus the returned spring force and torque
        fx = -self.inward_sign * normal
        mx = ay * fz - az * fy
        my = az * fx - ax * fz
        mz = ax * fy - ay * fx
        return (-fx, -fy, -fz, -mx, -my, -mz)

    def slip_factor(self, v, omega) -> float:
        """``|s|^2 / max(|s|, v_reg)`` (m/s) of the shoe's sliding velocity ``s``: the shoe's
        friction power is ``mu N`` times it (:meth:`forces`' friction is
        ``-mu N s / max(|s|, v_reg)``; its power ``-f . s``), so one kinematics read gives the
        power under any step's ``mu`` and ``N``."""
        ax, _, az = self.arm
        wx, wy, wz = float(omega[0]), float(omega[1]), float(omega[2])
        sy = float(v[1]) + wz * ax - wx * az
        sz = float(v[2]) - wy * ax
        squared = sy * sy + sz * sz
        return squared / max(math.sqrt(squared), self.v_reg)

    def power_w(self, v, omega, friction) -> float:
        ax, _, az = self.arm
        wx, wy, wz = float(omega[0]), float(omega[1]), float(omega[2])
        sy = float(v[1]) + wz * ax - wx * az
        sz = float(v[2]) - wy * ax
        return -(friction[1] * sy + friction[2] * sz)


def add_brake_shoes(model: MbsModel, wheelset: WheelsetHandle, *,
                    side_frames: tuple[BodyHandle, BodyHandle], inward_sign: float,
                    brake: ShoeBrake, data: BrakeShoeData, signal: BrakeSignal
                    ) -> BrakeShoeHandle:
    """Add the two shoes of *wheelset* (``side_frames`` = (left, right); ``inward_sign`` -1
    for a bogie's front wheelset, +1 for its rear one), driven by *signal*.

    One block per wheel: ``brake.blocks`` must be twice the number of wheelsets the caller
    brakes (checked by :func:`add_wagon_brake_shoes`).
    """
    if inward_sign not in (-1.0, 1.0):
        raise InputError(f"brake shoes of {wheelset.body.name}: inward_sign {inward_sign!r}; "
                         "expected -1 (front wheelset of a bogie) or +1 (rear)")
    state = _ShoeState()
    # compiled elements (SolverSettings.compiled_laws) read the step's values from symbolic
    # leaves, set from the state each step
    compiled = (_SymbolicShoeState(wheelset.body.name) if model.settings.compiled_laws
                else None)
    rot = model.rotation(wheelset.body)
    # the wheelset's track frame as built: its body axes before any spin
    frame = axle_frame(rot)
    centre = model.position(wheelset.body)
    elements, laws = [], []
    for (side, sign), frame_body in zip(SIDES, side_frames):
        law = _ShoeLaw(state, side_sign=sign, inward_sign=inward_sign,
                       radius_m=wheelset.radius_m,
                       half_spacing_m=wheelset.contact_half_spacing_m, data=data)
        f_rot = model.rotation(frame_body)
        m0 = model.body_marker(frame_body, f_rot.T @ (centre - model.position(frame_body)),
                               f_rot.T @ frame)
        m1 = model.body_marker(wheelset.body, (0.0, 0.0, 0.0), rot.T @ frame)

        if compiled is not None:
            user_function = compiled_user_function(
                model, lambda d, phi, v, w, ops, law=law: law.element_law(d, phi, v, w, ops,
                                                                          compiled))
        else:
            def user_function(mbs, t, item, displacement, rotation, velocity, angular_velocity,
                              stiffness, damping, rot_j0, rot_j1, offset, law=law):
                return [float(x) for x in law.element_law(displacement, rotation, velocity,
                                                           angular_velocity)]

        zero = np.zeros((6, 6)).tolist()
        elements.append(int(model.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            name=f"{wheelset.body.name}_{side}_shoe", markerNumbers=[m0, m1], stiffness=zero,
            damping=zero, springForceTorqueUserFunction=user_function,
            visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))))
        laws.append(law)
    law_code = BLOCK_FRICTION_LAWS[brake.friction_law]
    step = model.settings.step_s

    def power(factors) -> float:
        # mu N_side |s|^2 / max(|s|, v_reg) per shoe, with the step's N0, share and mu (the
        # friction power of law.forces, law.power_w without building the force vectors)
        return sum(state.mu * (state.normal_n + law.side_sign * state.share_n) * g
                   for law, g in zip(laws, factors))

    def update(t_s: float) -> None:
        kinematics = [_kinematics(model, obj) for obj in elements]
        factors = [law.slip_factor(k[2], k[3]) for law, k in zip(laws, kinematics)]
        # work of the step just finished: trapezoid of the power at its two ends (the power
        # at its end with its forces, before they change)
        if t_s > 0.0:
            state.work_j += 0.5 * (state.power_w + power(factors)) * step
        fraction = signal.step(t_s, step)
        state.normal_n = fraction * signal.level * brake.block_force_max_n
        # the beam floats along the track: only the difference of the two approaches loads
        # one shoe more than the other, N_l,r = N0 +- k_c (a_l - a_r) / 2, within [0, 2 N0]
        left, right = (law.approach_m(k[0], k[1]) for law, k in zip(laws, kinematics))
        share = 0.5 * data.beam_contact_stiffness_n_per_m * (left - right)
        state.share_n = min(max(share, -state.normal_n), state.normal_n)
        sliding_kmh = 3.6 * abs(float(kinematics[0][3][2])) * wheelset.radius_m
        state.mu = float(block_friction(law_code, state.normal_n / 1000.0, sliding_kmh,
                                        brake.friction_constant))
        if compiled is not None:
            compiled.copy_from(state)
        state.power_w = power(factors)  # the start of the new step, with its forces

    model.add_pre_step(update)
    return BrakeShoeHandle(wheelset=wheelset, side_frames=tuple(side_frames),
                           inward_sign=float(inward_sign), _elements=tuple(elements),
                           _laws=tuple(laws), _state=state)


def add_wagon_brake_shoes(model: MbsModel, wagon, *, brake: ShoeBrake, signal: BrakeSignal
                          ) -> tuple[BrakeShoeHandle, ...]:
    """Brake shoes on every wheelset of a :class:`~trainsim3d.mbs.wagon.WagonHandle` (one
    block per wheel, beams between the wheelsets of each bogie), from its ``[mbs.brake_shoe]``
    data and the vehicle's ``[brake]`` data (*brake*)."""
    return _shoes_on_bogies(model, wagon, "wagon", brake=brake, signal=signal,
                            guides=lambda bogie: bogie.side_frames)


def add_locomotive_brake_shoes(model: MbsModel, locomotive, *, brake: ShoeBrake,
                               signal: BrakeSignal) -> tuple[BrakeShoeHandle, ...]:
    """Brake shoes on every wheelset of a :class:`~trainsim3d.mbs.locomotive.LocomotiveHandle`
    (one block per wheel, as on a wagon), reacting into the bogie frame, which guides the
    beam at both ends (``side_frames`` = (frame, frame)); from the locomotive's
    ``[mbs.brake_shoe]`` data and its ``[brake]`` data (*brake*, the 1-D engine's block force
    and friction law)."""
    return _shoes_on_bogies(model, locomotive, "locomotive", brake=brake, signal=signal,
                            guides=lambda bogie: (bogie.frame, bogie.frame))


def _shoes_on_bogies(model: MbsModel, vehicle, kind: str, *, brake: ShoeBrake,
                     signal: BrakeSignal, guides) -> tuple[BrakeShoeHandle, ...]:
    """One block per wheel on every wheelset of *vehicle*'s bogies, each beam guided at both
    ends by ``guides(bogie)`` (a wagon's two side frames, a locomotive's bogie frame twice);
    ``[mbs.brake_shoe]`` and ``[brake]`` are checked first."""
    data = vehicle.data.brake_shoe
    if data is None:
        raise InputError(f"{kind} v{vehicle.vehicle} ({vehicle.name}): no [mbs.brake_shoe] "
                         "table in its vehicle file; 3-D brake shoes need it")
    n_wheels = 2 * len(vehicle.wheelsets)
    if brake.blocks != n_wheels:
        raise InputError(f"{kind} v{vehicle.vehicle} ({vehicle.name}): [brake] blocks = "
                         f"{brake.blocks}; the 3-D shoes put one block on each of its "
                         f"{n_wheels} wheels")
    out = []
    for bogie in vehicle.bogies:
        for ws, inward in zip(bogie.wheelsets, (-1.0, 1.0)):
            out.append(add_brake_shoes(model, ws, side_frames=guides(bogie),
                                       inward_sign=inward, brake=brake, data=data,
                                       signal=signal))
    return tuple(out)
