"""Package defects are reported with file, row and column; replay samples land on the
recorded times; extensions parse and validate."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension, parse_extension

SAMPLE = Path(__file__).resolve().parents[2] / "data" / "measured-runs" / "sample-offset"


@pytest.fixture
def package(tmp_path):
    dst = tmp_path / "run"
    shutil.copytree(SAMPLE, dst, ignore=shutil.ignore_patterns("truth.json"))
    return dst


def _edit(path: Path, old: str, new: str, count: int = 1):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, count))


@pytest.mark.parametrize("defect,expect", [
    ("missing_file", "recorded.csv: file not found"),
    ("missing_column", "missing column(s) coupler_A_kN"),
    ("nan", "column speed_kmh: value is 'nan'"),
    ("time_back", "column time_s: must increase"),
    ("km_back", "controls.csv: row 3, column km: must not decrease"),
    ("units", "column speed_kmh: 155 km/h is out of range"),
    ("coupler", "coupler 300 does not exist"),
])
def test_defects_are_named(package, defect, expect):
    rec = package / "recorded.csv"
    if defect == "missing_file":
        rec.unlink()
    elif defect == "missing_column":
        _edit(rec, "speed_kmh,coupler_A_kN", "speed_kmh,coupler_B_kN")
    elif defect == "nan":
        _edit(rec, "1.00,12.0158,56.435", "1.00,12.0158,nan")
    elif defect == "time_back":
        _edit(rec, "2.00,12.0316", "0.50,12.0316")
    elif defect == "km_back":
        _edit(package / "controls.csv", "14.521,", "13.000,")
    elif defect == "units":
        _edit(package / "controls.csv", "13.500,11,11,0,55", "13.500,11,11,0,155")
        _edit(package / "controls.csv", "13.500,11,11,0,155", "13.500,11,11,0,155")
    elif defect == "coupler":
        _edit(package / "run.toml", "coupler_A = 4", "coupler_A = 300")
    if defect == "units":
        # controls speed range is 0..400 km/h: use the record's brake fraction instead
        _edit(package / "controls.csv", "13.500,11,11,0,155", "13.500,11,11,0,55")
        _edit(rec, "0.00,12.0002,55.174", "0.00,12.0002,-155.174")
        expect = "column speed_kmh: -155.174 km/h is out of range"
    with pytest.raises(InputError) as err:
        load_measured_run(package)
    assert expect in str(err.value)
    assert "\n" not in str(err.value)


def test_parse_extension_and_validation():
    e = parse_extension("locomotive_fault:vehicle=3,from_km=1.5,to_km=2")
    assert e == Extension("locomotive_fault", {"vehicle": 3, "from_km": 1.5, "to_km": 2.0})
    with pytest.raises(InputError, match="unknown parameter 'offset'"):
        parse_extension("input_offset:offset=1")
    with pytest.raises(InputError, match="must be > 0"):
        Extension("vehicle_mass", {"mass_scale": -1.0})
    with pytest.raises(InputError, match="did you mean 'input_offset'"):
        parse_extension("input_ofset:offset_km=1")


def test_replay_samples_fall_on_recorded_times(package):
    """The step is adjusted to a whole number of steps per recorded interval, so the samples
    are the solver's own states at the recorded times (interpolating between samples would
    smear the slack-action oscillations): 0.0047 s runs as 1/213 s."""
    from trainsim3d.validation.replay import replay

    run = load_measured_run(package)
    a = replay(run, (), dt_s=0.0047, until_s=60.0)
    b = replay(run, (), dt_s=1.0 / 213.0, until_s=60.0)
    assert np.array_equal(a.time_s, run.recorded["time_s"][:a.time_s.size])
    assert np.array_equal(a.coupler_a_kn, b.coupler_a_kn)
    assert np.array_equal(a.speed_kmh, b.speed_kmh)
