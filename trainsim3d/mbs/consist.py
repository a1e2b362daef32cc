"""A consist of 3-D vehicles on the track: build from vehicle data, settle, run, record histories.

:func:`build_consist` places the wagons and locomotives (:mod:`trainsim3d.mbs.locomotive`,
motors driven by ``traction=``; couplers, joins and end forces attach to a locomotive's
end unit) of a consist (front to rear, each facing +s) on the
route so that the lead car body's centre reaches ``start_s_m`` at ``t = 0`` after a settle of
``settle_s`` run at the start speed; it adds, per wheelset, the wheel-rail contact element
(:mod:`trainsim3d.mbs.wheel_rail`, one contact table per profile pair and wheel radius) on the
rails and track masses of :mod:`trainsim3d.mbs.rails`; couples neighbours with the 3-D
couplers of :mod:`trainsim3d.mbs.coupler` when the connections' draft-gear rows are given
(``couplers=``, the rows the 1-D engine uses), else with the plain longitudinal
spring-dampers of :mod:`trainsim3d.mbs.joins`; puts brake shoes
(:mod:`trainsim3d.mbs.brake_shoe`) on the wagons and locomotives given ``brakes=``; and
holds the start speed with the PI controller of :mod:`trainsim3d.mbs.speed_control` acting at
the end draft keys.

Equilibrium before the run: a dynamic settle. The model starts from the build pose (every spring
unstrained, wheels on the rails without load) at the start speed, every body already in steady
curving (:func:`set_curving_velocities`), and runs ``settle_s`` with the speed held. The drop
onto the springs (about 45 mm of load-spring travel for a loaded C80) is barely damped by the
wedges alone (measured: +-30 mm bounce left after 1 s), and a curved start leaves the bodies
swaying laterally and in roll (measured: sum of Y swinging between 75 % and 125 % of its steady
value 1.5 s into a run on R 400 m), so during the settle every vehicle body except the wheelsets
gets temporary dampers against its lateral, vertical and roll motion in the track frame
(:class:`SettleDampers`; the forward motion and yaw are not touched); they act fully for the
first half of the settle, fade to zero by 80 % of it and are then off, so the last fifth of the
settle and the whole run see the undisturbed model. Measured on a loaded C80 on tangent track at
60 km/h: wheel loads sum to 981.15 kN against its 981.0 kN weight after a 1 s settle.

Exudyn's static solver (Newton with the mass-proportional stabiliser, gravity in 10, 20 or 50
load steps, stabiliser 1-100) diverged in its first load step from the unloaded build pose on
the same wagon: the Hertz contact has no stiffness at zero penetration and the first Newton
step overshoots by orders of magnitude. So the static solver is not offered.

Histories (:meth:`Consist3d.run`) start at the end of the settle (``time_s = 0``): ``time_s``,
``distance_m`` (route position of the lead car body's centre), per wheel and wheelset the
contact element's outputs (``v{V}_ws{W}_{left|right}_{Q|Y}_kN``, creepages, creep forces,
contact positions, ``v{V}_ws{W}_y_mm``, ``v{V}_ws{W}_yaw_mrad``), per wagon its suspension
deflections and body accelerations, ``v{V}_speed_kmh``, ``join{J}_force_kN`` or the
couplers' ``c{N}_force_kN``, ``c{N}_swing_front_deg``, ``c{N}_swing_rear_deg``,
``c{N}_lateral_kN``, ``c{N}_lateral_rear_kN``, per braked wheelset
``v{V}_ws{W}_brake_moment_kNm`` and its shoe forces, and ``speed_control_force_kN``.

Exudyn indices stay in the handles' private fields; :meth:`Consist3d.meshes` gives the body
shapes at the current pose for the 3-D pictures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.errors import InputError, SolverError
from trainsim3d.mbs.brake_shoe import (BrakeShoeHandle, BrakeSignal, ShoeBrake,
                                       add_locomotive_brake_shoes, add_wagon_brake_shoes)
from trainsim3d.mbs.contact_table import WheelRailTable
from trainsim3d.mbs.table_cache import cached_wheel_rail_table
from trainsim3d.mbs.coupler import CouplerHandle, CouplerSpec, add_coupler
from trainsim3d.mbs.joins import JoinHandle, add_longitudinal_join, join_force_n
from trainsim3d.mbs.locomotive import LocomotiveHandle, NotchSchedule, add_locomotive
from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.speed_control import (SpeedController, add_point_force,
                                          attach_speed_controller, pi_gains)
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wagon import WagonHandle, add_wagon
from trainsim3d.mbs.wheel_rail import (RailFriction, WheelRailHandle, WheelRailSettings,
                                       add_wheel_rails, time_contact_elements)
from trainsim3d.params.mbs import MbsWagon
from trainsim3d.params.mbs_locomotive import MbsLocomotive
from trainsim3d.params.specs import TractionSpec
from trainsim3d.params.track3d import Track3dSettings
from trainsim3d.track import Alignment, TrackIrregularity, fra_irregularity
from trainsim3d.track import read_measured_irregularity

SETTLE_DAMPING_OMEGA_RADPS = 2.0 * math.pi * 1.0
"""Settle dampers: c = 2 omega m, critical damping of a 1 Hz mode (the car body's lower sway
is 0.89 Hz, its bounce about 2 Hz: damping ratio 0.5 there)."""
NEWTON_RELATIVE_TOLERANCE = 1e-4
"""Newton's relative tolerance for consists (MbsModel's default is 1e-6). Measured on one
loaded C80 on R 300 m at 60 km/h, 0.3 s from a curved start: 1e-6 took 6.1 Newton iterations
per step, 1e-4 3.3 (1e-3 1.8, 1e-2 1.2); the outer wheel's Q and Y moved by 0.005 % and 0.03 %
at 1e-4, 0.05 % and 0.3 % at 1e-3, 0.6 % and 4.5 % at 1e-2. Three C80 on zhai_ballasted track:
9.4 -> 6.5 CPU s per simulated second."""
NEWTON_CONTRACTIVITY = 0.2
"""Modified Newton's Jacobian-update threshold for consists (Exudyn's default 0.5: a new
Jacobian when an iteration reduces the residual by less than half). Measured on three loaded
C80, 0.3 s settle + 0.2 s on R 300 m at 60 km/h, one process: rigid track 3.76 -> 2.61 Newton
iterations per step for 22 -> 54 Jacobians in 1000 steps (CPU -8 to -18 % in two pairs);
zhai_ballasted 3.83 -> 3.07 for 87 -> 117 (-3 %); 0.1 took 2.57-2.83 iterations but more
Jacobians and was no faster; a Jacobian every step 1.61 iterations at twice the cost. The lead
wheel's Q and Y moved by 3e-6 and 5e-5 relative (both well inside the Newton tolerance)."""
SETTLE_FRAME_EVERY = 10
"""Steps between refreshes of the track frames at the settle dampers."""
SETTLE_DAMPING_HOLD = 0.5
SETTLE_DAMPING_OFF = 0.8
"""Settle dampers act fully up to this share of the settle, fade out linearly until OFF."""


