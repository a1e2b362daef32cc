"""Run a scenario with ``[scenario] fidelity = "mixed"``: 1-D pass, window, mixed 1-D/3-D run.

:func:`run_mixed_scenario`:

1. the 1-D pass over the whole run (:func:`trainsim3d.longitudinal.solver.solve`, every solver
   step's coupler extremes);
2. the window (:func:`trainsim3d.window.select_window` with the scenario's ``[window]`` rule,
   :func:`trainsim3d.mixed.window_rule_from_table`): which vehicles go 3-D, over which span,
   and why;
3. the mixed run over the span (:mod:`trainsim3d.mixed`): the 1-D train stepped alone to the
   span's start at the 3-D step, then the window's 3-D wagons (``[mbs]`` data, 3-D couplers
   from the draft-gear rows, tread brake shoes following the 1-D application) settled and
   coupled to it until the span's end;
4. metrics: per-wheel maxima (:func:`trainsim3d.metrics.wheels.wheel_maxima`) and the verdicts
   of the named criteria (:func:`trainsim3d.metrics.criteria.evaluate`);

and, given an output folder, writes ``wheels.csv``, ``metrics.json`` (with ``window``:
``vehicles`` (1-based places), ``reason``, ``span_s``; ``criteria``: ``name``, ``source``,
``limit``, ``value``, ``pass``), ``couplers_mixed.csv`` (the 1-D side's coupler forces during
the mixed run), the plots and ``report.html`` (:mod:`trainsim3d.report.mixed_report`).

Locomotives in the window are 3-D locomotives (:mod:`trainsim3d.mbs.locomotive`) whose motors
follow the 1-D engine's notch of that vehicle and, in a run with air-brake applications,
whose brake shoes follow its application fraction as the wagons' do. Not modelled in the
window (refused): a locomotive in a run with ``[[faults]]`` (fault zones act in the 1-D kernel
only), and vehicles whose ``[brake]`` law is not ``blocks`` (the 3-D brake shoes need the
block data).
"""

from __future__ import annotations

import platform
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from trainsim3d import __version__
from trainsim3d.errors import InputError
from trainsim3d.longitudinal.kernel import EX_MAX_N, EX_MAX_T, EX_MIN_N, EX_MIN_T
from trainsim3d.longitudinal.solver import solve
from trainsim3d.metrics.criteria import CRITERIA, evaluate
from trainsim3d.metrics.wheels import wheel_maxima
from trainsim3d.mixed import build_mixed_3d, start_mixed, window_rule_from_table
from trainsim3d.provenance import git_revision
from trainsim3d.run3d import (CURVE_MIN_CURVATURE_1PM, check_track3d_names,
                              consist_vehicles, outer_side)
from trainsim3d.window import Window, select_window

MAX_WINDOW_VEHICLES = 9
"""Vehicles of a mixed run's 3-D window: the default window is 3, the window-size study
(TRAIN_TRACK_2016, section 5.2) goes to 7; each wagon costs about as much as the others together
divided by their number (the solve is linear in the wagons), so more is a long run."""


@dataclass(frozen=True)
class MixedRun:
    """A finished mixed run."""

    window: Window
    histories: dict
    coupling: dict
    metrics: dict
    one_d: object
    output_dir: Path | None


def coupler_peaks(result, force: str) -> tuple[np.ndarray, np.ndarray]:
    """Per coupler the peak magnitude of the asked kind over every solver step and its time."""
    ex = result.extremes
    tension, t_tension = ex[EX_MAX_N], ex[EX_MAX_T]
    compression, t_compression = -ex[EX_MIN_N], ex[EX_MIN_T]
    if force == "tension":
        return np.maximum(tension, 0.0), t_tension
    if force == "compression":
        return np.maximum(compression, 0.0), t_compression
    pick = tension >= compression
    return np.where(pick, tension, compression), np.where(pick, t_tension, t_compression)


def _shoe_brakes(scenario, places) -> list:
    from trainsim3d.mbs.brake_shoe import ShoeBrake

    out = []
    for place in places:
        spec = scenario.model.vehicles[place - 1]
        if spec.kind == "locomotive":
            if scenario.raw.get("faults"):
                raise InputError(f"{scenario.path} [window]: vehicle {place} ({spec.name}) is "
                                 "a locomotive and the run has [[faults]]; 3-D locomotives "
                                 "have no fault zones")
            braking = [e for e in scenario.controls if e.emergency or (e.brake or 0.0) > 0.0]
            if not braking:  # traction and dynamic-brake runs: no shoe elements needed
                out.append(None)
                continue
        b = spec.brake
        if b.law != "blocks":
            raise InputError(f"{scenario.path} [[consist]]: vehicle {place} ({spec.name}) has "
                             f"[brake] law = '{b.law}'; a 3-D window vehicle needs law = "
                             "'blocks' (the brake shoes use the block data)")
        out.append(ShoeBrake.from_brake_spec(b))
    return out


