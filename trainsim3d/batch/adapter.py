"""The batch's view of the scenario layer: find a scenario, the inputs a run reads (for its
run id), and one 1-D run.

Loading and running go through :mod:`trainsim3d.scenario` (``load_scenario(path,
overrides=...)``, ``run_scenario``). The run ids' input digest (:func:`resolved_inputs`) applies
the dotted-key overrides with the same law as the loader (:mod:`trainsim3d.params.overrides`:
``split_overrides`` by the scenario's sections and override files, then ``apply_overrides``),
so the digest is of exactly the tables the run reads.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path

from trainsim3d.errors import InputError
from trainsim3d.params.overrides import apply_overrides, split_overrides
from trainsim3d.params.schema import read_toml

# the scalars of a 1-D run's summary that go into the index (signs as in the summary:
# compression negative)
SCALAR_KEYS = ("max_tension_kN", "max_compression_kN", "worst_tension_coupler",
               "worst_compression_coupler", "final_speed_kmh", "lead_distance_m")


def find_scenario(name_or_path: str | Path, *, where: str = "") -> Path:
    from trainsim3d.scenario import find_scenario_file

    try:
        return find_scenario_file(name_or_path).resolve()
    except InputError as exc:
        raise InputError(f"{where}: {exc}" if where else str(exc)) from None


def _vehicle_file(name: str, scenario_path: Path) -> Path:
    from trainsim3d.params.vehicles import find_vehicle_file

    return find_vehicle_file(name, base=scenario_path.parent).resolve()


def _route_file(route: str, scenario_path: Path) -> Path:
    from trainsim3d.scenario import resolve_path
    from trainsim3d.track.routes import resolve_route_path

    path = resolve_path(route, scenario_path)
    return (path if path.is_file() else resolve_route_path(route)).resolve()


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def resolved_inputs(scenario_path: Path, overrides: Mapping[str, object], *,
                    where: str = "") -> dict:
    """Everything a run reads: the scenario tables after the overrides, the vehicle overrides
    (``{vehicle name: {section: {key: value}}}``), the route overrides (only when given) and
    the SHA-256 of each vehicle and route file (a changed data file changes the run id)."""
    from trainsim3d.scenario import OVERRIDE_FILES, SECTIONS, vehicle_overrides_by_name

    where = where or str(scenario_path)
    groups = split_overrides(overrides, prefixes=OVERRIDE_FILES, where=where, sections=SECTIONS)
    tables = apply_overrides(read_toml(scenario_path), groups[""], where=where)
    names = [e.get("vehicle") for e in tables.get("consist", []) if isinstance(e, dict)]
    vehicle_overrides_by_name([n for n in names if isinstance(n, str)], groups["vehicles"],
                              where=where)  # refused here, before any run, as the loader does
    vehicles = apply_overrides({}, groups["vehicles"], where=where)
    files = {}
    route = tables.get("scenario", {}).get("route")
    if isinstance(route, str):
        path = _route_file(route, scenario_path)
        if path.is_file():
            files[f"route:{route}"] = _digest(path)
    for entry in tables.get("consist", []):
        name = entry.get("vehicle") if isinstance(entry, dict) else None
        if isinstance(name, str) and f"vehicle:{name}" not in files:
            try:
                files[f"vehicle:{name}"] = _digest(_vehicle_file(name, scenario_path))
            except InputError:
                files[f"vehicle:{name}"] = "missing"  # the load reports it, naming the file
    inputs = {"scenario": tables, "vehicle_overrides": vehicles, "files": files}
    if groups["route"]:
        inputs["route_overrides"] = dict(groups["route"])
    return inputs


def run_1d(scenario_path: Path, overrides: Mapping[str, object]) -> tuple[object, dict, dict]:
    """Load and solve one 1-D run; return (result, scalars, run summary).

    ``scalars`` are :data:`SCALAR_KEYS` of the run summary (``max_compression_kN`` is
    negative, ``None`` without couplers), the summary has the layout of ``trainsim3d run``'s
    summary.json, which the run report reads, plus ``cpu_s``. A solution with non-finite
    values raises :class:`~trainsim3d.errors.SolverError`.
    """
    import time

    import numpy as np

    from trainsim3d.errors import SolverError
    from trainsim3d.scenario import run_scenario

    started, cpu_started = time.perf_counter(), time.process_time()
    run = run_scenario(Path(scenario_path), overrides=dict(overrides), plots=False)
    result, summary = run.result, dict(run.summary)
    summary["cpu_s"] = time.process_time() - cpu_started
    summary.setdefault("wall_s", time.perf_counter() - started)
    for name in ("speed_mps", "position_m", "coupler_force_n"):
        if not np.all(np.isfinite(getattr(result, name))):
            raise SolverError(f"{scenario_path}: non-finite {name} in the solution (diverged)")
    return result, {key: summary.get(key) for key in SCALAR_KEYS}, summary
