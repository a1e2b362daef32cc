"""TRAIN_TRACK_2016 section 6.1 (Figure 20a): maximum coupler force along the 20 000 t combined
train (4 x (SS4 + 51 C80)) in emergency braking from 75 km/h on -12 permille.

Run as ``.venv/bin/python examples/combined_train_emergency.py``.

The paper reports the test's maxima falling from the front towards the tail and its model within
10 % of them; it gives neither the brake-signal arrangement of the combined train nor the
figure's numbers. ``scenarios/combined_train_emergency.toml`` states the arrangement we use: the train descends held
by the locomotives' electric brakes; at the emergency application the lead locomotive vents the
brake pipe at once, the three radio-controlled remote locomotives vent it ``remote_delay_s``
later, and the electric brakes drop out. This script runs that scenario under each signal
arrangement and prints the largest compression in each locomotive group (52 couplers), as the
mean over a small ensemble of start speeds: the slack dynamics are chaotic (see
``trainsim3d.longitudinal.solver``), so a single run's maxima carry a scatter of 5-20 kN.

Measured (5 start speeds 68.00-68.20 km/h, shipped vehicle data):

    venting        delay   group 1   group 2   group 3   group 4  (max compression, kN)
    front only       -          992      1772      2115      2084   rises towards the rear
    all locos       0.0 s       293       367       389       346   nearly uniform
    all locos       1.0 s       339       367       389       346
    all locos       2.0 s       520       482       399       346   falls front -> tail
    all locos       3.0 s       625       695       588       346

(ensemble standard deviations 4-28 kN). The falling shape needs the radio delay: while the lead
group brakes alone, every group behind it runs in, so group k is loaded by the mass of the
groups behind it. Front-only venting (a pneumatic wave over 2.8 km) puts the maximum in the
rear half instead, synchronous venting leaves the groups alike, and a 3 s delay already moves
the largest value to group 2. Group 4's maximum (346 kN) is the compression the electric brake
of the last locomotive held before the application. Published delays of radio distributed-power
links are of the order of one to a few seconds; 2 s is our assumption, not a number from the
paper. The values depend on the machine only through round-off (chaos); the ordering does not.

References
----------
TRAIN_TRACK_2016
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trainsim3d.scenario import load_scenario, run_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "combined_train_emergency.toml"
CASES = (("front", 0.0), ("locomotives", 0.0), ("locomotives", 1.0), ("locomotives", 2.0),
         ("locomotives", 3.0))
START_OFFSETS_KMH = (0.0, 0.05, 0.10, 0.15, 0.20)
EMERGENCY_AT_S = 30.0


def group_compression_maxima_kn(result, after_s: float, group_size: int = 52) -> list[float]:
    """Largest compression (kN, positive) of each group of ``group_size`` couplers after
    ``after_s``."""
    after = result.t_s >= after_s
    compression = -result.coupler_force_n[after].min(axis=0) / 1e3
    n_groups = int(np.ceil(compression.size / group_size))
    return [float(compression[g * group_size:(g + 1) * group_size].max()) for g in range(n_groups)]


def ensemble_group_maxima_kn(scenario, initiation: str, delay_s: float,
                             offsets_kmh=START_OFFSETS_KMH) -> np.ndarray:
    """Group maxima for each start speed offset: array (len(offsets_kmh), groups). Each run is
    the scenario with the venting arrangement and the start speed overridden."""
    start_kmh = float(scenario.raw["scenario"]["start_speed_kmh"])
    rows = []
    for offset_kmh in offsets_kmh:
        run = run_scenario(scenario, overrides={"brakes.initiation": initiation,
                                                "brakes.remote_delay_s": delay_s,
                                                "scenario.start_speed_kmh":
                                                    start_kmh + offset_kmh})
        rows.append(group_compression_maxima_kn(run.result, EMERGENCY_AT_S))
    return np.array(rows)


def main() -> None:
    scenario = load_scenario(SCENARIO)
    print(f"{'venting':12s} {'delay s':>7s}  max compression per group, ensemble mean (sd), kN")
    for initiation, delay_s in CASES:
        maxima = ensemble_group_maxima_kn(scenario, initiation, delay_s)
        cells = " ".join(f"{m:6.0f} ({s:3.0f})" for m, s in zip(maxima.mean(0), maxima.std(0)))
        print(f"{initiation:12s} {delay_s:7.1f}  {cells}")


if __name__ == "__main__":
    main()
