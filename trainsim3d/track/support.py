"""Track support models under the wheels: Zhai-type ballasted track, moving rail mass, rigid.

Models are chosen by registered name (``track_model = "zhai_ballasted" | "moving_rail_mass" |
"rigid"``) and read from ``track/<name>.toml`` (``[meta]`` with the source). This module gives
the parameters as frozen dataclasses and the pure equations the multibody package wraps:

- the layered support of one rail at one sleeper (rail - pad - sleeper - ballast - subgrade,
  ZHAI_WANG_LIN_2004) as mass, damping and
  stiffness matrices, with its static series stiffness;
- the rail as an Euler-Bernoulli beam on the equivalent continuous (Winkler) foundation:
  static point-load deflection, equivalent stiffness and equivalent mass (Hetenyi, *Beams on
  Elastic Foundation*, 1946), used to reduce the layered track to one mass per wheel;
- the moving-rail-mass model: one lateral and one vertical rail mass under each wheel on a
  spring and damper to ground (the inertial-rail model of PASSENGER_BRAKING Table 3), with its ODE.

Directions: ``"vertical"`` (down positive deflection under a downward wheel load) and
``"lateral"``. Exudyn is not imported here.

References
----------
ZHAI_WANG_LIN_2004
HETENYI_1946
PASSENGER_BRAKING
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError, unknown_name_error
from trainsim3d.params.datapath import describe_search, find_data_file
from trainsim3d.params.schema import Field, check_table, read_toml

DIRECTIONS = ("vertical", "lateral")


def _check_direction(direction: str) -> None:
    if direction not in DIRECTIONS:
        raise unknown_name_error("direction", direction, DIRECTIONS)


@dataclass(frozen=True)
class ZhaiBallastedTrack:
    """Parameters of one rail of a ballasted track (Zhai-type), per sleeper bay.

    Masses and springs are per rail: ``sleeper_mass_kg`` is half a sleeper, ``ballast_mass_kg``
    the ballast block under one rail seat.
    """

    rail_youngs_modulus_pa: float
    rail_second_moment_vertical_m4: float
    rail_second_moment_lateral_m4: float
    rail_mass_per_length_kgpm: float
    pad_vertical_stiffness_npm: float
    pad_vertical_damping_nspm: float
    pad_lateral_stiffness_npm: float
    pad_lateral_damping_nspm: float
    sleeper_spacing_m: float
    sleeper_mass_kg: float
    ballast_mass_kg: float
    ballast_vertical_stiffness_npm: float
    ballast_vertical_damping_nspm: float
    ballast_lateral_stiffness_npm: float
    ballast_lateral_damping_nspm: float
    subgrade_stiffness_npm: float
    subgrade_damping_nspm: float
    source: str = ""

    name = "zhai_ballasted"

    def bending_stiffness(self, direction: str = "vertical") -> float:
        """Rail bending stiffness ``E I`` (N m^2) for bending in *direction*."""
        _check_direction(direction)
        second = (self.rail_second_moment_vertical_m4 if direction == "vertical"
                  else self.rail_second_moment_lateral_m4)
        return self.rail_youngs_modulus_pa * second


@dataclass(frozen=True)
class MovingRailMass:
    """One lateral and one vertical rail mass under each wheel, on spring and damper to ground."""

    vertical_mass_kg: float
    lateral_mass_kg: float
    vertical_stiffness_npm: float
    vertical_damping_nspm: float
    lateral_stiffness_npm: float
    lateral_damping_nspm: float
    source: str = ""

    name = "moving_rail_mass"


@dataclass(frozen=True)
class RigidTrack:
    """Rails fixed to the alignment: no support dynamics."""

    source: str = "rigid track (no parameters)"

    name = "rigid"


TRACK_MODELS = {"zhai_ballasted": ZhaiBallastedTrack, "moving_rail_mass": MovingRailMass,
                "rigid": RigidTrack}
"""Registered track-support models by name."""


# --- pure equations ---

def series_stiffness(*stiffness_npm: float) -> float:
    """Stiffness of springs in series, ``1 / sum(1/k_i)`` (N/m)."""
    if not stiffness_npm or min(stiffness_npm) <= 0:
        raise InputError(f"springs in series: needs positive stiffnesses, got {stiffness_npm}")
    return 1.0 / sum(1.0 / k for k in stiffness_npm)


def support_stiffness(track: ZhaiBallastedTrack, direction: str = "vertical") -> float:
    """Static stiffness of one rail seat to ground (N/m).

    Vertical: pad, ballast and subgrade in series; lateral: pad and ballast (the lateral model
    of the sleeper on the ballast has no subgrade spring).
    """
    _check_direction(direction)
    if direction == "vertical":
        return series_stiffness(track.pad_vertical_stiffness_npm,
                                track.ballast_vertical_stiffness_npm,
                                track.subgrade_stiffness_npm)
    return series_stiffness(track.pad_lateral_stiffness_npm, track.ballast_lateral_stiffness_npm)


def foundation_modulus(track: ZhaiBallastedTrack, direction: str = "vertical") -> float:
    """Equivalent continuous foundation modulus ``k_f = k_seat / spacing`` (N/m^2)."""
    return support_stiffness(track, direction) / track.sleeper_spacing_m


def winkler_beta(bending_stiffness_nm2, foundation_modulus_npm2):
    """Characteristic wavenumber ``beta = (k_f / (4 E I))^(1/4)`` (1/m) of a beam on a Winkler bed."""
    return (np.asarray(foundation_modulus_npm2) / (4.0 * np.asarray(bending_stiffness_nm2))) ** 0.25


def winkler_deflection(x_m, *, load_n: float, bending_stiffness_nm2: float,
                       foundation_modulus_npm2: float):
    """Static deflection of an infinite beam on a Winkler bed under a point load at ``x = 0``.

    ``w(x) = P beta / (2 k_f) exp(-beta |x|) (cos beta|x| + sin beta|x|)`` (Hetenyi 1946, ch. 2).

    References
    ----------
    HETENYI_1946
    """
    beta = winkler_beta(bending_stiffness_nm2, foundation_modulus_npm2)
    bx = beta * np.abs(np.asarray(x_m, dtype=float))
    return load_n * beta / (2.0 * foundation_modulus_npm2) * np.exp(-bx) * (np.cos(bx) + np.sin(bx))


def winkler_equivalent_stiffness(bending_stiffness_nm2, foundation_modulus_npm2):
    """Point-load stiffness of a beam on a Winkler bed, ``P / w(0) = 2 k_f / beta`` (N/m)."""
    return 2.0 * foundation_modulus_npm2 / winkler_beta(bending_stiffness_nm2,
                                                        foundation_modulus_npm2)


def winkler_equivalent_mass(mass_per_length_kgpm, bending_stiffness_nm2, foundation_modulus_npm2):
    """Rail mass moving with the wheel, ``m_eq = 3 m' / (2 beta)`` (kg).

    Derived (Rayleigh): the kinetic energy of the rail moving in the static shape ``w(x)/w(0) =
    exp(-beta|x|)(cos + sin)`` is ``m' integral (w/w0)^2 dx = m' * 2 * 3/(4 beta)`` times the
    squared velocity of the contact point, since ``integral_0^inf exp(-2u)(1 + sin 2u) du = 3/4``.
    """
    return 1.5 * mass_per_length_kgpm / winkler_beta(bending_stiffness_nm2,
                                                      foundation_modulus_npm2)


def support_chain_matrices(track: ZhaiBallastedTrack, direction: str = "vertical"):
    """Mass, damping and stiffness matrices of one rail seat of the Zhai-type track.

    Vertical degrees of freedom ``[rail, sleeper, ballast]``: the rail mass over one sleeper bay
    ``m' a`` on the pad (``kp, cp``), the half sleeper ``Ms`` on the ballast (``kb, cb``), the
    ballast block ``Mb`` on the subgrade (``kf, cf``) (Zhai, Wang & Lin 2004, the discretely
    supported model without the ballast shear coupling between neighbouring blocks). Lateral
    degrees of freedom ``[rail, sleeper]``: pad and ballast lateral springs.

    Returns
    -------
    M, C, K : ndarray
        Square matrices; ``M q'' + C q' + K q = f``.

    References
    ----------
    ZHAI_WANG_LIN_2004
    """
    _check_direction(direction)
    m_rail = track.rail_mass_per_length_kgpm * track.sleeper_spacing_m
    if direction == "vertical":
        masses = [m_rail, track.sleeper_mass_kg, track.ballast_mass_kg]
        springs = [track.pad_vertical_stiffness_npm, track.ballast_vertical_stiffness_npm,
                   track.subgrade_stiffness_npm]
        dampers = [track.pad_vertical_damping_nspm, track.ballast_vertical_damping_nspm,
                   track.subgrade_damping_nspm]
    else:
        masses = [m_rail, track.sleeper_mass_kg]
        springs = [track.pad_lateral_stiffness_npm, track.ballast_lateral_stiffness_npm]
        dampers = [track.pad_lateral_damping_nspm, track.ballast_lateral_damping_nspm]
    return np.diag(masses), chain_matrix(dampers), chain_matrix(springs)


def chain_matrix(elements) -> np.ndarray:
    """Stiffness (or damping) matrix of a chain of ``n`` masses and ``n`` springs.

    Spring ``i < n-1`` joins masses ``i`` and ``i+1``; spring ``n-1`` ties the last mass to
    ground: ``K[i,i] = k_{i-1} + k_i`` (with ``k_{-1} = 0``), ``K[i,i+1] = K[i+1,i] = -k_i``.
    """
    k = np.asarray(elements, dtype=float)
    n = k.size
    out = np.diag(k.copy())
    out[1:, 1:] += np.diag(k[:-1])
    idx = np.arange(n - 1)
    out[idx, idx + 1] = -k[:-1]
    out[idx + 1, idx] = -k[:-1]
    return out


def moving_rail_mass_from_zhai(track: ZhaiBallastedTrack, *, vertical_damping_nspm: float,
                               lateral_damping_nspm: float) -> MovingRailMass:
    """Reduce the Zhai-type track to one rail mass per wheel with the Winkler equivalents.

    Stiffness :func:`winkler_equivalent_stiffness` and mass :func:`winkler_equivalent_mass` in
    each direction; the damping has no static equivalent and is given.
    """
    values = {}
    for direction in DIRECTIONS:
        ei = track.bending_stiffness(direction)
        kf = foundation_modulus(track, direction)
        values[direction] = (winkler_equivalent_mass(track.rail_mass_per_length_kgpm, ei, kf),
                             winkler_equivalent_stiffness(ei, kf))
    return MovingRailMass(
        vertical_mass_kg=float(values["vertical"][0]), lateral_mass_kg=float(values["lateral"][0]),
        vertical_stiffness_npm=float(values["vertical"][1]),
        vertical_damping_nspm=vertical_damping_nspm,
        lateral_stiffness_npm=float(values["lateral"][1]), lateral_damping_nspm=lateral_damping_nspm,
        source=f"Winkler reduction of {track.source}")


def rail_mass_natural_frequency_hz(mass_kg, stiffness_npm):
    """Undamped natural frequency ``sqrt(k/m) / (2 pi)`` (Hz) of a rail mass on its support."""
    return np.sqrt(np.asarray(stiffness_npm) / np.asarray(mass_kg)) / (2.0 * np.pi)


def moving_rail_mass_matrices(track: MovingRailMass):
    """``M, C, K`` (2 x 2, degrees of freedom ``[lateral, vertical]``) of one wheel's rail mass."""
    return (np.diag([track.lateral_mass_kg, track.vertical_mass_kg]),
            np.diag([track.lateral_damping_nspm, track.vertical_damping_nspm]),
            np.diag([track.lateral_stiffness_npm, track.vertical_stiffness_npm]))


