"""Scenario files (``scenarios/*.toml``): consist, route, start state, driving schedule.

Layout::

    [meta]       name, source, description
    [scenario]   route (a route name or path, see trainsim3d.track.load_route),
                 start_km or start_m (lead vehicle's centre), start_speed_kmh, duration_s,
                 output_interval_s, grade_sampling ("length_average" | "centre"), dt_s
    [brakes]     system ("ecp" | "pneumatic"), service_propagation_mps,
                 emergency_propagation_mps, full_service_reduction_kpa, initiation
                 ("front" | "locomotives": radio DP venting), remote_delay_s
    [[consist]]  vehicle (name in vehicles/ or path), count, traction_group
    [[driving]]  at_s or at_km; notch (every group) or notches = [g1, g2, ...];
                 air_brake = "release" | "service" | "emergency" | a fraction 0..1;
                 brake_pipe_reduction_kpa (service level from the reduction)
    [[faults]]   vehicle (1-based), from_s/to_s and/or from_km/to_km: a locomotive that gives
                 no traction or dynamic brake in that interval
    [window]     kept for the 3-D stages (read there)
    [track3d]    settings of 3-D runs (trainsim3d.params.track3d); read when fidelity = "3d"

``[scenario] fidelity`` is ``"1d"`` (default: the longitudinal pass) or ``"3d"`` (every vehicle
of the consist as a 3-D multibody model, for one to a few vehicles).

Paths are relative to the scenario file, then to the repository root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from trainsim3d.errors import InputError
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import BrakeSystem, TrainModel, Zone, build_connections
from trainsim3d.longitudinal.profile import profile_from_alignment, profile_from_gis
from trainsim3d.params.schema import Field, check_table, read_toml, repo_data_dir
from trainsim3d.params.track3d import Track3dSettings, track3d_from_table
from trainsim3d.params.vehicles import load_vehicle

SECTIONS = ("meta", "scenario", "brakes", "consist", "driving", "faults", "window", "output",
            "track3d")
META = (Field("name", "str"), Field("source", "str", required=False, default=""),
        Field("description", "str", required=False, default=""))
FIDELITIES = ("1d", "3d")
"""Built fidelities; \"mixed\" (1-D train with a 3-D window) is not built yet."""
SCENARIO = (
    Field("route", "str"),
    Field("start_km", required=False, default=None, dimension="length", unit="km"),
    Field("start_m", required=False, default=None, dimension="length", unit="m"),
    Field("start_speed_kmh", min=0.0, max=400.0, dimension="speed", unit="km/h"),
    Field("duration_s", min=0.0, max=1e6, min_inclusive=False, dimension="time", unit="s"),
    Field("output_interval_s", required=False, default=0.5, min=1e-3, max=60.0,
          dimension="time", unit="s"),
    Field("grade_sampling", "str", required=False, default="length_average",
          choices=("length_average", "centre")),
    Field("dt_s", required=False, default=None, min=1e-5, max=0.05, dimension="time", unit="s"),
    Field("fidelity", "str", required=False, default="1d", choices=FIDELITIES),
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
          Field("from_s", required=False, default=None, min=0.0), Field("to_s", required=False,
                                                                        default=None, min=0.0),
          Field("from_km", required=False, default=None), Field("to_km", required=False,
                                                                default=None))
