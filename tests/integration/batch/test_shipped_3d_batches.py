"""The shipped batches with 3-D vehicles, reduced (two runs each, spans of a fraction of a
second): they run through the batch machinery into the store, the index, the statistics and
the report. What the full studies give is for their own runs; here only that every run ends
done (with its maxima) or failed with its reason."""

from __future__ import annotations

import dataclasses

import pytest

from trainsim3d.batch import load_batch, run_batch, store
from trainsim3d.commands.report import write_report

from .helpers import ROOT

SHORT_3D = {"track3d.settle_s": 0.2, "track3d.output_interval_s": 0.01}


def _check_rows(out, spec, total):
    rows = [r for r in store.read_index(out) if r["current"]]
    assert len(rows) == total
    for row in rows:
        assert row["status"] in ("done", "failed")
        if row["status"] == "done":
            assert 0.0 < row["max_derailment_coefficient"] < 5.0
            assert row["max_Q_kN"] > 20.0
        else:
            assert row["error"]  # the reason
    page = write_report(out).read_text()
    assert spec.name in page
    return rows


@pytest.mark.slow
def test_c70_derailment_statistics_reduced(tmp_path):
    spec = load_batch(ROOT / "scenarios" / "batch_c70_derailment_statistics.toml")
    assert spec.fidelity == "3d" and spec.sample_count == 400
    small = dataclasses.replace(
        spec, sample_count=2, fixed={**spec.fixed, "scenario.duration_s": 0.1, **SHORT_3D},
        statistics={**spec.statistics, "first": 2, "step": 1})
    out = tmp_path / "c70"
    outcome = run_batch(small, out, backend="serial", progress=False, run_report=False)
    assert outcome.total == 2
    rows = _check_rows(out, small, 2)
    done = sum(r["status"] == "done" for r in rows)
    # one estimate per limit of the two criteria, over the runs that finished
    assert {e["metric"] for e in outcome.statistics} == {
        "max_derailment_coefficient", "max_unloading_rate", "max_derailment_coefficient_2m"}
    assert all(e["exceedance"]["n"] == done for e in outcome.statistics)


@pytest.mark.slow
def test_curving_traction_ratio_reduced(tmp_path):
    spec = load_batch(ROOT / "scenarios" / "batch_curving_traction_ratio.toml")
    assert spec.fidelity == "mixed" and spec.size() == 15
    small = dataclasses.replace(
        spec, grid=((("route.elements.3.radius_m",), [(-300.0,), (-800.0,)]),
                    (("driving.2.brake_pipe_reduction_kpa",), [(140.0,)])),
        fixed={**spec.fixed, "scenario.duration_s": 6.0, "window.start_s": 5.0,
               "window.end_s": 5.1, **SHORT_3D})
    out = tmp_path / "tn"
    outcome = run_batch(small, out, backend="serial", progress=False, run_report=False)
    assert outcome.total == 2
    rows = _check_rows(out, small, 2)
    for row in rows:
        if row["status"] == "done":
            metrics = store.read_json(store.runs_dir(out) / row["run_id"] / "metrics.json")
            assert metrics["window"]["vehicles"] == [30, 31, 32]
            assert "timeseries_1d.parquet" in store.read_json(
                store.runs_dir(out) / row["run_id"] / "manifest.json")["files"]
            assert row["traction_ratio"] is None or 0.0 < row["traction_ratio"] < 1.0
