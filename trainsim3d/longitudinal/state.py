"""The 1-D train as data for the kernel: constants packed once, the state as one object.

:class:`PackedTrain` holds everything about a :class:`~trainsim3d.longitudinal.model.TrainModel`
that does not change during a run (vehicle constant rows, traction tables, zones, the profile
and its segment table, the coupler rows and their chain sets, the step), built once by
:func:`pack_train`. :class:`TrainState` is the state at one moment: time, positions, speeds,
brake fractions, coupler forces and internal states, the work account and the coupler
extremes in one float buffer (layout :func:`trainsim3d.longitudinal.kernel.state_offsets`),
the brake command cursors, and the driver's controls (:class:`ControlState`, replaced, never
changed in place, when a command applies). Search hints are shared by all states of a train:
they only speed up searches and never change a result.

Both the batch solve (:func:`trainsim3d.longitudinal.solver.solve`) and the stepping API
(:mod:`trainsim3d.longitudinal.stepping`) advance a state with
:func:`trainsim3d.longitudinal.kernel.advance`, so they give the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.forces import couplers as cp
from trainsim3d.forces.brakes import BLOCK_FRICTION_LAWS, FILLING_CURVES
from trainsim3d.longitudinal import kernel as kn
from trainsim3d.longitudinal.chain import N_CHAIN, chain_sets
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.params.specs import TABLE_MAX

NO_EXTERNAL_FORCE = np.zeros(0)
NO_PRESCRIBED_MOTION = np.zeros((3, 0))
NO_WORK = np.zeros(0)  # the kernel makes its vehicle rows and scratch per call


def _rows(values) -> np.ndarray:
    return np.ascontiguousarray(np.array(values, dtype=float))


def _zones(zones, n: int, columns: tuple) -> np.ndarray:
    """(len(columns), n, k) array of zone intervals per vehicle; unused columns empty."""
    k = max([sum(z.vehicle == i for z in zones) for i in range(n)] + [1])
    empty = {"from_m": math.inf, "to_m": -math.inf, "t0_s": math.inf, "t1_s": -math.inf,
             "value": math.inf}
    out = np.empty((len(columns), n, k))
    for r, name in enumerate(columns):
        out[r] = empty[name]
    used = np.zeros(n, dtype=int)
    for zone in zones:
        c = used[zone.vehicle]
        for r, name in enumerate(columns):
            out[r, zone.vehicle, c] = getattr(zone, name)
        used[zone.vehicle] += 1
    return out


@dataclass(frozen=True, eq=False)
class PackedTrain:
    """The constant arrays of a train for :func:`~trainsim3d.longitudinal.kernel.advance`
    (built by :func:`pack_train`; read-only by convention)."""

    model: TrainModel
    dt_s: float
    vf: np.ndarray         # (N_VF, n) float constants per vehicle
    vi: np.ndarray         # (N_VI, n) integer constants per vehicle
    tab_v: np.ndarray
    tab_f: np.ndarray
    db_tab_v: np.ndarray
    db_tab_f: np.ndarray
    adhesion: np.ndarray   # (3, n, k): from_m, to_m, coefficient
    faults: np.ndarray     # (4, n, k): from_m, to_m, t0_s, t1_s
    profile: np.ndarray    # (5, m): s, sin grade, its integral, |curvature|, its integral
    seg_tab: np.ndarray
    chain_kind: np.ndarray
    chain_set: np.ndarray
    chain_sets: np.ndarray
    couplers: np.ndarray   # (n - 1, N_PARAMS) coupler rows
    brake_fmax_n: np.ndarray
    block_kmax_n: np.ndarray
    service_apply: np.ndarray
    emergency_apply: np.ndarray
    release: np.ndarray
    emergency_level: np.ndarray
    centre_m: np.ndarray   # each vehicle's centre behind the lead vehicle's centre
    vent_m: tuple          # brake-pipe venting points (distance behind the lead) ...
    vent_delay_s: tuple    # ... and their delays
    group: np.ndarray
    notches: np.ndarray
    is_loco: np.ndarray

    @property
    def n_vehicles(self) -> int:
        return self.vf.shape[1]

    @property
    def offsets(self) -> tuple:
        return kn.state_offsets(self.n_vehicles)

    def signal_delay_s(self, speed_mps: float) -> np.ndarray:
        """Arrival time of a brake command at each vehicle: the earliest wave from any venting
        point, ``min_j (delay_j + |x_i - x_j| / speed)``; zero for an infinite speed (ECP)."""
        if not math.isfinite(speed_mps):
            return np.zeros_like(self.centre_m)
        waves = [d + np.abs(self.centre_m - x) / speed_mps
                 for x, d in zip(self.vent_m, self.vent_delay_s)]
        return np.min(np.array(waves), axis=0)


def pack_train(model: TrainModel, *, dt_s: float) -> PackedTrain:
    """Pack the constant rows of *model* once (the step *dt_s* is part of the packing)."""
    veh = model.vehicles
    n = len(veh)
    vf = np.zeros((kn.N_VF, n))
    vf[kn.VF_MASS] = [v.mass_kg for v in veh]
    vf[kn.VF_HALF_LEN] = [0.5 * v.length_m for v in veh]
    if model.grade_sampling == "length_average":
        vf[kn.VF_AVG_HALF_LEN] = vf[kn.VF_HALF_LEN]
    vf[kn.VF_RES_A] = [v.resistance_a_n for v in veh]
    vf[kn.VF_RES_B] = [v.resistance_b_ns_per_m for v in veh]
    vf[kn.VF_RES_C] = [v.resistance_c_ns2_per_m2 for v in veh]
    vf[kn.VF_CURVE_K] = [v.curve_resistance_k_n_m for v in veh]
    vf[kn.VF_TRAC_FMAX] = [v.traction.max_force_n if v.traction else 0 for v in veh]
    vf[kn.VF_TRAC_PMAX] = [v.traction.max_power_w if v.traction else 0 for v in veh]
    vf[kn.VF_DB_FMAX] = [v.traction.max_dynamic_brake_n if v.traction else 0 for v in veh]
    vf[kn.VF_DB_PMAX] = [v.traction.max_dynamic_brake_power_w if v.traction else 0
                         for v in veh]
    vf[kn.VF_ADH_MU] = [v.traction.adhesion_coefficient if v.traction else math.inf
                        for v in veh]
    vf[kn.VF_BLOCKS] = [v.brake.blocks for v in veh]
    vf[kn.VF_BLOCK_MU] = [v.brake.block_friction_constant for v in veh]
    vi = np.zeros((kn.N_VI, n), dtype=np.int64)
    vi[kn.VI_LOCO] = [v.kind == "locomotive" for v in veh]
    vi[kn.VI_TRAC_LAW] = [kn.TRACTION_TABLE if (v.traction and v.traction.law == "table")
                          else kn.TRACTION_POWER_LIMITED for v in veh]
    vi[kn.VI_FILL_CURVE] = [FILLING_CURVES[v.brake.filling_curve] for v in veh]
    vi[kn.VI_BRAKE_LAW] = [kn.BRAKE_FIXED_FORCE if v.brake.law == "fixed_force"
                           else kn.BRAKE_BLOCKS for v in veh]
    vi[kn.VI_BLOCK_LAW] = [BLOCK_FRICTION_LAWS[v.brake.block_friction] for v in veh]
    # notch-speed tables: (n, rows, points); one row = full-notch curve scaled by n/N,
    # N rows = one curve per notch
    tables = [v for v in veh if v.traction and v.traction.law == "table"]
    rows_t = max([len(v.traction.table_force_n) for v in tables] + [1])
    rows_d = max([len(v.traction.db_table_force_n) for v in tables] + [1])
    tab_v, tab_f = np.zeros((n, TABLE_MAX)), np.zeros((n, rows_t, TABLE_MAX))
    db_tab_v, db_tab_f = np.zeros((n, TABLE_MAX)), np.zeros((n, rows_d, TABLE_MAX))
    vi[kn.VI_TAB_ROWS] = 1
    vi[kn.VI_DB_TAB_ROWS] = 1
    for i, v in enumerate(veh):
        if not (v.traction and v.traction.law == "table"):
            continue
        for sv, sf, n_row, r_row, speeds, forces in (
                (tab_v, tab_f, kn.VI_TAB_N, kn.VI_TAB_ROWS, v.traction.table_speed_mps,
                 v.traction.table_force_n),
                (db_tab_v, db_tab_f, kn.VI_DB_TAB_N, kn.VI_DB_TAB_ROWS,
                 v.traction.db_table_speed_mps, v.traction.db_table_force_n)):
            if len(speeds) > TABLE_MAX:
                raise InputError(f"vehicle '{v.name}': traction tables hold at most "
                                 f"{TABLE_MAX} points, got {len(speeds)}")
            sv[i, :len(speeds)] = speeds
            for r, row in enumerate(forces):
                sf[i, r, :len(row)] = row
            vi[n_row, i] = len(speeds)
            vi[r_row, i] = max(len(forces), 1)
    prof = model.profile
    profile = np.ascontiguousarray(np.array([prof.s_m, prof.sin_grade, prof.sin_grade_integral,
                                             prof.abs_curvature_per_m,
                                             prof.curvature_integral], dtype=float))
    couplers = np.ascontiguousarray(model.connections.copy())
    chain = chain_sets(couplers)
    if chain is None:  # a coupler model without a chain form: the general coupler loop
        chain = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.uint64),
                 np.zeros((0, N_CHAIN)))
    half = vf[kn.VF_HALF_LEN]
    centre_m = np.concatenate([[0.0], np.cumsum(half[:-1] + half[1:])])
    is_loco = vi[kn.VI_LOCO].astype(bool)
    # brake-pipe venting points: the lead vehicle at once, and with radio-controlled
    # distributed power every other locomotive after the remote delay
    vent_m, vent_delay = [0.0], [0.0]
    if model.brakes.initiation == "locomotives":
        for i in np.flatnonzero(is_loco):
            if i > 0:
                vent_m.append(float(centre_m[i]))
                vent_delay.append(model.brakes.remote_delay_s)
    return PackedTrain(
        model=model, dt_s=float(dt_s), vf=vf, vi=vi, tab_v=tab_v, tab_f=tab_f,
        db_tab_v=db_tab_v, db_tab_f=db_tab_f,
        adhesion=_zones(model.adhesion_zones, n, ("from_m", "to_m", "value")),
        faults=_zones(model.faults, n, ("from_m", "to_m", "t0_s", "t1_s")),
        profile=profile, seg_tab=kn.segment_table(profile[0], profile[1], profile[3]),
        chain_kind=chain[0], chain_set=chain[1], chain_sets=chain[2], couplers=couplers,
        brake_fmax_n=_rows([v.brake.max_force_n for v in veh]),
        block_kmax_n=_rows([v.brake.block_force_max_n for v in veh]),
        service_apply=_rows([1.0 / v.brake.fill_time_s for v in veh]),
        emergency_apply=_rows([1.0 / v.brake.emergency_fill_time_s for v in veh]),
        release=_rows([1.0 / v.brake.release_time_s for v in veh]),
        emergency_level=_rows([v.brake.emergency_level for v in veh]),
        centre_m=centre_m, vent_m=tuple(vent_m), vent_delay_s=tuple(vent_delay),
        group=np.array([v.traction_group for v in veh], dtype=np.int64),
        notches=_rows([v.traction.notches if v.traction else 1 for v in veh]),
        is_loco=is_loco)


@dataclass(frozen=True, eq=False)
class ControlState:
    """The driver's controls in force: the kernel's control rows (notch fraction, brake
    signal delay, filling and release rates, full brake force and block force), the brake
    commands so far (``ev``: times and targets, ``n_ev`` used), the notch of each traction
    group, and the next timed and placed command of the schedule (``timed_next``,
    ``placed_next``). Applying a command gives a new object."""

    cf: np.ndarray
    ev: np.ndarray
    n_ev: int
    group_notch: tuple
    timed: tuple
    placed: tuple
    timed_next: int = 0
    placed_next: int = 0


def initial_controls(packed: PackedTrain, controls) -> ControlState:
    n = packed.n_vehicles
    cf = np.zeros((kn.N_CF, n))
    cf[kn.CF_APPLY] = packed.service_apply
    cf[kn.CF_RELEASE] = packed.release
    cf[kn.CF_BRAKE_FMAX] = packed.brake_fmax_n * np.ones(n)
    cf[kn.CF_BLOCK_KMAX] = packed.block_kmax_n * np.ones(n)
    timed = tuple(sorted((e for e in controls if e.time_s is not None), key=lambda e: e.time_s))
    placed = tuple(sorted((e for e in controls if e.position_m is not None),
                          key=lambda e: e.position_m))
    return ControlState(cf=cf, ev=np.zeros((2, 64)), n_ev=0, group_notch=(), timed=timed,
                        placed=placed)


def apply_command(packed: PackedTrain, ctl: ControlState, event: ControlEvent, t_now: float,
                  ) -> ControlState:
    """The controls after *event* applies at *t_now* (a new object; *ctl* is unchanged)."""
    cf = ctl.cf.copy()
    ev, n_ev = ctl.ev, ctl.n_ev
    notch_of = dict(ctl.group_notch)
    notch_of.update(event.notches)
    for i in np.flatnonzero(packed.is_loco):
        notch = notch_of.get(int(packed.group[i]), 0.0)
        cf[kn.CF_NOTCH, i] = max(-1.0, min(1.0, notch / packed.notches[i]))
    if event.brake is not None:
        if n_ev == ev.shape[1]:
            grown = np.zeros((2, 2 * ev.shape[1]))
            grown[:, :n_ev] = ev
            ev = grown
        else:
            ev = ev.copy()
        if event.emergency:
            cf[kn.CF_APPLY] = packed.emergency_apply
        else:
            cf[kn.CF_APPLY] = packed.service_apply
        ev[0, n_ev] = t_now
        ev[1, n_ev] = 1.0 if event.emergency else event.brake
        n_ev += 1
        brakes = packed.model.brakes
        speed = brakes.emergency_speed_mps if event.emergency else brakes.service_speed_mps
        cf[kn.CF_DELAY] = packed.signal_delay_s(speed)
        # emergency cylinders reach their own (higher) level: the force scale per vehicle
        scale = packed.emergency_level if event.emergency else np.ones(packed.n_vehicles)
        cf[kn.CF_BRAKE_FMAX] = packed.brake_fmax_n * scale
        cf[kn.CF_BLOCK_KMAX] = packed.block_kmax_n * scale
    return replace(ctl, cf=cf, ev=ev, n_ev=n_ev, group_notch=tuple(sorted(notch_of.items())))


def due_timed(packed: PackedTrain, ctl: ControlState, *, time_s: float) -> ControlState:
    """Apply every timed command due at *time_s* (its time within half a step or past)."""
    while ctl.timed_next < len(ctl.timed) and \
            int(round((ctl.timed[ctl.timed_next].time_s - time_s) / packed.dt_s)) <= 0:
        ctl = replace(apply_command(packed, ctl, ctl.timed[ctl.timed_next], time_s),
                      timed_next=ctl.timed_next + 1)
    return ctl


def due_placed(packed: PackedTrain, ctl: ControlState, *, time_s: float, lead_m: float
               ) -> ControlState:
    """Apply every kilometre-point command the lead vehicle's centre *lead_m* has reached."""
    while ctl.placed_next < len(ctl.placed) and ctl.placed[ctl.placed_next].position_m <= lead_m:
        ctl = replace(apply_command(packed, ctl, ctl.placed[ctl.placed_next], time_s),
                      placed_next=ctl.placed_next + 1)
    return ctl


