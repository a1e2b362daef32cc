"""The 3-D locomotive (trainsim3d.mbs.locomotive) at rest and its notch schedule and coupling.

The static reference is the hand statics of a unit on level track: each secondary group carries
a quarter of the body's weight, each primary axle box a quarter of half the body plus the
frame; compressions are those loads over the vertical rates. The model builds the springs
preloaded by the same formulas, so the checks are that the settled state stays there (a wrong
mass distribution, preload sign or geometry would move it by millimetres) and the wheel-rail
forces, which nothing preloads, add up to the weight.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake
from trainsim3d.mbs.locomotive import NotchSchedule
from trainsim3d.params.mbs_vehicle import load_mbs_vehicle
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route
from trainsim3d.units import G_MPS2


def test_notch_schedule_holds_each_notch_until_the_next():
    s = NotchSchedule([(1.0, 6), (0.0, 12), (2.0, -12)], notches=12)
    assert [s.fraction(t) for t in (-0.1, 0.0, 0.5, 1.0, 1.9, 2.0, 9.0)] == \
        [0.0, 1.0, 1.0, 0.5, 0.5, -1.0, -1.0]
    assert s.delayed(0.5).fraction(1.4) == 0.5 * 2.0  # 12 at 0.5, 6 from 1.5
    assert s.delayed(0.5).fraction(1.5) == 0.5
    with pytest.raises(InputError, match=r"notch in \[-12, 12\]"):
        NotchSchedule([(0.0, 13)], notches=12)
    with pytest.raises(InputError, match="not a whole notch"):
        NotchSchedule([(0.0, 2.5)], notches=12, continuous=False)


@pytest.fixture(scope="module")
def hxd1_at_rest():
    spec = load_vehicle("hxd1")
    loco = load_mbs_vehicle("hxd1")
    settings = track3d_from_table({"settle_s": 0.5, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    consist = build_consist([ConsistVehicle(name="hxd1", wagon=loco, length_m=spec.length_m)],
                            load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=10.0)
    return spec, loco, consist, consist.run(0.3, output_interval_s=0.05)


def test_static_wheel_loads_and_spring_deflections(hxd1_at_rest):
    spec, loco, consist, h = hxd1_at_rest
    assert consist.n_bodies == 2 + 4 + 8 and consist.n_contacts == 16
    weight_kn = 1e-3 * spec.mass_kg * G_MPS2
    q = {k: h[k][-1] for k in h if k.endswith("_Q_kN")}
    assert len(q) == 16
    # the wheel loads add up to the weight within 0.1 % (the brief's tolerance: the vertical
    # oscillation left by the contact's first steps is below 0.05 % at 0.8 s)
    assert sum(q.values()) == pytest.approx(weight_kn, rel=1e-3)
    # symmetric locomotive at rest: every wheel a sixteenth, within 0.5 % (the traction rods'
    # and the inner drawbar's residual forces, a few newtons, tilt nothing measurable)
    for value in q.values():
        assert value == pytest.approx(weight_kn / 16.0, rel=5e-3)
    body, frame = loco.body.mass_kg, loco.bogie_frame.mass_kg
    secondary_mm = 1e3 * body * G_MPS2 / 4.0 / loco.secondary.stiffness_z_n_per_m
    primary_mm = 1e3 * (0.5 * body + frame) * G_MPS2 / 4.0 / loco.primary.stiffness_z_n_per_m
    assert secondary_mm == pytest.approx(101.8, abs=0.1)  # 66 428 kg / 4 on 1.6 MN/m
    assert primary_mm == pytest.approx(46.4, abs=0.1)     # 47 294 kg / 4 on 2.5 MN/m
    sec = [h[k][-1] for k in h if k.endswith("_secondary_defl_mm")]
    pri = [h[k][-1] for k in h if k.endswith("_primary_defl_mm")]
    assert len(sec) == 8 and len(pri) == 16
    # 0.5 %: the settled state within 0.5 mm of the hand statics (the bodies' remaining
    # bounce after a 0.5 s settle is below 0.1 mm)
    np.testing.assert_allclose(sec, secondary_mm, rtol=5e-3)
    np.testing.assert_allclose(pri, primary_mm, rtol=5e-3)
    # no traction: the rods and the drawbar carry nothing (below 0.1 kN against 100 kN under
    # traction)
    rods = [h[k][-1] for k in h if k.endswith("_traction_rod_kN")] + [h["v1_inner1_force_kN"][-1]]
    assert max(abs(r) for r in rods) < 0.1
    assert np.all(h["v1_ws1_traction_torque_kNm"] == 0.0)


def test_locomotive_couples_to_a_wagon_at_its_rear_unit():
    """A locomotive and a C80 with 3-D couplers: the coupler joins the rear unit's key to the
    wagon's front key, one coupler length (0.8 + 0.8 m) apart; the locomotive refuses brake
    shoes and a wagon refuses a traction entry, each in one line."""
    from trainsim3d.longitudinal.model import connection_params

    spec, c80 = load_vehicle("hxd1"), load_vehicle("c80")
    vehicles = [ConsistVehicle(name="hxd1", wagon=load_mbs_vehicle("hxd1"),
                               length_m=spec.length_m),
                ConsistVehicle(name="c80", wagon=load_mbs_vehicle("c80"), length_m=c80.length_m)]
    settings = track3d_from_table({"settle_s": 0.0, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    route = load_route("level_tangent_10km")
    consist = build_consist(vehicles, route, settings=settings, start_s_m=2000.0,
                            speed_mps=10.0, couplers=[connection_params(spec, c80)])
    (coupler,) = consist.couplers
    assert coupler.bar_length_m == pytest.approx(1.6, abs=1e-3)
    loco = consist.wagons[0]
    assert coupler.front.body == loco.units[-1].body
    # the locomotive takes brake shoes from its [brake] data: one block per wheel (16)
    b = spec.brake
    signal = BrakeSignal.from_brake_spec(b, [(0.0, 1.0)])
    shoe = ShoeBrake.from_brake_spec(b)
    braked = build_consist(vehicles, route, settings=settings, start_s_m=2000.0,
                           speed_mps=10.0, brakes=[(shoe, signal), None])
    assert len(braked.brake_shoes) == 8
    assert {s.side_frames for s in braked.brake_shoes} == {
        (bogie.frame, bogie.frame) for bogie in braked.wagons[0].bogies}
    with pytest.raises(InputError, match="v1 .* blocks = 8; the 3-D shoes put one block on "
                                         "each of its 16 wheels"):
        build_consist(vehicles, route, settings=settings, start_s_m=2000.0, speed_mps=10.0,
                      brakes=[(dataclasses.replace(shoe, blocks=8), signal), None])
    with pytest.raises(InputError, match="v2 .* is not a locomotive"):
        build_consist(vehicles, route, settings=settings, start_s_m=2000.0, speed_mps=10.0,
                      traction=[None, (spec.traction, NotchSchedule([], notches=12))])
