"""Scenario files (``scenarios/*.toml``) composed into a run: consist, route, driving, 1-D model.

One entry point for the command line, the examples and the tests:

- :func:`load_scenario` reads and checks a file (with dotted-key ``overrides``) into a
  :class:`Scenario`: the train model, its controls, the start state and the run settings;
- :func:`run_scenario` solves it, finds the worst couplers and, with ``output_dir``, writes
  the results folder (CSV time histories, ``longitudinal.npz``, ``worst_couplers.csv``,
  ``summary.json``, ``report.html`` and the PNG plots) into a temporary sibling folder that
  is renamed into place only when complete.

Layout of a scenario file::

    [meta]       name, source, description
    [scenario]   route (a route name such as "slope_minus12_permille" or a path, see
                 trainsim3d.track.load_route),
                 start_km or start_m (lead vehicle's centre), start_speed_kmh, duration_s,
                 output_interval_s, grade_sampling ("length_average" | "centre"), dt_s,
                 fidelity ("1d"; "3d": every vehicle as a 3-D multibody model, run by
                 trainsim3d.run3d; "mixed": the 1-D pass, then the whole train again with a
                 3-D window, run by trainsim3d.run_mixed, the default when [window] is given)
    [brakes]     system ("ecp" | "pneumatic"), service_propagation_mps,
                 emergency_propagation_mps, full_service_reduction_kpa, initiation
                 ("front" | "locomotives": radio DP venting), remote_delay_s
    [[consist]]  vehicle (a name such as "c80" or a path), count, traction_group
    [[driving]]  at_s or at_km; notch (every group) or notches = [g1, g2, ...] (within each
                 locomotive's range, whole unless its handle is continuous, at most one
                 value per traction group);
                 air_brake = "release" | "service" | "emergency" | a fraction 0..1;
                 brake_pipe_reduction_kpa (service level from the reduction); two entries
                 at the same time or kilometre point may not set the same item differently
    [[faults]]   vehicle (1-based), from_s/to_s and/or from_km/to_km: a locomotive that gives
                 no traction or dynamic brake in that interval
    [track3d]    settings of 3-D and mixed runs (trainsim3d.params.track3d)
    [window]     the 3-D window of a mixed run (trainsim3d.mixed.WINDOW_FIELDS; an empty
                 table: the default rule and span)

Names and relative paths are found along the search path of trainsim3d.params.datapath: the
scenario's own folder, then the folders of $TRAINSIM3D_PATH, then the shipped data. The run
must fit on the route: the whole train on it at the start, and the lead vehicle's run at its
start speed within it (a lead that still leaves the route, by accelerating, stops the solve).

Overrides (``load_scenario(..., overrides={...})``, ``trainsim3d run --set KEY=VALUE``) are
dotted keys of the raw tables (:mod:`trainsim3d.params.overrides`): ``scenario.start_speed_kmh``,
``brakes.system``, ``consist.2.count``, ``driving.1.notch`` (1-based entries),
``vehicles.c80.vehicle.mass_kg`` (a key of a vehicle file used by the consist) and
``route.<section>.<key>`` (a key of the route file).
"""

from __future__ import annotations

import json
import math
import platform
import shutil
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from trainsim3d import __version__
from trainsim3d.errors import InputError, TrainsimError, closest_name
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import BrakeSystem, TrainModel, Zone, build_connections
from trainsim3d.longitudinal.profile import route_profile
from trainsim3d.longitudinal.result import LongitudinalResult
from trainsim3d.longitudinal.solver import solve
from trainsim3d.longitudinal.worst import worst_couplers, write_worst_table
from trainsim3d.outputs import check_output_folder, partial_folder, replace_folder
from trainsim3d.params.overrides import apply_overrides, split_overrides
from trainsim3d.params.datapath import data_names, find_data_file
from trainsim3d.params.schema import (Field, check_interval, check_sections, check_table,
                                      read_toml)
