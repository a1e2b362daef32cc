"""A double-unit Bo-Bo electric locomotive on Exudyn: bodies, suspension, traction rods, drives.

:func:`add_locomotive` builds, from a locomotive file's ``[mbs]`` data
(:mod:`trainsim3d.params.mbs_locomotive`), one vehicle entry of the consist: the whole
locomotive as the 1-D file weighs it (HXD1, HXD2: 200 t on 8 axles). Decision: the entry holds
*both* units coupled (``units.count``, two for these locomotives), not one unit per entry, so
that the 1-D engine's vehicle (its mass, length, traction envelope and coupler numbering) and
the 3-D vehicle are the same thing. Per unit ``u`` (front to rear):

* car body ``v{V}_u{U}_body`` (chord between its bogie centres, as the wagons' body);
* two bogie frames ``v{V}_b{B}_frame`` at the unit centre ``+- d/2`` (traction motors and
  gears lumped into the frame), each with two wheelsets ``v{V}_ws{W}`` (with spin) at
  ``+- a/2`` (:func:`~trainsim3d.mbs.wheelset.add_wheelset`);
* primary suspension ``v{V}_ws{W}_{side}_primary``: per axle box a linear six-axis element
  between frame and wheelset at ``+- b_1`` laterally, stiffness and damping along track
  axes, wheel spin free (element z along the axle), no rotational stiffness of its own (the two
  boxes' spread gives the roll and yaw stiffness);
* secondary suspension ``v{V}_b{B}_{side}_secondary``: per side of a bogie one linear element
  for the flexicoil group between frame and body at ``+- b_2``, height ``h_2``;
* a traction rod ``v{V}_b{B}_traction_rod`` per bogie: a pin-pin spring-damper from the frame
  at the bogie centre to a body bracket ``l_r`` towards the unit centre, at height ``h_r``
  (the tractive effort reaches the body through it, with the pitch moment of its height);
* units joined by a linear drawbar ``v{V}_inner{K}`` between the inner draft keys.

Built in its static pose: the heights of the data are the loaded ones, and the primary and
secondary springs carry their static loads as built (an Exudyn element ``offset``: the force is
``K (d - d_0)``), by the statics of the locomotive at rest on level track,

    F_2 = m_body g / 4   per secondary group,    F_1 = (m_body / 2 + m_frame) g / 4   per box,

``d_0 = F / k_z``. Unstrained as built (as the wagons are) the units would drop about 150 mm
onto their springs (measured: 101 mm secondary, 46 mm primary for HXD1), bouncing through the
settle, and the traction rods, horizontal as built, would end up inclined and loaded by the
drop (1.4 kN measured, held by the wheelsets' creep). On a curve with cant the settle finds
the rest. The deflection outputs are the springs' whole compressions ``d_0 - d``.

Drives (:class:`TractionDrive`): each wheelset carries the motor torque

    T = F(v_m, n/N) / n_axles * r0,      v_m = (omega_ws - omega_frame) . a * r0,

about its axle ``a`` and the frame the reaction ``-T`` (the axle-hung motor's stator and
suspension rod sit on the frame). ``F`` is the vehicle's traction or dynamic-brake envelope
(:func:`trainsim3d.forces.traction.locomotive_effort_n`, the law the 1-D engine evaluates),
``n/N`` the notch fraction of the :class:`NotchSchedule`, and ``v_m`` the motor's speed as a
rim speed: while the wheel rolls it equals the forward speed times ``1 + xi`` (creepage ``xi``,
a few tenths of a percent), and when the wheel slips it is the wheel's, so the power-limited
envelope falls as the wheel spins up, as a motor's does. No adhesion cap is applied: the
tractive force the track receives is the contact's creep force, which saturates at ``mu Q``
per wheel (the creep law chosen in the contact settings). The torque of a step is computed from
the state at its start and held over it (explicit; ``F`` varies with speed on a scale of
seconds, a step is 0.5 ms).

Outputs (:meth:`LocomotiveHandle.sample`): per wheelset ``v{V}_ws{W}_traction_torque_kNm``
(traction positive, dynamic brake negative), ``v{V}_ws{W}_creep_fx_kN`` (the sum of both
wheels' longitudinal forces from the rail, forward positive) and ``v{V}_ws{W}_creep_x``
(the two wheels' mean longitudinal creepage), ``v{V}_ws{W}_{side}_primary_defl_mm``,
``v{V}_b{B}_{side}_secondary_defl_mm`` (compression positive), ``v{V}_b{B}_traction_rod_kN``
(tension positive), ``v{V}_inner{K}_force_kN``, ``v{V}_notch_fraction`` and
``v{V}_u{U}_body_{x|y|z}_acc_mps2``; the contact elements add the wheels' columns as for
wagons.

Not modelled (known): the motors as separate bodies (nose suspension, gear coupling torsion of
MA_BAOSHEN Table 1), the adhesion controller (its section 4.3), lateral bump stops of the
secondary, brake shoes on the locomotive, the inner coupler's slack and hysteresis.

References
----------
MA_BAOSHEN, Table 1 and section 4.2 (double-unit locomotive model and its parameters).
TRAIN_TRACK_2016, section 4 and eq. 3 (locomotive model; tractive effort from speed and the
    handle's percentage).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.forces.traction import locomotive_effort_n
from trainsim3d.mbs.bogie import SIDES, axle_frame
from trainsim3d.mbs.connectors import (ConnectorHandle, add_spring_damper, element_displacement)
from trainsim3d.mbs.joins import JoinHandle, add_longitudinal_join, join_force_n
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.speed_control import PointTorque, add_point_torque, set_point_torque
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.mbs.wagon import body_acceleration
from trainsim3d.mbs.wheelset import WheelsetHandle, add_wheelset
from trainsim3d.params.mbs_locomotive import MbsLocomotive
from trainsim3d.params.specs import TractionSpec
from trainsim3d.track import Alignment


class NotchSchedule:
    """The notch of one locomotive over time: ``events`` are ``(t_s, notch)`` (notch in
    ``[-N, N]``, negative for dynamic brake), each holding until the next, as the 1-D engine's
    driving commands hold (0 before the first). :meth:`fraction` gives ``n/N``."""

    def __init__(self, events: Sequence[tuple[float, float]], *, notches: int,
                 continuous: bool = True) -> None:
        if not (isinstance(notches, int) and notches >= 1):
            raise InputError(f"notch schedule: notches = {notches!r}; expected an integer >= 1")
        self.notches = notches
        self.continuous = bool(continuous)
        self.events = sorted((float(t), float(n)) for t, n in events)
        for t, n in self.events:
            if not (math.isfinite(t) and math.isfinite(n) and abs(n) <= notches):
                raise InputError(f"notch schedule: event ({t}, {n}); expected a finite time and "
                                 f"a notch in [-{notches}, {notches}]")
            if not self.continuous and n != round(n):
                raise InputError(f"notch schedule: notch {n} is not a whole notch (the "
                                 "locomotive's notches are not continuous)")

    def fraction(self, t_s: float) -> float:
        """``n/N`` of the latest event at or before *t_s*."""
        value = 0.0
        for t, n in self.events:
            if t <= t_s + 1e-12:
                value = n
            else:
                break
        return value / self.notches

    def delayed(self, extra_s: float) -> "NotchSchedule":
        """The same schedule with every event *extra_s* later (run time after a settle)."""
        return NotchSchedule([(t + extra_s, n) for t, n in self.events], notches=self.notches,
                             continuous=self.continuous)


@dataclass(frozen=True)
class LocoBogieHandle:
    """One bogie of a locomotive: its frame, wheelsets and elements (``index`` from the
    locomotive's front, 1-based)."""

    vehicle: int
    index: int
    centre_s_m: float
    frame: BodyHandle
    wheelsets: tuple[WheelsetHandle, WheelsetHandle]
    primary: tuple[ConnectorHandle, ...]
    secondary: tuple[ConnectorHandle, ConnectorHandle]
    traction_rod: JoinHandle
    primary_preload_m: float
    secondary_preload_m: float

    @property
    def prefix(self) -> str:
        return f"v{self.vehicle}_b{self.index}"


@dataclass(frozen=True)
class LocoUnitHandle:
    """One Bo-Bo unit: its car body and two bogies."""

    index: int
    body: BodyHandle
    bogies: tuple[LocoBogieHandle, LocoBogieHandle]


@dataclass(frozen=True)
class LocoEnd:
    """One outer end of a locomotive as a coupler sees a vehicle (the coupler's
    ``CoupledVehicle``): the unit body at that end and its draft key."""

    vehicle: int
    body: BodyHandle
    end: str
    key_m: tuple[float, float, float]

    def draft_key_point_m(self, end: str) -> np.ndarray:
        if end != self.end:
            raise InputError(f"locomotive v{self.vehicle}: this handle is its {self.end} end; "
                             f"the {end} draft key is on another unit")
        return np.asarray(self.key_m, dtype=float)


class _Drive:
    """The motor torques of one locomotive, set once per step (see the module docstring)."""

    def __init__(self, model: MbsModel, loco: "LocomotiveHandle", traction: TractionSpec,
                 schedule: NotchSchedule) -> None:
        self.model = model
        self.traction = traction
        self.schedule = schedule
        self.pairs = [(ws, bogie.frame) for bogie in loco.bogies for ws in bogie.wheelsets]
        self.n_axles = len(self.pairs)
        self._ws_torque = [add_point_torque(model, ws.body) for ws, _ in self.pairs]
        self._frame_torque: dict[str, PointTorque] = {
            b.frame.name: add_point_torque(model, b.frame) for b in loco.bogies}
        self.torque_nm = np.zeros(self.n_axles)
        self.notch_fraction = 0.0
        model.add_pre_step(self.update)

    def motor_speed_mps(self, k: int) -> float:
        """Rim speed of axle *k*'s motor: spin relative to its frame times the radius."""
        ws, frame = self.pairs[k]
        model = self.model
        axle = model.rotation(ws.body)[:, 1]
        spin = float(np.dot(model.angular_velocity(ws.body) - model.angular_velocity(frame),
                            axle))
        return spin * ws.radius_m

    def update(self, t_s: float) -> None:
        model = self.model
        nf = self.schedule.fraction(t_s)
        self.notch_fraction = nf
        frame_totals: dict[str, np.ndarray] = {name: np.zeros(3) for name in self._frame_torque}
        for k, (ws, frame) in enumerate(self.pairs):
            if nf == 0.0:
                torque = 0.0
            else:
                force = locomotive_effort_n(self.traction, speed_mps=self.motor_speed_mps(k),
                                            notch_fraction=nf)
                torque = force / self.n_axles * ws.radius_m
            self.torque_nm[k] = torque
            vector = torque * model.rotation(ws.body)[:, 1]
            set_point_torque(model, self._ws_torque[k], vector)
            frame_totals[frame.name] -= vector
        for name, total in frame_totals.items():
            set_point_torque(model, self._frame_torque[name], total)


@dataclass(frozen=True)
class LocomotiveHandle:
    """A locomotive in a model. ``vehicle`` is its 1-based place in the consist."""

    vehicle: int
    name: str
    data: MbsLocomotive
    units: tuple[LocoUnitHandle, ...]
    inner: tuple[JoinHandle, ...]
    _drive: list = field(default_factory=lambda: [None], repr=False, compare=False)

    @property
    def body(self) -> BodyHandle:
        """The leading unit's car body (speed and position readings of the vehicle)."""
        return self.units[0].body

    @property
    def bogies(self) -> tuple[LocoBogieHandle, ...]:
        return tuple(b for u in self.units for b in u.bogies)

    @property
    def wheelsets(self) -> tuple[WheelsetHandle, ...]:
        """All wheelsets in order from the front (``v{V}_ws1`` .. ``v{V}_ws{4 units}``)."""
        return tuple(ws for b in self.bogies for ws in b.wheelsets)

    def end(self, end: str) -> LocoEnd:
        """The ``"front"`` (leading unit) or ``"rear"`` (trailing unit) end for a coupler."""
        if end not in ("front", "rear"):
            raise InputError(f"draft key end '{end}' is not valid; valid: front, rear")
        unit = self.units[0] if end == "front" else self.units[-1]
        return LocoEnd(vehicle=self.vehicle, body=unit.body, end=end,
                       key_m=tuple(float(v) for v in _key_point(self.data, end)))

    def sprung_bodies(self) -> list[BodyHandle]:
        """Car bodies and bogie frames (the bodies the consist's settle dampers act on)."""
        return [u.body for u in self.units] + [b.frame for b in self.bogies]

    def attach_drive(self, model: MbsModel, traction: TractionSpec,
                     schedule: NotchSchedule) -> None:
        """Put the motors on (once): torques from *traction*'s envelope at the notch of
        *schedule* (times in model time)."""
        if self._drive[0] is not None:
            raise InputError(f"locomotive v{self.vehicle}: its drive is attached already")
        self._drive[0] = _Drive(model, self, traction, schedule)

    @property
    def drive(self):
        return self._drive[0]

    def traction_torques_nm(self) -> np.ndarray:
        """Motor torque per wheelset from the front (N m; zeros without a drive)."""
        drive = self._drive[0]
        return np.zeros(len(self.wheelsets)) if drive is None else drive.torque_nm.copy()

    def add_wheelset_columns(self, row: dict[str, float]) -> None:
        """Add ``v{V}_ws{W}_creep_fx_kN`` (both wheels' ``_Fx_kN``: the longitudinal force of
        the rail on the wheelset) and ``v{V}_ws{W}_creep_x`` (their mean ``_creep_x``) to a
        sample *row* that holds the contact elements' columns (in place)."""
        for ws in self.wheelsets:
            p = f"v{self.vehicle}_ws{ws.index}"
            row[f"{p}_creep_fx_kN"] = row[f"{p}_left_Fx_kN"] + row[f"{p}_right_Fx_kN"]
            row[f"{p}_creep_x"] = 0.5 * (row[f"{p}_left_creep_x"] + row[f"{p}_right_creep_x"])

    def sample(self, model: MbsModel) -> dict[str, float]:
        """Output values by name (module docstring); the wheels' contact columns come from the
        contact elements."""
        out: dict[str, float] = {}
        torques = self.traction_torques_nm()
        v = self.vehicle
        for bogie in self.bogies:
            for element in bogie.primary:
                # axle axes (x forward, y down, z axle): the wheelset rises against the frame
                out[f"{element.name}_defl_mm"] = 1e3 * (bogie.primary_preload_m - float(
                    element_displacement(model, element)[1]))
            for element, (side, _) in zip(bogie.secondary, SIDES):
                out[f"{bogie.prefix}_{side}_secondary_defl_mm"] = 1e3 * (
                    bogie.secondary_preload_m
                    - float(element_displacement(model, element)[2]))
            out[f"{bogie.prefix}_traction_rod_kN"] = 1e-3 * join_force_n(model,
                                                                         bogie.traction_rod)
        for k, join in enumerate(self.inner, start=1):
            out[f"v{v}_inner{k}_force_kN"] = 1e-3 * join_force_n(model, join)
        for ws, torque in zip(self.wheelsets, torques):
            out[f"v{v}_ws{ws.index}_traction_torque_kNm"] = 1e-3 * float(torque)
        drive = self._drive[0]
        out[f"v{v}_notch_fraction"] = 0.0 if drive is None else float(drive.notch_fraction)
        for unit in self.units:
            acc = model.rotation(unit.body).T @ body_acceleration(model, unit.body)
            for axis, value in zip("xyz", acc):
                out[f"v{v}_u{unit.index}_body_{axis}_acc_mps2"] = float(value)
        return out


def _key_point(data: MbsLocomotive, end: str) -> np.ndarray:
    sign = 1.0 if end == "front" else -1.0
    b = data.body
    return np.array([sign * b.draft_key_x_m, 0.0, b.draft_key_height_m - b.cg_height_m])


def _local(model: MbsModel, body: BodyHandle, point_m: np.ndarray) -> np.ndarray:
    return model.rotation(body).T @ (point_m - model.position(body))


def static_spring_loads_n(data: MbsLocomotive, gravity_mps2: float) -> tuple[float, float]:
    """``(per primary axle box, per secondary group)`` static loads at rest on level track
    (module docstring): ``((m_body / 2 + m_frame) g / 4, m_body g / 4)`` (N)."""
    secondary = data.body.mass_kg * gravity_mps2 / 4.0
    primary = (0.5 * data.body.mass_kg + data.bogie_frame.mass_kg) * gravity_mps2 / 4.0
    return primary, secondary


def _preload(model: MbsModel, element: ConnectorHandle, axis: int, offset_m: float) -> None:
    offset = [0.0] * 6
    offset[axis] = float(offset_m)
    model.mbs.SetObjectParameter(element._object, "offset", offset)


def _add_bogie(model: MbsModel, alignment: Alignment, data: MbsLocomotive, *, vehicle: int,
               index: int, s_m: float, first_wheelset: int, body: BodyHandle, rod_sign: float,
               speed_mps: float, scene: Scene | None) -> LocoBogieHandle:
    """A bogie frame with two wheelsets, its primary and secondary elements and its rod.
    ``rod_sign`` is +1 when the unit centre lies ahead of this bogie (the rear bogie)."""
    prefix = f"v{vehicle}_b{index}"
    ws_data = data.wheelset
    half_base = 0.5 * data.bogie.wheelbase_m
    wheelsets = tuple(
        add_wheelset(model, alignment, vehicle=vehicle, index=first_wheelset + k,
                     s_m=s_m + sign * half_base, mass_kg=ws_data.mass_kg,
                     roll_yaw_inertia_kgm2=ws_data.roll_yaw_inertia_kgm2,
                     spin_inertia_kgm2=ws_data.spin_inertia_kgm2, radius_m=ws_data.radius_m,
                     contact_half_spacing_m=ws_data.contact_half_spacing_m,
                     speed_mps=speed_mps)
        for k, sign in enumerate((1.0, -1.0)))
    pos, rot = track_pose(alignment, s_m, height_m=data.bogie_frame.cg_height_m)
    kappa = float(alignment.curvature(float(s_m)))
    frame = model.add_rigid_body(f"{prefix}_frame", mass_kg=data.bogie_frame.mass_kg,
                                 inertia_kgm2=data.bogie_frame.inertia_kgm2, position_m=pos,
                                 rotation=rot, velocity_mps=speed_mps * rot[:, 0],
                                 angular_velocity_radps=speed_mps * kappa * rot[:, 2])
    load_1, load_2 = static_spring_loads_n(data, model.gravity_mps2)
    pre_1 = load_1 / data.primary.stiffness_z_n_per_m
    pre_2 = load_2 / data.secondary.stiffness_z_n_per_m
    p = data.primary
    primary = []
    for ws in wheelsets:
        wpos, wrot = track_pose(alignment, ws.start_s_m, height_m=ws_data.radius_m)
        for side, sign in SIDES:
            # axle axes: x forward, y down, z along the axle (spin free)
            primary.append(add_spring_damper(
                model, (frame, ws.body), name=f"v{vehicle}_ws{ws.index}_{side}_primary",
                point_m=wpos + sign * p.half_spacing_m * wrot[:, 1], frame=axle_frame(wrot),
                stiffness=(p.stiffness_x_n_per_m, p.stiffness_z_n_per_m, p.stiffness_y_n_per_m,
                           0.0, 0.0, 0.0),
                damping=(p.damping_x_ns_per_m, p.damping_z_ns_per_m, p.damping_y_ns_per_m,
                         0.0, 0.0, 0.0)))
            # f = K (d - d0) along the element's y (down) axis: -K d0 pushes the frame up
            _preload(model, primary[-1], 1, pre_1)
    sec = data.secondary
    secondary = []
    for side, sign in SIDES:
        spos, srot = track_pose(alignment, s_m, lateral_m=sign * sec.half_spacing_m,
                                height_m=sec.height_m)
        secondary.append(add_spring_damper(
            model, (frame, body), name=f"{prefix}_{side}_secondary", point_m=spos, frame=srot,
            stiffness=sec.stiffness + (0.0, 0.0, 0.0), damping=sec.damping + (0.0, 0.0, 0.0)))
        # along z (up): the body (marker 1) receives -K (d - d0) = +K d0 upward at d = 0
        _preload(model, secondary[-1], 2, pre_2)
    tr = data.traction_rod
    frame_end, _ = track_pose(alignment, s_m, height_m=tr.height_m)
    body_end, _ = track_pose(alignment, s_m + rod_sign * tr.length_m, height_m=tr.height_m)
    rod = add_longitudinal_join(model, f"{prefix}_traction_rod", front_body=frame,
                                front_point_m=_local(model, frame, frame_end), rear_body=body,
                                rear_point_m=_local(model, body, body_end),
                                stiffness_n_per_m=tr.stiffness_n_per_m,
                                damping_ns_per_m=tr.damping_ns_per_m)
    if scene is not None:
        scene.add_box(frame, (data.bogie.wheelbase_m + 0.8, 2.0 * p.half_spacing_m + 0.2, 0.4),
                      color=(60, 60, 70, 255))
        for ws in wheelsets:
            scene.add_wheelset_shape(ws.body, radius_m=ws_data.radius_m,
                                     half_spacing_m=ws_data.contact_half_spacing_m)
    return LocoBogieHandle(vehicle=vehicle, index=index, centre_s_m=float(s_m), frame=frame,
                           wheelsets=(wheelsets[0], wheelsets[1]), primary=tuple(primary),
                           secondary=(secondary[0], secondary[1]), traction_rod=rod,
                           primary_preload_m=pre_1, secondary_preload_m=pre_2)


def add_locomotive(model: MbsModel, alignment: Alignment, *, locomotive: MbsLocomotive,
                   vehicle: int, s_m: float, speed_mps: float = 0.0,
                   scene: Scene | None = None, name: str = "") -> LocomotiveHandle:
    """Add a locomotive whose centre (between its units) is at route position ``s_m``,
    facing +s, at ``speed_mps`` (module docstring). Its drive is attached separately
    (:meth:`LocomotiveHandle.attach_drive`).

    Raises
    ------
    InputError
        When the locomotive does not lie on the route.
    """
    data = locomotive
    n = data.units.count
    unit_len = data.unit_length_m
    half = 0.5 * data.bogie.centre_distance_m
    reach = 0.5 * (n - 1) * unit_len + half + 0.5 * data.bogie.wheelbase_m
    start, end = float(alignment.start_m), float(alignment.end_m)
    if not (start <= s_m - reach and s_m + reach <= end):
        raise InputError(f"locomotive v{vehicle} at s = {s_m} m does not fit on the route "
                         f"({start}..{end} m; its wheelsets reach +-{reach:.3f} m)")
    b = data.body
    units = []
    for u in range(n):
        centre = s_m + (0.5 * (n - 1) - u) * unit_len
        p_front, r_front = track_pose(alignment, centre + half, height_m=b.cg_height_m)
        p_rear, r_rear = track_pose(alignment, centre - half, height_m=b.cg_height_m)
        x_axis = (p_front - p_rear) / np.linalg.norm(p_front - p_rear)
        up = r_front[:, 2] + r_rear[:, 2]
        z_axis = up - (up @ x_axis) * x_axis
        z_axis /= np.linalg.norm(z_axis)
        rot = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
        body = model.add_rigid_body(
            f"v{vehicle}_u{u + 1}_body", mass_kg=b.mass_kg, inertia_kgm2=b.inertia_kgm2,
            position_m=0.5 * (p_front + p_rear), rotation=rot, velocity_mps=speed_mps * x_axis,
            angular_velocity_radps=speed_mps * float(alignment.curvature(float(centre)))
            * z_axis)
        if scene is not None:
            scene.add_box(body, (2.0 * b.draft_key_x_m, 3.1, 3.0), offset_m=(0.0, 0.0, 0.4),
                          color=(200, 160, 40, 255))
        bogies = tuple(
            _add_bogie(model, alignment, data, vehicle=vehicle, index=2 * u + k + 1,
                       s_m=centre + sign * half, first_wheelset=4 * u + 2 * k + 1, body=body,
                       rod_sign=-sign, speed_mps=speed_mps, scene=scene)
            for k, sign in enumerate((1.0, -1.0)))
        units.append(LocoUnitHandle(index=u + 1, body=body, bogies=(bogies[0], bogies[1])))
    inner = []
    for k, (front, rear) in enumerate(zip(units, units[1:]), start=1):
        inner.append(add_longitudinal_join(
            model, f"v{vehicle}_inner{k}", front_body=front.body,
            front_point_m=_key_point(data, "rear"), rear_body=rear.body,
            rear_point_m=_key_point(data, "front"),
            stiffness_n_per_m=data.units.inner_stiffness_n_per_m,
            damping_ns_per_m=data.units.inner_damping_ns_per_m))
    return LocomotiveHandle(vehicle=vehicle, name=name or data.name, data=data,
                            units=tuple(units), inner=tuple(inner))