def next_trigger_m(ctl: ControlState) -> float:
    """Kilometre point of the next placed command (``inf``: none)."""
    return ctl.placed[ctl.placed_next].position_m if ctl.placed_next < len(ctl.placed) \
        else math.inf


@dataclass(eq=False)
class TrainState:
    """The state of the train at one moment (see the module docstring).

    ``buffer`` holds the floats in the layout of
    :func:`~trainsim3d.longitudinal.kernel.state_offsets`; the attributes ``x``, ``v``,
    ``brake_fraction``, ``coupler_force_n``, ``coupler_state``, ``energy``, ``extremes``,
    ``traction_n``, ``air_brake_n`` are views of it. ``cursors`` are the brake command
    cursors, ``controls`` the :class:`ControlState`.
    """

    buffer: np.ndarray
    cursors: np.ndarray
    controls: ControlState

    def __post_init__(self):
        n = self.cursors.shape[0]
        o_x, o_v, o_b, o_f, o_cs, o_e, o_ex, o_tr, o_bo, o_end = kn.state_offsets(n)
        nc = max(n - 1, 0)
        b = self.buffer
        self.x = b[o_x:o_v]
        self.v = b[o_v:o_b]
        self.brake_fraction = b[o_b:o_f]
        self.coupler_force_n = b[o_f:o_cs]
        self.coupler_state = b[o_cs:o_e].reshape(nc, cp.N_STATE)
        self.energy = b[o_e:o_ex]
        self.extremes = b[o_ex:o_tr].reshape(kn.N_EXTREME, nc)
        self.traction_n = b[o_tr:o_bo]
        self.air_brake_n = b[o_bo:o_end]

    @property
    def t_s(self) -> float:
        return float(self.buffer[0])

    def copy(self) -> TrainState:
        """An independent copy (the controls object is shared: it is never changed)."""
        return TrainState(self.buffer.copy(), self.cursors.copy(), self.controls)


