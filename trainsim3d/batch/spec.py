"""Batch files (``*.toml`` with a ``[batch]`` section): a base scenario and what to vary.

Layout::

    [meta]        name, source, description
    [batch]       scenario (a name in scenarios/ or a path relative to the batch file),
                  fidelity ("1d", "3d": every vehicle 3-D, "mixed": a 3-D window in the
                  1-D train; default: the base scenario's own; a fidelity other than the
                  scenario's is set on every run as the override scenario.fidelity),
                  timeout_s (optional per-run limit), criteria (names registered in
                  trainsim3d.metrics.criteria: their limits join [[limits]], and runs with
                  3-D vehicles are judged by them, by every registered one if none is named)
    [fixed]       "dotted.key" = value: overrides applied to every run
    [vary]        "dotted.key" = [v1, v2, ...] or {start, stop, step} or {start, stop, num}:
                  the full factorial of all entries
    [zip]         "dotted.key" = [...]: lists of one length, taken together (row i of each),
                  crossed with [vary]
    [sample]      count, seed, and "dotted.key" = {distribution = NAME, <parameters>}
                  (names in trainsim3d.batch.distributions): ``count`` random samples, each
                  crossed with the grid of [vary] x [zip]
    [statistics]  confidence (0.95), target_width (width of the exceedance interval at which
                  sampling stops), first (runs before the first check), step (runs per round);
                  the budget is [sample] count; no [vary]/[zip] grid with it
    [[limits]]    metric, value, direction ("above": exceeded when metric > value, or
                  "below"), source: the criteria drawn on the plots and counted by statistics

Dotted keys are those of the scenario overrides: ``scenario.start_speed_kmh``,
``driving.2.brake_pipe_reduction_kpa`` (1-based entry), ``vehicles.c80.vehicle.mass_kg``.
Sample *i* is drawn from ``numpy.random.default_rng([seed, i])``, so raising the count keeps the
earlier samples (and their run ids). A run id is the first 16 hex digits of the SHA-256 of the
resolved inputs (the scenario after its overrides and the digests of the vehicle and route
files it reads) and the code version.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trainsim3d.batch import adapter
from trainsim3d.batch.distributions import check_distribution, draw
from trainsim3d.provenance import code_version
from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.datapath import find_data_file
from trainsim3d.params.schema import Field, check_table, read_toml

SECTIONS = ("meta", "batch", "fixed", "vary", "zip", "sample", "statistics", "limits")
FIDELITIES = ("1d", "3d", "mixed")
META = (Field("name", "str"), Field("source", "str", required=False, default=""),
        Field("description", "str", required=False, default=""))
BATCH = (Field("scenario", "str"),
         Field("fidelity", "str", required=False, default=None, choices=FIDELITIES),
         Field("timeout_s", required=False, default=None, min=0.0, min_inclusive=False),
         Field("criteria", "any", required=False, default=()))
STATISTICS = (Field("confidence", required=False, default=0.95, min=0.5, max=0.9999),
              Field("target_width", required=False, default=None, min=0.0,
                    min_inclusive=False, max=1.0),
              Field("first", "int", required=False, default=20, min=1),
              Field("step", "int", required=False, default=20, min=1))
LIMIT = (Field("metric", "str"), Field("value"),
         Field("direction", "str", required=False, default="above", choices=("above", "below")),
         Field("source", "str", required=False, default=""))


@dataclass(frozen=True)
class Limit:
    """A criterion: ``metric`` is exceeded when above (or below) ``value``."""

    metric: str
    value: float
    direction: str = "above"
    source: str = ""

    def exceeded(self, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        return values > self.value if self.direction == "above" else values < self.value


@dataclass(frozen=True)
class RunSpec:
    """One concrete run: its id, all overrides, and the values of the varied keys."""

    index: int
    run_id: str
    overrides: dict
    varied: dict
    sample: int | None = None


@dataclass(frozen=True)
class BatchSpec:
    """A checked batch file. :meth:`runs` expands it into concrete runs."""

    path: Path
    name: str
    source: str
    description: str
    scenario_path: Path
    fidelity: str
    timeout_s: float | None
    fixed: dict
    grid: tuple  # ((key, ...), [(value, ...), ...]) per axis: single keys or a zip group
    samples: dict  # key -> distribution spec
    sample_count: int
    sample_seed: int
    statistics: dict | None
    limits: tuple = ()
    raw: dict = field(default_factory=dict)
    criteria: tuple = ()

    @property
    def varied_keys(self) -> list[str]:
        keys = [k for axis_keys, _ in self.grid for k in axis_keys]
        return keys + list(self.samples)

    @property
    def grid_size(self) -> int:
        return math.prod(len(values) for _, values in self.grid)

    def size(self, sample_count: int | None = None) -> int:
        n = self.sample_count if sample_count is None else sample_count
        return self.grid_size * (max(n, 1) if self.samples else 1)

    def sample(self, i: int) -> dict:
        """The values of sample *i* (from ``numpy.random.default_rng([seed, i])``)."""
        rng = np.random.default_rng([self.sample_seed, i])
        return {k: draw(d, rng) for k, d in self.samples.items()}

    def runs(self, sample_count: int | None = None) -> list[RunSpec]:
        """The concrete runs, grid-major then sample; ``sample_count`` (at most the file's
        count) gives the first samples only, as the stopping rule asks for them."""
        n_samples = self.sample_count if sample_count is None else sample_count
        if self.samples and not 0 <= n_samples <= self.sample_count:
            raise InputError(f"{self.path}: asked for {n_samples} samples, the budget is "
                             f"{self.sample_count}")
        axes = [[dict(zip(keys, row)) for row in rows] for keys, rows in self.grid]
        points = [dict(kv for part in combo for kv in part.items())
                  for combo in itertools.product(*axes)] if axes else [{}]
        sample_ids = list(range(n_samples)) if self.samples else [None]
        version = code_version()
        runs = []
        for point in points:
            for s in sample_ids:
                varied = dict(point)
                if s is not None:
                    varied.update(self.sample(s))
                overrides = {**self.fixed, **varied}
                inputs = adapter.resolved_inputs(self.scenario_path, overrides,
                                                 where=str(self.path))
                runs.append(RunSpec(index=len(runs), run_id=run_id(inputs, version),
                                    overrides=overrides, varied=varied, sample=s))
        return runs


def criteria_limits(names, *, where: str) -> tuple[Limit, ...]:
    """The limits of the named criteria of :mod:`trainsim3d.metrics.criteria`, with the
    source and whether the value is confirmed or recalled."""
    from trainsim3d.metrics.criteria import CRITERIA
    from trainsim3d.errors import unknown_name_error

    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise InputError(f"{where}: expected a list of criterion names, got {names!r}")
    limits = []
    for name in names:
        if name not in CRITERIA:
            raise unknown_name_error("criterion", name, CRITERIA, where=where)
        for lim in CRITERIA[name].limits:
            limits.append(Limit(metric=lim.metric, value=lim.value,
                                direction="above" if lim.upper else "below",
                                source=f"{name}: {lim.source} ({lim.evaluation}; "
                                       f"{lim.status})"))
    return tuple(limits)


def run_id(inputs: dict, version: str) -> str:
    """First 16 hex digits of the SHA-256 of the resolved inputs and the code version."""
    text = json.dumps({"inputs": inputs, "code_version": version}, sort_keys=True,
                      default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _clean(value: float) -> float:
    """A range point without the binary noise of start + i * step (12 significant digits)."""
    return float(f"{value:.12g}")


def _axis_values(key: str, value, where: str) -> list:
    if isinstance(value, list):
        if not value:
            raise InputError(f"{where} '{key}': empty list")
        return list(value)
    if isinstance(value, dict):
        start, stop = value.get("start"), value.get("stop")
        unknown = set(value) - {"start", "stop", "step", "num"}
        if unknown or not isinstance(start, (int, float)) or not isinstance(stop, (int, float)):
            raise InputError(f"{where} '{key}': a range is {{start, stop, step}} or "
                             f"{{start, stop, num}} with numbers, got {value!r}")
        if ("step" in value) == ("num" in value):
            raise InputError(f"{where} '{key}': give exactly one of step or num")
        if "num" in value:
            num = value["num"]
            if not isinstance(num, int) or num < 1:
                raise InputError(f"{where} '{key}': num must be an integer >= 1")
            return [_clean(v) for v in np.linspace(start, stop, num)]
        step = value["step"]
        if not isinstance(step, (int, float)) or step == 0 or (stop - start) / step < 0:
            raise InputError(f"{where} '{key}': step must be non-zero and lead from start "
                             f"to stop")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        if count > 100000:
            raise InputError(f"{where} '{key}': {count} points; at most 100000")
        if all(isinstance(v, int) for v in (start, stop, step)):
            return [start + i * step for i in range(count)]
        return [_clean(start + i * step) for i in range(count)]
    raise InputError(f"{where} '{key}': expected a list or a range table, got {value!r}")


def scenario_fidelity(scenario_path: Path) -> str:
    """The fidelity a scenario file runs at by itself: its ``[scenario] fidelity``, else
    "mixed" with a ``[window]``, else "1d" (the scenario loader's rule)."""
    raw = read_toml(scenario_path)
    own = raw.get("scenario", {}).get("fidelity") if isinstance(raw.get("scenario"), dict) \
        else None
    return own if isinstance(own, str) else ("mixed" if "window" in raw else "1d")


def _fidelity(asked: str | None, scenario_path: Path, fixed: dict, varied: list[str], *,
              where: str) -> str:
    """The batch's fidelity; a fidelity other than the scenario's becomes the override
    ``scenario.fidelity`` in *fixed* (so it is part of every run's inputs and id)."""
    if "scenario.fidelity" in varied:
        raise InputError(f"{where}: 'scenario.fidelity' cannot be varied (one fidelity per "
                         "batch: set [batch] fidelity)")
    own = fixed.get("scenario.fidelity", scenario_fidelity(scenario_path))
    if asked is None:
        return own
    if "scenario.fidelity" in fixed and fixed["scenario.fidelity"] != asked:
        raise InputError(f"{where}: [batch] fidelity '{asked}' and [fixed] 'scenario.fidelity'"
                         f" = {fixed['scenario.fidelity']!r} disagree")
    if asked != own:
        fixed["scenario.fidelity"] = asked
    return asked


def find_batch_file(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    found = find_data_file("scenarios", path)  # a name along the search path
    if found is not None:
        return found
    raise InputError(f"{path}: batch file not found")


def load_batch(name_or_path: str | Path) -> BatchSpec:
    """Read and check a batch file; every error names the file and the key."""
    path = find_batch_file(name_or_path)
    raw = read_toml(path)
    where = str(path)
    for key in raw:
        if key not in SECTIONS:
            raise InputError(f"{where}: unknown section [{key}]{closest_name(key, SECTIONS)}; "
                             f"valid: {', '.join(SECTIONS)}")
    for key in ("meta", "batch"):
        if key not in raw:
            raise InputError(f"{where}: missing section [{key}] (is this a batch file?)")
    meta = check_table(raw["meta"], META, where=f"{where} [meta]")
    batch = check_table(raw["batch"], BATCH, where=f"{where} [batch]")
    scenario_path = (path.parent / batch["scenario"])
    if not scenario_path.is_file():
        scenario_path = adapter.find_scenario(batch["scenario"], where=f"{where} [batch] "
                                              "scenario")
    tables = {}
    for section in ("fixed", "vary", "zip", "sample", "statistics"):
        value = raw.get(section, {})
        if not isinstance(value, dict):
            raise InputError(f"{where}: [{section}] must be a table")
        tables[section] = value
    fixed = dict(tables["fixed"])
    grid = [((key,), [(v,) for v in _axis_values(key, value, f"{where} [vary]")])
            for key, value in tables["vary"].items()]
    if tables["zip"]:
        columns = {k: _axis_values(k, v, f"{where} [zip]") for k, v in tables["zip"].items()}
        lengths = {k: len(v) for k, v in columns.items()}
        if len(set(lengths.values())) != 1:
            raise InputError(f"{where} [zip]: lists of different lengths {lengths}")
        grid.append((tuple(columns), list(zip(*columns.values()))))
    sample_table = dict(tables["sample"])
    count = sample_table.pop("count", None)
    seed = sample_table.pop("seed", None)
    samples = {k: check_distribution(v if isinstance(v, dict) else {}, where=f"{where} "
                                     f"[sample] '{k}'") for k, v in sample_table.items()}
    if samples:
        if not isinstance(count, int) or isinstance(count, bool) or count < 1:
            raise InputError(f"{where} [sample] count: expected an integer >= 1, got {count!r}")
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise InputError(f"{where} [sample] seed: expected an integer >= 0, got {seed!r}")
    elif count is not None or seed is not None:
        raise InputError(f"{where} [sample]: count/seed given but no distribution to sample")
    keys = [k for axis_keys, _ in grid for k in axis_keys] + list(samples)
    batch["fidelity"] = _fidelity(batch["fidelity"], scenario_path, fixed, keys, where=where)
    for key in keys:
        if keys.count(key) > 1:
            raise InputError(f"{where}: '{key}' is varied in more than one place")
        if key in fixed:
            raise InputError(f"{where}: '{key}' is both fixed and varied")
    statistics = None
    if "statistics" in raw:
        if not samples:
            raise InputError(f"{where} [statistics]: needs random samples ([sample])")
        if grid:
            raise InputError(f"{where} [statistics]: the exceedance probability is of one study "
                             "point; give no [vary]/[zip] grid (one batch file per point)")
        statistics = check_table(tables["statistics"], STATISTICS,
                                 where=f"{where} [statistics]")
    limits_raw = raw.get("limits", [])
    if not isinstance(limits_raw, list):
        raise InputError(f"{where}: limits must be given as [[limits]] tables")
    limits = tuple(Limit(**check_table(item, LIMIT, where=f"{where} [[limits]] #{i}"))
                   for i, item in enumerate(limits_raw, start=1))
    limits += criteria_limits(batch["criteria"], where=f"{where} [batch] criteria")
    spec = BatchSpec(path=path, name=meta["name"], source=meta["source"],
                     description=meta["description"], scenario_path=scenario_path,
                     fidelity=batch["fidelity"], timeout_s=batch["timeout_s"], fixed=fixed,
                     grid=tuple(grid), samples=samples, sample_count=count or 0,
                     sample_seed=seed or 0, statistics=statistics, limits=limits, raw=raw,
                     criteria=tuple(batch["criteria"]))
    if spec.size() > 1_000_000:
        raise InputError(f"{where}: {spec.size()} runs; at most 1000000")
    return spec
