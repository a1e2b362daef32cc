"""Worst-coupler finder: which coupler carries the largest tension and compression, when and
where, and the ranking of all couplers (it feeds the choice of the 3-D window)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from trainsim3d.longitudinal.kernel import (EX_MAX_N, EX_MAX_POS, EX_MAX_T, EX_MIN_N, EX_MIN_POS,
                                            EX_MIN_T)
from trainsim3d.longitudinal.result import LongitudinalResult


@dataclass(frozen=True)
class CouplerExtreme:
    """Extreme force of one coupler. ``coupler`` is 1-based (coupler k joins vehicles k and
    k+1); ``position_m`` is the kilometre point of the coupler at that moment."""

    coupler: int
    kind: str  # "tension" or "compression"
    force_n: float
    time_s: float
    position_m: float
    front_vehicle: str
    rear_vehicle: str

    def as_dict(self) -> dict:
        return asdict(self)


def _coupler_position_m(result: LongitudinalResult, sample: int, k: int) -> float:
    # coupler point: rear end of the front vehicle
    return float(result.position_m[sample, k] - 0.5 * result.lengths_m[k])


def coupler_extremes(result: LongitudinalResult) -> tuple[list[CouplerExtreme],
                                                          list[CouplerExtreme]]:
    """Largest tension and largest compression of every coupler (two lists, coupler order).

    From the extremes the solver tracked at every step when the result has them (a peak
    between two output samples counts), else from the output samples.
    """
    forces = result.coupler_force_n
    tension, compression = [], []
    ex = result.extremes
    for k in range(forces.shape[1]):
        names = (result.vehicle_names[k], result.vehicle_names[k + 1])
        if ex is not None:
            tension.append(CouplerExtreme(k + 1, "tension", float(max(ex[EX_MAX_N, k], 0.0)),
                                          float(ex[EX_MAX_T, k]), float(ex[EX_MAX_POS, k]),
                                          *names))
            compression.append(CouplerExtreme(k + 1, "compression",
                                              float(min(ex[EX_MIN_N, k], 0.0)),
                                              float(ex[EX_MIN_T, k]), float(ex[EX_MIN_POS, k]),
                                              *names))
            continue
        i_t = int(np.argmax(forces[:, k]))
        i_c = int(np.argmin(forces[:, k]))
        tension.append(CouplerExtreme(k + 1, "tension", float(max(forces[i_t, k], 0.0)),
                                      float(result.t_s[i_t]), _coupler_position_m(result, i_t, k),
                                      *names))
        compression.append(CouplerExtreme(k + 1, "compression", float(min(forces[i_c, k], 0.0)),
                                          float(result.t_s[i_c]),
                                          _coupler_position_m(result, i_c, k), *names))
    return tension, compression


def worst_couplers(result: LongitudinalResult) -> dict:
    """The coupler with the largest tension, the one with the largest compression, and the
    ranking of all couplers by their largest absolute force (1-based coupler numbers).

    A train of one vehicle has no coupler: ``tension`` and ``compression`` are ``None`` and
    the lists are empty.
    """
    if result.coupler_force_n.shape[1] == 0:
        return {"tension": None, "compression": None, "ranking": [], "all_tension": [],
                "all_compression": []}
    tension, compression = coupler_extremes(result)
    worst_t = max(tension, key=lambda e: e.force_n)
    worst_c = min(compression, key=lambda e: e.force_n)
    peak = [max(t.force_n, -c.force_n) for t, c in zip(tension, compression)]
    order = np.argsort(peak)[::-1]
    ranking = [{"rank": r + 1, "coupler": int(k) + 1, "peak_abs_force_n": float(peak[k]),
                "max_tension_n": tension[k].force_n, "max_compression_n": compression[k].force_n}
               for r, k in enumerate(order)]
    return {"tension": worst_t, "compression": worst_c, "ranking": ranking,
            "all_tension": tension, "all_compression": compression}


def write_worst_table(worst: dict, path) -> None:
    """CSV of every coupler's extremes, ranked by the largest absolute force."""
    t_by = {e.coupler: e for e in worst["all_tension"]}
    c_by = {e.coupler: e for e in worst["all_compression"]}
    lines = ["rank,coupler,front_vehicle,rear_vehicle,max_tension_kN,tension_time_s,"
             "tension_position_km,max_compression_kN,compression_time_s,compression_position_km"]
    for row in worst["ranking"]:
        t, c = t_by[row["coupler"]], c_by[row["coupler"]]
        lines.append(f"{row['rank']},{row['coupler']},{t.front_vehicle},{t.rear_vehicle},"
                     f"{t.force_n / 1e3:.2f},{t.time_s:.2f},{t.position_m / 1e3:.4f},"
                     f"{c.force_n / 1e3:.2f},{c.time_s:.2f},{c.position_m / 1e3:.4f}")
    with open(path, "w") as handle:
        handle.write("\n".join(lines) + "\n")
