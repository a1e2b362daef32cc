"""The ``[mbs]`` section of a locomotive file: a double-unit Bo-Bo electric locomotive in 3-D.

A locomotive file's ``[mbs]`` has ``kind = "locomotive"`` (a wagon's has no ``kind`` or
``kind = "wagon"``: :func:`trainsim3d.params.mbs.load_mbs_vehicle` dispatches on it). One vehicle
entry is the whole locomotive as the 1-D file's ``[vehicle] mass_kg`` weighs it: ``units.count``
identical Bo-Bo units (HXD1, HXD2: two), each a car body on two bogie frames with two wheelsets,
the units joined permanently by an inner drawbar. Every number is per unit, in the unit its key
names (heights above the top of rail, lateral positions from the track centre line, ``x``
forward from the unit's body centre)::

    [mbs]               kind = "locomotive", representative = ["section.key", ...]
    [mbs.units]         count, inner_stiffness_n_per_m, inner_damping_ns_per_m
    [mbs.body]          mass_kg, inertia_kgm2 = [Ixx, Iyy, Izz], cg_height_m,
                        draft_key_x_m (the unit's outer key at +-x), draft_key_height_m
    [mbs.bogie]         centre_distance_m (= [vehicle] wheelbase_m), wheelbase_m
    [mbs.bogie_frame]   mass_kg, inertia_kgm2, cg_height_m (traction motors and gears lumped in)
    [mbs.wheelset]      mass_kg, roll_yaw_inertia_kgm2, spin_inertia_kgm2 (with the drive's
                        rotating parts reduced to the axle), radius_m, contact_half_spacing_m
    [mbs.primary]       per axle box: stiffness_{x,y,z}_n_per_m, damping_{x,y,z}_ns_per_m,
                        half_spacing_m (lateral, from the track centre)
    [mbs.secondary]     per side of a bogie (flexicoil group): stiffness_{x,y,z}_n_per_m,
                        damping_{x,y,z}_ns_per_m, half_spacing_m, height_m
    [mbs.traction_rod]  one per bogie, frame to body: stiffness_n_per_m, damping_ns_per_m,
                        height_m, length_m (the body end lies towards the unit's centre)
    [mbs.coupler]       (optional) the 3-D coupler data, as a wagon's
                        (:class:`trainsim3d.params.mbs.CouplerEnd`)
    [mbs.brake_shoe]    (optional) the 3-D brake shoes' data, as a wagon's
                        (:class:`trainsim3d.params.mbs.BrakeShoeData`); the block force and
                        friction come from ``[brake]``

Checks beyond the ranges: the parts of all units add up to the 1-D ``[vehicle] mass_kg`` within
0.5 %, the bogie centres equal ``[vehicle] wheelbase_m``, the units fit in the length over
couplers (``draft_key_x_m`` below half a unit's length), the heights are in the order of the
parts (axle, secondary seat, body centre), and every name in ``representative`` is a key of
the section.

References
----------
MA_BAOSHEN, Table 1 (the 25 t axle-load double-unit locomotive's masses, inertias, bogie
    wheelbase, bogie centres, primary longitudinal stiffness, drive inertias and gear ratio).
TRAIN_TRACK_2016, section 4 (locomotive model: car body, bogie frames, traction motors,
    wheelsets).
"""

from __future__ import annotations

from dataclasses import dataclass

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.mbs import (OPTIONAL_SECTIONS as WAGON_OPTIONAL, BogieLayout, CarBody,
                                   BrakeShoeData, CouplerEnd, RigidPart, Wheelset, _coupler_end,
                                   _inertia)
from trainsim3d.params.schema import Field, check_table

_M = dict(dimension="mass", unit="kg")
_L = dict(dimension="length", unit="m")
_K = dict(dimension="stiffness", unit="N/m")


def _part(mass_max: float, height_max: float) -> tuple[Field, ...]:
    return (Field("mass_kg", min=1.0, max=mass_max, **_M),
            Field("inertia_kgm2", "list", min=1e-3, max=1e8),
            Field("cg_height_m", min=0.0, max=height_max, **_L))


def _six(k_min: float, k_max: float) -> tuple[Field, ...]:
    return tuple(Field(f"stiffness_{a}_n_per_m", min=k_min, max=k_max, **_K) for a in "xyz") \
        + tuple(Field(f"damping_{a}_ns_per_m", min=0.0, max=1e7) for a in "xyz")


