"""A 3-D C80 braking on level tangent (contact element, brake shoes) against the 1-D engine.

The same wagon, the same brake data ([brake] of vehicles/c80.toml: block force, friction law,
exponential filling) and the same command (full service at t = 0) in both models. Two known
differences are taken out by closed form, not by tolerance:

- the 3-D model has no running resistance (no Davis terms: those are 1-D data), so the 1-D
  wagon runs with its resistance set to zero;
- the 3-D wheelsets spin: braking also removes their rotational energy, so the 3-D wagon
  decelerates as a mass ``m + sum(I_spin / r^2)`` (4 x 110 / 0.42^2 = 2494 kg on 100 t, 2.5 %),
  which the 1-D engine does not model; the 1-D speed drop is scaled by ``m / (m + sum I/r^2)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.longitudinal.profile import level_straight_profile
from trainsim3d.longitudinal.solver import solve
from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake
from trainsim3d.mbs.energy import consist_energy_account
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route

DURATION_S = 3.0


def _signal(brake) -> BrakeSignal:
    """A full service application at t = 0 with the vehicle's brake data."""
    return BrakeSignal.from_brake_spec(brake, [(0.0, 1.0)])


@pytest.mark.slow
def test_braking_speed_drop_and_work_balance_against_1d():
    spec = load_vehicle("c80")
    wagon = load_mbs_wagon("c80")
    route = load_route("level_tangent_10km")
    settings = track3d_from_table({"settle_s": 1.0, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    b = spec.brake
    shoe = ShoeBrake.from_brake_spec(b)
    consist = build_consist([ConsistVehicle(name="c80", wagon=wagon, length_m=spec.length_m)],
                            route, settings=settings, start_s_m=2000.0, speed_mps=60.0 / 3.6,
                            brakes=[(shoe, _signal(b))])
    account = consist_energy_account(consist)  # from the run's t = 0
    h = consist.run(DURATION_S, output_interval_s=0.05)
    balance = account.close()
    v3 = h["v1_speed_kmh"] / 3.6
    # 1-D: the same wagon without running resistance, from the 3-D speed at t = 0
    free = dataclasses.replace(spec, resistance_a_n=0.0, resistance_b_ns_per_m=0.0,
                               resistance_c_ns2_per_m2=0.0, curve_resistance_k_n_m=0.0)
    model = TrainModel(vehicles=(free,), connections=np.zeros((0, cp.N_PARAMS)),
                       profile=level_straight_profile())
    res = solve(model, [ControlEvent(time_s=0.0, brake=1.0)], duration_s=DURATION_S,
                start_position_m=0.0, start_speed_mps=float(v3[0]), output_interval_s=0.05)
    v1 = np.asarray(res.speed_mps)[:, 0]
    spin = sum(ws.radius_m ** -2 * wagon.wheelset.spin_inertia_kgm2
               for ws in consist.wagons[0].wheelsets)
    scale = spec.mass_kg / (spec.mass_kg + spin)
    drop_1d = (v1[0] - v1[-1]) * scale
    drop_3d = v3[0] - v3[-1]
    assert drop_1d > 0.2  # the brake works: over 0.2 m/s lost in 3 s
    # 2 %: the 3-D speed is the car body's, which pitches and surges on its suspension when
    # the brake comes on (the body's longitudinal sway against the centre plates: a few
    # mm/s at 0.05 s sampling), plus the creep losses of the braked wheels (the creepage that
    # carries 44 kN is about 1e-4: 1e-4 of the braking power)
    assert drop_3d == pytest.approx(drop_1d, rel=2e-2)
    # speed within 1 % throughout
    assert np.allclose(v3, v1[0] - (v1[0] - v1) * scale, rtol=1e-2)
    # work balance (trainsim3d.mbs.energy): the kinetic energy removed (every body's
    # translation and rotation, from the model's state at the run's start and end) against
    # the work absorbed by every element (shoes, contacts' creep, wedges, centre plates, side
    # bearings, springs: force x relative velocity per step) and the potential energy gained.
    # Measured: residual 67 J of the 430 kJ removed over the 3 s (0.016 %; 0.049 % over the
    # first second); what stays is the integrator's own damping (generalized-alpha, spectral
    # radius 0.8) and the trapezoid's error. 1 % is the bound
    assert balance.unaccounted == ()
    assert balance.kinetic_removed_j > 0.0
    assert abs(balance.closure) < 1e-2
    # the shoes' own count of their work (their laws, per step) agrees with the account's
    # reading of the same elements (Exudyn's outputs) within 0.5 % (measured 0.09 %: the own
    # count stops one step short)
    shoes = sum(s.work_j for s in consist.brake_shoes)
    assert shoes == pytest.approx(balance.work_j["brake shoes"], rel=5e-3)
    # and the old, hand-made balance (shoes plus the creep losses from the contact outputs,
    # -(F_x xi_x + F_y xi_y) V per wheel) still closes within 1.5 %: measured 0.990
    keys = [k[:-len("_creep_x")] for k in h if k.endswith("_creep_x")]
    power = v3 * sum(-(h[f"{k}_creep_fx_kN"] * h[f"{k}_creep_x"]
                       + h[f"{k}_creep_fy_kN"] * h[f"{k}_creep_y"]) * 1e3 for k in keys)
    creep = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(h["time_s"])))
    assert shoes + creep == pytest.approx(balance.kinetic_removed_j, rel=1.5e-2)


