"""The disclosed sample ``sample-offset``: the diagnosis must find its control-log offset.

This is the only module that reads the sample's ``truth.json`` (the format allows it for a
test that checks a diagnosis)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.reconcile import estimate_offset_km

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "measured-runs" / "sample-offset"


def truth() -> dict:
    return json.loads((SAMPLE / "truth.json").read_text())


def test_speed_reconciliation_finds_the_offset():
    # the technician's speeds are rounded to 1 km/h and read at trackside signs: the shift
    # that matches them with the record is found to within 20 m
    est = estimate_offset_km(load_measured_run(SAMPLE))
    assert truth()["cause"] == "input_offset"
    assert est.offset_km == pytest.approx(truth()["offset_km"], abs=0.02)
    assert est.rms_mismatch_kmh < 0.2 * est.rms_mismatch_zero_kmh


@pytest.mark.slow
def test_full_diagnosis_of_the_sample():
    from trainsim3d.validation.diagnose import diagnose

    d = diagnose(load_measured_run(SAMPLE))
    t = truth()
    assert d.cause == t["cause"]
    assert d.parameters["offset_km"] == pytest.approx(t["offset_km"], abs=0.02)
    assert d.extended["speed_rmse_kmh"] < 0.1 * d.baseline["speed_rmse_kmh"]
    assert d.extended["coupler_A_rmse_kN"] < 0.1 * d.baseline["coupler_A_rmse_kN"]
