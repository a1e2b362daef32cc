"""Reader of measured-run packages, format version 1 (``docs/measured-run-format.md``).

A package is a folder with ``run.toml``, ``track.csv`` (GIS features), ``controls.csv`` (the
handwritten control log) and ``recorded.csv`` (the electronic recorder). Every defect (missing
file or column, NaN, non-monotonic time or kilometre points, values out of range, an
instrumented coupler that does not exist, a record whose units do not fit together, a gap in
the record) is reported with the file, row (as a text editor counts lines: the header is line
1) or key, and values in the file's units. The checks are made on the file's values; the
:class:`MeasuredRun` holds SI (metres, m/s, newtons, seconds), converted once here.

The record's units are checked for plausibility, since a column written in the wrong unit is
otherwise silently wrong (metres read as kilometres) or makes a replay run for weeks (times in
milliseconds): the kilometre points must advance by the distance the speeds give over the
times, ``d(-1) - d(0) = sum 0.5 (v_i + v_i+1) (t_i+1 - t_i) / 3600`` (km, km/h, s), to within
a speedometer's error. The ratio of the two names the mistake: about 1000 for kilometre points
in metres, 3.6 for speeds in m/s, 1/1000 for times in milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.params.csvfile import read_csv_rows
from trainsim3d.params.schema import Field, check_table, read_toml
from trainsim3d.track.alignment import Alignment
from trainsim3d.track.gis import GisFeatures, read_gis_features
from trainsim3d.track.routes import alignment_from_gis
from trainsim3d.units import kmh_to_mps

VEHICLE_TYPE_FIELDS = (
    Field("kind", "str", choices=("locomotive", "wagon")),
    Field("mass_kg", min=1000.0, max=400000.0, unit="kg"),
    Field("length_m", min=2.0, max=60.0, unit="m"),
    Field("davis_c0_N_per_kg", min=0.0, max=0.1, unit="N/kg"),
    Field("davis_cv_Ns_per_m_kg", min=0.0, max=0.01, unit="N s/(m kg)"),
    Field("davis_ca_Ns2_per_m2_kg", min=0.0, max=0.001, unit="N s^2/(m^2 kg)"),
    Field("coupler_stiffness_N_per_m", min=1e5, max=1e11, unit="N/m"),
    Field("coupler_damping_Ns_per_m", min=0.0, max=1e10, unit="N s/m"),
    Field("coupler_slack_m", min=0.0, max=0.5, unit="m"),
    Field("max_air_brake_N", min=0.0, max=1e6, unit="N"),
    Field("max_traction_N", required=False, default=0.0, min=0.0, max=2e6, unit="N"),
    Field("max_traction_power_W", required=False, default=0.0, min=0.0, max=5e7, unit="W"),
    Field("max_dynamic_brake_N", required=False, default=0.0, min=0.0, max=2e6, unit="N"),
    Field("max_dynamic_brake_power_W", required=False, default=0.0, min=0.0, max=5e7, unit="W"),
    Field("notches", "int", required=False, default=0, min=1, max=100),
    Field("wheelbase_m", required=False, default=0.0, min=0.0, max=40.0, unit="m"),
)
RUN_FIELDS = (
    Field("name", "str"), Field("description", "str", required=False, default=""),
    Field("format_version", "int", min=1, max=1),
    Field("start", "table"), Field("brakes", "table"), Field("model", "table"),
    Field("instrumentation", "table"), Field("consist", "any"), Field("vehicle_types", "table"),
)
START_FIELDS = (Field("position_km", min=-1e4, max=1e5, unit="km"),
                Field("speed_kmh", min=0.0, max=400.0, unit="km/h"))
BRAKE_FIELDS = (Field("system", "str", choices=("ecp", "pneumatic")),
                Field("full_application_s", min=0.1, max=600.0, unit="s"),
                Field("propagation_speed_mps", required=False, default=280.0, min=1.0,
                      max=400.0, unit="m/s"))
MODEL_FIELDS = (Field("coupler", "str", choices=("linear_slack",)),
                Field("curve_resistance", "str", choices=("600_over_R", "chou_xia", "none")),
                Field("aerodynamic", "str", choices=("lead_vehicle_total_mass", "per_vehicle",
                                                     "none")))
CONSIST_FIELDS = (Field("type", "str"), Field("count", "int", min=1, max=1000),
                  Field("traction_group", "int", required=False, default=1, min=1, max=9))
CONTROL_COLUMNS = ("km", "trac1_notch", "trac2_notch", "brake", "speed_kmh")
RECORD_COLUMNS = ("time_s", "distance_km", "speed_kmh", "coupler_A_kN", "brake_cylinder_frac")
# Record plausibility. The ratio (distance run) / (distance from speed x time) of a sound record
# is 1 within the speedometer's error (a few per cent; wheel wear and slip stay below 10 %):
# outside RATIO_OK the units do not fit together. The mistakes named: kilometre points in
# metres (ratio 1000), speeds in m/s (3.6), times in milliseconds (1/1000), each accepted
# within a factor 1.4 either way of its ratio (between the nearest two, 3.6 and 1, lies 1.9).
RATIO_OK = (0.75, 1.33)
UNIT_MISTAKES = ((1000.0, "distance_km", "metres instead of kilometres"),
                 (3.6, "speed_kmh", "m/s instead of km/h"),
                 (1e-3, "time_s", "milliseconds instead of seconds"))
RATIO_CHECK_MIN_KM = 0.05  # below this distance (both ways) a record is at standstill: no check
# The recorder samples every second; a dropout of some minutes still replays, a longer gap is
# two records in one file (or a clock jump), and simulating through it would take hours.
MAX_RECORD_GAP_S = 600.0
MAX_RECORD_SPAN_S = 86400.0  # a trial run's record covers hours, not days
# The record starts where [start] says (the format: the lead vehicle's centre at position_km
# when the record starts): its first sample may differ by the recorder's first interval and
# the rounding of the start state, not by more than these.
START_MISMATCH_KM = 0.1
START_MISMATCH_KMH = 5.0


@dataclass(frozen=True)
class Consist:
    type: str
    count: int
    traction_group: int


@dataclass(frozen=True)
class MeasuredRun:
    """A measured-run package, checked and converted to SI.

    ``controls``: the control log, arrays ``position_m`` (the logged kilometre points),
    ``trac1_notch``, ``trac2_notch``, ``brake`` (0..1) and ``speed_mps`` (the speed written).
    ``recorded``: the record, arrays ``time_s``, ``position_m`` (lead vehicle's centre),
    ``speed_mps``, ``coupler_A_n`` (tension positive) and, if recorded,
    ``brake_cylinder_frac``; both hold ``line``, each row's line in its file (header = 1).
    ``track`` is in metres (:class:`GisFeatures`), as track.csv gives it; ``route`` is the
    one :class:`~trainsim3d.track.alignment.Alignment` built from it (as a GIS route is
    loaded for a scenario: :func:`~trainsim3d.track.routes.alignment_from_gis`), from which
    a replay takes its profile. The vehicle types keep the format's SI keys."""

    path: Path
    name: str
    description: str
    start_position_m: float
    start_speed_mps: float
    brake_system: str
    full_application_s: float
    propagation_speed_mps: float
    coupler_model: str
    curve_resistance: str
    aerodynamic: str
    coupler_a: int
    consist: tuple
    vehicle_types: dict
    track: GisFeatures
    route: Alignment
    controls: dict  # SI column -> np.ndarray (see the class docstring)
    recorded: dict  # SI column -> np.ndarray

    @property
    def vehicle_count(self) -> int:
        return sum(c.count for c in self.consist)

    def vehicle_type_names(self) -> list[str]:
        names = []
        for c in self.consist:
            names.extend([c.type] * c.count)
        return names

    def traction_groups(self) -> list[int]:
        groups = []
        for c in self.consist:
            groups.extend([c.traction_group] * c.count)
        return groups


def read_numeric_csv(path: Path, columns: tuple[str, ...], *, required: tuple[str, ...] = None
                     ) -> dict[str, np.ndarray]:
    """Read a CSV of numbers with named columns; NaN, text and missing columns are errors.

    The result also holds ``"line"``: each data row's line number in the file (header = 1),
    blank lines skipped, for the messages of later checks."""
    required = columns if required is None else required
    header, rows = read_csv_rows(path, expected=",".join(columns))
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}; expected "
                         f"{','.join(columns)}, got {','.join(header)}")
    index = {c: header.index(c) for c in columns if c in header}
    data: dict[str, list[float]] = {c: [] for c in index}
    lines = []
    for row_no, row in enumerate(rows, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        lines.append(row_no)
        for c, j in index.items():
            cell = row[j].strip() if j < len(row) else ""
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"{path}: row {row_no}, column {c}: expected a number, "
                                 f"got {cell!r}") from None
            if not math.isfinite(value):
                raise InputError(f"{path}: row {row_no}, column {c}: value is {cell!r}; "
                                 "expected a finite number")
            data[c].append(value)
    out = {c: np.array(vals, dtype=float) for c, vals in data.items()}
    if not out or len(next(iter(out.values()))) == 0:
        raise InputError(f"{path}: no data rows")
    out["line"] = np.array(lines, dtype=int)
    return out


