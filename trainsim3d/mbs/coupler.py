"""Couplers between 3-D vehicles: a bar between the draft keys, pinned at both keys.

The two coupled couplers are one rigid bar (no relative rotation of the heads, as in the
plan-view laws of :mod:`trainsim3d.forces.coupler_lateral`), a rigid body of the coupler's
mass between the front vehicle's rear draft key K1 and the rear vehicle's front key K2. It is
held at each key by a six-axis element whose markers coincide as built (the element measures
the bar end's displacement ``d`` and rotation ``phi`` relative to the car body, in car-body
axes):

* at K1 (front car): the connection's **longitudinal law** along the car's centre line, the
  same compiled draft-gear law and gear state as the 1-D engine
  (:func:`trainsim3d.forces.couplers.coupler_force_n` on the connection's parameter row):
  ``gap = -d_x`` (the bar end behind the key: stretched), force tension positive;
* at K2 (rear car): stiff longitudinally (the whole connection's slack and both gears act at
  K1; the bar's axial force is the same at both ends);
* at both keys: a stiff lateral and vertical pin (``pin_stiffness_n_per_m``), the yaw free
  within the swing angle, the **rotary stop** beyond theta_max (``k_b (alpha - sign(alpha)
  theta_max)``, curving-under-braking study eq. 3) and the **tail friction** of a compressed
  coupler (its eq. 4, stick-slip, acting at ``tail_radius_m`` from the key against the bar's
  yaw relative to the car), in the regularised form of
  :func:`~trainsim3d.forces.coupler_lateral.tail_friction_regularised_n`: eq. 4's branch is
  chosen once per step, and inside the step the force is the stick spring clamped at the
  branch's limit (eq. 4 itself, switching branch between Newton iterations, stopped the
  solve; measured);
* at K1 the **vertical friction** of the coupled heads (the 2016 VSD model's eqs. 10-12,
  :func:`~trainsim3d.forces.coupler_lateral.coupler_vertical_friction_n`) against their
  relative vertical speed ``Lc * (bar pitch rate relative to the front car)``, applied as a
  pitch moment ``Lc F_z`` at K1; the bar's roll is held at K1.

The swing angles are the elements' relative yaws (``phi_z`` at K1 and K2, counter-clockwise
seen from above positive, as :func:`~trainsim3d.forces.coupler_lateral.swing_angles_rad`
defines them), the lateral forces at the keys the elements' lateral forces: both come out of
the bar's equilibrium (the 2016 VSD model's eq. 9) instead of being imposed, which the tests
check against ``F sin(theta)`` and eq. 9.

State handling (as in the 1-D engine, where the law runs once per step): the gear state and
the tail-friction anchors are committed once per accepted step, at its start, from the
converged configuration. The law's rate argument is the *connection's* rate, the rate of the
key-to-key stretch ``-d_x(K1) + d_x(K2)`` (what the 1-D engine's gap rate is: vehicle against
vehicle), not the rate at K1 alone, which also holds the bar's own axial vibration on its K2
pin (800 kg on 1e8 N/m, about 56 Hz). Inside the step the longitudinal force is *linearly
implicit in the gap*: the law's force at the start of the step plus its tangent stiffness
(a one-sided difference on a scratch copy of the state) times the change of the gap at K1;
its rate terms are held over the step (explicit, as in the 1-D engine: ``d h / m`` of a
2e6 N s/m gear between 1e5 kg cars is 0.01). Measured: evaluating the law itself inside
Newton stopped the solver when the slack closed (the dead band's damping term makes the
force jump from 0 to ``d * rate``: no root); and the law's rate tangent applied to the rate at
K1 stopped the curving-under-braking run 0.84 s into its span: the MT-2 gear's low-speed
compensation (MA_BAOSHEN eq. 11) falls with the deflection rate, a tangent of about
-2e6 N s/m near a reversal, which on the bar's axial mode (pin damping 1e5 N s/m) is a
damping ratio of about -3. The
tail and vertical friction use the axial force committed at the start of the step as their
normal force (one step, 0.5 ms, of lag). Measured: a vertical-friction switching speed of
0.005 m/s stopped Newton when the slack closed under 1 MN; the wagon files use 0.05 m/s.

End couplers of a group (:func:`add_end_coupler`): the far end prescribed as a longitudinal
force ``force_n(t)`` (tension positive: pulling the vehicle outward) at the key, along the
car's centre line. A prescribed motion of the far end is not built yet.

References
----------
CURVING_BRAKING, eqs. 3-4 (rotary stop, tail friction).
TRAIN_TRACK_2016, eqs. 6-12.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii

from trainsim3d.errors import InputError
from trainsim3d.forces import couplers as cp
from trainsim3d.forces.coupler_lateral import (coupler_vertical_friction_n,
                                               rotary_stop_moment_nm,
                                               tail_friction_regularised_n,
                                               tail_friction_update)
from trainsim3d.mbs.speed_control import add_point_force, set_point_force
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.params.mbs import CouplerEnd

ROLL_STIFFNESS_NM_PER_RAD = 1.0e7
"""Roll of the bar held at K1 (the interlocked heads; roll is not a coupler degree of freedom
of interest, the value only has to keep it small)."""


GAP_STEP_M = 1e-6
"""Step of the one-sided difference that gives the draft-gear law's tangent stiffness once per
step (1 um: far below the slack, far above round-off of forces of order 1e6 N)."""


class CoupledVehicle(Protocol):
    """What a coupler needs of a vehicle handle (a wagon or a locomotive)."""

    vehicle: int
    body: BodyHandle

    def draft_key_point_m(self, end: str) -> np.ndarray: ...


@dataclass(frozen=True)
class CouplerSpec:
    """The data of one connection: the longitudinal law's parameter row (layout of
    :mod:`trainsim3d.forces.couplers`, the row the 1-D engine uses for this connection) and
    the two vehicles' coupler data (the front vehicle's acts at K1, the rear's at K2)."""

    draft_gear_row: np.ndarray
    front: CouplerEnd
    rear: CouplerEnd

    def __post_init__(self) -> None:
        row = np.asarray(self.draft_gear_row, dtype=float)
        if row.shape != (cp.N_PARAMS,) or not np.all(np.isfinite(row)):
            raise InputError(f"coupler spec: draft_gear_row must be {cp.N_PARAMS} finite numbers "
                             "(the connection row of trainsim3d.forces.couplers)")
        if int(row[cp.P_MODEL]) not in cp.DRAFT_GEAR_MODELS.values():
            raise InputError(f"coupler spec: draft-gear model code {row[cp.P_MODEL]!r}; valid: "
                             f"{sorted(cp.DRAFT_GEAR_MODELS.values())}")


