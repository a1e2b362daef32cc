"""Wheel and rail profiles: reading, building from a geometric definition, smoothing, lookup.

Convention of every :class:`Profile` (the SIMPACK / CONTACT convention for a right-hand wheel on
a right-hand rail):

* ``y_m`` lateral, positive towards the **field side** (away from the track centre), strictly
  increasing;
* ``z_m`` vertical, positive **downwards**;
* wheel: origin on the nominal rolling circle, so the local rolling radius is
  ``r_nominal_m + z_m``; the flange lies at negative ``y_m``;
* rail: origin at the top of the rail (the file's origin), gauge face at negative ``y_m``; the
  rail surface height is ``-z_m``.

Sources:

* SIMPACK profile files (``.prw`` wheel, ``.prr`` rail): ``header`` / ``spline`` / ``point``
  blocks, lengths in the unit given by ``units.len.f`` (user unit per metre), optional
  ``mirror.y`` / ``mirror.z`` flags, which are applied on reading as SIMPACK and CONTACT do.
* Plain ``(y, z)`` tables: two columns, the header names the unit (``y_mm,z_mm`` or ``y_m,z_m``).
* Geometric definitions (TOML): a tangent-continuous chain of straight lines and circular arcs
  from the reference point, as standards draw profiles (:func:`build_profile_from_definition`).

Named profiles live in ``vehicles/profiles/`` (wheels) and ``track/profiles/`` (rails); see
:func:`available_profiles` and :func:`load_profile`.

References
----------
VOLLEBREGT_CONTACT
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.interpolate import CubicSpline

from trainsim3d.errors import InputError, unknown_name_error
from trainsim3d.params.datapath import data_folders
from trainsim3d.params.schema import Field, check_sections, check_table, read_toml
from trainsim3d.params.textfile import read_text

PROFILE_KINDS = ("wheel", "rail")


@dataclass(frozen=True)
class Profile:
    """A wheel or rail cross-section as a single-valued, strictly increasing ``z(y)``.

    Attributes
    ----------
    name : str
        Registered name or file stem.
    kind : str
        ``"wheel"`` or ``"rail"``.
    y_m, z_m : numpy.ndarray
        Lateral (towards field side) and vertical (downwards) coordinates, m.
    source : str
        Where the coordinates come from (file, standard, licence).
    """

    name: str
    kind: str
    y_m: np.ndarray
    z_m: np.ndarray
    source: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)
    flange_back_y_m: float | None = None
    """Wheels: lateral coordinate of the flange back (inner face), if the source states it."""

    def z_at(self, y_m: np.ndarray | float) -> np.ndarray:
        """Height ``z`` (m, downwards) at lateral positions ``y_m`` by linear interpolation.

        Outside the profile the value is ``nan``.
        """
        y = np.asarray(y_m, dtype=float)
        return np.interp(y, self.y_m, self.z_m, left=np.nan, right=np.nan)

    @property
    def span_m(self) -> tuple[float, float]:
        return float(self.y_m[0]), float(self.y_m[-1])


# --------------------------------------------------------------------------------------------
# checks shared by every reader


def profile_as_graph(y: np.ndarray, z: np.ndarray, *, where: str,
                     max_slope_deg: float = 89.0, lines: list[int] | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Turn ordered profile points into a strictly increasing graph ``z(y)``.

    Points must be finite. The order may be descending (it is reversed). Vertical runs at the
    ends (flange back, rail head sides; repeated ``y``) and segments steeper than
    ``max_slope_deg`` are trimmed; a reversal of ``y`` inside the profile (an undercut that
    is not at an end) is an error that names the point: its line in the file when *lines*
    (each point's line number) is given, else its number counted from 1.
    """
    if y.size < 4:
        raise InputError(f"{where}: a profile needs at least 4 points, got {y.size}")
    labels = np.asarray(lines if lines is not None else np.arange(1, y.size + 1))

    def at(k: int) -> str:
        return f"{where}:{labels[k]}" if lines is not None else f"{where}: point {labels[k]}"

    bad = ~(np.isfinite(y) & np.isfinite(z))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"{at(k)}: not a finite number (y={y[k]!r}, z={z[k]!r}); every row "
                         "needs finite y and z")
    if y[-1] < y[0]:
        y, z, labels = y[::-1], z[::-1], labels[::-1]
    dy = np.diff(y)
    dz = np.diff(z)
    tol = 1e-9 * max(1.0, float(np.ptp(y)))
    steep = np.abs(dz) > np.tan(np.radians(max_slope_deg)) * np.maximum(dy, 0.0)
    ok = (dy > tol) & ~steep
    # longest run of good segments
    best_len, best_start, start = 0, 0, None
    for i, good in enumerate(np.append(ok, False)):
        if good and start is None:
            start = i
        elif not good and start is not None:
            if i - start > best_len:
                best_len, best_start = i - start, start
            start = None
    if best_len < 3:
        raise InputError(f"{where}: no part of the profile has increasing lateral coordinate")
    lo, hi = best_start, best_start + best_len  # points lo..hi inclusive
    reversed_inside = np.flatnonzero(dy < -tol)
    inner = reversed_inside[(reversed_inside > lo) & (reversed_inside < hi)]
    if inner.size:
        k = int(inner[0]) + 1
        raise InputError(f"{at(k)}: lateral coordinate is not monotonic (y goes from "
                         f"{y[k - 1]:.6g} back to {y[k]:.6g}); give the points in order along "
                         "the profile")
    kept = hi - lo + 1
    if kept < 0.5 * y.size:
        # most of the profile is not a graph: the data are not in profile order
        k = int(np.flatnonzero(~ok)[0]) + 1
        raise InputError(f"{at(k)}: lateral coordinate is not monotonic; give the points in "
                         "order along the profile")
    return y[lo:hi + 1].copy(), z[lo:hi + 1].copy()


