"""Disk cache of wheel-rail contact tables: each table is built once per input, not once per run.

Building a :class:`~trainsim3d.mbs.contact_table.WheelRailTable` runs the contact search at
every grid point (4-10 s for a run's table); its result depends only on

* the four profiles (right and left wheel and rail: name, kind, coordinates, flange back),
* the wheelset and track dimensions (:class:`~trainsim3d.contact.WheelsetTrack`: radii, back
  to back, gauge and its height, rail inclination) and the search settings of the
  :class:`~trainsim3d.contact.ContactGeometry` (resampling step, multi-point gap, minimum
  separation, roll),
* the table grid (lateral range and step, yaw values) and the elastic constants,
* the code that builds it (the source text of :data:`BUILDER_MODULES`).

:func:`cached_wheel_rail_table` hashes all of these (SHA-256 of a canonical text: floats by
``float.hex``, arrays by their bytes) into the file name ``wrt-<hash>.npz``. A hit is used only
when the file loads, carries the same key inside, and has the shapes and finite axes a table
must have; a corrupt, truncated or stale file is rebuilt and overwritten, never trusted. Files
are written atomically (a temporary file in the cache directory, then ``os.replace``), so a
run that stops mid-write or two processes writing the same table leave a whole file or none.

Cache directory (:func:`cache_dir`): ``$TRAINSIM3D_CACHE`` when set (``off`` disables the disk
cache), else ``$XDG_CACHE_HOME/trainsim3d`` or ``~/.cache/trainsim3d`` (``%LOCALAPPDATA%`` on
Windows). Deleting the directory is always safe.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import inspect
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from trainsim3d.contact import ContactGeometry
from trainsim3d.mbs.contact_table import N_COLUMNS, SIDES, WheelRailTable, build_wheel_rail_table

CACHE_ENV = "TRAINSIM3D_CACHE"
"""Environment variable naming the cache directory (``off`` disables the disk cache)."""
FORMAT_VERSION = 1
"""Layout of the cache files; part of the key."""
BUILDER_MODULES = ("trainsim3d.mbs.contact_table", "trainsim3d.contact.geometry",
                   "trainsim3d.contact.profiles", "trainsim3d.contact.hertz")
"""Modules whose source text is part of the key: a change to the table builder or the contact
search it calls misses the cache."""

_CODE_HASH: list[str] = []
_BUILDER_SIGNATURE = inspect.signature(build_wheel_rail_table)


def cache_dir() -> Path | None:
    """The cache directory (see the module docstring), or ``None`` when disabled."""
    value = os.environ.get(CACHE_ENV)
    if value is not None and value.strip():
        if value.strip().lower() == "off":
            return None
        return Path(value).expanduser()
    if sys.platform.startswith("win") and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"]) / "trainsim3d" / "cache"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "trainsim3d"


def code_hash() -> str:
    """SHA-256 of the source text of :data:`BUILDER_MODULES` (once per process)."""
    if not _CODE_HASH:
        digest = hashlib.sha256()
        for name in BUILDER_MODULES:
            digest.update(name.encode())
            digest.update(Path(importlib.import_module(name).__file__).read_bytes())
        _CODE_HASH.append(digest.hexdigest())
    return _CODE_HASH[0]


def _canonical(value) -> str:
    """A text that differs whenever *value* does (floats exact, arrays by bytes)."""
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return repr(value)
    if isinstance(value, float):
        return float(value).hex()
    if isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(value)
        return f"array{arr.dtype.str}{arr.shape}:{hashlib.sha256(arr.tobytes()).hexdigest()}"
    if isinstance(value, (tuple, list)):
        return "(" + ",".join(_canonical(v) for v in value) + ")"
    if isinstance(value, dict):
        return "{" + ",".join(f"{_canonical(k)}:{_canonical(value[k])}"
                              for k in sorted(value, key=str)) + "}"
    if dataclasses.is_dataclass(value):
        return type(value).__name__ + _canonical({f.name: getattr(value, f.name)
                                                  for f in dataclasses.fields(value)})
    raise TypeError(f"table cache key: cannot hash a {type(value).__name__}")


def table_key(geometry: ContactGeometry, **grid) -> str:
    """The cache key (hex SHA-256) of the table of *geometry* on *grid* (the keyword
    arguments of :func:`~trainsim3d.mbs.contact_table.build_wheel_rail_table`)."""
    bound = _BUILDER_SIGNATURE.bind(geometry, **grid)
    bound.apply_defaults()  # a default passed explicitly or left out gives the same key
    grid = {k: v for k, v in bound.arguments.items() if k != "geometry"}
    parts = {
        "format": FORMAT_VERSION,
        "code": code_hash(),
        "profiles": (geometry.wheel, geometry.rail, geometry.wheel_left, geometry.rail_left),
        "setup": geometry.setup,
        "search": (float(geometry.step_m), float(geometry.multi_point_gap_m),
                   float(geometry.min_separation_m), bool(geometry.wheelset_roll)),
        "grid": {k: (np.asarray(v, dtype=float) if isinstance(v, (tuple, list, np.ndarray))
                     else float(v)) for k, v in grid.items()},
    }
    return hashlib.sha256(_canonical(parts).encode()).hexdigest()


def _save(path: Path, key: str, table: WheelRailTable) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = json.dumps({"key": key, "nominal_radius_m": table.nominal_radius_m,
                       "shear_modulus_pa": table.shear_modulus_pa, "poisson": table.poisson,
                       "meta": table.meta})
    fd, tmp = tempfile.mkstemp(prefix=".wrt-", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, y_m=table.y_m, yaw_rad=table.yaw_rad, left=table.values["left"],
                     right=table.values["right"], meta=np.array(meta))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load(path: Path, key: str) -> WheelRailTable | None:
    """The table in *path* if it is whole and carries *key*, else ``None``."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            y_m = np.ascontiguousarray(data["y_m"], dtype=float)
            yaw = np.ascontiguousarray(data["yaw_rad"], dtype=float)
            values = {side: np.ascontiguousarray(data[side], dtype=float) for side in SIDES}
    except Exception:  # noqa: BLE001 - any unreadable file is rebuilt
        return None
    if meta.get("key") != key:
        return None
    shape = (N_COLUMNS, yaw.size, y_m.size)
    if (y_m.ndim != 1 or yaw.ndim != 1 or y_m.size < 5 or yaw.size < 2
            or not (np.all(np.isfinite(y_m)) and np.all(np.diff(y_m) > 0.0))
            or not (np.all(np.isfinite(yaw)) and np.all(np.diff(yaw) > 0.0))
            or any(values[s].shape != shape or not np.all(np.isfinite(values[s]))
                   for s in SIDES)):
        return None
    inner = meta.get("meta", {})
    return WheelRailTable(y_m=y_m, yaw_rad=yaw, values=values,
                          nominal_radius_m=float(meta["nominal_radius_m"]),
                          shear_modulus_pa=float(meta["shear_modulus_pa"]),
                          poisson=float(meta["poisson"]), meta=inner)


def cached_wheel_rail_table(geometry: ContactGeometry, *, directory: Path | str | None = None,
                            **grid) -> WheelRailTable:
    """:func:`~trainsim3d.mbs.contact_table.build_wheel_rail_table` of *geometry* on *grid*,
    read from the disk cache when a valid file exists, else built and stored (see the module
    docstring). ``directory`` overrides :func:`cache_dir`."""
    folder = Path(directory) if directory is not None else cache_dir()
    if folder is None:
        return build_wheel_rail_table(geometry, **grid)
    key = table_key(geometry, **grid)
    path = folder / f"wrt-{key[:32]}.npz"
    if path.is_file():
        table = _load(path, key)
        if table is not None:
            return table
    table = build_wheel_rail_table(geometry, **grid)
    try:
        _save(path, key, table)
    except OSError:
        pass  # a read-only or full cache directory costs a rebuild next time, nothing else
    return table
