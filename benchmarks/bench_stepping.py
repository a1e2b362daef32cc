"""Benchmark of the 1-D stepping API against the batch solve, per step.

Run as ``.venv/bin/python benchmarks/bench_stepping.py [--seconds 60] [--repeat 5]``.

The train and driving of ``benchmarks/bench_longitudinal.py`` (2 locomotives + 204 wagons, MT-2
draft gears or ``linear_slack``), simulated for ``--seconds`` once by
:func:`trainsim3d.longitudinal.solver.solve` and once by a Python loop of
``TrainStepper.step(); TrainStepper.commit()`` (what a co-simulation hook does each step,
without external forces), after a warm-up run of each (compilation / cache load). Printed per
set-up: steps, CPU seconds of the process (``time.process_time``, best of ``--repeat``
interleaved runs of each, so that both paths see the same machine load), microseconds per
step of each path, their ratio (best against best, and the median of the ``--repeat``
pairwise ratios), the limit of 2 and whether it is met, and whether the two end states are
bit-identical.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np

from trainsim3d.longitudinal.solver import solve, stable_step_s
from trainsim3d.longitudinal.stepping import TrainStepper

_BENCH = Path(__file__).resolve().parent / "bench_longitudinal.py"
_spec = importlib.util.spec_from_file_location("bench_longitudinal", _BENCH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


RATIO_LIMIT = 2.0


def _batch(model, seconds, dt):
    t0 = time.process_time()
    res = solve(model, bench.benchmark_controls(seconds), duration_s=seconds,
                start_position_m=bench.START_POSITION_M, start_speed_mps=bench.START_SPEED_MPS,
                dt_s=dt, output_interval_s=seconds)
    return time.process_time() - t0, res


def _stepped(model, seconds, dt, steps):
    stepper = TrainStepper(model, bench.benchmark_controls(seconds),
                           start_position_m=bench.START_POSITION_M,
                           start_speed_mps=bench.START_SPEED_MPS, dt_s=dt)
    step, commit = stepper.step, stepper.commit
    t0 = time.process_time()
    for _ in range(steps):
        step()
        commit()
    return time.process_time() - t0, stepper


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    head = (f"{'coupler':13s} {'vehicles':>8s} {'steps':>8s} {'batch s':>8s} {'step s':>8s} "
            f"{'batch us':>9s} {'step us':>9s} {'ratio':>6s} {'median':>6s} {'limit':>6s} "
            f"{'met':>4s} {'identical':>9s}")
    print(head)
    print("-" * len(head))
    for coupler in ("mt2_friction", "linear_slack"):
        model = bench.benchmark_train(coupler)
        dt = stable_step_s(model)
        _batch(model, 1.0, dt)  # warm-up: compilation or cache load
        _stepped(model, 1.0, dt, 10)
        # interleaved repeats (batch, stepping, batch, ...), best of each: on a loaded machine
        # both paths then see the same load
        runs_b, runs_s = [], []
        for _ in range(args.repeat):
            runs_b.append(_batch(model, args.seconds, dt))
            runs_s.append(_stepped(model, args.seconds, dt, runs_b[-1][1].steps))
        cpu_b, res = min(runs_b, key=lambda r: r[0])
        cpu_s, stepper = min(runs_s, key=lambda r: r[0])
        median = float(np.median([s[0] / b[0] for b, s in zip(runs_b, runs_s)]))
        same = (np.array_equal(stepper.state.x, res.position_m[-1])
                and np.array_equal(stepper.state.v, res.speed_mps[-1])
                and np.array_equal(stepper.state.coupler_force_n, res.coupler_force_n[-1]))
        us_b = 1e6 * cpu_b / res.steps
        us_s = 1e6 * cpu_s / res.steps
        ratio = us_s / us_b
        print(f"{coupler:13s} {model.n_vehicles:8d} {res.steps:8d} {cpu_b:8.2f} {cpu_s:8.2f} "
              f"{us_b:9.2f} {us_s:9.2f} {ratio:6.2f} {median:6.2f} {RATIO_LIMIT:6.2f} "
              f"{'yes' if ratio <= RATIO_LIMIT else 'no':>4s} {str(same):>9s}")


if __name__ == "__main__":
    main()
