"""Benchmark of the 1-D stepping API against the batch solve, per step.

Run as ``.venv/bin/python benchmarks/bench_stepping.py [--seconds 60] [--repeat 3]``.

The train and driving of ``benchmarks/bench_longitudinal.py`` (2 locomotives + 204 wagons, MT-2
draft gears or ``linear_slack``), simulated for ``--seconds`` once by
:func:`trainsim3d.longitudinal.solver.solve` and once by a Python loop of
``TrainStepper.step(); TrainStepper.commit()`` (what a co-simulation hook does each step,
without external forces), after a warm-up run of each (compilation / cache load). Printed per
set-up: steps, wall seconds (best of ``--repeat``), microseconds per step of each path and
their ratio (the target is at most 2), and whether the two end states are bit-identical.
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


def _batch(model, seconds, dt):
    t0 = time.perf_counter()
    res = solve(model, bench.benchmark_controls(seconds), duration_s=seconds,
                start_position_m=bench.START_POSITION_M, start_speed_mps=bench.START_SPEED_MPS,
                dt_s=dt, output_interval_s=seconds)
    return time.perf_counter() - t0, res


def _stepped(model, seconds, dt, steps):
    stepper = TrainStepper(model, bench.benchmark_controls(seconds),
                           start_position_m=bench.START_POSITION_M,
                           start_speed_mps=bench.START_SPEED_MPS, dt_s=dt)
    step, commit = stepper.step, stepper.commit
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
        commit()
    return time.perf_counter() - t0, stepper


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    head = (f"{'coupler':13s} {'vehicles':>8s} {'steps':>8s} {'batch s':>8s} {'step s':>8s} "
            f"{'batch us':>9s} {'step us':>9s} {'ratio':>6s} {'identical':>9s}")
    print(head)
    print("-" * len(head))
    for coupler in ("mt2_friction", "linear_slack"):
        model = bench.benchmark_train(coupler)
        dt = stable_step_s(model)
        _batch(model, 1.0, dt)  # warm-up: compilation or cache load
        _stepped(model, 1.0, dt, 10)
        wall_b, res = min((_batch(model, args.seconds, dt) for _ in range(args.repeat)),
                          key=lambda r: r[0])
        wall_s, stepper = min((_stepped(model, args.seconds, dt, res.steps)
                               for _ in range(args.repeat)), key=lambda r: r[0])
        same = (np.array_equal(stepper.state.x, res.position_m[-1])
                and np.array_equal(stepper.state.v, res.speed_mps[-1])
                and np.array_equal(stepper.state.coupler_force_n, res.coupler_force_n[-1]))
        us_b = 1e6 * wall_b / res.steps
        us_s = 1e6 * wall_s / res.steps
        print(f"{coupler:13s} {model.n_vehicles:8d} {res.steps:8d} {wall_b:8.2f} {wall_s:8.2f} "
              f"{us_b:9.2f} {us_s:9.2f} {us_s / us_b:6.2f} {str(same):>9s}")


if __name__ == "__main__":
    main()
