"""``run_scenario`` and ``trainsim3d run`` on valid edge cases and bad input: runs a user makes
(a lone vehicle, no locomotive, a standing start) work; bad input is refused up front with one
line naming the file and key or entry; results folders are complete or untouched."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.cli import main
from trainsim3d.errors import InputError, SolverError
from trainsim3d.params.vehicles import vehicle_names
from trainsim3d.scenario import load_scenario, run_scenario

ROOT = Path(__file__).resolve().parents[2]
PASSENGER = ROOT / "scenarios" / "passenger_emergency.toml"
SHORT = {"scenario.duration_s": 4.0, "scenario.output_interval_s": 0.5}
STIFF = ["--set", "scenario.dt_s=0.05", "--set",
         "vehicles.passenger_coach_26m.coupler.stiffness_n_per_m=1e9"]

LONE = """[meta]
name = "lone vehicle"
[scenario]
route = "{route}"
start_km = 1.0
start_speed_kmh = {speed}
duration_s = 5.0
output_interval_s = 0.5
[brakes]
system = "ecp"
[[consist]]
vehicle = "{vehicle}"
count = {count}
[[driving]]
at_s = 0.0
air_brake = "release"
"""


def _scenario(tmp_path, *, vehicle="c80", count=1, speed=0.0,
              route="track/level_tangent_10km.toml") -> Path:
    path = tmp_path / "lone.toml"
    path.write_text(LONE.format(vehicle=vehicle, count=count, speed=speed,
                                route=ROOT / route))
    return path


def _cli_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


# ---- valid runs that used to crash ---------------------------------------------------------

@pytest.mark.parametrize("name", vehicle_names())
def test_every_shipped_vehicle_alone_runs(tmp_path, name):
    # a lone vehicle on level track at 30 km/h with the brakes released: no coupler, and it
    # slows down only by its running resistance (never speeds up, never stops within 5 s)
    run = run_scenario(_scenario(tmp_path, vehicle=name, speed=30.0))
    assert run.worst["tension"] is None and run.worst["ranking"] == []
    assert run.summary["max_tension_kN"] is None
    assert run.summary["worst_compression_coupler"] is None
    v = run.result.speed_mps[:, 0]
    assert np.all(np.diff(v) <= 0.0) and 0.0 < v[-1] < 30.0 / 3.6


def test_lone_vehicle_results_folder_and_command_line(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(_scenario(tmp_path, vehicle="ss4")), "-o", str(out),
                 "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicles"] == 1 and summary["worst_tension"] is None
    for name in summary["outputs"]:
        assert (out / name).is_file(), name
    assert "no coupler forces" in capsys.readouterr().out


def test_wagons_without_locomotive_start_from_standstill_on_a_descent(tmp_path):
    # three C80 wagons released at rest on -12 permille: they start rolling (gravity 0.118
    # m/s^2 against about 0.009 m/s^2 of running resistance at rest), and after 40 s on the
    # slope the speed is between the frictionless g sin(theta) t = 4.7 m/s and 80 % of it
    path = _scenario(tmp_path, count=3, route="track/slope_minus12_permille.toml")
    run = run_scenario(path, overrides={"scenario.start_km": 3.0, "scenario.duration_s": 40.0})
    v_end = run.result.speed_mps[-1]
    bound = 9.81 * 0.012 / np.sqrt(1 + 0.012 ** 2) * 40.0
    assert np.all(v_end < bound) and np.all(v_end > 0.8 * bound)
    assert run.summary["worst_tension_coupler"] in (1, 2)


# ---- the engine's own results ---------------------------------------------------------------

def test_extremes_are_tracked_at_every_step_not_at_samples():
    # the same run sampled at every step and at 1 s: the extremes are those of the
    # every-step samples in both, while the 1 s samples alone miss the peaks
    dt = 1e-3
    fine = run_scenario(PASSENGER, overrides={**SHORT, "scenario.dt_s": dt,
                                              "scenario.output_interval_s": dt})
    coarse = run_scenario(PASSENGER, overrides={**SHORT, "scenario.dt_s": dt,
                                                "scenario.output_interval_s": 1.0})
    f = fine.result.coupler_force_n
    for run in (fine, coarse):
        assert run.summary["max_tension_kN"] == pytest.approx(f.max() / 1e3, rel=1e-12)
        assert run.summary["max_compression_kN"] == pytest.approx(f.min() / 1e3, rel=1e-12)
    assert np.array_equal(fine.result.extremes, coarse.result.extremes)
    assert coarse.summary["sampled_max_tension_kN"] < coarse.summary["max_tension_kN"]
    k = coarse.summary["worst_tension_coupler"] - 1
    i = int(np.argmax(f[:, k]))
    assert coarse.summary["worst_tension"]["time_s"] == pytest.approx(fine.result.t_s[i])


def test_duration_not_a_multiple_of_the_output_interval_runs_to_its_end():
    run = run_scenario(PASSENGER, overrides={"scenario.duration_s": 3.3,
                                             "scenario.output_interval_s": 0.5})
    assert run.result.t_s[-1] == pytest.approx(3.3, abs=0.5 * run.result.dt_s)
    assert run.summary["simulated_s"] == pytest.approx(3.3, abs=0.5 * run.result.dt_s)
    assert np.allclose(np.diff(run.result.t_s[:-1]), 0.5, atol=run.result.dt_s)


def test_runs_too_large_for_the_machine_are_refused_before_allocating():
    # (a standing start, so that the run fits on the route whatever its duration; the
    # passenger train's stable step is 5 ms, so a 1 ms output interval is one sample per step:
    # 2e8 samples of 6 x 21 + 20 + 1 floats = 235 GB)
    standing = {"scenario.start_speed_kmh": 0.0, "driving.2.at_s": 1.0}
    with pytest.raises(InputError, match=r"needs 1e\+11 steps of 21 vehicles .* beyond the "
                                         r"limit of 1e\+12 vehicle-steps"):
        run_scenario(PASSENGER, overrides={**standing, "scenario.dt_s": 1e-5,
                                           "scenario.duration_s": 1e6,
                                           "scenario.output_interval_s": 60.0})
    with pytest.raises(InputError,
                       match=r"output needs about 235 GB \(200000002 samples of 21 vehicles\)"):
        run_scenario(PASSENGER, overrides={**standing, "scenario.duration_s": 1e6,
                                           "scenario.output_interval_s": 1e-3})


# ---- bad scenario input, refused up front ---------------------------------------------------

@pytest.mark.parametrize("overrides, message", [
    ({"scenario.start_speed_kmh": 450.0}, r"start_speed_kmh: 450 km/h is out of range; "
                                          r"expected \[0, 400\] km/h"),
    ({"scenario.start_km": -1.0}, r"km -1.000 is outside the route"),
    ({"scenario.start_km": 11.0}, r"km 11.000 is outside the route"),
    ({"scenario.start_km": 0.2}, r"would reach back to km .* before the route's start"),
    ({"scenario.start_km": 9.5, "driving.2.at_s": 100.0},
     r"past the route's end .* the route is shorter than the run"),
    ({"driving.1.notch": 11}, r"\[\[driving\]\] #1: notch 11 of traction group 1 is beyond "
                              r"locomotive 1:KZ4AC's 10 notches"),
    ({"driving.1.notch": 2.5}, r"\[\[driving\]\] #1: notch 2.5 .* is not a whole notch"),
    ({"driving.2.notches": [1, 2]}, r"\[\[driving\]\] #2 notches: 2 values for 1 traction"),
    ({"driving.2.at_s": 0.0, "driving.2.air_brake": "release",
      "driving.1.air_brake": "service"},
     r"\[\[driving\]\] #2: sets the air brake at at_s = 0 differently from \[\[driving\]\] #1"),
    ({"scenario.fidelity": "2d"}, r"fidelity: '2d' is not valid"),
    ({"scenario.start_sped_kmh": 50.0}, r"unknown key 'start_sped_kmh' \(did you mean "
                                        r"'start_speed_kmh'\?\)"),
    ({"scenari.start_speed_kmh": 50.0}, r"unknown section 'scenari' \(did you mean "
                                        r"'scenario'\?\)"),
    ({"consist.9.count": 2}, r"\[\[consist\]\] has 6 entries; expected a number 1..6"),
    ({"vehicles.c80.vehicle.mass_kg": 9e4}, r"vehicle 'c80' is not in the consist"),
    ({"vehicles.passenger_coach_24m.vehicle.mass_kg": -1.0}, r"passenger_coach_24m.toml "
                                                             r"\[vehicle\] mass_kg"),
    ({"route.elements.1.length_mm": 5.0}, r"level_tangent_10km.toml \[\[elements\]\] 1 "
                                          r"\(tangent\): unknown key 'length_mm'"),
])
def test_bad_scenario_input_is_refused_naming_the_key(overrides, message):
    with pytest.raises(InputError, match=message):
        load_scenario(PASSENGER, overrides=overrides)


def test_overrides_reach_the_vehicle_and_route_files():
    base = load_scenario(PASSENGER)
    changed = load_scenario(PASSENGER, overrides={
        "vehicles.passenger_coach_26m.vehicle.mass_kg": 60000.0, "consist.3.count": 2,
        "brakes.system": "pneumatic", "route.elements.1.length_m": 12000.0})
    assert changed.model.n_vehicles == base.model.n_vehicles - 4
    masses = {v.name.split(":")[1]: v.mass_kg for v in changed.model.vehicles}
    assert masses["26m coach"] == 60000.0 if "26m coach" in masses else True
    assert sum(v.mass_kg == 60000.0 for v in changed.model.vehicles) == 2 + 11
    assert changed.model.brakes.system == "pneumatic"
    assert changed.route.end_m == 12000.0
    assert changed.overrides["consist.3.count"] == 2


def test_set_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", str(PASSENGER), "-o", str(out), "--no-progress", "--no-plots",
                 "--set", "scenario.duration_s=2", "--set", "brakes.system=pneumatic",
                 "--set", "scenario.output_interval_s=0.5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["duration_s"] == 2.0
    assert summary["overrides"] == {"scenario.duration_s": 2, "brakes.system": "pneumatic",
                                    "scenario.output_interval_s": 0.5}
    capsys.readouterr()
    err = _cli_error(capsys, ["run", str(PASSENGER), "-o", str(out), "--set", "oops"])
    assert "expected KEY=VALUE" in err
    err = _cli_error(capsys, ["run", str(PASSENGER), "-o", str(tmp_path / "n"), "--set",
                              "scenario.start_speed_kmh=450"])
    assert "450 km/h is out of range" in err


# ---- results folders -----------------------------------------------------------------------

def test_unwritable_output_folders_are_refused_before_the_run(tmp_path, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    for target, words in ((a_file, "exists and is a file"),
                          (a_file / "child", "is a file"),
                          (Path("/proc/trainsim3d-results"), "cannot write in")):
        err = _cli_error(capsys, ["run", str(PASSENGER), "-o", str(target), "--no-progress"])
        assert words in err and "Traceback" not in err
    assert a_file.read_text() == "x"
    # a folder of other files (no summary.json: not a previous run's) is never replaced
    other = tmp_path / "photos"
    other.mkdir()
    (other / "keep.jpg").write_text("y")
    err = _cli_error(capsys, ["run", str(PASSENGER), "-o", str(other), "--no-progress"])
    assert "holds other files" in err and "Traceback" not in err
    assert sorted(os.listdir(other)) == ["keep.jpg"]


def test_failed_rerun_keeps_the_previous_folder_and_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["run", str(PASSENGER), "-o", str(out), "--no-progress", "--set",
            "scenario.duration_s=2"]
    assert main(args) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert any(name.endswith(".png") for name in before)
    capsys.readouterr()
    # a rerun that fails in the solve (stiff couplers and a step far beyond the stable one:
    # omega dt = sqrt(2 k / m) dt = 10 > 2, the explicit scheme's limit, so it diverges)
    err = _cli_error(capsys, args + STIFF)
    assert "diverged" in err and f"{out} still holds the previous run" in err
    # and one that fails on its input
    err = _cli_error(capsys, args + ["--set", "scenario.start_km=-5"])
    assert f"{out} still holds the previous run" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["out"]  # no temporary folder left behind
    # a rerun without plots replaces the folder: no stale PNGs
    assert main(args + ["--no-plots"]) == 0
    assert not any(p.suffix == ".png" for p in out.iterdir())
    summary = json.loads((out / "summary.json").read_text())
    for name in summary["outputs"]:
        assert (out / name).is_file(), name


def test_solver_divergence_is_a_solver_error():
    with pytest.raises(SolverError, match="diverged"):
        run_scenario(PASSENGER, overrides={**SHORT, "scenario.dt_s": 0.05,
                                           "vehicles.passenger_coach_26m.coupler."
                                           "stiffness_n_per_m": 1e9})
