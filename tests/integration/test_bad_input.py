"""Bad input across the commands: one clear line, exit status 2, nothing that looks finished.

Every case builds one defective file (or argument) in ``tmp_path`` from the shipped good files,
runs it through ``trainsim3d.cli.main`` in-process and checks the promise of the command line:

* exit status 2;
* exactly one line on stderr, starting ``trainsim3d: error:`` and naming the file, key or row
  (each case lists the words the line must hold), and no traceback;
* no complete-looking results where the command writes them (no ``summary.json`` or report of
  ``run``, no PNG of ``track plot`` / ``contact plot``, no CSV of ``replay``, no report of
  ``diagnose``).

A few good inputs that once crashed (names that matplotlib read as mathtext) are checked to run.
The control cases at the top show that the files built here are good before they are spoiled,
so that each bad case fails for its defect alone. The engine-side cases (``run -o``) are
fixed in the scenario layer, the measured-run cases in the validation package.
"""

from __future__ import annotations

import re
import shutil
import warnings
from pathlib import Path

import pytest

from trainsim3d.cli import main
from trainsim3d.contact.profiles import available_profiles
from trainsim3d.params.vehicles import find_vehicle_file
from trainsim3d.track.routes import resolve_route_path
from trainsim3d.validation.package import load_measured_run

LATIN1 = "Gr\xfcnau"  # 'Grünau' in Latin-1: the byte 0xfc is not UTF-8
BOM = "\ufeff"
ROOT = Path(__file__).resolve().parents[2]

SCENARIO = """\
[meta]
name = "small"
source = "bad-input tests"

[scenario]
route = "route.toml"
start_km = 1.0
start_speed_kmh = 30.0
duration_s = 2.0
output_interval_s = 0.5

[[consist]]
vehicle = "ss4.toml"
traction_group = 1

[[consist]]
vehicle = "c80.toml"
count = 2

[[driving]]
at_s = 0.0
notch = 2
"""

RUN_TOML = """\
name = "tiny"
description = "bad-input tests"
format_version = 1

[start]
position_km = 1.0
speed_kmh = 40

[brakes]
system = "ecp"
full_application_s = 10.0

[model]
coupler = "linear_slack"
curve_resistance = "600_over_R"
aerodynamic = "lead_vehicle_total_mass"

[instrumentation]
coupler_A = 1

[[consist]]
type = "loco"
count = 1
traction_group = 1

[[consist]]
type = "wagon"
count = 3

[vehicle_types.loco]
kind = "locomotive"
mass_kg = 126000.0
length_m = 20.47
davis_c0_N_per_kg = 0.0076658
davis_cv_Ns_per_m_kg = 0.000108
davis_ca_Ns2_per_m2_kg = 2.06e-05
coupler_stiffness_N_per_m = 100000000.0
coupler_damping_Ns_per_m = 1000000.0
coupler_slack_m = 0.04
max_traction_N = 380000.0
max_traction_power_W = 3000000.0
max_dynamic_brake_N = 230000.0
max_dynamic_brake_power_W = 3000000.0
notches = 14
max_air_brake_N = 80000.0

[vehicle_types.wagon]
kind = "wagon"
mass_kg = 101090.0
length_m = 12.07
davis_c0_N_per_kg = 0.0063625
davis_cv_Ns_per_m_kg = 0.000108
davis_ca_Ns2_per_m2_kg = 1.4918e-05
coupler_stiffness_N_per_m = 40000000.0
coupler_damping_Ns_per_m = 400000.0
coupler_slack_m = 0.0775
max_air_brake_N = 100000.0
"""
TRACK_CSV = "km,magnitude,type\n0.000,Start,8\n0.000,0,1\n1.200,-1000,2\n1.500,0,3\n3.000,0,1\n"
CONTROLS_CSV = "km,trac1_notch,trac2_notch,brake,speed_kmh\n1.000,6,0,0,40\n1.300,0,0,0,41\n"


def _recorded_csv(seconds: int = 20) -> str:
    rows = ["time_s,distance_km,speed_kmh,coupler_A_kN,brake_cylinder_frac"]
    for t in range(seconds + 1):
        rows.append(f"{t:.2f},{1.0 + 40.0 / 3600.0 * t:.4f},40.000,10.0,0.000")
    return "\n".join(rows) + "\n"


