"""Chou & Xia (2007), sections 3.5 and 3.6, reproduced in kind on the sample measured run.

Run as ``.venv/bin/python examples/chou_xia_sampling_damping.py [--seconds 600]``.

**Sampling time (3.5).** In the paper the train is a discrete-time model: the inputs are read,
the equations advanced and the outputs (lead speed, force in the instrumented coupler) produced
once per sampling time t_s, with the coupler stiffness chosen from the displacement and the
displacement held within its limits at every sampling point. They compared t_s = 0.1, 0.5 and
1 s and found the speed insensitive, the in-train force jittering and departing from the record
at 1 s, and 0.5 s about as good as 0.1 s at a fifth of the steps.

Our engine integrates with an explicit scheme whose stable step is ~3 ms for these couplers
(omega_max ~ 63 rad/s); at 0.1-1 s it diverges (the script shows the ``SolverError``). The study
is therefore made with a discrete-time model of the paper's kind, ``discrete_time_run``: one
step per t_s of an implicit scheme (trapezoidal positions, springs at the end of the step:
stable at any step, see ``discrete_time_run``), the coupler of Chou & Xia eq. 1
(linear spring-damper beyond the slack, the end-stop stiffness added beyond the stop
deflection: "k varies between the normal and the maximum value") with its regime chosen from
the end-of-step displacement by an active-set iteration, Davis resistance, grade and curve forces
from its own state, and the traction, dynamic-brake and air-brake forces of every vehicle read
at the sampling instants from the engine's reference run (the same inputs for every t_s, as in
the paper). Errors are against the record (the engine's own replay is printed for scale);
jitter is the RMS of the instrumented coupler's force minus its 5-sample moving average.

Measured over 600 s (``--seconds 600``): speed RMSE 0.34 / 0.36 / 0.42 km/h, force RMSE
39 / 54 / 92 kN, force jitter 10 / 18 / 47 kN at t_s = 0.1 / 0.5 / 1 s (engine replay:
0.18 km/h, 32 kN). The speed is insensitive and the force is not, as in the paper, and 1 s
departs far more than 0.5 s (the step 0.5 -> 1 s adds two and a half times what 0.1 -> 0.5 s
adds); 0.5 s is not quite "as good as" 0.1 s here (1.4 times its error). At t_s >= 0.5 s the
regime iteration often does not settle within ``ACTIVE_SET_ITERATIONS`` (couplers chatter
between slack and contact within a step, the discrete-time face of the jitter); the last
iterate is used.

A second table keeps the engine's integration and samples only its commands and outputs at
t_s (zero-order hold), which isolates the sampling of the signals from the integration.

**Damping (3.6).** Coupler damping d = 0, 1e-4 k, 1e-2 k and k (the sample's declared
damping is 1e-2 k; ``coupler_damping`` extension scales it; "0" is 1e-8 k, the extension
needs a positive scale). The jitter of the in-train force is the RMS over all couplers of
the force minus its 2 s moving average (the high-pass part), and the number of sign changes
of that high-pass part per coupler and second.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError, SolverError
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.solver import solve, stable_step_s
from trainsim3d.validation.package import load_measured_run
from trainsim3d.validation.registry import Extension
from trainsim3d.validation.replay import build_replay_model
from trainsim3d.units import G_MPS2

SAMPLE = str(Path(__file__).resolve().parents[1] / 'tests' / 'data' / 'measured-runs'
             / 'sample-offset')
OFFSET = Extension("input_offset", {"offset_km": 1.5})
FINE_S = 0.1


def _start(run):
    return dict(start_position_m=run.start_position_m, start_speed_mps=run.start_speed_mps)


def _fine_step(model):
    """Largest stable step that divides 0.1 s exactly (outputs land on the 0.1 s grid)."""
    return FINE_S / math.ceil(FINE_S / stable_step_s(model))


ACTIVE_SET_ITERATIONS = 30


def discrete_time_run(model, reference, sampling_s: float, duration_s: float):
    """The train as a discrete-time model advanced once per ``sampling_s`` (see the module
    docstring). Returns the sampling instants, the lead vehicle's speed (m/s) and the forces of
    all couplers (N, tension positive) at those instants, and the mean number of active-set
    iterations per step.

    Unknown per step: the new speeds v'. Positions advance by the trapezoidal rule
    ``x' = x + h (v + v') / 2``; coupler i's force is ``F_i = k_i (g' - c_i) + d_i r_mid``:
    the spring at the end-of-step gap g' (as in backward Euler), the damper at the mid-step gap
    rate, in the regime (free, engaged, or solid beyond the stop, offset ``c_i``) that g'
    falls in. ``M (v' - v) / h = F_ext + C F`` is then a tridiagonal linear system in v'. For
    an undamped coupler mode omega the scheme multiplies the amplitude by
    ``1 / sqrt(1 + (omega h)^2 / 2)`` per step: stable at any t_s, and dissipative, as a
    discrete-time model at 0.1-1 s steps must be for modes of 5-10 Hz.
    """
    from scipy.linalg import solve_banded
    from trainsim3d.forces import couplers as cp

    veh = model.vehicles
    n = len(veh)
    m = np.array([v.mass_kg for v in veh])
    lengths = np.array([v.length_m for v in veh])
    ra = np.array([v.resistance_a_n for v in veh])
    rb = np.array([v.resistance_b_ns_per_m for v in veh])
    rc = np.array([v.resistance_c_ns2_per_m2 for v in veh])
    ck = np.array([v.curve_resistance_k_n_m for v in veh])
    rows = model.connections
    k, d = rows[:, cp.P_K], rows[:, cp.P_D]
    half_slack = 0.5 * rows[:, cp.P_SLACK]
    stop, k_stop = rows[:, cp.P_STOP_DEFL], rows[:, cp.P_STOP_K]
    nominal = 0.5 * (lengths[:-1] + lengths[1:])
    prof = model.profile
    every = int(round(sampling_s / FINE_S))
    if every < 1 or abs(every * FINE_S - sampling_s) > 1e-9:
        raise InputError(f"sampling time must be a whole multiple of {FINE_S} s (the "
                         f"reference run's output interval), got {sampling_s!r}")
    inputs = reference.traction_n - reference.air_brake_n  # applied forces, every 0.1 s
    h = sampling_s
    steps = int(round(duration_s / h))
    x, v = reference.position_m[0].copy(), reference.speed_mps[0].copy()
    out_v, out_f = np.zeros(steps + 1), np.zeros((steps + 1, n - 1))
    out_v[0], out_f[0] = v[0], reference.coupler_force_n[0]
    iterations = 0
    band = np.zeros((3, n))
    for j in range(steps):
        sin_grade = np.interp(x, prof.s_m, prof.sin_grade)
        curvature = np.interp(x, prof.s_m, prof.abs_curvature_per_m)
        f_ext = (inputs[j * every] - m * G_MPS2 * sin_grade
                 - np.sign(v) * (ra + rb * np.abs(v) + rc * v * v + ck * curvature))
        gap0, rate0 = x[:-1] - x[1:] - nominal, v[:-1] - v[1:]
        base = m / h * v + f_ext
        v_new = v.copy()
        for it in range(ACTIVE_SET_ITERATIONS):
            g_end = gap0 + 0.5 * h * (rate0 + v_new[:-1] - v_new[1:])
            excess = np.abs(g_end) - half_slack
            engaged, solid, side = excess > 0.0, excess > stop, np.sign(g_end)
            kk = np.where(engaged, k + np.where(solid, k_stop, 0.0), 0.0)
            dd = np.where(engaged, d, 0.0)
            solid_part = np.where(solid, k_stop * (half_slack + stop), 0.0)
            offset = np.where(engaged, side * (k * half_slack + solid_part), 0.0)
            # F = f0 + a (v'_i - v'_{i+1}) with g_end = gap0 + h/2 (r0 + r'), r_mid = (r0 + r')/2
            f0 = kk * (gap0 + 0.5 * h * rate0) - offset + 0.5 * dd * rate0
            a = 0.5 * h * kk + 0.5 * dd
            rhs = base.copy()
            rhs[:-1] -= f0
            rhs[1:] += f0
            band[1] = m / h
            band[1, :-1] += a
            band[1, 1:] += a
            band[0, 1:] = -a
            band[2, :-1] = -a
            trial = solve_banded((1, 1), band, rhs)
            g_new = gap0 + 0.5 * h * (rate0 + trial[:-1] - trial[1:])
            e_new = np.abs(g_new) - half_slack
            settled = (np.array_equal(e_new > 0.0, engaged) and np.array_equal(e_new > stop, solid)
                       and np.array_equal(np.sign(g_new)[engaged], side[engaged]))
            v_new = trial
            if settled:
                break
        iterations += it + 1
        force = f0 + a * (v_new[:-1] - v_new[1:])
        x = x + 0.5 * h * (v + v_new)
        v = v_new
        out_v[j + 1], out_f[j + 1] = v[0], force
    return np.arange(steps + 1) * h, out_v, out_f, iterations / max(steps, 1)


def record_errors(run, duration_s, t_s, lead_speed_mps, coupler_force_n):
    """RMSE of the lead speed (km/h) and instrumented-coupler force (kN) against the record,
    over its first ``duration_s`` seconds."""
    t_rec = run.recorded["time_s"] - run.recorded["time_s"][0]
    keep = t_rec <= duration_s
    speed = np.interp(t_rec[keep], t_s, lead_speed_mps) * 3.6
    force = np.interp(t_rec[keep], t_s, coupler_force_n) / 1e3
    return (float(np.sqrt(np.mean((speed - run.recorded["speed_mps"][keep] * 3.6) ** 2))),
            float(np.sqrt(np.mean((force - run.recorded["coupler_A_n"][keep] / 1e3) ** 2))))


def force_jitter_kn(force_n, samples: int = 5):
    """RMS (kN) of a force series minus its ``samples``-point moving average."""
    smooth = np.convolve(force_n, np.ones(samples) / samples, mode="same")
    return float(np.std((force_n - smooth)[samples:-samples])) / 1e3


def discrete_sampling_study(run, model, events, start, *, duration_s, sampling=(0.1, 0.5, 1.0)):
    """Rows ``(t_s, steps, speed RMSE km/h, force RMSE kN, force jitter kN, iterations)`` of the
    discrete-time model, and the engine replay's ``(speed RMSE, force RMSE)`` for scale."""
    reference = solve(model, events, duration_s=duration_s, dt_s=_fine_step(model),
                      output_interval_s=FINE_S, **start)
    coupler = run.coupler_a - 1
    engine = record_errors(run, duration_s, reference.t_s, reference.speed_mps[:, 0],
                           reference.coupler_force_n[:, coupler])
    rows = []
    for ts in sampling:
        t, lead, forces, iters = discrete_time_run(model, reference, ts, duration_s)
        ev, ef = record_errors(run, duration_s, t, lead, forces[:, coupler])
        rows.append((ts, t.size - 1, ev, ef, force_jitter_kn(forces[:, coupler]), iters))
    return rows, engine


def timed_controls(events, t_ref, lead_ref, sampling_s):
    """Position-triggered commands as a t_s-sampled controller applies them: at the first
    sampling instant at or after the lead vehicle passes the kilometre point."""
    out = []
    for e in events:
        if e.position_m <= lead_ref[0]:
            t = 0.0
        elif e.position_m > lead_ref[-1]:
            continue
        else:
            t = float(np.interp(e.position_m, lead_ref, t_ref))
            t = math.ceil(t / sampling_s - 1e-9) * sampling_s
        out.append(ControlEvent(time_s=t, notches=e.notches, brake=e.brake,
                                emergency=e.emergency, label=e.label))
    return out


def zoh(values, sampling_s):
    """Zero-order hold at t_s of a signal given every 0.1 s (first axis)."""
    every = int(round(sampling_s / FINE_S))
    idx = (np.arange(values.shape[0]) // every) * every
    return values[idx]


def sampling_study(model, events, start, *, duration_s, coupler, sampling=(0.1, 0.5, 1.0)):
    """Rows ``(t_s, speed RMSE km/h, force RMSE kN, max |force error| kN, speed RMSE and force
    RMSE relative to the RMS of the reference signal)``."""
    dt = _fine_step(model)
    ref = solve(model, events, duration_s=duration_s, dt_s=dt, output_interval_s=FINE_S,
                **start)
    rows = []
    for ts in sampling:
        ctrl = timed_controls(events, ref.t_s, ref.position_m[:, 0], ts)
        res = solve(model, ctrl, duration_s=duration_s, dt_s=dt, output_interval_s=FINE_S,
                    **start)
        dv = zoh(res.speed_mps[:, 0], ts) - ref.speed_mps[:, 0]
        df = zoh(res.coupler_force_n[:, coupler], ts) - ref.coupler_force_n[:, coupler]
        ev, ef = float(np.sqrt(np.mean(dv ** 2))), float(np.sqrt(np.mean(df ** 2)))
        rows.append((ts, 3.6 * ev, ef / 1e3, float(np.abs(df).max()) / 1e3,
                     ev / float(np.sqrt(np.mean(ref.speed_mps[:, 0] ** 2))),
                     ef / float(np.sqrt(np.mean(ref.coupler_force_n[:, coupler] ** 2)))))
    return rows


def jitter(force_n, interval_s, window_s=2.0):
    """RMS (kN) of the high-pass force (minus its moving average) and its sign changes per
    coupler and second."""
    w = max(3, int(round(window_s / interval_s)) | 1)
    kernel = np.ones(w) / w
    smooth = np.apply_along_axis(lambda c: np.convolve(c, kernel, mode="same"), 0, force_n)
    high = (force_n - smooth)[w:-w]
    rms = float(np.sqrt(np.mean(high ** 2))) / 1e3
    changes = np.sum(np.signbit(high[1:]) != np.signbit(high[:-1]), axis=0)
    return rms, float(np.mean(changes)) / (high.shape[0] * interval_s)


DAMPING_FRACTIONS = (0.0, 1e-4, 1e-2, 1.0)


def damping_study(run, start, *, duration_s, fractions=DAMPING_FRACTIONS, declared=1e-2):
    """Rows ``(d/k, jitter RMS kN, sign changes per coupler-second, peak |F| kN)``."""
    rows = []
    for frac in fractions:
        scale = max(frac, 1e-8) / declared
        model, events = build_replay_model(run, [OFFSET, Extension("coupler_damping",
                                                                   {"damping_scale": scale})])
        res = solve(model, events, duration_s=duration_s, dt_s=_fine_step(model),
                    output_interval_s=FINE_S, **start)
        rms, changes = jitter(res.coupler_force_n, FINE_S)
        rows.append((frac, rms, changes, float(np.abs(res.coupler_force_n).max()) / 1e3))
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0)
    args = parser.parse_args(argv)
    run = load_measured_run(SAMPLE)
    model, events = build_replay_model(run, [OFFSET])
    start = _start(run)
    print(f"Sampling time, discrete-time model (sample-offset, {args.seconds:g} s, "
          f"coupler A = {run.coupler_a})")
    rows, engine = discrete_sampling_study(run, model, events, start, duration_s=args.seconds)
    print(f"{'t_s':>5s} {'steps':>6s} {'speed RMSE km/h':>16s} {'force RMSE kN':>14s} "
          f"{'force jitter kN':>16s} {'iterations':>10s}")
    for ts, steps, ev, ef, jit, iters in rows:
        print(f"{ts:5.1f} {steps:6d} {ev:16.3f} {ef:14.1f} {jit:16.1f} {iters:10.1f}")
    print(f"engine replay (explicit, {_fine_step(model) * 1e3:.3f} ms): speed RMSE "
          f"{engine[0]:.3f} km/h, force RMSE {engine[1]:.1f} kN")
    print()
    print(f"Sampling of commands and outputs only (sample-offset, {args.seconds:g} s, "
          f"coupler A = {run.coupler_a}; "
          f"integration step {_fine_step(model) * 1e3:.3f} ms)")
    print(f"{'t_s':>5s} {'speed RMSE km/h':>16s} {'force RMSE kN':>14s} {'max |dF| kN':>12s} "
          f"{'speed err/RMS':>14s} {'force err/RMS':>14s}")
    for ts, ev, ef, emax, rv, rf in sampling_study(model, events, start,
                                                   duration_s=args.seconds,
                                                   coupler=run.coupler_a - 1):
        print(f"{ts:5.1f} {ev:16.3f} {ef:14.1f} {emax:12.1f} {rv:14.3f} {rf:14.3f}")
    for ts in (0.1, 1.0):
        try:
            solve(model, events, duration_s=20.0, dt_s=ts, **start)
            print(f"explicit integration at dt = {ts} s: ran")
        except SolverError as exc:
            print(f"explicit integration at dt = {ts} s: SolverError: {exc}")
    print()
    print(f"Damping (sample-offset, {args.seconds:g} s, all couplers)")
    print(f"{'d/k':>7s} {'jitter RMS kN':>14s} {'sign changes/s':>15s} {'peak |F| kN':>12s}")
    for frac, rms, changes, peak in damping_study(run, start, duration_s=args.seconds):
        print(f"{frac:7.0e} {rms:14.1f} {changes:15.2f} {peak:12.0f}")


if __name__ == "__main__":
    main()
