"""Simulate a measured-run package with exactly the model it declares (plus extensions).

The declared ("nominal") model is the one of ``docs/measured-run-format.md``; a list of
:class:`Extension` (the causes a diagnosis can name) changes it, for example
``Extension("input_offset", {"offset_km": 1.5})``; their registry entries
(:mod:`trainsim3d.validation.registry`) say how each changes the model (:class:`ModelChanges`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import (BrakeSpec, BrakeSystem, TractionSpec, TrainModel,
                                           VehicleSpec, Zone, build_connections,
                                           linear_slack_row)
from trainsim3d.longitudinal.profile import route_profile
from trainsim3d.longitudinal.result import LongitudinalResult
from trainsim3d.longitudinal.solver import Restart, solve, stable_step_s
from trainsim3d.units import G_MPS2, mps_to_kmh
from trainsim3d.validation.package import MeasuredRun

BRAKE_SPEED_REGULARISATION_MPS = 0.3  # declared model: b F_max min(1, v / 0.3 m/s)
# the solver keeps six (samples x vehicles) arrays of float64 (positions, speeds, coupler
# forces, traction, brake fraction and force); a replay needing more than this is refused
# before it allocates them (the record's sampling or span is then not a trial run's)
OUTPUT_ARRAYS = 6
MAX_OUTPUT_BYTES = 2e9
# a run kept to restart others from saves its state every this many seconds of record
CHECKPOINT_EVERY_S = 10.0
# a zone counts as possibly entered once a vehicle it acts on comes within this distance
# (besides its largest speed times one output interval: the positions between samples)
RESTART_MARGIN_M = 10.0


@dataclass
class ModelChanges:
    """What the extensions change in the declared model (the neutral values change nothing):
    scales of the coupler damping, the Davis c0 and cv terms and the wagon masses, the
    control-log offset, the brake command's propagation speed, and zones (lists of
    ``(vehicle index, from_km, to_km)`` without traction, ``(mu, from_km, to_km)`` of
    adhesion caps)."""

    offset_km: float = 0.0
    damping_scale: float = 1.0
    resistance_scale: float = 1.0
    mass_scale: float = 1.0
    faults: list = field(default_factory=list)
    propagation_speed_mps: float = math.inf
    adhesion: list = field(default_factory=list)


def model_changes(run: MeasuredRun, extensions=()) -> ModelChanges:
    """The changes of the declared model that *extensions* make, applied in order (each
    extension's registry entry says how: ``Extension.apply``)."""
    changes = ModelChanges()
    for ext in extensions:
        ext.apply(changes, run)
    return changes


def build_replay_model(run: MeasuredRun, extensions=(), *,
                       changes: ModelChanges | None = None
                       ) -> tuple[TrainModel, list[ControlEvent]]:
    """Declared model of the package (with *extensions*, or with *changes* made already)
    and its control events."""
    knobs = model_changes(run, extensions) if changes is None else changes
    type_names = run.vehicle_type_names()
    groups = run.traction_groups()
    total_mass = 0.0
    masses = []
    for name in type_names:
        vt = run.vehicle_types[name]
        scale = knobs.mass_scale if vt["kind"] == "wagon" else 1.0
        masses.append(vt["mass_kg"] * scale)
    total_mass = float(sum(masses))
    vehicles = []
    for i, name in enumerate(type_names):
        vt = run.vehicle_types[name]
        m = masses[i]
        if run.aerodynamic == "lead_vehicle_total_mass":
            c_aero = vt["davis_ca_Ns2_per_m2_kg"] * total_mass if i == 0 else 0.0
        elif run.aerodynamic == "per_vehicle":
            c_aero = vt["davis_ca_Ns2_per_m2_kg"] * m
        else:
            c_aero = 0.0
        if run.curve_resistance == "600_over_R":
            curve_k = 0.6 * m * G_MPS2
        elif run.curve_resistance == "chou_xia":
            curve_k = 0.004 * 0.5 * vt["wheelbase_m"] * m
        else:
            curve_k = 0.0
        traction = None
        if vt["kind"] == "locomotive":
            traction = TractionSpec(
                notches=vt["notches"], law="power_limited", max_force_n=vt["max_traction_N"],
                max_power_w=vt["max_traction_power_W"],
                max_dynamic_brake_n=vt["max_dynamic_brake_N"],
                max_dynamic_brake_power_w=vt["max_dynamic_brake_power_W"])
        row = linear_slack_row(stiffness_n_per_m=vt["coupler_stiffness_N_per_m"],
                               damping_ns_per_m=vt["coupler_damping_Ns_per_m"]
                               * knobs.damping_scale,
                               slack_m=vt["coupler_slack_m"])
        fill = run.full_application_s
        vehicles.append(VehicleSpec(
            name=f"{i + 1}:{name}", kind=vt["kind"], mass_kg=m, length_m=vt["length_m"],
            resistance_a_n=vt["davis_c0_N_per_kg"] * knobs.resistance_scale * m,
            resistance_b_ns_per_m=vt["davis_cv_Ns_per_m_kg"] * knobs.resistance_scale * m,
            resistance_c_ns2_per_m2=c_aero, curve_resistance_k_n_m=curve_k,
            coupler_params=row, coupler_model="linear_slack",
            brake=BrakeSpec(law="fixed_force", max_force_n=vt["max_air_brake_N"],
                            fill_time_s=fill, emergency_fill_time_s=fill, release_time_s=fill),
            traction=traction, traction_group=groups[i], wheelbase_m=vt["wheelbase_m"]))
    if run.brake_system == "pneumatic":
        speed = min(knobs.propagation_speed_mps, run.propagation_speed_mps)
    else:
        speed = knobs.propagation_speed_mps
    brakes = BrakeSystem(system=run.brake_system, service_speed_mps=speed,
                         emergency_speed_mps=speed,
                         speed_regularisation_mps=BRAKE_SPEED_REGULARISATION_MPS)
    faults = tuple(Zone(vehicle=v, from_m=a * 1000.0, to_m=b * 1000.0)
                   for v, a, b in knobs.faults)
    zones = []
    for mu, a, b in knobs.adhesion:
        for i, veh in enumerate(vehicles):
            if veh.kind == "locomotive":
                zones.append(Zone(vehicle=i, from_m=a * 1000.0, to_m=b * 1000.0, value=mu))
    # one track per run: the profile of the run's one Alignment (as a scenario's)
    profile = route_profile(run.route, train_length_m=sum(v.length_m for v in vehicles))
    model = TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                       profile=profile, brakes=brakes,
                       grade_sampling="centre", faults=faults, adhesion_zones=tuple(zones),
                       name=run.name)
    c = run.controls
    lines = c.get("line", np.arange(2, len(c["position_m"]) + 2))
    events = []
    for k in range(len(c["position_m"])):
        events.append(ControlEvent(
            position_m=c["position_m"][k] - knobs.offset_km * 1000.0,
            notches={1: float(c["trac1_notch"][k]), 2: float(c["trac2_notch"][k])},
            brake=float(c["brake"][k]), label=f"controls.csv row {int(lines[k])}"))
    return model, events


