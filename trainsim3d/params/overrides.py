"""Dotted-key overrides of the raw tables of a data file, applied before validation.

A key such as ``scenario.start_speed_kmh``, ``brakes.system`` or ``consist.2.count`` names a
value in the raw TOML tables of a file: sections and keys separated by dots, entries of an
array of tables (``[[consist]]``, ``[[driving]]``) by their 1-based number. Overrides are
applied to a copy of the raw tables, so the loaders validate the result as if the file held
it and their errors name the key (an unknown key gets the closest valid name there).

Values given on the command line (``--set KEY=VALUE``) are parsed as TOML scalars or arrays
(``96``, ``1.5``, ``true``, ``"ecp"``, ``[1, 2]``); a value that is not valid TOML is taken as
a plain string (``brakes.system=ecp``).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from trainsim3d.errors import InputError, closest_name

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def split_key(key: str) -> list[str]:
    """The parts of a dotted key; empty parts are refused."""
    if not isinstance(key, str) or not key:
        raise InputError(f"override key: expected a dotted name such as "
                         f"'scenario.start_speed_kmh', got {key!r}")
    parts = key.split(".")
    if any(not part.strip() for part in parts):
        raise InputError(f"override '{key}': empty part in the dotted name")
    return [part.strip() for part in parts]


def set_value(raw: dict, parts: list[str], value: Any, *, where: str, key: str) -> None:
    """Set ``raw[parts[0]][parts[1]]... = value`` in place.

    A missing last key is created (the validation then accepts or refuses it by name); a
    missing section or table on the way is created as well, except inside an array of
    tables, whose entries are addressed by their 1-based number and must exist.
    """
    node: Any = raw
    path = []
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(path) or "the file"
        if isinstance(node, list):
            if not part.isdigit() or not 1 <= int(part) <= len(node):
                raise InputError(f"{where}: override '{key}': [[{'.'.join(path)}]] has "
                                 f"{len(node)} entries; expected a number 1..{len(node)}, "
                                 f"got '{part}'")
            index = int(part) - 1
            if last:
                raise InputError(f"{where}: override '{key}': an entry of [[{'.'.join(path)}]] "
                                 "is a table; name one of its keys")
            node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                return
            if part not in node:
                node[part] = {}
            elif not isinstance(node[part], (dict, list)):
                raise InputError(f"{where}: override '{key}': '{part}' in {here} is a value, "
                                 "not a table")
            node = node[part]
        else:  # pragma: no cover - guarded above
            raise InputError(f"{where}: override '{key}': '{part}' is not a table")
        path.append(part)


def apply_overrides(raw: Mapping, overrides: Mapping[str, object] | None, *,
                    where: str) -> dict:
    """A deep copy of *raw* with every ``dotted.key -> value`` of *overrides* set."""
    out = copy.deepcopy(dict(raw))
    for key, value in (overrides or {}).items():
        set_value(out, split_key(key), copy.deepcopy(value), where=where, key=key)
    return out


def split_overrides(overrides: Mapping[str, object] | None, *, prefixes: tuple[str, ...],
                    where: str, sections: tuple[str, ...]) -> dict[str, dict[str, object]]:
    """Group overrides by their first part: file sections in *sections* under ``""``, the
    keys of other files under their prefix (e.g. ``vehicles.c80.vehicle.mass_kg`` under
    ``"vehicles"`` as ``c80.vehicle.mass_kg``). An unknown first part names the closest."""
    groups: dict[str, dict[str, object]] = {"": {}}
    for prefix in prefixes:
        groups[prefix] = {}
    for key, value in (overrides or {}).items():
        parts = split_key(key)
        head = parts[0]
        if head in prefixes:
            if len(parts) < 2:
                raise InputError(f"{where}: override '{key}': name a key after '{head}.'")
            groups[head][".".join(parts[1:])] = value
        elif head in sections:
            groups[""][key] = value
        else:
            valid = sections + prefixes
            raise InputError(f"{where}: override '{key}': unknown section '{head}'"
                             f"{closest_name(head, valid)}; valid: {', '.join(valid)}")
    return groups


def parse_value(text: str) -> object:
    """A command-line value as a TOML scalar or array, else the text itself."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def parse_assignments(items: list[str] | tuple[str, ...]) -> dict[str, object]:
    """``["KEY=VALUE", ...]`` (``--set`` arguments) -> ``{KEY: parsed VALUE}``."""
    out: dict[str, object] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. "
                             "scenario.start_speed_kmh=60")
        split_key(key.strip())
        out[key.strip()] = parse_value(text.strip())
    return out
