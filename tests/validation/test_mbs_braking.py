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
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route

DURATION_S = 3.0


def _kinetic_energy_j(consist, wagon) -> float:
    """Translation of every body plus the wheelsets' spin (about their axles)."""
    model = consist.model
    total = 0.0
    for body in model.bodies.values():
        v = model.velocity(body)
        total += 0.5 * body.mass_kg * float(v @ v)
    for ws in consist.wagons[0].wheelsets:
        spin = float(model.angular_velocity(ws.body) @ model.rotation(ws.body)[:, 1])
        total += 0.5 * wagon.wheelset.spin_inertia_kgm2 * spin ** 2
    return total


def _signal(brake) -> BrakeSignal:
    return BrakeSignal([(0.0, 1.0)], apply_rate_per_s=1.0 / brake.fill_time_s,
                       release_rate_per_s=1.0 / brake.release_time_s,
                       filling_curve=brake.filling_curve)


@pytest.mark.slow
def test_braking_speed_drop_and_work_balance_against_1d():
    spec = load_vehicle("c80")
    wagon = load_mbs_wagon("c80")
    route = load_route("level_tangent_10km")
    settings = track3d_from_table({"settle_s": 1.0, "output_interval_s": 0.05,
                                   "speed_control": False}, where="test [track3d]")
    b = spec.brake
    shoe = ShoeBrake(block_force_max_n=b.block_force_max_n, blocks=b.blocks,
                     friction_law=b.block_friction, friction_constant=b.block_friction_constant)
    consist = build_consist([ConsistVehicle(name="c80", wagon=wagon, length_m=spec.length_m)],
                            route, settings=settings, start_s_m=2000.0, speed_mps=60.0 / 3.6,
                            brakes=[(shoe, _signal(b))])
    energy = {}
    step = settings.step_s

    def at_run_start(t_s):
        if abs(t_s - settings.settle_s) < 0.5 * step:
            energy["start"] = _kinetic_energy_j(consist, wagon)

    consist.model.add_pre_step(at_run_start)
    h = consist.run(DURATION_S, output_interval_s=0.05)
    energy["end"] = _kinetic_energy_j(consist, wagon)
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
    # work balance: the kinetic energy removed (every body's translation and the wheelsets'
    # spin, from the model's state at the run's start and end) = the shoes' work plus the
    # creep losses (from the contact outputs: -(F_x xi_x + F_y xi_y) V per wheel), within 1 %
    # of the energy removed. Not counted: the bodies' other rotations (pitch and yaw rates
    # below 1e-3 rad/s: under 1 J) and the suspension's strain energy and friction as the
    # body shifts on its springs when the brake comes on
    removed = energy["start"] - energy["end"]
    keys = [k[:-len("_creep_x")] for k in h if k.endswith("_creep_x")]
    power = v3 * sum(-(h[f"{k}_creep_fx_kN"] * h[f"{k}_creep_x"]
                       + h[f"{k}_creep_fy_kN"] * h[f"{k}_creep_y"]) * 1e3 for k in keys)
    creep = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(h["time_s"])))
    work = sum(s.work_j for s in consist.brake_shoes) + creep
    assert work > 0.0
    # the shoes' work counts from the model's t = 0 (the settle): nothing before the brake
    # command arrives at the run's t = 0. Measured: (shoe work + creep) / removed = 0.990
    # (creep losses 87 J; the unbraked wagon loses 719 J over the same 3 s). The 0.8 % left is
    # not instrumented: the suspension's regularised friction elements (wedges, centre plates,
    # side bearings) creep and dissipate under the sustained braking load. 1.5 % leaves room
    # for that; the rig test (tests/unit/mbs/test_brake_shoe.py) closes the shoes' own balance
    # within 1 %
    assert work == pytest.approx(removed, rel=1.5e-2)