from trainsim3d.params.track3d import Track3dSettings, resolve_track3d_paths, track3d_from_table
from trainsim3d.params.vehicles import find_vehicle_file, load_vehicle
from trainsim3d.provenance import git_revision
from trainsim3d.track import load_route

TABLE_SECTIONS = ("meta", "scenario", "brakes", "window", "output", "track3d")
ARRAY_SECTIONS = ("consist", "driving", "faults")
SECTIONS = TABLE_SECTIONS + ARRAY_SECTIONS
OVERRIDE_FILES = ("vehicles", "route")
FIDELITIES = ("1d", "3d", "mixed")
BUILT_FIDELITIES = ("1d", "3d", "mixed")
MAX_START_SPEED_KMH = 400.0
META = (Field("name", "str"), Field("source", "str", required=False, default=""),
        Field("description", "str", required=False, default=""))
SCENARIO = (
    Field("route", "str"),
    Field("start_km", required=False, default=None, dimension="length", unit="km"),
    Field("start_m", required=False, default=None, dimension="length", unit="m"),
    # the 0..400 km/h range is checked in km/h after conversion (see _start_speed_mps)
    Field("start_speed_kmh", dimension="speed", unit="km/h"),
    Field("duration_s", min=0.0, max=1e6, min_inclusive=False, dimension="time", unit="s"),
    Field("output_interval_s", required=False, default=0.5, min=1e-3, max=60.0,
          dimension="time", unit="s"),
    Field("grade_sampling", "str", required=False, default="length_average",
          choices=("length_average", "centre")),
    Field("dt_s", required=False, default=None, min=1e-5, max=0.05, dimension="time", unit="s"),
    Field("fidelity", "str", required=False, default=None, choices=FIDELITIES),
)
BRAKES = (
    Field("system", "str", choices=("ecp", "pneumatic")),
    Field("service_propagation_mps", required=False, default=None, min=10.0, max=400.0,
          dimension="speed", unit="m/s"),
    Field("emergency_propagation_mps", required=False, default=None, min=10.0, max=400.0,
          dimension="speed", unit="m/s"),
    Field("full_service_reduction_kpa", required=False, default=140.0, min=10.0, max=300.0),
    Field("initiation", "str", required=False, default="front", choices=("front", "locomotives")),
    Field("remote_delay_s", required=False, default=0.0, min=0.0, max=60.0, dimension="time",
          unit="s"),
)
CONSIST = (Field("vehicle", "str"), Field("count", "int", required=False, default=1, min=1,
                                          max=1000),
           Field("traction_group", "int", required=False, default=1, min=1, max=9))
DRIVING = (Field("at_s", required=False, default=None, min=0.0, dimension="time", unit="s"),
           Field("at_km", required=False, default=None, dimension="length", unit="km"),
           Field("notch", required=False, default=None, min=-100.0, max=100.0),
           Field("notches", "list", required=False, default=None, min=-100.0, max=100.0),
           Field("air_brake", "any", required=False, default=None),
           Field("brake_pipe_reduction_kpa", required=False, default=None, min=0.0, max=600.0),
           Field("label", "str", required=False, default=""))
FAULTS = (Field("vehicle", "int", min=1),
          Field("from_s", required=False, default=None, min=0.0),
          Field("to_s", required=False, default=None, min=0.0),
          Field("from_km", required=False, default=None),
          Field("to_km", required=False, default=None))