@dataclass(frozen=True)
class ConsistVehicle:
    """One vehicle of a 3-D consist: its name, ``[mbs]`` data (a wagon's, or a locomotive's:
    :mod:`trainsim3d.mbs.locomotive`) and length over couplers."""

    name: str
    wagon: MbsWagon | MbsLocomotive
    length_m: float


_TABLES: dict[tuple, WheelRailTable] = {}


def wheel_rail_table(settings: Track3dSettings, *, radius_m: float) -> WheelRailTable:
    """The contact table of the run's profile pair for wheels of *radius_m* (cached in the
    process and on disk: :mod:`trainsim3d.mbs.table_cache`)."""
    key = (settings.wheel_profiles, settings.rail_profiles, round(radius_m, 6),
           settings.back_to_back_m, settings.rail_inclination_rad)
    if key not in _TABLES:
        setup = WheelsetTrack(nominal_radius_m=radius_m, back_to_back_m=settings.back_to_back_m,
                              rail_inclination_rad=settings.rail_inclination_rad)
        geometry = ContactGeometry(settings.wheel_profiles[1], settings.rail_profiles[1], setup,
                                   wheel_left=settings.wheel_profiles[0],
                                   rail_left=settings.rail_profiles[0],
                                   multi_point_gap_m=3e-3)
        _TABLES[key] = cached_wheel_rail_table(geometry)
    return _TABLES[key]


