"""Shared set-up of the wheel-rail tests: the LM wheel on CHN60 rail (1:40), tables built once
(and kept in the disk cache of trainsim3d.mbs.table_cache: its key holds the builder's source,
so a changed builder is rebuilt; tests/unit/mbs/test_table_cache.py checks the cache)."""

from __future__ import annotations

import math

import pytest

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.mbs.table_cache import cached_wheel_rail_table

RADIUS_M = 0.42
WHEELSET_MASS_KG = 1200.0
ROLL_YAW_INERTIA_KGM2 = 700.0
SPIN_INERTIA_KGM2 = 100.0


@pytest.fixture(scope="session")
def lm_chn60_geometry() -> ContactGeometry:
    setup = WheelsetTrack(nominal_radius_m=RADIUS_M, rail_inclination_rad=math.atan(1 / 40))
    return ContactGeometry("LM", "CHN60", setup, multi_point_gap_m=5e-3)


@pytest.fixture(scope="session")
def coarse_table(lm_chn60_geometry):
    """A coarse table for tests on the tread (0.5 mm, three yaw angles)."""
    return cached_wheel_rail_table(lm_chn60_geometry, y_step_m=5e-4, y_max_m=0.012,
                                   yaw_rad=(-0.02, 0.0, 0.02))


@pytest.fixture(scope="session")
def fine_table(lm_chn60_geometry):
    """The table for flange tests (0.2 mm, yaw every 5-10 mrad)."""
    return cached_wheel_rail_table(lm_chn60_geometry, y_step_m=2e-4, y_max_m=0.016,
                                   yaw_rad=(-0.02, -0.01, -0.005, 0.0, 0.005, 0.01, 0.02))