def _one_d(spec, *, extra_mass_kg: float, v0_mps: float, duration_s: float,
           emergency: bool = False):
    """The 1-D vehicle alone, without running resistance, given the 3-D wheelsets' (and
    rotors') spin as mass ``sum I / r^2`` (its block force does not depend on the mass on
    level track): speeds and positions every 0.05 s."""
    free = dataclasses.replace(spec, mass_kg=spec.mass_kg + extra_mass_kg, resistance_a_n=0.0,
                               resistance_b_ns_per_m=0.0, resistance_c_ns2_per_m2=0.0,
                               curve_resistance_k_n_m=0.0)
    model = TrainModel(vehicles=(free,), connections=np.zeros((0, cp.N_PARAMS)),
                       profile=level_straight_profile())
    res = solve(model, [ControlEvent(time_s=0.0, brake=1.0, emergency=emergency)],
                duration_s=duration_s, start_position_m=0.0, start_speed_mps=v0_mps,
                output_interval_s=0.05)
    x = np.asarray(res.position_m)[:, 0]
    return np.asarray(res.speed_mps)[:, 0], x - x[0]


@pytest.mark.slow
def test_braking_to_standstill_stopping_distance_against_1d():
    """Emergency application from 20 km/h to standstill (13.6 s) and 1.4 s at rest; about
    20 s of CPU. The emergency signal of the 1-D engine: the C80's emergency fill time (8 s)
    and cylinder level (1.17)."""
    spec = load_vehicle("c80")
    wagon = load_mbs_wagon("c80")
    settings = track3d_from_table({"settle_s": 1.0, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    b = spec.brake
    shoe = ShoeBrake.from_brake_spec(b)
    signal = BrakeSignal.from_brake_spec(b, [(0.0, 1.0)], emergency=True)
    consist = build_consist([ConsistVehicle(name="c80", wagon=wagon, length_m=spec.length_m)],
                            load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=20.0 / 3.6, brakes=[(shoe, signal)])
    h = consist.run(15.0, output_interval_s=0.05)
    v3 = h["v1_speed_kmh"] / 3.6
    x3 = h["distance_m"] - h["distance_m"][0]
    spin = sum(wagon.wheelset.spin_inertia_kgm2 / ws.radius_m ** 2
               for ws in consist.wagons[0].wheelsets)
    v1, x1 = _one_d(spec, extra_mass_kg=spin, v0_mps=float(v3[0]), duration_s=15.0,
                    emergency=True)
    assert v1[-1] == 0.0 and x1[-1] > 40.0  # the 1-D wagon stopped, after 43.45 m
    # stopping distance within 2 % (the bound). Measured 43.4635 m against 43.4529 m
    # (+0.024 %): the two models brake with the same law, the 3-D one also loses the creep
    # and suspension work (below 1 % of the energy, test above)
    assert x3[-1] == pytest.approx(x1[-1], rel=2e-2)
    # speed within 1 % of the start speed throughout (measured at most 0.8 %, 46 mm/s, just
    # after the stop: the 1-D wagon halts at once; the 3-D wheels stop and the body rocks on
    # its suspension)
    assert np.max(np.abs(v3 - v1)) < 1e-2 * v3[0]
    # at standstill without creeping. Measured over the last second: the wheelsets (the
    # distance is their mean position) move within 1.03 mm (0.68 mm in the last half
    # second), the mean position of the second half differs from the first by 0.1 mm; the
    # body rocks on its suspension at about 2 Hz, its speed decaying from 45 to 16 mm/s. (The
    # shoes' and the creep law's regularised friction hold the wheels like stiff viscous
    # dampers, not by static friction: the wheelsets follow the body's rocking a little.)
    t = h["time_s"]
    first, last = (t >= 14.0) & (t < 14.5), t >= 14.5
    assert np.ptp(x3[t >= 14.0]) < 2e-3
    assert abs(x3[last].mean() - x3[first].mean()) < 5e-4  # no drift
    assert np.max(np.abs(v3[first])) < 0.05
    assert np.max(np.abs(v3[last])) < 0.03  # and the rocking decays


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hxd1"])
def test_locomotive_braking_against_1d(name):
    """An HXD1 under a full service application from 60 km/h for 3 s: the brake shoes of
    the 3-D locomotive (its [brake] data: 16 blocks of 25 kN, cast-iron friction on block
    force and speed, 8 s exponential fill) against the 1-D engine's locomotive. About 20 s of
    CPU. The spin of wheelsets and rotors (1 272 kg m^2 per axle, as the traction test)
    is given to the 1-D locomotive as mass: 8 x 1272 / 0.625^2 = 26.05 t."""
    from trainsim3d.params.mbs_vehicle import load_mbs_vehicle

    spec = load_vehicle(name)
    loco = load_mbs_vehicle(name)
    settings = track3d_from_table({"settle_s": 0.5, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    b = spec.brake
    shoe = ShoeBrake.from_brake_spec(b)
    consist = build_consist([ConsistVehicle(name=name, wagon=loco, length_m=spec.length_m)],
                            load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=60.0 / 3.6, brakes=[(shoe, _signal(b))])
    account = consist_energy_account(consist)
    h = consist.run(DURATION_S, output_interval_s=0.05)
    balance = account.close()
    v3 = h["v1_speed_kmh"] / 3.6
    spin = len(consist.wagons[0].wheelsets) * loco.wheelset.spin_inertia_kgm2 \
        / loco.wheelset.radius_m ** 2
    v1, _ = _one_d(spec, extra_mass_kg=spin, v0_mps=float(v3[0]), duration_s=DURATION_S)
    drop_1d, drop_3d = v1[0] - v1[-1], v3[0] - v3[-1]
    assert drop_1d > 0.25  # the brake works: 0.31 m/s lost in 3 s
    # measured: 0.31368 m/s in 3-D against 0.31403 (-0.11 %); 2 % as the wagon's test above
    # (the body's surge on its secondary springs when the brake comes on, the creep losses)
    assert drop_3d == pytest.approx(drop_1d, rel=2e-2)
    assert np.allclose(v3, v1, rtol=1e-2)
    # every wheelset brakes with the 1-D engine's block law: per shoe F = phi(N, V) N with
    # phi the cast-iron law of forces.brakes on the block force (kN) and the speed (km/h),
    # and the moment about the axle (F_left + F_right) r (PASSENGER_BRAKING eq. 12). 0.5 %:
    # the friction reads the wheel's rim speed, the test the body's, and the share of 2 N0
    # between a beam's shoes moves with the wheelset's yaw
    from trainsim3d.forces.brakes import BLOCK_FRICTION_LAWS, block_friction

    law = BLOCK_FRICTION_LAWS[b.block_friction]
    for w in range(1, 9):
        p = f"v1_ws{w}"
        forces = 0.0
        for side in ("left", "right"):
            normal = h[f"{p}_{side}_shoe_N_kN"][-1]
            friction = h[f"{p}_{side}_shoe_F_kN"][-1]
            phi = float(block_friction(law, normal, 3.6 * v3[-1], b.block_friction_constant))
            assert normal > 5.0 and friction == pytest.approx(phi * normal, rel=5e-3)
            forces += friction
        assert h[f"{p}_brake_moment_kNm"][-1] == pytest.approx(
            forces * loco.wheelset.radius_m, rel=5e-3)
    # energy: residual measured 0.012 % of the 1.17 MJ removed; 1 % the bound
    assert balance.unaccounted == ()
    assert abs(balance.closure) < 1e-2


@pytest.mark.slow
def test_coupled_wagons_braking_work_balance():
    """Three loaded C80 on 3-D couplers (the 1-D engine's draft-gear rows), the lead wagon in
    emergency from 60 km/h and the two behind unbraked: they run in on it through the slack
    (compressive impacts of 20-50 kN). About 25 s of CPU for 2 s. The energy account closes
    within 1 % of the kinetic energy removed (the issue's bound; measured residual 114 J of
    513 kJ, 0.022 %): the couplers' work (measured 24 J: the run-in is slow, the draft gears
    take small strokes) joins the shoes' (512 kJ), the contacts' (1.5 kJ) and the
    suspension's (0.3 kJ)."""
    from trainsim3d.longitudinal.model import connection_params

    spec = load_vehicle("c80")
    wagon = load_mbs_wagon("c80")
    settings = track3d_from_table({"settle_s": 1.0, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    b = spec.brake
    shoe = ShoeBrake.from_brake_spec(b)
    signal = BrakeSignal.from_brake_spec(b, [(0.0, 1.0)], emergency=True)
    consist = build_consist(
        [ConsistVehicle(name="c80", wagon=wagon, length_m=spec.length_m)] * 3,
        load_route("level_tangent_10km"), settings=settings, start_s_m=2000.0,
        speed_mps=60.0 / 3.6, couplers=[connection_params(spec, spec)] * 2,
        brakes=[(shoe, signal), None, None])
    account = consist_energy_account(consist)
    h = consist.run(2.0, output_interval_s=0.05)
    balance = account.close()
    assert balance.unaccounted == ()
    # the couplers worked: the rear wagons ran in on the braked lead one
    assert min(h["c1_force_kN"].min(), h["c2_force_kN"].min()) < -15.0
    assert balance.work_j["couplers"] > 0.0  # draft gears and tail friction dissipate
    assert balance.kinetic_removed_j > 4e5
    assert abs(balance.closure) < 1e-2
    # the shoes' own count agrees with the account's reading of their elements (0.5 %)
    assert sum(s.work_j for s in consist.brake_shoes) == pytest.approx(
        balance.work_j["brake shoes"], rel=5e-3)