class _TailFriction:
    """Tail friction of one key: the stick spring's anchor and the friction limit, both
    committed once per step (:func:`~trainsim3d.forces.coupler_lateral.tail_friction_update`);
    inside the step the continuous law of
    :func:`~trainsim3d.forces.coupler_lateral.tail_friction_regularised_n`."""

    def __init__(self, data: CouplerEnd) -> None:
        self.data = data
        self.anchor_rad: float | None = None
        self.mu_limit = data.tail_mu_stick

    def moment(self, compression_n: float, yaw_rad: float, yaw_rate_radps: float) -> float:
        """Friction moment on the bar about the key (N m, opposing its relative yaw)."""
        d = self.data
        anchor = yaw_rad if self.anchor_rad is None else self.anchor_rad
        force = tail_friction_regularised_n(
            compression_n, d.tail_radius_m * (yaw_rad - anchor), d.tail_radius_m * yaw_rate_radps,
            stick_stiffness_n_per_m=d.tail_stick_stiffness_n_per_m,
            stick_damping_ns_per_m=d.tail_stick_damping_ns_per_m, mu_limit=self.mu_limit)
        return d.tail_radius_m * force

    def commit(self, compression_n: float, yaw_rad: float, yaw_rate_radps: float) -> None:
        d = self.data
        anchor = yaw_rad if self.anchor_rad is None else self.anchor_rad
        elastic, self.mu_limit = tail_friction_update(
            compression_n, d.tail_radius_m * (yaw_rad - anchor), d.tail_radius_m * yaw_rate_radps,
            stick_stiffness_n_per_m=d.tail_stick_stiffness_n_per_m,
            stick_damping_ns_per_m=d.tail_stick_damping_ns_per_m,
            switch_speed_mps=d.tail_switch_speed_mps, mu_stick=d.tail_mu_stick,
            mu_slip=d.tail_mu_slip)
        self.anchor_rad = yaw_rad - elastic / d.tail_radius_m


