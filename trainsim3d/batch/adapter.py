"""Private adapter to the scenario layer: load a scenario file with dotted-key overrides and
run it in 1-D.

Where ``trainsim3d.scenario`` (``load_scenario(path, overrides=...)``, ``run_scenario``) is
installed, loading and running go through it. Until then this module does the same with
``trainsim3d.params.scenario.load_scenario``, ``longitudinal.solver.solve`` and
``longitudinal.worst``; that fallback goes away when the scenario layer lands. The run ids'
input digest (:func:`resolved_inputs`) applies the overrides below either way. Overrides
understood here:

* ``meta.KEY``, ``scenario.KEY``, ``brakes.KEY``: a key of that section;
* ``consist.N.KEY``, ``driving.N.KEY``, ``faults.N.KEY``: a key of the N-th (1-based) entry;
* ``vehicles.NAME.SECTION.KEY``: a key of the vehicle file that the consist names NAME.

The overridden scenario (and any overridden vehicle file) is written to a temporary folder with
its route and vehicle paths made absolute and loaded from there, so every check of the loaders
applies; their error messages are given back with the original file's name.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tempfile
from collections.abc import Mapping
from pathlib import Path

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.schema import read_toml

SECTION_KEYS = ("meta", "scenario", "brakes", "window", "output")
LIST_KEYS = ("consist", "driving", "faults")
PREFIXES = SECTION_KEYS + LIST_KEYS + ("vehicles",)
# the scalars of a 1-D run's summary that go into the index (signs as in the summary:
# compression negative)
SCALAR_KEYS = ("max_tension_kN", "max_compression_kN", "worst_tension_coupler",
               "worst_compression_coupler", "final_speed_kmh", "lead_distance_m")


def scenario_layer():
    """The ``trainsim3d.scenario`` module, or ``None`` where it does not exist yet."""
    try:
        import trainsim3d.scenario as layer
    except ModuleNotFoundError as exc:
        if exc.name != "trainsim3d.scenario":
            raise
        return None
    return layer


def _loader():
    layer = scenario_layer()
    if layer is not None:
        return layer
    import trainsim3d.params.scenario as loader

    return loader


def find_scenario(name_or_path: str | Path, *, where: str = "") -> Path:
    try:
        return _loader().find_scenario_file(name_or_path).resolve()
    except InputError as exc:
        raise InputError(f"{where}: {exc}" if where else str(exc)) from None


def _vehicle_file(name: str, scenario_path: Path) -> Path:
    from trainsim3d.params.vehicles import find_vehicle_file

    return find_vehicle_file(name, base=scenario_path.parent).resolve()


def _route_file(route: str, scenario_path: Path) -> Path:
    from trainsim3d.track.routes import resolve_route_path

    path = _loader().resolve_path(route, scenario_path)
    return (path if path.is_file() else resolve_route_path(route)).resolve()


def apply_overrides(raw: dict, overrides: Mapping[str, object], *,
                    where: str) -> tuple[dict, dict]:
    """Return (scenario tables with the overrides set, {vehicle name: {section: {key: v}}})."""
    out = copy.deepcopy(raw)
    vehicles: dict[str, dict] = {}
    for key, value in overrides.items():
        parts = str(key).split(".")
        head = parts[0]
        if head not in PREFIXES:
            if head == "route":
                raise InputError(f"{where}: override '{key}': route keys need the scenario "
                                 "layer's overrides (trainsim3d.scenario), not available yet")
            raise InputError(f"{where}: override '{key}': unknown section '{head}'"
                             f"{closest_name(head, PREFIXES)}; valid: {', '.join(PREFIXES)}")
        if head in SECTION_KEYS:
            if len(parts) != 2:
                raise InputError(f"{where}: override '{key}': expected {head}.KEY")
            out.setdefault(head, {})[parts[1]] = value
        elif head in LIST_KEYS:
            entries = out.get(head, [])
            if len(parts) != 3 or not parts[1].isdigit():
                raise InputError(f"{where}: override '{key}': expected {head}.N.KEY with N the "
                                 "1-based entry number")
            n = int(parts[1])
            if not 1 <= n <= len(entries):
                raise InputError(f"{where}: override '{key}': the scenario has "
                                 f"{len(entries)} [[{head}]] entries (N is 1-based)")
            entries[n - 1][parts[2]] = value
        else:
            if len(parts) != 4:
                raise InputError(f"{where}: override '{key}': expected vehicles.NAME.SECTION.KEY")
            names = [str(e.get("vehicle")) for e in out.get("consist", [])]
            if parts[1] not in names:
                raise InputError(f"{where}: override '{key}': the consist has no vehicle "
                                 f"'{parts[1]}'{closest_name(parts[1], names)}; it has "
                                 f"{', '.join(sorted(set(names)))}")
            vehicles.setdefault(parts[1], {}).setdefault(parts[2], {})[parts[3]] = value
    return out, vehicles


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def resolved_inputs(scenario_path: Path, overrides: Mapping[str, object], *,
                    where: str = "") -> dict:
    """Everything a run reads: the scenario tables after the overrides, the vehicle overrides
    and the SHA-256 of each vehicle and route file (a changed data file changes the run id)."""
    raw = read_toml(scenario_path)
    tables, vehicles = apply_overrides(raw, overrides, where=where or str(scenario_path))
    files = {}
    route = tables.get("scenario", {}).get("route")
    if isinstance(route, str):
        path = _route_file(route, scenario_path)
        if path.is_file():
            files[f"route:{route}"] = _digest(path)
    for entry in tables.get("consist", []):
        name = entry.get("vehicle")
        if isinstance(name, str) and f"vehicle:{name}" not in files:
            try:
                files[f"vehicle:{name}"] = _digest(_vehicle_file(name, scenario_path))
            except InputError:
                files[f"vehicle:{name}"] = "missing"  # the load reports it, naming the file
    return {"scenario": tables, "vehicle_overrides": vehicles, "files": files}


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise InputError(f"override value {value!r}: expected a number, string, boolean or list")


def _toml_text(tables: dict) -> str:
    """TOML text of top-level tables and arrays of tables (the scenario/vehicle layouts)."""
    lines = []
    for name, body in tables.items():
        entries = body if isinstance(body, list) else [body]
        header = f"[[{name}]]" if isinstance(body, list) else f"[{name}]"
        for entry in entries:
            lines.append(header)
            lines += [f"{json.dumps(str(k))} = {_toml_value(v)}" for k, v in entry.items()]
            lines.append("")
    return "\n".join(lines)


def load_scenario_with_overrides(scenario_path: Path, overrides: Mapping[str, object]):
    """The ``Scenario`` of the scenario file with the overrides applied."""
    layer = scenario_layer()
    if layer is not None:
        return layer.load_scenario(Path(scenario_path), overrides=dict(overrides))
    from trainsim3d.params.scenario import load_scenario

    scenario_path = Path(scenario_path).resolve()
    if not overrides:
        return load_scenario(scenario_path)
    where = f"{scenario_path} with overrides"
    tables, vehicles = apply_overrides(read_toml(scenario_path), overrides, where=where)
    with tempfile.TemporaryDirectory(prefix="trainsim3d-overrides-") as tmp:
        tmp_dir = Path(tmp)
        route = tables.get("scenario", {}).get("route")
        if isinstance(route, str):
            route_path = _route_file(route, scenario_path)
            if route_path.is_file():
                tables["scenario"]["route"] = str(route_path)
        written: dict[str, str] = {}
        sources: dict[str, Path] = {}
        for entry in tables.get("consist", []):
            name = entry.get("vehicle")
            if not isinstance(name, str):
                continue
            if name in vehicles:
                if name not in written:
                    source = _vehicle_file(name, scenario_path)
                    vehicle_tables, _ = _apply_vehicle(read_toml(source), vehicles[name])
                    target = tmp_dir / "vehicles" / source.name
                    target.parent.mkdir(exist_ok=True)
                    target.write_text(_toml_text(vehicle_tables))
                    written[name] = str(target)
                    sources[str(target)] = source
                entry["vehicle"] = written[name]
            elif name.endswith(".toml"):
                entry["vehicle"] = str(_vehicle_file(name, scenario_path))
        path = tmp_dir / scenario_path.name
        path.write_text(_toml_text(tables))
        try:
            return load_scenario(path)
        except InputError as exc:
            text = str(exc).replace(str(path), where)
            for target, source in sources.items():
                text = text.replace(target, f"{source} with overrides")
            raise InputError(text) from None


def _apply_vehicle(raw: dict, sections: dict) -> tuple[dict, None]:
    out = copy.deepcopy(raw)
    for section, values in sections.items():
        if not isinstance(out.get(section), dict):
            valid = [k for k, v in out.items() if isinstance(v, dict)]
            raise InputError(f"vehicle override: the vehicle file has no section [{section}]"
                             f"{closest_name(section, valid)}; it has {', '.join(valid)}")
        out[section].update(values)
    return out, None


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

    started, cpu_started = time.perf_counter(), time.process_time()
    layer = scenario_layer()
    if layer is not None:
        run = layer.run_scenario(Path(scenario_path), overrides=dict(overrides), plots=False)
        result, summary = run.result, dict(run.summary)
    else:
        result, summary = _run_1d_fallback(Path(scenario_path), overrides)
    summary["cpu_s"] = time.process_time() - cpu_started
    summary.setdefault("wall_s", time.perf_counter() - started)
    for name in ("speed_mps", "position_m", "coupler_force_n"):
        if not np.all(np.isfinite(getattr(result, name))):
            raise SolverError(f"{scenario_path}: non-finite {name} in the solution (diverged)")
    return result, {key: summary.get(key) for key in SCALAR_KEYS}, summary


def _run_1d_fallback(scenario_path: Path, overrides: Mapping[str, object]) -> tuple:
    """Solve with the longitudinal solver directly (until the scenario layer exists)."""
    import platform
    import time

    from trainsim3d import __version__
    from trainsim3d.longitudinal.solver import solve
    from trainsim3d.longitudinal.worst import worst_couplers

    scenario = load_scenario_with_overrides(scenario_path, overrides)
    started = time.perf_counter()
    result = solve(scenario.model, scenario.controls, duration_s=scenario.duration_s,
                   start_position_m=scenario.start_position_m,
                   start_speed_mps=scenario.start_speed_mps, dt_s=scenario.dt_s,
                   output_interval_s=scenario.output_interval_s)
    wall_s = time.perf_counter() - started
    worst = worst_couplers(result)
    t, c = worst["tension"], worst["compression"]
    lead_end = float(result.position_m[-1, 0])
    summary = {
        "scenario": scenario.name, "scenario_file": str(scenario_path),
        "source": scenario.source, "route": str(scenario.route_path),
        "vehicles": scenario.model.n_vehicles,
        "train_mass_t": scenario.model.total_mass_kg / 1000.0,
        "train_length_m": scenario.model.length_m,
        "duration_s": scenario.duration_s, "dt_s": result.dt_s, "steps": result.steps,
        "wall_s": wall_s,
        "max_tension_kN": t.force_n / 1e3 if t else None,
        "max_compression_kN": c.force_n / 1e3 if c else None,
        "worst_tension_coupler": t.coupler if t else None,
        "worst_compression_coupler": c.coupler if c else None,
        "final_speed_kmh": float(result.speed_mps[-1, 0] * 3.6),
        "final_lead_speed_kmh": float(result.speed_mps[-1, 0] * 3.6),
        "lead_distance_m": lead_end - scenario.start_position_m,
        "lead_left_route": bool(lead_end > scenario.route.end_m),
        "worst_tension": t.as_dict() if t else None,
        "worst_compression": c.as_dict() if c else None,
        "top_couplers": worst["ranking"][:10], "energy_j": result.energy_j,
        "provenance": {"trainsim3d": __version__, "git": "see metrics.json code_version",
                       "python": platform.python_version(), "settings": result.settings,
                       "inputs": scenario.raw},
    }
    return result, summary
