"""The mixed 1-D/3-D train: 1-D masses outside a window, 3-D vehicles inside, one time line.

The whole train stays one :class:`~trainsim3d.longitudinal.stepping.TrainStepper` (the packed
1-D train, every vehicle, the same kernel as the batch solve). The window's vehicles are
*prescribed* in it: their 1-D masses are not integrated (replaced, not doubled), their position
and speed come from the window model, and the kernel's coupler law, with its own draft-gear
state, then acts between each end vehicle of the window and its 1-D neighbour. So the boundary
couplers use the 1-D chain's law evaluated on the window end vehicles' longitudinal positions,
and the 1-D neighbours receive those forces as the kernel applies them; the window model
receives the same forces at its end draft keys (tension pulling outward). The couplers inside
the window are the window model's own (3-D couplers from the same draft-gear rows); the
kernel's values for them are ignored.

Scheme (:class:`BoundaryCoupling`), once per window-model step of length ``h`` starting at
``t``, called from the 3-D model's pre-step hook with the converged state at ``t``:

1. read the window vehicles' route positions ``s_i(t)`` and speeds ``v_i(t)``;
2. advance the 1-D train ``n`` sub-steps of ``dt = h / n`` (``n`` the smallest whole number
   with ``dt`` at most the 1-D stable step; 1 for the 0.5 ms 3-D step, as the 1-D stable step
   of a C80 train is 2.2 ms), the window vehicles prescribed on the line
   ``s_i(t) + v_i(t) tau``, ``v_i(t)``;
3. apply to the window's end keys over ``[t, t + h]`` the mean of the boundary forces of the
   ``n`` sub-steps: the impulse the 1-D neighbours received, so the exchange conserves
   momentum exactly.

Lag: none in time (both sides see the forces formed at ``t`` from the positions at ``t``), the
1-D side sees the window's motion extrapolated to first order over one step (error
``a h^2 / 2``). The exchange is idempotent: a second call for a ``t`` already exchanged returns
the stored forces without advancing the 1-D train (Exudyn repeats the pre-step call of a
rejected step), and a call for an earlier ``t`` is refused.

Start (:func:`build_mixed_3d`): the 1-D train runs alone to the window start; the 3-D vehicles
are built at the window's 1-D lead position and mean speed and settled dynamically (``[track3d]
settle_s``, speed held by the PI controller, the window-start boundary forces ramped in at the
end keys over the first half of the settle, the brake shoes at the window-start application), so
the couplers inside the window carry the forces of the 1-D state when the coupled run starts. At
the end of the settle the controller is switched off, each window vehicle's offset between its
3-D and 1-D positions is taken off its 3-D position from then on (the 1-D side sees the window's
1-D start configuration moved by the 3-D displacements: the boundary gaps, and so the boundary
forces, are continuous at the start; with one mean offset for the window, a few millimetres of
difference in the inner couplers' stretch became a step of the stiff boundary gear's force and
diverged the 3-D solve 0.3 s into a 140 kPa braking run, measured), and the 1-D clock starts.
The brake shoes follow the 1-D engine's application fraction of their vehicle
(:class:`OneDBrakeSignal`: the filling law stays in the 1-D engine); a locomotive's motors
follow the 1-D engine's notch fraction of that vehicle (:class:`OneDNotchSignal`: the driving
commands, timed or placed, stay in the 1-D engine), ramped in with the boundary forces during
the settle. A locomotive in the window has no brake shoes (not built in 3-D).

Coupling error, measured (2026-12-15):

* window replaced by its 1-D equivalent (:func:`run_window_1d`; HXD2 + 20 C80, a traction
  run-out up to 480 kN, window 10-12, 3 s): with one 1-D step per window step the split train
  gives the monolithic 1-D run's coupler forces exactly (largest difference 0.0 N);
* against a smaller step (same run, 1-D sub-steps of 0.25 ms, the window stepped at ``h``,
  against the monolithic run at 0.25 ms): the boundary couplers' peak force differs by
  4.3 / 1.6 kN at ``h`` = 0.5 ms, 17.6 / 7.4 kN at 1 ms, 26 / 11 kN at 2 ms (of a 470 kN
  peak). Sample by sample the runs differ by up to 80-120 kN, as much as two monolithic runs
  at 0.5 and 0.25 ms differ from each other: the slack's run-in impacts are phase-sensitive
  (the README's known limit), so peaks, not samples, are the measure;
* against a run in which the neighbours are 3-D too (HXD2 + 12 C80 braking into R 300 m, cars
  5-7 against cars 4-8 in 3-D, 1 s coupled after a 1 s settle, with one mean start offset):
  the focus car 6's largest Y/Q 0.11332 against 0.11337, largest Q 137.24 against 137.21 kN;
  the boundary couplers 4 and 7 against the 3-D couplers there: RMS difference 20.2 and
  3.1 kN (peaks 103 / 56 kN sampled at 0.1 s in the 1-D record against 161 / 85 kN sampled at
  5 ms in 3-D: the 1-D record's sampling misses the impacts' peaks).

References
----------
TRAIN_TRACK_2016, section 5.1 (the mixed model's solving flow), sections 5.2-5.3 (window size).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from trainsim3d.errors import InputError, SolverError
from trainsim3d.longitudinal.kernel import CF_NOTCH
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.longitudinal.solver import stable_step_s
from trainsim3d.longitudinal.stepping import TrainStepper
from trainsim3d.params.schema import Field, check_table
from trainsim3d.window import FORCE_KINDS, Window, WindowRule

WINDOW_FIELDS = (
    Field("force", "str", required=False, default="largest", choices=FORCE_KINDS),
    Field("count", "int", required=False, default=3, min=1, max=50),
    Field("vehicles", "list", required=False, default=None),
    Field("focus_coupler", "int", required=False, default=None, min=1),
    Field("lead_in_s", required=False, default=5.0, min=0.0, max=1e4, dimension="time",
          unit="s"),
    Field("after_s", required=False, default=25.0, min=0.0, max=1e4, dimension="time",
          unit="s"),
    Field("start_s", required=False, default=None, min=0.0, dimension="time", unit="s"),
    Field("end_s", required=False, default=None, min=0.0, dimension="time", unit="s"),
)
"""The scenario's ``[window]`` table: the fields of :class:`trainsim3d.window.WindowRule`
(an empty table: the default rule and span)."""

TIME_EPS_S = 1e-9
SETTLE_FORCE_RAMP = 0.5
"""Fraction of the settle over which the window-start boundary forces are ramped in
(smoothstep from zero)."""


def window_rule_from_table(table: dict | None, *, where: str) -> WindowRule:
    """A :class:`WindowRule` from the scenario's ``[window]`` table (checked, errors name
    *where* and the key)."""
    if table is None:
        table = {}
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a table of window settings")
    v = check_table(table, WINDOW_FIELDS, where=where)
    vehicles = tuple(v["vehicles"] or ())
    if any(k != int(k) or k < 1 for k in vehicles):
        raise InputError(f"{where} vehicles = {list(vehicles)!r}: expected 1-based consist "
                         "places (whole numbers >= 1)")
    vehicles = tuple(int(k) for k in vehicles)
    try:
        return WindowRule(force=v["force"], count=v["count"], vehicles=vehicles,
                          focus_coupler=v["focus_coupler"], lead_in_s=v["lead_in_s"],
                          after_s=v["after_s"], start_s=v["start_s"], end_s=v["end_s"])
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def substeps_for(model: TrainModel, step_s: float) -> int:
    """The number of 1-D sub-steps per window step: the smallest ``n`` with ``step_s / n`` at
    most the 1-D stable step."""
    if not (step_s > 0.0 and math.isfinite(step_s)):
        raise InputError(f"mixed run: window step {step_s!r} s; expected > 0")
    return max(1, math.ceil(step_s / stable_step_s(model) - 1e-9))


class BoundaryCoupling:
    """The 1-D side of the mixed run (module docstring): the whole train's stepper with the
    window vehicles ``first..last`` (0-based, inclusive) prescribed.

    ``exchange(t_s, position_m, speed_mps)`` advances the 1-D train over ``[t_s, t_s + h]`` and
    returns the boundary forces ``(front_n, rear_n)`` for that step (tension positive;
    ``front_n`` acts at the window's front coupler, ``rear_n`` at its rear one; 0 where the
    window ends the train).
    """

    def __init__(self, stepper: TrainStepper, *, first: int, last: int, step_s: float,
                 substeps: int, record_interval_s: float | None = None) -> None:
        n = stepper.n_vehicles
        if not (0 <= first <= last < n):
            raise InputError(f"mixed run: window vehicles {first}..{last} outside the train "
                             f"0..{n - 1}")
        if substeps < 1 or abs(stepper.dt_s * substeps - step_s) > 1e-9 * step_s:
            raise InputError(f"mixed run: {substeps} 1-D steps of {stepper.dt_s:g} s do not "
                             f"make one window step of {step_s:g} s")
        self.stepper = stepper
        self.first, self.last = first, last
        self.step_s = float(step_s)
        self.substeps = int(substeps)
        self.last_t_s = -math.inf
        self.forces_n = self.start_forces_n()
        self.exchanges = 0
        self.record_interval_s = record_interval_s
        self.times_s: list[float] = []
        self.coupler_rows: list[np.ndarray] = []
        self.speed_rows: list[np.ndarray] = []
        self._next_record_s = -math.inf

    def start_forces_n(self) -> tuple[float, float]:
        """The boundary forces of the committed 1-D state (N, tension positive)."""
        f = self.stepper.state.coupler_force_n
        front = float(f[self.first - 1]) if self.first > 0 else 0.0
        rear = float(f[self.last]) if self.last < self.stepper.n_vehicles - 1 else 0.0
        return front, rear

    def notch_fraction(self, vehicle: int) -> float:
        """The 1-D engine's notch fraction ``n/N`` of *vehicle* (0-based) in the committed
        controls (negative: dynamic brake)."""
        return float(self.stepper.state.controls.cf[CF_NOTCH, vehicle])

    def brake_fraction(self, vehicle: int) -> float:
        """The 1-D engine's brake application fraction of *vehicle* (0-based), committed."""
        return float(self.stepper.state.brake_fraction[vehicle])

    def exchange(self, t_s: float, position_m: Sequence[float],
                 speed_mps: Sequence[float]) -> tuple[float, float]:
        if t_s <= self.last_t_s + TIME_EPS_S:
            if t_s < self.last_t_s - TIME_EPS_S:
                raise SolverError(f"mixed run: exchange asked for t = {t_s:.6f} s after "
                                  f"{self.last_t_s:.6f} s was done; the 1-D train cannot go "
                                  "back")
            return self.forces_n  # a repeated step: the 1-D train is not advanced again
        t1 = self.stepper.state.t_s
        if abs(t1 - t_s) > 0.5 * self.stepper.dt_s:
            raise SolverError(f"mixed run: the 1-D train is at t = {t1:.6f} s, the window at "
                              f"{t_s:.6f} s; the two clocks left each other")
        s = np.asarray(position_m, dtype=float)
        v = np.asarray(speed_mps, dtype=float)
        if s.shape != (self.last - self.first + 1,) or v.shape != s.shape:
            raise InputError(f"mixed run: {s.shape} window positions for "
                             f"{self.last - self.first + 1} window vehicles")
        if self.record_interval_s is not None and t_s >= self._next_record_s - TIME_EPS_S:
            state = self.stepper.state
            self.times_s.append(state.t_s)
            self.coupler_rows.append(state.coupler_force_n.copy())
            self.speed_rows.append(state.v.copy())
            self._next_record_s = (t_s if self._next_record_s == -math.inf
                                   else self._next_record_s) + self.record_interval_s
        # the committed 1-D state gets the window's actual state at t: the boundary forces of
        # this step are formed from it (the kernel forms forces from the start positions)
        committed = self.stepper.state
        committed.x[self.first:self.last + 1] = s
        committed.v[self.first:self.last + 1] = v
        dt = self.stepper.dt_s
        front = rear = 0.0
        has_front = self.first > 0
        has_rear = self.last < self.stepper.n_vehicles - 1
        for k in range(1, self.substeps + 1):
            tau = k * dt
            prescribed = {self.first + i: (s[i] + v[i] * tau, v[i]) for i in range(s.size)}
            f = self.stepper.step(prescribed=prescribed)
            if has_front:
                front += float(f[self.first - 1])
            if has_rear:
                rear += float(f[self.last])
            self.stepper.commit()
        self.forces_n = (front / self.substeps, rear / self.substeps)
        self.last_t_s = float(t_s)
        self.exchanges += 1
        return self.forces_n

    def history(self) -> dict[str, np.ndarray]:
        """The recorded 1-D samples: ``time_s``, ``coupler_force_n`` (samples x couplers) and
        ``speed_mps`` (samples x vehicles)."""
        return {"time_s": np.array(self.times_s),
                "coupler_force_n": np.array(self.coupler_rows),
                "speed_mps": np.array(self.speed_rows)}