def _check_range(path, table, name, low, high, unit):
    values = table[name]
    bad = np.flatnonzero((values < low) | (values > high))
    if bad.size:
        row = int(table["line"][bad[0]])
        raise InputError(f"{path}: row {row}, column {name}: {values[bad[0]]:g} {unit} is out of "
                         f"range; expected [{low:g}, {high:g}] {unit} (a unit mistake?)")


def _check_increasing(path, table, name, *, strict):
    values = table[name]
    steps = np.diff(values)
    bad = np.flatnonzero(steps <= 0 if strict else steps < 0)
    if bad.size:
        row = int(table["line"][bad[0] + 1])
        word = "increase" if strict else "not decrease"
        raise InputError(f"{path}: row {row}, column {name}: must {word} "
                         f"({values[bad[0] + 1]:g} after {values[bad[0]]:g})")


def check_no_conflicting_controls(path: Path, controls: dict) -> None:
    """Two rows at one kilometre point must not set different controls (the later would
    silently override the earlier)."""
    km = controls["km"]
    settings = np.column_stack([controls[c] for c in ("trac1_notch", "trac2_notch", "brake")])
    for j in np.flatnonzero(np.diff(km) == 0):
        if not np.array_equal(settings[j], settings[j + 1]):
            a, b = int(controls["line"][j]), int(controls["line"][j + 1])
            raise InputError(f"{path}: rows {a} and {b} set different controls at the same "
                             f"kilometre point {km[j]:g} km; expected one row per point")


