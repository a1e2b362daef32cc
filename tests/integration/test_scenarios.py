"""Every shipped scenario loads and runs; the run command writes its results."""

import json
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.cli import main
from trainsim3d.errors import InputError
from trainsim3d.longitudinal.solver import solve
from trainsim3d.longitudinal.worst import worst_couplers
from trainsim3d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
# batch files (a [batch] section) live beside the scenarios; tests/integration/test_batch.py
# expands each of them
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.toml")
                   if "\n[batch]" not in "\n" + p.read_text())


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_scenario_runs(path):
    sc = load_scenario(path)
    duration = min(sc.duration_s, 40.0)
    result = solve(sc.model, sc.controls, duration_s=duration,
                   start_position_m=sc.start_position_m, start_speed_mps=sc.start_speed_mps,
                   dt_s=sc.dt_s, output_interval_s=1.0)
    assert np.all(np.isfinite(result.coupler_force_n))
    assert result.t_s[-1] == pytest.approx(duration, abs=result.settings["output_interval_s"])
    # the lead vehicle moved forward by what its speed history says (trapezoid, within 1 %)
    travelled = result.position_m[-1, 0] - result.position_m[0, 0]
    expected = np.trapezoid(result.speed_mps[:, 0], result.t_s)
    assert travelled == pytest.approx(expected, rel=0.01, abs=0.5)
    worst = worst_couplers(result)
    assert len(worst["ranking"]) == sc.model.n_vehicles - 1


def test_main_job_is_the_curving_under_braking_run_with_a_shorter_span():
    """scenarios/main.toml (``python3 bootstrap.py run``) is the curving-under-braking mixed
    run with a 5 s 3-D span: every table but [meta] and the span's end as in
    curving_under_braking_r300.toml, so the two cannot drift apart."""
    import tomllib

    main_job = tomllib.loads((ROOT / "scenarios" / "main.toml").read_text())
    study = tomllib.loads((ROOT / "scenarios" / "curving_under_braking_r300.toml").read_text())
    assert load_scenario(ROOT / "scenarios" / "main.toml").fidelity == "mixed"
    for table in ("scenario", "brakes", "consist", "driving", "track3d"):
        assert main_job[table] == study[table], table
    span = main_job["window"]
    assert span["end_s"] - span["start_s"] == 5.0
    assert {k: v for k, v in span.items() if k != "end_s"} == \
        {k: v for k, v in study["window"].items() if k != "end_s"}


def test_run_command_writes_results(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(ROOT / "scenarios" / "passenger_emergency.toml"), "-o", str(out),
                 "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for name in summary["outputs"]:
        assert (out / name).is_file(), name
    assert summary["worst_tension"]["coupler"] >= 1
    assert summary["provenance"]["inputs"]["meta"]["name"] == "passenger train emergency braking"
    couplers = np.loadtxt(out / "couplers.csv", delimiter=",", skiprows=1)
    assert couplers.shape[1] == 1 + summary["vehicles"] - 1
    printed = capsys.readouterr().out
    assert "largest tension" in printed


def test_bad_scenario_gives_one_line_error(tmp_path, capsys):
    text = (ROOT / "scenarios" / "passenger_emergency.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('vehicle = "passenger_coach_24m"', 'vehicle = "coach_24m"', 1))
    assert main(["run", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown vehicle 'coach_24m'" in err[0]


def test_scenario_errors_name_the_key(tmp_path):
    text = (ROOT / "scenarios" / "passenger_emergency.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("start_speed_kmh = 96.0", "start_sped_kmh = 96.0"))
    with pytest.raises(InputError, match="did you mean 'start_speed_kmh'"):
        load_scenario(bad)
    bad.write_text(text.replace('air_brake = "emergency"', 'air_brake = "panic"'))
    with pytest.raises(InputError, match=r"\[\[driving\]\] #2 air_brake: 'panic' is not valid"):
        load_scenario(bad)