# pneumatic brake-pipe signal speeds: service about 150 m/s (usual range 150-200 m/s),
# emergency 280 m/s (Chou & Xia, Control Engineering Practice 15, 2007, section 2.1)
DEFAULT_SERVICE_PROPAGATION_MPS = 150.0
DEFAULT_EMERGENCY_PROPAGATION_MPS = 280.0
OUTPUT_FILES = ("speeds.csv", "positions.csv", "couplers.csv", "worst_couplers.csv",
                "longitudinal.npz", "summary.json", "report.html")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the train model, its controls and the run settings (SI)."""

    path: Path
    name: str
    source: str
    description: str
    model: TrainModel
    controls: tuple
    start_position_m: float
    start_speed_mps: float
    duration_s: float
    output_interval_s: float
    dt_s: float | None
    route_path: Path
    route: object
    window: dict
    raw: dict
    fidelity: str = "1d"
    overrides: dict = field(default_factory=dict)
    track3d: Track3dSettings | None = None
    vehicle_overrides: dict = field(default_factory=dict)  # consist name -> {file key: value}


@dataclass(frozen=True)
class ScenarioRun:
    """A finished run: the scenario, the 1-D result, the summary (as written to
    ``summary.json``) and the results folder (``None`` when nothing was written). For a
    ``fidelity = "3d"`` run, ``result`` is a :class:`trainsim3d.run3d.Run3dResult` (its
    ``histories``), for a ``"mixed"`` run a :class:`trainsim3d.run_mixed.MixedRun`; then
    ``summary`` is the ``metrics.json`` content and ``worst`` empty."""

    scenario: Scenario
    result: LongitudinalResult | object
    summary: dict
    worst: dict
    output_dir: Path | None = None
    plots: tuple = ()
    wall_s: float = 0.0


def resolve_path(value: str, base: Path) -> Path:
    """A route named (``"slope_minus12_permille"``) or given by path in the scenario file
    *base*, found along the search path of :mod:`trainsim3d.params.datapath` starting in the
    scenario's folder; if none holds it, the path relative to that folder (for the error)."""
    found = find_data_file("track", value, base=base.parent)
    return found if found is not None else base.parent / value


def find_scenario_file(name_or_path: str | Path) -> Path:
    """A scenario file given by path, or by name along the search path (``scenarios/``)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    found = find_data_file("scenarios", path)
    if found is not None:
        return found
    names = data_names("scenarios")
    raise InputError(f"{path}: scenario file not found{closest_name(str(name_or_path), names)};"
                     f" shipped scenarios: {', '.join(names)}")


def _brake_command(entry: dict, where: str, full_reduction_kpa: float):
    value = entry["air_brake"]
    reduction = entry["brake_pipe_reduction_kpa"]
    if value is None and reduction is None:
        return None, False
    if reduction is not None:
        if value not in (None, "service"):
            raise InputError(f"{where}: brake_pipe_reduction_kpa goes with air_brake = 'service'")
        return min(1.0, reduction / full_reduction_kpa), False
    if isinstance(value, str):
        if value == "release":
            return 0.0, False
        if value == "service":
            return 1.0, False
        if value == "emergency":
            return 1.0, True
        raise InputError(f"{where} air_brake: '{value}' is not valid; expected 'release', "
                         "'service', 'emergency' or a fraction in [0, 1]")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise InputError(f"{where} air_brake: expected 'release', 'service', 'emergency' or a "
                         f"fraction in [0, 1], got {value!r}")
    return float(value), False


def _start_speed_mps(value_mps: float, where: str) -> float:
    """The start speed, its range checked in the file's unit (km/h), not in m/s."""
    kmh = value_mps * 3.6
    if not 0.0 <= kmh <= MAX_START_SPEED_KMH * (1 + 1e-12):
        raise InputError(f"{where} start_speed_kmh: {kmh:.6g} km/h is out of range; expected "
                         f"[0, {MAX_START_SPEED_KMH:g}] km/h")
    return value_mps


def vehicle_overrides_by_name(names: list[str], vehicle_overrides: Mapping[str, object], *,
                              where: str) -> dict[str, dict]:
    """``{consist vehicle name: {file key: value}}`` of the ``vehicles.NAME.KEY`` overrides
    (given without ``vehicles.``); NAME is a consist name or its file stem. A NAME the consist
    does not use, or no key after it, is refused naming the override."""
    by_vehicle: dict[str, dict] = {}
    for key, value in vehicle_overrides.items():
        name, _, rest = key.partition(".")
        stems = {n: Path(n).stem for n in names}
        matches = [n for n in names if n == name or stems[n] == name]
        if not matches:
            valid = sorted(set(stems.values()))
            raise InputError(f"{where}: override 'vehicles.{key}': vehicle '{name}' is not in "
                             f"the consist{closest_name(name, valid)}; the consist uses "
                             f"{', '.join(valid)}")
        if not rest:
            raise InputError(f"{where}: override 'vehicles.{key}': name a key of the vehicle "
                             f"file, e.g. vehicles.{name}.vehicle.mass_kg")
        for match in matches:
            by_vehicle.setdefault(match, {})[rest] = value
    return by_vehicle