def check_record(path: Path, recorded: dict) -> None:
    """Units and times of a record (values in the file's units: s, km, km/h).

    First a known unit mistake (:func:`record_unit_ratio` near one of ``UNIT_MISTAKES``),
    then gaps and span (:func:`check_record_times`), then any other disagreement of distance
    and speed."""
    ratio = record_unit_ratio(recorded)
    for expected, column, mistake in UNIT_MISTAKES:
        if expected / 1.4 <= ratio <= expected * 1.4:
            raise InputError(f"{path}: column {column} looks like {mistake}: "
                             f"{_ratio_facts(recorded, ratio)}")
    check_record_times(path, recorded)
    if not RATIO_OK[0] <= ratio <= RATIO_OK[1]:
        raise InputError(f"{path}: columns distance_km, speed_kmh and time_s do not fit "
                         f"together (a unit mistake?): {_ratio_facts(recorded, ratio)}")


def record_unit_ratio(recorded: dict) -> float:
    """(distance run) / (distance from speed x time) of a record in the file's units; 1.0
    for a record at standstill (below :data:`RATIO_CHECK_MIN_KM` both ways)."""
    t, d, v = recorded["time_s"], recorded["distance_km"], recorded["speed_kmh"]
    if t.size < 2:
        return 1.0
    run_km = float(d[-1] - d[0])
    speed_km = float(np.sum(0.5 * (np.abs(v[1:]) + np.abs(v[:-1])) * np.diff(t))) / 3600.0
    if max(run_km, speed_km) < RATIO_CHECK_MIN_KM:
        return 1.0
    return run_km / speed_km if speed_km > 0 else math.inf


def _ratio_facts(recorded: dict, ratio: float) -> str:
    t, d, v = recorded["time_s"], recorded["distance_km"], recorded["speed_kmh"]
    run_km = float(d[-1] - d[0])
    speed_km = float(np.sum(0.5 * (np.abs(v[1:]) + np.abs(v[:-1])) * np.diff(t))) / 3600.0
    return (f"distance_km advances by {run_km:.6g} (from {d[0]:g} to {d[-1]:g}) while "
            f"speed_kmh (mean {float(np.mean(np.abs(v))):.4g}) over time_s {t[0]:g} to "
            f"{t[-1]:g} gives {speed_km:.6g} km (ratio {ratio:.4g}; expected 1 within "
            f"{RATIO_OK[0]:g} to {RATIO_OK[1]:g})")


