"""Time integration of the 1-D train.

:func:`solve` advances a :class:`~trainsim3d.longitudinal.model.TrainModel` under a list of
:class:`~trainsim3d.longitudinal.controls.ControlEvent` with the compiled kernel of
:mod:`trainsim3d.longitudinal.kernel`, records samples every ``output_interval_s`` and returns
a :class:`~trainsim3d.longitudinal.result.LongitudinalResult`.

Step choice (documented error control): the scheme is explicit, so the step is set from the
highest natural frequency of the coupler chain, ``omega_max = 2 sqrt(k_max / m_min)`` with
``k_max`` the stiffest slope any connection can reach (spring, transition line, table segment,
end stop), as ``dt = safety * 2 / omega_max`` with ``safety = 0.1`` (twenty steps per period of
the stiffest mode), and never above 5 ms. Without slack, halving the step halves the error
(first order, checked in the tests). With slack the equations are non-smooth: whether a gap
closes a step earlier or later decides the sequence of run-in impacts, and a 1e-9 m/s change of
the initial speed already moves individual coupler-force samples by ~100 kN. Pointwise
convergence is then impossible for any integrator; what converges, and what the tests check on
halving the step, is what an engineer reads: speeds (to well below 0.15 km/h) and each coupler's
peak and RMS force (to well below 1 %).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError, SolverError
from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal import kernel
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.longitudinal.result import LongitudinalResult
from trainsim3d.longitudinal.state import (advance_state, due_placed, due_timed, initial_state,
                                          new_hints, next_trigger_m, pack_train)

MAX_STEP_S = 5e-3
STEP_SAFETY = 0.1
SPEED_LIMIT_MPS = 150.0
# a run larger than this many vehicle-steps is refused up front (~7 h at the cost below)
MAX_VEHICLE_STEPS = 1e12
COST_S_PER_VEHICLE_STEP = 25e-9  # measured 13-19 ns on the benchmark; a round upper figure


def stiffest_slope_n_per_m(row: np.ndarray) -> float:
    """Largest force-deflection slope a coupler row can show (N/m)."""
    model = int(row[cp.P_MODEL])
    slopes = [row[cp.P_K], row[cp.P_STOP_K] + max(row[cp.P_K], 0.0)]
    if model in (cp.MODEL_MT2, cp.MODEL_TABULATED):
        slopes.append(row[cp.P_KTRANS])
    for n_idx, x_off, f_off in ((cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F),
                                (cp.P_NUNL, cp.P_UNL_X, cp.P_UNL_F)):
        n = int(row[n_idx])
        for j in range(n - 1):
            dx = row[x_off + j + 1] - row[x_off + j]
            if dx > 0:
                slopes.append((row[f_off + j + 1] - row[f_off + j]) / dx)
    if model == cp.MODEL_MT2:
        slopes.append(row[cp.P_KDW])
        if row[cp.P_TAU] > 0 and row[cp.P_X0] > 0:
            slopes.append(row[cp.P_F0] * row[cp.P_TAU]
                          / (1 - math.exp(-row[cp.P_TAU] * row[cp.P_X0])))
    return float(max(slopes))


def stable_step_s(model: TrainModel, *, fraction: float = STEP_SAFETY,
                  damping_fraction: float = 0.5, max_step_s: float = MAX_STEP_S) -> float:
    """Step from the stiffest coupler mode (see the module docstring).

    ``dt = min(fraction * 2 / omega_max, damping_fraction * m_min / (2 d_max), max_step_s)``
    with ``omega_max = 2 sqrt(k_max / m_min)``: the explicit scheme's limits of the stiffest
    coupler mode and of the damping term, each taken with a safety fraction. The solver uses
    ``fraction = 0.1`` (twenty steps per period); the diagnosis's fitting loops use a coarser
    fraction and cap (``trainsim3d.validation.evaluate``).
    """
    if model.n_vehicles < 2:
        return max_step_s
    masses = np.array([v.mass_kg for v in model.vehicles])
    k_max = max(stiffest_slope_n_per_m(row) for row in model.connections)
    damping = max(float(np.max(model.connections[:, cp.P_D])), 0.0)
    dt = max_step_s
    if k_max > 0:
        omega = 2.0 * math.sqrt(k_max / masses.min())
        dt = min(dt, fraction * 2.0 / omega)
    if damping > 0:  # explicit damping term: keep 4 d dt / m well below 2
        dt = min(dt, damping_fraction * 0.5 * masses.min() / damping)
    return dt


def _available_memory_bytes() -> float:
    """Memory a run may use: MemAvailable of /proc/meminfo, else the physical memory."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return math.inf


