"""Restart of a 1-D run from a saved state: the same numbers as the run from t = 0."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.longitudinal.model import Zone
from trainsim3d.longitudinal.solver import Restart, solve

from .test_stepping import _slack_brake_train

FIELDS = ("t_s", "position_m", "speed_mps", "coupler_force_n", "traction_n", "air_brake_n",
          "brake_fraction", "extremes")


def _run(model, controls, **kw):
    return solve(model, controls, duration_s=40.0, start_position_m=200.0,
                 start_speed_mps=5.0, dt_s=2e-3, output_interval_s=0.1, **kw)


@pytest.mark.parametrize("sample", [1, 50, 120, 399])
def test_restart_from_a_saved_state_equals_the_run_from_the_start_bit_for_bit(sample):
    # the run from t = 0 with every 10th state saved, restarted at a saved sample before,
    # inside and after the brake applications, slack impacts and the dynamic-brake command:
    # the same kernel on the same numbers from the same state (the search hints start empty
    # and only speed up look-ups), so no tolerance
    model, controls = _slack_brake_train()
    full = _run(model, controls, checkpoint_every=10)
    assert sorted(full.checkpoints)[:3] == [0, 10, 20]
    start = sample // 10 * 10
    again = _run(model, controls, restart=Restart(full, start))
    for name in FIELDS:
        assert np.array_equal(getattr(full, name), getattr(again, name)), name
    assert again.energy_j == full.energy_j
    assert again.steps == full.steps
    # and the saved state is not changed by the restarted run
    third = _run(model, controls, restart=Restart(full, start))
    assert np.array_equal(third.position_m, full.position_m)


def test_restart_of_a_run_with_a_zone_not_yet_entered_equals_its_run_from_the_start():
    # a fault zone ahead of the locomotive (centre at 200 m, zone from 600 m): the run with
    # the zone is the run without it until the locomotive reaches 600 m, so it can start
    # from a state of the run without it saved before then; after, it must differ
    model, controls = _slack_brake_train()
    nominal = _run(model, controls, checkpoint_every=10)
    faulty = dataclasses.replace(model, faults=(Zone(vehicle=0, from_m=300.0, to_m=400.0),))
    reached = int(np.argmax(nominal.position_m[:, 0] >= 300.0))
    assert reached > 20
    start = (reached - 5) // 10 * 10
    restarted = _run(faulty, controls, restart=Restart(nominal, start))
    reference = _run(faulty, controls)
    for name in FIELDS:
        assert np.array_equal(getattr(reference, name), getattr(restarted, name)), name
    assert not np.array_equal(reference.speed_mps, nominal.speed_mps)


def test_restart_needs_a_saved_state_and_the_same_step():
    model, controls = _slack_brake_train()
    full = _run(model, controls, checkpoint_every=10)
    with pytest.raises(InputError, match="no saved state"):
        _run(model, controls, restart=Restart(full, 15))
    with pytest.raises(InputError, match="dt"):
        solve(model, controls, duration_s=40.0, start_position_m=200.0, start_speed_mps=5.0,
              dt_s=1e-3, output_interval_s=0.1, restart=Restart(full, 10))
