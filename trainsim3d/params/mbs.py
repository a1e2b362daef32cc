"""The ``[mbs]`` section of a vehicle file: a freight wagon on two three-piece bogies, in 3-D.

Layout (every number in the unit its key names, or a string with a unit; heights above the top
of rail, lateral positions from the track centre line, ``x`` forward from the body centre)::

    [mbs]               representative = ["section.key", ...]   (values no source gives)
    [mbs.body]          mass_kg, inertia_kgm2 = [Ixx, Iyy, Izz], cg_height_m,
                        draft_key_x_m (front key at +x, rear at -x), draft_key_height_m
    [mbs.bogie]         centre_distance_m (= [vehicle] wheelbase_m), wheelbase_m
    [mbs.bolster]       mass_kg, inertia_kgm2, cg_height_m
    [mbs.side_frame]    mass_kg, inertia_kgm2, cg_height_m, half_spacing_m
    [mbs.wheelset]      mass_kg, roll_yaw_inertia_kgm2, spin_inertia_kgm2, radius_m,
                        contact_half_spacing_m
    [mbs.primary]       per adapter pad: stiffness_{x,y,z}_n_per_m, roll_stiffness_nm_per_rad,
                        yaw_stiffness_nm_per_rad, damping_ns_per_m
    [mbs.load_springs]  nests_per_side, vertical_stiffness_n_per_m and shear_stiffness_n_per_m
                        (per nest), damping_ns_per_m (per side), height_m, group_length_m,
                        group_width_m
    [mbs.wedge]         per_side, angle_deg (slope from the vertical), column_friction,
                        slope_friction, control_spring_stiffness_n_per_m (per wedge),
                        regularisation_speed_mps
    [mbs.centre_plate]  radius_m, friction, radial_clearance_m, height_m,
                        vertical_stiffness_n_per_m, vertical_damping_ns_per_m,
                        rim_stiffness_n_per_m,
                        tilt_stiffness_nm_per_rad, stick_stiffness_n_per_m,
                        stick_damping_ns_per_m (the stick/slip friction's spring in the
                        plane; :mod:`trainsim3d.forces.stick_slip`)
    [mbs.side_bearing]  half_spacing_m, preload_n, stiffness_n_per_m, friction, height_m,
                        regularisation_speed_mps
    [mbs.coupler]       (optional) free_angle_deg, stop_stiffness_nm_per_rad, bar_mass_kg,
                        pin_stiffness_n_per_m, pin_damping_ns_per_m, tail_radius_m,
                        tail_stick_stiffness_n_per_m, tail_stick_damping_ns_per_m,
                        tail_switch_speed_mps, tail_mu_stick, tail_mu_slip,
                        vertical_mu_static, vertical_mu_dynamic, vertical_switch_speed_mps
    [mbs.brake_shoe]    (optional) beam_contact_stiffness_n_per_m, regularisation_speed_mps

Checks beyond the ranges: the parts add up to the 1-D ``[vehicle] mass_kg`` within 0.5 %, the
bogie centres equal ``[vehicle] wheelbase_m``, the wedge does not self-lock, the heights are in
the order of the parts (axle, springs, centre plate, body), and every name in
``representative`` is a key of the section. A locomotive's ``[mbs]`` (``kind = "locomotive"``)
is another schema (:mod:`trainsim3d.params.mbs_locomotive`); this loader refuses it and
:func:`trainsim3d.params.mbs_vehicle.load_mbs_vehicle` reads either. Tare and loaded states are separate vehicle files
(``c80`` and ``c80_tare``) with their own 1-D sections, so a consist can name either.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.schema import Field, check_table, read_toml

_M = dict(dimension="mass", unit="kg")
_L = dict(dimension="length", unit="m")
_K = dict(dimension="stiffness", unit="N/m")
_F = dict(dimension="force", unit="N")


def _part(mass_max: float, height_max: float) -> tuple[Field, ...]:
    return (Field("mass_kg", min=1.0, max=mass_max, **_M),
            Field("inertia_kgm2", "list", min=1e-3, max=1e8),
            Field("cg_height_m", min=0.0, max=height_max, **_L))


SECTIONS: dict[str, tuple[Field, ...]] = {
    "body": _part(200000.0, 4.0) + (
        Field("draft_key_x_m", min=1.0, max=20.0, **_L),
        Field("draft_key_height_m", min=0.3, max=1.5, **_L)),
    "bogie": (Field("centre_distance_m", min=2.0, max=30.0, **_L),
              Field("wheelbase_m", min=1.0, max=4.0, **_L)),
    "bolster": _part(5000.0, 1.5),
    "side_frame": _part(3000.0, 1.5) + (Field("half_spacing_m", min=0.5, max=1.5, **_L),),
    "wheelset": (Field("mass_kg", min=100.0, max=5000.0, **_M),
                 Field("roll_yaw_inertia_kgm2", min=1.0, max=1e4),
                 Field("spin_inertia_kgm2", min=1.0, max=1e4),
                 Field("radius_m", min=0.2, max=0.7, **_L),
                 Field("contact_half_spacing_m", min=0.4, max=1.0, **_L)),
    "primary": (Field("stiffness_x_n_per_m", min=1e4, max=1e10, **_K),
                Field("stiffness_y_n_per_m", min=1e4, max=1e10, **_K),
                Field("stiffness_z_n_per_m", min=1e5, max=1e11, **_K),
                Field("roll_stiffness_nm_per_rad", min=0.0, max=1e9),
                Field("yaw_stiffness_nm_per_rad", min=0.0, max=1e9),
                Field("damping_ns_per_m", min=0.0, max=1e7)),
    "load_springs": (Field("nests_per_side", "int", min=1, max=20),
                     Field("vertical_stiffness_n_per_m", min=1e4, max=1e8, **_K),
                     Field("shear_stiffness_n_per_m", min=1e3, max=1e8, **_K),
                     Field("damping_ns_per_m", min=0.0, max=1e6),
                     Field("height_m", min=0.1, max=1.5, **_L),
                     Field("group_length_m", min=0.0, max=1.0, **_L),
                     Field("group_width_m", min=0.0, max=1.0, **_L)),
    "wedge": (Field("per_side", "int", min=0, max=4),
              Field("angle_deg", min=10.0, max=80.0),
              Field("column_friction", min=0.0, max=1.0),
              Field("slope_friction", min=0.0, max=1.0),
              Field("control_spring_stiffness_n_per_m", min=0.0, max=1e8, **_K),
              Field("regularisation_speed_mps", min=1e-5, max=0.1, dimension="speed",
                    unit="m/s")),
    "centre_plate": (Field("radius_m", min=0.05, max=0.5, **_L),
                     Field("friction", min=0.0, max=1.0),
                     Field("radial_clearance_m", min=0.0, max=0.05, **_L),
                     Field("height_m", min=0.2, max=1.5, **_L),
                     Field("vertical_stiffness_n_per_m", min=1e6, max=1e11, **_K),
                     Field("vertical_damping_ns_per_m", min=0.0, max=1e8),
                     Field("rim_stiffness_n_per_m", min=1e5, max=1e11, **_K),
                     Field("tilt_stiffness_nm_per_rad", min=1e4, max=1e10),
                     Field("stick_stiffness_n_per_m", min=1e5, max=1e11, **_K),
                     Field("stick_damping_ns_per_m", min=0.0, max=1e8)),
    "side_bearing": (Field("half_spacing_m", min=0.3, max=1.2, **_L),
                     Field("preload_n", min=0.0, max=2e5, **_F),
                     Field("stiffness_n_per_m", min=0.0, max=1e9, **_K),
                     Field("friction", min=0.0, max=1.0),
                     Field("height_m", min=0.2, max=1.5, **_L),
                     Field("regularisation_speed_mps", min=1e-5, max=0.1, dimension="speed",
                           unit="m/s")),
}
OPTIONAL_SECTIONS: dict[str, tuple[Field, ...]] = {
    "coupler": (Field("free_angle_deg", min=0.0, max=20.0),
                Field("stop_stiffness_nm_per_rad", min=0.0, max=1e10),
                Field("bar_mass_kg", min=1.0, max=2000.0, **_M),
                Field("pin_stiffness_n_per_m", min=1e5, max=1e11, **_K),
                Field("pin_damping_ns_per_m", min=0.0, max=1e8),
                Field("tail_radius_m", min=0.01, max=1.0, **_L),
                Field("tail_stick_stiffness_n_per_m", min=0.0, max=1e10, **_K),
                Field("tail_stick_damping_ns_per_m", min=0.0, max=1e8),
                Field("tail_switch_speed_mps", min=1e-6, max=1.0, dimension="speed",
                      unit="m/s"),
                Field("tail_mu_stick", min=0.0, max=1.0),
                Field("tail_mu_slip", min=0.0, max=1.0),
                Field("vertical_mu_static", min=0.0, max=1.0),
                Field("vertical_mu_dynamic", min=0.0, max=1.0),
                Field("vertical_switch_speed_mps", min=1e-6, max=1.0, dimension="speed",
                      unit="m/s")),
    "brake_shoe": (Field("beam_contact_stiffness_n_per_m", min=0.0, max=1e10, **_K),
                   Field("regularisation_speed_mps", min=1e-5, max=1.0, dimension="speed",
                         unit="m/s")),
}
"""Tables a wagon may leave out: without ``[mbs.coupler]`` it cannot be coupled in 3-D,
without ``[mbs.brake_shoe]`` it has no brake shoes in 3-D (the builders say so)."""
TOP = (Field("representative", "any", required=False, default=[]),)


@dataclass(frozen=True)
class RigidPart:
    """A rigid part: mass, principal inertias about its centre (x, y, z), centre height."""

    mass_kg: float
    inertia_kgm2: tuple[float, float, float]
    cg_height_m: float


@dataclass(frozen=True)
class CarBody(RigidPart):
    """The car body (with its load) and its draft keys (couplers attach there)."""

    draft_key_x_m: float
    draft_key_height_m: float


@dataclass(frozen=True)
class BogieLayout:
    centre_distance_m: float
    wheelbase_m: float


@dataclass(frozen=True)
class SideFrame(RigidPart):
    half_spacing_m: float


@dataclass(frozen=True)
class Wheelset:
    mass_kg: float
    roll_yaw_inertia_kgm2: float
    spin_inertia_kgm2: float
    radius_m: float
    contact_half_spacing_m: float


@dataclass(frozen=True)
class PrimaryPad:
    """One adapter pad between axle box and side frame, track axes (x forward, y left, z up)."""

    stiffness_x_n_per_m: float
    stiffness_y_n_per_m: float
    stiffness_z_n_per_m: float
    roll_stiffness_nm_per_rad: float
    yaw_stiffness_nm_per_rad: float
    damping_ns_per_m: float


@dataclass(frozen=True)
class LoadSprings:
    """The load-spring nests of one side (the wedge control springs are in :class:`Wedge`)."""

    nests_per_side: int
    vertical_stiffness_n_per_m: float
    shear_stiffness_n_per_m: float
    damping_ns_per_m: float
    height_m: float
    group_length_m: float
    group_width_m: float

    @property
    def side_vertical_stiffness_n_per_m(self) -> float:
        """All nests of one side in parallel (N/m)."""
        return self.nests_per_side * self.vertical_stiffness_n_per_m

    @property
    def side_shear_stiffness_n_per_m(self) -> float:
        return self.nests_per_side * self.shear_stiffness_n_per_m


@dataclass(frozen=True)
class Wedge:
    per_side: int
    angle_rad: float
    column_friction: float
    slope_friction: float
    control_spring_stiffness_n_per_m: float
    regularisation_speed_mps: float


@dataclass(frozen=True)
class CentrePlate:
    radius_m: float
    friction: float
    radial_clearance_m: float
    height_m: float
    vertical_stiffness_n_per_m: float
    vertical_damping_ns_per_m: float
    rim_stiffness_n_per_m: float
    tilt_stiffness_nm_per_rad: float
    stick_stiffness_n_per_m: float
    stick_damping_ns_per_m: float


@dataclass(frozen=True)
class SideBearing:
    half_spacing_m: float
    preload_n: float
    stiffness_n_per_m: float
    friction: float
    height_m: float
    regularisation_speed_mps: float


@dataclass(frozen=True)
class CouplerEnd:
    """One vehicle's coupler as the 3-D coupler model needs it (``[mbs.coupler]``).

    ``free_angle_rad`` and ``stop_stiffness_nm_per_rad`` are theta_max and k_b of the rotary
    stop; ``pin_*`` the stiffness and damping holding the bar at the draft key laterally and
    vertically; ``tail_*`` the stick-slip friction of the coupler tail (acting at
    ``tail_radius_m`` from the key); ``vertical_*`` the friction between the coupled heads.
    """

    free_angle_rad: float
    stop_stiffness_nm_per_rad: float
    bar_mass_kg: float
    pin_stiffness_n_per_m: float
    pin_damping_ns_per_m: float
    tail_radius_m: float
    tail_stick_stiffness_n_per_m: float
    tail_stick_damping_ns_per_m: float
    tail_switch_speed_mps: float
    tail_mu_stick: float
    tail_mu_slip: float
    vertical_mu_static: float
    vertical_mu_dynamic: float
    vertical_switch_speed_mps: float


@dataclass(frozen=True)
class BrakeShoeData:
    """3-D brake-shoe data (``[mbs.brake_shoe]``): the stiffness of a shoe against its brake
    beam (shares the lever force between the two shoes of a beam when the wheelset yaws) and
    the speed over which the shoe friction is regularised."""

    beam_contact_stiffness_n_per_m: float
    regularisation_speed_mps: float


@dataclass(frozen=True)
class MbsWagon:
    """A freight wagon's 3-D data (one vehicle file's ``[mbs]`` section), SI units."""

    name: str
    source: str
    body: CarBody
    bogie: BogieLayout
    bolster: RigidPart
    side_frame: SideFrame
    wheelset: Wheelset
    primary: PrimaryPad
    load_springs: LoadSprings
    wedge: Wedge
    centre_plate: CentrePlate
    side_bearing: SideBearing
    representative: tuple[str, ...]
    coupler: CouplerEnd | None = None
    brake_shoe: BrakeShoeData | None = None

    @property
    def bogie_mass_kg(self) -> float:
        """Bolster, two side frames and two wheelsets (kg)."""
        return self.bolster.mass_kg + 2.0 * (self.side_frame.mass_kg + self.wheelset.mass_kg)

    @property
    def total_mass_kg(self) -> float:
        return self.body.mass_kg + 2.0 * self.bogie_mass_kg

    @property
    def side_vertical_stiffness_n_per_m(self) -> float:
        """Load-spring nests plus wedge control springs of one side, in parallel (N/m)."""
        return (self.load_springs.side_vertical_stiffness_n_per_m
                + self.wedge.per_side * self.wedge.control_spring_stiffness_n_per_m)


def _inertia(values: list[float], where: str) -> tuple[float, float, float]:
    if len(values) != 3:
        raise InputError(f"{where}: expected three principal moments [Ixx, Iyy, Izz] in kg m^2, "
                         f"got {len(values)} values")
    a, b, c = values
    if a > b + c or b > a + c or c > a + b:
        raise InputError(f"{where}: {values} violates the triangle inequality of principal "
                         "moments (no rigid body has them)")
    return (float(a), float(b), float(c))


def mbs_from_table(raw_file: dict, *, where: str) -> MbsWagon:
    """Validate a parsed vehicle file's ``[mbs]`` section (*where* names the file in errors)."""
    if "mbs" not in raw_file:
        raise InputError(f"{where}: no [mbs] section (the 3-D data of the wagon)")
    raw = raw_file["mbs"]
    if not isinstance(raw, dict):
        raise InputError(f"{where} [mbs]: expected a table")
    if raw.get("kind", "wagon") != "wagon":
        raise InputError(f"{where} [mbs]: kind = {raw['kind']!r} is not a wagon's 3-D data; "
                         "load it with trainsim3d.params.mbs_vehicle.load_mbs_vehicle")
    raw = {k: v for k, v in raw.items() if k != "kind"}
    valid = tuple(SECTIONS) + tuple(OPTIONAL_SECTIONS) + tuple(f.name for f in TOP)
    for key in raw:
        if key not in valid:
            raise InputError(f"{where} [mbs]: unknown key or table '{key}'"
                             f"{closest_name(key, valid)}; valid: {', '.join(valid)}")
    values = {}
    for section, fields in SECTIONS.items():
        if section not in raw:
            raise InputError(f"{where}: missing table [mbs.{section}]")
        values[section] = check_table(raw[section], fields, where=f"{where} [mbs.{section}]")
    for section, fields in OPTIONAL_SECTIONS.items():
        if section in raw:
            values[section] = check_table(raw[section], fields,
                                          where=f"{where} [mbs.{section}]")
    rep = raw.get("representative", [])
    if not isinstance(rep, list) or not all(isinstance(r, str) for r in rep):
        raise InputError(f"{where} [mbs] representative: expected a list of \"section.key\" "
                         "names")
    known = [f"{s}.{f.name}" for s, fields in (*SECTIONS.items(), *OPTIONAL_SECTIONS.items())
             for f in fields]
    for item in rep:
        if item not in known:
            raise InputError(f"{where} [mbs] representative: '{item}' is not a key"
                             f"{closest_name(item, known)}")
    v = values
    for part in ("body", "bolster", "side_frame"):
        v[part]["inertia_kgm2"] = _inertia(v[part]["inertia_kgm2"],
                                           f"{where} [mbs.{part}] inertia_kgm2")
    wedge = Wedge(per_side=v["wedge"]["per_side"], angle_rad=math.radians(v["wedge"]["angle_deg"]),
                  **{k: v["wedge"][k] for k in ("column_friction", "slope_friction",
                                                "control_spring_stiffness_n_per_m",
                                                "regularisation_speed_mps")})
    _check_wedge(wedge, f"{where} [mbs.wedge]")
    meta = raw_file.get("meta", {})
    wagon = MbsWagon(
        name=str(meta.get("name", "")), source=str(meta.get("source", "")),
        body=CarBody(**v["body"]), bogie=BogieLayout(**v["bogie"]),
        bolster=RigidPart(**v["bolster"]), side_frame=SideFrame(**v["side_frame"]),
        wheelset=Wheelset(**v["wheelset"]), primary=PrimaryPad(**v["primary"]),
        load_springs=LoadSprings(**v["load_springs"]), wedge=wedge,
        centre_plate=CentrePlate(**v["centre_plate"]),
        side_bearing=SideBearing(**v["side_bearing"]), representative=tuple(rep),
        coupler=_coupler_end(v.get("coupler")),
        brake_shoe=BrakeShoeData(**v["brake_shoe"]) if "brake_shoe" in v else None)
    _check_consistency(wagon, raw_file, where)
    return wagon


