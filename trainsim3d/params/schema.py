"""A small, explicit schema checker for TOML data files.

Each file section is described by a list of :class:`Field`. :func:`check_table` converts the
values to SI (through :mod:`trainsim3d.units`), checks types and ranges, and rejects unknown keys
with the closest valid name, so that a typo in a vehicle file never passes silently.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trainsim3d.errors import InputError, closest_name
from trainsim3d.units import parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or a syntax error names the file (and line)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None


@dataclass(frozen=True)
class Field:
    """One key of a data table.

    ``kind`` is ``"float"``, ``"int"``, ``"str"``, ``"bool"``, ``"list"`` (of floats),
    ``"table"`` (kept as is) or ``"any"``. For floats, ``dimension``/``unit`` let the file give
    ``"80 km/h"`` instead of a number in the key's unit; the value is returned in SI.
    """

    name: str
    kind: str = "float"
    required: bool = True
    default: Any = None
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    choices: tuple[str, ...] | None = None
    dimension: str | None = None
    unit: str = ""
    doc: str = ""


def _range_text(field: Field) -> str:
    low = "-inf" if field.min is None else repr(field.min)
    high = "inf" if field.max is None else repr(field.max)
    bracket = "[" if field.min_inclusive else "("
    return f"{bracket}{low}, {high}]"


def _check_number(value: float, field: Field, where: str) -> float:
    if not math.isfinite(value):
        raise InputError(f"{where}: must be a finite number, got {value!r}")
    too_low = field.min is not None and (value < field.min if field.min_inclusive
                                          else value <= field.min)
    too_high = field.max is not None and value > field.max
    if too_low or too_high:
        unit = f" {field.unit}" if field.unit else ""
        raise InputError(f"{where}: {value!r}{unit} is out of range; expected {_range_text(field)}")
    return value


def _convert(value: Any, field: Field, where: str) -> Any:
    kind = field.kind
    if kind == "float":
        if field.dimension is not None:
            number = parse_quantity(value, field.dimension, default_unit=field.unit, where=where)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            number = float(value)
        else:
            raise InputError(f"{where}: expected a number, got {value!r}")
        # range limits are stated in SI when a dimension is given
        return _check_number(number, field, where)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where}: expected a whole number, got {value!r}")
        return int(_check_number(float(value), field, where))
    if kind == "str":
        if not isinstance(value, str):
            raise InputError(f"{where}: expected text, got {value!r}")
        if field.choices is not None and value not in field.choices:
            raise InputError(f"{where}: '{value}' is not valid{closest_name(value, field.choices)};"
                             f" valid: {', '.join(field.choices)}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise InputError(f"{where}: expected true or false, got {value!r}")
        return value
    if kind == "list":
        if not isinstance(value, list):
            raise InputError(f"{where}: expected a list of numbers, got {value!r}")
        out = []
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise InputError(f"{where}[{i}]: expected a number, got {item!r}")
            out.append(_check_number(float(item), field, f"{where}[{i}]"))
        return out
    if kind == "table":
        if not isinstance(value, dict):
            raise InputError(f"{where}: expected a table, got {value!r}")
        return value
    return value


def check_table(table: Any, fields: list[Field] | tuple[Field, ...], *, where: str,
                allow_extra: bool = False) -> dict[str, Any]:
    """Validate *table* against *fields*; return ``{name: SI value}`` with defaults filled in.

    *where* is the location used in errors, for example ``"vehicles/c80.toml [longitudinal]"``.
    """
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a table of keys, got {table!r}")
    known = {f.name: f for f in fields}
    if not allow_extra:
        for key in table:
            if key not in known:
                raise InputError(f"{where}: unknown key '{key}'{closest_name(key, known)};"
                                 f" valid keys: {', '.join(known)}")
    out: dict[str, Any] = {}
    for field in fields:
        key_where = f"{where} {field.name}"
        if field.name in table:
            out[field.name] = _convert(table[field.name], field, key_where)
        elif field.required:
            unit = f" ({field.unit})" if field.unit else ""
            raise InputError(f"{where}: missing key '{field.name}'{unit}"
                             + (f": {field.doc}" if field.doc else ""))
        else:
            out[field.name] = field.default
    if allow_extra:
        for key, value in table.items():
            out.setdefault(key, value)
    return out
