"""The mixed 1-D/3-D coupling scheme (trainsim3d.mixed) without Exudyn: conservation with the
window replaced by its 1-D equivalent, idempotence of the exchange, the [window] schema."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.errors import InputError, SolverError
from trainsim3d.longitudinal.stepping import TrainStepper
from trainsim3d.mixed import run_window_1d, start_mixed, window_rule_from_table
from trainsim3d.scenario import load_scenario
from trainsim3d.window import Window, WindowRule

ROOT = Path(__file__).resolve().parents[2]
STEP_S = 5e-4
# HXD2 + 20 C80 on level tangent track: full traction notch from rest speed 60 km/h, then
# notch 0 at 3 s: a run-out through slack and draft gears, forces up to ~480 kN
OVERRIDES = {"consist.2.count": 20, "driving.1.notch": 8,
             "driving.2.brake_pipe_reduction_kpa": 0.0, "driving.2.at_s": 3.0,
             "driving.2.notch": 0}


def _scenario():
    return load_scenario(ROOT / "scenarios" / "short_braking_7.toml", overrides=OVERRIDES)


def _window(start_s: float, end_s: float) -> Window:
    return Window(vehicles=(10, 11, 12), focus_coupler=10, focus_vehicle=11, start_s=start_s,
                  end_s=end_s, peak_time_s=None, reason="test")


def test_window_as_its_1d_equivalent_reproduces_the_pure_1d_run():
    """Conservation: the same kernel on both sides, the boundary force formed from the window's
    actual state and applied with opposite signs, so the split train must give the monolithic
    run's forces to round-off (bound 1e-9 of the largest force: floating-point reordering only;
    a lag of one step would show as tens of kN in this run-out, measured 33-44 kN)."""
    sc = _scenario()
    t0, span = 2.0, 3.0
    ref = TrainStepper(sc.model, sc.controls, start_position_m=sc.start_position_m,
                       start_speed_mps=sc.start_speed_mps, dt_s=STEP_S)
    every = round(0.1 / STEP_S)
    first = round(t0 / STEP_S)
    rows = []
    for k in range(1, round((t0 + span) / STEP_S) + 1):
        ref.step()
        ref.commit()
        if k >= first and (k - first) % every == 0:
            rows.append(ref.state.coupler_force_n.copy())
    start = start_mixed(sc.model, sc.controls, _window(t0, t0 + span),
                        start_position_m=sc.start_position_m,
                        start_speed_mps=sc.start_speed_mps, step_s=STEP_S,
                        record_interval_s=0.1)
    hist = run_window_1d(sc.model, start, duration_s=span)
    mixed = hist["coupler_force_n"]
    expected = np.array(rows)[:len(mixed)]
    assert mixed.shape[0] >= 29
    assert np.allclose(hist["time_s"], t0 + 0.1 * np.arange(mixed.shape[0]), atol=1e-9)
    peak = np.abs(expected).max()
    assert peak > 1e5  # the run-out loads the couplers: the comparison is not of zeros
    assert np.abs(mixed - expected).max() <= 1e-9 * peak


def test_exchange_is_idempotent_for_a_repeated_step():
    sc = _scenario()
    start = start_mixed(sc.model, sc.controls, _window(0.5, 1.0),
                        start_position_m=sc.start_position_m,
                        start_speed_mps=sc.start_speed_mps, step_s=STEP_S)
    c = start.coupling
    state = start.stepper.state
    s, v = state.x[9:12].copy(), state.v[9:12].copy()
    t = state.t_s
    f1 = c.exchange(t, s, v)
    steps, t_after = start.stepper.steps, start.stepper.state.t_s
    f2 = c.exchange(t, s + 0.01, v)  # Exudyn repeats the pre-step call of a rejected step
    assert start.stepper.steps == steps and start.stepper.state.t_s == t_after
    assert f2 == f1
    c.exchange(t_after, s + v * STEP_S, v)
    assert start.stepper.steps == steps + 1
    with pytest.raises(SolverError, match="cannot go back"):
        c.exchange(t, s, v)


def test_window_table_schema():
    assert window_rule_from_table({}, where="x [window]") == WindowRule()
    rule = window_rule_from_table({"vehicles": [30, 31, 32], "start_s": 5.0, "end_s": 35.0},
                                  where="x [window]")
    assert rule.vehicles == (30, 31, 32) and rule.start_s == 5.0
    with pytest.raises(InputError, match=r"x \[window\].*'cout'"):
        window_rule_from_table({"cout": 3}, where="x [window]")
    with pytest.raises(InputError, match="consecutive"):
        window_rule_from_table({"vehicles": [3, 5]}, where="x [window]")
    with pytest.raises(InputError, match="whole numbers"):
        window_rule_from_table({"vehicles": [2.5]}, where="x [window]")


def test_fidelity_mixed_is_the_default_with_a_window(tmp_path):
    text = (ROOT / "scenarios" / "short_braking_7.toml").read_text()
    text = text.replace('route = "track/', f'route = "{ROOT}/track/')
    path = tmp_path / "w.toml"
    path.write_text(text + "\n[window]\n")
    assert load_scenario(path).fidelity == "mixed"
    path.write_text(text.replace("[scenario]", '[scenario]\nfidelity = "1d"') + "\n[window]\n")
    with pytest.raises(InputError, match=r"\[window\] is read only by mixed runs"):
        load_scenario(path)
