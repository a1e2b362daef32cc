"""Stepping API (``trainsim3d.longitudinal.stepping``): equal to the batch solve bit for bit,
idempotent until committed, and external forces / prescribed motion against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import BrakeSpec, BrakeSystem, linear_slack_row
from trainsim3d.longitudinal.profile import profile_from_breakpoints
from trainsim3d.longitudinal.solver import solve
from trainsim3d.longitudinal.stepping import TrainStepper, coupler_load_n

from .trains import constant_force, train, vehicle


def _slack_brake_train():
    """Locomotive + 5 wagons, 20 mm slack with damping, pneumatic brakes (signal delay along
    the train), a grade change and a curve: every branch of the kernel the batch solve uses
    (slack impacts, brake filling and release, traction, stick at standstill)."""
    row = linear_slack_row(stiffness_n_per_m=30e6, damping_ns_per_m=2e5, slack_m=0.02)
    brake = BrakeSpec(max_force_n=60e3, fill_time_s=4.0, release_time_s=6.0)
    loco = vehicle("loco", mass_kg=120e3, coupler_row=row, a_n=1500.0, b_ns_per_m=40.0,
                   traction=constant_force(250e3, dynamic_brake_n=100e3), brake=brake,
                   curve_k_n_m=0.6 * 120e3 * 9.81)
    wagons = [vehicle(f"w{i}", mass_kg=80e3 + 5e3 * i, coupler_row=row, a_n=900.0,
                      b_ns_per_m=20.0, brake=brake, curve_k_n_m=0.6 * 80e3 * 9.81)
              for i in range(5)]
    profile = profile_from_breakpoints([-1e4, 300.0, 300.0, 2e4], [0.0, 0.0, -0.008, -0.008],
                                       [0.0, 0.0, 1 / 400.0, 1 / 400.0])
    model = train([loco] + wagons, profile=profile,
                  brakes=BrakeSystem(system="pneumatic", service_speed_mps=150.0,
                                     emergency_speed_mps=280.0))
    controls = [ControlEvent(time_s=0.0, notches={1: 1}),
                ControlEvent(position_m=350.0, notches={1: -1}, label="dynamic brake at 350 m"),
                ControlEvent(time_s=12.0, brake=1.0),
                ControlEvent(time_s=20.0, brake=0.0, notches={1: 0}),
                ControlEvent(time_s=24.0, brake=1.0, emergency=True)]
    return model, controls


def test_stepping_equals_the_batch_solve_bit_for_bit():
    model, controls = _slack_brake_train()
    dt = 2e-3
    batch = solve(model, controls, duration_s=40.0, start_position_m=200.0,
                  start_speed_mps=5.0, dt_s=dt, output_interval_s=0.1)
    stepper = TrainStepper(model, controls, start_position_m=200.0, start_speed_mps=5.0,
                           dt_s=dt)
    per_sample = int(round(0.1 / dt))
    for j in range(1, batch.t_s.size):
        for _ in range(per_sample):
            stepper.step()
            stepper.commit()
        state = stepper.state
        # the same kernel on the same numbers: no tolerance
        assert np.array_equal(state.x, batch.position_m[j]), j
        assert np.array_equal(state.v, batch.speed_mps[j]), j
        assert np.array_equal(state.coupler_force_n, batch.coupler_force_n[j]), j
        assert np.array_equal(state.brake_fraction, batch.brake_fraction[j]), j
        assert np.array_equal(state.air_brake_n, batch.air_brake_n[j]), j
        assert state.t_s == batch.t_s[j]
    assert np.array_equal(stepper.state.extremes, batch.extremes)
    # the run exercised what it should: slack impacts, brakes, a stop
    assert np.abs(batch.coupler_force_n).max() > 100e3
    assert batch.brake_fraction.max() > 0.9
    assert batch.speed_mps[-1].max() == 0.0


def test_step_is_idempotent_until_committed():
    model, controls = _slack_brake_train()
    stepper = TrainStepper(model, controls, start_position_m=200.0, start_speed_mps=5.0,
                           dt_s=2e-3)
    for _ in range(700):
        stepper.step()
        stepper.commit()
    before = stepper.state.buffer.copy()
    first = stepper.step(external_force_n=np.full(6, 5e3)).copy()
    again = stepper.step(external_force_n=np.full(6, 5e3)).copy()
    assert np.array_equal(first, again)
    assert np.array_equal(stepper.state.buffer, before)  # the committed state did not move
    other = stepper.step().copy()  # asked again with other inputs: from the same state
    pending_x = stepper.pending.x.copy()
    stepper.commit()
    reference = TrainStepper(model, controls, start_position_m=200.0, start_speed_mps=5.0,
                             dt_s=2e-3)
    for _ in range(701):
        reference.step()
        reference.commit()
    assert np.array_equal(reference.state.x, pending_x)
    assert np.array_equal(reference.state.coupler_force_n, other)
    with pytest.raises(InputError, match="commit without a step"):
        stepper.commit()


def test_two_masses_pulled_by_an_external_force_momentum_balance():
    # two free wagons (no resistance, level track) joined by a stiff spring, an external force
    # F on the rear one: the centre of mass accelerates at F / (m1 + m2) exactly (the coupler
    # is internal), so after N steps of symplectic Euler the total momentum is N dt F to
    # rounding, and the coupler force oscillates about the closed-form mean F m1 / (m1 + m2)
    m1, m2, f = 60e3, 90e3, 30e3
    row = linear_slack_row(stiffness_n_per_m=20e6, damping_ns_per_m=0.0, slack_m=0.0)
    model = train([vehicle("front", mass_kg=m1, coupler_row=row),
                   vehicle("rear", mass_kg=m2, coupler_row=row)])
    dt = 1e-4
    stepper = TrainStepper(model, (), start_position_m=0.0, start_speed_mps=0.0, dt_s=dt)
    push = np.array([0.0, f])
    forces = []
    n_steps = 20000
    for _ in range(n_steps):
        forces.append(stepper.step(external_force_n=push)[0])
        stepper.commit()
    momentum = m1 * stepper.state.v[0] + m2 * stepper.state.v[1]
    # the coupler terms cancel in every step, so the sum is F N dt up to N roundings of ~1e-16
    assert momentum == pytest.approx(f * n_steps * dt, rel=1e-9)
    # compression (the rear pushes the front): mean over whole oscillations, within the
    # first-order error of the scheme at omega dt = 0.0019 (far below 1 %)
    omega = math.sqrt(20e6 * (m1 + m2) / (m1 * m2))
    period_steps = int(round(2 * math.pi / omega / dt))
    cycles = (n_steps // period_steps) * period_steps
    assert np.mean(forces[:cycles]) == pytest.approx(-f * m1 / (m1 + m2), rel=0.01)


def test_coupler_load_spreads_a_coupler_force_onto_its_vehicles():
    out = coupler_load_n(4, 1, 2e3)
    assert np.array_equal(out, [0.0, -2e3, 2e3, 0.0])
    assert out.sum() == 0.0
    with pytest.raises(InputError, match="couplers 0..2"):
        coupler_load_n(4, 3, 1.0)


def test_prescribed_vehicle_drives_the_rest_of_the_train():
    # the lead vehicle's motion is prescribed at a constant speed; the follower, coupled by a
    # damped spring, ends at the same speed and at the static gap of its own resistance:
    # k e = A (spring force balances the running resistance), e = A / k
    a_n, k = 2e3, 10e6
    row = linear_slack_row(stiffness_n_per_m=k, damping_ns_per_m=4e5, slack_m=0.0)
    model = train([vehicle("lead", mass_kg=100e3, coupler_row=row),
                   vehicle("follower", mass_kg=80e3, coupler_row=row, a_n=a_n)])
    dt = 1e-3
    stepper = TrainStepper(model, (), start_position_m=0.0, start_speed_mps=5.0, dt_s=dt)
    x_lead = 0.0
    for _ in range(20000):
        x_lead += 5.0 * dt
        stepper.step(prescribed={0: (x_lead, 5.0)})
        stepper.commit()
    state = stepper.state
    assert state.x[0] == x_lead and state.v[0] == 5.0
    assert state.v[1] == pytest.approx(5.0, abs=1e-6)
    # the coupler carries the follower's resistance: tension A (damping term gone at the
    # common speed), to the decay of the transient, exp(-20 s / 0.4 s) ~ 0
    assert state.coupler_force_n[0] == pytest.approx(a_n, rel=1e-4)
    with pytest.raises(InputError, match="prescribed vehicle 5"):
        stepper.step(prescribed={5: (0.0, 0.0)})


def test_flat_constants_hold_the_packed_arrays_element_for_element():
    """The stepping entry reads the train's constants from two flat arrays: every piece, cut
    out by the layout table, must equal its packed array exactly (same shape, same bits), and
    the hints must be views into the flat arrays (the kernel updates them in place)."""
    from trainsim3d.longitudinal import kernel as kn
    from trainsim3d.longitudinal.state import flatten_train, new_hints, pack_train

    model, _ = _slack_brake_train()
    packed = pack_train(model, dt_s=2e-3)
    hint_i, bound_ref = new_hints(packed)
    flat = flatten_train(packed, (hint_i, bound_ref))
    pieces = {kn.FL_VF: packed.vf, kn.FL_TAB_V: packed.tab_v, kn.FL_TAB_F: packed.tab_f,
              kn.FL_DB_TAB_V: packed.db_tab_v, kn.FL_DB_TAB_F: packed.db_tab_f,
              kn.FL_ADH: packed.adhesion, kn.FL_FAULTS: packed.faults,
              kn.FL_PROF: packed.profile, kn.FL_SEG_TAB: packed.seg_tab,
              kn.FL_CHAIN_SETS: packed.chain_sets, kn.FL_COUPLERS: packed.couplers,
              kn.FL_BOUND_REF: bound_ref, kn.FL_VI: packed.vi,
              kn.FL_CHAIN_KIND: packed.chain_kind, kn.FL_HINTS: hint_i}
    for k, array in pieces.items():
        source = flat.cst_i if k >= kn.FL_VI else flat.cst_f
        offset = flat.layout[k, 0]
        piece = source[offset:offset + array.size].reshape(array.shape)
        assert piece.dtype == array.dtype and np.array_equal(piece, array), k
    scalars = flat.cst_f[flat.layout[kn.FL_SCALARS, 0]:][:kn.N_SC]
    assert scalars[kn.SC_DT] == packed.dt_s
    assert scalars[kn.SC_BRAKE_REG] == model.brakes.speed_regularisation_mps
    assert np.shares_memory(flat.hints, flat.cst_i)
    assert np.shares_memory(flat.bound_ref, flat.cst_f)


def test_a_step_asked_twice_where_commands_apply_equals_the_batch_solve():
    """Steps recomputed before their commit (as a co-simulation's corrector does) exactly
    where driving commands apply (a placed one at 350 m, timed ones at 12, 20 and 24 s): the
    committed state keeps its own controls, so the result is still the batch solve's."""
    model, controls = _slack_brake_train()
    dt = 2e-3
    batch = solve(model, controls, duration_s=30.0, start_position_m=200.0,
                  start_speed_mps=5.0, dt_s=dt, output_interval_s=0.1)
    stepper = TrainStepper(model, controls, start_position_m=200.0, start_speed_mps=5.0,
                           dt_s=dt)
    per_sample = int(round(0.1 / dt))
    asked_twice = 0
    for j in range(1, batch.t_s.size):
        for _ in range(per_sample):
            before = stepper.state.controls
            stepper.step(external_force_n=np.full(6, 1e4))  # a guess, then the real step
            if stepper.pending.controls is not before:  # a command applied in this step
                asked_twice += 1
                stepper.step(prescribed={0: (0.0, 0.0)})
            stepper.step()
            stepper.commit()
        assert np.array_equal(stepper.state.x, batch.position_m[j]), j
        assert np.array_equal(stepper.state.coupler_force_n, batch.coupler_force_n[j]), j
        assert np.array_equal(stepper.state.brake_fraction, batch.brake_fraction[j]), j
    assert asked_twice >= 4  # the placed command and the three timed ones
    assert np.array_equal(stepper.state.extremes, batch.extremes)


def test_stepper_state_is_the_committed_row_and_cannot_be_replaced():
    model, controls = _slack_brake_train()
    stepper = TrainStepper(model, controls, start_position_m=200.0, start_speed_mps=5.0,
                           dt_s=2e-3)
    first = stepper.state
    stepper.step()
    assert stepper.pending is not first and stepper.state is first
    assert stepper.commit() is stepper.state is not first
    with pytest.raises(AttributeError):
        stepper.state = first