DEFAULT_SERVICE_PROPAGATION_MPS = 150.0   # REFERENCES section 5 [recalled]
DEFAULT_EMERGENCY_PROPAGATION_MPS = 280.0  # seeds/000 section 2.1


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the train model, its controls and the run settings."""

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
    track3d: Track3dSettings | None = None


def resolve_path(value: str, base: Path) -> Path:
    """A data path relative to the scenario file, else to the repository root."""
    candidate = (base.parent / value)
    if candidate.exists():
        return candidate
    return repo_data_dir(".") / value


def find_scenario_file(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    candidate = repo_data_dir("scenarios") / f"{name_or_path}.toml"
    if candidate.is_file():
        return candidate
    names = sorted(p.stem for p in repo_data_dir("scenarios").glob("*.toml"))
    from trainsim3d.errors import closest_name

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


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and check a scenario file; every error names the file and key."""
    path = find_scenario_file(name_or_path)
    raw = read_toml(path)
    where = str(path)
    for key in raw:
        if key not in SECTIONS:
            from trainsim3d.errors import closest_name

            raise InputError(f"{where}: unknown section [{key}]{closest_name(key, SECTIONS)}; "
                             f"valid: {', '.join(SECTIONS)}")
    for key in ("meta", "scenario", "consist"):
        if key not in raw:
            raise InputError(f"{where}: missing section [{key}]")
    meta = check_table(raw["meta"], META, where=f"{where} [meta]")
    if isinstance(raw["scenario"], dict) and raw["scenario"].get("fidelity") == "mixed":
        raise InputError(f"{where} [scenario] fidelity: 'mixed' (a 1-D train with a 3-D window) "
                         "is not built yet; valid: " + ", ".join(FIDELITIES))
    sc = check_table(raw["scenario"], SCENARIO, where=f"{where} [scenario]")
    track3d = None
    if sc["fidelity"] == "3d":
        track3d = track3d_from_table(raw.get("track3d"), where=f"{where} [track3d]")
    elif "track3d" in raw:
        raise InputError(f"{where}: [track3d] is read only by 3-D runs; set [scenario] "
                         "fidelity = '3d' or remove the section")
    if (sc["start_km"] is None) == (sc["start_m"] is None):
        raise InputError(f"{where} [scenario]: give exactly one of start_km or start_m")
    start_m = sc["start_m"] if sc["start_m"] is not None else sc["start_km"]
    from trainsim3d.track import load_route

    route_path = resolve_path(sc["route"], path)
    route = load_route(route_path)
    consist_raw = raw["consist"]
    if not isinstance(consist_raw, list) or not consist_raw:
        raise InputError(f"{where}: [[consist]] must list the vehicles front to rear")
    vehicles = []
    cache: dict[str, object] = {}
    for i, entry in enumerate(consist_raw, start=1):
        c = check_table(entry, CONSIST, where=f"{where} [[consist]] #{i}")
        name = c["vehicle"]
        if name not in cache:
            vehicle_ref = name if not name.endswith(".toml") else str(resolve_path(name, path))
            cache[name] = load_vehicle(vehicle_ref)
        spec = cache[name]
        from dataclasses import replace

        for j in range(c["count"]):
            vehicles.append(replace(spec, name=f"{len(vehicles) + 1}:{spec.name}",
                                    traction_group=c["traction_group"]))
    n = len(vehicles)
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
    controls = []
    for i, entry in enumerate(raw.get("driving", []), start=1):
        w = f"{where} [[driving]] #{i}"
        d = check_table(entry, DRIVING, where=w)
        if (d["at_s"] is None) == (d["at_km"] is None):
            raise InputError(f"{w}: give exactly one of at_s or at_km")
        notches = {}
        if d["notch"] is not None and d["notches"] is not None:
            raise InputError(f"{w}: give notch (all groups) or notches (per group), not both")
        groups = sorted({v.traction_group for v in vehicles if v.kind == "locomotive"})
        if d["notch"] is not None:
            notches = {g: d["notch"] for g in groups}
        elif d["notches"] is not None:
            notches = {g + 1: value for g, value in enumerate(d["notches"])}
        brake, emergency_flag = _brake_command(d, w, br["full_service_reduction_kpa"])
        controls.append(ControlEvent(time_s=d["at_s"], position_m=d["at_km"], notches=notches,
                                     brake=brake, emergency=emergency_flag,
                                     label=d["label"] or f"driving #{i}"))
    faults = []
    for i, entry in enumerate(raw.get("faults", []), start=1):
        w = f"{where} [[faults]] #{i}"
        f = check_table(entry, FAULTS, where=w)
        k = f["vehicle"] - 1
        if k >= n or vehicles[k].kind != "locomotive":
            locos = [j + 1 for j, v in enumerate(vehicles) if v.kind == "locomotive"]
            raise InputError(f"{w} vehicle: {f['vehicle']} is not a locomotive; locomotives are "
                             f"{locos}")
        if f["from_s"] is None and f["from_km"] is None:
            raise InputError(f"{w}: give from_s/to_s or from_km/to_km")
        faults.append(Zone(
            vehicle=k,
            from_m=f["from_km"] * 1000.0 if f["from_km"] is not None else math.inf,
            to_m=f["to_km"] * 1000.0 if f["to_km"] is not None else -math.inf,
            t0_s=f["from_s"] if f["from_s"] is not None else math.inf,
            t1_s=f["to_s"] if f["to_s"] is not None else -math.inf))
    train_length = sum(v.length_m for v in vehicles)
    margin = train_length + 10000.0
    if route_path.suffix.lower() == ".csv":
        from trainsim3d.track.gis import read_gis_features

        profile = profile_from_gis(read_gis_features(route_path), margin_m=margin)
    else:
        profile = profile_from_alignment(route, spacing_m=1.0, margin_m=margin)
    model = TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                       profile=profile, brakes=brakes, grade_sampling=sc["grade_sampling"],
                       faults=tuple(faults), name=meta["name"])
    return Scenario(path=path, name=meta["name"], source=meta["source"],
                    description=meta["description"], model=model, controls=tuple(controls),
                    start_position_m=start_m, start_speed_mps=sc["start_speed_kmh"],
                    duration_s=sc["duration_s"], output_interval_s=sc["output_interval_s"],
                    dt_s=sc["dt_s"], route_path=route_path, route=route,
                    window=dict(raw.get("window", {})), raw=raw, fidelity=sc["fidelity"],
                    track3d=track3d)
