"""[track3d] settings and [scenario] fidelity: defaults, per-side values, clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from trainsim3d.errors import InputError
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.run3d import check_track3d_names
from trainsim3d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[3]


def test_defaults_and_per_side_friction():
    s = track3d_from_table({"friction_top": 0.35, "friction_flange_right": 0.1}, where="x")
    assert s.friction_top == (0.35, 0.35)
    # the flange falls back to the top value of its own rail where not given
    assert s.friction_flange == (0.35, 0.1)
    assert s.wheel_profiles == ("LM", "LM") and s.rail_profiles == ("CHN60", "CHN60")
    s2 = track3d_from_table({"rail_profile_left": "CHN60", "rail_profile_right": "136RE"},
                            where="x")
    assert s2.rail_profiles == ("CHN60", "136RE")
    check_track3d_names(s2)


@pytest.mark.parametrize("table,message", [
    ({"friction_top": 0.3, "friction_top_left": 0.2}, "friction_top_left/friction_top_right"),
    ({"friction_top": 1.5}, "friction_top: 1.5 is out of range"),
    ({"irregularity": "fra", "fra_class": 5}, "needs irregularity_seed"),
    ({"fra_class": 5}, "go with irregularity = 'fra'"),
    ({"step_s": 5e-4, "output_interval_s": 7e-4}, "not a whole multiple"),
    ({"creep_lwa": "polach"}, "unknown key 'creep_lwa' (did you mean 'creep_law'?)"),
])
def test_bad_tables_name_the_key(table, message):
    with pytest.raises(InputError, match="x \\[track3d\\]") as info:
        track3d_from_table(table, where="x [track3d]")
    assert message in str(info.value)


@pytest.mark.parametrize("table,message", [
    ({"creep_law": "polak"}, "creep_law: 'polak' is not valid (did you mean 'polach'?)"),
    ({"track_model": "zhai_balasted"}, "(did you mean 'zhai_ballasted'?)"),
    ({"wheel_profile": "LMX"}, "neither a registered wheel profile"),
    ({"irregularity": "no_such_file.csv"}, "existing measured-irregularity file"),
])
def test_unknown_names_are_refused(table, message):
    with pytest.raises(InputError) as info:
        check_track3d_names(track3d_from_table(table, where="s.toml [track3d]"))
    assert message in str(info.value) and "s.toml [track3d]" in str(info.value)


def _scenario(tmp_path, extra: str, fidelity: str = "3d") -> Path:
    text = f"""[meta]
name = "t"
[scenario]
route = "{ROOT / 'track' / 'curve_r500.toml'}"
start_m = 300.0
start_speed_kmh = 60.0
duration_s = 1.0
fidelity = "{fidelity}"
[[consist]]
vehicle = "c70"
{extra}"""
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_fidelity_3d_reads_track3d(tmp_path):
    sc = load_scenario(_scenario(tmp_path, '[track3d]\nfriction_top = 0.25\n'))
    assert sc.fidelity == "3d" and sc.track3d.friction_top == (0.25, 0.25)
    assert load_scenario(_scenario(tmp_path, "")).track3d.creep_law == "shen_hedrick_elkins"


def test_fidelity_errors(tmp_path):
    # 'mixed' is built (trainsim3d.mixed): it loads, with the [track3d] defaults
    assert load_scenario(_scenario(tmp_path, "", fidelity="mixed")).fidelity == "mixed"
    with pytest.raises(InputError, match="fidelity: '2d' is not valid"):
        load_scenario(_scenario(tmp_path, "", fidelity="2d"))
    with pytest.raises(InputError, match="\\[track3d\\] is read only by 3-D and mixed runs"):
        load_scenario(_scenario(tmp_path, "[track3d]\n", fidelity="1d"))
    with pytest.raises(InputError, match="s.toml \\[track3d\\]: unknown key 'settle'"):
        load_scenario(_scenario(tmp_path, "[track3d]\nsettle = 1.0\n"))