def track_irregularity(settings: Track3dSettings, *, start_m: float,
                       end_m: float) -> TrackIrregularity | None:
    """The run's irregularity from ``[track3d]``: none, an FRA realisation, or a file; faded
    in from *start_m* over ``settings.irregularity_fade_in_m`` (:func:`fade_in`)."""
    if settings.irregularity == "none":
        return None
    if settings.irregularity == "fra":
        irregularity = fra_irregularity(start_m, end_m, track_class=settings.fra_class,
                                        seed=settings.irregularity_seed)
    else:
        irregularity = read_measured_irregularity(settings.irregularity)
    return fade_in(irregularity, start_m=start_m, length_m=settings.irregularity_fade_in_m)


def fade_in(irregularity: TrackIrregularity, *, start_m: float,
            length_m: float) -> TrackIrregularity:
    """The sampled irregularity multiplied by a raised-cosine ramp from 0 at *start_m* to 1 at
    ``start_m + length_m`` (0 before), so a model built on the perfect centre line starts on
    rails that are where it is and runs into the irregularity (the consist builder starts the
    ramp just ahead of the lead vehicle). Without it an FRA class 5 realisation put a rail
    25 mm off the centre line under a C70's wheelset at the start (its wavelengths reach 305 m)
    and the wheelset left the contact table in the first steps; with the ramp starting behind
    the consist (wheels on the half-faded ramp) a wheelset still left it at once on
    zhai_ballasted track. Local defects are kept as given.

        w(s) = (1 - cos(pi (s - start) / length)) / 2   on the ramp
    """
    if length_m <= 0.0:
        return irregularity
    s = np.asarray(irregularity.s_m, dtype=float)
    x = np.clip((s - start_m) / length_m, 0.0, 1.0)
    w = 0.5 * (1.0 - np.cos(np.pi * x))
    return replace(irregularity, left_vertical_m=w * irregularity.left_vertical_m,
                   right_vertical_m=w * irregularity.right_vertical_m,
                   left_lateral_m=w * irregularity.left_lateral_m,
                   right_lateral_m=w * irregularity.right_lateral_m,
                   source=f"{irregularity.source} (faded in over {length_m:g} m from "
                          f"{start_m:g} m)")