# --------------------------------------------------------------------------------------------
# builders: good files in tmp_path, then one defect


def _write(path: Path, text: str, *, encoding: str = "utf-8") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode(encoding))
    return path


def _edit(path: Path, old: str, new: str, *, encoding: str = "utf-8") -> Path:
    text = path.read_text(encoding="utf-8")
    assert old in text, f"{old!r} not in {path}"
    return _write(path, text.replace(old, new, 1), encoding=encoding)


def _scenario_dir(tmp_path: Path, *, route: str = "slope_minus12_permille") -> Path:
    """A small scenario (SS4 + 2 C80, 2 s) with its vehicles and route copied beside it."""
    folder = tmp_path / "case"
    folder.mkdir()
    for name in ("ss4", "c80"):
        shutil.copy(find_vehicle_file(name), folder / f"{name}.toml")
    shutil.copy(resolve_route_path(route), folder / "route.toml")
    _write(folder / "scenario.toml", SCENARIO)
    return folder


def _gis_route(folder: Path) -> Path:
    """Route file importing a GIS table beside it; the scenario is pointed at it."""
    _write(folder / "gis.csv", TRACK_CSV)
    _write(folder / "route.toml", '[meta]\nsource = "bad-input tests"\n\n[gis]\n'
                                  'file = "gis.csv"\n')
    return folder / "gis.csv"


def _package(tmp_path: Path) -> Path:
    folder = tmp_path / "run"
    _write(folder / "run.toml", RUN_TOML)
    _write(folder / "track.csv", TRACK_CSV)
    _write(folder / "controls.csv", CONTROLS_CSV)
    _write(folder / "recorded.csv", _recorded_csv())
    return folder


def _profile_copy(tmp_path: Path, name: str, suffix: str) -> Path:
    source = available_profiles()[name]
    assert source.suffix.lower() == suffix, source
    target = tmp_path / f"profile{suffix}"
    shutil.copy(source, target)
    return target


# --------------------------------------------------------------------------------------------
# the promise


def _expect_one_line_error(capsys, argv: list[str], words: list[str], *,
                           no_results: Path | None = None, results: tuple[str, ...] = ()):
    with warnings.catch_warnings(record=True) as caught:
        # a warning would be a second line on the terminal's stderr (pytest keeps it from capsys)
        warnings.simplefilter("always")
        code = main(argv)
    captured = capsys.readouterr()
    err = captured.err
    assert "Traceback" not in err, err
    assert not caught, [str(w.message) for w in caught]
    lines = err.splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert lines[0].startswith("trainsim3d: error: "), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    if no_results is not None:
        found = [p.name for pattern in results for p in no_results.glob(pattern)] \
            if no_results.exists() else []
        assert not found, f"complete-looking results left in {no_results}: {found}"
    return lines[0]


RUN_RESULTS = ("summary.json", "report.html", "*.png", "*.csv", "*.npz")
PNG = ("*.png",)


def _run(capsys, folder: Path, words: list[str], *extra: str):
    out = folder / "out"
    return _expect_one_line_error(
        capsys, ["run", str(folder / "scenario.toml"), "-o", str(out), "--no-progress",
                 "--no-plots", *extra], words, no_results=out, results=RUN_RESULTS)


def _replay(capsys, package: Path, words: list[str], *extra: str):
    out = package.parent / "replayed.csv"
    line = _expect_one_line_error(capsys, ["replay", str(package), "-o", str(out), *extra],
                                  words)
    assert not out.exists(), "replay left an output file behind"
    return line


def _diagnose(capsys, package: Path, words: list[str], *extra: str):
    out = package.parent / "diag"
    return _expect_one_line_error(
        capsys, ["diagnose", str(package), "--quiet", "-o", str(out), *extra], words,
        no_results=out, results=("report.html", "diagnosis.json", "*.png"))


def _track_plot(capsys, route: Path | str, words: list[str], *extra: str, out: Path):
    return _expect_one_line_error(capsys, ["track", "plot", str(route), "-o", str(out), *extra],
                                  words, no_results=out, results=PNG)


def _contact_plot(capsys, wheel: str, rail: str, words: list[str], *extra: str, out: Path):
    return _expect_one_line_error(capsys, ["contact", "plot", wheel, rail, "-o", str(out),
                                           *extra], words, no_results=out, results=PNG)