@dataclass(frozen=True)
class ReplayResult:
    """Simulated values at the recorded times."""

    time_s: np.ndarray
    distance_km: np.ndarray
    speed_kmh: np.ndarray
    coupler_a_kn: np.ndarray
    brake_fraction: np.ndarray
    simulations: int = 1
    # per locomotive (columns in train order): traction minus dynamic brake (N) and the
    # kilometre point of its centre, at the recorded times (used to locate zone causes)
    locomotive_force_n: np.ndarray | None = None
    locomotive_km: np.ndarray | None = None
    # every coupler's force (kN, columns front to rear) at the recorded times, only when
    # asked for (``replay(..., all_couplers=True)``: what a second instrumented coupler sees)
    coupler_forces_kn: np.ndarray | None = None
    # the run kept to restart others from (replay(..., keep_checkpoints=True))
    restart_base: RestartBase | None = field(default=None, repr=False, compare=False)
    restarted_at_s: float = 0.0  # record time this run was restarted from (0: from the start)

    def columns(self) -> dict:
        return {"time_s": self.time_s, "distance_km": self.distance_km,
                "speed_kmh": self.speed_kmh, "coupler_A_kN": self.coupler_a_kn}

    def write_csv(self, path) -> None:
        data = np.column_stack([self.time_s, self.distance_km, self.speed_kmh, self.coupler_a_kn])
        np.savetxt(path, data, delimiter=",", header="time_s,distance_km,speed_kmh,coupler_A_kN",
                   comments="", fmt=["%.2f", "%.6f", "%.4f", "%.3f"])


