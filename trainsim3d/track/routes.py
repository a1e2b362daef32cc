"""Route files: load a ``track/*.toml`` route or a GIS ``.csv`` feature table as an Alignment.

Route TOML format
-----------------
::

    [meta]                       # required: where the route comes from
    source = "TRAIN_TRACK_2016 section 5.2"
    citation = "Liu et al., Vehicle System Dynamics 54(11), 2016"
    notes = "..."                # optional free text (assumptions)

    [route]
    name = "curve_r400_h100_l80" # default: the file name
    start_m = 0.0                # kilometre point of the first element (m)
    gauge_m = 1.435              # track gauge (m)
    rail_spacing_m = 1.5         # distance between rail-head centres over which cant is measured
    start_x_m = 0.0              # plan position and heading of the start point
    start_y_m = 0.0
    start_heading_deg = 0.0      # counter-clockwise from x; "0.3 rad" also accepted
    start_elevation_m = 0.0
    start_gradient = 0.0         # rise over run; "-12 permille" or "0.5 %" accepted
    max_cant_m = 0.180           # limit on |cant|; "150 mm" accepted
    min_radius_m = 50.0          # smallest |radius| of a circular curve
    runoff = "linear"            # default run-off shape: linear | cosine | bloss

    [[elements]]                 # plan elements in order; each starts where the last ended
    type = "tangent"             # tangent | clothoid | circular
    length_m = 250.0
    start_m = 0.0                # optional: checked (an overlap or a gap is an error)
    label = "approach"           # optional name used in messages

    [[elements]]
    type = "clothoid"            # curvature and cant run from the previous element's end values
    length_m = 80.0              # to the next element's start values (0 next to a clothoid or a
    runoff = "linear"            # route end); optional run-off shape and
    runoff_length_m = 80.0       # run-off length (centred; at most length_m)

    [[elements]]
    type = "circular"
    length_m = 300.0
    radius_m = 400.0             # signed: positive = left curve, negative = right curve
    cant_m = "100 mm"            # superelevation of the outer rail (>= 0, <= max_cant_m)

    [[vertical]]                 # points of gradient change, increasing s_m
    s_m = 500.0
    gradient = "-12 permille"    # gradient from this point on
    radius_m = 10000.0           # vertical curve radius centred on the point (0: none), eq. 13

A file may instead import a GIS feature table (``docs/measured-run-format.md``)::

    [gis]
    file = "gis/sample_offset_track.csv"   # relative to the TOML file
    transition_length_m = 40.0   # clothoids centred on each curve start and end
    design_speed_kmh = 60.0      # cant = rail_spacing v^2 / (g R), capped at max_cant_m; 0: none
    vertical_curve_radius_m = 10000.0
    min_grade_change = "2 permille"   # smaller gradient changes get no vertical curve

with the ``[route]`` keys ``gauge_m``, ``rail_spacing_m``, ``max_cant_m``, ``runoff`` and the
start position and heading also valid. ``load_route("...csv")`` imports a table with the defaults.

References
----------
TRAIN_TRACK_2016
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.datapath import data_folders, find_data_file
from trainsim3d.params.overrides import apply_overrides
from trainsim3d.params.schema import Field, check_sections, check_table, read_toml
from trainsim3d.track.alignment import (ELEMENT_TYPES, Alignment, ElementSpec, VerticalPoint,
                                        build_alignment)
from trainsim3d.track.geometry import RUNOFF_SHAPES
from trainsim3d.track.gis import GisFeatures, read_gis_features
from trainsim3d.units import G_MPS2

MAX_KILOMETRE_POINT_M = 1.0e7
"""Kilometre points and plan coordinates (m): 10 000 km, longer than any railway line."""
MAX_ELEMENT_LENGTH_M = 1.0e6
"""Longest plan element (m); absurd lengths would overflow the clothoid formulas."""
MAX_RADIUS_M = 1.0e6
"""Largest plan or vertical radius (m); straighter track is a tangent."""

META_FIELDS = [
    Field("source", "str", doc="where the data come from"),
    Field("citation", "str", required=False, default=""),
    Field("notes", "str", required=False, default=""),
]

_PLACEMENT_FIELDS = [
    Field("name", "str", required=False, default=None),
    Field("gauge_m", dimension="length", unit="m", required=False, default=1.435,
          min=0.5, max=3.0),
    Field("rail_spacing_m", dimension="length", unit="m", required=False, default=1.5,
          min=0.5, max=3.5),
    Field("start_x_m", dimension="length", unit="m", required=False, default=0.0,
          min=-MAX_KILOMETRE_POINT_M, max=MAX_KILOMETRE_POINT_M),
    Field("start_y_m", dimension="length", unit="m", required=False, default=0.0,
          min=-MAX_KILOMETRE_POINT_M, max=MAX_KILOMETRE_POINT_M),
    Field("start_heading_deg", dimension="angle", unit="deg", required=False, default=0.0,
          min=-360.0, max=360.0),
    Field("start_elevation_m", dimension="length", unit="m", required=False, default=0.0,
          min=-1000.0, max=9000.0),
    Field("max_cant_m", dimension="length", unit="m", required=False, default=0.180,
          min=0.0, max=0.300),
    Field("runoff", "str", required=False, default="linear", choices=tuple(RUNOFF_SHAPES)),
]

ROUTE_FIELDS = _PLACEMENT_FIELDS + [
    Field("start_m", dimension="length", unit="m", required=False, default=0.0,
          min=-MAX_KILOMETRE_POINT_M, max=MAX_KILOMETRE_POINT_M),
    Field("start_gradient", dimension="gradient", unit="", required=False, default=0.0,
          min=-0.1, max=0.1),
    Field("min_radius_m", dimension="length", unit="m", required=False, default=50.0, min=1.0,
          max=1.0e5),
]

_COMMON_ELEMENT_FIELDS = [
    Field("type", "str", choices=ELEMENT_TYPES),
    Field("length_m", dimension="length", unit="m", min=0.0, min_inclusive=False,
          max=MAX_ELEMENT_LENGTH_M),
    Field("start_m", dimension="length", unit="m", required=False, default=None,
          min=-MAX_KILOMETRE_POINT_M, max=MAX_KILOMETRE_POINT_M),
    Field("label", "str", required=False, default=""),
]
ELEMENT_FIELDS = {
    "tangent": _COMMON_ELEMENT_FIELDS,
    "clothoid": _COMMON_ELEMENT_FIELDS + [
        Field("runoff", "str", required=False, default=None, choices=tuple(RUNOFF_SHAPES)),
        Field("runoff_length_m", dimension="length", unit="m", required=False, default=None,
              min=0.0, min_inclusive=False, max=MAX_ELEMENT_LENGTH_M),
    ],
    "circular": _COMMON_ELEMENT_FIELDS + [
        Field("radius_m", dimension="length", unit="m", min=-MAX_RADIUS_M, max=MAX_RADIUS_M,
              doc="signed radius, positive for a left curve"),
        Field("cant_m", dimension="length", unit="m", required=False, default=0.0,
              min=-1.0, max=1.0),
    ],
}

VERTICAL_FIELDS = [
    Field("s_m", dimension="length", unit="m", min=-MAX_KILOMETRE_POINT_M,
          max=MAX_KILOMETRE_POINT_M),
    Field("gradient", dimension="gradient", unit="", min=-0.1, max=0.1),
    Field("radius_m", dimension="length", unit="m", required=False, default=0.0,
          min=-MAX_RADIUS_M, max=MAX_RADIUS_M),
    Field("label", "str", required=False, default=""),
]

GIS_FIELDS = [
    Field("file", "str", doc="GIS feature table, relative to the route file"),
    Field("transition_length_m", dimension="length", unit="m", required=False, default=40.0,
          min=0.0, max=2000.0),
    Field("design_speed_kmh", dimension="speed", unit="km/h", required=False, default=0.0,
          min=0.0, max=400.0),
    Field("vertical_curve_radius_m", dimension="length", unit="m", required=False,
          default=10000.0, min=0.0, max=MAX_RADIUS_M),
    Field("min_grade_change", dimension="gradient", unit="", required=False, default=0.002,
          min=0.0, max=0.2),
]


def equilibrium_cant(radius_m, *, speed_mps: float, rail_spacing_m: float):
    """Cant that balances the centrifugal acceleration, ``h = e v^2 / (g R)`` (m).

    ``e`` is the rail spacing, ``g`` = 9.81 m/s^2 (the standard balance of gravity and
    centrifugal force on a canted track; any railway engineering text).
    """
    return rail_spacing_m * speed_mps ** 2 / (G_MPS2 * np.abs(radius_m))


def alignment_from_gis(features: GisFeatures, *, transition_length_m: float = 40.0,
                       design_speed_mps: float = 0.0, vertical_curve_radius_m: float = 10000.0,
                       min_grade_change: float = 0.002, gauge_m: float = 1.435,
                       rail_spacing_m: float = 1.5, max_cant_m: float = 0.180,
                       runoff: str = "linear", x0_m: float = 0.0, y0_m: float = 0.0,
                       heading0_rad: float = 0.0, start_elevation_m: float = 0.0,
                       name: str | None = None) -> Alignment:
    """3-D alignment from the piecewise-constant description of a GIS feature table.

    The table gives only curve start and end points and radii. Each curve gets clothoid
    transitions of ``transition_length_m`` centred on its GIS start and end points (so that
    the curve keeps its GIS extent on average), shortened where curves are short or close: a
    transition is at most a quarter of its curve and half the tangent to a neighbour. Cant is
    ``equilibrium_cant`` at ``design_speed_mps`` rounded to 5 mm and capped at ``max_cant_m``
    (0 when no speed is given, or where a curve has no room for a transition). Each gradient
    change of at least ``min_grade_change`` gets a vertical curve of ``vertical_curve_radius_m``,
    shortened where neighbouring changes are closer than its tangent lengths.
    """
    start_m, end_m = features.start_m, features.end_m
    where = features.source
    curves = sorted(zip(features.curve_start_m, features.curve_end_m, features.curve_radius_m))
    half = []
    for k, (a, b, _) in enumerate(curves):
        room = [0.5 * transition_length_m, 0.25 * (b - a), a - start_m, end_m - b]
        if k > 0:
            room.append(0.5 * (a - curves[k - 1][1]))
        if k + 1 < len(curves):
            room.append(0.5 * (curves[k + 1][0] - b))
        half.append(max(0.0, min(room)))
    elements: list[ElementSpec] = []
    s = start_m

    def tangent_to(s_next: float, s_now: float) -> float:
        if s_next - s_now > 1e-6:
            elements.append(ElementSpec("tangent", s_next - s_now))
        return max(s_now, s_next)

    for (a, b, radius), h in zip(curves, half):
        cant = 0.0
        if design_speed_mps > 0 and h > 0:
            cant = float(equilibrium_cant(radius, speed_mps=design_speed_mps,
                                          rail_spacing_m=rail_spacing_m))
            cant = min(max_cant_m, round(cant / 0.005) * 0.005)
        s = tangent_to(a - h, s)
        label = f"GIS curve {a / 1000:.3f}-{b / 1000:.3f} km"
        if h > 0:
            elements.append(ElementSpec("clothoid", 2 * h, label=label + " entry"))
        elements.append(ElementSpec("circular", b - a - 2 * h, radius_m=float(radius),
                                    cant_m=cant, label=label))
        if h > 0:
            elements.append(ElementSpec("clothoid", 2 * h, label=label + " exit"))
        s = b + h
    tangent_to(end_m, s)
    # vertical profile: gradient changes at slope starts
    order = np.argsort(features.slope_start_m, kind="stable")
    slope_s = features.slope_start_m[order]
    slope_g = features.grade[order]
    start_gradient = 0.0
    points: list[tuple[float, float]] = []
    for s_k, g_k in zip(slope_s, slope_g):
        if s_k <= start_m:
            start_gradient = float(g_k)
        elif s_k < end_m:
            points.append((float(s_k), float(g_k)))
    vertical = []
    prev_g = start_gradient
    for k, (s_k, g_k) in enumerate(points):
        change = abs(g_k - prev_g)
        radius = 0.0
        if change >= min_grade_change and change > 0 and vertical_curve_radius_m > 0:
            before = s_k - (points[k - 1][0] if k > 0 else start_m)
            after = (points[k + 1][0] if k + 1 < len(points) else end_m) - s_k
            tangent = min(0.5 * vertical_curve_radius_m * change, 0.5 * before, 0.5 * after)
            radius = 2.0 * tangent / change
        vertical.append(VerticalPoint(s_k, g_k, radius, label=f"GIS slope {s_k / 1000:.3f} km"))
        prev_g = g_k
    return build_alignment(
        elements, name=name or Path(where).stem, start_m=start_m, gauge_m=gauge_m,
        rail_spacing_m=rail_spacing_m, x0_m=x0_m, y0_m=y0_m, heading0_rad=heading0_rad,
        start_elevation_m=start_elevation_m, start_gradient=start_gradient, vertical=vertical,
        max_cant_m=max_cant_m, runoff=runoff, source=where, where=where)


def resolve_route_path(path: str | Path) -> Path:
    """A route path as given, or a name or relative path looked up along the search path
    (``$TRAINSIM3D_PATH``, then the shipped ``track/``; see :mod:`trainsim3d.params.datapath`)."""
    path = Path(path)
    if path.is_file():
        return path
    found = find_data_file("track", path)
    return found if found is not None else path


def load_route(path: str | Path, *, overrides: Mapping[str, object] | None = None
               ) -> Alignment:
    """Load a route ``.toml`` file (format in this module's docstring) or a GIS ``.csv`` table.

    A bare name such as ``"curve_r400_h100_l80"`` is looked up in the ``track/`` folders of the
    search path (``$TRAINSIM3D_PATH``, then the shipped data). Every error is an
    :class:`~trainsim3d.errors.InputError` naming the file and the element, point or key.
    *overrides* maps dotted keys of a ``.toml`` route file (``route.start_m``,
    ``elements.2.radius_m``) to values set before validation
    (:mod:`trainsim3d.params.overrides`).
    """
    path = resolve_route_path(path)
    if not path.is_file():
        names = route_names()
        raise InputError(f"{path}: route file not found; give a path or one of the route "
                         f"names{closest_name(path.stem, names)}: {', '.join(names)}")
    if path.suffix.lower() == ".csv":
        if overrides:
            raise InputError(f"{path}: a GIS feature table has no keys to override "
                             f"({', '.join(overrides)}); override a .toml route instead")
        return alignment_from_gis(read_gis_features(path))
    if path.suffix.lower() != ".toml":
        raise InputError(f"{path}: a route is a .toml route file or a .csv GIS feature table")
    data = apply_overrides(read_toml(path), overrides, where=str(path))
    where = str(path)
    check_sections(data, where=where, tables=("meta", "route", "gis"),
                   arrays=("elements", "vertical"), required=("meta",))
    meta = check_table(data.get("meta"), META_FIELDS, where=f"{where} [meta]")
    if "gis" in data:
        for key in ("elements", "vertical"):
            if key in data:
                raise InputError(f"{where}: [{key}] cannot be combined with [gis]; a GIS route "
                                 "takes its elements and profile from the table")
        route = check_table(data.get("route", {}), _PLACEMENT_FIELDS, where=f"{where} [route]")
        gis = check_table(data["gis"], GIS_FIELDS, where=f"{where} [gis]")
        features = read_gis_features(path.parent / gis["file"])
        return alignment_from_gis(
            features, transition_length_m=gis["transition_length_m"],
            design_speed_mps=gis["design_speed_kmh"],
            vertical_curve_radius_m=gis["vertical_curve_radius_m"],
            min_grade_change=gis["min_grade_change"], gauge_m=route["gauge_m"],
            rail_spacing_m=route["rail_spacing_m"], max_cant_m=route["max_cant_m"],
            runoff=route["runoff"], x0_m=route["start_x_m"], y0_m=route["start_y_m"],
            heading0_rad=route["start_heading_deg"],  # check_table returns SI: rad
            start_elevation_m=route["start_elevation_m"], name=route["name"] or path.stem)
    route = check_table(data.get("route", {}), ROUTE_FIELDS, where=f"{where} [route]")
    raw_elements = data.get("elements")
    if not isinstance(raw_elements, list) or not raw_elements:
        raise InputError(f"{where}: needs at least one [[elements]] table (or a [gis] table)")
    elements = []
    for k, table in enumerate(raw_elements):
        label = f"{where} [[elements]] {k + 1}"
        kind = table.get("type") if isinstance(table, dict) else None
        if not isinstance(kind, str) or kind not in ELEMENT_FIELDS:
            check_table(table, _COMMON_ELEMENT_FIELDS[:1], where=label, allow_extra=True)
        values = check_table(table, ELEMENT_FIELDS[kind], where=f"{label} ({kind})")
        elements.append(ElementSpec(
            type=kind, length_m=values["length_m"], radius_m=values.get("radius_m"),
            cant_m=values.get("cant_m", 0.0), runoff=values.get("runoff"),
            runoff_length_m=values.get("runoff_length_m"), start_m=values["start_m"],
            label=values["label"]))
    raw_vertical = data.get("vertical", [])
    if not isinstance(raw_vertical, list):
        raise InputError(f"{where}: [[vertical]] must be an array of tables")
    vertical = []
    for k, table in enumerate(raw_vertical):
        values = check_table(table, VERTICAL_FIELDS, where=f"{where} [[vertical]] {k + 1}")
        vertical.append(VerticalPoint(values["s_m"], values["gradient"], values["radius_m"],
                                      label=values["label"]))
    return build_alignment(
        elements, name=route["name"] or path.stem, start_m=route["start_m"],
        gauge_m=route["gauge_m"], rail_spacing_m=route["rail_spacing_m"],
        x0_m=route["start_x_m"], y0_m=route["start_y_m"],
        heading0_rad=route["start_heading_deg"], start_elevation_m=route["start_elevation_m"],
        start_gradient=route["start_gradient"], vertical=vertical,
        max_cant_m=route["max_cant_m"], min_radius_m=route["min_radius_m"],
        runoff=route["runoff"], source=meta["source"], where=where)


def route_names() -> list[str]:
    """Names of the route files in the ``track/`` folders of the search path (shipped and
    ``$TRAINSIM3D_PATH``); the first file of a name along the path is the one that counts."""
    found: dict[str, Path] = {}
    for folder in data_folders("track"):
        for p in sorted(folder.glob("*.toml")):
            found.setdefault(p.stem, p)
    return sorted(name for name, p in found.items() if _is_route_file(p))


def _is_route_file(path: Path) -> bool:
    try:
        data = read_toml(path)
    except InputError:
        return False
    return "elements" in data or "gis" in data


__all__ = ["alignment_from_gis", "equilibrium_cant", "load_route", "resolve_route_path",
           "route_names"]
