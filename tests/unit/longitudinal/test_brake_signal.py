"""Brake-command arrival times along the train (closed form: distance over wave speed)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from trainsim3d.longitudinal.model import BrakeSystem, TrainModel, build_connections
from trainsim3d.longitudinal.profile import level_straight_profile
from trainsim3d.longitudinal.state import pack_train
from trainsim3d.params.vehicles import load_vehicle


def _model(brakes):
    loco, wagon = load_vehicle("hxd2"), load_vehicle("c80")
    vehicles = [loco] + [wagon] * 10 + [replace(loco, traction_group=2)] + [wagon] * 10
    return TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                      profile=level_straight_profile(), brakes=brakes)


def test_front_initiated_wave_reaches_each_vehicle_at_distance_over_speed():
    arrays = pack_train(_model(BrakeSystem(system="pneumatic", emergency_speed_mps=280.0)),
                        dt_s=1e-3)
    # centre of vehicle i is half lengths away: loco 38.228 m, wagons 12.0 m
    expected_3 = (38.228 / 2 + 12.0 + 12.0 + 12.0 / 2) / 280.0
    delays = arrays.signal_delay_s(280.0)
    assert delays[0] == 0.0
    assert delays[3] == pytest.approx(expected_3, rel=1e-12)
    assert np.all(np.diff(delays) > 0)


def test_radio_distributed_power_vents_at_the_remote_locomotive_after_its_delay():
    brakes = BrakeSystem(system="pneumatic", emergency_speed_mps=280.0,
                         initiation="locomotives", remote_delay_s=0.5)
    arrays = pack_train(_model(brakes), dt_s=1e-3)
    delays = arrays.signal_delay_s(280.0)
    remote = 11
    assert delays[remote] == pytest.approx(0.5)  # the front wave would need 0.57 s
    # a wagon just behind the remote locomotive hears it first
    behind = arrays.centre_m[remote + 1] - arrays.centre_m[remote]
    assert delays[remote + 1] == pytest.approx(0.5 + behind / 280.0)
    # ECP: simultaneous
    assert np.all(pack_train(_model(BrakeSystem()), dt_s=1e-3).signal_delay_s(math.inf) == 0.0)