@dataclass(frozen=True)
class CouplerHandle:
    """A coupler in a model. ``number`` as the 1-D engine numbers couplers (coupler N joins
    vehicles N and N+1); ``bar_length_m`` is the key-to-key length as built."""

    number: int
    front: CoupledVehicle
    rear: CoupledVehicle
    spec: CouplerSpec
    bar: BodyHandle
    bar_length_m: float
    _state: "_CouplerState" = field(repr=False)

    def axial_force_n(self, model: MbsModel) -> float:
        """Axial force of the connection (N, tension positive), current configuration."""
        return float(self._state.force_now(model))

    def swing_angles_rad(self, model: MbsModel) -> tuple[float, float]:
        """``(theta_front, theta_rear)``: the bar's yaw relative to each car body (rad)."""
        return (float(_rotation(model, self._state.k1)[2]),
                float(_rotation(model, self._state.k2)[2]))

    def key_forces_n(self, model: MbsModel) -> tuple[np.ndarray, np.ndarray]:
        """Force of the bar on the front car at K1 and on the rear car at K2, each in that
        car's body axes (x forward, y left, z up), N."""
        return _element_force(model, self._state.k1), _element_force(model, self._state.k2)

    def key_moments_nm(self, model: MbsModel) -> tuple[np.ndarray, np.ndarray]:
        """Moment of the bar on the front car and on the rear car at the keys (body axes)."""
        return _element_torque(model, self._state.k1), _element_torque(model, self._state.k2)

    def sample(self, model: MbsModel) -> dict[str, float]:
        """``c{N}_force_kN`` (tension positive), ``c{N}_swing_front_deg``,
        ``c{N}_swing_rear_deg``, ``c{N}_lateral_kN`` (bar on the front car at K1, along its
        left axis) and ``c{N}_lateral_rear_kN`` (bar on the rear car at K2)."""
        n = self.number
        front, rear = self.swing_angles_rad(model)
        f1, f2 = self.key_forces_n(model)
        return {f"c{n}_force_kN": 1e-3 * self.axial_force_n(model),
                f"c{n}_swing_front_deg": math.degrees(front),
                f"c{n}_swing_rear_deg": math.degrees(rear),
                f"c{n}_lateral_kN": 1e-3 * float(f1[1]),
                f"c{n}_lateral_rear_kN": 1e-3 * float(f2[1])}


def _output(model: MbsModel, obj: int, variable) -> np.ndarray:
    """An element output in its local frame (the car body is marker 0 and receives +force)."""
    model.assemble()
    return np.asarray(model.mbs.GetObjectOutput(obj, variable), dtype=float)


def _element_force(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.ForceLocal)


def _element_torque(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.TorqueLocal)


def _displacement(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.DisplacementLocal)


def _velocity(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.VelocityLocal)


def _rotation(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.Rotation)


def _angular_velocity(model: MbsModel, obj: int) -> np.ndarray:
    return _output(model, obj, exu.OutputVariableType.AngularVelocityLocal)