def _check_kind(kind: str, where: str) -> str:
    if kind not in PROFILE_KINDS:
        raise unknown_name_error("profile kind", kind, PROFILE_KINDS, where=where)
    return kind


def _orient_wheel(y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Mirror a wheel profile whose flange (largest ``z``) is on the positive side."""
    i_tip = int(np.argmax(z))
    if y[i_tip] > 0.0:
        return -y[::-1], z[::-1], True
    return y, z, False


# --------------------------------------------------------------------------------------------
# SIMPACK files

_KEY = re.compile(r"^\s*([A-Za-z_.]+)\s*=\s*([^!]*)")


def read_simpack_profile(path: str | Path, *, name: str | None = None) -> Profile:
    """Read a SIMPACK ``.prw`` (wheel) or ``.prr`` (rail) profile file.

    The ``point.begin`` ... ``point.end`` block holds ``y z [weight]`` rows; lines starting with
    ``!`` or ``%`` are comments. Lengths are divided by ``units.len.f`` (user unit per metre,
    1000 for mm). ``mirror.y = 1`` negates ``y``, ``mirror.z = 1`` negates ``z`` (SIMPACK
    profile file format, as read by CONTACT, Vollebregt, ``m_profile``). ``type`` 1 is a wheel,
    0 a rail; a wheel is put with its flange at negative ``y``.

    References
    ----------
    VOLLEBREGT_CONTACT
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: profile file not found")
    keys: dict[str, str] = {}
    rows: list[tuple[float, float]] = []
    row_lines: list[int] = []
    in_points = False
    block = ""
    for lineno, raw in enumerate(read_text(path, what="profile file").splitlines(), start=1):
        line = raw.strip()
        if not line or line[0] in "!%":
            continue
        low = line.lower()
        if low.startswith("point.begin"):
            in_points = True
            continue
        if low.startswith("point.end"):
            in_points = False
            continue
        if in_points:
            parts = line.replace(",", " ").split()
            try:
                values = [float(p) for p in parts[:2]]
            except ValueError:
                raise InputError(f"{path}:{lineno}: expected two numbers 'y z', got {line!r}"
                                 ) from None
            if len(values) < 2:
                raise InputError(f"{path}:{lineno}: missing z column in {line!r}; each row "
                                 "needs 'y z'")
            rows.append((values[0], values[1]))
            row_lines.append(lineno)
            continue
        if low.endswith(".begin"):
            block = low[: -len(".begin")] + "."
            continue
        if low.endswith(".end"):
            block = ""
            continue
        match = _KEY.match(line)
        if match:
            keys[block + match.group(1).lower()] = match.group(2).strip().strip("'\"")
    if not rows:
        raise InputError(f"{path}: no point.begin ... point.end block with profile points")

    def number(key: str, default: float) -> float:
        try:
            value = float(keys.get(key, default))
        except ValueError:
            raise InputError(f"{path}: {key} = {keys[key]!r} is not a number") from None
        if not math.isfinite(value):
            raise InputError(f"{path}: {key} = {keys[key]!r} is not a finite number")
        return value

    factor = number("spline.units.len.f", 1000.0)
    if not factor > 0.0:
        raise InputError(f"{path}: units.len.f must be positive, got {factor!r}")
    type_flag = int(number("header.type", 1.0 if path.suffix.lower() == ".prw" else 0.0))
    kind = "wheel" if type_flag == 1 else "rail"
    data = np.array(rows, dtype=float) / factor
    y, z = data[:, 0], data[:, 1]
    if int(number("spline.mirror.y", 0.0)) == 1:
        y = -y
    if int(number("spline.mirror.z", 0.0)) == 1:
        z = -z
    where = str(path)
    y, z = profile_as_graph(y, z, where=where, lines=row_lines)
    notes = []
    if kind == "wheel":
        y, z, flipped = _orient_wheel(y, z)
        if flipped:
            notes.append("mirrored so that the flange is at negative y")
    comment = keys.get("spline.comment", "")
    return Profile(name=name or path.stem, kind=kind, y_m=y, z_m=z,
                   source=f"{path.name}: {comment}".strip(": "), notes=tuple(notes))


# --------------------------------------------------------------------------------------------
# plain tables

_UNIT_FACTORS = {"m": 1.0, "mm": 1e-3}


def read_profile_table(path: str | Path, *, kind: str, name: str | None = None,
                       length_unit: str | None = None) -> Profile:
    """Read a plain two-column ``(y, z)`` table (comma, semicolon or blank separated).

    The first non-comment line may be a header naming the unit, ``y_mm,z_mm`` or ``y_m,z_m``;
    without one, ``length_unit`` (``"mm"`` or ``"m"``) must be given. Lines starting with ``#``
    are comments. Coordinates follow the :class:`Profile` convention (y to the field side, z
    down); a wheel given with its flange at positive ``y`` is mirrored.
    """
    path = Path(path)
    where = str(path)
    _check_kind(kind, where)
    if not path.is_file():
        raise InputError(f"{path}: profile file not found")
    unit = length_unit
    ys: list[float] = []
    zs: list[float] = []
    lines: list[int] = []
    for lineno, raw in enumerate(read_text(path, what="profile file").splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = [p for p in re.split(r"[,;\s]+", line) if p]
        if not ys and not zs and parts and not _is_number(parts[0]):
            header = [p.lower() for p in parts]
            if len(header) < 2 or not header[0].startswith("y") or not header[1].startswith("z"):
                raise InputError(f"{path}:{lineno}: header must name columns y and z with a "
                                 f"unit (y_mm,z_mm or y_m,z_m), got {line!r}")
            col_units = {h.split("_", 1)[1] if "_" in h else "" for h in header[:2]}
            if len(col_units) != 1 or next(iter(col_units)) not in _UNIT_FACTORS:
                raise InputError(f"{path}:{lineno}: header units {header[:2]} not valid; "
                                 "use y_mm,z_mm or y_m,z_m")
            unit = next(iter(col_units))
            continue
        if len(parts) < 2:
            raise InputError(f"{path}:{lineno}: missing z column in {line!r}; each row needs "
                             "y and z")
        try:
            y_val, z_val = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(f"{path}:{lineno}: expected two numbers, got {line!r}") from None
        if not (math.isfinite(y_val) and math.isfinite(z_val)):
            raise InputError(f"{path}:{lineno}: y and z must be finite numbers, got {line!r}")
        ys.append(y_val)
        zs.append(z_val)
        lines.append(lineno)
    if unit is None:
        raise InputError(f"{path}: no header naming the length unit (y_mm,z_mm or y_m,z_m) and "
                         "no length_unit given")
    if unit not in _UNIT_FACTORS:
        raise unknown_name_error("length unit", unit, _UNIT_FACTORS, where=where)
    y = np.array(ys) * _UNIT_FACTORS[unit]
    z = np.array(zs) * _UNIT_FACTORS[unit]
    y, z = _strictly_increasing(y, z, where=where, lines=lines)
    notes = []
    if kind == "wheel":
        y, z, flipped = _orient_wheel(y, z)
        if flipped:
            notes.append("mirrored so that the flange is at negative y")
    return Profile(name=name or path.stem, kind=kind, y_m=y, z_m=z, source=path.name,
                   notes=tuple(notes))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _strictly_increasing(y: np.ndarray, z: np.ndarray, *, where: str, lines: list[int]
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Plain tables must be a graph: ``y`` strictly monotonic; name the first bad line."""
    if y.size < 4:
        raise InputError(f"{where}: a profile needs at least 4 points, got {y.size}")
    step = np.diff(y) * (1.0 if y[-1] >= y[0] else -1.0)
    bad = np.flatnonzero(step <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{where}:{lines[i + 1]}: y is not strictly monotonic ({y[i]:.6g} "
                         f"then {y[i + 1]:.6g} m); a table needs one z per y, in order")
    if y[-1] < y[0]:
        y, z = y[::-1], z[::-1]
    return y, z


# --------------------------------------------------------------------------------------------
# geometric definitions (line / arc chains)

MAX_PROFILE_SIZE_MM = 500.0
"""Largest lateral length, height or arc radius of a profile part (mm): wheel and rail
profiles are about 150 mm wide; far larger numbers would only make huge point arrays."""
MAX_SLOPE = 60.0
"""Steepest line slope dz/dy accepted (about 89 degrees; the graph needs finite slopes)."""

_SEGMENT_FIELDS = (
    Field("type", kind="str", choices=("line", "arc", "line_to_z")),
    Field("length_mm", required=False, min=0.0, max=MAX_PROFILE_SIZE_MM, unit="mm",
          doc="lateral length of a line"),
    Field("slope", required=False, min=-MAX_SLOPE, max=MAX_SLOPE,
          doc="dz/dy of a line; default: keep the current slope"),
    Field("radius_mm", required=False, min=0.0, min_inclusive=False, max=MAX_PROFILE_SIZE_MM,
          unit="mm"),
    Field("end_angle_deg", required=False, min=-89.9, max=89.9, unit="deg",
          doc="slope angle atan(dz/dy) at the end of an arc"),
    Field("z_mm", required=False, min=-MAX_PROFILE_SIZE_MM, max=MAX_PROFILE_SIZE_MM, unit="mm",
          doc="line_to_z: end height"),
)


def _chain(segments: list[dict], *, direction: float, start_slope: float, where: str,
           step_m: float = 5e-5) -> tuple[np.ndarray, np.ndarray]:
    """Points of a tangent-continuous line/arc chain from (0, 0), moving in ``direction`` (±1).

    Slope angles are those of the graph, ``alpha = atan(dz/dy)``; along an arc of radius R the
    angle changes by ``ds / R`` (ds arc length) until ``end_angle_deg`` is reached.
    """
    ys, zs = [0.0], [0.0]
    alpha = math.atan(start_slope)
    for k, raw in enumerate(segments):
        seg = check_table(raw, _SEGMENT_FIELDS, where=f"{where} segment {k + 1}")
        y0, z0 = ys[-1], zs[-1]
        if seg["type"] == "line":
            if seg["length_mm"] is None:
                raise InputError(f"{where} segment {k + 1}: a line needs length_mm")
            if seg["slope"] is not None:
                alpha = math.atan(seg["slope"])
            length = seg["length_mm"] * 1e-3
            n = max(2, int(length / step_m))
            t = np.linspace(0.0, length, n + 1)[1:]
            ys.extend(y0 + direction * t)
            zs.extend(z0 + direction * t * math.tan(alpha))
        elif seg["type"] == "line_to_z":
            if seg["z_mm"] is None:
                raise InputError(f"{where} segment {k + 1}: line_to_z needs z_mm")
            dz = seg["z_mm"] * 1e-3 - z0
            if abs(math.tan(alpha)) < 1e-9 or dz * direction * math.tan(alpha) <= 0.0:
                raise InputError(f"{where} segment {k + 1}: z_mm={seg['z_mm']} cannot be "
                                 f"reached with slope {math.tan(alpha):.4g}")
            length = dz / (direction * math.tan(alpha))
            n = max(2, int(abs(dz) / step_m))
            t = np.linspace(0.0, length, n + 1)[1:]
            ys.extend(y0 + direction * t)
            zs.extend(z0 + direction * t * math.tan(alpha))
        else:
            if seg["radius_mm"] is None or seg["end_angle_deg"] is None:
                raise InputError(f"{where} segment {k + 1}: an arc needs radius_mm and "
                                 "end_angle_deg")
            radius = seg["radius_mm"] * 1e-3
            alpha1 = math.radians(seg["end_angle_deg"])
            sweep = alpha1 - alpha
            n = max(4, int(abs(sweep) * radius / step_m))
            a = np.linspace(alpha, alpha1, n + 1)
            # ds = R |da|; dy = dir cos(a) ds; dz = dir sin(a) ds
            sign = 1.0 if sweep >= 0 else -1.0
            yy = y0 + direction * sign * radius * (np.sin(a) - math.sin(alpha))
            zz = z0 - direction * sign * radius * (np.cos(a) - math.cos(alpha))
            ys.extend(yy[1:])
            zs.extend(zz[1:])
            alpha = alpha1
    return np.array(ys), np.array(zs)


_DEFINITION_META = (
    Field("name", kind="str"),
    Field("kind", kind="str", choices=PROFILE_KINDS),
    Field("source", kind="str"),
    Field("exactness", kind="str"),
    Field("licence", kind="str", required=False, default=""),
    Field("flange_back_y_mm", required=False, min=-MAX_PROFILE_SIZE_MM, max=0.0, unit="mm",
          doc="wheels: y of the flange back (inner face) from the reference point"),
)


def build_profile_from_definition(path: str | Path) -> Profile:
    """Build a profile from a TOML geometric definition (line / arc chain).

    The file has ``[meta]`` (name, kind, source, exactness), ``[start] slope`` (dz/dy at the
    reference point) and two lists ``[[field_side]]`` and ``[[gauge_side]]`` of segments, each
    ``{type = "line", length_mm, slope?}``, ``{type = "line_to_z", z_mm}`` or
    ``{type = "arc", radius_mm, end_angle_deg}``, followed from the reference point towards the
    field side (+y) and towards the flange / gauge face (-y).
    """
    path = Path(path)
    where = str(path)
    data = read_toml(path)
    check_sections(data, where=where, tables=("meta", "start"),
                   arrays=("field_side", "gauge_side"), required=("meta",))
    meta = check_table(data.get("meta"), _DEFINITION_META, where=f"{where} [meta]")
    start = check_table(data.get("start", {}), (Field("slope", required=False, default=0.0,
                                                      min=-MAX_SLOPE, max=MAX_SLOPE),),
                        where=f"{where} [start]")
    field_y, field_z = _chain(list(data.get("field_side", [])), direction=1.0,
                              start_slope=start["slope"], where=f"{where} [[field_side]]")
    gauge_y, gauge_z = _chain(list(data.get("gauge_side", [])), direction=-1.0,
                              start_slope=start["slope"], where=f"{where} [[gauge_side]]")
    y = np.concatenate([gauge_y[::-1], field_y[1:]])
    z = np.concatenate([gauge_z[::-1], field_z[1:]])
    y, z = profile_as_graph(y, z, where=where)
    back = meta["flange_back_y_mm"]
    return Profile(name=meta["name"], kind=meta["kind"], y_m=y, z_m=z,
                   source=f"{meta['source']} ({meta['exactness']})",
                   flange_back_y_m=None if back is None else back * 1e-3)


# --------------------------------------------------------------------------------------------
# smoothing and resampling


def resample_profile(profile: Profile, *, step_m: float = 1e-4,
                     smoothing_length_m: float = 0.0) -> Profile:
    """Resample on a uniform lateral grid, optionally smoothing with a Gaussian filter.

    The resampling interpolates with a cubic spline through the points
    (:class:`scipy.interpolate.CubicSpline`, not-a-knot ends); smoothing convolves ``z`` with a
    Gaussian of standard deviation ``smoothing_length_m`` in ``y`` (ends held by reflection),
    which removes measurement noise of wavelengths much shorter than that length while keeping
    radii much larger than it. Use 0 for analytic or already smooth profiles.
    """
    if not step_m > 0.0:
        raise InputError(f"profile resampling: step_m must be positive, got {step_m!r}")
    if smoothing_length_m < 0.0:
        raise InputError(f"profile smoothing: smoothing_length_m must be >= 0, got "
                         f"{smoothing_length_m!r}")
    y0, y1 = profile.span_m
    n = int(math.floor((y1 - y0) / step_m)) + 1
    grid = y0 + step_m * np.arange(n)
    z = CubicSpline(profile.y_m, profile.z_m)(grid)
    if smoothing_length_m > 0.0:
        z = gaussian_filter1d(z, smoothing_length_m / step_m, mode="nearest")
    notes = profile.notes + ((f"resampled every {step_m * 1e3:g} mm"
                              + (f", smoothed over {smoothing_length_m * 1e3:g} mm"
                                 if smoothing_length_m else "")),)
    return Profile(name=profile.name, kind=profile.kind, y_m=grid, z_m=z,
                   source=profile.source, notes=notes, flange_back_y_m=profile.flange_back_y_m)


def profile_slope_and_curvature(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """Slope ``dz/dy`` and signed curvature ``z'' / (1 + z'^2)^(3/2)`` (1/m) at the points.

    Computed from a cubic spline through the points. Positive curvature means ``z`` (downwards)
    is convex, i.e. the surface is concave seen from above.
    """
    spline = CubicSpline(profile.y_m, profile.z_m)
    d1 = spline(profile.y_m, 1)
    d2 = spline(profile.y_m, 2)
    return d1, d2 / (1.0 + d1 * d1) ** 1.5


# --------------------------------------------------------------------------------------------
# registry


def _profile_dirs() -> dict[str, tuple[Path, ...]]:
    """The ``profiles/`` folders of wheels (``vehicles/``) and rails (``track/``) along the search
    path of :mod:`trainsim3d.params.datapath`, first (user) folders first."""
    return {"wheel": tuple(f / "profiles" for f in data_folders("vehicles")),
            "rail": tuple(f / "profiles" for f in data_folders("track"))}


_SUFFIXES = (".prw", ".prr", ".toml", ".csv", ".txt")


def available_profiles(kind: str | None = None) -> dict[str, Path]:
    """Registered profile names (upper case) and their files, optionally of one kind.

    A name is the file stem in upper case, plus the ``alias`` stated by a line
    ``# alias: NAME`` (tables), ``! alias: NAME`` (SIMPACK) or ``alias = "NAME"`` in ``[meta]``.
    """
    out: dict[str, Path] = {}
    folders = [(k, f) for k, dirs in _profile_dirs().items() for f in dirs]
    for dir_kind, folder in reversed(folders):  # reversed: a user file overrides a shipped one
        if kind is not None and dir_kind != kind:
            continue
        if not folder.is_dir():
            continue
        for path in sorted(folder.iterdir()):
            if path.suffix.lower() not in _SUFFIXES:
                continue
            out[path.stem.upper()] = path
            for line in path.read_text(errors="replace").splitlines()[:40]:
                match = re.match(r"^\s*[#!%]?\s*alias\s*[:=]\s*\"?([A-Za-z0-9_\-]+)", line)
                if match:
                    out[match.group(1).upper()] = path
    return out


def load_profile(name_or_path: str | Path, *, kind: str | None = None,
                 length_unit: str | None = None) -> Profile:
    """Load a profile by registered name (``"S1002"``, ``"UIC60"``, ``"LM"``, ``"CHN60"``,
    ``"AAR1B"``, ``"136RE"``) or by path (``.prw``/``.prr``, ``.toml`` definition, or a
    ``(y, z)`` table, which needs ``kind``)."""
    text = str(name_or_path)
    path = Path(text)
    if not path.is_file():
        registry = available_profiles(kind)
        key = text.upper()
        if key not in registry:
            what = f"{kind} profile" if kind else "profile"
            raise unknown_name_error(what, text, registry)
        path = registry[key]
        name = key
    else:
        name = path.stem
    suffix = path.suffix.lower()
    if suffix in (".prw", ".prr"):
        profile = read_simpack_profile(path, name=name)
    elif suffix == ".toml":
        profile = build_profile_from_definition(path)
    else:
        if kind is None:
            parents = path.resolve().parents
            for dir_kind, dirs in _profile_dirs().items():
                if any(folder.resolve() in parents for folder in dirs):
                    kind = dir_kind
                    break
        if kind is None:
            raise InputError(f"{path}: a plain (y, z) table needs kind='wheel' or 'rail'")
        profile = read_profile_table(path, kind=kind, name=name, length_unit=length_unit)
    if kind is not None and profile.kind != kind:
        raise InputError(f"{path}: is a {profile.kind} profile, but a {kind} profile was asked")
    return profile