class Consist3d:
    """A built 3-D consist; :meth:`run` it once."""

    def __init__(self, *, model: MbsModel, alignment: Alignment, wagons: Sequence[WagonHandle],
                 contacts: Sequence[WheelRailHandle], joins: Sequence[JoinHandle],
                 rails: Rails, controller: SpeedController | None, scene: Scene,
                 settle_s: float, start_s_m: float, speed_mps: float) -> None:
        self.model = model
        self.alignment = alignment
        self.wagons = tuple(wagons)
        self.contacts = tuple(contacts)
        self.joins = tuple(joins)
        self.couplers: tuple[CouplerHandle, ...] = ()
        self.brake_shoes: tuple[BrakeShoeHandle, ...] = ()
        self.rails = rails
        self.controller = controller
        self.scene = scene
        self.settle_s = float(settle_s)
        self.start_s_m = float(start_s_m)
        self.speed_mps = float(speed_mps)
        self._lead_s = float(start_s_m)
        self._ran = False
        self.wall_s: dict[str, float] = {}

    @property
    def n_bodies(self) -> int:
        return len(self.model.bodies)

    @property
    def n_contacts(self) -> int:
        return 2 * len(self.contacts)

    @property
    def mass_kg(self) -> float:
        """Mass of the vehicles (track masses excluded)."""
        return float(sum(w.data.total_mass_kg for w in self.wagons))

    def lead_route_position_m(self) -> float:
        """Current route position of the lead car body's centre (updated once per step)."""
        return self._lead_s

    def _track_lead(self, _t_s: float) -> None:
        """The lead body's route position: the mean of its first and last wheelsets' (the
        rails project those once per step; the wheelsets sit symmetrically about the body
        centre, so the mean differs from the body's own projection by the curve's sagitta
        effect on the lateral offsets, below a millimetre)."""
        first, last = self.wagons[0].wheelsets[0], self.wagons[0].wheelsets[-1]
        self._lead_s = 0.5 * (self.rails.route_position_m(first)
                              + self.rails.route_position_m(last))

    def lead_tangent(self) -> np.ndarray:
        """Unit track tangent at the lead body (mean of its end wheelsets' track frames)."""
        first, last = self.wagons[0].wheelsets[0], self.wagons[0].wheelsets[-1]
        t = self.rails.track_frame(first)[:, 0] + self.rails.track_frame(last)[:, 0]
        return t / np.linalg.norm(t)

    def _sample(self, t_s: float) -> dict[str, float]:
        model = self.model
        out = {"time_s": t_s - self.settle_s, "distance_m": self._lead_s}
        for contact in self.contacts:
            out.update(contact.sample(model))
        for wagon in self.wagons:
            out.update(wagon.sample(model))
            if isinstance(wagon, LocomotiveHandle):
                wagon.add_wheelset_columns(out)
            t = self.rails.track_frame(wagon.wheelsets[0])[:, 0]
            out[f"v{wagon.vehicle}_speed_kmh"] = 3.6 * float(np.dot(
                model.velocity(wagon.body), t))
        for k, join in enumerate(self.joins, start=1):
            out[f"join{k}_force_kN"] = 1e-3 * join_force_n(model, join)
        for coupler in self.couplers:
            out.update(coupler.sample(model))
        for shoes in self.brake_shoes:
            out.update(shoes.sample(model))
        if self.controller is not None:
            out["speed_control_force_kN"] = 1e-3 * self.controller.force_n
        return out

    def run(self, duration_s: float, *, output_interval_s: float,
            progress: bool = False) -> dict[str, np.ndarray]:
        """Settle, then run *duration_s*; return the histories ``{column: array}`` (t >= 0).

        Raises
        ------
        SolverError
            When the solve diverges (time, body and cause named).
        """
        if self._ran:
            raise InputError("a 3-D consist runs once; build a new one for another run")
        if not (duration_s > 0.0 and math.isfinite(duration_s)):
            raise InputError(f"3-D run duration {duration_s!r} s; expected > 0")
        self._ran = True
        model = self.model
        step = model.settings.step_s
        rows: list[dict[str, float]] = []
        t_first = self.settle_s - 0.5 * step

        def sampler(t_s: float) -> None:
            if t_s >= t_first:
                rows.append(self._sample(t_s))

        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=round(self.settle_s + duration_s, 3), unit="s sim",
                       desc="3-D run", leave=False)
            last = [0.0]

            def tick(t_s: float) -> None:
                if t_s - last[0] >= 0.1:
                    bar.update(round(t_s - last[0], 3))
                    last[0] = t_s

            model.add_pre_step(tick)
        # the settle's end must be a sample time: sample relative to t = 0 on a grid that
        # contains settle_s (settle_s is a whole number of output intervals, checked at build)
        model.add_sampler(output_interval_s, sampler)
        started = time.perf_counter()
        set_curving_velocities(model, self.alignment, speed_mps=self.speed_mps,
                               s_guess_m=self._lead_s)
        try:
            model.solve(self.settle_s + duration_s)
        except SolverError as exc:
            raise SolverError(f"{exc}; {self._state_at_failure()}") from None
        finally:
            if bar is not None:
                bar.close()
        self.wall_s["solve"] = time.perf_counter() - started
        if not rows:
            raise InputError("3-D run: no samples after the settle")
        return {key: np.array([r[key] for r in rows]) for key in rows[0]}

    def _state_at_failure(self) -> str:
        """Where the wheelsets stood when the solve stopped: the one farthest off the track
        centre (the element and body that moved in the failing step are named by the model's
        own message, :meth:`~trainsim3d.mbs.system.MbsModel.failure_report`)."""
        model = self.model
        try:
            shifts = [(abs(self.rails.wheelset_relative_pose(model, ws)[0]), ws.body.name)
                      for w in self.wagons for ws in w.wheelsets]
            shift, ws_name = max(shifts)
            if not math.isfinite(shift):
                return f"wheelset '{ws_name}' has a non-finite lateral position"
            return f"largest wheelset lateral shift: '{ws_name}' ({1e3 * shift:.1f} mm)"
        except Exception:  # the state itself may be unreadable after a failure
            return "the state at the failure could not be read"

    def time_contacts(self) -> Callable[[], tuple[int, float]]:
        """Wrap every contact element's user function with a timer (for benchmarks): a function
        giving ``(calls, seconds)`` spent inside them so far
        (:func:`trainsim3d.mbs.wheel_rail.time_contact_elements`)."""
        return time_contact_elements(self.model, self.contacts)

    def meshes(self):
        """Body shapes at the current pose (for :mod:`trainsim3d.report.scene3d`)."""
        return self.scene.meshes(self.model)