class _CouplerState:
    """Committed gear state, scratch copy for the Newton iterations, committed axial force."""

    def __init__(self, spec: CouplerSpec, bar_length_m: float) -> None:
        self.params = np.asarray(spec.draft_gear_row, dtype=float).reshape(1, cp.N_PARAMS).copy()
        self.state = cp.new_state_rows(1)
        self.scratch = self.state.copy()
        self.spec = spec
        self.bar_length_m = bar_length_m
        self.force_n = 0.0  # axial force committed at the start of the step
        self.gap_m = 0.0
        self.rate_mps = 0.0
        self.tangent_n_per_m = 0.0
        self.tail_front = _TailFriction(spec.front)
        self.tail_rear = _TailFriction(spec.rear)
        self.k1 = -1
        self.k2 = -1

    def gear_force(self, gap_m: float) -> float:
        """Force in the current Newton iteration: the law's force at the start of the step
        plus its tangent stiffness times the change of the gap at K1 since then (linearly
        implicit in the gap; the rate terms held: see the module docstring)."""
        return self.force_n + self.tangent_n_per_m * (gap_m - self.gap_m)

    def gear_engaged(self, gap_m: float) -> bool:
        return abs(gap_m) > 0.5 * self.params[0, cp.P_SLACK]

    def force_now(self, model: MbsModel) -> float:
        return self.gear_force(-float(_displacement(model, self.k1)[0]))

    def connection_rate_mps(self, model: MbsModel) -> float:
        """Rate of the key-to-key stretch ``-d_x(K1) + d_x(K2)`` (m/s, stretching positive),
        each element's axial rate in its own car's axes (the swing angles, a few degrees,
        change it by under 0.1 %)."""
        return -float(_velocity(model, self.k1)[0]) + float(_velocity(model, self.k2)[0])

    def _law(self, gap_m: float, rate_mps: float) -> float:
        self.scratch[:] = self.state
        return float(cp.coupler_force_n(self.params, self.scratch, 0, gap_m, rate_mps))

    def commit(self, model: MbsModel) -> None:
        gap = -float(_displacement(model, self.k1)[0])
        rate = self.connection_rate_mps(model)
        # tangent from the state before this step's update (one-sided difference)
        force = self._law(gap, rate)
        self.tangent_n_per_m = (self._law(gap + GAP_STEP_M, rate) - force) / GAP_STEP_M
        self.force_n = float(cp.coupler_force_n(self.params, self.state, 0, gap, rate))
        self.gap_m, self.rate_mps = gap, rate
        compression = max(-self.force_n, 0.0)
        for tail, obj in ((self.tail_front, self.k1), (self.tail_rear, self.k2)):
            tail.commit(compression, float(_rotation(model, obj)[2]),
                        float(_angular_velocity(model, obj)[2]))


def _pin_law(state: _CouplerState, data: CouplerEnd, *, front: bool):
    """The element law at K1 (``front``) or K2, spring convention (the bar, marker 1,
    receives minus the returned force and torque)."""
    k, c = data.pin_stiffness_n_per_m, data.pin_damping_ns_per_m
    tail = state.tail_front if front else state.tail_rear

    def law(d, phi, v, omega):
        compression = max(-state.force_n, 0.0)
        if front:
            fx = -state.gear_force(-d[0])  # bar receives +F along the car's x
        else:
            fx = k * d[0] + c * v[0]
        fy = k * d[1] + c * v[1]
        fz = k * d[2] + c * v[2]
        # rotary stop: moment on the bar -M_stop, so the spring torque is +M_stop
        mz = float(rotary_stop_moment_nm(float(phi[2]), free_angle_rad=data.free_angle_rad,
                                         stiffness_nm_per_rad=data.stop_stiffness_nm_per_rad))
        mz -= tail.moment(compression, phi[2], omega[2])
        mx = my = 0.0
        if front:
            mx = ROLL_STIFFNESS_NM_PER_RAD * phi[0]
            relative = state.bar_length_m * omega[1]
            fric = coupler_vertical_friction_n(
                state.force_n, relative, gear_engaged=state.gear_engaged(state.gap_m),
                mu_static=data.vertical_mu_static, mu_dynamic=data.vertical_mu_dynamic,
                switch_speed_mps=data.vertical_switch_speed_mps)
            my = -state.bar_length_m * fric
        return (fx, fy, fz, mx, my, mz)
    return law


def _add_key_element(model: MbsModel, car: BodyHandle, car_point_m, bar: BodyHandle,
                     bar_point_m, law, name: str) -> int:
    m0 = model.body_marker(car, car_point_m)
    m1 = model.body_marker(bar, bar_point_m)

    def user_function(mbs, t, item, displacement, rotation, velocity, angular_velocity,
                      stiffness, damping, rot_j0, rot_j1, offset):
        return [float(x) for x in law(displacement, rotation, velocity, angular_velocity)]

    zero = np.zeros((6, 6)).tolist()
    return int(model.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
        name=name, markerNumbers=[m0, m1], stiffness=zero, damping=zero,
        springForceTorqueUserFunction=user_function,
        visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False))))


