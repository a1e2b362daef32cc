"""``trainsim3d diagnose`` end to end on a small synthetic run, then ``replay --with`` the
diagnosis file it wrote."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from trainsim3d.cli import main
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.synthetic import make_synthetic_run

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "measured-runs" / "sample-offset"
SMALL = [("loco-7E1", 2, 1), ("wagon-coalink", 20, 1), ("loco-7E1", 1, 2),
         ("wagon-coalink", 20, 1)]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    base = load_measured_run(SAMPLE)
    out = tmp_path_factory.mktemp("diag") / "mass"
    return make_synthetic_run(base, out, hidden=[Extension("vehicle_mass", {"mass_scale": 1.15})],
                              seed=7, duration_s=400.0, consist=SMALL, coupler_a=2)


def test_diagnose_json_report_and_replay_with(small_run, tmp_path, capsys):
    outdir = tmp_path / "out"
    assert main(["diagnose", str(small_run), "--json", "-o", str(outdir),
                 "--candidates", "vehicle_mass,running_resistance,input_offset"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("cause", "parameters", "baseline", "extended", "gain_pct", "candidates"):
        assert key in data
    assert data["cause"] == "vehicle_mass"
    assert abs(data["parameters"]["mass_scale"] - 1.15) < 0.03
    assert set(data["baseline"]) == {"speed_rmse_kmh", "coupler_A_rmse_kN"}
    assert data["extended"]["speed_rmse_kmh"] < 0.5 * data["baseline"]["speed_rmse_kmh"]
    assert [c["cause"] for c in data["candidates"]][0] == "vehicle_mass"
    for name in ("baseline.csv", "extended.csv", "diagnosis.json", "report.html", "time.png",
                 "position.png", "residuals.png", "objective.png"):
        assert (outdir / name).is_file(), name
    with (outdir / "extended.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time_s", "distance_km", "speed_kmh", "coupler_A_kN"]
    assert len(rows) == 402
    # the calibrated model is used again through replay --with FILE
    out_csv = tmp_path / "replayed.csv"
    assert main(["replay", str(small_run), "-o", str(out_csv), "--json", "--with",
                 str(outdir / "diagnosis.json")]) == 0
    replayed = json.loads(capsys.readouterr().out)
    assert replayed["extensions"][0]["cause"] == "vehicle_mass"
    assert replayed["speed_rmse_kmh"] == pytest.approx(data["extended"]["speed_rmse_kmh"],
                                                       rel=1e-6)


def test_diagnose_text_output(small_run, capsys):
    assert main(["diagnose", str(small_run), "--quiet", "--candidates", "vehicle_mass"]) == 0
    out = capsys.readouterr().out
    assert "cause: vehicle_mass: the wagons weigh" in out
    assert "simulations" in out and "gain" in out


def test_diagnose_bad_input_exits_2(tmp_path, capsys):
    assert main(["diagnose", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "not a measured-run folder" in err and err.count("\n") == 1
    assert main(["diagnose", str(SAMPLE), "--candidates", "gremlins"]) == 2
    assert "unknown candidate cause 'gremlins'" in capsys.readouterr().err
