"""The [mbs] section of the wagon files: shipped files load, consistency checks, bad input."""

from __future__ import annotations

import copy
import math

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.mbs import SECTIONS, load_mbs_wagon, mbs_from_table
from trainsim3d.params.schema import read_toml
from trainsim3d.params.vehicles import find_vehicle_file

WAGONS = ("c80", "c80_tare", "c70", "c70_tare")


@pytest.mark.parametrize("name", WAGONS)
def test_shipped_wagons_load_and_add_up(name):
    """Parts sum to the 1-D mass (the loader's 0.5 % check) and every key is either sourced in a
    comment or listed as representative (the list only names real keys)."""
    w = load_mbs_wagon(name)
    assert w.total_mass_kg == pytest.approx(read_toml(find_vehicle_file(name))
                                            ["vehicle"]["mass_kg"], rel=5e-3)
    assert w.representative and all("." in r for r in w.representative)
    assert 0.0 < w.wedge.angle_rad < math.pi / 2


def test_tare_and_loaded_share_the_bogie():
    """Tare files differ from the loaded ones only in the car body (same bogie hardware)."""
    for loaded, tare in (("c80", "c80_tare"), ("c70", "c70_tare")):
        a, b = load_mbs_wagon(loaded), load_mbs_wagon(tare)
        for part in ("bogie", "bolster", "side_frame", "wheelset", "primary", "load_springs",
                     "wedge", "centre_plate", "side_bearing"):
            assert getattr(a, part) == getattr(b, part), (loaded, part)
        assert b.body.mass_kg < 0.25 * a.body.mass_kg


def _raw():
    return read_toml(find_vehicle_file("c80"))


def test_unknown_key_is_refused_with_the_closest_name():
    raw = _raw()
    raw["mbs"]["wedge"]["colum_friction"] = raw["mbs"]["wedge"].pop("column_friction")
    with pytest.raises(InputError, match=r"\[mbs.wedge\]: unknown key 'colum_friction' \(did you "
                                         r"mean 'column_friction'\?\)"):
        mbs_from_table(raw, where="c80.toml")
    raw = _raw()
    raw["mbs"]["side_bearings"] = raw["mbs"].pop("side_bearing")
    with pytest.raises(InputError, match="did you mean 'side_bearing'"):
        mbs_from_table(raw, where="c80.toml")


@pytest.mark.parametrize("change, message", [
    (lambda r: r["mbs"]["body"].update(mass_kg=50000.0), r"parts weigh .* \[vehicle\] mass_kg"),
    (lambda r: r["mbs"]["bogie"].update(centre_distance_m=9.0), "differs from .*wheelbase_m"),
    (lambda r: r["mbs"]["wedge"].update(angle_deg=12.0, column_friction=0.6), "self-locks"),
    (lambda r: r["mbs"]["centre_plate"].update(height_m=0.3), "must lie above"),
    (lambda r: r["mbs"]["side_bearing"].update(half_spacing_m=1.1), "inside the side frames"),
    (lambda r: r["mbs"]["body"].update(inertia_kgm2=[1.0, 2.0]), "three principal moments"),
    (lambda r: r["mbs"]["body"].update(inertia_kgm2=[1e6, 1e3, 1e3]), "triangle inequality"),
    (lambda r: r["mbs"]["load_springs"].update(nests_per_side=0), "out of range"),
    (lambda r: r["mbs"].update(representative=["wedge.angle"]), "'wedge.angle' is not a key"),
    (lambda r: r["mbs"].pop("centre_plate"), r"missing table \[mbs.centre_plate\]"),
])
def test_bad_values_give_one_line_errors(change, message):
    raw = copy.deepcopy(_raw())
    change(raw)
    with pytest.raises(InputError, match=message) as info:
        mbs_from_table(raw, where="vehicles/c80.toml")
    assert "\n" not in str(info.value) and "c80.toml" in str(info.value)


def test_units_in_strings_are_converted():
    raw = _raw()
    raw["mbs"]["centre_plate"]["radius_m"] = "187.5 mm"
    raw["mbs"]["primary"]["stiffness_z_n_per_m"] = "200 kN/mm"
    w = mbs_from_table(raw, where="c80.toml")
    assert w.centre_plate.radius_m == pytest.approx(0.1875)
    assert w.primary.stiffness_z_n_per_m == pytest.approx(2e8)
    assert set(SECTIONS) >= {"wedge", "centre_plate", "side_bearing", "load_springs"}


def test_files_without_3d_data_and_unknown_names_are_refused():
    with pytest.raises(InputError, match=r"ss4.toml: no \[mbs\] section"):
        load_mbs_wagon("ss4")
    with pytest.raises(InputError, match=r"hxd2.toml \[mbs\]: kind = 'locomotive' is not a "
                                         "wagon's 3-D data"):
        load_mbs_wagon("hxd2")
    with pytest.raises(InputError, match="unknown vehicle 'c08'"):
        load_mbs_wagon("c08")