def _consist(raw: dict, path: Path, where: str, vehicle_overrides: dict) -> list:
    """The vehicles front to rear; vehicle-file overrides go to the files the consist uses."""
    consist_raw = raw["consist"]
    if not isinstance(consist_raw, list) or not consist_raw:
        raise InputError(f"{where}: [[consist]] must list the vehicles front to rear")
    entries = [check_table(entry, CONSIST, where=f"{where} [[consist]] #{i}")
               for i, entry in enumerate(consist_raw, start=1)]
    by_vehicle = vehicle_overrides_by_name([c["vehicle"] for c in entries], vehicle_overrides,
                                           where=where)
    vehicles = []
    cache: dict[str, object] = {}
    for i, c in enumerate(entries, start=1):
        name = c["vehicle"]
        if name not in cache:
            try:
                ref = find_vehicle_file(name, base=path.parent)
            except InputError as exc:
                raise InputError(f"{where} [[consist]] #{i} vehicle: {exc}") from None
            cache[name] = load_vehicle(ref, overrides=by_vehicle.get(name))
        spec = cache[name]
        for _ in range(c["count"]):
            vehicles.append(replace(spec, name=f"{len(vehicles) + 1}:{spec.name}",
                                    traction_group=c["traction_group"]))
    return vehicles


def _notches(d: dict, w: str, vehicles: list) -> dict:
    """Notch per traction group of a [[driving]] entry, checked against the locomotives."""
    if d["notch"] is not None and d["notches"] is not None:
        raise InputError(f"{w}: give notch (all groups) or notches (per group), not both")
    groups = sorted({v.traction_group for v in vehicles if v.kind == "locomotive"})
    if d["notch"] is None and d["notches"] is None:
        return {}
    if not groups:
        raise InputError(f"{w}: sets a notch but the train has no locomotive")
    if d["notch"] is not None:
        notches = {g: d["notch"] for g in groups}
    else:
        if len(d["notches"]) > len(groups):
            raise InputError(f"{w} notches: {len(d['notches'])} values for "
                             f"{len(groups)} traction group(s) {groups}")
        notches = {g: value for g, value in zip(groups, d["notches"])}
    for group, notch in notches.items():
        for v in vehicles:
            if v.kind != "locomotive" or v.traction_group != group:
                continue
            if notch != int(notch) and not v.traction.continuous_notch:
                raise InputError(f"{w}: notch {notch:g} of traction group {group} is not a "
                                 f"whole notch; locomotive {v.name} has a notch controller "
                                 f"(whole notches -{v.traction.notches}..{v.traction.notches})")
            if abs(notch) > v.traction.notches:
                raise InputError(f"{w}: notch {notch:g} of traction group {group} is beyond "
                                 f"locomotive {v.name}'s {v.traction.notches} notches "
                                 f"(valid -{v.traction.notches}..{v.traction.notches})")
    return notches