SECTIONS: dict[str, tuple[Field, ...]] = {
    "units": (Field("count", "int", min=1, max=4),
              Field("inner_stiffness_n_per_m", min=1e5, max=1e10, **_K),
              Field("inner_damping_ns_per_m", min=0.0, max=1e8)),
    "body": _part(200000.0, 4.0) + (
        Field("draft_key_x_m", min=1.0, max=20.0, **_L),
        Field("draft_key_height_m", min=0.3, max=1.5, **_L)),
    "bogie": (Field("centre_distance_m", min=2.0, max=30.0, **_L),
              Field("wheelbase_m", min=1.0, max=4.0, **_L)),
    "bogie_frame": _part(30000.0, 1.5),
    "wheelset": (Field("mass_kg", min=100.0, max=5000.0, **_M),
                 Field("roll_yaw_inertia_kgm2", min=1.0, max=1e4),
                 Field("spin_inertia_kgm2", min=1.0, max=1e4),
                 Field("radius_m", min=0.2, max=0.7, **_L),
                 Field("contact_half_spacing_m", min=0.4, max=1.0, **_L)),
    "primary": _six(1e4, 1e10) + (Field("half_spacing_m", min=0.5, max=1.5, **_L),),
    "secondary": _six(1e3, 1e9) + (Field("half_spacing_m", min=0.3, max=1.5, **_L),
                                   Field("height_m", min=0.3, max=2.0, **_L)),
    "traction_rod": (Field("stiffness_n_per_m", min=1e5, max=1e10, **_K),
                     Field("damping_ns_per_m", min=0.0, max=1e7),
                     Field("height_m", min=0.1, max=2.0, **_L),
                     Field("length_m", min=0.2, max=4.0, **_L)),
}
OPTIONAL_SECTIONS: dict[str, tuple[Field, ...]] = {"coupler": WAGON_OPTIONAL["coupler"],
                                                   "brake_shoe": WAGON_OPTIONAL["brake_shoe"]}
TOP = (Field("kind", "str", choices=("locomotive",)),
       Field("representative", "any", required=False, default=[]))


@dataclass(frozen=True)
class SixAxis:
    """A linear element's stiffness and damping along track axes (x forward, y left, z up),
    and its lateral place ``half_spacing_m`` (one element at ``+-`` that on each side)."""

    stiffness_x_n_per_m: float
    stiffness_y_n_per_m: float
    stiffness_z_n_per_m: float
    damping_x_ns_per_m: float
    damping_y_ns_per_m: float
    damping_z_ns_per_m: float
    half_spacing_m: float

    @property
    def stiffness(self) -> tuple[float, float, float]:
        return (self.stiffness_x_n_per_m, self.stiffness_y_n_per_m, self.stiffness_z_n_per_m)

    @property
    def damping(self) -> tuple[float, float, float]:
        return (self.damping_x_ns_per_m, self.damping_y_ns_per_m, self.damping_z_ns_per_m)


@dataclass(frozen=True)
class Secondary(SixAxis):
    """One flexicoil spring group (one side of a bogie), between bogie frame and body."""

    height_m: float


@dataclass(frozen=True)
class TractionRod:
    """The longitudinal link of a bogie: a pin-pin rod from the bogie frame at the bogie
    centre to a body bracket ``length_m`` towards the unit's centre, at ``height_m``."""

    stiffness_n_per_m: float
    damping_ns_per_m: float
    height_m: float
    length_m: float


@dataclass(frozen=True)
class Units:
    """How many Bo-Bo units one vehicle entry holds and the inner drawbar between them."""

    count: int
    inner_stiffness_n_per_m: float
    inner_damping_ns_per_m: float


@dataclass(frozen=True)
class MbsLocomotive:
    """A locomotive's 3-D data (one vehicle file's ``[mbs]`` section), SI units, per unit."""

    name: str
    source: str
    length_m: float
    units: Units
    body: CarBody  # one unit's car body and its outer draft key (couplers attach there)
    bogie: BogieLayout
    bogie_frame: RigidPart
    wheelset: Wheelset
    primary: SixAxis
    secondary: Secondary
    traction_rod: TractionRod
    representative: tuple[str, ...]
    coupler: CouplerEnd | None = None
    brake_shoe: BrakeShoeData | None = None

    @property
    def unit_length_m(self) -> float:
        """One unit's share of the length over couplers (m)."""
        return self.length_m / self.units.count

    @property
    def bogie_mass_kg(self) -> float:
        """A bogie frame (with its drives) and its two wheelsets (kg)."""
        return self.bogie_frame.mass_kg + 2.0 * self.wheelset.mass_kg

    @property
    def unit_mass_kg(self) -> float:
        return self.body.mass_kg + 2.0 * self.bogie_mass_kg

    @property
    def total_mass_kg(self) -> float:
        return self.units.count * self.unit_mass_kg

    @property
    def axles(self) -> int:
        return 4 * self.units.count


