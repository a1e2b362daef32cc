"""The index scalars of runs with 3-D vehicles (maxima of metrics.json and of the histories),
checked against values worked out by hand on made-up histories."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.batch.adapter import maxima_3d, traction_ratio_low_rail
from trainsim3d.metrics.criteria import evaluate
from trainsim3d.metrics.wheels import wheel_maxima

ROOT = Path(__file__).resolve().parents[3]


def _histories() -> dict:
    """One vehicle, two wheelsets, 8 samples; a left curve (outer rail: right)."""
    n = 8
    h = {"time_s": np.arange(n) * 0.01, "distance_m": 100.0 + np.arange(n) * 0.2}
    for ws in (1, 2):
        h[f"v1_ws{ws}_left_Q_kN"] = np.full(n, 100.0)
        h[f"v1_ws{ws}_right_Q_kN"] = np.full(n, 120.0)
        h[f"v1_ws{ws}_left_Y_kN"] = np.full(n, 5.0)
        h[f"v1_ws{ws}_right_Y_kN"] = np.full(n, 20.0)
    # wheelset 2: one sample with Y_left + Y_right = -10 - 40 = -50 kN (|H| 50 kN), the right
    # wheel's Y/Q there 40/120 = 1/3
    h["v1_ws2_left_Y_kN"][3], h["v1_ws2_right_Y_kN"][3] = -10.0, 40.0
    h["v1_ws2_left_Y_kN"][3] = -90.0  # H = -90 + 40 = -50
    # wheelset 1, inner (left) wheel: T = hypot(3, 4) = 5 kN on N = 40 + 10 = 50 kN in the
    # last quarter (samples 6, 7): T/N = 0.1; before that T/N = hypot(30, 40) / 50 = 1
    h["v1_ws1_left_creep_fx_kN"] = np.r_[np.full(6, 30.0), 3.0, 3.0]
    h["v1_ws1_left_creep_fy_kN"] = np.r_[np.full(6, 40.0), 4.0, 4.0]
    h["v1_ws1_left_tread_N_kN"] = np.full(n, 40.0)
    h["v1_ws1_left_flange_N_kN"] = np.full(n, 10.0)
    h["c1_swing_front_deg"] = np.array([0.0, 1.0, -2.5, 0.5, 0, 0, 0, 0])
    h["c1_swing_rear_deg"] = np.array([0.0, 2.0, 1.0, 0.5, 0, 0, 0, 0])
    h["c1_force_kN"] = np.array([10.0, 250.0, -300.0, 0, 0, 0, 0, 0])
    return h


def test_maxima_of_made_up_histories():
    h = _histories()
    wheels = wheel_maxima(h, distance_m=h["distance_m"], outer_side="right")
    metrics = {"wheels": wheels, "outer_side": "right", "vehicles": 1,
               "final_speed_kmh": 59.5}
    verdicts = [v.as_dict() for v in evaluate(("GB/T5599-2019", "AAR-M1001-XI"), wheels)]
    out = maxima_3d(metrics, h, verdicts)
    assert out["max_abs_H_kN"] == pytest.approx(50.0)
    assert out["max_abs_Y_kN"] == pytest.approx(90.0)
    assert out["max_Q_kN"] == pytest.approx(120.0)
    # flange-climb ratio: right wheel +Y/Q (40/120), left wheel -Y/Q (90/100 at sample 3)
    assert out["max_derailment_coefficient"] == pytest.approx(0.9)
    # unloading: (110 - 100) / 110 on the left wheels (no sample changes the loads)
    assert out["max_unloading_rate"] == pytest.approx(10.0 / 110.0)
    assert out["max_abs_swing_deg"] == pytest.approx(2.5)
    assert out["max_coupler_tension_kN"] == pytest.approx(250.0)
    assert out["max_coupler_compression_kN"] == pytest.approx(-300.0)
    assert out["traction_ratio"] == pytest.approx(0.1)
    assert out["final_speed_kmh"] == 59.5 and out["wheel_lifted"] is False
    # GB/T 5599: Y/Q 0.9 > 0.8 fails; AAR's 50 ms window (5 samples at 10 ms, clipped at the
    # record's ends) averages the single-sample peaks away: worst the right wheel of wheelset 2
    # in the window around sample 1, clipped to samples 0-3: (40/120 + 3 x 20/120) / 4 = 5/24
    # (the left wheel's best is (0.9 - 3 x 0.05) / 4 = 0.1875), below 1.0: passes
    assert out["pass.GB/T5599-2019"] is False
    aar = next(v for v in verdicts if v["name"] == "AAR-M1001-XI")
    assert aar["value"] == pytest.approx(5.0 / 24.0)
    assert out["pass.AAR-M1001-XI"] is True
    # sampled every 0.1 s the record does not resolve 50 ms: not judged (never a silent pass)
    coarse = {k: v for k, v in h.items()}
    coarse["time_s"] = np.arange(8) * 0.1
    coarse_wheels = wheel_maxima(coarse, distance_m=h["distance_m"], outer_side="right")
    coarse_verdicts = [v.as_dict() for v in evaluate(("AAR-M1001-XI",), coarse_wheels)]
    assert maxima_3d(metrics, coarse, coarse_verdicts)["pass.AAR-M1001-XI"] is None


def test_a_mixed_runs_final_speed_is_its_first_3d_vehicles():
    h = {**_histories(), "v1_speed_kmh": np.linspace(60.0, 55.0, 8)}
    wheels = wheel_maxima(h, outer_side="right")
    out = maxima_3d({"wheels": wheels, "outer_side": "right", "vehicles": 1}, h, [])
    assert out["final_speed_kmh"] == 55.0
    assert not any(k.startswith("pass.") for k in out)  # no criteria named, no verdicts


def test_traction_ratio_needs_a_low_rail():
    h = _histories()
    assert traction_ratio_low_rail(h, outer_side=None, vehicles=1) is None
    # outer rail left: the low rail is the right one, which has no creep columns here
    assert traction_ratio_low_rail(h, outer_side="left", vehicles=1) is None


def test_vehicle_file_overrides_reach_the_3d_wagons():
    from trainsim3d.run3d import consist_vehicles
    from trainsim3d.scenario import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / "c70_curving_r500.toml",
                             overrides={"vehicles.c70.mbs.wedge.column_friction": 0.27})
    wagons = consist_vehicles(scenario)
    assert len(wagons) == 3 and all(w.wagon.wedge.column_friction == 0.27 for w in wagons)
    from trainsim3d.params.mbs import load_mbs_wagon

    assert load_mbs_wagon("c70").wedge.column_friction == 0.30  # the file's value
