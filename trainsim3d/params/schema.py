"""A small, explicit schema checker for TOML data files.

Each file section is described by a list of :class:`Field`. :func:`check_table` converts the
values to SI (through :mod:`trainsim3d.units`), checks types and ranges, and rejects unknown keys
with the closest valid name, so that a typo in a vehicle file never passes silently.

Ranges are stated, compared and reported in the unit the key names (``start_speed_kmh``: km/h),
whatever unit the file wrote the value in: a limit of 400 km/h is not compared with a speed in
m/s, and a message never shows an SI number under the file's unit name.
:func:`check_sections` checks the shape of a whole file first (a section written as a plain
value, ``coupler = "linear_slack"``, where a table is expected), :func:`check_interval` the
order of a pair of keys that bound an interval.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trainsim3d.errors import InputError, closest_name
from trainsim3d.params.textfile import read_text
from trainsim3d.units import finite_float, parse_quantity, unit_factor

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or a syntax error names the file (and line)."""
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None


@dataclass(frozen=True)
class Field:
    """One key of a data table.

    ``kind`` is ``"float"``, ``"int"``, ``"str"``, ``"bool"``, ``"list"`` (of floats),
    ``"table"`` (kept as is) or ``"any"``. For floats, ``dimension``/``unit`` let the file give
    ``"80 km/h"`` instead of a number in the key's unit; the value is returned in SI, while
    ``min``/``max`` are in ``unit`` (the key's unit). ``increasing`` asks a list to increase
    strictly (the speeds of a traction table, the deflections of a force table).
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
    increasing: bool = False


def _range_text(field: Field) -> str:
    low = "-inf" if field.min is None else f"{field.min:g}"
    high = "inf" if field.max is None else f"{field.max:g}"
    bracket = "[" if field.min_inclusive else "("
    unit = f" {field.unit}" if field.unit else ""
    return f"{bracket}{low}, {high}]{unit}"


def _number_text(value: float) -> str:
    """A number as a user wrote it: 12 significant digits, so that 450 km/h read through m/s
    shows as 450.0, not 450.00000000000006."""
    return repr(float(f"{value:.12g}"))


def _in_key_unit(value_si: float, field: Field) -> float:
    """*value_si* in the unit the key names (the unit of its range and of its messages)."""
    if field.dimension is None:
        return value_si
    return value_si / unit_factor(field.dimension, field.unit)


def _check_number(value: float, field: Field, where: str, *, given: Any = None) -> float:
    """Check the SI *value* against the field's range, compared in the key's unit."""
    if not math.isfinite(value):
        raise InputError(f"{where}: must be a finite number, got {value!r}")
    shown = _in_key_unit(value, field)
    too_low = field.min is not None and (shown < field.min if field.min_inclusive
                                          else shown <= field.min)
    too_high = field.max is not None and shown > field.max
    if too_low or too_high:
        unit = f" {field.unit}" if field.unit else ""
        wrote = f" (written {given!r})" if isinstance(given, str) else ""
        raise InputError(f"{where}: {_number_text(shown)}{unit}{wrote} is out of range; expected "
                         f"{_range_text(field)}")
    return value


def _check_increasing(values: list[float], field: Field, where: str) -> None:
    for i in range(1, len(values)):
        if values[i] <= values[i - 1]:
            unit = f" {field.unit}" if field.unit else ""
            raise InputError(f"{where}: values must increase strictly; item {i + 1} "
                             f"({_number_text(_in_key_unit(values[i], field))}{unit}) follows "
                             f"{_number_text(_in_key_unit(values[i - 1], field))}{unit}")


def _convert(value: Any, field: Field, where: str) -> Any:
    kind = field.kind
    if kind == "float":
        if field.dimension is not None:
            number = parse_quantity(value, field.dimension, default_unit=field.unit, where=where)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            number = finite_float(value, where)
        else:
            raise InputError(f"{where}: expected a number, got {value!r}")
        return _check_number(number, field, where, given=value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where}: expected a whole number, got {value!r}")
        if abs(value) > 2 ** 53:
            digits = str(value)
            shown = digits if len(digits) <= 20 else f"{digits[:12]}... ({len(digits)} digits)"
            raise InputError(f"{where}: {shown} is out of range; expected {_range_text(field)}")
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
            item_where = f"{where} item {i + 1}"
            if field.dimension is not None:
                number = parse_quantity(item, field.dimension, default_unit=field.unit,
                                        where=item_where)
            elif isinstance(item, bool) or not isinstance(item, (int, float)):
                raise InputError(f"{item_where}: expected a number, got {item!r}")
            else:
                number = finite_float(item, item_where)
            out.append(_check_number(number, field, item_where, given=item))
        if field.increasing:
            _check_increasing(out, field, where)
        return out
    if kind == "table":
        if not isinstance(value, dict):
            raise InputError(f"{where}: expected a table, got {value!r}")
        return value
    return value


def check_sections(raw: dict[str, Any], *, where: str, tables: tuple[str, ...] = (),
                   arrays: tuple[str, ...] = (), required: tuple[str, ...] = (),
                   other: tuple[str, ...] = ()) -> None:
    """Check the top-level shape of a TOML file before its sections are read.

    *tables* must be ``[name]`` tables, *arrays* ``[[name]]`` arrays of tables, *other* are
    kept as they are (checked elsewhere); any other top-level key is unknown (closest match
    named), and *required* sections must be present.
    """
    valid = tables + arrays + other
    for key, value in raw.items():
        if key not in valid:
            raise InputError(f"{where}: unknown section [{key}]{closest_name(key, valid)}; "
                             f"valid: {', '.join(valid)}")
        if key in tables and not isinstance(value, dict):
            raise InputError(f"{where}: '{key}' must be a table [{key}] of keys, got the plain "
                             f"value {key} = {value!r}")
        if key in arrays:
            if isinstance(value, dict):
                raise InputError(f"{where}: '{key}' must be an array of tables, written "
                                 f"[[{key}]] (double brackets), got a single [{key}] table")
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                raise InputError(f"{where}: '{key}' must be an array of tables [[{key}]], got "
                                 f"{key} = {value!r}")
    for key in required:
        if key not in raw:
            brackets = f"[[{key}]]" if key in arrays else f"[{key}]"
            raise InputError(f"{where}: missing section {brackets}")


def check_interval(values: dict[str, Any], low: str, high: str, *, where: str,
                   unit: str = "") -> None:
    """An interval given by keys *low* and *high* (either may be absent) must not be reversed.
    """
    a, b = values.get(low), values.get(high)
    if a is not None and b is not None and b < a:
        unit = f" {unit}" if unit else ""
        raise InputError(f"{where}: reversed interval, {high} = {b:g}{unit} is before "
                         f"{low} = {a:g}{unit}; expected {low} <= {high}")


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