def initial_state(packed: PackedTrain, *, start_position_m: float, start_speed_mps: float,
                  controls=()) -> TrainState:
    """The train at rest on its slack: the lead vehicle's centre at *start_position_m*, every
    vehicle at *start_speed_mps*, every coupler in the middle of its slack (no force), and
    the commands in force at the start (time 0, or a position at or behind the lead vehicle:
    timed ones first) applied."""
    n = packed.n_vehicles
    offsets = packed.offsets
    buffer = np.zeros(offsets[-1])
    state = TrainState(buffer, np.full(n, -1, dtype=np.int64), initial_controls(packed, controls))
    state.x[:] = start_position_m - packed.centre_m
    state.v[:] = float(start_speed_mps)
    state.coupler_state[:] = cp.new_state_rows(max(n - 1, 0))
    # extremes start from the zero force of the first sample, at time 0
    nc = max(n - 1, 0)
    coupler_point = state.x[:nc] - packed.vf[kn.VF_HALF_LEN, :nc]
    state.extremes[kn.EX_MAX_POS] = coupler_point
    state.extremes[kn.EX_MIN_POS] = coupler_point
    ctl = due_timed(packed, state.controls, time_s=0.0)
    state.controls = due_placed(packed, ctl, time_s=0.0, lead_m=float(state.x[0]))
    return state


