"""`trainsim3d run` on a fidelity-3d scenario: the files it writes, static wheel loads, errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.cli import main
from trainsim3d.scenario import load_scenario
from trainsim3d.units import G_MPS2

ROOT = Path(__file__).resolve().parents[2]


def _scenario(tmp_path, *, consist='vehicle = "c80"', driving="", duration=0.2) -> Path:
    path = tmp_path / "one_c80.toml"
    path.write_text(f"""[meta]
name = "one C80 on tangent track (3-D)"
[scenario]
route = "{ROOT / 'track' / 'level_tangent_10km.toml'}"
start_m = 200.0
start_speed_kmh = 60.0
duration_s = {duration}
fidelity = "3d"
[[consist]]
{consist}
{driving}
[track3d]
settle_s = 1.0
output_interval_s = 0.01
""")
    return path


def test_run_3d_writes_its_files_and_wheel_loads_sum_to_the_weight(tmp_path, capsys,
                                                                  chromium_screenshot):
    out = tmp_path / "out"
    assert main(["run", str(_scenario(tmp_path)), "-o", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for name in metrics["outputs"]:
        assert (out / name).is_file(), name
    assert {"wheels.csv", "metrics.json", "scene.glb", "scene.png", "report.html",
            "wheels_Q.png"} <= set(metrics["outputs"])
    assert not list(tmp_path.glob(".out.*"))  # the temporary folder was renamed into place
    assert len(metrics["wheels"]) == 8 and metrics["outer_side"] is None
    assert metrics["code_version"]["exudyn"] and metrics["wall_s"] > 0
    assert metrics["settings"]["creep_law"] == "shen_hedrick_elkins"
    with (out / "wheels.csv").open() as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert header[:2] == ["time_s", "distance_m"]
    for w in range(1, 5):
        for col in (f"v1_ws{w}_left_Q_kN", f"v1_ws{w}_right_Y_kN", f"v1_ws{w}_y_mm",
                    f"v1_ws{w}_yaw_mrad"):
            assert col in header, col
    assert data[0, 0] == pytest.approx(0.0, abs=1e-9)
    # distance: the lead body's centre starts at start_m (placed upstream by V * settle_s)
    # and moves at the held speed (16.67 m/s for 0.2 s)
    assert data[0, 1] == pytest.approx(200.0, abs=0.05)
    assert data[-1, 1] - data[0, 1] == pytest.approx(60 / 3.6 * 0.2, rel=1e-3)
    q_total = data[:, [i for i, c in enumerate(header) if c.endswith("_Q_kN")]].sum(axis=1)
    weight_kn = metrics["mass_t"] * G_MPS2
    # Static balance: on level tangent track the rails carry the whole weight (100 t, the
    # vehicle's mass; track masses are not in this rigid-track run). 0.1 %: what the settle
    # leaves of the drop onto the springs is a bounce of a few hundredths of a millimetre
    # (measured: the sum drifts by 0.15 kN over the run), i.e. inertia forces far below 1 kN.
    assert np.all(np.abs(q_total - weight_kn) < 1e-3 * weight_kn)
    assert "largest Y/Q" in capsys.readouterr().out
    # the run's report renders with its pictures (scene and plots): hundreds of colours
    image, colours = chromium_screenshot(out / "report.html", "run_3d_report")
    assert colours > 200, colours


@pytest.mark.parametrize("consist,driving,message", [
    ('vehicle = "hxd2"', '[[driving]]\nat_s = 0.0\nnotch = 12',
     "[[driving]] #1: a 3-D run under traction needs [track3d] speed_control = false"),
    ('vehicle = "hxd2"', '[[driving]]\nat_km = 0.3\nnotch = 12',
     "[[driving]] #1: a 3-D run takes notches at a time (at_s), not at a position"),
    ('vehicle = "c80"', '[[driving]]\nat_s = 1.0\nair_brake = "service"',
     "[[driving]] #1: a braking 3-D run needs [track3d] speed_control = false"),
    ('vehicle = "c80"\ncount = 9', "", "9 vehicles in 3-D"),
])
def test_3d_refusals_are_one_line_errors(tmp_path, capsys, consist, driving, message):
    path = _scenario(tmp_path, consist=consist, driving=driving)
    assert main(["run", str(path), "-o", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "one_c80.toml" in err[0]
    assert not (tmp_path / "o").exists()


def test_run_3d_two_wagons_couplers_and_emergency_brake(tmp_path):
    """Two coupled C80 under an emergency application at t = 0: couplers3d.csv has the coupler
    columns, and each shoe presses with the 1-D engine's block force beta c K_max."""
    path = _scenario(tmp_path, consist='vehicle = "c80"\ncount = 2',
                     driving='[[driving]]\nat_s = 0.0\nair_brake = "emergency"', duration=0.3)
    text = path.read_text().replace("settle_s = 1.0", "settle_s = 0.5\nspeed_control = false")
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out), "--no-progress"]) == 0
    with (out / "couplers3d.csv").open() as f:
        rows = list(csv.reader(f))
    assert {"time_s", "c1_force_kN", "c1_swing_front_deg", "c1_swing_rear_deg",
            "c1_lateral_kN"} <= set(rows[0])
    with (out / "wheels.csv").open() as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    last = dict(zip(header, data[-1]))
    # c80: K_max 18.5 kN, emergency level 1.17, exponential filling to 95 % in 8 s, so
    # beta(t) = 1 - exp(-3 t / 8) from the signal's arrival, at the lead wagon at once and at
    # the second one 12 m / (the emergency propagation speed) later; the sample at t shows the
    # step from t to t + 0.5 ms (0.2 % more fill at t = 0.3 s), hence 1 %
    speed = load_scenario(path).model.brakes.emergency_speed_mps
    for v in (1, 2):
        beta = 1.0 - np.exp(-3.0 * (0.3 - (v - 1) * 12.0 / speed) / 8.0)
        for w in range(1, 5):
            for side in ("left", "right"):
                assert last[f"v{v}_ws{w}_{side}_shoe_N_kN"] == pytest.approx(
                    18.5 * 1.17 * beta, rel=1e-2)
            assert last[f"v{v}_ws{w}_brake_moment_kNm"] > 0.0


def test_run_3d_locomotive_under_traction(tmp_path):
    """An HXD1 alone at full notch from t = 0: the run writes the locomotive's 16 wheels and
    its per-wheelset motor torque, T = F(v) / 8 * r with F = 9.6 MW / v at 60 km/h (the
    power-limited envelope of [traction]; 1 %: the motors see the wheels' rim speed,
    (1 + creepage) times the forward speed)."""
    path = _scenario(tmp_path, consist='vehicle = "hxd1"',
                     driving='[[driving]]\nat_s = 0.0\nnotch = 12', duration=0.1)
    text = path.read_text().replace("settle_s = 1.0", "settle_s = 0.3\nspeed_control = false")
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["wheels"]) == 16 and metrics["mass_t"] == pytest.approx(200.0)
    with (out / "wheels.csv").open() as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    row = dict(zip(header, data[1]))
    speed = row["v1_speed_kmh"] / 3.6
    for w in range(1, 9):
        assert row[f"v1_ws{w}_traction_torque_kNm"] == pytest.approx(
            9.6e6 / speed / 8 * 0.625 * 1e-3, rel=1e-2)
        assert row[f"v1_ws{w}_creep_fx_kN"] > 0.0