def project_on_route(alignment: Alignment, position_m: np.ndarray, *, s_guess_m: float,
                     iterations: int = 6) -> float:
    """Route position of the point of the centre line nearest to *position_m* (plan sense).

    Newton on the tangential distance, ``s <- s + (p - c(s)) . t(s)``: the error shrinks by
    about ``kappa d`` per iteration (d the distance from the guess), so six iterations reach
    1e-9 m for points within 30 m of the guess on a 300 m curve.
    """
    s = float(s_guess_m)
    for _ in range(iterations):
        c = np.asarray(alignment.position(s), dtype=float)
        t = np.asarray(alignment.frame(s)[0], dtype=float)
        s = float(np.clip(s + float(np.dot(position_m - c, t)), alignment.start_m,
                          alignment.end_m))
    return s


def set_curving_velocities(model: MbsModel, alignment: Alignment, *, speed_mps: float,
                           s_guess_m: float) -> None:
    """Start every body in steady curving: make the component of its angular velocity along
    the track's up axis ``u(s)`` at its route position equal to the yaw rate ``V kappa(s)``,
    keeping the rest of what the builders set (wheel spin about the axle; the wagon builder
    sets the yaw rate of car bodies, bolsters and side frames itself, the wheelset builder and
    the track masses do not). Without it the wheelsets start with no yaw rate and run into the
    outer flange within 0.3 s of a curved start (measured: 9 mm, the flange, at 39 and
    72 km/h on R 400 m).

    Rotation-vector nodes keep the angular velocity in body axes (measured: a body rotated
    by R with a global angular velocity w holds R^T w), so ``R^T V kappa u`` is added there.
    Bodies on tangent track are unchanged.
    """
    import exudyn as exu

    model.assemble()
    sd = model.mbs.systemData
    v = np.asarray(sd.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial),
                   dtype=float)
    for body in model.bodies.values():
        s = project_on_route(alignment, model.position(body), s_guess_m=s_guess_m)
        kappa = float(alignment.curvature(s))
        if kappa == 0.0:
            continue
        up = np.asarray(alignment.frame(s)[2], dtype=float)
        idx = model.mbs.GetNodeODE2Index(body._node)
        rot = model.rotation(body)
        missing = speed_mps * kappa - float(np.dot(rot @ v[idx + 3:idx + 6], up))
        v[idx + 3:idx + 6] += rot.T @ (missing * up)
    for config in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates_t(v.tolist(), configuration=config)


