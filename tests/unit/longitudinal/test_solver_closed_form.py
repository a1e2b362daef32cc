"""The 1-D solver against closed forms, a conservation law and its own step halving.

Scheme: symplectic Euler (kernel module docstring), first order. Each tolerance is derived
from that in the comment of its test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from trainsim3d.errors import InputError, SolverError
from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import BrakeSpec, BrakeSystem, linear_slack_row
from trainsim3d.longitudinal.profile import level_straight_profile, profile_from_breakpoints
from trainsim3d.longitudinal.solver import solve, stable_step_s
from trainsim3d.units import G_MPS2

from .trains import constant_force, gaps_m, train, vehicle

GO = [ControlEvent(time_s=0.0, notches={1: 1})]


# ---- (a) one vehicle, constant force, R = A + B v -------------------------------------------

@pytest.mark.parametrize("dt", [5e-3, 2.5e-3])
def test_single_vehicle_exponential_approach(dt):
    m, f, a, b, v0 = 100e3, 100e3, 2e3, 2e3, 5.0
    model = train([vehicle("loco", mass_kg=m, a_n=a, b_ns_per_m=b, traction=constant_force(f))])
    res = solve(model, GO, duration_s=150.0, start_position_m=0.0, start_speed_mps=v0,
                dt_s=dt, output_interval_s=0.5)
    v_inf, lam = (f - a) / b, b / m  # 49 m/s, 0.02 1/s
    exact = v_inf + (v0 - v_inf) * np.exp(-lam * res.t_s)
    err = np.abs(res.speed_mps[:, 0] - exact)
    # explicit Euler on v' = -lam (v - v_inf): global error (dt/2) lam^2 t e^{-lam t} |v0 - v_inf|
    # to first order, largest at t = 1/lam: (dt/2) (lam/e) |v0 - v_inf| (8.1e-4 m/s at 5 ms)
    bound = 0.5 * dt * lam / math.e * abs(v0 - v_inf)
    assert err.max() <= 1.05 * bound
    assert err.max() >= 0.8 * bound  # and it is the first-order error, not something smaller
    # distance: integral of the exact speed, to the same relative order
    x_exact = v_inf * res.t_s[-1] + (v0 - v_inf) * (1 - math.exp(-lam * res.t_s[-1])) / lam
    assert res.position_m[-1, 0] == pytest.approx(x_exact, rel=1e-4)


# ---- (b) two masses, linear coupler, force step ----------------------------------------------

def test_two_mass_oscillation_frequency_and_mean_force():
    m1, m2, k, f = 100e3, 50e3, 40e6, 100e3
    row = linear_slack_row(stiffness_n_per_m=k, damping_ns_per_m=0.0, slack_m=0.0)
    model = train([vehicle("loco", mass_kg=m1, coupler_row=row, traction=constant_force(f)),
                   vehicle("wagon", mass_kg=m2, coupler_row=row)])
    dt = 1e-4
    res = solve(model, GO, duration_s=3.0, start_position_m=0.0, start_speed_mps=10.0,
                dt_s=dt, output_interval_s=1e-3)
    force = res.coupler_force_n[:, 0]
    omega = math.sqrt(k * (m1 + m2) / (m1 * m2))  # 34.64 rad/s, period 0.181 s
    mean = f * m2 / (m1 + m2)  # 33.3 kN
    # exact response: mean (1 - cos(omega t)); zero crossings of force - mean every half period
    s = force - mean
    idx = np.flatnonzero(np.sign(s[1:]) != np.sign(s[:-1]))
    t = res.t_s
    crossings = t[idx] - s[idx] * (t[idx + 1] - t[idx]) / (s[idx + 1] - s[idx])
    period = 2.0 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    # symplectic Euler shifts omega by (omega dt)^2/24 ~ 5e-7; linear interpolation of crossings
    # sampled every 1 ms (0.035 rad) errs by < 1e-4 of a period, averaged over 32 half periods
    assert 2 * math.pi / period == pytest.approx(omega, rel=2e-4)
    # mean over whole periods and the peak 2 * mean (undamped: 1 - cos reaches 2)
    whole = t <= crossings[0] + (len(crossings) - 1) // 2 * 2 * math.pi / omega
    span = (t >= crossings[0]) & whole
    assert force[span].mean() == pytest.approx(mean, rel=5e-3)  # 1-ms sampling of a cosine
    assert force.max() == pytest.approx(2 * mean, rel=2e-3)
    # never compressed (beyond a start-up rounding of O(dt^2): < 1e-5 of the mean)
    assert force.min() >= -1e-5 * mean


# ---- (c) energy balance of a whole train ------------------------------------------------------

def energy_train(damping):
    loco_row = linear_slack_row(stiffness_n_per_m=1e8, damping_ns_per_m=damping * 1e8,
                                slack_m=0.04)
    wagon_row = linear_slack_row(stiffness_n_per_m=40e6, damping_ns_per_m=damping * 40e6,
                                 slack_m=0.0775)
    loco = dict(mass_kg=126e3, length_m=20.47, a_n=966.0, b_ns_per_m=13.6, c_ns2_per_m2=0.0,
                curve_k_n_m=0.6 * 126e3 * G_MPS2, coupler_row=loco_row,
                brake=BrakeSpec(max_force_n=80e3, fill_time_s=5.0, release_time_s=5.0))
    vehicles = [vehicle(f"L{i}", traction=constant_force(380e3, dynamic_brake_n=230e3), **loco)
                for i in range(3)]
    vehicles += [vehicle(f"W{i}", mass_kg=101e3, length_m=12.07, a_n=643.0, b_ns_per_m=10.9,
                         c_ns2_per_m2=1.5, curve_k_n_m=0.6 * 101e3 * G_MPS2,
                         coupler_row=wagon_row,
                         brake=BrakeSpec(max_force_n=100e3, fill_time_s=5.0,
                                         release_time_s=5.0)) for i in range(57)]
    s = [0, 2000, 2500, 4000, 4600, 6000, 7000, 20000]
    sin_g = [0, 0, 0.008, 0.008, -0.01, -0.01, 0.0, 0.0]
    curv = [0, 0, 1 / 600, 1 / 600, 0, 1 / 1000, 1 / 1000, 0]
    profile = profile_from_breakpoints(s, sin_g, curv)
    return train(vehicles, profile, brakes=BrakeSystem("pneumatic", service_speed_mps=150.0,
                                                       emergency_speed_mps=280.0))


ENERGY_CONTROLS = [ControlEvent(time_s=0.0, notches={1: 1}),
                   ControlEvent(time_s=150.0, notches={1: 0}),
                   ControlEvent(time_s=170.0, notches={1: -1}),
                   ControlEvent(time_s=260.0, notches={1: 0}, brake=0.6),
                   ControlEvent(time_s=330.0, brake=0.0)]


@pytest.mark.parametrize("damping", [0.0, 0.01])
def test_energy_balance_of_whole_train(damping):
    model = energy_train(damping)
    res = solve(model, ENERGY_CONTROLS, duration_s=360.0, start_position_m=900.0,
                start_speed_mps=8.0)
    m = res.masses_kg
    ke = 0.5 * np.sum(m * res.speed_mps[-1] ** 2) - 0.5 * np.sum(m * res.speed_mps[0] ** 2)
    pe = G_MPS2 * np.sum(m * (model.profile.elevation_m(res.position_m[-1])
                              - model.profile.elevation_m(res.position_m[0])))
    k = model.connections[:, cp.P_K]
    slack = model.connections[:, cp.P_SLACK]
    elastic = float(np.sum(cp.linear_slack_energy_j(gaps_m(model, res.position_m[-1]),
                                                    stiffness_n_per_m=k, slack_m=slack)))
    e = res.energy_j
    external = (e["traction"] + e["dynamic_brake"] + e["air_brake"] + e["running_resistance"]
                + e["curve_resistance"])
    # coupler work on the vehicles = -(change of elastic energy) - dissipation
    dissipation = -e["couplers"] - elastic
    # every phase really happened (the test is not vacuous)
    assert e["traction"] > 1e8 and e["dynamic_brake"] < -1e7 and e["air_brake"] < -1e7
    assert abs(pe) > 1e7 and e["curve_resistance"] < -1e6
    residual = ke + pe + elastic + dissipation - external
    # symplectic Euler books the work F dt v_new while the kinetic energy changes by
    # F dt (v + v_new)/2: an O(dt) mismatch, ~1e-4 of the turnover at dt ~ 3 ms; 0.5 % of the
    # traction work is the required bound
    assert abs(residual) <= 5e-3 * e["traction"]
    if damping == 0.0:
        # undamped: the couplers only store energy (slack impacts are elastic)
        assert abs(dissipation) <= 5e-3 * e["traction"]
        # and the balance holds without the kernel's coupler account at all
        assert abs(ke + pe + elastic - external) <= 5e-3 * e["traction"]
    else:
        assert dissipation > 0.0


# ---- (d) stick at standstill ------------------------------------------------------------------

def parked(grade, brake_n):
    vehicles = [vehicle(f"W{i}", mass_kg=80e3, a_n=700.0, coupler_row=linear_slack_row(
        stiffness_n_per_m=40e6, damping_ns_per_m=4e5, slack_m=0.05),
        brake=BrakeSpec(max_force_n=brake_n, fill_time_s=1e-9)) for i in range(5)]
    return train(vehicles, level_straight_profile(grade=grade))


def test_brakes_hold_train_on_grade_exactly_at_rest():
    # 12 permille: grade force 80 t * 9.81 * 0.012 = 9.4 kN < 20 kN brake + 0.7 kN resistance
    model = parked(0.012, 20e3)
    res = solve(model, [ControlEvent(time_s=0.0, brake=1.0)], duration_s=60.0,
                start_position_m=0.0, start_speed_mps=0.0)
    assert np.all(res.speed_mps == 0.0)
    assert np.all(res.position_m == res.position_m[0])
    assert np.all(res.coupler_force_n == 0.0)


def test_brakes_too_weak_train_rolls_back_at_analytic_acceleration():
    # 30 permille: grade force 23.5 kN > 10 kN brake + 0.7 kN: identical vehicles roll back
    # together at a = (-m g sin + F_brake + A) / m (resistances oppose the backward motion)
    grade = 0.03
    model = parked(grade, 10e3)
    res = solve(model, [ControlEvent(time_s=0.0, brake=1.0)], duration_s=30.0,
                start_position_m=0.0, start_speed_mps=0.0)
    sin_g = grade / math.sqrt(1 + grade * grade)
    acc = (-80e3 * G_MPS2 * sin_g + 10e3 + 700.0) / 80e3
    assert acc < 0
    # constant force: Euler is exact, v = a t to rounding
    np.testing.assert_allclose(res.speed_mps, np.broadcast_to(acc * res.t_s[:, None],
                                                             res.speed_mps.shape),
                               rtol=1e-9, atol=1e-12)
    assert np.all(res.coupler_force_n == 0.0)


# ---- (e) step halving -------------------------------------------------------------------------

def halving(model, controls, levels, **kw):
    dt = 1.0 / math.ceil(1.0 / stable_step_s(model))  # whole steps per 1 s output sample
    runs = [solve(model, controls, dt_s=dt / 2 ** j, output_interval_s=1.0, **kw)
            for j in range(levels)]
    return [(3.6 * np.abs(a.speed_mps - b.speed_mps).max(),
             np.abs(a.coupler_force_n - b.coupler_force_n).max() / 1e3)
            for a, b in zip(runs[:-1], runs[1:])], runs[-1]


def test_halving_the_step_without_slack_converges_first_order():
    model = energy_train(0.01)
    conn = model.connections.copy()
    conn[:, cp.P_SLACK] = 0.0
    model = dataclasses.replace(model, connections=conn)
    (dv1, df1), (dv2, df2) = halving(model, ENERGY_CONTROLS, 3, duration_s=360.0,
                                     start_position_m=900.0, start_speed_mps=8.0)[0]
    # measurement noise: 0.15 km/h and 4 kN (docs/measured-run-format.md). Speeds: a thirtieth of
    # it at the default step (measured 0.005 km/h), and halving again halves the change
    # (first order: ratio 2, accepted 1.6-2.5)
    assert dv1 < 0.005 * 1.2
    assert 1.6 < dv1 / dv2 < 2.5
    # coupler forces (peak 1.2 MN, dynamic-brake step of 690 kN at 170 s): 11 kN at the
    # default step, 3 kN at half of it; below the 4 kN noise only from dt/2 on
    assert df2 < 4.0 and df1 < 15.0 and df1 > df2


def _statistics_change(a, b):
    """Speed RMS difference (km/h) and median relative change of each coupler's peak and RMS
    force between two runs sampled at the same times."""
    dv = 3.6 * float(np.sqrt(np.mean((a.speed_mps - b.speed_mps) ** 2)))
    peak_a, peak_b = (np.abs(r.coupler_force_n).max(axis=0) for r in (a, b))
    rms_a, rms_b = (np.sqrt((r.coupler_force_n ** 2).mean(axis=0)) for r in (a, b))
    return (dv, float(np.median(np.abs(peak_a - peak_b) / peak_a)),
            float(np.median(np.abs(rms_a - rms_b) / rms_a)))


def test_slack_train_is_sensitive_to_its_initial_state():
    # Why step halving cannot converge pointwise with slack: the model itself (dead band,
    # damper engaging with a force step at contact) amplifies a 1e-9 m/s change of the start
    # speed into coupler-force differences of order 100 kN within 360 s: which gap closes
    # first in a run-in decides the impact sequence (grazing contacts of a non-smooth system).
    # This is a property of the equations, not of the integrator: same step, perturbed state.
    model = energy_train(0.01)
    dt = 1.0 / math.ceil(1.0 / stable_step_s(model))
    kw = dict(duration_s=360.0, start_position_m=900.0, output_interval_s=1.0, dt_s=dt)
    a = solve(model, ENERGY_CONTROLS, start_speed_mps=8.0, **kw)
    b = solve(model, ENERGY_CONTROLS, start_speed_mps=8.0 + 1e-9, **kw)
    assert np.abs(a.coupler_force_n - b.coupler_force_n).max() > 50e3
    # ... while the train's motion and the force statistics do not care
    dv, peak, rms = _statistics_change(a, b)
    assert dv < 0.05 and peak < 0.01 and rms < 0.01


def test_halving_the_step_with_slack_converges_in_statistics():
    # With slack the error control is on what an engineer reads off a run: speeds and each
    # coupler's peak and RMS force. Measured: speed RMS change 0.04 km/h (noise 0.15 km/h,
    # accepted below half of it), median peak-force change 0.05 % and RMS-force change 0.07 %
    # (accepted below 1 %) when the default step is halved.
    model = energy_train(0.01)
    dt = 1.0 / math.ceil(1.0 / stable_step_s(model))
    kw = dict(duration_s=360.0, start_position_m=900.0, output_interval_s=1.0,
              start_speed_mps=8.0)
    a = solve(model, ENERGY_CONTROLS, dt_s=dt, **kw)
    b = solve(model, ENERGY_CONTROLS, dt_s=dt / 2, **kw)
    dv, peak, rms = _statistics_change(a, b)
    assert dv < 0.075
    assert peak < 0.01 and rms < 0.01


# ---- (f) divergence and bad inputs ------------------------------------------------------------

def test_absurd_step_raises_solver_error_naming_the_time():
    model = energy_train(0.0)
    with pytest.raises(SolverError, match=r"diverged at t = \d+\.\d+ s"):
        solve(model, ENERGY_CONTROLS, duration_s=100.0, start_position_m=900.0,
              start_speed_mps=8.0, dt_s=0.5)


def test_bad_inputs_raise_input_error():
    with pytest.raises(InputError, match="mass_kg"):
        vehicle("bad", mass_kg=-1.0)
    model = parked(0.0, 1e3)
    for duration in (0.0, -5.0, math.nan):
        with pytest.raises(InputError, match="duration"):
            solve(model, (), duration_s=duration, start_position_m=0.0, start_speed_mps=0.0)
    with pytest.raises(InputError, match="start speed"):
        solve(model, (), duration_s=1.0, start_position_m=0.0, start_speed_mps=-1.0)
