"""A mixed run whose 3-D window holds the locomotive: HXD1 + 6 C80 under traction, the
locomotive and the two wagons behind it in 3-D (the window rule's "locomotives plus the
adjacent wagons")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = f"""
[meta]
name = "mixed run with the locomotive in the window"
[scenario]
route = "{ROOT}/track/level_tangent_10km.toml"
start_km = 2.0
start_speed_kmh = 40.0
duration_s = 2.0
output_interval_s = 0.05
[brakes]
system = "pneumatic"
[[consist]]
vehicle = "hxd1"
[[consist]]
vehicle = "c80"
count = 6
[[driving]]
at_s = 0.0
notch = 8
air_brake = "release"
DRIVING
[window]
vehicles = [1, 2, 3]
start_s = 0.5
end_s = 1.5
[track3d]
track_model = "rigid"
output_interval_s = 0.01
settle_s = 0.5
"""


def _path(tmp_path, driving=""):
    path = tmp_path / "loco_window.toml"
    path.write_text(SCENARIO.replace("DRIVING", driving))
    return path


@pytest.mark.parametrize("driving,message", [
    ("[[faults]]\nvehicle = 1\nfrom_s = 1.0\nto_s = 2.0", "[[faults]]"),
])
def test_locomotive_window_refuses_faults(tmp_path, driving, message):
    """(Air-brake applications are taken: the 3-D locomotive has brake shoes.)"""
    from trainsim3d.run_mixed import run_mixed_scenario

    scenario = load_scenario(_path(tmp_path, driving))
    with pytest.raises(InputError, match=r"vehicle 1 \(1:HXD1\) is a locomotive and the run has "
                                         + message.replace("[", r"\[").replace("]", r"\]")):
        run_mixed_scenario(scenario, output_dir=None, plots=False)


@pytest.mark.slow
def test_locomotive_in_the_window_follows_the_1d_notch(tmp_path):
    """About 1 min of CPU. The 3-D motors take the 1-D engine's notch of the locomotive (8 of
    12): each axle's torque is 8/12 x 760 kN / 8 x 0.625 m = 39.58 kN m below the corner speed
    (45.5 km/h); the boundary coupler (3, behind the window) stays in the 1-D pass's band of
    that coupler over the window's span, widened by 30 % of the band (as the wagon window's
    test argues: the run-in impacts through the slack are phase-sensitive)."""
    from trainsim3d.run_mixed import run_mixed_scenario

    run = run_mixed_scenario(load_scenario(_path(tmp_path)), output_dir=None, plots=False)
    h = run.histories
    assert {f"v1_ws{w}_traction_torque_kNm" for w in range(1, 9)} <= set(h)
    for w in range(1, 9):
        np.testing.assert_allclose(h[f"v1_ws{w}_traction_torque_kNm"][1:],
                                   8 / 12 * 760.0 / 8 * 0.625, rtol=1e-9)
    assert np.all(h["v1_speed_kmh"] < 45.5)
    one_d = run.one_d
    span = (one_d.t_s >= 0.5) & (one_d.t_s <= 1.5)
    band = one_d.coupler_force_n[span][:, 2]
    lo, hi = band.min(), band.max()
    width = hi - lo
    assert width > 5e4 and lo > 1e5  # the train is pulled: tension throughout
    f = run.coupling["coupler_force_n"][:, 2]
    assert f.min() >= lo - 0.3 * width and f.max() <= hi + 0.3 * width


@pytest.mark.slow
def test_locomotive_in_the_window_takes_the_air_brake(tmp_path):
    """About 1 min of CPU. The driver cuts traction and applies the air brake at 0.2 s
    (50 kPa): the 3-D locomotive's shoes take the 1-D engine's application fraction of the
    locomotive (its [brake]: 16 blocks of 25 kN) as the wagons' do, the normal force of
    every shoe fraction x 25 kN (the shoe's own beam share moves it by the wheelset's yaw:
    0.5 %)."""
    from trainsim3d.run_mixed import run_mixed_scenario

    driving = "[[driving]]\nat_s = 0.2\nnotch = 0\nbrake_pipe_reduction_kpa = 50.0"
    run = run_mixed_scenario(load_scenario(_path(tmp_path, driving)), output_dir=None,
                             plots=False)
    h = run.histories
    one_d = run.one_d
    fraction = float(np.interp(1.5, one_d.t_s, one_d.brake_fraction[:, 0]))
    assert fraction > 0.05  # the locomotive's brake is on by the window's end
    for w in range(1, 9):
        for side in ("left", "right"):
            assert h[f"v1_ws{w}_{side}_shoe_N_kN"][-1] == pytest.approx(25.0 * fraction,
                                                                      rel=5e-3)
        assert h[f"v1_ws{w}_brake_moment_kNm"][-1] > 0.0
