"""Cost of the 3-D energy account (:mod:`trainsim3d.mbs.energy`) on a braking run.

Run: ``.venv/bin/python benchmarks/bench_mbs_energy.py [--duration S] [--repeat N]``.
One loaded C80 on level tangent at 60 km/h under a full service application (35 force
elements: contacts, shoes, wedges, springs, centre plates, side bearings, primary), run
without and with the account, alternately, *repeat* times each. Prints CPU seconds per run
(settle of 0.5 s included), the ratio and the machine's load.

Measured 2026-12-22, 1 s after a 0.5 s settle (a scratch run at load 8, this script at load
16; CPU times, little affected by the load):

| variant      | CPU s (load 8) | CPU s (load 16) |
|--------------|----------------|-----------------|
| plain        | 2.1            | 2.36            |
| with account | 5.4            | 5.79            |

The account reads about 4 outputs per element at each step's end and 2 (forces) at its start
(Exudyn's ``GetObjectOutput``, about 10 us each here): it is for tests and studies, not for
production runs.
"""

from __future__ import annotations

import argparse
import os
import time

from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake
from trainsim3d.mbs.energy import consist_energy_account
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route


def run_once(duration_s: float, with_account: bool) -> float:
    spec = load_vehicle("c80")
    settings = track3d_from_table({"settle_s": 0.5, "output_interval_s": 0.05,
                                   "speed_control": False}, where="bench [track3d]")
    b = spec.brake
    shoe = ShoeBrake.from_brake_spec(b)
    signal = BrakeSignal.from_brake_spec(b, [(0.0, 1.0)])
    consist = build_consist([ConsistVehicle(name="c80", wagon=load_mbs_wagon("c80"),
                                            length_m=spec.length_m)],
                            load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=60.0 / 3.6, brakes=[(shoe, signal)])
    account = consist_energy_account(consist, start_s=0.0) if with_account else None
    started = time.process_time()
    consist.run(duration_s, output_interval_s=0.05)
    cpu = time.process_time() - started
    if account is not None:
        account.close()
    return cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    run_once(0.05, False)  # tables and compiled kernels built once
    times = {False: [], True: []}
    for _ in range(args.repeat):
        for with_account in (False, True):
            times[with_account].append(run_once(args.duration, with_account))
    plain, account = min(times[False]), min(times[True])
    print(f"load average {os.getloadavg()[0]:.1f}; {args.duration:g} s after a 0.5 s settle")
    print("| variant      | CPU s |")
    print("|--------------|-------|")
    print(f"| plain        | {plain:5.2f} |")
    print(f"| with account | {account:5.2f} |")
    print(f"ratio {account / plain:.2f}")


if __name__ == "__main__":
    main()
