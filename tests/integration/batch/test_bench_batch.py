"""benchmarks/bench_batch.py keeps running: its default batch loads run by run (the scenario
loader's checks, e.g. the route's length against the run), and its code path runs end to end on
a tiny batch."""

from __future__ import annotations

import importlib.util

from trainsim3d.batch import load_batch
from trainsim3d.scenario import load_scenario

from .helpers import ROOT


def _bench():
    spec = importlib.util.spec_from_file_location("bench_batch",
                                                  ROOT / "benchmarks" / "bench_batch.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_run_of_the_default_benchmark_batch_loads(tmp_path):
    bench = _bench()
    d = bench.DEFAULTS
    spec = load_batch(bench.batch_file(tmp_path, runs=d["runs"], duration_s=d["duration_s"],
                                       wagons=d["wagons"]))
    runs = spec.runs()
    assert len(runs) == d["runs"]
    for run in runs:  # refused here if, say, the route were shorter than the run
        scenario = load_scenario(spec.scenario_path, overrides=run.overrides)
        assert scenario.model.n_vehicles == d["wagons"] + 1
        assert scenario.duration_s == d["duration_s"]


def test_benchmark_runs_end_to_end_on_a_tiny_batch(capsys):
    rows = _bench().main(["--runs", "2", "--duration-s", "5", "--wagons", "2",
                          "--backends", "serial,processes"])
    assert [r["backend"] for r in rows] == ["serial", "processes"]
    assert all(r["runs"] == 2 and r["wall_s"] > 0 for r in rows)
    text = capsys.readouterr().out
    assert "idle x bound" in text and "processes" in text