def _controls(raw: dict, where: str, vehicles: list, full_reduction_kpa: float) -> tuple:
    controls = []
    seen: dict[tuple, tuple[int, object]] = {}  # (trigger kind, value, item) -> (entry, value)
    driving = raw.get("driving", [])
    if not isinstance(driving, list):
        raise InputError(f"{where}: [[driving]] must be an array of tables")
    for i, entry in enumerate(driving, start=1):
        w = f"{where} [[driving]] #{i}"
        d = check_table(entry, DRIVING, where=w)
        if (d["at_s"] is None) == (d["at_km"] is None):
            raise InputError(f"{w}: give exactly one of at_s or at_km")
        notches = _notches(d, w, vehicles)
        brake, emergency = _brake_command(d, w, full_reduction_kpa)
        trigger = ("at_s", d["at_s"]) if d["at_s"] is not None else ("at_km", d["at_km"])
        items = [(f"notch of traction group {g}", n) for g, n in notches.items()]
        if brake is not None:
            items.append(("air brake", (brake, emergency)))
        for item, value in items:
            other = seen.get((*trigger, item))
            if other is not None and other[1] != value:
                shown = trigger[1] / 1000.0 if trigger[0] == "at_km" else trigger[1]
                raise InputError(f"{w}: sets the {item} at {trigger[0]} = {shown:g} differently"
                                 f" from [[driving]] #{other[0]}; give one value per item and "
                                 "moment")
            seen[(*trigger, item)] = (i, value)
        controls.append(ControlEvent(time_s=d["at_s"], position_m=d["at_km"], notches=notches,
                                     brake=brake, emergency=emergency,
                                     label=d["label"] or f"driving #{i}"))
    return tuple(controls)


def _faults(raw: dict, where: str, vehicles: list) -> tuple:
    faults = []
    for i, entry in enumerate(raw.get("faults", []), start=1):
        w = f"{where} [[faults]] #{i}"
        f = check_table(entry, FAULTS, where=w)
        k = f["vehicle"] - 1
        if k >= len(vehicles) or vehicles[k].kind != "locomotive":
            locos = [j + 1 for j, v in enumerate(vehicles) if v.kind == "locomotive"]
            raise InputError(f"{w} vehicle: {f['vehicle']} is not a locomotive; locomotives are "
                             f"{locos}")
        if f["from_s"] is None and f["from_km"] is None:
            raise InputError(f"{w}: give from_s/to_s or from_km/to_km")
        check_interval(f, "from_s", "to_s", where=w, unit="s")
        check_interval(f, "from_km", "to_km", where=w, unit="km")
        faults.append(Zone(
            vehicle=k,
            from_m=f["from_km"] * 1000.0 if f["from_km"] is not None else math.inf,
            to_m=f["to_km"] * 1000.0 if f["to_km"] is not None else -math.inf,
            t0_s=f["from_s"] if f["from_s"] is not None else math.inf,
            t1_s=f["to_s"] if f["to_s"] is not None else -math.inf))
    return tuple(faults)


def _check_on_route(route, *, start_m: float, train_length_m: float, speed_mps: float,
                    duration_s: float, where: str) -> None:
    """Refuse a start off the route, a train hanging off its start, or a route shorter than
    the lead vehicle's run at its start speed."""
    lo, hi = route.start_m, route.end_m
    if not lo <= start_m <= hi:
        raise InputError(f"{where} start: km {start_m / 1e3:.3f} is outside the route "
                         f"'{route.name}' (km {lo / 1e3:.3f} to {hi / 1e3:.3f})")
    tail_m = start_m - train_length_m
    if tail_m < lo - 1e-6:
        raise InputError(f"{where} start: the {train_length_m:.0f} m train would reach back to "
                         f"km {tail_m / 1e3:.3f}, before the route's start at km {lo / 1e3:.3f};"
                         f" start at km {(lo + train_length_m) / 1e3:.3f} or later")
    run_m = speed_mps * duration_s
    if start_m + run_m > hi:
        raise InputError(f"{where}: at its start speed the lead vehicle runs {run_m:.0f} m in "
                         f"{duration_s:g} s, from km {start_m / 1e3:.3f} past the route's end at "
                         f"km {hi / 1e3:.3f}; the route is shorter than the run")