def _coupler_end(values: dict | None) -> CouplerEnd | None:
    if values is None:
        return None
    values = dict(values)
    values["free_angle_rad"] = math.radians(values.pop("free_angle_deg"))
    return CouplerEnd(**values)


def _check_wedge(wedge: Wedge, where: str) -> None:
    """The wedge must not self-lock: both denominators of its force balance (see
    :mod:`trainsim3d.forces.suspension`) and the slope factor ``1 - mu_s tan t`` positive."""
    tan_t, mu_c, mu_s = math.tan(wedge.angle_rad), wedge.column_friction, wedge.slope_friction
    ok = (1.0 - mu_s * tan_t > 0.0 and tan_t + mu_s - mu_c * (1.0 - mu_s * tan_t) > 0.0
          and tan_t - mu_s + mu_c * (1.0 + mu_s * tan_t) > 0.0)
    if not ok:
        raise InputError(f"{where}: angle {math.degrees(wedge.angle_rad):.1f} deg with "
                         f"column_friction {mu_c} and slope_friction {mu_s} self-locks (the "
                         "wedge force balance has no positive solution)")


def _check_consistency(w: MbsWagon, raw_file: dict, where: str) -> None:
    heights = [("wheelset.radius_m", w.wheelset.radius_m),
               ("load_springs.height_m", w.load_springs.height_m),
               ("centre_plate.height_m", w.centre_plate.height_m),
               ("body.cg_height_m", w.body.cg_height_m)]
    for (n0, h0), (n1, h1) in zip(heights, heights[1:]):
        if not h1 > h0:
            raise InputError(f"{where} [mbs]: {n1} = {h1} m must lie above {n0} = {h0} m")
    if w.side_bearing.half_spacing_m >= w.side_frame.half_spacing_m:
        raise InputError(f"{where} [mbs.side_bearing] half_spacing_m: "
                         f"{w.side_bearing.half_spacing_m} m must lie inside the side frames "
                         f"({w.side_frame.half_spacing_m} m)")
    if w.body.draft_key_x_m <= 0.5 * w.bogie.centre_distance_m:
        raise InputError(f"{where} [mbs.body] draft_key_x_m: {w.body.draft_key_x_m} m must lie "
                         f"beyond the bogie centres (+-{0.5 * w.bogie.centre_distance_m} m)")
    vehicle = raw_file.get("vehicle", {})
    fields = (Field("mass_kg", **_M), Field("wheelbase_m", required=False, default=None, **_L))
    veh = check_table(vehicle, fields, where=f"{where} [vehicle]", allow_extra=True)
    if abs(w.total_mass_kg - veh["mass_kg"]) > 0.005 * veh["mass_kg"]:
        raise InputError(f"{where} [mbs]: the parts weigh {w.total_mass_kg:.0f} kg (body + 2 x "
                         f"{w.bogie_mass_kg:.0f} kg bogies) but [vehicle] mass_kg is "
                         f"{veh['mass_kg']:.0f} kg; expected within 0.5 %")
    if veh["wheelbase_m"] is not None and \
            abs(veh["wheelbase_m"] - w.bogie.centre_distance_m) > 1e-6:
        raise InputError(f"{where} [mbs.bogie] centre_distance_m: {w.bogie.centre_distance_m} m "
                         f"differs from [vehicle] wheelbase_m = {veh['wheelbase_m']} m")


def load_mbs_wagon(name_or_path: str | Path, *,
                   overrides: Mapping[str, object] | None = None) -> MbsWagon:
    """Read and validate the ``[mbs]`` section of a vehicle file (name or path, resolved as the
    1-D loader resolves it); *overrides* maps dotted keys of the file (``mbs.body.mass_kg``)
    to values set before validation, as for the 1-D loader."""
    from trainsim3d.params.overrides import apply_overrides
    from trainsim3d.params.vehicles import find_vehicle_file  # one resolver for vehicle names
    path = find_vehicle_file(name_or_path)
    raw = apply_overrides(read_toml(path), overrides, where=str(path))
    return mbs_from_table(raw, where=str(path))
