"""Vehicle files: every shipped file loads; bad input names the file and key."""

import math
from pathlib import Path

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.vehicles import load_vehicle, vehicle_names
from trainsim3d.units import G_MPS2

REQUIRED = {"7e1", "coalink_wagon", "c80", "c70", "hxd1", "hxd2", "ss4", "passenger_loco_kz4ac",
            "passenger_coach_26m", "passenger_coach_24m"}


def test_required_vehicles_are_shipped_and_load():
    names = set(vehicle_names())
    assert REQUIRED <= names
    for name in names:
        spec = load_vehicle(name)
        assert spec.mass_kg > 0 and spec.length_m > 0
        assert (spec.traction is not None) == (spec.kind == "locomotive")


def test_table1_values_of_chou_xia_are_used():
    # CHOU_XIA_2007 Table 1: 7E1 126 000 kg, 20.47 m, 380 kN, 230 kN brake.
    loco = load_vehicle("7e1")
    assert loco.mass_kg == 126000.0 and loco.length_m == 20.47
    assert loco.traction.max_force_n == 380e3 and loco.traction.max_dynamic_brake_n == 230e3
    # Davis c0 = 7.6658e-3 N/kg -> A = c0 m
    assert math.isclose(loco.resistance_a_n, 7.6658e-3 * 126000.0)
    wagon = load_vehicle("coalink_wagon")
    assert wagon.mass_kg == 101090.0 and wagon.brake.max_force_n == 100e3


def test_tbt1407_resistance_converted_to_si():
    # C80: 0.92 + 0.0048 V + 0.000125 V^2 N/kN (MA_BAOSHEN eq. 6); at V = 36 km/h (10 m/s):
    # w = 0.92 + 0.1728 + 0.162 = 1.2548 N/kN on 100 t * 9.81 = 981 kN -> 1230.96 N.
    c80 = load_vehicle("c80")
    v = 10.0
    force = c80.resistance_a_n + c80.resistance_b_ns_per_m * v + c80.resistance_c_ns2_per_m2 * v**2
    assert force == pytest.approx(1.2548 * 100000.0 * G_MPS2 / 1000.0, rel=1e-9)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


BASE = open(Path(__file__).resolve().parents[3] / "vehicles" / "coalink_wagon.toml").read()


def test_unknown_vehicle_name_suggests_closest():
    with pytest.raises(InputError, match="did you mean 'c80'"):
        load_vehicle("c81")


def test_negative_mass_is_rejected_with_file_and_key(tmp_path):
    path = _write(tmp_path, BASE.replace("mass_kg = 101090.0", "mass_kg = -5.0"))
    with pytest.raises(InputError, match=r"bad.toml \[vehicle\] mass_kg: -5.0 kg is out of range"):
        load_vehicle(path)


def test_unknown_key_suggests_closest(tmp_path):
    path = _write(tmp_path, BASE.replace("stiffness_n_per_m", "stifness_n_per_m"))
    with pytest.raises(InputError, match="did you mean 'stiffness_n_per_m'"):
        load_vehicle(path)


def test_units_in_strings_are_converted(tmp_path):
    path = _write(tmp_path, BASE.replace("mass_kg = 101090.0", 'mass_kg = "101.09 t"'))
    assert load_vehicle(path).mass_kg == pytest.approx(101090.0)


def test_unit_mistake_is_named(tmp_path):
    path = _write(tmp_path, BASE.replace("mass_kg = 101090.0", 'mass_kg = "101.09 km"'))
    with pytest.raises(InputError, match="unit 'km' is not a mass unit"):
        load_vehicle(path)


def test_nan_is_rejected(tmp_path):
    path = _write(tmp_path, BASE.replace("length_m = 12.07", "length_m = nan"))
    with pytest.raises(InputError, match="length_m"):
        load_vehicle(path)


LOCO = open(Path(__file__).resolve().parents[3] / "vehicles" / "7e1.toml").read()
PER_NOTCH = LOCO.replace('''law = "power_limited"
max_force_n = 380000.0''', '''law = "table"
table_speed_kmh = [0.0, 50.0, 100.0]
table_force_kn = [[100.0, 80.0, 40.0], [200.0, 160.0, 80.0]]
max_force_n = 380000.0''').replace("notches = 14", "notches = 2")


def test_per_notch_traction_table_is_read(tmp_path):
    spec = load_vehicle(_write(tmp_path, PER_NOTCH))
    assert spec.traction.law == "table"
    assert spec.traction.table_force_n == ((100e3, 80e3, 40e3), (200e3, 160e3, 80e3))
    assert spec.traction.table_speed_mps[1] == pytest.approx(50 / 3.6)


def test_traction_table_with_wrong_row_count_is_rejected(tmp_path):
    bad = PER_NOTCH.replace("notches = 2", "notches = 3")
    with pytest.raises(InputError, match="one row \\(full notch\\) or 3 rows"):
        load_vehicle(_write(tmp_path, bad))
    bad = PER_NOTCH.replace("[200.0, 160.0, 80.0]", "[200.0, 160.0]")
    with pytest.raises(InputError, match="row 2 must hold 3 forces"):
        load_vehicle(_write(tmp_path, bad))