def load_scenario(path_or_name: str | Path, *,
                  overrides: Mapping[str, object] | None = None) -> Scenario:
    """Read and check a scenario file; every error names the file and the key or entry.

    *overrides* maps dotted keys to values set in the raw tables before validation (see the
    module docstring); an unknown key is refused with the closest valid name.
    """
    path = find_scenario_file(path_or_name)
    where = str(path)
    groups = split_overrides(overrides, prefixes=OVERRIDE_FILES, where=where, sections=SECTIONS)
    raw = apply_overrides(read_toml(path), groups[""], where=where)
    check_sections(raw, where=where, tables=TABLE_SECTIONS, arrays=ARRAY_SECTIONS,
                   required=("meta", "scenario", "consist"))
    meta = check_table(raw["meta"], META, where=f"{where} [meta]")
    sc = check_table(raw["scenario"], SCENARIO, where=f"{where} [scenario]")
    if sc["fidelity"] is None:
        sc["fidelity"] = "mixed" if "window" in raw else "1d"
    if sc["fidelity"] not in BUILT_FIDELITIES:
        raise InputError(f"{where} [scenario] fidelity: '{sc['fidelity']}' is not built yet "
                         f"(needs the multibody stage); available: {', '.join(BUILT_FIDELITIES)}")
    track3d = None
    if sc["fidelity"] in ("3d", "mixed"):
        track3d = resolve_track3d_paths(
            track3d_from_table(raw.get("track3d"), where=f"{where} [track3d]"),
            resolver=lambda value: str(resolve_path(value, path)))
    elif "track3d" in raw:
        raise InputError(f"{where}: [track3d] is read only by 3-D and mixed runs; set "
                         "[scenario] fidelity = '3d' or 'mixed', or remove the section")
    if "window" in raw and sc["fidelity"] != "mixed":
        raise InputError(f"{where}: [window] is read only by mixed runs; set [scenario] "
                         "fidelity = 'mixed' (the default with a [window]) or remove the section")
    if (sc["start_km"] is None) == (sc["start_m"] is None):
        raise InputError(f"{where} [scenario]: give exactly one of start_km or start_m")
    start_m = sc["start_m"] if sc["start_m"] is not None else sc["start_km"]
    start_speed = _start_speed_mps(sc["start_speed_kmh"], f"{where} [scenario]")
    route_path = resolve_path(sc["route"], path)
    route = load_route(route_path, overrides=groups["route"])
    vehicles = _consist(raw, path, where, groups["vehicles"])
    by_vehicle = vehicle_overrides_by_name([e["vehicle"] for e in raw["consist"]],
                                           groups["vehicles"], where=where)
    br = check_table(raw.get("brakes", {"system": "pneumatic"}), BRAKES, where=f"{where} [brakes]")
    if br["system"] == "pneumatic":
        service = br["service_propagation_mps"] or DEFAULT_SERVICE_PROPAGATION_MPS
        emergency = br["emergency_propagation_mps"] or DEFAULT_EMERGENCY_PROPAGATION_MPS
    else:
        service = br["service_propagation_mps"] or math.inf
        emergency = br["emergency_propagation_mps"] or math.inf
    brakes = BrakeSystem(system=br["system"], service_speed_mps=service,
                         emergency_speed_mps=emergency, initiation=br["initiation"],
                         remote_delay_s=br["remote_delay_s"])
    controls = _controls(raw, where, vehicles, br["full_service_reduction_kpa"])
    faults = _faults(raw, where, vehicles)
    train_length = sum(v.length_m for v in vehicles)
    _check_on_route(route, start_m=start_m, train_length_m=train_length, speed_mps=start_speed,
                    duration_s=sc["duration_s"], where=f"{where} [scenario]")
    # one track per scenario: the 1-D profile is sampled from the same Alignment the 3-D
    # stages use (for a GIS route too: its clothoids and vertical curves, not the raw steps)
    profile = route_profile(route, train_length_m=train_length)
    model = TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                       profile=profile, brakes=brakes, grade_sampling=sc["grade_sampling"],
                       faults=faults, name=meta["name"])
    return Scenario(path=path, name=meta["name"], source=meta["source"],
                    description=meta["description"], model=model, controls=controls,
                    start_position_m=start_m, start_speed_mps=start_speed,
                    duration_s=sc["duration_s"], output_interval_s=sc["output_interval_s"],
                    dt_s=sc["dt_s"], route_path=route_path, route=route,
                    window=dict(raw.get("window", {})), raw=raw, fidelity=sc["fidelity"],
                    overrides=dict(overrides or {}), track3d=track3d,
                    vehicle_overrides=by_vehicle)