class SettleDampers:
    """Temporary dampers on the vehicle bodies during the settle (explicit pre-step loads).

    Per body, against its velocity along the track's lateral and up axes and its roll rate
    about the tangent (the motions the drop onto the springs and a curved start excite):

        F = -f(t) c (v.l l + v.u u),    M = -f(t) c_r (w.t) t,
        c = 2 omega_s m,   c_r = 2 omega_s m (1 m)^2,   omega_s = 2 pi 1 Hz,

    (critical damping of a 1 Hz mode; the roll term for a radius of gyration of 1 m; measured
    on a C80 started on R 400 m at 39 km/h: with omega_s = 2 pi 2 Hz the overdamped lower
    sway (0.89 Hz) had not reached its lean when released, leaving sum(Y) swinging +-14 %;
    with 2 pi 1 Hz +-4 % at the end of a 1.5 s settle, +-1 % 0.3 s later). The
    forward motion and the yaw are not touched. ``f`` is 1 for the first half of the settle,
    falls linearly to 0 at 80 % of it and stays 0. Applied from the state at the start of each
    step (one step late): the explicit update is stable while ``c dt / m = 2 omega_s dt`` is
    far below 2 (0.013 at 5e-4 s). The track frame at each body is refreshed every
    :data:`SETTLE_FRAME_EVERY` steps from the lead's route position and the body's offset
    along the route (the frame turns by kappa V dt per step, 3e-5 rad on a 300 m curve).
    """

    def __init__(self, model: MbsModel, alignment: Alignment, bodies, *, offsets_m,
                 lead_s, settle_s: float) -> None:
        self.model = model
        self.alignment = alignment
        self.bodies = list(bodies)
        self.offsets_m = np.asarray(offsets_m, dtype=float)
        self.lead_s = lead_s
        self.settle_s = float(settle_s)
        self._loads = model.add_body_loads(self.bodies)
        self._c = np.array([2.0 * SETTLE_DAMPING_OMEGA_RADPS * b.mass_kg for b in self.bodies])
        self._steps = 0
        self._frames = None
        self._off = False
        model.add_pre_step(self._update)

    def factor(self, t_s: float) -> float:
        """Share of the full damping at time *t_s* (1, then a linear fade, then 0)."""
        hold, off = SETTLE_DAMPING_HOLD * self.settle_s, SETTLE_DAMPING_OFF * self.settle_s
        if t_s <= hold:
            return 1.0
        if t_s >= off:
            return 0.0
        return (off - t_s) / (off - hold)

    def _update(self, t_s: float) -> None:
        if self._off:
            return
        f = self.factor(t_s)
        model = self.model
        if f == 0.0:
            zero = np.zeros((len(self.bodies), 3))
            model.set_body_loads(self._loads, np.tile(np.eye(3), (len(self.bodies), 1, 1)),
                                 zero, zero)
            self._off = True
            return
        if self._steps % SETTLE_FRAME_EVERY == 0:
            s = np.clip(self.lead_s() + self.offsets_m, self.alignment.start_m,
                        self.alignment.end_m)
            self._frames = [np.atleast_2d(v) for v in self.alignment.frame(s)]
        self._steps += 1
        t, l, u = self._frames
        _, rot, v, w = model.body_kinematics(self.bodies)
        c = f * self._c[:, None]
        forces = -c * (np.einsum("ki,ki->k", v, l)[:, None] * l
                       + np.einsum("ki,ki->k", v, u)[:, None] * u)
        torques = -c * np.einsum("ki,ki->k", w, t)[:, None] * t
        model.set_body_loads(self._loads, rot, forces, torques)


def vehicle_end(vehicle, end: str):
    """What a coupler, join or end force at the *end* of a vehicle attaches to: the wagon's
    handle, or the locomotive's unit at that end (:meth:`LocomotiveHandle.end`)."""
    return vehicle.end(end) if isinstance(vehicle, LocomotiveHandle) else vehicle


def _add_vehicle(model: MbsModel, alignment: Alignment, vehicle: ConsistVehicle, *, place: int,
                 s_m: float, speed_mps: float, scene: Scene):
    if isinstance(vehicle.wagon, MbsLocomotive):
        return add_locomotive(model, alignment, locomotive=vehicle.wagon, vehicle=place,
                              s_m=s_m, speed_mps=speed_mps, scene=scene, name=vehicle.name)
    return add_wagon(model, alignment, wagon=vehicle.wagon, vehicle=place, s_m=s_m,
                     speed_mps=speed_mps, scene=scene)


def _vehicle_bodies(wagon: WagonHandle):
    """Car body, bolsters and side frames (the sprung and semi-sprung bodies); a
    locomotive's car bodies and bogie frames."""
    if isinstance(wagon, LocomotiveHandle):
        return wagon.sprung_bodies()
    out = [wagon.body]
    for bogie in wagon.bogies:
        out.append(bogie.bolster)
        out.extend(bogie.side_frames)
    return out


def _add_couplers(model: MbsModel, wagons, rows, first: int) -> list[CouplerHandle]:
    rows = [np.asarray(r, dtype=float) for r in rows]
    if len(rows) != len(wagons) - 1:
        raise InputError(f"3-D consist: {len(wagons)} vehicles need {len(wagons) - 1} coupler "
                         f"rows, got {len(rows)}")
    out = []
    for k, (front, rear, row) in enumerate(zip(wagons, wagons[1:], rows)):
        for w in (front, rear):
            if w.data.coupler is None:
                raise InputError(f"3-D consist: wagon v{w.vehicle} ({w.name}) has no "
                                 "[mbs.coupler] table; 3-D couplers need it")
        spec = CouplerSpec(draft_gear_row=row, front=front.data.coupler,
                           rear=rear.data.coupler)
        out.append(add_coupler(model, vehicle_end(front, "rear"), vehicle_end(rear, "front"),
                               spec=spec, number=first + k))
    return out