def run_mixed_scenario(scenario, *, output_dir: str | Path | None = None,
                       progress: bool = False, plots: bool = True,
                       criteria: tuple[str, ...] | None = None) -> MixedRun:
    """1-D pass, window, mixed run and metrics of a ``fidelity = "mixed"`` scenario (module
    docstring); written to *output_dir* when given."""
    if scenario.fidelity != "mixed" or scenario.track3d is None:
        raise InputError(f"{scenario.path}: run_mixed_scenario needs [scenario] fidelity = "
                         "'mixed'")
    where = f"{scenario.path} [window]"
    rule = window_rule_from_table(scenario.raw.get("window", {}), where=where)
    settings = scenario.track3d  # file values resolved by the scenario loader
    check_track3d_names(settings)
    started, cpu_started = time.perf_counter(), time.process_time()
    one_d = solve(scenario.model, scenario.controls, duration_s=scenario.duration_s,
                  start_position_m=scenario.start_position_m,
                  start_speed_mps=scenario.start_speed_mps, dt_s=scenario.dt_s,
                  output_interval_s=scenario.output_interval_s, progress=progress,
                  route_end_m=scenario.route.end_m)
    t_1d, c_1d = time.perf_counter(), time.process_time()
    peaks, times = coupler_peaks(one_d, rule.force)
    window = select_window(rule, vehicle_kinds=[v.kind for v in scenario.model.vehicles],
                           coupler_peak_n=peaks, coupler_peak_time_s=times,
                           run_end_s=scenario.duration_s)
    places = list(window.vehicles)
    vehicles = consist_vehicles(scenario, places, locomotives=True,
                                max_vehicles=MAX_WINDOW_VEHICLES)
    shoes = _shoe_brakes(scenario, places)
    start = start_mixed(scenario.model, scenario.controls, window,
                        start_position_m=scenario.start_position_m,
                        start_speed_mps=scenario.start_speed_mps, step_s=settings.step_s,
                        record_interval_s=scenario.output_interval_s, progress=progress)
    t_lead, c_lead = time.perf_counter(), time.process_time()
    first, last = start.first, start.last
    rows = scenario.model.connections[first:last]
    mixed = build_mixed_3d(start, vehicles, scenario.route, settings=settings, rows=rows,
                           shoe_brakes=shoes)
    t_build, c_build = time.perf_counter(), time.process_time()
    span = window.end_s - window.start_s
    histories = mixed.consist.run(span, output_interval_s=settings.output_interval_s,
                                  progress=progress)
    t_3d, c_3d = time.perf_counter(), time.process_time()
    # the 3-D vehicles are numbered from 1 in the histories; their consist places:
    histories["time_s"] = histories["time_s"] + window.start_s
    distance = histories["distance_m"]
    curvature = scenario.route.curvature(np.clip(distance, scenario.route.start_m,
                                                 scenario.route.end_m))
    side = outer_side(curvature)
    wheels = wheel_maxima(histories, distance_m=distance, outer_side=side)
    for w in wheels:
        w["place"] = places[w["vehicle"] - 1]
    names = tuple(criteria) if criteria is not None else tuple(CRITERIA)
    verdicts = evaluate(names, wheels)
    coupling = mixed.coupling.history()
    from trainsim3d.mbs.system import EXUDYN_VERSION

    wall = time.perf_counter() - started
    metrics = {
        "scenario": scenario.name, "scenario_file": str(scenario.path),
        "source": scenario.source, "route": str(scenario.route_path), "fidelity": "mixed",
        "vehicles_1d": scenario.model.n_vehicles,
        "window": {"vehicles": places, "reason": window.reason,
                   "focus_coupler": window.focus_coupler, "focus_vehicle": window.focus_vehicle,
                   "peak_time_s": window.peak_time_s},
        "span_s": [window.start_s, window.end_s],
        "vehicles": len(vehicles), "vehicle_names": [v.name for v in vehicles],
        "bodies": mixed.consist.n_bodies, "contacts": mixed.consist.n_contacts,
        "duration_s": span, "settle_s": settings.settle_s,
        "outer_side": side,
        "min_radius_m": (float(1.0 / np.max(np.abs(curvature)))
                         if np.max(np.abs(curvature)) > CURVE_MIN_CURVATURE_1PM else None),
        "wheels": wheels,
        "criteria": [{"name": v.name, "metric": v.metric, "source": v.source,
                      "status": v.status, "limit": v.limit, "value": v.value, "where": v.where,
                      "pass": v.passed} for v in verdicts],
        "coupling": {"step_s": settings.step_s, "substeps_1d": start.coupling.substeps,
                     "exchanges": start.coupling.exchanges,
                     "position_offset_m": [float(x) for x in mixed.offset_m[0]]},
        "settings": {k: (list(v) if isinstance(v, tuple) else v)
                     for k, v in asdict(settings).items()},
        "wall_s": wall,
        "wall_split_s": {"1d_pass": t_1d - started, "1d_to_window": t_lead - t_1d,
                         "build_3d": t_build - t_lead, "mixed_run": t_3d - t_build},
        # CPU time of this process (the machine may be shared: wall times include waiting)
        "cpu_split_s": {"1d_pass": c_1d - cpu_started, "1d_to_window": c_lead - c_1d,
                        "build_3d": c_build - c_lead, "mixed_run": c_3d - c_build},
        "code_version": {"trainsim3d": __version__, "git": git_revision(),
                         "exudyn": EXUDYN_VERSION, "python": platform.python_version()},
        "inputs": scenario.raw,
    }
    out = None
    if output_dir is not None:
        from trainsim3d.report.mixed_report import write_mixed_run

        out = write_mixed_run(Path(output_dir), histories, metrics, one_d=one_d,
                              coupling=coupling, window=window,
                              meshes=mixed.consist.meshes() if plots else None, plots=plots)
    return MixedRun(window=window, histories=histories, coupling=coupling, metrics=metrics,
                    one_d=one_d, output_dir=out)
