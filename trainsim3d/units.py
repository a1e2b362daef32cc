"""Unit parsing at the edges.

Inside trainsim3d everything is SI with the unit in the name (``speed_mps``, ``force_n``).
Data files may give a number in the unit their key names (``speed_kmh = 80``) or a string with
an explicit unit (``speed = "80 km/h"``); this module turns either into SI once, on load.
"""

from __future__ import annotations

import math
import re

from trainsim3d.errors import InputError

G_MPS2 = 9.81
"""Standard gravity used throughout (the value the measured-run format declares)."""

KMH_PER_MPS = 3.6

# dimension -> {unit spelling: factor to SI}
_UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "ft": 0.3048},
    "speed": {"m/s": 1.0, "mps": 1.0, "km/h": 1 / 3.6, "kmh": 1 / 3.6, "kph": 1 / 3.6,
              "mph": 0.44704},
    "mass": {"kg": 1.0, "t": 1e3, "tonne": 1e3, "lb": 0.45359237},
    "force": {"n": 1.0, "kn": 1e3, "mn": 1e6, "kip": 4448.2216152605, "lbf": 4.4482216152605},
    "stiffness": {"n/m": 1.0, "kn/m": 1e3, "mn/m": 1e6, "kn/mm": 1e6},
    "damping": {"ns/m": 1.0, "n*s/m": 1.0, "kns/m": 1e3, "kn*s/m": 1e3, "mns/m": 1e6},
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
    "power": {"w": 1.0, "kw": 1e3, "mw": 1e6},
    "pressure": {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5},
    "gradient": {"": 1.0, "permille": 1e-3, "‰": 1e-3, "%": 1e-2, "percent": 1e-2},
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180},
    "dimensionless": {"": 1.0},
}

_NUM_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def parse_quantity(value: object, dimension: str, *, default_unit: str, where: str) -> float:
    """Convert *value* to SI.

    Parameters
    ----------
    value
        A number (taken in *default_unit*) or a string ``"<number> <unit>"``.
    dimension
        Key of the unit table (``"speed"``, ``"length"``, ...).
    default_unit
        Unit of a bare number, normally the unit named in the key (``speed_kmh`` -> ``"km/h"``).
    where
        ``"file: key"`` used in error messages.
    """
    if isinstance(value, bool):
        raise InputError(f"{where}: expected a number in {default_unit or 'no unit'}, "
                         f"got {value!r}")
    if isinstance(value, (int, float)):
        number, unit = finite_float(value, where), default_unit
    elif isinstance(value, str):
        match = _NUM_UNIT.match(value)
        if not match:
            raise InputError(f"{where}: cannot read a quantity from {value!r}; "
                             f"expected e.g. '12.5 {default_unit}'")
        number, unit = float(match.group(1)), match.group(2) or default_unit
    else:
        raise InputError(f"{where}: expected a number or a string with a unit, got {value!r}")
    result = number * unit_factor(dimension, unit, where=where)
    if not math.isfinite(result):
        raise InputError(f"{where}: value {value!r} is not finite")
    return result


def unit_factor(dimension: str, unit: str, *, where: str = "") -> float:
    """Factor from *unit* to SI in *dimension* (``unit_factor("speed", "km/h")`` is 1/3.6)."""
    table = _UNITS[dimension]
    key = unit.strip().lower().replace(" ", "")
    if key not in table:
        valid = ", ".join(repr(u) for u in table if u)
        prefix = f"{where}: " if where else ""
        raise InputError(f"{prefix}unit '{unit}' is not a {dimension} unit; valid: {valid}")
    return table[key]


def finite_float(value: int | float, where: str) -> float:
    """*value* as a float; an integer too large for a float is an error, not an overflow."""
    try:
        return float(value)
    except OverflowError:
        raise InputError(f"{where}: {str(value)[:20]}... is far too large a number") from None


def kmh_to_mps(speed_kmh):
    """km/h to m/s (works on arrays)."""
    return speed_kmh / KMH_PER_MPS


def mps_to_kmh(speed_mps):
    """m/s to km/h (works on arrays)."""
    return speed_mps * KMH_PER_MPS