def moving_rail_mass_rhs(state, force_n, track: MovingRailMass):
    """Time derivative of ``[y, z, y', z']`` of rail masses under wheel forces ``[Fy, Fz]``.

    ``m q'' = F - c q' - k q`` per direction; arrays broadcast over leading axes (many wheels).
    """
    state = np.asarray(state, dtype=float)
    force = np.asarray(force_n, dtype=float)
    q, v = state[..., :2], state[..., 2:]
    m = np.array([track.lateral_mass_kg, track.vertical_mass_kg])
    c = np.array([track.lateral_damping_nspm, track.vertical_damping_nspm])
    k = np.array([track.lateral_stiffness_npm, track.vertical_stiffness_npm])
    return np.concatenate([v, (force - c * v - k * q) / m], axis=-1)


# --- files ---

META_FIELDS = [Field("source", "str"), Field("citation", "str", required=False, default=""),
               Field("notes", "str", required=False, default="")]


def _f(name: str, dimension: str, unit: str, **kw) -> Field:
    return Field(name, dimension=dimension, unit=unit, min=0.0, min_inclusive=False, **kw)


ZHAI_SECTIONS = {
    "rail": [_f("youngs_modulus_pa", "pressure", "pa"),
             Field("second_moment_vertical_m4", min=0.0, min_inclusive=False),
             Field("second_moment_lateral_m4", min=0.0, min_inclusive=False),
             Field("mass_per_length_kgpm", min=0.0, min_inclusive=False)],
    "pad": [_f("vertical_stiffness_npm", "stiffness", "n/m"),
            _f("vertical_damping_nspm", "damping", "ns/m"),
            _f("lateral_stiffness_npm", "stiffness", "n/m"),
            _f("lateral_damping_nspm", "damping", "ns/m")],
    "sleeper": [_f("spacing_m", "length", "m"), _f("mass_kg", "mass", "kg")],
    "ballast": [_f("mass_kg", "mass", "kg"), _f("vertical_stiffness_npm", "stiffness", "n/m"),
                _f("vertical_damping_nspm", "damping", "ns/m"),
                _f("lateral_stiffness_npm", "stiffness", "n/m"),
                _f("lateral_damping_nspm", "damping", "ns/m")],
    "subgrade": [_f("stiffness_npm", "stiffness", "n/m"), _f("damping_nspm", "damping", "ns/m")],
}
RAIL_MASS_SECTIONS = {
    "vertical": [_f("mass_kg", "mass", "kg"), _f("stiffness_npm", "stiffness", "n/m"),
                 _f("damping_nspm", "damping", "ns/m")],
    "lateral": [_f("mass_kg", "mass", "kg"), _f("stiffness_npm", "stiffness", "n/m"),
                _f("damping_nspm", "damping", "ns/m")],
}