def check_record_times(path: Path, recorded: dict) -> None:
    """No gap longer than :data:`MAX_RECORD_GAP_S`, no record longer than
    :data:`MAX_RECORD_SPAN_S`."""
    t = recorded["time_s"]
    steps = np.diff(t)
    if steps.size and float(steps.max()) > MAX_RECORD_GAP_S:
        j = int(np.argmax(steps))
        raise InputError(f"{path}: row {int(recorded['line'][j + 1])}, column time_s: a gap of "
                         f"{steps[j]:g} s ({t[j]:g} s to {t[j + 1]:g} s); the recorder samples "
                         f"every second and gaps up to {MAX_RECORD_GAP_S:g} s are replayed "
                         "(two records in one file, or times in milliseconds?)")
    span = float(t[-1] - t[0])
    if span > MAX_RECORD_SPAN_S:
        raise InputError(f"{path}: column time_s: the record spans {span:g} s (from {t[0]:g} s to "
                         f"{t[-1]:g} s); expected at most {MAX_RECORD_SPAN_S:g} s (one trial run; "
                         "times in milliseconds?)")


def check_on_track(track: GisFeatures, *, start_km: float, recorded: dict, toml_path: Path,
                   record_path: Path) -> None:
    """The lead vehicle's start and recorded kilometre points lie on the track of track.csv
    (from its first to its last feature): beyond it the gradient and curvature would be
    guesses, and the replay would go on silently."""
    lo, hi = track.start_m / 1000.0, track.end_m / 1000.0
    where = f"(track.csv covers km {lo:g} to {hi:g})"
    if not lo <= start_km <= hi:
        raise InputError(f"{toml_path} [start] position_km: {start_km:g} km is off the track "
                         f"{where}")
    d = recorded["distance_km"]
    off = np.flatnonzero((d < lo) | (d > hi))
    if off.size:
        j = int(off[0])
        raise InputError(f"{record_path}: row {int(recorded['line'][j])}, column distance_km: "
                         f"{d[j]:g} km is off the track {where}")


def check_start_matches_record(start: dict, recorded: dict, *, toml_path: Path,
                               record_path: Path) -> None:
    """The record's first sample is the start state of run.toml (file units: km, km/h)."""
    line = int(recorded["line"][0])
    d0, v0 = float(recorded["distance_km"][0]), float(recorded["speed_kmh"][0])
    if abs(d0 - start["position_km"]) > START_MISMATCH_KM:
        raise InputError(f"{record_path}: row {line}, column distance_km: the record starts at "
                         f"{d0:g} km but {toml_path.name} [start] position_km is "
                         f"{start['position_km']:g} km; expected the same point (within "
                         f"{START_MISMATCH_KM:g} km)")
    if abs(v0 - start["speed_kmh"]) > START_MISMATCH_KMH:
        raise InputError(f"{record_path}: row {line}, column speed_kmh: the record starts at "
                         f"{v0:g} km/h but {toml_path.name} [start] speed_kmh is "
                         f"{start['speed_kmh']:g} km/h; expected the same speed (within "
                         f"{START_MISMATCH_KMH:g} km/h)")


