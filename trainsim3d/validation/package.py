"""Reader of measured-run packages, format version 1 (``measured-run-format.md``).

A package is a folder with ``run.toml``, ``track.csv`` (GIS features), ``controls.csv`` (the
handwritten control log) and ``recorded.csv`` (the electronic recorder). Every defect (missing
file or column, NaN, non-monotonic time or kilometre points, values out of range, an
instrumented coupler that does not exist) is reported with the file, row or key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.params.csvfile import read_csv_rows
from trainsim3d.params.schema import Field, check_table, read_toml
from trainsim3d.track.gis import GisFeatures, read_gis_features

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


@dataclass(frozen=True)
class Consist:
    type: str
    count: int
    traction_group: int


@dataclass(frozen=True)
class MeasuredRun:
    """A measured-run package, checked and converted (kilometres stay kilometres here, as in
    the files; conversion to SI happens where the model is built)."""

    path: Path
    name: str
    description: str
    start_position_km: float
    start_speed_kmh: float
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
    controls: dict  # column -> np.ndarray
    recorded: dict  # column -> np.ndarray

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
    """Read a CSV of numbers with named columns; NaN, text and missing columns are errors."""
    required = columns if required is None else required
    header, rows = read_csv_rows(path, expected=",".join(columns))
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}; expected "
                         f"{','.join(columns)}, got {','.join(header)}")
    index = {c: header.index(c) for c in columns if c in header}
    data: dict[str, list[float]] = {c: [] for c in index}
    for row_no, row in enumerate(rows, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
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
    return out


def _check_range(path, name, values, low, high, unit):
    bad = np.flatnonzero((values < low) | (values > high))
    if bad.size:
        row = int(bad[0]) + 2
        raise InputError(f"{path}: row {row}, column {name}: {values[bad[0]]:g} {unit} is out of "
                         f"range; expected [{low:g}, {high:g}] {unit} (a unit mistake?)")


def _check_increasing(path, name, values, *, strict):
    steps = np.diff(values)
    bad = np.flatnonzero(steps <= 0 if strict else steps < 0)
    if bad.size:
        row = int(bad[0]) + 3
        word = "increase" if strict else "not decrease"
        raise InputError(f"{path}: row {row}, column {name}: must {word} "
                         f"({values[bad[0] + 1]:g} after {values[bad[0]]:g})")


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
    _check_increasing(cpath, "km", controls["km"], strict=False)
    _check_range(cpath, "brake", controls["brake"], 0.0, 1.0, "(fraction)")
    _check_range(cpath, "speed_kmh", controls["speed_kmh"], 0.0, 400.0, "km/h")
    for col in ("trac1_notch", "trac2_notch"):
        vals = controls[col]
        if np.any(vals != np.round(vals)):
            row = int(np.flatnonzero(vals != np.round(vals))[0]) + 2
            raise InputError(f"{cpath}: row {row}, column {col}: notches are whole numbers, "
                             f"got {vals[row - 2]:g}")
        max_notch = max((t["notches"] for t in types.values() if t["kind"] == "locomotive"),
                        default=0)
        _check_range(cpath, col, vals, -max_notch, max_notch, "(notch)")
    recorded = read_numeric_csv(path / "recorded.csv", RECORD_COLUMNS,
                                required=RECORD_COLUMNS[:4])
    rpath = path / "recorded.csv"
    _check_increasing(rpath, "time_s", recorded["time_s"], strict=True)
    _check_increasing(rpath, "distance_km", recorded["distance_km"], strict=False)
    _check_range(rpath, "speed_kmh", recorded["speed_kmh"], -1.0, 400.0, "km/h")
    _check_range(rpath, "coupler_A_kN", recorded["coupler_A_kN"], -20000.0, 20000.0, "kN")
    if "brake_cylinder_frac" in recorded:
        _check_range(rpath, "brake_cylinder_frac", recorded["brake_cylinder_frac"], -0.1, 1.1,
                     "(fraction)")
    return MeasuredRun(
        path=path, name=top["name"], description=top["description"],
        start_position_km=start["position_km"], start_speed_kmh=start["speed_kmh"],
        brake_system=brakes["system"], full_application_s=brakes["full_application_s"],
        propagation_speed_mps=brakes["propagation_speed_mps"],
        coupler_model=model["coupler"], curve_resistance=model["curve_resistance"],
        aerodynamic=model["aerodynamic"], coupler_a=instr["coupler_A"], consist=tuple(consist),
        vehicle_types=types, track=track, controls=controls, recorded=recorded)
