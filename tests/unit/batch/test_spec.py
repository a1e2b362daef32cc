"""Batch files: expansion, stable run ids, seeded samples, errors that name the key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.batch import load_batch
from trainsim3d.errors import InputError

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "scenarios" / "short_braking_7.toml"


def _batch(tmp_path: Path, body: str, name: str = "b.toml") -> Path:
    path = tmp_path / name
    path.write_text(f'[meta]\nname = "t"\n[batch]\nscenario = "{SCENARIO}"\n{body}\n')
    return path


def test_factorial_ranges_and_zip(tmp_path):
    spec = load_batch(_batch(tmp_path, """
[vary]
"scenario.start_speed_kmh" = {start = 40.0, stop = 60.0, step = 10.0}
"driving.2.label" = ["a", "b"]
[zip]
"scenario.duration_s" = [2.0, 3.0]
"driving.2.brake_pipe_reduction_kpa" = [50.0, 70.0]
"""))
    runs = spec.runs()
    assert len(runs) == 3 * 2 * 2 == spec.size()
    speeds = sorted({r.varied["scenario.start_speed_kmh"] for r in runs})
    assert speeds == [40.0, 50.0, 60.0]
    # zipped keys go together, never crossed
    pairs = {(r.varied["scenario.duration_s"], r.varied["driving.2.brake_pipe_reduction_kpa"])
             for r in runs}
    assert pairs == {(2.0, 50.0), (3.0, 70.0)}
    assert len({r.run_id for r in runs}) == 12


def test_num_range_has_no_binary_noise(tmp_path):
    spec = load_batch(_batch(tmp_path, '[vary]\n"scenario.start_speed_kmh" = '
                                       '{start = 0.1, stop = 0.3, step = 0.1}'))
    assert [r.varied["scenario.start_speed_kmh"] for r in spec.runs()] == [0.1, 0.2, 0.3]
    spec = load_batch(_batch(tmp_path, '[vary]\n"scenario.start_speed_kmh" = '
                                       '{start = 10.0, stop = 20.0, num = 3}'))
    assert [r.varied["scenario.start_speed_kmh"] for r in spec.runs()] == [10.0, 15.0, 20.0]


def test_run_ids_are_stable_and_follow_the_inputs(tmp_path):
    body = '[vary]\n"scenario.start_speed_kmh" = [50.0, 60.0]'
    a = load_batch(_batch(tmp_path, body, "a.toml")).runs()
    b = load_batch(_batch(tmp_path, body, "b.toml")).runs()
    assert [r.run_id for r in a] == [r.run_id for r in b]  # content, not the batch file name
    c = load_batch(_batch(tmp_path, body + '\n[fixed]\n"scenario.duration_s" = 5.0',
                          "c.toml")).runs()
    assert not {r.run_id for r in a} & {r.run_id for r in c}
    # the same inputs reached through a fixed override give the same id as varying it
    d = load_batch(_batch(tmp_path, '[fixed]\n"scenario.start_speed_kmh" = 50.0',
                          "d.toml")).runs()
    assert d[0].run_id == a[0].run_id


def test_samples_are_seeded_and_extendable(tmp_path):
    body = """[sample]