def load_measured_run(path: str | Path) -> MeasuredRun:
    """Read and check a measured-run package folder."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path}: not a measured-run folder (expected run.toml, track.csv, "
                         "controls.csv, recorded.csv)")
    toml_path = path / "run.toml"
    raw = read_toml(toml_path)
    top = check_table(raw, RUN_FIELDS, where=str(toml_path))
    start = check_table(top["start"], START_FIELDS, where=f"{toml_path} [start]")
    brakes = check_table(top["brakes"], BRAKE_FIELDS, where=f"{toml_path} [brakes]")
    model = check_table(top["model"], MODEL_FIELDS, where=f"{toml_path} [model]")
    instr = check_table(top["instrumentation"], (Field("coupler_A", "int", min=1),),
                        where=f"{toml_path} [instrumentation]")
    types = {}
    for name, table in top["vehicle_types"].items():
        where = f"{toml_path} [vehicle_types.{name}]"
        vt = check_table(table, VEHICLE_TYPE_FIELDS, where=where)
        if vt["kind"] == "locomotive":
            for key in ("max_traction_N", "max_traction_power_W", "notches"):
                if not vt[key]:
                    raise InputError(f"{where}: a locomotive needs '{key}' > 0")
        types[name] = vt
    if not isinstance(top["consist"], list) or not top["consist"]:
        raise InputError(f"{toml_path}: [[consist]] must list the vehicles front to rear")
    consist = []
    for i, entry in enumerate(top["consist"], start=1):
        c = check_table(entry, CONSIST_FIELDS, where=f"{toml_path} [[consist]] #{i}")
        if c["type"] not in types:
            from trainsim3d.errors import closest_name

            raise InputError(f"{toml_path} [[consist]] #{i}: unknown vehicle type "
                             f"'{c['type']}'{closest_name(c['type'], types)}; defined: "
                             f"{', '.join(types)}")
        consist.append(Consist(c["type"], c["count"], c["traction_group"]))
    n_vehicles = sum(c.count for c in consist)
    if instr["coupler_A"] > n_vehicles - 1:
        raise InputError(f"{toml_path} [instrumentation] coupler_A: coupler {instr['coupler_A']} "
                         f"does not exist; the train of {n_vehicles} vehicles has couplers "
                         f"1..{n_vehicles - 1}")
    track = read_gis_features(path / "track.csv")
    controls = read_numeric_csv(path / "controls.csv", CONTROL_COLUMNS)
    cpath = path / "controls.csv"
    _check_increasing(cpath, controls, "km", strict=False)
    _check_range(cpath, controls, "brake", 0.0, 1.0, "(fraction)")
    _check_range(cpath, controls, "speed_kmh", 0.0, 400.0, "km/h")
    for col in ("trac1_notch", "trac2_notch"):
        vals = controls[col]
        if np.any(vals != np.round(vals)):
            j = int(np.flatnonzero(vals != np.round(vals))[0])
            raise InputError(f"{cpath}: row {int(controls['line'][j])}, column {col}: notches "
                             f"are whole numbers, got {vals[j]:g}")
        max_notch = max((t["notches"] for t in types.values() if t["kind"] == "locomotive"),
                        default=0)
        _check_range(cpath, controls, col, -max_notch, max_notch, "(notch)")
    check_no_conflicting_controls(cpath, controls)
    recorded = read_numeric_csv(path / "recorded.csv", RECORD_COLUMNS,
                                required=RECORD_COLUMNS[:4])
    rpath = path / "recorded.csv"
    _check_increasing(rpath, recorded, "time_s", strict=True)
    _check_increasing(rpath, recorded, "distance_km", strict=False)
    _check_range(rpath, recorded, "speed_kmh", -1.0, 400.0, "km/h")
    _check_range(rpath, recorded, "coupler_A_kN", -20000.0, 20000.0, "kN")
    if "brake_cylinder_frac" in recorded:
        _check_range(rpath, recorded, "brake_cylinder_frac", -0.1, 1.1, "(fraction)")
    check_record(rpath, recorded)
    check_on_track(track, start_km=start["position_km"], recorded=recorded,
                   toml_path=toml_path, record_path=rpath)
    check_start_matches_record(start, recorded, toml_path=toml_path, record_path=rpath)
    return MeasuredRun(
        path=path, name=top["name"], description=top["description"],
        start_position_m=start["position_km"] * 1000.0,
        start_speed_mps=kmh_to_mps(start["speed_kmh"]),
        brake_system=brakes["system"], full_application_s=brakes["full_application_s"],
        propagation_speed_mps=brakes["propagation_speed_mps"],
        coupler_model=model["coupler"], curve_resistance=model["curve_resistance"],
        aerodynamic=model["aerodynamic"], coupler_a=instr["coupler_A"], consist=tuple(consist),
        vehicle_types=types, track=track, route=alignment_from_gis(track),
        controls=controls_si(controls),
        recorded=record_si(recorded))


def controls_si(controls: dict) -> dict:
    """The control log's columns (file units: km, km/h) in SI."""
    return {"position_m": controls["km"] * 1000.0, "trac1_notch": controls["trac1_notch"],
            "trac2_notch": controls["trac2_notch"], "brake": controls["brake"],
            "speed_mps": kmh_to_mps(controls["speed_kmh"]), "line": controls["line"]}


def record_si(recorded: dict) -> dict:
    """The record's columns (file units: s, km, km/h, kN) in SI."""
    out = {"time_s": recorded["time_s"], "position_m": recorded["distance_km"] * 1000.0,
           "speed_mps": kmh_to_mps(recorded["speed_kmh"]),
           "coupler_A_n": recorded["coupler_A_kN"] * 1000.0, "line": recorded["line"]}
    if "brake_cylinder_frac" in recorded:
        out["brake_cylinder_frac"] = recorded["brake_cylinder_frac"]
    return out