class OneDBrakeSignal:
    """Brake application fraction of a 3-D wagon taken from the 1-D engine's state of the same
    vehicle (duck type of :class:`trainsim3d.mbs.BrakeSignal`: ``step``, ``delayed``).

    Before the coupled run starts (the settle) it holds the window-start fraction."""

    def __init__(self, coupling: BoundaryCoupling, vehicle: int) -> None:
        self.coupling = coupling
        self.vehicle = int(vehicle)
        self.fraction = coupling.brake_fraction(vehicle)
        # block force = fraction * level * K_max; the 1-D fraction already carries the emergency
        # level (the 1-D engine scales the command target by it), so level = 1
        self.level = 1.0

    def delayed(self, extra_s: float) -> "OneDBrakeSignal":
        return self

    def step(self, t_s: float, dt_s: float) -> float:
        self.fraction = self.coupling.brake_fraction(self.vehicle)
        return self.fraction


class OneDNotchSignal:
    """Notch fraction of a 3-D locomotive taken from the 1-D engine's controls of the same
    vehicle (duck type of :class:`trainsim3d.mbs.locomotive.NotchSchedule`: ``fraction``,
    ``delayed``), times ``scale`` (the settle's ramp; 1 in the coupled run)."""

    def __init__(self, coupling: BoundaryCoupling, vehicle: int) -> None:
        self.coupling = coupling
        self.vehicle = int(vehicle)
        self.scale = 1.0

    def delayed(self, extra_s: float) -> "OneDNotchSignal":
        return self

    def fraction(self, t_s: float) -> float:
        return self.scale * self.coupling.notch_fraction(self.vehicle)