def add_coupler(model: MbsModel, front: CoupledVehicle, rear: CoupledVehicle, *,
                spec: CouplerSpec, number: int) -> CouplerHandle:
    """Couple *front*'s rear draft key to *rear*'s front key (module docstring).

    The bar is built straight between the two keys in their current positions, its x axis
    from K2 to K1 (forward), its up axis the front body's up axis made normal to it; the
    connection is unstressed as built (gap 0, the middle of the slack).

    Raises
    ------
    InputError
        When the keys coincide or lie more than 5 m apart (not neighbours).
    """
    if number < 1:
        raise InputError(f"coupler number {number!r}; expected >= 1 (coupler N joins vehicles "
                         "N and N+1)")
    k1_local = np.asarray(front.draft_key_point_m("rear"), dtype=float)
    k2_local = np.asarray(rear.draft_key_point_m("front"), dtype=float)
    p1 = model.position(front.body, k1_local)
    p2 = model.position(rear.body, k2_local)
    length = float(np.linalg.norm(p1 - p2))
    if not (0.05 < length < 5.0):
        raise InputError(f"coupler c{number} between v{front.vehicle} and v{rear.vehicle}: "
                         f"draft keys {length:.3f} m apart; expected 0.05..5 m (neighbours "
                         "placed one coupler length apart)")
    x_axis = (p1 - p2) / length
    up = model.rotation(front.body)[:, 2]
    z_axis = up - (up @ x_axis) * x_axis
    z_axis /= np.linalg.norm(z_axis)
    rot = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    mass = spec.front.bar_mass_kg + spec.rear.bar_mass_kg
    # a slender bar: m L^2 / 12 about its transverse axes, a 0.1 m radius about its own
    inertia = (0.5 * mass * 0.01, mass * length ** 2 / 12.0, mass * length ** 2 / 12.0)
    centre = 0.5 * (p1 + p2)
    velocity = 0.5 * (model.velocity(front.body, k1_local) + model.velocity(rear.body, k2_local))
    omega = 0.5 * (model.angular_velocity(front.body) + model.angular_velocity(rear.body))
    bar = model.add_rigid_body(f"c{number}_bar", mass_kg=mass, inertia_kgm2=inertia,
                               position_m=centre, rotation=rot, velocity_mps=velocity,
                               angular_velocity_radps=omega)
    state = _CouplerState(spec, length)
    state.k1 = _add_key_element(model, front.body, k1_local, bar, (0.5 * length, 0.0, 0.0),
                                _pin_law(state, spec.front, front=True), f"c{number}_key_front")
    state.k2 = _add_key_element(model, rear.body, k2_local, bar, (-0.5 * length, 0.0, 0.0),
                                _pin_law(state, spec.rear, front=False), f"c{number}_key_rear")
    model.add_pre_step(lambda t_s: state.commit(model))
    return CouplerHandle(number=number, front=front, rear=rear, spec=spec, bar=bar,
                         bar_length_m=length, _state=state)


@dataclass(frozen=True)
class EndCouplerHandle:
    """A group's end coupler with a prescribed longitudinal force (``number`` as the 1-D
    engine numbers that coupler)."""

    number: int
    vehicle: CoupledVehicle
    end: str
    force_n: Callable[[float], float]
    _last: list = field(repr=False)

    def sample(self, model: MbsModel) -> dict[str, float]:
        """``c{N}_force_kN``: the prescribed force applied in the current step."""
        return {f"c{self.number}_force_kN": 1e-3 * float(self._last[0])}


def add_end_coupler(model: MbsModel, vehicle: CoupledVehicle, *, end: str, number: int,
                    force_n: Callable[[float], float]) -> EndCouplerHandle:
    """Apply the prescribed coupler force ``force_n(t_s)`` (N, tension positive: pulling the
    vehicle outward) at the ``"front"`` or ``"rear"`` draft key of *vehicle*, along its centre
    line; the direction follows the body, updated once per step."""
    if end not in ("front", "rear"):
        raise InputError(f"end coupler c{number}: end '{end}' is not valid; valid: front, rear")
    key = np.asarray(vehicle.draft_key_point_m(end), dtype=float)
    load = add_point_force(model, vehicle.body, key)
    outward = 1.0 if end == "front" else -1.0
    last = [0.0]

    def update(t_s: float) -> None:
        value = float(force_n(t_s))
        if not math.isfinite(value):
            raise InputError(f"end coupler c{number}: prescribed force at t = {t_s:.4f} s is "
                             f"{value!r}; expected a finite number of newtons")
        last[0] = value
        set_point_force(model, load, outward * value * model.rotation(vehicle.body)[:, 0])

    model.add_pre_step(update)
    return EndCouplerHandle(number=number, vehicle=vehicle, end=end, force_n=force_n,
                            _last=last)
