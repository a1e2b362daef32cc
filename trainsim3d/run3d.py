"""Run a scenario with ``[scenario] fidelity = "3d"``: every vehicle of the consist in 3-D.

:func:`run_3d` builds the consist with :func:`trainsim3d.mbs.build_consist` from the scenario's
``[[consist]]`` (each vehicle file's ``[mbs]`` section), route, start position and speed and the
``[track3d]`` settings, runs it for ``duration_s`` after the settle, and, given an output folder,
writes there:

- ``wheels.csv``: the histories (``time_s``, ``distance_m``, per wheel
  ``v{V}_ws{W}_{left|right}_{Q|Y}_kN``, per wheelset ``v{V}_ws{W}_y_mm`` and
  ``v{V}_ws{W}_yaw_mrad``, creepages, creep forces, contact positions, suspension
  deflections, body accelerations, speeds, join and speed-control forces);
- ``metrics.json``: ``wheels`` (:func:`trainsim3d.metrics.wheels.wheel_maxima`, ``outer`` set
  where the run has a curve of one hand), the run's settings, code version and wall time;
- ``scene.glb`` and ``scene.png`` (the bodies at the end of the run), PNG plots of the main
  histories and ``report.html`` linking them (unless ``plots=False``).

The folder is written under a temporary sibling name and renamed into place when complete, so
an interrupted run never leaves a half-written result under the asked name.

Neighbours are joined by the 3-D couplers (:mod:`trainsim3d.mbs.coupler`) with the 1-D
engine's connection rows when every wagon has ``[mbs.coupler]`` data, else by plain joins.
Time-triggered air-brake commands of ``[[driving]]`` brake the wagons through their brake
shoes (:func:`brake_setups`; the run needs ``[track3d] speed_control = false``).
Locomotives (``[mbs] kind = "locomotive"``, :mod:`trainsim3d.mbs.locomotive`) run on the
time-triggered notches of their traction group (:func:`traction_setups`; also with the speed
holder off).

What a 3-D run does not model yet (refused with a clear error, not ignored): brake shoes on
locomotives, position-triggered notch or brake commands, mixed service/emergency brake
commands, ``[[faults]]``.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from trainsim3d import __version__
from trainsim3d.errors import InputError
from trainsim3d.params.track3d import SIDES, Track3dSettings
from trainsim3d.provenance import git_revision

CURVE_MIN_CURVATURE_1PM = 1.0 / 10000.0
"""Below this |curvature| (R > 10 km) a run counts as on tangent track: no outer rail."""


@dataclass(frozen=True)
class Run3dResult:
    """A finished 3-D run: its histories, metrics and (if written) output folder."""

    histories: dict
    metrics: dict
    output_dir: Path | None


def outer_side(curvature_1pm) -> str | None:
    """The outer rail of the run's curve: ``"right"`` on a left curve (curvature > 0),
    ``"left"`` on a right curve; None on tangent track or when the run has curves of both hands
    (an S-curve: there is no single outer rail)."""
    k = np.asarray(curvature_1pm, dtype=float)
    left = bool(np.any(k > CURVE_MIN_CURVATURE_1PM))
    right = bool(np.any(k < -CURVE_MIN_CURVATURE_1PM))
    if left == right:
        return None
    return "right" if left else "left"


def check_track3d_names(settings: Track3dSettings) -> None:
    """Check the names in *settings* against the registries: track support models (a name of
    ``trainsim3d.track.TRACK_MODELS`` or a ``.toml`` path), profiles (registered names or
    existing files), creep laws (``trainsim3d.contact.FAST_LAWS``), irregularity files.

    It lives here, not in params/, because params/ stays below track/ and contact/.
    """
    from trainsim3d.contact import FAST_LAWS, available_profiles
    from trainsim3d.errors import closest_name
    from trainsim3d.track import TRACK_MODELS

    where = settings.where
    if settings.track_model not in TRACK_MODELS and not settings.track_model.endswith(".toml"):
        raise InputError(f"{where} track_model: '{settings.track_model}' is not a track model"
                         f"{closest_name(settings.track_model, TRACK_MODELS)}; valid: "
                         f"{', '.join(TRACK_MODELS)} or a .toml path")
    if settings.creep_law not in FAST_LAWS:
        raise InputError(f"{where} creep_law: '{settings.creep_law}' is not valid"
                         f"{closest_name(settings.creep_law, FAST_LAWS)}; valid: "
                         f"{', '.join(FAST_LAWS)}")
    for kind, names in (("wheel", settings.wheel_profiles), ("rail", settings.rail_profiles)):
        registry = available_profiles(kind)
        for side, name in zip(SIDES, names):
            if name.upper() not in registry and not Path(name).is_file():
                raise InputError(f"{where} {kind}_profile ({side}): '{name}' is neither a "
                                 f"registered {kind} profile{closest_name(name.upper(), registry)}"
                                 f" nor a file; registered: {', '.join(sorted(registry))}")
    if settings.irregularity not in ("none", "fra") and not Path(settings.irregularity).is_file():
        raise InputError(f"{where} irregularity: '{settings.irregularity}' is not 'none', 'fra' "
                         "or an existing measured-irregularity file")


def _check_schedule(scenario) -> None:
    where = f"{scenario.path}"
    for k, event in enumerate(scenario.controls, start=1):
        if (event.brake is not None or event.emergency) and event.time_s is None:
            raise InputError(f"{where} [[driving]] #{k}: a 3-D run takes brake commands at a "
                             "time (time_s), not at a position")
        if (event.brake or event.emergency) and scenario.track3d.speed_control:
            raise InputError(f"{where} [[driving]] #{k}: a braking 3-D run needs [track3d] "
                             "speed_control = false (the speed holder would fight the brake)")
        if event.notches and event.time_s is None:
            raise InputError(f"{where} [[driving]] #{k}: a 3-D run takes notches at a time "
                             "(at_s), not at a position")
        if any(abs(n) > 0 for n in event.notches.values()):
            if scenario.track3d.speed_control:
                raise InputError(f"{where} [[driving]] #{k}: a 3-D run under traction needs "
                                 "[track3d] speed_control = false (the speed holder would "
                                 "fight the motors)")
    if scenario.raw.get("faults"):
        raise InputError(f"{where} [[faults]]: locomotive faults are not modelled in a 3-D "
                         "run")


MAX_3D_VEHICLES = 6
"""Vehicles of a ``fidelity = "3d"`` run (one to a few)."""


def consist_vehicles(scenario, places: Sequence[int] | None = None, *,
                     locomotives: bool = False, max_vehicles: int = MAX_3D_VEHICLES) -> list:
    """The scenario's vehicles as :class:`trainsim3d.mbs.ConsistVehicle` (``[mbs]`` data); with
    *places* (1-based consist places) only those (the window of a mixed run). Locomotives only
    with ``locomotives=True`` (a caller that drives their motors: :func:`traction_setups`).
    More than *max_vehicles* are refused."""
    from trainsim3d.params.mbs_vehicle import load_mbs_vehicle

    names = []
    for entry in scenario.raw["consist"]:
        name = entry["vehicle"]
        local = Path(scenario.path).parent / name  # a path relative to the scenario file
        ref = str(local) if name.endswith(".toml") and local.is_file() else name
        names.extend([(ref, name)] * int(entry.get("count", 1)))
    from trainsim3d.mbs import ConsistVehicle

    out, cache = [], {}
    overrides = getattr(scenario, "vehicle_overrides", {})  # vehicles.NAME.mbs.* keys
    for k, ((ref, name), spec) in enumerate(zip(names, scenario.model.vehicles), start=1):
        if places is not None and k not in places:
            continue
        if spec.kind == "locomotive" and not locomotives:
            raise InputError(f"{scenario.path} [[consist]]: vehicle {k} ({ref}) is a locomotive;"
                             " this 3-D run does not drive locomotives (wagons only)")
        if ref not in cache:
            cache[ref] = load_mbs_vehicle(ref, overrides=overrides.get(name))
        out.append(ConsistVehicle(name=ref, wagon=cache[ref], length_m=spec.length_m))
    if len(out) > max_vehicles:
        if places is not None:
            raise InputError(f"{scenario.path} [window]: {len(out)} vehicles in 3-D; a mixed "
                             f"run's window takes at most {max_vehicles}")
        raise InputError(f"{scenario.path} [[consist]]: {len(out)} vehicles in 3-D; fidelity "
                         f"'3d' is for one to a few vehicles (at most {max_vehicles}): use a "
                         "shorter consist")
    return out


def traction_setups(scenario) -> list | None:
    """Per vehicle ``(TractionSpec, NotchSchedule)`` for locomotives from the scenario's
    time-triggered ``[[driving]]`` notches of their traction group, ``None`` for wagons;
    ``None`` when the consist has no locomotive."""
    from trainsim3d.mbs.locomotive import NotchSchedule

    vehicles = scenario.model.vehicles
    if not any(v.kind == "locomotive" for v in vehicles):
        return None
    out = []
    for spec in vehicles:
        if spec.kind != "locomotive":
            out.append(None)
            continue
        group = spec.traction_group
        events = [(e.time_s, float(e.notches[group])) for e in scenario.controls
                  if group in e.notches and e.time_s is not None]
        out.append((spec.traction, NotchSchedule(events, notches=spec.traction.notches,
                                                 continuous=spec.traction.continuous_notch)))
    return out


def brake_setups(scenario) -> list:
    """Per vehicle ``(ShoeBrake, BrakeSignal)`` from the scenario's ``[[driving]]`` brake
    commands and ``[brakes]`` system, as the 1-D engine applies them (signal arrival at each
    vehicle's distance from the lead at the service or emergency propagation speed; service
    or emergency filling; the emergency cylinder level), or ``None`` without brake commands.
    """
    from trainsim3d.forces.brakes import signal_arrival_time_s
    from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake

    events = [e for e in scenario.controls if e.brake is not None or e.emergency]
    if not events:
        return None
    kinds = {bool(e.emergency) for e in events if e.brake or e.emergency}
    if len(kinds) > 1:
        raise InputError(f"{scenario.path} [[driving]]: a 3-D run takes either service or "
                         "emergency brake commands, not both")
    emergency = kinds == {True}
    system = scenario.model.brakes
    speed = system.emergency_speed_mps if emergency else system.service_speed_mps
    half = [0.5 * v.length_m for v in scenario.model.vehicles]
    centre = np.concatenate([[0.0], np.cumsum(np.add(half[:-1], half[1:]))])
    delays = signal_arrival_time_s(centre, propagation_speed_mps=speed)
    out = []
    for k, (spec, delay) in enumerate(zip(scenario.model.vehicles, delays), start=1):
        b = spec.brake
        if b.law != "blocks":
            raise InputError(f"{scenario.path} [[consist]]: vehicle {k} ({spec.name}) has brake "
                             f"law '{b.law}'; 3-D brake shoes need law = \"blocks\"")
        commands = [(e.time_s, 1.0 if e.emergency else float(e.brake)) for e in events]
        signal = BrakeSignal.from_brake_spec(b, commands, emergency=emergency,
                                             delay_s=float(delay))
        out.append((ShoeBrake.from_brake_spec(b), signal))
    return out


def run_3d(scenario, *, output_dir: str | Path | None = None, progress: bool = False,
           plots: bool = True) -> Run3dResult:
    """Build, run and (given *output_dir*) write a ``fidelity = "3d"`` scenario run."""
    from trainsim3d.mbs import build_consist
    from trainsim3d.metrics.wheels import wheel_maxima

    if scenario.fidelity != "3d" or scenario.track3d is None:
        raise InputError(f"{scenario.path}: run_3d needs [scenario] fidelity = '3d'")
    settings = scenario.track3d
    check_track3d_names(settings)
    _check_schedule(scenario)
    vehicles = consist_vehicles(scenario, locomotives=True)
    started = time.perf_counter()
    couplers = None
    if len(vehicles) > 1 and all(v.wagon.coupler is not None for v in vehicles):
        couplers = list(scenario.model.connections)  # the 1-D engine's connection rows
    consist = build_consist(vehicles, scenario.route, settings=settings,
                            start_s_m=scenario.start_position_m,
                            speed_mps=scenario.start_speed_mps, couplers=couplers,
                            brakes=brake_setups(scenario), traction=traction_setups(scenario))
    built = time.perf_counter()
    histories = consist.run(scenario.duration_s, output_interval_s=settings.output_interval_s,
                            progress=progress)
    wall = time.perf_counter() - started
    distance = histories["distance_m"]
    curvature = scenario.route.curvature(np.clip(distance, scenario.route.start_m,
                                                 scenario.route.end_m))
    side = outer_side(curvature)
    from trainsim3d.mbs.system import EXUDYN_VERSION

    metrics = {
        "scenario": scenario.name, "scenario_file": str(scenario.path),
        "source": scenario.source, "route": str(scenario.route_path), "fidelity": "3d",
        "vehicles": len(vehicles), "vehicle_names": [v.name for v in vehicles],
        "bodies": consist.n_bodies, "contacts": consist.n_contacts,
        "mass_t": consist.mass_kg / 1000.0,
        "duration_s": scenario.duration_s, "settle_s": settings.settle_s,
        "start_position_m": scenario.start_position_m,
        "start_speed_kmh": scenario.start_speed_mps * 3.6,
        "final_speed_kmh": float(histories["v1_speed_kmh"][-1]),
        "outer_side": side,
        "min_radius_m": (float(1.0 / np.max(np.abs(curvature)))
                         if np.max(np.abs(curvature)) > CURVE_MIN_CURVATURE_1PM else None),
        "wheels": wheel_maxima(histories, distance_m=distance, outer_side=side),
        "settings": {k: (list(v) if isinstance(v, tuple) else v)
                     for k, v in asdict(settings).items()},
        "wall_s": wall, "wall_build_s": built - started,
        "wall_per_simulated_s": (wall - (built - started))
        / (scenario.duration_s + settings.settle_s),
        "code_version": {"trainsim3d": __version__, "git": git_revision(),
                         "exudyn": EXUDYN_VERSION, "python": platform.python_version()},
        "inputs": scenario.raw,
    }
    out = None
    if output_dir is not None:
        # the one import of a module above: the results folder's writers, here only
        from trainsim3d.report.run3d import write_3d_run

        out = write_3d_run(Path(output_dir), histories, metrics,
                           meshes=consist.meshes() if plots else None, plots=plots)
    return Run3dResult(histories=histories, metrics=metrics, output_dir=out)