# ---- running and the results folder ------------------------------------------------------

def _extreme_kn(extreme) -> float | None:
    return None if extreme is None else extreme.force_n / 1e3


def _sampled_kn(result: LongitudinalResult, pick) -> float | None:
    """Largest tension (``np.max``) or compression (``np.min``) over the output samples."""
    forces = result.coupler_force_n
    return None if forces.size == 0 else float(pick(forces)) / 1e3


def build_summary(scenario: Scenario, result: LongitudinalResult, worst: dict, *,
                  wall_s: float, plots: tuple = ()) -> dict:
    """The JSON-able summary of a run (what ``summary.json`` holds)."""
    lead_end = float(result.position_m[-1, 0])
    t, c = worst["tension"], worst["compression"]
    return {
        "scenario": scenario.name, "scenario_file": str(scenario.path),
        "source": scenario.source, "route": str(scenario.route_path),
        "fidelity": scenario.fidelity, "overrides": scenario.overrides,
        "vehicles": scenario.model.n_vehicles,
        "train_mass_t": scenario.model.total_mass_kg / 1000.0,
        "train_length_m": scenario.model.length_m,
        "duration_s": scenario.duration_s, "simulated_s": float(result.t_s[-1]),
        "dt_s": result.dt_s, "steps": result.steps, "wall_s": wall_s,
        "max_tension_kN": _extreme_kn(t), "max_compression_kN": _extreme_kn(c),
        "sampled_max_tension_kN": _sampled_kn(result, np.max),
        "sampled_max_compression_kN": _sampled_kn(result, np.min),
        "worst_tension_coupler": t.coupler if t else None,
        "worst_compression_coupler": c.coupler if c else None,
        "final_speed_kmh": float(result.speed_mps[-1, 0] * 3.6),
        "final_lead_speed_kmh": float(result.speed_mps[-1, 0] * 3.6),
        "lead_distance_m": lead_end - scenario.start_position_m,
        "lead_left_route": bool(lead_end > scenario.route.end_m),
        "extremes_from": "every solver step",
        "worst_tension": t.as_dict() if t else None,
        "worst_compression": c.as_dict() if c else None,
        "top_couplers": worst["ranking"][:10],
        "energy_j": result.energy_j,
        "outputs": [*OUTPUT_FILES, *[Path(p).name for p in plots]],
        "provenance": {"trainsim3d": __version__, "git": git_revision(),
                       "python": platform.python_version(), "settings": result.settings,
                       "inputs": scenario.raw},
    }


def _write_results(run_dir: Path, scenario: Scenario, result: LongitudinalResult, worst: dict,
                   *, wall_s: float, plots: bool) -> tuple[dict, tuple]:
    result.write_csv(run_dir)
    result.save_npz(run_dir / "longitudinal.npz")
    write_worst_table(worst, run_dir / "worst_couplers.csv")
    pngs: tuple = ()
    if plots:
        # (reporting is above this module in the layering; imported only to write a folder)
        from trainsim3d.report.longitudinal_plots import plot_longitudinal

        pngs = tuple(str(p) for p in plot_longitudinal(result, worst, run_dir,
                                                       title=scenario.name))
    summary = build_summary(scenario, result, worst, wall_s=wall_s, plots=pngs)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    from trainsim3d.report.run_report import write_run_report

    write_run_report(summary, list(pngs), run_dir)
    return summary, pngs