@dataclass
class MixedStart:
    """The 1-D train at the window start, ready to be coupled."""

    stepper: TrainStepper
    coupling: BoundaryCoupling
    window: Window
    first: int
    last: int


def start_mixed(model: TrainModel, controls, window: Window, *, start_position_m: float,
                start_speed_mps: float, step_s: float, record_interval_s: float = 0.1,
                progress: bool = False) -> MixedStart:
    """Run the 1-D train alone (sub-steps of the window step) to the window start and return
    the coupling ready for the window model."""
    n = substeps_for(model, step_s)
    stepper = TrainStepper(model, controls, start_position_m=start_position_m,
                           start_speed_mps=start_speed_mps, dt_s=step_s / n)
    steps = round(window.start_s / stepper.dt_s)
    bar = None
    if progress and steps > 0:
        from tqdm import tqdm

        bar = tqdm(total=steps, desc="1-D to the window", unit="step", leave=False,
                   miniters=max(1, steps // 100))
    for _ in range(steps):
        stepper.step()
        stepper.commit()
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    first, last = min(window.vehicles) - 1, max(window.vehicles) - 1
    coupling = BoundaryCoupling(stepper, first=first, last=last, step_s=step_s, substeps=n,
                                record_interval_s=record_interval_s)
    return MixedStart(stepper=stepper, coupling=coupling, window=window, first=first, last=last)


def run_window_1d(model: TrainModel, start: MixedStart, *, duration_s: float) -> dict:
    """Couple the window replaced by its 1-D equivalent (its vehicles and couplers as their own
    :class:`TrainStepper`, driven by the boundary forces) for *duration_s*: the check of the
    coupling scheme against the monolithic 1-D run. The window's own stepper has no driver
    commands (its brakes stay released): use it on runs without air-brake applications.

    Returns the 1-D history of the whole train (:meth:`BoundaryCoupling.history`)."""
    first, last = start.first, start.last
    whole = start.stepper.state
    sub_model = replace(model, vehicles=model.vehicles[first:last + 1],
                        connections=model.connections[first:last], faults=(),
                        name=f"{model.name} window")
    coupling = start.coupling
    sub = TrainStepper(sub_model, (), start_position_m=float(whole.x[first]),
                       start_speed_mps=float(whole.v[first]), dt_s=coupling.step_s)
    st = sub.state
    st.buffer[0] = whole.t_s
    st.x[:] = whole.x[first:last + 1]
    st.v[:] = whole.v[first:last + 1]
    st.coupler_state[:] = whole.coupler_state[first:last]
    st.coupler_force_n[:] = whole.coupler_force_n[first:last]
    steps = round(duration_s / coupling.step_s)
    ext = np.zeros(last - first + 1)
    for _ in range(steps):
        t = sub.state.t_s
        front, rear = coupling.exchange(t, sub.state.x, sub.state.v)
        ext[:] = 0.0
        ext[0] += front
        ext[-1] -= rear
        sub.step(external_force_n=ext)
        sub.commit()
    return coupling.history()


@dataclass
class Mixed3d:
    """A mixed run's 3-D side: the consist and the hooks that couple it."""

    consist: object
    coupling: BoundaryCoupling
    offset_m: list


def window_state(consist) -> tuple[np.ndarray, np.ndarray]:
    """Route positions (car body centre: mean of its end wheelsets' anchors) and speeds along
    the track of the window's vehicles, front to rear."""
    model, rails = consist.model, consist.rails
    s, v = [], []
    for wagon in consist.wagons:
        first, last = wagon.wheelsets[0], wagon.wheelsets[-1]
        s.append(0.5 * (rails.route_position_m(first) + rails.route_position_m(last)))
        t = rails.track_frame(first)[:, 0] + rails.track_frame(last)[:, 0]
        v.append(float(np.dot(model.velocity(wagon.body), t / np.linalg.norm(t))))
    return np.array(s), np.array(v)


def build_mixed_3d(start: MixedStart, vehicles, alignment, *, settings, rows,
                   shoe_brakes) -> Mixed3d:
    """Build the window's 3-D consist coupled to the 1-D train (module docstring).

    *vehicles*: :class:`trainsim3d.mbs.ConsistVehicle` of the window, front to rear; *rows*:
    the draft-gear rows of the couplers inside the window; *shoe_brakes*: per vehicle a
    :class:`trainsim3d.mbs.ShoeBrake` or ``None`` (``None`` for a locomotive). Locomotives
    get their motors driven by :class:`OneDNotchSignal`.
    """
    from trainsim3d.mbs import build_consist
    from trainsim3d.mbs.consist import vehicle_end
    from trainsim3d.mbs.coupler import add_end_coupler

    coupling = start.coupling
    state = start.stepper.state
    first, last = start.first, start.last
    if len(vehicles) != last - first + 1:
        raise InputError(f"mixed run: {len(vehicles)} 3-D vehicles for a window of "
                         f"{last - first + 1}")
    if not settings.speed_control:
        raise InputError(f"{settings.where} speed_control = false: a mixed run settles its "
                         "3-D window with the speed held (it is switched off when the coupling "
                         "starts)")
    brakes = [None if b is None else (b, OneDBrakeSignal(coupling, first + i))
              for i, b in enumerate(shoe_brakes)]
    specs = start.stepper.packed.model.vehicles[first:last + 1]
    notches = [OneDNotchSignal(coupling, first + i) if spec.kind == "locomotive" else None
               for i, spec in enumerate(specs)]
    traction = [None if sig is None else (spec.traction, sig)
                for spec, sig in zip(specs, notches)]
    notches = [sig for sig in notches if sig is not None]
    speed = float(np.mean(state.v[first:last + 1]))
    consist = build_consist(vehicles, alignment, settings=settings,
                            start_s_m=float(state.x[first]), speed_mps=speed,
                            couplers=list(rows) if len(vehicles) > 1 else None,
                            first_coupler=first + 1, brakes=brakes,
                            traction=traction if notches else None)
    settle = settings.settle_s
    h = settings.step_s
    t0_1d = state.t_s
    offset = [None]

    start_forces = coupling.forces_n
    ramp_s = SETTLE_FORCE_RAMP * settle

    def hook(t_s: float) -> None:
        if t_s < settle - 0.5 * h:
            # settling: the 1-D train waits; the window-start forces come in smoothly over
            # the first half of the settle (applied at once on the unloaded build pose, a
            # 156 kN compression diverged the solve within 0.06 s, measured)
            x = min(1.0, t_s / ramp_s) if ramp_s > 0.0 else 1.0
            w = x * x * (3.0 - 2.0 * x)
            coupling.forces_n = (w * start_forces[0], w * start_forces[1])
            for signal in notches:
                signal.scale = w
            return
        for signal in notches:
            signal.scale = 1.0
        s, v = window_state(consist)
        if offset[0] is None:
            consist.controller.enabled = False
            offset[0] = s - state_x_at_start
        coupling.exchange(t0_1d + (t_s - settle), s - offset[0], v)

    state_x_at_start = state.x[first:last + 1].copy()
    consist.model.add_pre_step(hook)
    if first > 0:
        add_end_coupler(consist.model, vehicle_end(consist.wagons[0], "front"), end="front",
                        number=first,
                        force_n=lambda _t: coupling.forces_n[0])
    if last < start.stepper.n_vehicles - 1:
        add_end_coupler(consist.model, vehicle_end(consist.wagons[-1], "rear"), end="rear",
                        number=last + 1,
                        force_n=lambda _t: coupling.forces_n[1])
    return Mixed3d(consist=consist, coupling=coupling, offset_m=offset)
