"""Disk cache of contact tables: a hit is the same table, a changed input misses, a bad file is
rebuilt (trainsim3d.mbs.table_cache)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.contact.profiles import load_profile
from trainsim3d.mbs import table_cache
from trainsim3d.mbs.table_cache import cache_dir, cached_wheel_rail_table, table_key

# a small grid (about 1 s to build): the cache logic does not depend on the grid's size
GRID = dict(y_step_m=1e-3, y_max_m=0.008, yaw_rad=(-0.01, 0.01))


@pytest.fixture(scope="module")
def geometry() -> ContactGeometry:
    setup = WheelsetTrack(nominal_radius_m=0.42, rail_inclination_rad=math.atan(1 / 40))
    return ContactGeometry("LM", "CHN60", setup, multi_point_gap_m=3e-3)


def _same(a, b) -> None:
    """Bit-identical arrays and equal scalars (a cache that rounds would fail here)."""
    assert np.array_equal(a.y_m, b.y_m) and np.array_equal(a.yaw_rad, b.yaw_rad)
    for side in ("left", "right"):
        assert a.values[side].tobytes() == b.values[side].tobytes()
    assert (a.nominal_radius_m, a.shear_modulus_pa, a.poisson) == (
        b.nominal_radius_m, b.shear_modulus_pa, b.poisson)
    assert a.meta == b.meta


def _build_counter(monkeypatch):
    calls = []
    real = table_cache.build_wheel_rail_table

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)
    monkeypatch.setattr(table_cache, "build_wheel_rail_table", counted)
    return calls


def test_hit_returns_identical_table(geometry, tmp_path, monkeypatch):
    calls = _build_counter(monkeypatch)
    first = cached_wheel_rail_table(geometry, directory=tmp_path, **GRID)
    files = list(tmp_path.glob("wrt-*.npz"))
    assert len(files) == 1 and not list(tmp_path.glob(".wrt-*"))  # no temporary left behind
    second = cached_wheel_rail_table(geometry, directory=tmp_path, **GRID)
    assert len(calls) == 1  # the second came from disk
    _same(first, second)
    # the cached table is the one the builder gives
    _same(second, table_cache.build_wheel_rail_table(geometry, **GRID))


def test_changed_inputs_miss(geometry):
    key = table_key(geometry, **GRID)
    # the same inputs, defaults written out, give the same key
    assert table_key(geometry, **GRID, shear_modulus_pa=82e9) == key
    rail = load_profile("CHN60", kind="rail")
    bumped = dataclasses.replace(rail, z_m=rail.z_m + np.where(np.arange(rail.z_m.size) == 3,
                                                                1e-6, 0.0))
    changed = [
        ContactGeometry("LM", bumped, geometry.setup, multi_point_gap_m=3e-3),
        ContactGeometry("LM", "CHN60", dataclasses.replace(geometry.setup, gauge_m=1.436),
                        multi_point_gap_m=3e-3),
        ContactGeometry("LM", "CHN60", dataclasses.replace(geometry.setup,
                                                           rail_inclination_rad=1 / 20),
                        multi_point_gap_m=3e-3),
        ContactGeometry("LM", "CHN60", geometry.setup, multi_point_gap_m=2e-3),
    ]
    keys = {table_key(g, **GRID) for g in changed}
    keys.add(table_key(geometry, **{**GRID, "y_step_m": 5e-4}))
    keys.add(table_key(geometry, **{**GRID, "yaw_rad": (-0.01, 0.0, 0.01)}))
    assert key not in keys and len(keys) == 6


def test_code_change_misses(geometry, monkeypatch):
    key = table_key(geometry, **GRID)
    monkeypatch.setattr(table_cache, "_CODE_HASH", ["another builder"])
    assert table_key(geometry, **GRID) != key


@pytest.mark.parametrize("damage", ["truncate", "garbage", "other_key"])
def test_corrupt_or_stale_file_is_rebuilt(geometry, tmp_path, monkeypatch, damage):
    good = cached_wheel_rail_table(geometry, directory=tmp_path, **GRID)
    (path,) = tmp_path.glob("wrt-*.npz")
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:200])
    elif damage == "garbage":
        path.write_bytes(b"not a table")
    else:  # a whole file whose key is another table's (a hash-prefix clash or a stale format)
        other = tmp_path / "other"
        cached_wheel_rail_table(geometry, directory=other, **{**GRID, "y_step_m": 2e-3})
        path.write_bytes(next(other.glob("wrt-*.npz")).read_bytes())
    calls = _build_counter(monkeypatch)
    again = cached_wheel_rail_table(geometry, directory=tmp_path, **GRID)
    assert len(calls) == 1  # rebuilt, not trusted
    _same(good, again)
    calls.clear()
    _same(good, cached_wheel_rail_table(geometry, directory=tmp_path, **GRID))
    assert not calls  # and the rebuilt file is whole again


def test_cache_dir_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("TRAINSIM3D_CACHE", str(tmp_path / "c"))
    assert cache_dir() == tmp_path / "c"
    monkeypatch.setenv("TRAINSIM3D_CACHE", "off")
    assert cache_dir() is None
    monkeypatch.delenv("TRAINSIM3D_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert cache_dir() == tmp_path / "x" / "trainsim3d"