@dataclass(frozen=True, eq=False)
class RestartBase:
    """A replay kept to restart others from: its model changes, step, end time, locomotives
    and the solver's result with the states saved every ``CHECKPOINT_EVERY_S``."""

    changes: ModelChanges
    dt_s: float
    t_end_s: float
    locomotives: tuple
    result: LongitudinalResult


def _new_zones(base: ModelChanges, changes: ModelChanges, locomotives) -> list | None:
    """The zones *changes* adds to *base* as ``(vehicle indices, from_m)``, when that is all
    it changes (else None): only then is the run of *changes* the run of *base* until a
    vehicle of a new zone reaches its start (the 1-D kernel applies a fault or an adhesion
    cap to vehicle i only while ``from_m <= x_i <= to_m``)."""
    for name in ("offset_km", "damping_scale", "resistance_scale", "mass_scale",
                 "propagation_speed_mps"):
        if getattr(base, name) != getattr(changes, name):
            return None
    nf, na = len(base.faults), len(base.adhesion)
    if changes.faults[:nf] != base.faults or changes.adhesion[:na] != base.adhesion:
        return None
    zones = [((int(v),), a * 1000.0) for v, a, _ in changes.faults[nf:]]
    zones += [(tuple(locomotives), a * 1000.0) for _, a, _ in changes.adhesion[na:]]
    return zones


def restart_sample(base: RestartBase, zones) -> int:
    """Latest saved sample of *base* before which no vehicle of *zones* (``(vehicle indices,
    from_m)``) can have reached its zone: every step up to it saw those vehicles more than
    ``RESTART_MARGIN_M`` plus their largest speed times one output interval short of the
    zone's start (0 when none, or no zones)."""
    res = base.result
    if not zones or not res.checkpoints:
        return 0
    interval = float(res.settings["output_interval_s"])
    safe = np.ones(res.t_s.shape[0], dtype=bool)
    for vehicles, from_m in zones:
        cols = list(vehicles)
        reach = np.maximum.accumulate(np.max(res.position_m[:, cols], axis=1)) \
            + np.maximum.accumulate(np.max(np.abs(res.speed_mps[:, cols]), axis=1)) * interval
        safe &= reach + RESTART_MARGIN_M < from_m
    # sample j is safe when every sample up to j + 1 is (the steps into sample j + 1 are
    # recomputed, the ones before it are not)
    ok = np.logical_and.accumulate(np.concatenate([safe[1:], [False]]))
    usable = [j for j in res.checkpoints if j < ok.size and ok[j]]
    return max(usable, default=0)


