"""The batch's view of the scenario layer: find a scenario, the inputs a run reads (for its
run id), one 1-D run, and one run with 3-D vehicles (fidelity "3d" or "mixed") with the maxima
of its metrics that go into the index.

Loading and running go through :mod:`trainsim3d.scenario` (``load_scenario(path,
overrides=...)``, ``run_scenario``). The run ids' input digest (:func:`resolved_inputs`) applies
the dotted-key overrides with the same law as the loader (:mod:`trainsim3d.params.overrides`:
``split_overrides`` by the scenario's sections and override files, then ``apply_overrides``),
so the digest is of exactly the tables the run reads.
"""

from __future__ import annotations

import hashlib
import re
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


# ---- runs with 3-D vehicles ("3d": every vehicle 3-D; "mixed": a 3-D window in the 1-D train)

COUPLER_SWING = re.compile(r"^c\d+_swing_(front|rear)_deg$")
COUPLER_FORCE = re.compile(r"^c\d+_force_kN$")
TRACTION_TAIL = 0.25
"""The traction ratio of a run is the mean over its last quarter (the steady value in the
circular curve the curving study takes), see :func:`traction_ratio_low_rail`."""


def _largest(values) -> float | None:
    present = [float(v) for v in values if v is not None]
    return max(present) if present else None


def traction_ratio_low_rail(histories: Mapping[str, object], *, outer_side: str | None,
                            vehicles: int, only: int | None = None) -> float | None:
    """Largest over the vehicles of the traction ratio ``T/N`` of the leading wheelset's wheel
    on the low (inner) rail, averaged over the last :data:`TRACTION_TAIL` of the samples.

    ``T = sqrt(Tx^2 + Ty^2)`` from the creep forces, ``N`` the wheel's tread and flange normal
    forces (:func:`trainsim3d.metrics.traction_ratio`); ``None`` on tangent track (no low
    rail) or when the histories lack the columns. With *only* (a 1-based 3-D vehicle number),
    that vehicle's value alone.

    References
    ----------
    CURVING_BRAKING, eq. 5 and Figure 11 (guide wheelset, low rail, the steady value).
    """
    import numpy as np

    from trainsim3d.metrics import traction_ratio

    if outer_side not in ("left", "right"):
        return None
    inner = "left" if outer_side == "right" else "right"
    ratios = []
    for v in ((only,) if only is not None else range(1, vehicles + 1)):
        p = f"v{v}_ws1_{inner}"
        names = [f"{p}_creep_fx_kN", f"{p}_creep_fy_kN", f"{p}_tread_N_kN", f"{p}_flange_N_kN"]
        if not all(n in histories for n in names):
            continue
        fx, fy, tread, flange = (np.asarray(histories[n], dtype=float) * 1e3 for n in names)
        tail = slice(int(len(fx) * (1.0 - TRACTION_TAIL)), None)
        ratio = traction_ratio(fx[tail], fy[tail], tread[tail] + flange[tail])
        finite = ratio[np.isfinite(ratio)]
        if finite.size:
            ratios.append(float(finite.mean()))
    return max(ratios) if ratios else None


