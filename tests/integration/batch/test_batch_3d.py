"""Batches of runs with 3-D vehicles: what the store and the index hold, failures recorded
with their reason, the batch report's verdict columns."""

from __future__ import annotations

import types

import numpy as np
import pytest

from trainsim3d.batch import load_batch, run_batch, store
from trainsim3d.commands.report import write_report
from trainsim3d.metrics.wheels import wheel_maxima

from .helpers import ROOT


def _one_wagon(tmp_path):
    """One loaded C80 in the R 500 m curve, 0.2 s settle + 0.05 s run (a few CPU seconds)."""
    scenario = tmp_path / "one_c80.toml"
    scenario.write_text(f"""[meta]
name = "one C80 in the R 500 m curve (3-D)"
[scenario]
route = "{ROOT / 'track' / 'curve_r500.toml'}"
start_m = 600.0
start_speed_kmh = 60.0
duration_s = 0.05
fidelity = "3d"
[[consist]]
vehicle = "c80"
[track3d]
settle_s = 0.2
output_interval_s = 0.005
""")
    batch = tmp_path / "b.toml"
    batch.write_text(f"""[meta]
name = "tiny 3-D batch"
[batch]
scenario = "{scenario}"
criteria = ["GB/T5599-2019", "EN14363"]
[vary]
"consist.1.vehicle" = ["c80", "ss4"]
""")
    return batch


def test_tiny_3d_batch_stores_metrics_histories_and_index(tmp_path):
    spec = load_batch(_one_wagon(tmp_path))
    assert spec.fidelity == "3d"
    out = tmp_path / "out"
    outcome = run_batch(spec, out, backend="serial", progress=False)
    assert outcome.total == 2 and outcome.done == 1
    rows = {r["consist.1.vehicle"]: r for r in store.read_index(out)}
    # the SS4 has no 3-D data ([mbs]): failed with its reason, the other run done
    assert rows["ss4"]["status"] == "failed"
    assert "ss4.toml" in rows["ss4"]["error"] and "no [mbs] section" in rows["ss4"]["error"]
    row = rows["c80"]
    assert row["status"] == "done"
    folder = store.runs_dir(out) / row["run_id"]
    metrics = store.read_json(folder / "metrics.json")
    assert metrics["fidelity"] == "3d" and len(metrics["wheels"]) == 8
    assert store.read_json(folder / "settings.json")["track3d"]["settle_s"] == 0.2
    assert store.read_json(folder / "inputs.json")["varied"] == {"consist.1.vehicle": "c80"}
    # the index's maxima are those of the stored histories, worked out again from the Parquet
    series = store.read_timeseries(folder)
    assert series["time_s"].size == 11  # 0.05 s at 5 ms
    wheels = wheel_maxima(series, distance_m=series["distance_m"], outer_side="right")
    assert row["max_derailment_coefficient"] == max(w["max_derailment_coefficient"]
                                                    for w in wheels)
    assert row["max_Q_kN"] == max(w["max_Q_kN"] for w in wheels)
    h = max(np.max(np.abs(series[f"v1_ws{k}_left_Y_kN"] + series[f"v1_ws{k}_right_Y_kN"]))
            for k in range(1, 5))
    assert row["max_abs_H_kN"] == pytest.approx(h, rel=1e-12)
    # a loaded C80 running steadily in the curve: its weight on 8 wheels, far from the limits
    assert 100.0 < row["max_Q_kN"] < 250.0 and 0.0 < row["max_derailment_coefficient"] < 0.8
    # the verdicts: every judged limit's value against its limit, as the index says
    verdicts = metrics["criteria"]
    assert {v["name"] for v in verdicts} == {"GB/T5599-2019", "EN14363"}
    for v in verdicts:
        assert v["pass"] == (v["value"] <= v["limit"])
    assert row["pass.GB/T5599-2019"] is True and row["pass.EN14363"] is True
    # the batch report: the run's own report linked, the verdict columns shown
    page = write_report(out).read_text()
    assert f'href="runs/{row["run_id"]}/run/report.html"' in page
    assert (folder / "run" / "report.html").is_file()
    assert "<th>pass.GB/T5599-2019</th>" in page and "<th>max_abs_H_kN</th>" in page
    assert (out / "plots" / "max_derailment_coefficient__vs__consist_1_vehicle.png").is_file()
    # run again: the done run is skipped, the failed one tried again
    again = run_batch(spec, out, backend="serial", progress=False)
    assert again.skipped == 1 and again.computed == 1


def test_a_diverged_3d_run_is_recorded_failed_with_its_reason(tmp_path, monkeypatch):
    """A 3-D solution with non-finite wheel forces is a divergence: failed, kind "diverged"."""
    import trainsim3d.scenario

    def diverged(path, *, overrides, plots):
        n = 4
        histories = {"time_s": np.arange(n) * 0.01, "distance_m": np.arange(n) * 0.2,
                     "v1_ws1_left_Q_kN": np.array([100.0, 100.0, np.nan, np.inf]),
                     "v1_ws1_left_Y_kN": np.zeros(n), "v1_ws1_right_Q_kN": np.full(n, 100.0),
                     "v1_ws1_right_Y_kN": np.zeros(n)}
        return types.SimpleNamespace(result=types.SimpleNamespace(histories=histories),
                                     summary={"wheels": [], "fidelity": "3d"})

    monkeypatch.setattr(trainsim3d.scenario, "run_scenario", diverged)
    out = tmp_path / "out"
    outcome = run_batch(load_batch(_one_wagon(tmp_path)), out, backend="serial",
                        progress=False, run_report=False)
    assert outcome.done == 0 and len(outcome.failed) == 2
    for run_id, error in outcome.failed:
        failure = store.read_json(store.runs_dir(out) / run_id / "failure.json")
        assert failure["kind"] == "diverged"
        assert "non-finite v1_ws1_left_Q_kN in the 3-D solution" in error