def _add_brakes(model: MbsModel, wagons, brakes, settle_s: float) -> tuple:
    if len(brakes) != len(wagons):
        raise InputError(f"3-D consist: {len(wagons)} vehicles need {len(wagons)} brake "
                         f"entries (or None), got {len(brakes)}")
    out = []
    for wagon, entry in zip(wagons, brakes):
        if entry is None:
            continue
        brake, signal = entry
        add = (add_locomotive_brake_shoes if isinstance(wagon, LocomotiveHandle)
               else add_wagon_brake_shoes)
        out.extend(add(model, wagon, brake=brake, signal=signal.delayed(settle_s)))
    return tuple(out)


def _add_drives(model: MbsModel, wagons, traction, settle_s: float) -> None:
    if len(traction) != len(wagons):
        raise InputError(f"3-D consist: {len(wagons)} vehicles need {len(wagons)} traction "
                         f"entries (or None), got {len(traction)}")
    for wagon, entry in zip(wagons, traction):
        if entry is None:
            continue
        if not isinstance(wagon, LocomotiveHandle):
            raise InputError(f"3-D consist: vehicle v{wagon.vehicle} ({wagon.name}) is not a "
                             "locomotive; only locomotives take a traction entry")
        spec, schedule = entry
        wagon.attach_drive(model, spec, schedule.delayed(settle_s))