# --------------------------------------------------------------------------------------------
# controls: the files built here are good


def test_control_run_of_the_small_scenario(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    assert main(["run", str(folder / "scenario.toml"), "-o", str(folder / "out"),
                 "--no-progress", "--no-plots"]) == 0
    assert (folder / "out" / "summary.json").is_file()
    assert capsys.readouterr().err == ""


def test_control_gis_route_and_package_load(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _gis_route(folder)
    assert main(["run", str(folder / "scenario.toml"), "-o", str(folder / "out"),
                 "--no-progress", "--no-plots"]) == 0
    assert capsys.readouterr().err == ""
    run = load_measured_run(_package(tmp_path))
    assert run.vehicle_count == 4 and len(run.recorded["time_s"]) == 21


def test_control_replay_of_the_tiny_package(tmp_path, capsys):
    package = _package(tmp_path)
    out = tmp_path / "replayed.csv"
    assert main(["replay", str(package), "-o", str(out)]) == 0
    assert out.is_file() and capsys.readouterr().err == ""


# --------------------------------------------------------------------------------------------
# run: scenario files


def test_run_scenario_not_utf8(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", 'source = "bad-input tests"', f'source = "{LATIN1}"',
          encoding="latin-1")
    _run(capsys, folder, ["scenario.toml", "line 3", "not UTF-8"])


def test_run_scenario_with_byte_order_mark(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", BOM + SCENARIO)
    _run(capsys, folder, ["scenario.toml", "byte-order mark"])


def test_run_scenario_utf16(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", SCENARIO, encoding="utf-16")
    _run(capsys, folder, ["scenario.toml", "UTF-16", "byte-order mark"])


def test_run_scenario_toml_syntax(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "duration_s = 2.0", "duration_s = 2.0.0")
    _run(capsys, folder, ["scenario.toml", "not valid TOML", "line 9"])


def test_run_section_written_as_plain_value(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", 'brakes = "ecp"\n' + SCENARIO)
    _run(capsys, folder, ["scenario.toml", "'brakes' must be a table", "brakes = 'ecp'"])


def test_run_array_section_written_as_single_table(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "[[driving]]", "[driving]")
    _run(capsys, folder, ["scenario.toml", "[[driving]]", "double brackets"])


def test_run_unknown_section_names_closest(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "[[driving]]", "[[drivng]]")
    _run(capsys, folder, ["scenario.toml", "[drivng]", "did you mean 'driving'", "valid:"])


def test_run_unknown_key_names_closest(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "duration_s = 2.0", "duraton_s = 2.0")
    _run(capsys, folder, ["scenario.toml", "[scenario]", "duraton_s",
                          "did you mean 'duration_s'"])


def test_run_start_speed_limit_in_the_files_unit(tmp_path, capsys):
    # 450 km/h is 125 m/s: compared in m/s against the 400 km/h limit it used to pass
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "start_speed_kmh = 30.0", "start_speed_kmh = 450.0")
    _run(capsys, folder, ["scenario.toml", "start_speed_kmh", "450", "km/h is out of range",
                          "[0, 400] km/h"])


def test_run_start_speed_with_other_unit_shown_in_the_keys_unit(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "start_speed_kmh = 30.0", 'start_speed_kmh = "130 m/s"')
    _run(capsys, folder, ["start_speed_kmh", "468", "km/h", "out of range"])


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_run_duration_not_finite(tmp_path, capsys, value):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "duration_s = 2.0", f"duration_s = {value}")
    _run(capsys, folder, ["scenario.toml", "[scenario] duration_s", "finite"])


def test_run_count_as_float(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "count = 2", "count = 1e30")
    _run(capsys, folder, ["[[consist]] #2 count", "whole number"])


def test_run_count_beyond_any_integer_type(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "count = 2", "count = " + "9" * 400)
    _run(capsys, folder, ["[[consist]] #2 count", "out of range"])


def test_run_unknown_vehicle_names_scenario_and_entry(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", 'vehicle = "c80.toml"', 'vehicle = "c8O"')
    _run(capsys, folder, ["scenario.toml [[consist]] #2 vehicle", "unknown vehicle 'c8O'",
                          "did you mean 'c80'", "valid:"])


def test_run_reversed_fault_interval_km(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", SCENARIO + "\n[[faults]]\nvehicle = 1\nfrom_km = 2.0\n"
                                                "to_km = 1.5\n")
    _run(capsys, folder, ["[[faults]] #1", "reversed interval", "to_km = 1.5 km"])


def test_run_reversed_fault_interval_s(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", SCENARIO + "\n[[faults]]\nvehicle = 1\nfrom_s = 5\n"
                                                "to_s = 1\n")
    _run(capsys, folder, ["[[faults]] #1", "reversed interval", "to_s = 1 s"])


def test_run_window_as_plain_value(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "scenario.toml", 'window = "worst"\n' + SCENARIO)
    _run(capsys, folder, ["scenario.toml", "'window' must be a table"])


def test_run_bad_air_brake_word(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", "notch = 2", 'notch = 2\nair_brake = "emergncy"')
    _run(capsys, folder, ["[[driving]] #1 air_brake", "'emergncy'", "'emergency'"])


# run: vehicle files


def test_run_vehicle_mass_below_range_in_kg(tmp_path, capsys):
    # a mass of 100 (tonnes meant) for a wagon whose key is in kg
    folder = _scenario_dir(tmp_path)
    _edit(folder / "c80.toml", "mass_kg = 100000.0", "mass_kg = 100")
    _run(capsys, folder, ["c80.toml [vehicle] mass_kg", "100.0 kg is out of range",
                          "[500, 500000] kg"])


def test_run_vehicle_mass_in_tonnes_shown_in_kg(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "c80.toml", "mass_kg = 100000.0", 'mass_kg = "1000 t"')
    _run(capsys, folder, ["c80.toml [vehicle] mass_kg", "1000000.0 kg (written '1000 t')"])


def test_run_vehicle_unknown_unit(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "c80.toml", "mass_kg = 100000.0", 'mass_kg = "100 kt"')
    _run(capsys, folder, ["c80.toml [vehicle] mass_kg", "'kt' is not a mass unit", "valid:"])


def test_run_vehicle_coupler_written_as_plain_value(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    text = (folder / "c80.toml").read_text()
    start = text.index("[coupler]")
    end = text.index("[brake]")
    _write(folder / "c80.toml", 'coupler = "linear_slack"\n' + text[:start] + text[end:])
    _run(capsys, folder, ["c80.toml", "'coupler' must be a table",
                          "coupler = 'linear_slack'"])


def test_run_vehicle_file_not_utf8(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "c80.toml", 'name = "C80"', f'name = "C80 {LATIN1}"', encoding="latin-1")
    _run(capsys, folder, ["c80.toml", "not UTF-8", "line "])


def test_run_traction_table_speeds_not_increasing(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "ss4.toml", 'law = "power_limited"',
          'law = "table"\ntable_speed_kmh = [0.0, 40.0, 30.0]\n'
          'table_force_kn = [600.0, 500.0, 400.0]')
    _run(capsys, folder, ["ss4.toml [traction] table_speed_kmh", "increase strictly",
                          "30.0 km/h"])


def test_run_dynamic_brake_table_speeds_not_increasing(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "ss4.toml", "adhesion_coefficient = 0.35",
          "adhesion_coefficient = 0.35\ndb_table_speed_kmh = [10.0, 10.0]\n"
          "db_table_force_kn = [300.0, 300.0]")
    _run(capsys, folder, ["ss4.toml [traction] db_table_speed_kmh", "increase strictly"])


def test_run_coupler_deflections_not_increasing(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "c80.toml", "loading_deflection_m = [0.0, 0.060, 0.110, 0.145, 0.166]",
          "loading_deflection_m = [0.0, 0.110, 0.060, 0.145, 0.166]")
    _run(capsys, folder, ["c80.toml [coupler]", "deflections must increase"])


# run: route files and GIS tables


def test_run_route_element_type_names_closest(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _edit(folder / "route.toml", 'type = "tangent"', 'type = "tangnt"')
    _run(capsys, folder, ["route.toml [[elements]] 1 type", "did you mean 'tangent'"])


def test_run_route_with_byte_order_mark(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "route.toml", BOM + (folder / "route.toml").read_text())
    _run(capsys, folder, ["route.toml", "UTF-8 byte-order mark"])


@pytest.mark.parametrize("value, words", [
    ("nan", ["column type", "'nan'"]),
    ("inf", ["column type", "'inf'"]),
    ("1e400", ["column type", "'1e400'"]),
    ("2.5", ["column type", "'2.5'", "whole number"]),
])
def test_run_gis_feature_type_not_a_whole_number(tmp_path, capsys, value, words):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _edit(gis, "1.200,-1000,2", f"1.200,-1000,{value}")
    _run(capsys, folder, ["gis.csv: row 4", *words])


def test_run_gis_row_number_counts_blank_lines(tmp_path, capsys):
    # rows are numbered as an editor counts lines (header = 1), blank lines included
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _edit(gis, "0.000,0,1\n", "0.000,0,1\n\n\n")
    _edit(gis, "1.500,0,3", "1.500,zero,3")
    lines = gis.read_text().splitlines()
    assert lines[6] == "1.500,zero,3"  # line 7 of the file
    _run(capsys, folder, ["gis.csv: row 7, column magnitude", "'zero'"])


def test_run_gis_table_not_utf8(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _edit(gis, "0.000,Start,8", f"0.000,{LATIN1},8", encoding="latin-1")
    _run(capsys, folder, ["gis.csv: line 2, column 9", "not UTF-8"])


def test_run_gis_table_with_byte_order_mark(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _write(gis, BOM + TRACK_CSV)
    _run(capsys, folder, ["gis.csv", "byte-order mark"])


def test_run_gis_over_long_field(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _edit(gis, "0.000,Start,8", '0.000,"' + "x" * 200_000 + '",8')
    _run(capsys, folder, ["gis.csv: row 2", "longer than"])


def test_run_gis_absurd_kilometre_point(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _edit(gis, "3.000,0,1", "1e300,0,1")
    _run(capsys, folder, ["gis.csv: row 6, column km", "out of range"])


def test_run_gis_binary_file(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    gis = _gis_route(folder)
    _write(gis, TRACK_CSV + "\0\0\0")
    _run(capsys, folder, ["gis.csv", "NUL byte"])


# run: output folder (branch base-struct writes results atomically and checks -o first)


def test_run_output_is_an_existing_file(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _write(folder / "out", "a file\n")
    code = main(["run", str(folder / "scenario.toml"), "-o", str(folder / "out"),
                 "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "out" in err, err


def test_run_output_in_a_files_child(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    blocker = _write(folder / "blocker", "a file\n")
    _expect_one_line_error(capsys, ["run", str(folder / "scenario.toml"), "-o",
                                    str(blocker / "out"), "--no-progress", "--no-plots"],
                           ["-o", "blocker"])


def test_run_output_in_proc(tmp_path, capsys):
    folder = _scenario_dir(tmp_path)
    _expect_one_line_error(capsys, ["run", str(folder / "scenario.toml"), "-o",
                                    "/proc/trainsim3d-bad-input", "--no-progress",
                                    "--no-plots"], ["/proc/trainsim3d-bad-input", "cannot write"])


@pytest.mark.parametrize("scenario,runner", [
    ("c70_curving_r500.toml", "trainsim3d.run3d.run_3d"),
    ("derailment_c70_r500.toml", "trainsim3d.run_mixed.run_mixed_scenario")],
    ids=["3d", "mixed"])
def test_run_output_checked_before_a_3d_or_mixed_solve(tmp_path, capsys, monkeypatch,
                                                        scenario, runner):
    """The 3-D and mixed branches check -o before simulating, as the 1-D branch does (their
    runs take minutes): the runner is never reached."""
    module, name = runner.rsplit(".", 1)

    def must_not_run(*_args, **_kwargs):
        raise AssertionError(f"{runner} ran before the output folder was checked")

    monkeypatch.setattr(f"{module}.{name}", must_not_run)
    blocker = _write(tmp_path / "blocker", "a file\n")
    _expect_one_line_error(capsys, ["run", str(ROOT / "scenarios" / scenario), "-o",
                                    str(blocker / "out"), "--no-progress", "--no-plots"],
                           ["output folder", "blocker", "is a file"])
    other = tmp_path / "other"
    _write(other / "notes.txt", "not a run\n")
    _expect_one_line_error(capsys, ["run", str(ROOT / "scenarios" / scenario), "-o",
                                    str(other), "--no-progress", "--no-plots"],
                           ["other", "metrics.json"])
    assert (other / "notes.txt").read_text() == "not a run\n"


# --------------------------------------------------------------------------------------------
# replay and diagnose: measured-run packages


def test_replay_run_toml_not_utf8(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "run.toml", 'description = "bad-input tests"',
          f'description = "{LATIN1}"', encoding="latin-1")
    _replay(capsys, package, ["run.toml: line 2", "not UTF-8"])


def test_replay_controls_with_byte_order_mark(tmp_path, capsys):
    package = _package(tmp_path)
    _write(package / "controls.csv", BOM + CONTROLS_CSV)
    _replay(capsys, package, ["controls.csv", "byte-order mark"])


def test_replay_start_written_as_plain_value(tmp_path, capsys):
    package = _package(tmp_path)
    text = (package / "run.toml").read_text()
    text = text.replace("[start]\nposition_km = 1.0\nspeed_kmh = 40\n", "")
    _write(package / "run.toml", 'start = 1.0\n' + text)
    _replay(capsys, package, ["run.toml start", "expected a table"])


def test_replay_record_row_number_counts_blank_lines(tmp_path, capsys):
    package = _package(tmp_path)
    rec = package / "recorded.csv"
    _edit(rec, "1.00,", "\n1.00,")                       # a blank line 3
    _edit(rec, "5.00,1.0556,40.000", "5.00,1.0556,nan")  # now on line 8
    assert rec.read_text().splitlines()[7].startswith("5.00,")
    _replay(capsys, package, ["recorded.csv: row 8, column speed_kmh", "'nan'"])


def test_replay_record_range_row_counts_blank_lines(tmp_path, capsys):
    package = _package(tmp_path)
    rec = package / "recorded.csv"
    _edit(rec, "1.00,", "\n\n1.00,")
    _edit(rec, "4.00,1.0444,40.000", "4.00,1.0444,4000.0")  # line 8 with the blank lines
    _replay(capsys, package, ["recorded.csv: row 8, column speed_kmh", "out of range"])


def test_replay_record_over_long_field(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "recorded.csv", "2.00,", '"' + "9" * 50_000 + '",')
    _replay(capsys, package, ["recorded.csv: row 4", "longer than"])


def test_replay_track_type_nan(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "track.csv", "1.500,0,3", "1.500,0,nan")
    _replay(capsys, package, ["track.csv: row 5, column type", "'nan'"])


def test_replay_unknown_vehicle_type(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "run.toml", 'type = "wagon"\ncount = 3', 'type = "wagn"\ncount = 3')
    _replay(capsys, package, ["run.toml [[consist]] #2", "'wagn'", "did you mean 'wagon'"])


def test_replay_output_in_a_files_child(tmp_path, capsys):
    package = _package(tmp_path)
    blocker = _write(tmp_path / "blocker", "a file\n")
    _expect_one_line_error(capsys, ["replay", str(package), "-o", str(blocker / "out.csv")],
                           ["-o", "out.csv", "is a file"])


def test_replay_output_is_a_folder(tmp_path, capsys):
    package = _package(tmp_path)
    _expect_one_line_error(capsys, ["replay", str(package), "-o", str(tmp_path)],
                           ["-o", "is a folder"])


def test_replay_with_file_not_utf8(tmp_path, capsys):
    package = _package(tmp_path)
    diagnosis = _write(tmp_path / "d.json", f'{{"cause": "{LATIN1}"}}', encoding="latin-1")
    _replay(capsys, package, ["d.json", "UTF-8"], "--with", str(diagnosis))


def test_replay_with_file_not_an_object(tmp_path, capsys):
    package = _package(tmp_path)
    diagnosis = _write(tmp_path / "d.json", "[1, 2]")
    _replay(capsys, package, ["d.json", "expected a diagnosis"], "--with",
            str(diagnosis))


def test_replay_with_absurd_mass_scale(tmp_path, capsys):
    package = _package(tmp_path)
    _replay(capsys, package, ["mass_scale"], "--with", "vehicle_mass:mass_scale=1e-30")


def test_replay_with_nan_vehicle(tmp_path, capsys):
    package = _package(tmp_path)
    _replay(capsys, package, ["vehicle"], "--with", "locomotive_fault:vehicle=nan")


def test_diagnose_run_toml_with_byte_order_mark(tmp_path, capsys):
    package = _package(tmp_path)
    _write(package / "run.toml", BOM + RUN_TOML)
    _diagnose(capsys, package, ["run.toml", "byte-order mark"])


def test_diagnose_track_not_utf8(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "track.csv", "0.000,Start,8", f"0.000,{LATIN1},8", encoding="latin-1")
    _diagnose(capsys, package, ["track.csv: line 2", "not UTF-8"])


def test_diagnose_controls_fractional_notch_row(tmp_path, capsys):
    package = _package(tmp_path)
    _edit(package / "controls.csv", "1.000,6,0", "\n1.000,6.5,0")
    _diagnose(capsys, package, ["controls.csv: row 3, column trac1_notch", "whole numbers"])


# --------------------------------------------------------------------------------------------
# track plot


def test_track_plot_route_not_utf8(tmp_path, capsys):
    route = shutil.copy(resolve_route_path("curve_r300"), tmp_path / "route.toml")
    _edit(Path(route), "[meta]", f"# {LATIN1}\n[meta]", encoding="latin-1")
    _track_plot(capsys, route, ["route.toml", "not UTF-8"], out=tmp_path / "out")


def test_track_plot_gis_table_with_byte_order_mark(tmp_path, capsys):
    gis = _write(tmp_path / "gis.csv", BOM + TRACK_CSV)
    _track_plot(capsys, gis, ["gis.csv", "byte-order mark"], out=tmp_path / "out")


def test_track_plot_gis_type_inf(tmp_path, capsys):
    gis = _write(tmp_path / "gis.csv", TRACK_CSV.replace("1.500,0,3", "1.500,0,inf"))
    _track_plot(capsys, gis, ["gis.csv: row 5, column type", "'inf'"], out=tmp_path / "out")


def test_track_plot_unknown_route_name(tmp_path, capsys):
    _track_plot(capsys, "curve_r30", ["route file not found", "did you mean 'curve_r300'"],
                out=tmp_path / "out")


def test_track_plot_output_is_a_file(tmp_path, capsys):
    blocker = _write(tmp_path / "blocker", "a file\n")
    _track_plot(capsys, "curve_r300", ["-o", "blocker", "is a file"], out=blocker)


def test_track_plot_output_in_a_files_child(tmp_path, capsys):
    blocker = _write(tmp_path / "blocker", "a file\n")
    _track_plot(capsys, "curve_r300", ["-o", "cannot hold a folder"], out=blocker / "sub")


def test_track_plot_output_in_proc(tmp_path, capsys):
    _track_plot(capsys, "curve_r300", ["-o /proc/", "cannot write there"],
                out=Path("/proc/trainsim3d-bad-input"))


@pytest.mark.parametrize("extra, words", [
    (["--wavelength-min", "nan"], ["--wavelength-min", "nan"]),
    (["--wavelength-max", "1e9"], ["--wavelength-max", "1000000000.0"]),
    (["--wavelength-min", "50", "--wavelength-max", "20"], ["--wavelength-min", "shorter"]),
])
def test_track_plot_bad_wavelengths(tmp_path, capsys, extra, words):
    _track_plot(capsys, "curve_r300", words, *extra, out=tmp_path / "out")


def test_track_plot_route_named_like_mathtext(tmp_path, capsys):
    # good input that crashed: matplotlib read '$x^$' as mathtext and failed in savefig
    route = shutil.copy(resolve_route_path("curve_r300"), tmp_path / "route.toml")
    text = Path(route).read_text()
    text = re.sub(r"(?m)^\[route\]\n(name = .*\n)?", '[route]\nname = "$x^$"\n', text)
    _write(Path(route), text)
    out = tmp_path / "out"
    # a short band keeps the realisation short (8 longest wavelengths): the test stays fast
    assert main(["track", "plot", str(route), "-o", str(out), "--wavelength-max", "40"]) == 0, \
        capsys.readouterr().err
    assert len(list(out.glob("*.png"))) == 2


def test_run_scenario_named_like_mathtext(tmp_path, capsys):
    # good input that crashed: the scenario name is the title of the speed plot
    folder = _scenario_dir(tmp_path)
    _edit(folder / "scenario.toml", 'name = "small"', 'name = "$x^$"')
    out = folder / "out"
    assert main(["run", str(folder / "scenario.toml"), "-o", str(out), "--no-progress"]) == 0, \
        capsys.readouterr().err
    assert (out / "speed.png").is_file() and (out / "summary.json").is_file()


# --------------------------------------------------------------------------------------------
# contact plot


def test_contact_plot_profile_not_utf8(tmp_path, capsys):
    rail = _profile_copy(tmp_path, "R300_WIDE", ".prr")
    _edit(rail, "% alias: R300_WIDE", f"% {LATIN1}", encoding="latin-1")
    _contact_plot(capsys, "S1002", str(rail), ["profile.prr: line 1", "not UTF-8"],
                  out=tmp_path / "out")


def test_contact_plot_profile_table_with_byte_order_mark(tmp_path, capsys):
    rail = _profile_copy(tmp_path, "EN15302_RAIL_A", ".csv")
    _write(rail, BOM + rail.read_text())
    _contact_plot(capsys, "S1002", str(rail), ["profile.csv", "byte-order mark"],
                  out=tmp_path / "out")


def test_contact_plot_profile_definition_meta_as_value(tmp_path, capsys):
    rail = _profile_copy(tmp_path, "136RE", ".toml")
    text = rail.read_text()
    start, end = text.index("[meta]"), text.index("[start]")
    _write(rail, 'meta = "136RE"\n' + text[:start] + text[end:])
    _contact_plot(capsys, "S1002", str(rail), ["profile.toml", "'meta' must be a table"],
                  out=tmp_path / "out")


def test_contact_plot_unknown_profile_name(tmp_path, capsys):
    line = _contact_plot(capsys, "S1002", "UIC6", ["unknown rail profile 'UIC6'",
                                                    "did you mean 'UIC60'", "valid:"],
                         out=tmp_path / "out")
    assert "load_profile" not in line  # no internal function names


@pytest.mark.parametrize("extra, words", [
    (["--friction", "0"], ["--friction", "(0, 1]"]),
    (["--friction", "nan"], ["--friction", "nan"]),
    (["--wheel-load-kn", "-5"], ["--wheel-load-kn", "-5"]),
    (["--rail-inclination", "inf"], ["--rail-inclination", "inf"]),
    (["--max-shift-mm", "nan"], ["--max-shift-mm", "nan"]),
])
def test_contact_plot_bad_options(tmp_path, capsys, extra, words):
    line = _contact_plot(capsys, "S1002", "UIC60", words, *extra, out=tmp_path / "out")
    assert "creep_forces" not in line and "hertz_ellipse" not in line


def test_contact_plot_output_is_a_file(tmp_path, capsys):
    blocker = _write(tmp_path / "blocker", "a file\n")
    _contact_plot(capsys, "S1002", "UIC60", ["-o", "blocker", "is a file"], out=blocker)


def test_contact_plot_output_in_proc(tmp_path, capsys):
    _contact_plot(capsys, "S1002", "UIC60", ["-o /proc/", "cannot write there"],
                  out=Path("/proc/trainsim3d-bad-input"))


# --------------------------------------------------------------------------------------------
# command lines argparse cannot parse: one line too, not the usage text and a second line


@pytest.mark.parametrize("argv, words", [
    (["contact", "plot", "S1002", "UIC60", "-o", "x", "--friction", "abc"],
     ["contact plot", "--friction", "invalid float value: 'abc'"]),
    (["track", "plot", "curve_r300", "--track-class", "9"],
     ["track plot", "--track-class", "invalid choice: 9"]),
    (["run", "scenario.toml"], ["run", "required", "-o/--output-dir"]),
    (["replay", "RUN", "-o", "x.csv", "--dt", "fast"], ["replay", "--dt", "'fast'"]),
])
def test_unparsable_command_lines(tmp_path, capsys, argv, words):
    _expect_one_line_error(capsys, argv, words)


@pytest.mark.slow  # about 3 s (FASTSIM curves and three figures); the root is unit-tested
def test_contact_plot_inclined_rail_with_vertical_sides_named_like_mathtext(tmp_path, capsys):
    # good input that crashed twice: the CONTACT test rail has vertical head sides, which lean
    # past vertical once inclined 1:40 (a scipy traceback in the resampling), and a profile
    # named '$x^$' made the plot titles mathtext
    rail = tmp_path / "$x^$.prr"
    shutil.copy(available_profiles()["R300_WIDE"], rail)
    out = tmp_path / "out"
    assert main(["contact", "plot", "S1002", str(rail), "-o", str(out)]) == 0, \
        capsys.readouterr().err
    assert len(list(out.glob("*.png"))) == 3
