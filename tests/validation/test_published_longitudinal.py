"""Published longitudinal results reproduced in kind.

* MA_BAOSHEN Table 2: maximum coupler force at the rear of the first wagon under constant
  tractive effort per locomotive, 2+0 1338.5 kN < 3+0 2152.6 kN < 4+0 3040.2 kN.
* PASSENGER_BRAKING: emergency braking distance of the passenger train, 583 m.
* TRAIN_TRACK_2016 Figure 20(a): in emergency braking of the 20 000 t combined train from 75 km/h on
  -12 permille, the maximum coupler force falls from the front towards the tail.

References
----------
MA_BAOSHEN
PASSENGER_BRAKING
TRAIN_TRACK_2016
"""

import importlib.util

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import TrainModel, build_connections
from trainsim3d.longitudinal.profile import level_straight_profile
from trainsim3d.longitudinal.solver import solve
from trainsim3d.scenario import load_scenario, run_scenario
from trainsim3d.params.vehicles import load_vehicle

ROOT = Path(__file__).resolve().parents[2]
TABLE2_KN = {2: 1338.5, 3: 2152.6, 4: 3040.2}


def _surge_case(units: int, *, per_unit_n: float = 500e3, speed_mps: float = 60 / 3.6):
    """108 C80 (MT-2 gears) behind ``units`` two-section locomotives of 2 x 250 kN each.

    As in MA_BAOSHEN section 5.3.1 the running resistance is scaled so that the total effort
    balances it at 60 km/h, and the train starts at 60 km/h. The paper excites the train with
    sanding steps of the wheel-rail friction through a locomotive multibody model; a wagon-only
    longitudinal model cannot carry that, so the excitation here is its effect on the effort:
    full effort from unstretched couplers at t = 0, a dip to 40 % for 4 s at t = 40 s (an
    adhesion loss) and the recovery.

    References
    ----------
    MA_BAOSHEN
    """
    loco = load_vehicle("hxd1")
    wagon = load_vehicle("c80")
    traction = replace(loco.traction, max_force_n=per_unit_n,
                       max_power_w=per_unit_n * speed_mps * 1.0001)
    vehicles = [replace(loco, name=f"L{i}", traction=traction) for i in range(units)]
    vehicles += [replace(wagon, name=f"W{i}") for i in range(108)]
    resistance = sum(v.resistance_a_n + v.resistance_b_ns_per_m * speed_mps
                     + v.resistance_c_ns2_per_m2 * speed_mps ** 2 for v in vehicles)
    k = units * per_unit_n / resistance
    vehicles = [replace(v, resistance_a_n=v.resistance_a_n * k,
                        resistance_b_ns_per_m=v.resistance_b_ns_per_m * k,
                        resistance_c_ns2_per_m2=v.resistance_c_ns2_per_m2 * k) for v in vehicles]
    model = TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                       profile=level_straight_profile())
    n = loco.traction.notches
    events = [ControlEvent(time_s=0.0, notches={1: n}),
              ControlEvent(time_s=40.0, notches={1: 0.4 * n}),
              ControlEvent(time_s=44.0, notches={1: n})]
    result = solve(model, events, duration_s=90.0, start_position_m=0.0,
                   start_speed_mps=speed_mps, output_interval_s=0.05)
    # coupler at the rear of the first wagon joins wagons 1 and 2
    return float(np.max(result.coupler_force_n[:, units])) / 1e3


def test_seeds004_table2_ordering_and_rough_size():
    peaks = {units: _surge_case(units) for units in (2, 3, 4)}
    # the ordering of Table 2 is the finding: more locomotives at the same effort each, larger
    # peak force
    assert peaks[2] < peaks[3] < peaks[4]
    # rough size: within 35 %. The model lacks the locomotive drive and adhesion dynamics that
    # shape the paper's peaks, and the MT-2 parameters are representative (the paper takes them
    # from its refs. 43-44 without listing them), so only the magnitude can be compared.
    for units, published in TABLE2_KN.items():
        assert peaks[units] == pytest.approx(published, rel=0.35), (units, peaks)


def test_seeds002_passenger_emergency_braking_distance():
    result = run_scenario(ROOT / "scenarios" / "passenger_emergency.toml",
                          overrides={"scenario.output_interval_s": 0.1}).result
    assert result.speed_mps[-1, 0] == 0.0  # stopped, and held at rest (stick at standstill)
    applied = np.searchsorted(result.t_s, 2.0)
    distance = result.position_m[-1, 0] - result.position_m[applied, 0]
    # published 583 m (Universal Mechanism model). Our coach brake uses PASSENGER_BRAKING eqs. 13-14
    # with its i, eta, S and spring values but an assumed cylinder pressure (0.40 MPa) and
    # block count (16) that the paper does not give: +-15 % covers a +-0.05 MPa pressure range.
    assert distance == pytest.approx(583.0, rel=0.15)


_EXAMPLE = ROOT / "examples" / "combined_train_emergency.py"
_spec = importlib.util.spec_from_file_location("combined_train_emergency", _EXAMPLE)
_combined = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_combined)


def test_seeds001_fig20_maxima_fall_from_front_to_tail():
    """The shape of Fig. 20(a) with the combined-train scenario's arrangement (remote venting
    2 s after the lead, electric brakes dropping out at the application).

    The slack dynamics are chaotic, so the shape is judged on the mean of three runs whose
    start speeds differ by 0.1 km/h; the measured scatter of one group's maximum is 4-14 kN
    (examples/combined_train_emergency.py), against steps of 35-100 kN between groups."""
    scenario = load_scenario(ROOT / "scenarios" / "combined_train_emergency.toml")
    assert scenario.model.brakes.remote_delay_s == 2.0  # the arrangement documented above
    maxima = _combined.ensemble_group_maxima_kn(scenario, "locomotives", 2.0,
                                                offsets_kmh=(0.0, 0.1, 0.2)).mean(axis=0)
    # falling from each group to the next (the figure's "basic varying trend")
    assert all(later < earlier for earlier, later in zip(maxima, maxima[1:])), maxima
    # and by a clear margin front to tail: measured 520 -> 346 kN; a quarter of the front value
    # is 10 times the scatter
    assert maxima[-1] < 0.75 * maxima[0], maxima
    # size: C80 draft gears and couplers are rated for about 2.25 MN; an emergency stop of a
    # correctly handled train stays well below that and above the quasi-static 0.1-0.2 MN of
    # the braking force difference between groups
    assert 200.0 < maxima[0] < 1500.0, maxima
