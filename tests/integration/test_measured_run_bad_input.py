"""Bad input for ``replay`` and ``diagnose``: one line naming the file, row or key, exit status
2, and no complete-looking results (no CSV, no results folder; a previous run's results kept).

The packages are small synthetic ones written by ``validation.synthetic.make_small_package``
(10 vehicles, 120 s), edited the way a user's mistake would edit them.
"""

from __future__ import annotations

import errno
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.cli import main
from trainsim3d.errors import SolverError
from trainsim3d.validation.synthetic import make_small_package

HEADER = "time_s,distance_km,speed_kmh,coupler_A_kN,brake_cylinder_frac"


@pytest.fixture(scope="module")
def good_package(tmp_path_factory):
    return make_small_package(tmp_path_factory.mktemp("bad") / "good", seed=5)


@pytest.fixture
def package(good_package, tmp_path):
    return Path(shutil.copytree(good_package, tmp_path / "run"))


def _record(package: Path) -> np.ndarray:
    return np.loadtxt(package / "recorded.csv", delimiter=",", skiprows=1)


def _write_record(package: Path, data: np.ndarray) -> None:
    np.savetxt(package / "recorded.csv", data, delimiter=",", header=HEADER, comments="",
               fmt="%.6f")


def _fails(capsys, argv) -> str:
    """Run the command line; it must exit 2 with exactly one line on stderr."""
    capsys.readouterr()
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    err = captured.err
    assert err.startswith("trainsim3d: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def _both_fail(capsys, package: Path, tmp_path: Path, *expected: str) -> None:
    """``replay`` and ``diagnose`` refuse the package with *expected* in the message and
    write nothing."""
    csv_out, folder_out = tmp_path / "out" / "replayed.csv", tmp_path / "diag"
    for argv in (["replay", str(package), "-o", str(csv_out)],
                 ["diagnose", str(package), "-o", str(folder_out), "--quiet",
                  "--candidates", "vehicle_mass"]):
        err = _fails(capsys, argv)
        for text in expected:
            assert text in err, err
    assert not csv_out.exists() and not folder_out.exists()
    assert not list(tmp_path.glob("**/.*partial*"))


def test_times_in_milliseconds(package, tmp_path, capsys):
    data = _record(package)
    data[:, 0] *= 1000.0  # today: a replay of 33 hours of simulated time
    _write_record(package, data)
    _both_fail(capsys, package, tmp_path, "recorded.csv: column time_s looks like "
               "milliseconds instead of seconds", "time_s 0 to 120000")


def test_time_gap_of_a_day(package, tmp_path, capsys):
    data = _record(package)
    data[50:, 0] += 86400.0
    _write_record(package, data)
    # row 52 of the file: header is line 1, sample 50 (0-based) is line 52
    _both_fail(capsys, package, tmp_path, "recorded.csv: row 52, column time_s: a gap of "
               "86401 s (49 s to 86450 s)")


def test_record_in_metres(package, tmp_path, capsys):
    data = _record(package)
    data[:, 1] *= 1000.0
    _write_record(package, data)
    _both_fail(capsys, package, tmp_path, "column distance_km looks like metres instead of "
               "kilometres", "from 500 to")


def test_record_in_mps(package, tmp_path, capsys):
    data = _record(package)
    data[:, 2] /= 3.6
    _write_record(package, data)
    _both_fail(capsys, package, tmp_path, "column speed_kmh looks like m/s instead of km/h")


def test_distance_and_speed_that_disagree(package, tmp_path, capsys):
    data = _record(package)
    data[:, 1] = data[0, 1] + 2.0 * (data[:, 1] - data[0, 1])  # twice the distance
    _write_record(package, data)
    _both_fail(capsys, package, tmp_path, "columns distance_km, speed_kmh and time_s do not "
               "fit together", "ratio 2")


def test_row_numbers_count_blank_lines(package, tmp_path, capsys):
    lines = (package / "controls.csv").read_text().splitlines()
    fields = lines[2].split(",")
    fields[3] = "1.5"  # brake command beyond 1, on what becomes line 4
    lines[2] = ",".join(fields)
    lines.insert(1, "")  # a blank line 2
    (package / "controls.csv").write_text("\n".join(lines) + "\n")
    _both_fail(capsys, package, tmp_path, "controls.csv: row 4, column brake: 1.5 (fraction) "
               "is out of range")


def test_too_short_for_a_diagnosis(package, tmp_path, capsys):
    _write_record(package, _record(package)[:40])
    err = _fails(capsys, ["diagnose", str(package), "-o", str(tmp_path / "diag")])
    assert "recorded.csv: 40 samples over 39 s; a diagnosis needs at least 60 s" in err
    assert not (tmp_path / "diag").exists()


@pytest.mark.parametrize("value,expect", [
    ("vehicle_mass:mass_scale=nan", "'mass_scale' must be a finite number, got nan"),
    ("vehicle_mass:mass_scale=inf", "'mass_scale' must be a finite number, got inf"),
    ("vehicle_mass:mass_scale=1e-30", "mass_scale = 1e-30 is outside the cause's range"),
    ("locomotive_fault:vehicle=nan,from_km=1,to_km=2", "'vehicle' must be a finite number"),
    ("locomotive_fault:vehicle=2,from_km=3,to_km=1", "the zone is reversed"),
    ("locomotive_fault:vehicle=7,from_km=1,to_km=2", "vehicle 7 is not a locomotive of this "
                                                     "train; locomotives are [1, 2]"),
    ("adhesion_limit:adhesion_coefficient=1e9,from_km=1,to_km=2", "outside the cause's range"),
])
def test_with_values(package, tmp_path, capsys, value, expect):
    out = tmp_path / "replayed.csv"
    err = _fails(capsys, ["replay", str(package), "-o", str(out), "--with", value])
    assert expect in err
    assert not out.exists()


@pytest.mark.parametrize("content,expect", [
    ("[1, 2]", "expected a diagnosis (a JSON object with a 'cause' key"),
    ('{"cause": "vehicle_mass", "parameters": {"mass_scale": 1e-30}}',
     "mass_scale = 1e-30 is outside the cause's range"),
    ('{"cause": 3}', "'cause' must be a name"),
    ("{not json", "not valid JSON"),
])
def test_with_diagnosis_file(package, tmp_path, capsys, content, expect):
    path = tmp_path / "diagnosis.json"
    path.write_text(content)
    out = tmp_path / "replayed.csv"
    err = _fails(capsys, ["replay", str(package), "-o", str(out), "--with", str(path)])
    assert expect in err and str(path) in err
    assert not out.exists()


@pytest.mark.parametrize("dt,expect", [
    ("nan", "--dt must be a positive time step in s, got nan"),
    ("inf", "--dt must be a positive time step in s, got inf"),
    ("0", "--dt must be a positive time step in s, got 0.0"),
    ("1e-12", "vehicle-steps, more than 2e+10"),
])
def test_replay_time_step(package, tmp_path, capsys, dt, expect):
    out = tmp_path / "replayed.csv"
    assert expect in _fails(capsys, ["replay", str(package), "-o", str(out), "--dt", dt])
    assert not out.exists()


def _no_diagnosis(*args, **kwargs):
    raise AssertionError("the diagnosis ran although -o cannot be written")


@pytest.mark.parametrize("where,expect", [
    ("file", "exists and is a file; expected a results folder"),
    ("child", "is a file, so nothing can be created inside it"),
    ("proc", "cannot write in /proc"),
    ("foreign", "the folder holds other files and no diagnosis.json"),
])
def test_diagnose_output_checked_first(package, tmp_path, capsys, monkeypatch, where, expect):
    import trainsim3d.validation.diagnose as diagnose_module

    monkeypatch.setattr(diagnose_module, "diagnose", _no_diagnosis)
    target = {"file": package / "run.toml", "child": package / "run.toml" / "diag",
              "proc": Path("/proc/trainsim3d-diag"), "foreign": package}[where]
    before = sorted(p.name for p in package.iterdir())
    assert expect in _fails(capsys, ["diagnose", str(package), "-o", str(target)])
    assert sorted(p.name for p in package.iterdir()) == before


@pytest.mark.parametrize("where,expect", [
    ("folder", "is a folder; expected the name of a file"),
    ("child", "is a file, so nothing can be created inside it"),
    ("proc", "cannot write in /proc"),
])
def test_replay_output_checked_first(package, tmp_path, capsys, monkeypatch, where, expect):
    import trainsim3d.validation.replay as replay_module

    monkeypatch.setattr(replay_module, "replay", _no_diagnosis)
    target = {"folder": tmp_path, "child": package / "run.toml" / "x.csv",
              "proc": Path("/proc/trainsim3d-replay.csv")}[where]
    assert expect in _fails(capsys, ["replay", str(package), "-o", str(target)])


def test_failed_diagnosis_keeps_the_previous_results(package, tmp_path, capsys, monkeypatch):
    import trainsim3d.validation.diagnose as diagnose_module

    previous = tmp_path / "diag"
    previous.mkdir()
    (previous / "diagnosis.json").write_text('{"cause": "none"}')

    def diverges(*args, **kwargs):
        raise SolverError("the simulation diverged at t = 3 s")

    monkeypatch.setattr(diagnose_module, "diagnose", diverges)
    assert "diverged" in _fails(capsys, ["diagnose", str(package), "-o", str(previous)])
    assert [p.name for p in previous.iterdir()] == ["diagnosis.json"]
    assert json.loads((previous / "diagnosis.json").read_text()) == {"cause": "none"}
    assert not list(tmp_path.glob(".*partial*"))


def test_failed_writing_keeps_the_previous_results(package, tmp_path, capsys, monkeypatch):
    """A failure while the results are written (a full disk) leaves the previous run's
    folder as it was, and says so."""
    import trainsim3d.validation.diagnose as diagnose_module
    import trainsim3d.validation.report as report_module

    previous = tmp_path / "diag"
    previous.mkdir()
    (previous / "diagnosis.json").write_text('{"cause": "none"}')
    (previous / "time.png").write_bytes(b"old plot")

    def disk_full(run, diagnosis, out_dir):
        (Path(out_dir) / "baseline.csv").write_text("time_s\n")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(diagnose_module, "diagnose", lambda *a, **k: object())
    monkeypatch.setattr(report_module, "write_report", disk_full)
    err = _fails(capsys, ["diagnose", str(package), "--quiet", "-o", str(previous)])
    assert "No space left on device" in err and "the folder still holds the previous run" in err
    assert sorted(p.name for p in previous.iterdir()) == ["diagnosis.json", "time.png"]
    assert not list(tmp_path.glob(".*partial*"))


def test_replay_rerun_replaces_the_csv_whole(package, tmp_path, capsys):
    out = tmp_path / "replayed.csv"
    out.write_text("old\n")
    assert main(["replay", str(package), "-o", str(out)]) == 0
    rows = out.read_text().splitlines()
    assert rows[0] == "time_s,distance_km,speed_kmh,coupler_A_kN" and len(rows) == 122
    assert not list(tmp_path.glob(".*partial*"))


def test_start_off_the_track(package, tmp_path, capsys):
    toml = package / "run.toml"
    toml.write_text(toml.read_text().replace("position_km = 0.5", "position_km = -3.0"))
    _both_fail(capsys, package, tmp_path, "run.toml [start] position_km: -3 km is off the "
               "track (track.csv covers km 0 to 8)")


def test_record_beyond_the_track(package, tmp_path, capsys):
    lines = (package / "track.csv").read_text().splitlines()
    # the route now ends at km 2.3 (its last feature), the record runs on to km 2.5
    (package / "track.csv").write_text("\n".join(lines[:6]) + "\n")
    data = _record(package)
    row = int(np.flatnonzero(data[:, 1] > 2.3)[0]) + 2  # line in the file (header = 1)
    _both_fail(capsys, package, tmp_path, f"recorded.csv: row {row}, column distance_km:",
               "is off the track (track.csv covers km 0 to 2.3)")


def test_sampling_that_needs_more_memory_than_a_machine(package, tmp_path, capsys):
    data = _record(package)
    extra = data[0] + 1e-5 * (data[1] - data[0])  # one sample 10 microseconds in
    _write_record(package, np.vstack([data[:1], extra, data[1:]]))
    out = tmp_path / "replayed.csv"
    err = _fails(capsys, ["replay", str(package), "-o", str(out)])
    # 120 s at 1e-5 s for 10 vehicles: 1.2e7 samples x 10 x 6 arrays x 8 B = 5.76 GB
    assert "replaying 10 vehicles at the record's 1e-05 s sampling over 120 s needs 5.76 GB" \
        in err
    assert not out.exists()


def test_rerun_replaces_the_previous_results_whole(package, tmp_path, capsys, monkeypatch):
    """A rerun into a previous run's folder leaves only the new run's files (no old plot
    beside new results)."""
    import trainsim3d.validation.cli as cli_module
    import trainsim3d.validation.diagnose as diagnose_module
    import trainsim3d.validation.report as report_module

    previous = tmp_path / "diag"
    previous.mkdir()
    (previous / "diagnosis.json").write_text('{"cause": "none"}')
    (previous / "objective.png").write_bytes(b"old plot")

    def new_results(run, diagnosis, out_dir):
        (Path(out_dir) / "diagnosis.json").write_text('{"cause": "vehicle_mass"}')

    monkeypatch.setattr(diagnose_module, "diagnose", lambda *a, **k: object())
    monkeypatch.setattr(report_module, "write_report", new_results)
    monkeypatch.setattr(cli_module, "_print_text", lambda d: None)
    assert main(["diagnose", str(package), "--quiet", "-o", str(previous)]) == 0
    assert [p.name for p in previous.iterdir()] == ["diagnosis.json"]
    assert json.loads((previous / "diagnosis.json").read_text())["cause"] == "vehicle_mass"
    assert not list(tmp_path.glob(".*"))


def test_start_state_that_is_not_the_records(package, tmp_path, capsys):
    toml = package / "run.toml"
    text = toml.read_text()
    toml.write_text(text.replace("position_km = 0.5", "position_km = 1.5"))
    _both_fail(capsys, package, tmp_path, "recorded.csv: row 2, column distance_km: the record "
               "starts at 0.5 km but run.toml [start] position_km is 1.5 km")
    toml.write_text(text.replace("speed_kmh = 40.0", "speed_kmh = 80.0"))
    _both_fail(capsys, package, tmp_path, "row 2, column speed_kmh: the record starts at",
               "[start] speed_kmh is 80 km/h")


def test_conflicting_control_rows_at_one_km(package, tmp_path, capsys):
    lines = (package / "controls.csv").read_text().splitlines()
    km = lines[2].split(",")[0]
    lines.insert(3, f"{km},3,3,0.000,60")  # line 4: same km as line 3, other notches
    (package / "controls.csv").write_text("\n".join(lines) + "\n")
    _both_fail(capsys, package, tmp_path, f"controls.csv: rows 3 and 4 set different controls "
               f"at the same kilometre point {float(km):g} km")