def build_consist(vehicles: Sequence[ConsistVehicle], alignment: Alignment, *,
                  settings: Track3dSettings, start_s_m: float,
                  speed_mps: float, couplers: Sequence[np.ndarray] | None = None,
                  first_coupler: int = 1,
                  brakes: Sequence[tuple[ShoeBrake, BrakeSignal] | None] | None = None,
                  traction: Sequence[tuple[TractionSpec, NotchSchedule] | None] | None = None,
                  contact_element: str = "generic") -> Consist3d:
    """Build a 3-D consist: wagons, contact, rails, joins and speed holding (module docstring).

    Parameters
    ----------
    vehicles
        Front to rear; each wagon faces +s (the direction of travel).
    alignment
        The route.
    settings
        The run's ``[track3d]`` settings (profiles, creep law, friction per rail, support
        model, irregularity, step, settle, joins, speed control).
    start_s_m
        Route position of the lead car body's centre at ``t = 0`` (after the settle).
    speed_mps
        Start speed, held by the controller when ``settings.speed_control``.
    couplers
        The connections' draft-gear rows front to rear (``len(vehicles) - 1`` rows of
        :mod:`trainsim3d.forces.couplers`, as the 1-D model's ``connections``): 3-D couplers
        (every wagon needs ``[mbs.coupler]``), numbered from ``first_coupler`` as the 1-D
        engine numbers them. ``None``: plain joins.
    brakes
        Per vehicle ``(ShoeBrake, BrakeSignal)`` or ``None`` (unbraked); the signals' times
        are run times (``t = 0`` at the end of the settle).
    contact_element
        How the wheel-rail contacts enter Exudyn on rigid track
        (:data:`trainsim3d.mbs.wheel_rail.ELEMENTS`; the same forces either way).
    traction
        Per vehicle ``(TractionSpec, NotchSchedule)`` for a locomotive's motors (its
        ``[traction]`` as the 1-D loader reads it and its notches; run times), or ``None``.
    """
    if not vehicles:
        raise InputError("3-D consist: no vehicles")
    if not (speed_mps >= 0.0 and math.isfinite(speed_mps)):
        raise InputError(f"3-D consist: start speed {speed_mps!r} m/s; expected >= 0")
    ratio = settings.settle_s / settings.output_interval_s
    if abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
        raise InputError(f"{settings.where}: settle_s = {settings.settle_s:g} s is not a whole "
                         f"multiple of output_interval_s = {settings.output_interval_s:g} s")
    model = MbsModel(settings=SolverSettings(step_s=settings.step_s,
                                             newton_relative_tolerance=NEWTON_RELATIVE_TOLERANCE,
                                             newton_contractivity=NEWTON_CONTRACTIVITY))
    # the lead body reaches start_s_m after the settle at the start speed
    lead_s = float(start_s_m) - speed_mps * settings.settle_s
    centres = [lead_s]
    for front, rear in zip(vehicles, vehicles[1:]):
        centres.append(centres[-1] - 0.5 * (front.length_m + rear.length_m))
    scene = Scene()
    wagons = [_add_vehicle(model, alignment, v, place=k, s_m=s, speed_mps=speed_mps,
                           scene=scene)
              for k, (v, s) in enumerate(zip(vehicles, centres), start=1)]
    # irregularities start ahead of the lead vehicle's build position and fade in from there:
    # every wheel starts on the perfect track it was built on and runs into them
    front_m = centres[0] + 0.5 * vehicles[0].length_m
    irregularity = track_irregularity(settings, start_m=min(alignment.end_m, front_m),
                                      end_m=alignment.end_m)
    rails = Rails(model, alignment, support=settings.track_model, irregularity=irregularity)
    contact_settings = WheelRailSettings(
        creep_law=settings.creep_law,
        friction_left=RailFriction(top=settings.friction_top[0],
                                   gauge_face=settings.friction_flange[0]),
        friction_right=RailFriction(top=settings.friction_top[1],
                                    gauge_face=settings.friction_flange[1]))
    wheelsets = [ws for wagon in wagons for ws in wagon.wheelsets]
    contacts = add_wheel_rails(model, wheelsets, rails,
                               [wheel_rail_table(settings, radius_m=ws.radius_m)
                                for ws in wheelsets],
                               settings=contact_settings, element=contact_element)
    joins, coupler_handles = [], []
    if couplers is not None:
        coupler_handles = _add_couplers(model, wagons, couplers, first_coupler)
    for k, (front, rear) in enumerate(zip(wagons, wagons[1:]), start=1):
        if couplers is not None:
            break
        front, rear = vehicle_end(front, "rear"), vehicle_end(rear, "front")
        joins.append(add_longitudinal_join(
            model, f"join{k}", front_body=front.body,
            front_point_m=front.draft_key_point_m("rear"), rear_body=rear.body,
            rear_point_m=rear.draft_key_point_m("front"),
            stiffness_n_per_m=settings.join_stiffness_n_per_m,
            damping_ns_per_m=settings.join_damping_ns_per_m))
    consist = Consist3d(model=model, alignment=alignment, wagons=wagons, contacts=contacts,
                        joins=joins, rails=rails, controller=None, scene=scene,
                        settle_s=settings.settle_s, start_s_m=lead_s, speed_mps=speed_mps)
    consist.couplers = tuple(coupler_handles)
    if brakes is not None:
        consist.brake_shoes = _add_brakes(model, wagons, brakes, settings.settle_s)
    if traction is not None:
        _add_drives(model, wagons, traction, settings.settle_s)
    model.add_pre_step(consist._track_lead)
    if settings.settle_s > 0.0:
        bodies = [b for w in wagons for b in _vehicle_bodies(w)]
        offsets = [project_on_route(alignment, model.position(b), s_guess_m=lead_s) - lead_s
                   for b in bodies]
        SettleDampers(model, alignment, bodies, offsets_m=offsets,
                      lead_s=consist.lead_route_position_m, settle_s=settings.settle_s)
    if settings.speed_control:
        gains = pi_gains(consist.mass_kg,
                         natural_frequency_radps=settings.speed_control_frequency_radps,
                         damping_ratio=settings.speed_control_damping_ratio)
        controller = SpeedController(gains, target_speed_mps=speed_mps, step_s=settings.step_s)
        lead, tail = vehicle_end(wagons[0], "front"), vehicle_end(wagons[-1], "rear")
        front = add_point_force(model, lead.body, lead.draft_key_point_m("front"))
        rear = add_point_force(model, tail.body, tail.draft_key_point_m("rear"))
        attach_speed_controller(
            model, controller, lead_body=wagons[0].body, tangent=consist.lead_tangent,
            front=front, rear=rear,
            front_tangent=lambda: rails.track_frame(wagons[0].wheelsets[0])[:, 0],
            rear_tangent=lambda: rails.track_frame(wagons[-1].wheelsets[-1])[:, 0])
        consist.controller = controller
    return consist
