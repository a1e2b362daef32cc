"""Vehicle parameter files (``vehicles/*.toml``) -> :class:`~trainsim3d.params.specs.VehicleSpec`.

File layout (every number in the unit its key names, or a string with a unit)::

    [meta]        name, source, citation, notes
    [vehicle]     kind, mass_kg, length_m, wheelbase_m (bogie-centre distance)
    [resistance]  law = "davis" (c0_n_per_kg, cv_ns_per_m_kg, ca_ns2_per_m2_kg) or
                  "tbt1407" (a_n_per_kn, b_n_per_kn_kmh, c_n_per_kn_kmh2); curve_law
    [coupler]     model = linear_slack | mt2_friction | elastomer | tabulated, slack_m,
                  stop_deflection_m, stop_stiffness_n_per_m and the model's own keys
    [brake]       law = fixed_force (max_force_n) | blocks (blocks, block_force_max_n,
                  block_friction); fill_time_s, emergency_fill_time_s, release_time_s
    [traction]    locomotives: notches, continuous_notch (true: a continuous handle, so
                  fractional notches are allowed), law = power_limited | table, max_force_n,
                  max_power_w, max_dynamic_brake_n, max_dynamic_brake_power_w,
                  adhesion_coefficient (or table_speed_kmh / table_force_kn ...)

The ``[coupler]`` block describes a whole connection between two vehicles of this type (both
draft gears and the knuckle slack), as the sources give it. Later issues add 3-D blocks
(``[mbs]``, validated by :mod:`trainsim3d.params.mbs`) to the same files; they are kept and
ignored here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params import coupler_layout as cp
from trainsim3d.params.datapath import data_names, describe_search, find_data_file
from trainsim3d.params.overrides import apply_overrides
from trainsim3d.params.resistance_coefficients import (CURVE_RESISTANCE_LAWS,
                                                       curve_resistance_coefficient_n_m,
                                                       tbt1407_to_abc)
from trainsim3d.params.schema import Field, check_sections, check_table, read_toml
from trainsim3d.params.specs import (BLOCK_FRICTION_NAMES, BRAKE_LAWS, FILLING_CURVE_NAMES,
                                     TRACTION_LAWS, VEHICLE_KINDS, BrakeSpec, TractionSpec,
                                     VehicleSpec)

LONGITUDINAL_SECTIONS = ("meta", "vehicle", "resistance", "coupler", "brake", "traction")
THREE_D_SECTIONS = ("mbs", "body", "bogie", "side_frame", "bolster", "wheelset", "suspension",
                    "primary", "secondary", "coupler_3d", "wheel", "geometry")

META = (Field("name", "str"), Field("source", "str"), Field("citation", "str", required=False,
                                                                 default=""),
        Field("notes", "str", required=False, default=""))
VEHICLE = (Field("kind", "str", choices=VEHICLE_KINDS),
           Field("mass_kg", min=500.0, max=500000.0, dimension="mass", unit="kg"),
           Field("length_m", min=2.0, max=80.0, dimension="length", unit="m"),
           Field("wheelbase_m", required=False, default=0.0, min=0.0, max=60.0,
                 dimension="length", unit="m"))
RES_DAVIS = (Field("law", "str", choices=("davis", "tbt1407")),
             Field("c0_n_per_kg", min=0.0, max=0.2), Field("cv_ns_per_m_kg", min=0.0, max=0.01),
             Field("ca_ns2_per_m2_kg", min=0.0, max=1e-3, required=False, default=0.0),
             Field("curve_law", "str", choices=CURVE_RESISTANCE_LAWS, required=False,
                   default="600_over_R"))
RES_TBT = (Field("law", "str", choices=("davis", "tbt1407")),
           Field("a_n_per_kn", min=0.0, max=20.0), Field("b_n_per_kn_kmh", min=0.0, max=1.0),
           Field("c_n_per_kn_kmh2", min=0.0, max=0.01),
           Field("curve_law", "str", choices=CURVE_RESISTANCE_LAWS, required=False,
                 default="600_over_R"))
_COMMON_COUPLER = (
    Field("model", "str", choices=tuple(cp.DRAFT_GEAR_MODELS)),
    Field("slack_m", min=0.0, max=0.5, dimension="length", unit="m"),
    Field("stop_deflection_m", required=False, default=math.inf, min=0.0, dimension="length",
          unit="m"),
    Field("stop_stiffness_n_per_m", required=False, default=0.0, min=0.0, max=1e12,
          dimension="stiffness", unit="N/m"),
    Field("damping_ns_per_m", required=False, default=0.0, min=0.0, max=1e10,
          dimension="damping", unit="Ns/m"),
)
COUPLER_FIELDS = {
    "linear_slack": _COMMON_COUPLER + (
        Field("stiffness_n_per_m", min=1e4, max=1e11, dimension="stiffness", unit="N/m"),),
    "mt2_friction": _COMMON_COUPLER + (
        Field("initial_force_n", min=0.0, max=2e6, dimension="force", unit="N"),
        Field("preload_tau_per_m", min=0.0, max=1e6),
        Field("preload_range_m", min=0.0, max=0.1, dimension="length", unit="m"),
        Field("peak_lambda_n", min=0.0, max=2e6, dimension="force", unit="N"),
        Field("critical_speed_mps", min=0.0, max=10.0, dimension="speed", unit="m/s"),
        Field("unloading_stiffness_n_per_m", min=0.0, max=1e11, dimension="stiffness",
              unit="N/m"),
        Field("transition_stiffness_n_per_m", min=1e5, max=1e11, dimension="stiffness",
              unit="N/m"),
        Field("transition_damping_ns_per_m", required=False, default=0.0, min=0.0, max=1e9),
        Field("loading_deflection_m", "list", min=0.0, max=1.0),
        Field("loading_force_n", "list", min=0.0, max=1e7)),
    "elastomer": _COMMON_COUPLER + (
        Field("switch_speed_mps", min=1e-6, max=10.0, dimension="speed", unit="m/s"),
        Field("loading_deflection_m", "list", min=0.0, max=1.0),
        Field("loading_force_n", "list", min=0.0, max=1e7),
        Field("unloading_deflection_m", "list", min=0.0, max=1.0),
        Field("unloading_force_n", "list", min=0.0, max=1e7)),
    "tabulated": _COMMON_COUPLER + (
        Field("transition_stiffness_n_per_m", min=1e5, max=1e11, dimension="stiffness",
              unit="N/m"),
        Field("loading_deflection_m", "list", min=0.0, max=1.0),
        Field("loading_force_n", "list", min=0.0, max=1e7),
        Field("unloading_deflection_m", "list", min=0.0, max=1.0),
        Field("unloading_force_n", "list", min=0.0, max=1e7)),
}
BRAKE = (Field("law", "str", choices=BRAKE_LAWS),
         Field("max_force_n", required=False, default=0.0, min=0.0, max=1e6, dimension="force",
               unit="N"),
         Field("blocks", "int", required=False, default=0, min=0, max=64),
         Field("block_force_max_n", required=False, default=0.0, min=0.0, max=2e5,
               dimension="force", unit="N"),
         Field("block_friction", "str", required=False, default="constant",
               choices=BLOCK_FRICTION_NAMES),
         Field("block_friction_constant", required=False, default=0.3, min=0.0, max=1.0),
         Field("fill_time_s", min=0.1, max=600.0, dimension="time", unit="s"),
         Field("emergency_fill_time_s", required=False, default=None, min=0.1, max=600.0,
               dimension="time", unit="s"),
         Field("release_time_s", min=0.1, max=1200.0, dimension="time", unit="s"),
         Field("emergency_level", required=False, default=1.0, min=0.5, max=2.0),
         Field("filling_curve", "str", required=False, default="linear",
               choices=FILLING_CURVE_NAMES))
TRACTION = (Field("notches", "int", min=1, max=100),
            Field("continuous_notch", "bool", required=False, default=False,
                  doc="true: the notches stand for a continuous handle (fractional notches)"),
            Field("law", "str", choices=TRACTION_LAWS),
            Field("max_force_n", required=False, default=0.0, min=0.0, max=3e6,
                  dimension="force", unit="N"),
            Field("max_power_w", required=False, default=0.0, min=0.0, max=5e7,
                  dimension="power", unit="W"),
            Field("max_dynamic_brake_n", required=False, default=0.0, min=0.0, max=3e6,
                  dimension="force", unit="N"),
            Field("max_dynamic_brake_power_w", required=False, default=0.0, min=0.0, max=5e7,
                  dimension="power", unit="W"),
            Field("adhesion_coefficient", required=False, default=math.inf, min=0.01, max=1.0),
            Field("table_speed_kmh", "list", required=False, default=(), min=0.0, max=400.0,
                  increasing=True, unit="km/h"),
            Field("table_force_kn", "any", required=False, default=()),
            Field("db_table_speed_kmh", "list", required=False, default=(), min=0.0, max=400.0,
                  increasing=True, unit="km/h"),
            Field("db_table_force_kn", "any", required=False, default=()))


def vehicle_names() -> list[str]:
    """Names of the vehicle files in the ``vehicles/`` folders of the search path (shipped and
    ``$TRAINSIM3D_PATH``, see :mod:`trainsim3d.params.datapath`)."""
    return data_names("vehicles")


def find_vehicle_file(name_or_path: str | Path, *, base: str | Path | None = None) -> Path:
    """Resolve a vehicle name (``"c80"``) or a path to its file; unknown names list the valid.

    Without *base* an existing path is taken as given; otherwise, and for names, the search
    path of :mod:`trainsim3d.params.datapath` is used, starting in the folder *base* (the
    scenario's own folder).
    """
    path = Path(name_or_path)
    if base is None and path.suffix == ".toml" and path.is_file():
        return path
    found = find_data_file("vehicles", path, base=base)
    if found is not None:
        return found
    if path.suffix or len(path.parts) > 1:
        raise InputError(f"{path}: vehicle file not found; searched {describe_search(base=base)}")
    names = vehicle_names()
    raise InputError(f"unknown vehicle '{name_or_path}'{closest_name(str(name_or_path), names)};"
                     f" valid: {', '.join(names)}")


def _table(values_x, values_f, where: str, what: str):
    if len(values_x) != len(values_f):
        raise InputError(f"{where}: {what} deflections and forces need the same length "
                         f"({len(values_x)} and {len(values_f)})")
    if not 1 <= len(values_x) <= cp.TABLE_POINTS:
        raise InputError(f"{where}: {what} table needs 1..{cp.TABLE_POINTS} points, got "
                         f"{len(values_x)}")
    if any(b <= a for a, b in zip(values_x, values_x[1:])):
        raise InputError(f"{where}: {what} deflections must increase, got {values_x}")
    return values_x, values_f


def _put_table(row: np.ndarray, n_index: int, x_offset: int, f_offset: int, xs, fs) -> None:
    """Write a force-deflection table into its slots of a coupler row."""
    row[n_index] = len(xs)
    row[x_offset:x_offset + len(xs)] = xs
    row[f_offset:f_offset + len(fs)] = fs


def coupler_row(table: dict, *, where: str) -> tuple[np.ndarray, str]:
    """Coupler parameter row from a ``[coupler]`` table (validated)."""
    model = table.get("model")
    if not isinstance(model, str) or model not in COUPLER_FIELDS:
        raise InputError(f"{where} model: unknown draft-gear model '{model}'"
                         f"{closest_name(str(model), COUPLER_FIELDS)}; valid: "
                         f"{', '.join(COUPLER_FIELDS)}")
    c = check_table(table, COUPLER_FIELDS[model], where=where)
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.DRAFT_GEAR_MODELS[model]
    row[cp.P_SLACK] = c["slack_m"]
    row[cp.P_STOP_DEFL] = c["stop_deflection_m"] if math.isfinite(c["stop_deflection_m"]) else 1e9
    row[cp.P_STOP_K] = c["stop_stiffness_n_per_m"]
    row[cp.P_D] = c["damping_ns_per_m"]
    if model == "linear_slack":
        row[cp.P_K] = c["stiffness_n_per_m"]
        return row, model
    xs, fs = _table(c["loading_deflection_m"], c["loading_force_n"], where, "loading")
    _put_table(row, cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F, xs, fs)
    if model == "mt2_friction":
        row[cp.P_F0] = c["initial_force_n"]
        row[cp.P_TAU] = c["preload_tau_per_m"]
        row[cp.P_X0] = c["preload_range_m"]
        row[cp.P_LAMBDA] = c["peak_lambda_n"]
        row[cp.P_VE] = c["critical_speed_mps"]
        row[cp.P_KDW] = c["unloading_stiffness_n_per_m"]
        row[cp.P_KTRANS] = c["transition_stiffness_n_per_m"]
        row[cp.P_CTRANS] = c["transition_damping_ns_per_m"]
        return row, model
    ux, uf = _table(c["unloading_deflection_m"], c["unloading_force_n"], where, "unloading")
    _put_table(row, cp.P_NUNL, cp.P_UNL_X, cp.P_UNL_F, ux, uf)
    if model == "elastomer":
        row[cp.P_VE] = c["switch_speed_mps"]
    else:
        row[cp.P_KTRANS] = c["transition_stiffness_n_per_m"]
    return row, model


def _effort_table(value, points: int, notches: int, *, where: str) -> tuple:
    """Rows of effort (N) from ``[kN, ...]`` (the full-notch curve) or ``[[kN, ...], ...]``
    (one row per notch 1..N), each row as long as the speed list."""
    if value in ((), []):
        if points:
            raise InputError(f"{where}: missing; expected {points} forces per row")
        return ()
    if not isinstance(value, list):
        raise InputError(f"{where}: expected a list of forces in kN or a list of rows")
    rows = value if value and isinstance(value[0], list) else [value]
    if len(rows) not in (1, notches):
        raise InputError(f"{where}: expected one row (full notch) or {notches} rows (one per "
                         f"notch), got {len(rows)}")
    out = []
    for r, row in enumerate(rows, start=1):
        if not isinstance(row, list) or len(row) != points:
            raise InputError(f"{where}: row {r} must hold {points} forces (one per speed), got "
                             f"{row!r}")
        for force in row:
            if isinstance(force, bool) or not isinstance(force, (int, float)) \
                    or not 0.0 <= force <= 3000.0:
                raise InputError(f"{where}: row {r}: forces must be numbers in [0, 3000] kN, "
                                 f"got {force!r}")
        out.append(tuple(1e3 * float(f) for f in row))
    return tuple(out)


def load_vehicle(name_or_path: str | Path, *,
                 overrides: Mapping[str, object] | None = None,
                 base: str | Path | None = None) -> VehicleSpec:
    """Read, check and convert a vehicle file (see the module docstring for its layout).

    *name_or_path* is found as :func:`find_vehicle_file` says (*base*: the scenario's folder).
    *overrides* maps dotted keys of the file (``vehicle.mass_kg``, ``brake.fill_time_s``) to
    values set before validation (:mod:`trainsim3d.params.overrides`).
    """
    path = find_vehicle_file(name_or_path, base=base)
    raw = apply_overrides(read_toml(path), overrides, where=str(path))
    # the 3-D blocks are read by the 3-D builders; here only their presence is allowed
    check_sections(raw, where=str(path), tables=LONGITUDINAL_SECTIONS,
                   other=THREE_D_SECTIONS,
                   required=("meta", "vehicle", "resistance", "coupler", "brake"))
    meta = check_table(raw["meta"], META, where=f"{path} [meta]")
    veh = check_table(raw["vehicle"], VEHICLE, where=f"{path} [vehicle]")
    mass = veh["mass_kg"]
    res_raw = raw["resistance"]
    law = res_raw.get("law")
    if law == "davis":
        res = check_table(res_raw, RES_DAVIS, where=f"{path} [resistance]")
        a, b, c = (res["c0_n_per_kg"] * mass, res["cv_ns_per_m_kg"] * mass,
                   res["ca_ns2_per_m2_kg"] * mass)
    elif law == "tbt1407":
        res = check_table(res_raw, RES_TBT, where=f"{path} [resistance]")
        a, b, c = tbt1407_to_abc(mass_kg=mass, a_n_per_kn=res["a_n_per_kn"],
                                 b_n_per_kn_kmh=res["b_n_per_kn_kmh"],
                                 c_n_per_kn_kmh2=res["c_n_per_kn_kmh2"])
    else:
        raise InputError(f"{path} [resistance] law: unknown law '{law}'"
                         f"{closest_name(str(law), ('davis', 'tbt1407'))}; valid: davis, tbt1407")
    curve_k = curve_resistance_coefficient_n_m(res["curve_law"], mass_kg=mass,
                                               wheelbase_m=veh["wheelbase_m"])
    row, model = coupler_row(raw["coupler"], where=f"{path} [coupler]")
    br = check_table(raw["brake"], BRAKE, where=f"{path} [brake]")
    if br["law"] == "fixed_force" and br["max_force_n"] <= 0:
        raise InputError(f"{path} [brake]: law fixed_force needs max_force_n > 0")
    if br["law"] == "blocks" and (br["blocks"] <= 0 or br["block_force_max_n"] <= 0):
        raise InputError(f"{path} [brake]: law blocks needs blocks > 0 and block_force_max_n > 0")
    brake = BrakeSpec(law=br["law"], max_force_n=br["max_force_n"], blocks=br["blocks"],
                      block_force_max_n=br["block_force_max_n"],
                      block_friction=br["block_friction"],
                      block_friction_constant=br["block_friction_constant"],
                      fill_time_s=br["fill_time_s"],
                      emergency_fill_time_s=br["emergency_fill_time_s"] or br["fill_time_s"],
                      release_time_s=br["release_time_s"], emergency_level=br["emergency_level"],
                      filling_curve=br["filling_curve"])
    traction = None
    if veh["kind"] == "locomotive":
        if "traction" not in raw:
            raise InputError(f"{path}: a locomotive needs a [traction] section")
        tr = check_table(raw["traction"], TRACTION, where=f"{path} [traction]")
        if tr["law"] == "power_limited" and (tr["max_force_n"] <= 0 or tr["max_power_w"] <= 0):
            raise InputError(f"{path} [traction]: power_limited needs max_force_n and "
                             "max_power_w > 0")
        tables = {}
        for sp, fo in (("table_speed_kmh", "table_force_kn"),
                       ("db_table_speed_kmh", "db_table_force_kn")):
            tables[fo] = _effort_table(tr[fo], len(tr[sp]), tr["notches"],
                                       where=f"{path} [traction] {fo}")
            if tr["law"] == "table" and sp == "table_speed_kmh" and not tr[sp]:
                raise InputError(f"{path} [traction]: law table needs table_speed_kmh and "
                                 "table_force_kn")
        traction = TractionSpec(
            notches=tr["notches"], continuous_notch=tr["continuous_notch"], law=tr["law"],
            max_force_n=tr["max_force_n"],
            max_power_w=tr["max_power_w"], max_dynamic_brake_n=tr["max_dynamic_brake_n"],
            max_dynamic_brake_power_w=tr["max_dynamic_brake_power_w"],
            table_speed_mps=tuple(v / 3.6 for v in tr["table_speed_kmh"]),
            table_force_n=tables["table_force_kn"],
            db_table_speed_mps=tuple(v / 3.6 for v in tr["db_table_speed_kmh"]),
            db_table_force_n=tables["db_table_force_kn"],
            adhesion_coefficient=tr["adhesion_coefficient"])
    elif "traction" in raw:
        raise InputError(f"{path}: [traction] is only for locomotives (kind is {veh['kind']})")
    return VehicleSpec(name=meta["name"], kind=veh["kind"], mass_kg=mass,
                       length_m=veh["length_m"], resistance_a_n=a, resistance_b_ns_per_m=b,
                       resistance_c_ns2_per_m2=c, curve_resistance_k_n_m=curve_k,
                       coupler_params=row, coupler_model=model, brake=brake, traction=traction,
                       wheelbase_m=veh["wheelbase_m"])