def new_hints(packed: PackedTrain) -> tuple[np.ndarray, np.ndarray]:
    """The search hints and coupler bounds shared by the states of a train."""
    n = packed.n_vehicles
    nc = max(n - 1, 0)
    bound_ref = np.empty((nc, 2))
    bound_ref[:, 0] = np.inf
    bound_ref[:, 1] = -np.inf
    return np.zeros(6 * n + nc, dtype=np.int64), bound_ref


def advance_state(packed: PackedTrain, state: TrainState, hints: tuple, *, n_steps: int,
                  trigger_lead_m: float = math.inf,
                  external_force_n: np.ndarray = NO_EXTERNAL_FORCE,
                  prescribed: np.ndarray = NO_PRESCRIBED_MOTION) -> int:
    """Advance *state* in place by up to *n_steps* steps under its controls; return the
    steps taken (negative: diverged)."""
    ctl = state.controls
    return kn.advance(
        packed.vf, packed.vi, packed.tab_v, packed.tab_f, packed.db_tab_v, packed.db_tab_f,
        packed.adhesion, packed.faults, packed.profile, packed.seg_tab, packed.chain_kind,
        packed.chain_set, packed.chain_sets, packed.couplers, ctl.cf, ctl.ev, ctl.n_ev,
        state.buffer, state.cursors, hints[0], hints[1], external_force_n, prescribed,
        packed.dt_s, n_steps, trigger_lead_m, packed.model.brakes.speed_regularisation_mps,
        NO_WORK, False)


