"""The locomotives' [mbs] data: Table 1 values as filed, parts adding up, bad input refused.

References
----------
MA_BAOSHEN, Table 1.
"""

from __future__ import annotations

import copy

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.mbs_vehicle import load_mbs_vehicle
from trainsim3d.params.mbs_locomotive import MbsLocomotive, locomotive_from_table
from trainsim3d.params.schema import read_toml
from trainsim3d.params.vehicles import find_vehicle_file, load_vehicle


@pytest.mark.parametrize("name", ["hxd1", "hxd2"])
def test_locomotive_data_match_table_1_and_the_1d_file(name):
    lo = load_mbs_vehicle(name)
    spec = load_vehicle(name)
    assert isinstance(lo, MbsLocomotive)
    assert lo.units.count == 2 and lo.axles == 8
    # the whole locomotive weighs the 1-D mass (2 x 25 t axle load x 4): 200 t exactly, the
    # loader's tolerance is 0.5 %
    assert lo.total_mass_kg == pytest.approx(spec.mass_kg, rel=1e-9)
    assert lo.unit_length_m == pytest.approx(spec.length_m / 2.0)
    # Table 1: bogie wheelbase 2.9 m, bogie centres 9 m, body inertias, frame 6 000 kg plus
    # the two drives (2 x (2910 + 650 + 120 + 360) kg), wheelset 1 353 kg, primary
    # longitudinal 36 kN/mm, spin inertia 458 + 24 + (18 + 2.3) x 6.24^2
    assert (lo.bogie.wheelbase_m, lo.bogie.centre_distance_m) == (2.9, 9.0)
    assert lo.body.inertia_kgm2 == (95970.0, 1539900.0, 1536740.0)
    assert lo.bogie_frame.mass_kg == 6000.0 + 2 * (2910.0 + 650.0 + 120.0 + 360.0)
    assert lo.wheelset.mass_kg == 1353.0
    assert lo.primary.stiffness_x_n_per_m == 36e6
    assert lo.wheelset.spin_inertia_kgm2 == pytest.approx(458 + 24 + 20.3 * 6.24 ** 2, abs=1.0)
    assert "wheelset.radius_m" in lo.representative
    assert "bogie.wheelbase_m" not in lo.representative
    assert lo.coupler is not None


def _raw(name="hxd1"):
    return read_toml(find_vehicle_file(name))


def test_bad_locomotive_data_name_the_file_and_key():
    raw = _raw()
    bad = copy.deepcopy(raw)
    bad["mbs"]["body"]["mass_kg"] = 60000.0
    with pytest.raises(InputError, match=r"hxd1.toml \[mbs\]: the parts weigh 187144 kg .* "
                                         r"\[vehicle\] mass_kg is 200000 kg"):
        locomotive_from_table(bad, where="hxd1.toml")
    bad = copy.deepcopy(raw)
    bad["mbs"]["secondary"]["stifness_z_n_per_m"] = 1.0
    with pytest.raises(InputError, match=r"\[mbs.secondary\]: unknown key 'stifness_z_n_per_m'"):
        locomotive_from_table(bad, where="hxd1.toml")
    bad = copy.deepcopy(raw)
    del bad["mbs"]["traction_rod"]
    with pytest.raises(InputError, match=r"hxd1.toml: missing table \[mbs.traction_rod\]"):
        locomotive_from_table(bad, where="hxd1.toml")
    bad = copy.deepcopy(raw)
    bad["mbs"]["body"]["draft_key_x_m"] = 9.0
    with pytest.raises(InputError, match=r"draft_key_x_m: 9.0 m must lie .* inside half a "
                                         r"unit's length over couplers \(8.806 m\)"):
        locomotive_from_table(bad, where="hxd1.toml")
    bad = copy.deepcopy(raw)
    bad["mbs"]["representative"] = ["secondary.stiffness_q_n_per_m"]
    with pytest.raises(InputError, match="'secondary.stiffness_q_n_per_m' is not a key"):
        locomotive_from_table(bad, where="hxd1.toml")
    bad = copy.deepcopy(raw)
    bad["vehicle"]["kind"] = "wagon"
    with pytest.raises(InputError, match=r"kind = \"locomotive\" but \[vehicle\] kind is "
                                         "'wagon'"):
        locomotive_from_table(bad, where="hxd1.toml")
