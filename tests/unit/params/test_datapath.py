"""The data search path (trainsim3d.params.datapath): the scenario's folder, then
$TRAINSIM3D_PATH, then the shipped data; user files first, names and relative paths alike."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.datapath import ENV_VAR, find_data_file, search_dirs, shipped_data_dir
from trainsim3d.scenario import load_scenario
from trainsim3d.params.vehicles import load_vehicle, vehicle_names
from trainsim3d.track import load_route, route_names

ROOT = Path(__file__).resolve().parents[3]
C80 = (ROOT / "vehicles" / "c80.toml").read_text()
SHIPPED_C80_KG = 100000.0  # the shipped file's `mass_kg = 100000.0` (checked below)


def _c80(mass_kg: float) -> str:
    assert C80.count(f"mass_kg = {SHIPPED_C80_KG}") == 1
    return C80.replace(f"mass_kg = {SHIPPED_C80_KG}", f"mass_kg = {mass_kg}")


ROUTE_2KM = """[meta]
source = "test route"
[[elements]]
type = "tangent"
length_m = 2000.0
"""


@pytest.fixture(autouse=True)
def no_user_path(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)


def test_a_checkout_reads_its_own_data_folders():
    assert shipped_data_dir() == ROOT
    assert load_vehicle("c80").mass_kg == SHIPPED_C80_KG


def test_env_folders_come_before_the_shipped_data_in_order(tmp_path, monkeypatch):
    first, second = tmp_path / "first", tmp_path / "second"
    (first / "vehicles").mkdir(parents=True)
    second.mkdir()
    (first / "vehicles" / "c80.toml").write_text(_c80(101000.0))   # laid out like the shipped
    (second / "c80.toml").write_text(_c80(102000.0))                # flat folder
    monkeypatch.setenv(ENV_VAR, os.pathsep.join([str(first), str(second)]))
    assert search_dirs() == (first, second, ROOT)
    assert load_vehicle("c80").mass_kg == 101000.0
    monkeypatch.setenv(ENV_VAR, os.pathsep.join([str(second), str(first)]))
    assert load_vehicle("c80").mass_kg == 102000.0
    # a new name on the path is listed with the shipped ones
    (first / "vehicles" / "my_wagon.toml").write_text(_c80(90000.0))
    assert "my_wagon" in vehicle_names() and "ss4" in vehicle_names()


def test_scenario_folder_comes_first_for_vehicles_and_routes(tmp_path, monkeypatch):
    user = tmp_path / "user"
    (user / "vehicles").mkdir(parents=True)
    (user / "vehicles" / "c80.toml").write_text(_c80(101000.0))
    monkeypatch.setenv(ENV_VAR, str(user))
    work = tmp_path / "work"
    (work / "track").mkdir(parents=True)
    (work / "c80.toml").write_text(_c80(103000.0))
    (work / "track" / "my_line.toml").write_text(ROUTE_2KM)
    (work / "s.toml").write_text(
        '[meta]\nname = "t"\nsource = "test"\n[scenario]\nroute = "my_line"\nstart_m = 500.0\n'
        'start_speed_kmh = 20.0\nduration_s = 1.0\n'
        '[[consist]]\nvehicle = "ss4"\n[[consist]]\nvehicle = "c80"\n')
    scenario = load_scenario(work / "s.toml")
    assert scenario.route_path == work / "track" / "my_line.toml"
    assert scenario.route.end_m == pytest.approx(2000.0)
    masses = [v.mass_kg for v in scenario.model.vehicles]
    assert masses == [184000.0, 103000.0]   # shipped ss4, the scenario folder's c80


def test_route_by_name_from_the_env_path(tmp_path, monkeypatch):
    (tmp_path / "track").mkdir()
    (tmp_path / "track" / "my_line.toml").write_text(ROUTE_2KM)
    monkeypatch.setenv(ENV_VAR, str(tmp_path))
    assert "my_line" in route_names() and "slope_minus12_permille" in route_names()
    assert load_route("my_line").end_m == pytest.approx(2000.0)
    assert find_data_file("track", "track/my_line.toml") == tmp_path / "track" / "my_line.toml"


def test_a_missing_env_folder_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "nowhere"))
    with pytest.raises(InputError, match=rf"\${ENV_VAR}: '.*nowhere' is not a folder"):
        load_vehicle("c80")


def test_unknown_vehicle_and_missing_path_say_so():
    with pytest.raises(InputError, match=r"unknown vehicle 'c81' \(did you mean 'c80'\?\)"):
        load_vehicle("c81")
    with pytest.raises(InputError, match=r"nope\.toml: vehicle file not found; searched"):
        load_vehicle("nope.toml", base=ROOT / "scenarios")
