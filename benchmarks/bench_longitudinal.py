"""Benchmark of the 1-D train engine against a plain NumPy implementation of the same equations.

Run as ``.venv/bin/python benchmarks/bench_longitudinal.py [--seconds 2000] [--numpy-seconds 20]``.

The train: 2 HXD-type twin-unit electric locomotives + 204 C80-type loaded wagons (206
vehicles), on a 60 km profile with +-6 permille grades and R 800 / 1200 m curves. Driving:
full traction, idle, dynamic brake, a service air-brake application, release and traction
again over 2000 s. Two coupler set-ups: ``mt2_friction`` draft gears on every wagon connection
(:func:`mt2_connection_row`) and ``linear_slack`` everywhere.

Printed per set-up: vehicles, simulated seconds, steps, wall seconds (including compilation
or cache loading and model building, i.e. a user's first call), wall seconds of a second call,
ns per vehicle-step (of the second call), and the same for :func:`numpy_reference_run`, run
for fewer simulated seconds (``--numpy-seconds``) and scaled linearly to the full duration
(its cost per step is constant), and the ratio.

:func:`numpy_reference_run` is the slow plain reference of the compiled kernel
(every fast path is tested against a slow
plain one): vectorised over vehicles with a Python loop over steps, written from
the equations (kernel module docstring, ``forces.couplers``), not by calling the compiled
code. ``tests/unit/longitudinal/test_kernel_reference.py`` checks both agree on a small case.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from trainsim3d.forces import couplers as cp
from trainsim3d.forces.resistance import tbt1407_to_abc
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import (BrakeSpec, BrakeSystem, TractionSpec, TrainModel,
                                           VehicleSpec, build_connections, linear_slack_row)
from trainsim3d.longitudinal.profile import profile_from_breakpoints
from trainsim3d.units import G_MPS2

# ---- the train ------------------------------------------------------------------------------

MT2_STROKE_PER_GEAR_M = 0.083
MT2_SLACK_M = 0.010  # MA_BAOSHEN: 10 mm coupler slack


def mt2_connection_row(*, slack_m: float = MT2_SLACK_M, stop_stiffness_n_per_m: float = 2e8
                       ) -> np.ndarray:
    """MT-2 row of a wagon-wagon connection: two MT-2 gears in series plus the knuckle slack.

    The two gears carry the same force, so the connection deflects twice as far as one gear:
    stroke 2 x 83 mm = 0.166 m, ~2.27 MN at full stroke. Loading branch (eq. 9, preload
    removed): a stiffening piecewise-linear table; preload F0 = 0.2 MN ramped in over 2 mm
    (eq. 10, tau = 2000 1/m); peak compensation lambda = 0.1 MN below v_e = 0.01 m/s (eq. 11);
    unloading stiffness k_dw = 5.5 MN/m (eq. 12: about 0.9 MN at full stroke, the usual ~40 %
    of the loading force of a friction gear); transition stiffness k' = 1e8 N/m (eq. 13) and a
    small transition coefficient as damping, 1e5 N s/m (eq. 14 in rate form). Solid beyond the
    stroke with a 2e8 N/m end stop. Values are representative, not identified.
    """
    stroke = 2.0 * MT2_STROKE_PER_GEAR_M
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.MODEL_MT2
    row[cp.P_SLACK] = slack_m
    row[cp.P_STOP_DEFL] = stroke
    row[cp.P_STOP_K] = stop_stiffness_n_per_m
    row[cp.P_F0] = 0.2e6
    row[cp.P_TAU] = 2000.0
    row[cp.P_X0] = 0.002
    row[cp.P_LAMBDA] = 0.1e6
    row[cp.P_VE] = 0.01
    row[cp.P_KDW] = 5.5e6
    row[cp.P_KTRANS] = 1e8
    row[cp.P_CTRANS] = 1e5
    load_x = [0.0, 0.04, 0.10, 0.14, stroke]
    load_f = [0.0, 0.25e6, 0.80e6, 1.40e6, 2.07e6]  # + F0 = 2.27 MN at full stroke
    row[cp.P_NLOAD] = len(load_x)
    row[cp.P_LOAD_X:cp.P_LOAD_X + len(load_x)] = load_x
    row[cp.P_LOAD_F:cp.P_LOAD_F + len(load_f)] = load_f
    return row


def _tbt_vehicle(name, kind, *, mass_kg, length_m, abc, coupler_row, coupler_model, brake,
                 traction=None):
    a, b, c = tbt1407_to_abc(mass_kg=mass_kg, a_n_per_kn=abc[0], b_n_per_kn_kmh=abc[1],
                             c_n_per_kn_kmh2=abc[2])
    return VehicleSpec(name=name, kind=kind, mass_kg=mass_kg, length_m=length_m,
                       resistance_a_n=a, resistance_b_ns_per_m=b, resistance_c_ns2_per_m2=c,
                       curve_resistance_k_n_m=0.6 * mass_kg * G_MPS2, coupler_params=coupler_row,
                       coupler_model=coupler_model, brake=brake, traction=traction)


def benchmark_train(coupler: str = "mt2_friction", *, n_wagons: int = 204,
                    n_locos: int = 2) -> TrainModel:
    """2 HXD-type locomotives (200 t twin units, 760 kN, 9.6 MW) + C80-type wagons (100 t).

    Wagons: TB/T 1407 loaded-freight resistance (TBT_1407), 600/R curve
    resistance, 100 kN air brake. Locomotive-locomotive connections are ``linear_slack``
    (k 100 MN/m, d 1 MN s/m, 20 mm slack); a locomotive-wagon connection takes the wagon's
    gear (``connection_params``).

    References
    ----------
    TBT_1407
    """
    loco_row = linear_slack_row(stiffness_n_per_m=1e8, damping_ns_per_m=1e6, slack_m=0.02)
    if coupler == "mt2_friction":
        wagon_row = mt2_connection_row()
    elif coupler == "linear_slack":
        wagon_row = linear_slack_row(stiffness_n_per_m=4e7, damping_ns_per_m=4e5,
                                     slack_m=MT2_SLACK_M)
    else:
        raise ValueError(f"coupler must be mt2_friction or linear_slack, got {coupler!r}")
    traction = TractionSpec(notches=12, max_force_n=760e3, max_power_w=9.6e6,
                            max_dynamic_brake_n=461e3, max_dynamic_brake_power_w=9.6e6)
    vehicles = [_tbt_vehicle(f"HXD{i + 1}", "locomotive", mass_kg=200e3, length_m=35.2,
                             abc=(1.20, 0.0065, 0.000279), coupler_row=loco_row,
                             coupler_model="linear_slack", traction=traction,
                             brake=BrakeSpec(max_force_n=200e3)) for i in range(n_locos)]
    vehicles += [_tbt_vehicle(f"C80-{i + 1}", "wagon", mass_kg=100e3, length_m=12.0,
                              abc=(0.92, 0.0048, 0.000125), coupler_row=wagon_row,
                              coupler_model=coupler, brake=BrakeSpec(max_force_n=100e3))
                 for i in range(n_wagons)]
    profile = step_profile([(8000, 0.0, 0.0), (1500, 0.0, 1 / 800), (10500, 0.006, 0.0),
                            (4000, -0.006, 0.0), (1500, -0.006, 1 / 1200), (6500, -0.006, 0.0),
                            (33000, 0.0, 0.0)], start_m=-5000.0)
    return TrainModel(vehicles=tuple(vehicles), connections=build_connections(vehicles),
                      profile=profile, brakes=BrakeSystem("ecp"), name=f"bench-{coupler}")


def step_profile(segments, *, start_m: float):
    """Profile of consecutive uniform segments ``(length_m, sin_grade, curvature_per_m)``
    (steps at the joins, encoded by repeated breakpoints)."""
    s, g, c = [], [], []
    pos = start_m
    for length, sin_g, curv in segments:
        s += [pos, pos + length]
        g += [sin_g, sin_g]
        c += [curv, curv]
        pos += length
    return profile_from_breakpoints(s, g, c, source="step profile")


def benchmark_controls(duration_s: float = 2000.0) -> list[ControlEvent]:
    """Traction, idle, dynamic brake, service air brake, release, traction (times scaled)."""
    f = duration_s / 2000.0
    return [ControlEvent(time_s=0.0, notches={1: 12}, brake=0.0),
            ControlEvent(time_s=700 * f, notches={1: 0}),
            ControlEvent(time_s=760 * f, notches={1: -10}),
            ControlEvent(time_s=1200 * f, notches={1: 0}),
            ControlEvent(time_s=1230 * f, brake=0.4),
            ControlEvent(time_s=1500 * f, brake=0.0),
            ControlEvent(time_s=1600 * f, notches={1: 12})]


START_POSITION_M = 0.0
START_SPEED_MPS = 40 / 3.6


# ---- plain NumPy reference of the kernel ----------------------------------------------------

def _table(params, n_idx, x_off, f_off, x):
    """Piecewise-linear table of every row at deflection x (linear beyond the last point,
    the first value before the first point), vectorised over rows."""
    n = params[:, n_idx].astype(int)
    rows = np.arange(params.shape[0])
    j = np.zeros(len(x), dtype=int)
    for p in range(cp.TABLE_POINTS - 2):
        j += (p < n - 2) & (j == p) & (params[:, x_off + p + 1] < x)
    x0, f0 = params[rows, x_off + j], params[rows, f_off + j]
    x1 = np.where(n > 1, params[rows, x_off + np.minimum(j + 1, cp.TABLE_POINTS - 1)], x0 + 1.0)
    f1 = np.where(n > 1, params[rows, f_off + np.minimum(j + 1, cp.TABLE_POINTS - 1)], f0)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where(x > x0, f0 + (f1 - f0) * (x - x0) / (x1 - x0), f0)
    return np.where(n > 0, value, 0.0)


def numpy_coupler_forces(params, state, gap, rate_gap):
    """``linear_slack`` and ``mt2_friction`` laws for all rows (CHOU_XIA_2007 eq. 1, MA_BAOSHEN
    eqs. 9-16), state rows updated in place. Tension positive.

    References
    ----------
    CHOU_XIA_2007
    MA_BAOSHEN
    """
    model = params[:, cp.P_MODEL]
    half = 0.5 * params[:, cp.P_SLACK]
    e = np.where(gap > half, gap - half, np.where(gap < -half, gap + half, 0.0))
    sign = np.where(e > 0.0, 1.0, -1.0)
    x = np.abs(e)
    rate = sign * rate_gap
    lin = np.maximum(params[:, cp.P_K] * x + params[:, cp.P_D] * rate, 0.0)
    mt2 = (model == cp.MODEL_MT2) & (x > 0.0)
    mag = np.where(model == cp.MODEL_LINEAR_SLACK, lin, 0.0)
    if np.any(model == cp.MODEL_MT2):
        f0, tau, x0 = params[:, cp.P_F0], params[:, cp.P_TAU], params[:, cp.P_X0]
        ramp = (f0 > 0) & (tau > 0) & (x0 > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            omega = f0 / (1.0 - np.exp(-tau * x0))
            preload = np.where(ramp, omega * (1.0 - np.exp(-tau * np.minimum(x, x0))), f0)
        f_load = preload + _table(params, cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F, x)
        ve = params[:, cp.P_VE]
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.exp(-np.abs(rate / ve))
        f_load = f_load + np.where((ve > 0) & (rate < ve), params[:, cp.P_LAMBDA] * z / (1 + z),
                                   0.0)
        f_unl = np.minimum(params[:, cp.P_KDW] * x, f_load)
        x_prev, f_prev, d_prev = state[:, cp.S_XPREV], state[:, cp.S_FPREV], state[:, cp.S_DIR]
        direction = np.where(x > x_prev, 1.0, np.where(x < x_prev, -1.0, d_prev))
        rev = direction != d_prev
        f_m = np.where(rev, f_prev, state[:, cp.S_FM])
        x_m = np.where(rev, x_prev, state[:, cp.S_XM])
        line = f_m + params[:, cp.P_KTRANS] * (x - x_m)
        down = line + params[:, cp.P_CTRANS] * rate
        up_force = np.maximum(np.minimum(line, f_load), f_unl)
        down_force = np.minimum(np.maximum(down, f_unl), f_load)
        force = np.where(direction > 0, up_force, down_force)
        mode = np.where(direction > 0, np.where(line >= f_load, 0.0, 1.0),
                        np.where(down <= f_unl, 2.0, 1.0))
        new = np.column_stack([mode, f_m, x_m, force, x, direction])
        released = np.zeros_like(new)
        released[:, cp.S_DIR] = 1.0
        is_mt2 = model == cp.MODEL_MT2
        state[:] = np.where(mt2[:, None], new, np.where((is_mt2 & (x == 0.0))[:, None],
                                                          released, state))
        mag = np.where(mt2, np.maximum(force + params[:, cp.P_D] * rate, 0.0), mag)
    mag = mag + params[:, cp.P_STOP_K] * np.maximum(x - params[:, cp.P_STOP_DEFL], 0.0)
    return np.where(x > 0.0, sign * mag, 0.0)


def numpy_reference_run(model: TrainModel, controls, *, duration_s, start_position_m,
                        start_speed_mps, dt_s, output_interval_s=0.5):
    """Same equations as the compiled kernel, vectorised over vehicles, a Python loop over
    steps. Supports what the benchmark uses: ``linear_slack`` / ``mt2_friction`` couplers,
    power-limited traction and dynamic brake (one traction group), fixed-force air brake
    with ECP, timed controls, centre sampling of grade and curvature.

    Returns ``(t_s, speed_mps, coupler_force_n, steps)`` sampled every output interval.
    """
    veh = model.vehicles
    n = len(veh)
    m = np.array([v.mass_kg for v in veh])
    half = np.array([0.5 * v.length_m for v in veh])
    ra = np.array([v.resistance_a_n for v in veh])
    rb = np.array([v.resistance_b_ns_per_m for v in veh])
    rc = np.array([v.resistance_c_ns2_per_m2 for v in veh])
    ck = np.array([v.curve_resistance_k_n_m for v in veh])
    loco = np.array([v.kind == "locomotive" for v in veh])
    tr = [v.traction for v in veh]
    notches = np.array([t.notches if t else 1 for t in tr], dtype=float)
    fmax = np.array([t.max_force_n if t else 0.0 for t in tr])
    pmax = np.array([t.max_power_w if t else 0.0 for t in tr])
    dbf = np.array([t.max_dynamic_brake_n if t else 0.0 for t in tr])
    dbp = np.array([t.max_dynamic_brake_power_w if t else 0.0 for t in tr])
    bmax = np.array([v.brake.max_force_n for v in veh])
    fill = np.array([1.0 / v.brake.fill_time_s for v in veh])
    release = np.array([1.0 / v.brake.release_time_s for v in veh])
    reg = model.brakes.speed_regularisation_mps
    prof = model.profile
    params = model.connections.copy()
    state = cp.new_state_rows(n - 1)
    offsets = np.concatenate([[0.0], np.cumsum(half[:-1] + half[1:])])
    x = start_position_m - offsets
    v = np.full(n, float(start_speed_mps))
    notch_frac = np.zeros(n)
    brake_target = 0.0
    b = np.zeros(n)
    events = sorted(controls, key=lambda e: e.time_s)
    per_out = max(1, int(round(output_interval_s / dt_s)))
    # whole sample intervals, then the remaining steps to the duration (a last short sample)
    n_full = int(math.floor(duration_s / (per_out * dt_s) + 1e-9)) * per_out
    n_steps = n_full + int(round((duration_s - n_full * dt_s) / dt_s))
    out_t, out_v, out_f = [0.0], [v.copy()], [np.zeros(n - 1)]
    ei = 0
    for step in range(n_steps):
        t = step * dt_s
        while ei < len(events) and int(round((events[ei].time_s - t) / dt_s)) <= 0:
            ev = events[ei]
            if 1 in ev.notches:
                notch_frac = np.where(loco, np.clip(ev.notches[1] / notches, -1.0, 1.0), 0.0)
            if ev.brake is not None:
                brake_target = ev.brake
            ei += 1
        gap = x[:-1] - x[1:] - (half[:-1] + half[1:])
        f_cpl = numpy_coupler_forces(params, state, gap, v[:-1] - v[1:])
        f_pre = np.zeros(n)
        f_pre[:-1] -= f_cpl
        f_pre[1:] += f_cpl
        sin_g = np.interp(x, prof.s_m, prof.sin_grade)
        curv = np.interp(x, prof.s_m, prof.abs_curvature_per_m)
        speed = np.abs(v)
        envelope = np.minimum(fmax, pmax / np.maximum(speed, 1.0))
        f_trac = np.where(notch_frac > 0, notch_frac * envelope, 0.0)
        f_db = np.where(notch_frac < 0, -notch_frac * np.minimum(dbf, dbp / np.maximum(speed, 1.0))
                        * np.minimum(1.0, speed / 2.8), 0.0)
        b = np.where(brake_target > b, np.minimum(brake_target, b + fill * dt_s),
                     np.maximum(brake_target, b - release * dt_s))
        f_air = b * bmax * (np.minimum(1.0, speed / reg) if reg > 0 else 1.0)
        resist = ra + rb * speed + rc * v * v + f_air + ck * curv
        applied = f_pre + f_trac - m * G_MPS2 * sin_g - np.sign(v) * f_db
        direction = np.sign(v)
        moving = v + dt_s * (applied - direction * resist) / m
        moving = np.where(moving * direction < 0.0, 0.0, moving)
        start = np.where(applied > resist, dt_s * (applied - resist) / m,
                         np.where(applied < -resist, dt_s * (applied + resist) / m, 0.0))
        v = np.where(v != 0.0, moving, start)
        x = x + dt_s * v
        if (step + 1) % per_out == 0 or step + 1 == n_steps:
            out_t.append((step + 1) * dt_s)
            out_v.append(v.copy())
            out_f.append(f_cpl.copy())
    return np.array(out_t), np.array(out_v), np.array(out_f), n_steps


# ---- the benchmark ------------------------------------------------------------------------

def _time_solver(model, duration_s):
    from trainsim3d.longitudinal.solver import solve

    t0 = time.perf_counter()
    res = solve(model, benchmark_controls(duration_s), duration_s=duration_s,
                start_position_m=START_POSITION_M, start_speed_mps=START_SPEED_MPS)
    return time.perf_counter() - t0, res


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2000.0)
    parser.add_argument("--numpy-seconds", type=float, default=20.0)
    args = parser.parse_args(argv)
    t_start = time.perf_counter()
    from trainsim3d.longitudinal.solver import stable_step_s  # noqa: F401  (start-up cost)

    import_s = time.perf_counter() - t_start
    head = (f"{'coupler':13s} {'path':8s} {'vehicles':>8s} {'sim s':>7s} {'steps':>9s} "
            f"{'wall s':>8s} {'2nd s':>8s} {'ns/veh-step':>11s} {'ratio':>7s}")
    print(head)
    print("-" * len(head))
    for coupler in ("mt2_friction", "linear_slack"):
        t0 = time.perf_counter()
        model = benchmark_train(coupler)
        first, res = _time_solver(model, args.seconds)
        first = time.perf_counter() - t0 + import_s  # build + solve (+ compile or cache load)
        second, res = _time_solver(model, args.seconds)
        n = model.n_vehicles
        ns = 1e9 * second / (res.steps * n)
        print(f"{coupler:13s} {'numba':8s} {n:8d} {args.seconds:7.0f} {res.steps:9d} "
              f"{first:8.2f} {second:8.2f} {ns:11.1f} {'':>7s}")
        t0 = time.perf_counter()
        _, _, _, steps = numpy_reference_run(model, benchmark_controls(args.numpy_seconds),
                                             duration_s=args.numpy_seconds,
                                             start_position_m=START_POSITION_M,
                                             start_speed_mps=START_SPEED_MPS, dt_s=res.dt_s)
        wall = time.perf_counter() - t0
        ns_np = 1e9 * wall / (steps * n)
        scaled = wall * res.steps / steps
        print(f"{coupler:13s} {'numpy':8s} {n:8d} {args.seconds:7.0f} {res.steps:9d} "
              f"{scaled:8.1f} {'':>8s} {ns_np:11.1f} {ns_np / ns:7.1f}")
        print(f"  ({coupler}: dt = {res.dt_s * 1e3:.3f} ms; numpy ran {args.numpy_seconds:g} s "
              f"({steps} steps) and is scaled to {args.seconds:g} s; peak coupler force "
              f"{np.abs(res.coupler_force_n).max() / 1e3:.0f} kN, end speed "
              f"{res.speed_mps[-1, 0] * 3.6:.1f} km/h)")


if __name__ == "__main__":
    main()