def _scenario_of(scenario_or_path, overrides) -> Scenario:
    if isinstance(scenario_or_path, Scenario):
        if not overrides:
            return scenario_or_path
        return load_scenario(scenario_or_path.path,
                             overrides={**scenario_or_path.overrides, **dict(overrides)})
    return load_scenario(scenario_or_path, overrides=overrides)


RESULT_MARKERS = ("summary.json", "metrics.json")
"""Files that mark a folder as a previous run's results (1-D runs write ``summary.json``, 3-D
and mixed runs ``metrics.json``): :func:`run_scenario` replaces such a folder, never another."""


def run_scenario(scenario_or_path: Scenario | str | Path, *,
                 overrides: Mapping[str, object] | None = None,
                 output_dir: str | Path | None = None, progress: bool = False,
                 plots: bool = True) -> ScenarioRun:
    """Solve a scenario (a :class:`Scenario` or a file name/path), find its worst couplers and,
    with *output_dir*, write the results folder.

    The folder is checked for writing before the solve; the run is written into a temporary
    sibling folder that replaces *output_dir* only when complete, so a failed run leaves a
    previous run's folder as it was (and the error says so). With a :class:`Scenario` and
    *overrides*, the scenario is read again from its file with both sets of overrides.
    """
    try:
        scenario = _scenario_of(scenario_or_path, overrides)
    except TrainsimError as exc:
        if output_dir is not None and Path(output_dir).is_dir():
            raise type(exc)(f"{exc}; {output_dir} still holds the previous run") from None
        raise
    if output_dir is not None:
        # before any solving, in every branch: a 3-D or mixed run is minutes of work
        check_output_folder(output_dir, option="output folder", marker=RESULT_MARKERS)
    if scenario.fidelity == "3d":
        from trainsim3d.run3d import run_3d

        done = run_3d(scenario, output_dir=output_dir, progress=progress, plots=plots)
        return ScenarioRun(scenario=scenario, result=done, summary=done.metrics, worst={},
                           output_dir=done.output_dir, wall_s=done.metrics["wall_s"])
    if scenario.fidelity == "mixed":
        from trainsim3d.run_mixed import run_mixed_scenario

        done = run_mixed_scenario(scenario, output_dir=output_dir, progress=progress,
                                  plots=plots)
        return ScenarioRun(scenario=scenario, result=done, summary=done.metrics, worst={},
                           output_dir=done.output_dir, wall_s=done.metrics["wall_s"])
    temporary = None
    if output_dir is not None:
        temporary = partial_folder(output_dir, option="output folder")
    try:
        started = time.perf_counter()
        result = solve(scenario.model, scenario.controls, duration_s=scenario.duration_s,
                       start_position_m=scenario.start_position_m,
                       start_speed_mps=scenario.start_speed_mps, dt_s=scenario.dt_s,
                       output_interval_s=scenario.output_interval_s, progress=progress,
                       route_end_m=scenario.route.end_m)
        wall = time.perf_counter() - started
        worst = worst_couplers(result)
        if temporary is None:
            return ScenarioRun(scenario=scenario, result=result,
                               summary=build_summary(scenario, result, worst, wall_s=wall),
                               worst=worst, wall_s=wall)
        summary, pngs = _write_results(temporary, scenario, result, worst, wall_s=wall,
                                       plots=plots)
        out = replace_folder(temporary, output_dir)
    except BaseException as exc:
        if temporary is None:
            raise
        shutil.rmtree(temporary, ignore_errors=True)
        previous = Path(output_dir)
        note = (f"; {previous} still holds the previous run" if previous.is_dir()
                else f"; nothing was written to {previous}")
        if isinstance(exc, TrainsimError):
            raise type(exc)(f"{exc}{note}") from None
        if isinstance(exc, OSError):
            raise InputError(f"{previous}: writing the results failed: "
                             f"{exc.strerror or exc}{note}") from None
        raise
    return ScenarioRun(scenario=scenario, result=result, summary=summary, worst=worst,
                       output_dir=out, plots=tuple(str(out / Path(p).name) for p in pngs),
                       wall_s=wall)
