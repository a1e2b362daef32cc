"""Replay of the disclosed sample measured run (CHOU_XIA_2007 section 3.4).

Chou & Xia found that the handwritten control log lagged the record by 1.5 km and that
compensating that offset fixed most of the error. The sample package reproduces that case:
replaying it with the offset compensated must reproduce the record (speed RMSE below 0.5 km/h,
the record's noise being about 0.15 km/h), replaying it naively must not.

References
----------
CHOU_XIA_2007
"""

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.cli import main
from trainsim3d.errors import InputError
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.replay import replay, replay_errors

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "measured-runs" / "sample-offset"


@pytest.fixture(scope="module")
def run():
    return load_measured_run(SAMPLE)


def test_offset_compensated_replay_reproduces_record(run):
    sim = replay(run, [Extension("input_offset", {"offset_km": 1.5})])
    errors = replay_errors(run, sim)
    assert errors["speed_rmse_kmh"] < 0.5
    # coupler force: the record's noise is 4 kN; slack-action transients add a few tens of kN
    assert errors["coupler_A_rmse_kN"] < 60.0
    # the simulated kilometre point follows the precise recorder within 5 m everywhere
    assert np.max(np.abs(sim.distance_km * 1000.0 - run.recorded["position_m"])) < 5.0


def test_naive_replay_does_not(run):
    errors = replay_errors(run, replay(run))
    assert errors["speed_rmse_kmh"] > 3.0
    assert errors["coupler_A_rmse_kN"] > 200.0


def test_replay_command_writes_csv_and_json(tmp_path, capsys):
    out = tmp_path / "replay.csv"
    assert main(["replay", str(SAMPLE), "-o", str(out), "--json",
                 "--with", "input_offset:offset_km=1.5"]) == 0
    import json

    result = json.loads(capsys.readouterr().out)
    assert result["speed_rmse_kmh"] < 0.5
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    header = out.read_text().splitlines()[0]
    assert header == "time_s,distance_km,speed_kmh,coupler_A_kN"
    assert data.shape[0] == 1859


def test_bad_extension_is_reported():
    with pytest.raises(InputError, match="unknown cause 'input_ofset'.*did you mean"):
        Extension("input_ofset", {"offset_km": 1.0})