def maxima_3d(metrics: Mapping[str, object], histories: Mapping[str, object],
              verdicts: list) -> dict:
    """The index scalars of a run with 3-D vehicles, from its ``metrics.json`` content
    (``wheels``: :func:`trainsim3d.metrics.wheels.wheel_maxima`) and its histories.

    Over all wheels of the 3-D vehicles: ``max_derailment_coefficient`` (raw Y/Q),
    ``max_derailment_coefficient_2m`` (EN 14363 2 m sliding mean), ``max_Q_kN``,
    ``max_abs_Y_kN``, ``max_unloading_rate``, ``wheel_lifted``; over the wheelsets
    ``max_abs_H_kN`` (``H = Y_left + Y_right``, :func:`trainsim3d.metrics.
    wheelset_lateral_force_n`); over the 3-D couplers ``max_abs_swing_deg`` and
    ``max_coupler_tension_kN``/``max_coupler_compression_kN`` (compression negative);
    ``traction_ratio`` (:func:`traction_ratio_low_rail`); ``final_speed_kmh`` (the run's, or
    that of its first 3-D vehicle at the end of a mixed run's span); and per
    criterion ``pass.<name>`` (True when every judged limit holds, False when one is exceeded,
    None when none could be judged). The names of the wheel maxima are those the criteria's
    limits bound, so ``[[limits]]`` and the statistics find them.
    """
    import numpy as np

    from trainsim3d.metrics import wheelset_lateral_force_n
    from trainsim3d.metrics.wheels import wheel_columns

    wheels = list(metrics.get("wheels", []))
    out: dict = {}
    for key in ("max_derailment_coefficient", "max_derailment_coefficient_2m", "max_Q_kN",
                "max_unloading_rate"):
        out[key] = _largest(w.get(key) for w in wheels)
    out["max_abs_Y_kN"] = _largest(abs(w["max_Y_kN"]) for w in wheels if "max_Y_kN" in w)
    out["wheel_lifted"] = any(bool(w.get("wheel_lifted")) for w in wheels) if wheels else None
    axles = sorted({(v, ws) for v, ws, _ in wheel_columns(histories)})
    h = [float(np.max(np.abs(wheelset_lateral_force_n(
        np.asarray(histories[f"v{v}_ws{ws}_left_Y_kN"], dtype=float) * 1e3,
        np.asarray(histories[f"v{v}_ws{ws}_right_Y_kN"], dtype=float) * 1e3)))) / 1e3
        for v, ws in axles]
    out["max_abs_H_kN"] = max(h) if h else None
    swing = [float(np.max(np.abs(histories[k]))) for k in histories if COUPLER_SWING.match(k)]
    out["max_abs_swing_deg"] = max(swing) if swing else None
    forces = [np.asarray(histories[k], dtype=float) for k in histories if COUPLER_FORCE.match(k)]
    out["max_coupler_tension_kN"] = max(float(f.max()) for f in forces) if forces else None
    out["max_coupler_compression_kN"] = min(float(f.min()) for f in forces) if forces else None
    out["traction_ratio"] = traction_ratio_low_rail(
        histories, outer_side=metrics.get("outer_side"), vehicles=int(metrics.get("vehicles", 0)))
    final = metrics.get("final_speed_kmh")
    if final is None and "v1_speed_kmh" in histories:  # a mixed run: its first 3-D vehicle
        final = float(np.asarray(histories["v1_speed_kmh"])[-1])
    out["final_speed_kmh"] = final
    by_name: dict[str, list] = {}
    for v in verdicts:
        by_name.setdefault(v["name"], []).append(v["pass"])
    for name, passes in by_name.items():
        judged = [p for p in passes if p is not None]
        out[f"pass.{name}"] = all(judged) if judged else None
    return out


def run_3d(scenario_path: Path, overrides: Mapping[str, object], *,
           criteria: tuple[str, ...] | None = None) -> tuple[object, dict, dict]:
    """Load and run one scenario whose fidelity is "3d" or "mixed"; return (the run, scalars,
    metrics).

    The run is :func:`trainsim3d.scenario.run_scenario`'s (``result``: a
    :class:`~trainsim3d.run3d.Run3dResult` or :class:`~trainsim3d.run_mixed.MixedRun`,
    ``summary``: the run's ``metrics.json`` content). ``metrics`` is that content with
    ``criteria``: the verdicts of *criteria* (default every registered criterion) on the
    run's wheels (a mixed run's own verdicts are replaced by these, so that every run of a
    batch is judged by the same criteria), and ``cpu_s``; ``scalars`` are :func:`maxima_3d`.
    Non-finite wheel forces raise :class:`~trainsim3d.errors.SolverError`.
    """
    import time

    import numpy as np

    from trainsim3d.errors import SolverError
    from trainsim3d.metrics.criteria import CRITERIA, evaluate
    from trainsim3d.metrics.wheels import WHEEL_COLUMN
    from trainsim3d.scenario import run_scenario

    cpu_started = time.process_time()
    run = run_scenario(Path(scenario_path), overrides=dict(overrides), plots=False)
    histories = run.result.histories
    for name, values in histories.items():
        if WHEEL_COLUMN.match(name) and not np.all(np.isfinite(values)):
            raise SolverError(f"{scenario_path}: non-finite {name} in the 3-D solution "
                              "(diverged)")
    metrics = dict(run.summary)
    names = tuple(criteria) if criteria else tuple(CRITERIA)
    metrics["criteria"] = [v.as_dict() for v in evaluate(names, metrics["wheels"])]
    metrics["cpu_s"] = time.process_time() - cpu_started
    return run, maxima_3d(metrics, histories, metrics["criteria"]), metrics