def locomotive_from_table(raw_file: dict, *, where: str) -> MbsLocomotive:
    """Validate a parsed locomotive file's ``[mbs]`` section (*where* names the file)."""
    raw = raw_file.get("mbs")
    if not isinstance(raw, dict):
        raise InputError(f"{where}: no [mbs] table (the 3-D data of the locomotive)")
    valid = tuple(SECTIONS) + tuple(OPTIONAL_SECTIONS) + tuple(f.name for f in TOP)
    for key in raw:
        if key not in valid:
            raise InputError(f"{where} [mbs]: unknown key or table '{key}'"
                             f"{closest_name(key, valid)}; valid: {', '.join(valid)}")
    top = check_table({k: v for k, v in raw.items() if not isinstance(v, dict)}, TOP,
                      where=f"{where} [mbs]")
    v = {}
    for section, fields in SECTIONS.items():
        if section not in raw:
            raise InputError(f"{where}: missing table [mbs.{section}]")
        v[section] = check_table(raw[section], fields, where=f"{where} [mbs.{section}]")
    for section, fields in OPTIONAL_SECTIONS.items():
        if section in raw:
            v[section] = check_table(raw[section], fields, where=f"{where} [mbs.{section}]")
    rep = top["representative"]
    if not isinstance(rep, list) or not all(isinstance(r, str) for r in rep):
        raise InputError(f"{where} [mbs] representative: expected a list of \"section.key\" "
                         "names")
    known = [f"{s}.{f.name}" for s, fields in (*SECTIONS.items(), *OPTIONAL_SECTIONS.items())
             for f in fields]
    for item in rep:
        if item not in known:
            raise InputError(f"{where} [mbs] representative: '{item}' is not a key"
                             f"{closest_name(item, known)}")
    for part in ("body", "bogie_frame"):
        v[part]["inertia_kgm2"] = _inertia(v[part]["inertia_kgm2"],
                                           f"{where} [mbs.{part}] inertia_kgm2")
    vehicle = raw_file.get("vehicle", {})
    veh = check_table(vehicle, (Field("mass_kg", **_M), Field("length_m", **_L),
                                Field("wheelbase_m", required=False, default=None, **_L),
                                Field("kind", "str")),
                      where=f"{where} [vehicle]", allow_extra=True)
    if veh["kind"] != "locomotive":
        raise InputError(f"{where} [mbs] kind = \"locomotive\" but [vehicle] kind is "
                         f"'{veh['kind']}'")
    meta = raw_file.get("meta", {})
    loco = MbsLocomotive(
        name=str(meta.get("name", "")), source=str(meta.get("source", "")),
        length_m=float(veh["length_m"]), units=Units(**v["units"]), body=CarBody(**v["body"]),
        bogie=BogieLayout(**v["bogie"]), bogie_frame=RigidPart(**v["bogie_frame"]),
        wheelset=Wheelset(**v["wheelset"]), primary=SixAxis(**v["primary"]),
        secondary=Secondary(**v["secondary"]), traction_rod=TractionRod(**v["traction_rod"]),
        representative=tuple(rep), coupler=_coupler_end(v.get("coupler")),
        brake_shoe=BrakeShoeData(**v["brake_shoe"]) if "brake_shoe" in v else None)
    _check_consistency(loco, veh, where)
    return loco


def _check_consistency(lo: MbsLocomotive, veh: dict, where: str) -> None:
    heights = [("wheelset.radius_m", lo.wheelset.radius_m),
               ("secondary.height_m", lo.secondary.height_m),
               ("body.cg_height_m", lo.body.cg_height_m)]
    for (n0, h0), (n1, h1) in zip(heights, heights[1:]):
        if not h1 > h0:
            raise InputError(f"{where} [mbs]: {n1} = {h1} m must lie above {n0} = {h0} m")
    half_unit = 0.5 * lo.unit_length_m
    if not (0.5 * lo.bogie.centre_distance_m < lo.body.draft_key_x_m < half_unit):
        raise InputError(f"{where} [mbs.body] draft_key_x_m: {lo.body.draft_key_x_m} m must lie "
                         f"beyond the bogie centres (+-{0.5 * lo.bogie.centre_distance_m} m) "
                         f"and inside half a unit's length over couplers ({half_unit:.3f} m)")
    reach = 0.5 * (lo.bogie.centre_distance_m + lo.bogie.wheelbase_m)
    if lo.traction_rod.length_m >= 0.5 * lo.bogie.centre_distance_m:
        raise InputError(f"{where} [mbs.traction_rod] length_m: {lo.traction_rod.length_m} m "
                         f"must be shorter than half the bogie centres "
                         f"({0.5 * lo.bogie.centre_distance_m} m)")
    if reach >= half_unit:
        raise InputError(f"{where} [mbs.bogie]: the wheelsets reach +-{reach:.3f} m, beyond "
                         f"half a unit's length ({half_unit:.3f} m)")
    if abs(lo.total_mass_kg - veh["mass_kg"]) > 0.005 * veh["mass_kg"]:
        raise InputError(f"{where} [mbs]: the parts weigh {lo.total_mass_kg:.0f} kg "
                         f"({lo.units.count} units of body + 2 x {lo.bogie_mass_kg:.0f} kg "
                         f"bogies) but [vehicle] mass_kg is {veh['mass_kg']:.0f} kg; expected "
                         "within 0.5 %")
    if veh["wheelbase_m"] is not None and \
            abs(veh["wheelbase_m"] - lo.bogie.centre_distance_m) > 1e-6:
        raise InputError(f"{where} [mbs.bogie] centre_distance_m: {lo.bogie.centre_distance_m} m "
                         f"differs from [vehicle] wheelbase_m = {veh['wheelbase_m']} m")