def _sections(data: dict, spec: dict, where: str) -> dict[str, dict]:
    valid = ("meta", "model", *spec)
    for key in data:
        if key not in valid:
            raise InputError(f"{where}: unknown section [{key}]; valid: {', '.join(valid)}")
    return {name: check_table(data.get(name), fields_, where=f"{where} [{name}]")
            for name, fields_ in spec.items()}


def read_track_model(path: str | Path):
    """Read a track-support file (``[meta]``, ``[model] name``, parameter sections)."""
    path = Path(path)
    where = str(path)
    data = read_toml(path)
    meta = check_table(data.get("meta"), META_FIELDS, where=f"{where} [meta]")
    model = check_table(data.get("model"), [Field("name", "str", choices=tuple(TRACK_MODELS))],
                        where=f"{where} [model]")
    name = model["name"]
    source = f"{path.name}: {meta['source']}"
    if name == "rigid":
        _sections(data, {}, where)
        return RigidTrack(source=source)
    if name == "zhai_ballasted":
        s = _sections(data, ZHAI_SECTIONS, where)
        values = {f"{section}_{key}": value for section, table in s.items()
                  for key, value in table.items()}
        names = {f.name for f in fields(ZhaiBallastedTrack)}
        return ZhaiBallastedTrack(**{k: v for k, v in values.items() if k in names},
                                  source=source)
    s = _sections(data, RAIL_MASS_SECTIONS, where)
    return MovingRailMass(
        vertical_mass_kg=s["vertical"]["mass_kg"], lateral_mass_kg=s["lateral"]["mass_kg"],
        vertical_stiffness_npm=s["vertical"]["stiffness_npm"],
        vertical_damping_nspm=s["vertical"]["damping_nspm"],
        lateral_stiffness_npm=s["lateral"]["stiffness_npm"],
        lateral_damping_nspm=s["lateral"]["damping_nspm"], source=source)


def load_track_model(name_or_path: str | Path):
    """Track-support parameters by registered name (``track/<name>.toml`` along the search path
    of :mod:`trainsim3d.params.datapath`) or by file path.

    ``"rigid"`` needs no file.
    """
    text = str(name_or_path)
    if text in TRACK_MODELS:
        path = find_data_file("track", text)
        if path is None and text == "rigid":
            return RigidTrack()
        if path is None:
            raise InputError(f"track model '{text}': {text}.toml not found; searched "
                             f"{describe_search()}")
        return read_track_model(path)
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.is_file():
        return read_track_model(path)
    raise unknown_name_error("track model", text, TRACK_MODELS)