def replay(run: MeasuredRun, extensions=(), *, dt_s: float | None = None,
           until_s: float | None = None, all_couplers: bool = False,
           keep_checkpoints: bool = False, restart_from=()) -> ReplayResult:
    """Simulate the package (declared model + *extensions*) at its recorded times
    (``all_couplers``: every coupler's force too, not only the instrumented one's).

    ``keep_checkpoints``: keep the run (``result.restart_base``) for others to restart from.
    ``restart_from``: replays kept so; if *extensions* only add fault or adhesion zones to
    one of them (same step and end), the run starts from that one's latest saved state
    before a vehicle can reach a new zone (:func:`restart_sample`), which gives the run from
    t = 0 exactly (:class:`trainsim3d.longitudinal.solver.Restart`)."""
    model, events = build_replay_model(run, extensions)
    t_rec = run.recorded["time_s"]
    t_end = float(t_rec[-1] if until_s is None else min(until_s, t_rec[-1]))
    interval = min(float(np.min(np.diff(t_rec))) if len(t_rec) > 1 else 1.0, 1.0)
    # a whole number of steps per output interval, so that the samples fall on the recorded
    # times: interpolating between samples would smear the slack-action oscillations
    dt = stable_step_s(model) if dt_s is None else float(dt_s)
    if not dt > 0:
        raise InputError(f"time step must be > 0 s, got {dt_s!r}")
    dt = interval / math.ceil(interval / dt - 1e-9)
    samples = math.floor(max(t_end - t_rec[0], interval) / interval) + 1
    need = samples * model.n_vehicles * 8.0 * OUTPUT_ARRAYS
    if need > MAX_OUTPUT_BYTES:
        raise InputError(f"{run.path / 'recorded.csv'}: replaying {model.n_vehicles} vehicles "
                         f"at the record's {interval:g} s sampling over {t_end - t_rec[0]:g} s "
                         f"needs {need / 1e9:.3g} GB of results; at most "
                         f"{MAX_OUTPUT_BYTES / 1e9:g} GB (fewer samples, or a shorter record)")
    restart, restarted_at = None, 0.0
    if restart_from:
        changes = model_changes(run, extensions)
        locos = model.locomotive_indices()
        best = 0
        for other in restart_from:
            base = getattr(other, "restart_base", None)
            if base is None or base.dt_s != dt or base.t_end_s != t_end:
                continue
            zones = _new_zones(base.changes, changes, locos)
            j = restart_sample(base, zones) if zones else 0
            if j > best:
                best, restart = j, Restart(base.result, j)
        if restart is not None:
            restarted_at = float(restart.result.t_s[best] + t_rec[0])
    result = solve(model, events, duration_s=max(t_end - t_rec[0], interval),
                   start_position_m=run.start_position_m,
                   start_speed_mps=run.start_speed_mps, dt_s=dt,
                   output_interval_s=interval,
                   checkpoint_every=(max(1, int(round(CHECKPOINT_EVERY_S / interval)))
                                     if keep_checkpoints else 0),
                   restart=restart)
    t_sim = result.t_s + t_rec[0]
    times = t_rec[t_rec <= t_end + 1e-9]
    k = run.coupler_a - 1
    locos = model.locomotive_indices()

    def per_locomotive(values: np.ndarray, scale: float) -> np.ndarray:
        out = np.zeros((len(times), len(locos)))
        for col, i in enumerate(locos):
            out[:, col] = np.interp(times, t_sim, values[:, i]) * scale
        return out

    return ReplayResult(
        time_s=times,
        distance_km=np.interp(times, t_sim, result.position_m[:, 0]) / 1000.0,
        speed_kmh=np.interp(times, t_sim, result.speed_mps[:, 0]) * 3.6,
        coupler_a_kn=np.interp(times, t_sim, result.coupler_force_n[:, k]) / 1000.0,
        brake_fraction=np.interp(times, t_sim, result.brake_fraction[:, 0]),
        locomotive_force_n=per_locomotive(result.traction_n, 1.0),
        locomotive_km=per_locomotive(result.position_m, 1e-3),
        coupler_forces_kn=(np.column_stack([np.interp(times, t_sim, result.coupler_force_n[:, c])
                                            for c in range(result.coupler_force_n.shape[1])])
                           / 1000.0 if all_couplers and result.coupler_force_n.shape[1]
                           else None),
        restart_base=(RestartBase(changes=model_changes(run, extensions), dt_s=dt,
                                  t_end_s=t_end, locomotives=tuple(locos), result=result)
                      if keep_checkpoints else None),
        restarted_at_s=restarted_at)


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def replay_errors(run: MeasuredRun, sim: ReplayResult) -> dict:
    """RMSE of speed (km/h) and instrumented coupler force (kN) against the record."""
    n = len(sim.time_s)
    rec = run.recorded
    return {"speed_rmse_kmh": rmse(sim.speed_kmh, mps_to_kmh(rec["speed_mps"][:n])),
            "coupler_A_rmse_kN": rmse(sim.coupler_a_kn, rec["coupler_A_n"][:n] / 1000.0)}