count = 200
seed = 11
"scenario.start_speed_kmh" = {distribution = "normal", mean = 60.0, std = 2.0}
"driving.2.brake_pipe_reduction_kpa" = {distribution = "uniform", low = 50.0, high = 100.0}
"""
    spec = load_batch(_batch(tmp_path, body))
    runs = spec.runs()
    again = load_batch(_batch(tmp_path, body, "again.toml")).runs()
    assert [r.overrides for r in runs] == [r.overrides for r in again]
    # the first 20 samples of a 200-sample batch are those of the full one (stopping rule)
    assert [r.run_id for r in spec.runs(20)] == [r.run_id for r in runs[:20]]
    speeds = np.array([r.varied["scenario.start_speed_kmh"] for r in runs])
    # 200 normal samples: the mean is within 4 standard errors (2/sqrt(200) = 0.14) of 60
    assert abs(speeds.mean() - 60.0) < 4 * 2.0 / np.sqrt(200)
    other = load_batch(_batch(tmp_path, body.replace("seed = 11", "seed = 12"), "o.toml"))
    assert other.runs()[0].overrides != runs[0].overrides


@pytest.mark.parametrize("body, message", [
    ('[vary]\n"scenario.start_speed_kmh" = []', "empty list"),
    ('[vary]\n"scenario.start_speed_kmh" = {start = 1.0, stop = 2.0}', "exactly one of step"),
    ('[vary]\n"nosuch.key" = [1.0]', "unknown section 'nosuch'"),
    ('[vary]\n"driving.9.notch" = [1.0]', "[[driving]] has 2 entries"),
    ('[vary]\n"vehicles.c70.vehicle.mass_kg" = [1.0]', "vehicle 'c70' is not in the consist"),
    ('[sample]\ncount = 3\nseed = 1\n"scenario.dt_s" = {distribution = "gauss"}',
     "unknown distribution 'gauss'"),
    ('[sample]\ncount = 3\n"scenario.dt_s" = {distribution = "uniform", low = 0, high = 1}',
     "seed"),
    ('[zip]\n"scenario.dt_s" = [1.0, 2.0]\n"scenario.duration_s" = [1.0]', "different lengths"),
    ('[vary]\n"scenario.dt_s" = [1.0]\n[fixed]\n"scenario.dt_s" = 2.0', "both fixed and varied"),
    ('[statistics]\nconfidence = 0.9', "needs random samples"),
    ('[oops]\n', "unknown section [oops]"),
])
def test_bad_batch_files_name_file_and_key(tmp_path, body, message):
    path = _batch(tmp_path, body)
    with pytest.raises(InputError, match=None) as info:
        load_batch(path).runs()
    text = str(info.value)
    assert message in text and str(path) in text and "\n" not in text


def test_a_fidelity_other_than_the_scenarios_is_an_override_of_every_run(tmp_path):
    base = _batch(tmp_path, "")
    one_d = load_batch(base)
    assert one_d.fidelity == "1d" and "scenario.fidelity" not in one_d.fixed
    (tmp_path / "x.toml").write_text(base.read_text().replace("[batch]\n",
                                                              '[batch]\nfidelity = "3d"\n'))
    three_d = load_batch(tmp_path / "x.toml")
    assert three_d.fidelity == "3d"
    runs = three_d.runs()
    assert all(r.overrides["scenario.fidelity"] == "3d" for r in runs)
    # the fidelity is part of the inputs: other run ids than the 1-D batch's
    assert not {r.run_id for r in runs} & {r.run_id for r in one_d.runs()}


@pytest.mark.parametrize("fidelity,tables,message", [
    ('fidelity = "3d"\n', '[fixed]\n"scenario.fidelity" = "mixed"\n',
     "[batch] fidelity '3d' and [fixed] 'scenario.fidelity' = 'mixed' disagree"),
    ("", '[zip]\n"scenario.fidelity" = ["1d", "3d"]\n"scenario.dt_s" = [0.01, 0.02]\n',
     "'scenario.fidelity' cannot be varied"),
])
def test_fidelity_conflicts_are_refused(tmp_path, fidelity, tables, message):
    text = _batch(tmp_path, tables).read_text().replace("[batch]\n", f"[batch]\n{fidelity}")
    (tmp_path / "x.toml").write_text(text)
    with pytest.raises(InputError) as info:
        load_batch(tmp_path / "x.toml")
    assert message in str(info.value)


def test_criteria_give_limits_with_their_source(tmp_path):
    from trainsim3d.metrics.criteria import CRITERIA

    text = _batch(tmp_path, "").read_text().replace(
        "[batch]\n", '[batch]\ncriteria = ["GB/T5599-2019"]\n')
    (tmp_path / "c.toml").write_text(text)
    limits = load_batch(tmp_path / "c.toml").limits
    published = CRITERIA["GB/T5599-2019"].limits
    assert [(l.metric, l.value) for l in limits] == [(l.metric, l.value) for l in published]
    assert all("GB/T5599-2019" in l.source for l in limits)
    (tmp_path / "d.toml").write_text(text.replace("GB/T5599-2019", "GB5599"))
    with pytest.raises(InputError, match="unknown criterion 'GB5599'"):
        load_batch(tmp_path / "d.toml")


def test_statistics_refuses_a_grid(tmp_path):
    path = _batch(tmp_path, '''[vary]
"scenario.duration_s" = [1.0, 2.0]
[sample]
count = 5
seed = 1
"scenario.start_speed_kmh" = {distribution = "uniform", low = 50.0, high = 60.0}
[statistics]
target_width = 0.1''')
    with pytest.raises(InputError, match="one study point"):
        load_batch(path)