def check_run_size(*, n_vehicles: int, steps: int, samples: int) -> None:
    """Refuse, before allocating, a run whose output would not fit in memory or whose step
    count could not finish: the figures are in the message."""
    per_sample = 8 * (6 * n_vehicles + max(n_vehicles - 1, 0) + 1)
    output_bytes = float(samples) * per_sample
    available = _available_memory_bytes()
    if output_bytes > 0.5 * available:
        raise InputError(f"the run's output needs about {output_bytes / 1e9:.3g} GB "
                         f"({samples} samples of {n_vehicles} vehicles), more than half the "
                         f"{available / 1e9:.3g} GB of memory available; choose a larger "
                         "output interval or a shorter duration")
    work = float(steps) * n_vehicles
    if work > MAX_VEHICLE_STEPS:
        hours = work * COST_S_PER_VEHICLE_STEP / 3600.0
        raise InputError(f"the run needs {steps:.3g} steps of {n_vehicles} vehicles (about "
                         f"{hours:.3g} h at {COST_S_PER_VEHICLE_STEP * 1e9:.0f} ns per "
                         f"vehicle-step), beyond the limit of {MAX_VEHICLE_STEPS:.0e} "
                         "vehicle-steps; choose a larger time step or a shorter duration")


@dataclass(frozen=True, eq=False)
class Restart:
    """Where a run resumes: the run *result* it shares its beginning with (solved with
    ``checkpoint_every``), and the output *sample* of that run whose saved state
    (``result.checkpoints[sample]``) the new run starts from."""

    result: LongitudinalResult
    sample: int


