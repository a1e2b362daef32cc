"""The study helpers: a focus vehicle's responses from made-up histories (values worked out by
hand) and the relative differences between runs."""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.batch.study import RESPONSES, focus_responses, relative_change_pct
from trainsim3d.errors import InputError

N = 6


def _window_of_two() -> dict:
    """Two 3-D vehicles at consist places 30 and 31 (v1, v2), two wheelsets each, on a right
    curve (outer rail: left); coupler 30 joins them (3-D), coupler 31 is the window's rear end
    (prescribed: no swing or lateral columns, its force comes from the 1-D side)."""
    h = {"time_s": np.arange(N) * 0.005}
    for v in (1, 2):
        for ws in (1, 2):
            h[f"v{v}_ws{ws}_left_Q_kN"] = np.full(N, 130.0)
            h[f"v{v}_ws{ws}_right_Q_kN"] = np.full(N, 110.0)
            h[f"v{v}_ws{ws}_left_Y_kN"] = np.full(N, -20.0)  # flange of the left (outer) wheel
            h[f"v{v}_ws{ws}_right_Y_kN"] = np.full(N, 8.0)
            for name in ("creep_fx", "creep_fy", "tread_N", "flange_N"):
                h[f"v{v}_ws{ws}_right_{name}_kN"] = np.zeros(N)
    # v2 wheelset 1, sample 2: outer wheel Y -52 kN on Q 130 kN: Y/Q 0.4; H = -52 + 8 = -44
    h["v2_ws1_left_Y_kN"][2] = -52.0
    # v2 wheelset 2, sample 4: left wheel unloaded to 90 against 110: Qbar 100, dQ/Qbar 0.1
    h["v2_ws2_left_Q_kN"][4] = 90.0
    # v2 right (inner, low rail) wheel of the guide wheelset: T = hypot(3, 4) = 5 on N 100 kN
    h["v2_ws1_right_creep_fx_kN"][:] = 3.0
    h["v2_ws1_right_creep_fy_kN"][:] = 4.0
    h["v2_ws1_right_tread_N_kN"][:] = 100.0
    # coupler 30, the 3-D one at the focus's front: its rear key (K2) is on the focus
    h["c30_force_kN"] = np.array([-100.0, -150.0, -200.0, -120.0, -80.0, -60.0])
    h["c30_swing_front_deg"] = np.full(N, 0.9)
    h["c30_swing_rear_deg"] = np.array([0.5, -1.2, 0.8, 0.1, 0.0, 0.3])
    h["c30_lateral_kN"] = np.full(N, 1.0)
    h["c30_lateral_rear_kN"] = np.array([0.5, -3.1, 2.0, 0.0, 0.0, 0.2])
    return h


def test_focus_responses_by_hand():
    h = _window_of_two()
    r = focus_responses(h, focus_place=31, first_place=30, outer_side="left",
                        boundary_force_kn={31: np.array([-90.0, -250.0, 10.0])})
    assert set(RESPONSES) <= set(r)
    assert r["max_outer_Y_kN"] == pytest.approx(52.0)
    assert r["max_outer_Q_kN"] == pytest.approx(130.0)
    assert r["max_outer_YQ"] == pytest.approx(52.0 / 130.0)  # -Y/Q on the left wheel
    assert r["max_unloading_rate"] == pytest.approx(0.1)
    assert r["max_H_kN"] == pytest.approx(44.0)
    assert r["max_H_axle1_kN"] == pytest.approx(44.0)
    # front coupler: the 3-D bar's values at the focus's key (K2), not those at K1
    assert r["front_swing_deg"] == pytest.approx(1.2)
    assert r["front_swing_mean_deg"] == pytest.approx(0.5 / 6.0)  # (0.5-1.2+0.8+0.1+0+0.3)/6
    assert r["front_coupler_lateral_kN"] == pytest.approx(3.1)
    assert r["front_coupler_max_abs_kN"] == pytest.approx(200.0)
    assert r["front_prescribed"] is False
    # rear coupler: the 1-D side's force, along the car's centre line
    assert r["rear_prescribed"] is True
    assert r["rear_coupler_max_abs_kN"] == pytest.approx(250.0)
    assert r["rear_swing_deg"] == 0.0 and r["rear_coupler_lateral_kN"] == 0.0
    assert r["rear_swing_mean_deg"] == 0.0
    assert r["traction_ratio"] == pytest.approx(0.05)


def test_focus_at_the_train_end_and_missing_columns():
    h = _window_of_two()
    # place 30 (v1) as focus of a 31-vehicle train whose window starts there: coupler 29 has no
    # history at all (neither 3-D nor a boundary force given) -> refused, naming it
    with pytest.raises(InputError, match="coupler 29"):
        focus_responses(h, focus_place=30, first_place=30, outer_side="left")
    # the focus as the train's last vehicle: no rear coupler -> zeros, not an error
    r = focus_responses(h, focus_place=31, first_place=30, outer_side="left", n_places=31)
    assert r["rear_coupler_max_abs_kN"] == 0.0 and r["rear_prescribed"] is False
    with pytest.raises(InputError, match="no wheels"):
        focus_responses(h, focus_place=33, first_place=30, outer_side="left")
    with pytest.raises(InputError, match="outer side"):
        focus_responses(h, focus_place=31, first_place=30, outer_side="up")


def test_relative_change():
    d = relative_change_pct({"a": 107.1, "b": 0.0, "c": 1.0, "d": None, "e": -90.0},
                            {"a": 100.0, "b": 0.0, "c": 0.0, "d": 1.0, "e": -100.0},
                            keys=("a", "b", "c", "d", "e", "f"))
    assert d["a"] == pytest.approx(7.1)
    assert d["b"] == 0.0
    assert d["c"] is None and d["d"] is None and d["f"] is None
    assert d["e"] == pytest.approx(10.0)  # against |reference|: -90 is 10 % above -100
    assert relative_change_pct({"a": float("nan")}, {"a": 1.0}, keys=("a",))["a"] is None