@dataclass(frozen=True, eq=False)
class FlatTrain:
    """The constants of a :class:`PackedTrain` and its search hints in one float array and
    one int array with a layout table, for the stepping entry
    :func:`trainsim3d.longitudinal.kernel.advance_frame` (built once by :func:`flatten_train`).

    ``hints`` and ``bound_ref`` are views into ``cst_i`` and ``cst_f`` (the hints the kernel
    updates in place), so they stay the train's one set of hints."""

    cst_f: np.ndarray
    cst_i: np.ndarray
    layout: np.ndarray   # (N_FLAT, 4): offset, then the piece's shape (unused dims 1)
    chain_set: np.ndarray
    hints: np.ndarray
    bound_ref: np.ndarray


def flatten_train(packed: PackedTrain, hints: tuple[np.ndarray, np.ndarray]) -> FlatTrain:
    """Copy *packed*'s constant arrays and *hints* (:func:`new_hints`) into a
    :class:`FlatTrain` (same numbers, same order of elements)."""
    hint_i, bound_ref = hints
    scalars = np.array([packed.dt_s, packed.model.brakes.speed_regularisation_mps])
    float_pieces = {kn.FL_VF: packed.vf, kn.FL_TAB_V: packed.tab_v, kn.FL_TAB_F: packed.tab_f,
                    kn.FL_DB_TAB_V: packed.db_tab_v, kn.FL_DB_TAB_F: packed.db_tab_f,
                    kn.FL_ADH: packed.adhesion, kn.FL_FAULTS: packed.faults,
                    kn.FL_PROF: packed.profile, kn.FL_SEG_TAB: packed.seg_tab,
                    kn.FL_CHAIN_SETS: packed.chain_sets, kn.FL_COUPLERS: packed.couplers,
                    kn.FL_BOUND_REF: bound_ref, kn.FL_SCALARS: scalars}
    int_pieces = {kn.FL_VI: packed.vi, kn.FL_CHAIN_KIND: packed.chain_kind,
                  kn.FL_HINTS: hint_i}
    layout = np.ones((kn.N_FLAT, 4), dtype=np.int64)
    flat = []
    for pieces, dtype in ((float_pieces, np.float64), (int_pieces, np.int64)):
        offset = 0
        for k, array in pieces.items():
            if array.dtype != dtype or array.ndim > 3:
                raise TypeError(f"flatten_train: piece {k} is {array.dtype} {array.shape}, "
                                f"expected {np.dtype(dtype)} with at most 3 dimensions")
            layout[k, 0] = offset
            layout[k, 1:1 + array.ndim] = array.shape
            offset += array.size
        flat.append(np.concatenate([np.ravel(a) for a in pieces.values()]).astype(dtype))
    cst_f, cst_i = flat
    o_h, o_b = layout[kn.FL_HINTS, 0], layout[kn.FL_BOUND_REF, 0]
    return FlatTrain(cst_f=cst_f, cst_i=cst_i, layout=layout,
                     chain_set=np.ascontiguousarray(packed.chain_set),
                     hints=cst_i[o_h:o_h + hint_i.size],
                     bound_ref=cst_f[o_b:o_b + bound_ref.size].reshape(bound_ref.shape))