def solve(model: TrainModel, controls: list[ControlEvent] | tuple = (), *, duration_s: float,
          start_position_m: float, start_speed_mps: float, dt_s: float | None = None,
          output_interval_s: float = 0.5, progress: bool = False,
          route_end_m: float = math.inf, checkpoint_every: int = 0,
          restart: Restart | None = None) -> LongitudinalResult:
    """Simulate the train for ``duration_s`` seconds.

    The train starts with the lead vehicle's centre at ``start_position_m``, every vehicle at
    ``start_speed_mps`` and every coupler at the middle of its slack (unstretched). Controls
    in force at the start (time 0 or a position at or behind the lead vehicle) are applied
    before the first step. Samples are recorded every whole number of steps nearest to
    ``output_interval_s``, and once more at the end when the duration is not a whole number
    of sample intervals, so the run always reaches ``duration_s`` (to within half a step).
    Every coupler's extreme forces are tracked at every step (``result.extremes``).

    ``checkpoint_every`` (samples, 0: none): the state after every that many output samples
    is kept in ``result.checkpoints`` (sample index -> :class:`~trainsim3d.longitudinal.state.TrainState`), so that a run
    which differs from this one only from some moment on can start there (``restart``).

    ``restart`` (:class:`Restart`): the run's samples up to ``restart.sample`` are those of
    ``restart.result`` and the integration continues from its saved state there. That is the
    same computation as the run from t = 0 (the kernel is deterministic, and the state holds
    everything a step reads: positions, speeds, brake and coupler states, work account,
    extremes, brake cursors, controls; the search hints only speed up look-ups) *provided*
    that the model, controls, step and output interval are those of ``restart.result`` up to
    that moment: the caller asserts it (e.g. a zone that no vehicle has entered yet,
    :func:`trainsim3d.validation.replay.replay`); the step, output sampling and train size
    are checked here.

    Raises :class:`SolverError` if the solution diverges or the lead vehicle passes
    ``route_end_m`` (the end of the route: beyond it the track would be made up), and
    :class:`InputError` before any work for a run too large for the machine.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration_s!r}")
    if not math.isfinite(start_speed_mps) or start_speed_mps < 0:
        raise InputError(f"start speed must be >= 0 m/s, got {start_speed_mps!r}")
    if not (math.isfinite(output_interval_s) and output_interval_s > 0):
        raise InputError(f"output interval must be > 0 s, got {output_interval_s!r}")
    dt = stable_step_s(model) if dt_s is None else float(dt_s)
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"time step must be > 0 s, got {dt_s!r}")
    n = model.n_vehicles
    # the output interval is a whole number of steps
    steps_per_output = max(1, int(round(min(output_interval_s / dt, 1e18))))
    out_dt = steps_per_output * dt
    check_run_size(n_vehicles=n, steps=int(min(duration_s / dt, 1e18)),
                   samples=int(min(duration_s / out_dt, 1e18)) + 2)
    n_full = int(math.floor(duration_s / out_dt + 1e-9))
    tail_steps = int(round((duration_s - n_full * out_dt) / dt))
    n_out = n_full + 1 + (1 if tail_steps > 0 else 0)
    packed = pack_train(model, dt_s=dt)
    state = initial_state(packed, start_position_m=start_position_m,
                          start_speed_mps=start_speed_mps, controls=controls)
    hints = new_hints(packed)

    rec_t = np.zeros(n_out)
    rec_x = np.zeros((n_out, n))
    rec_v = np.zeros((n_out, n))
    rec_f = np.zeros((n_out, max(n - 1, 0)))
    rec_tr = np.zeros((n_out, n))
    rec_b = np.zeros((n_out, n))
    rec_bf = np.zeros((n_out, n))

    def record(j: int):
        rec_t[j] = state.t_s
        rec_x[j] = state.x
        rec_v[j] = state.v
        rec_f[j] = state.coupler_force_n
        rec_tr[j] = state.traction_n
        rec_b[j] = state.air_brake_n
        rec_bf[j] = state.brake_fraction

    j_first = 1
    total = 0
    if restart is not None:
        ref = restart.result
        j0 = int(restart.sample)
        saved = (ref.checkpoints or {}).get(j0)
        if saved is None or ref.dt_s != dt or ref.t_s.shape[0] != n_out \
                or ref.position_m.shape[1] != n \
                or ref.settings.get("output_interval_s") != out_dt or j0 > n_full:
            raise InputError(f"restart at sample {j0}: the run to restart from has no saved "
                             f"state there, or another step, sampling or train (dt "
                             f"{ref.dt_s:g} s against {dt:g} s, {ref.t_s.shape[0]} samples "
                             f"against {n_out}, {ref.position_m.shape[1]} vehicles against {n})")
        state = saved.copy()
        for dst, src in ((rec_t, ref.t_s), (rec_x, ref.position_m), (rec_v, ref.speed_mps),
                         (rec_f, ref.coupler_force_n), (rec_tr, ref.traction_n),
                         (rec_b, ref.air_brake_n), (rec_bf, ref.brake_fraction)):
            dst[:j0 + 1] = src[:j0 + 1]
        j_first = j0 + 1
        total = j0 * steps_per_output
    else:
        record(0)
    checkpoints = {}
    if checkpoint_every > 0:
        checkpoints[j_first - 1] = state.copy()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_out - 1, unit="sample", desc="1-D pass", leave=False, delay=2.0)
    for j in range(j_first, n_out):
        remaining = steps_per_output if j <= n_full else tail_steps
        while remaining > 0:
            ctl = state.controls
            chunk = remaining
            if ctl.timed_next < len(ctl.timed):
                to_event = int(round((ctl.timed[ctl.timed_next].time_s - state.t_s) / dt))
                if to_event <= 0:
                    state.controls = due_timed(packed, ctl, time_s=state.t_s)
                    continue
                chunk = min(chunk, to_event)
            done = advance_state(packed, state, hints, n_steps=chunk,
                                 trigger_lead_m=next_trigger_m(ctl))
            if done < 0:
                raise SolverError(f"1-D solve diverged at t = {state.t_s:.3f} s "
                                  f"(non-finite speed); try a smaller time step than {dt:g} s")
            remaining -= done
            total += done
            state.controls = due_placed(packed, state.controls, time_s=state.t_s,
                                        lead_m=float(state.x[0]))
        fastest = int(np.argmax(np.abs(state.v)))
        if not np.all(np.isfinite(state.x)) or abs(state.v[fastest]) > SPEED_LIMIT_MPS:
            raise SolverError(f"1-D solve diverged at t = {state.t_s:.3f} s: vehicle "
                              f"{fastest + 1} speed {state.v[fastest]:.3g} m/s; try a smaller "
                              f"time step than {dt:g} s")
        if state.x[0] > route_end_m:
            raise SolverError(f"the lead vehicle passed the end of the route (km "
                              f"{route_end_m / 1e3:.3f}) at t = {state.t_s:.1f} s, before the "
                              f"run's {duration_s:g} s: the route is shorter than the run")
        record(j)
        if checkpoint_every > 0 and j % checkpoint_every == 0 and j <= n_full:
            checkpoints[j] = state.copy()
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    names = ("traction", "dynamic_brake", "air_brake", "running_resistance",
             "curve_resistance", "grade", "couplers")
    return LongitudinalResult(
        t_s=rec_t, position_m=rec_x, speed_mps=rec_v, coupler_force_n=rec_f, traction_n=rec_tr,
        air_brake_n=rec_b, brake_fraction=rec_bf,
        vehicle_names=tuple(vv.name for vv in model.vehicles),
        vehicle_kinds=tuple(vv.kind for vv in model.vehicles),
        masses_kg=packed.vf[kernel.VF_MASS].copy(), lengths_m=2 * packed.vf[kernel.VF_HALF_LEN],
        dt_s=dt, steps=total, energy_j={k: float(e) for k, e in zip(names, state.energy)},
        settings={"dt_s": dt, "output_interval_s": out_dt, "duration_s": duration_s,
                  "simulated_s": float(rec_t[-1]), "start_position_m": start_position_m,
                  "start_speed_mps": start_speed_mps, "grade_sampling": model.grade_sampling,
                  "brake_system": model.brakes.system},
        extremes=state.extremes.copy(), checkpoints=checkpoints or None)
