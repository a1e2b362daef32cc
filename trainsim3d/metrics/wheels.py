"""Per-wheel maxima of a 3-D run, from its wheel-force histories (the ``metrics.json`` entries).

Histories are keyed by the output names of the 3-D runs: ``v{V}_ws{W}_{left|right}_{Q|Y}_kN``
(V: 1-based consist place, W: wheelset from the vehicle's front; Q the wheel load, Y the
lateral force on the wheel, positive left, both in the track frame). For each wheel:

* ``max_Q_kN``, ``max_Y_kN`` (largest magnitude of Y, signed as it occurred);
* ``max_derailment_coefficient``: the largest flange-climb ratio of that wheel (``-Y/Q`` on the
  left wheel, ``+Y/Q`` on the right, :func:`~trainsim3d.metrics.wheel_rail.
  derailment_coefficient`), raw and as the EN 14363 2 m sliding mean where the run gives the
  travelled distance;
* ``max_unloading_rate``: the largest ``(Qbar - Q)/Qbar`` against the wheelset's two-wheel mean.

References
----------
EN_14363
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.metrics.wheel_rail import (derailment_coefficient, sliding_mean_distance,
                                           sliding_mean_time, unloading_rate)

MAX_SAMPLE_FOR_50MS_S = 0.01
"""Coarsest sampling at which a 50 ms sliding mean is taken (at least five samples a window)."""

WHEEL_COLUMN = re.compile(r"^v(\d+)_ws(\d+)_(left|right)_(Q|Y)_kN$")


def wheel_columns(columns) -> list[tuple[int, int, str]]:
    """The wheels ``(vehicle, wheelset, side)`` that have both a Q and a Y column, sorted."""
    found: dict[tuple[int, int, str], set[str]] = {}
    for name in columns:
        m = WHEEL_COLUMN.match(name)
        if m:
            found.setdefault((int(m[1]), int(m[2]), m[3]), set()).add(m[4])
    incomplete = [k for k, v in found.items() if v != {"Q", "Y"}]
    if incomplete:
        v, w, side = incomplete[0]
        raise InputError(f"wheel v{v}_ws{w}_{side} has only a "
                         f"{''.join(found[incomplete[0]])} column; both Q and Y are needed")
    return sorted(found, key=lambda k: (k[0], k[1], k[2] != "left"))


def wheel_maxima(histories: Mapping[str, np.ndarray], *, distance_m=None,
                 outer_side: str | None = None, min_load_n: float = 1000.0) -> list[dict]:
    """One ``metrics.json`` wheel entry per wheel of *histories*.

    ``outer_side`` (``"left"``/``"right"``) marks the outer rail of the run's curve, if any.
    With ``distance_m`` the entries carry the 2 m sliding mean of Y/Q (EN 14363); with a
    ``time_s`` history sampled at least every :data:`MAX_SAMPLE_FOR_50MS_S` the 50 ms sliding
    mean (AAR M-1001 Chapter XI); a coarser record does not resolve 50 ms, and the metric is
    left out (the criterion then says "not judged", never a silent pass).
    """
    time_s = histories.get("time_s")
    fine_time = None
    if time_s is not None:
        t = np.asarray(time_s, dtype=float)
        if t.size >= 2 and float(np.max(np.diff(t))) <= MAX_SAMPLE_FOR_50MS_S * (1 + 1e-9):
            fine_time = t
    entries = []
    for vehicle, wheelset, side in wheel_columns(histories):
        base = f"v{vehicle}_ws{wheelset}"
        q = np.asarray(histories[f"{base}_{side}_Q_kN"], dtype=float) * 1e3
        y = np.asarray(histories[f"{base}_{side}_Y_kN"], dtype=float) * 1e3
        other = "right" if side == "left" else "left"
        q_other = np.asarray(histories[f"{base}_{other}_Q_kN"], dtype=float) * 1e3
        if q.size == 0:
            raise InputError(f"wheel {base}_{side}: the run has no samples")
        dc = derailment_coefficient(y, q, side=side, min_load_n=min_load_n)
        entry = {
            "vehicle": vehicle, "wheelset": wheelset, "side": side,
            "outer": None if outer_side is None else side == outer_side,
            "max_Q_kN": float(q.max() / 1e3),
            "max_Y_kN": float(y[int(np.argmax(np.abs(y)))] / 1e3),
            "max_derailment_coefficient": float(dc.max()),
            "max_unloading_rate": float(np.nanmax(unloading_rate(q, q_other))),
            "wheel_lifted": bool(np.any(q < min_load_n)),
        }
        if distance_m is not None:
            entry["max_derailment_coefficient_2m"] = float(
                sliding_mean_distance(dc, np.asarray(distance_m, dtype=float),
                                      window_m=2.0).max())
        if fine_time is not None:
            entry["max_derailment_coefficient_50ms"] = float(
                sliding_mean_time(dc, fine_time, window_s=0.05).max())
        entries.append(entry)
    return entries
