"""Comparing a simulation with the record: residual series and their statistics.

Pure functions over arrays: residual = record - simulation, sampled at the recorded times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trainsim3d.units import mps_to_kmh
from trainsim3d.validation.package import MeasuredRun
from trainsim3d.validation.replay import ReplayResult

CHANNELS = ("speed_kmh", "coupler_A_kN")


@dataclass(frozen=True)
class Residuals:
    """Record minus simulation at the recorded times."""

    time_s: np.ndarray
    distance_km: np.ndarray  # recorded (precise) kilometre point of the lead vehicle
    speed_kmh: np.ndarray
    coupler_a_kn: np.ndarray

    def channel(self, name: str) -> np.ndarray:
        return self.speed_kmh if name == "speed_kmh" else self.coupler_a_kn


def record_channels(run: MeasuredRun) -> dict:
    """The record in the units the comparison reports (the format's: s, km, km/h, kN):
    ``time_s``, ``distance_km``, ``speed_kmh``, ``coupler_A_kN``."""
    rec = run.recorded
    return {"time_s": rec["time_s"], "distance_km": rec["position_m"] / 1000.0,
            "speed_kmh": mps_to_kmh(rec["speed_mps"]), "coupler_A_kN": rec["coupler_A_n"] / 1000.0}


def residuals(run: MeasuredRun, sim: ReplayResult) -> Residuals:
    n = len(sim.time_s)
    rec = record_channels(run)
    return Residuals(time_s=rec["time_s"][:n].copy(), distance_km=rec["distance_km"][:n].copy(),
                     speed_kmh=rec["speed_kmh"][:n] - sim.speed_kmh,
                     coupler_a_kn=rec["coupler_A_kN"][:n] - sim.coupler_a_kn)


def rmse(values: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Root mean square of a residual series (optionally over a mask)."""
    y = np.asarray(values, float)
    if mask is not None:
        y = y[mask]
    return float(np.sqrt(np.mean(y ** 2))) if y.size else float("nan")


def peak_error(values: np.ndarray, time_s: np.ndarray, distance_km: np.ndarray) -> dict:
    """Largest absolute residual, with its sign, time and kilometre point."""
    j = int(np.argmax(np.abs(values)))
    return {"value": float(values[j]), "time_s": float(time_s[j]),
            "distance_km": float(distance_km[j])}


def error_summary(res: Residuals) -> dict:
    """RMSE and peak errors of both channels (the names of ``replay_errors`` plus peaks)."""
    return {"speed_rmse_kmh": rmse(res.speed_kmh),
            "coupler_A_rmse_kN": rmse(res.coupler_a_kn),
            "speed_peak_kmh": peak_error(res.speed_kmh, res.time_s, res.distance_km),
            "coupler_A_peak_kN": peak_error(res.coupler_a_kn, res.time_s, res.distance_km)}


def by_position(res: Residuals, *, bin_km: float = 1.0) -> dict:
    """RMS residual of each channel in kilometre bins along the route.

    Returns ``{"km_from": [...], "km_to": [...], "samples": [...], "speed_rmse_kmh": [...],
    "coupler_A_rmse_kN": [...]}`` with bins aligned on multiples of ``bin_km``.
    """
    d = res.distance_km
    lo = np.floor(d.min() / bin_km) * bin_km
    edges = np.arange(lo, d.max() + bin_km, bin_km)
    if edges.size < 2:
        edges = np.array([lo, lo + bin_km])
    idx = np.clip(np.searchsorted(edges, d, side="right") - 1, 0, edges.size - 2)
    out = {"km_from": [], "km_to": [], "samples": [], "speed_rmse_kmh": [],
           "coupler_A_rmse_kN": []}
    for b in range(edges.size - 1):
        m = idx == b
        if not m.any():
            continue
        out["km_from"].append(float(edges[b]))
        out["km_to"].append(float(edges[b + 1]))
        out["samples"].append(int(m.sum()))
        out["speed_rmse_kmh"].append(rmse(res.speed_kmh, m))
        out["coupler_A_rmse_kN"].append(rmse(res.coupler_a_kn, m))
    return out


def concentration(res: Residuals, *, bin_km: float = 1.0, top: int = 3) -> list[dict]:
    """The kilometre bins holding most of the squared residual (both channels, each scaled
    by its own total), largest first, with the share of the total each holds."""
    table = by_position(res, bin_km=bin_km)
    n = np.array(table["samples"], float)
    shares = np.zeros(n.size)
    for name in ("speed_rmse_kmh", "coupler_A_rmse_kN"):
        sq = np.array(table[name]) ** 2 * n
        total = sq.sum()
        if total > 0:
            shares += 0.5 * sq / total
    order = np.argsort(-shares)[:top]
    return [{"km_from": table["km_from"][j], "km_to": table["km_to"][j],
             "share": float(shares[j]), "speed_rmse_kmh": table["speed_rmse_kmh"][j],
             "coupler_A_rmse_kN": table["coupler_A_rmse_kN"][j]} for j in order]


def normalised_mse(res: Residuals, sigma: dict, mask: np.ndarray | None = None, *,
                   channels=CHANNELS) -> float:
    """Sum over *channels* of the mean squared residual divided by the channel's noise
    variance (a chi-square per sample; 2.0 when both channels are pure noise of the given
    levels)."""
    total = 0.0
    for name in channels:
        y = res.channel(name)
        if mask is not None:
            y = y[mask[:y.size]]
        total += float(np.mean(y ** 2)) / sigma[name] ** 2
    return total


def max_gain_interval(gain: np.ndarray) -> tuple[int, int, float]:
    """Contiguous run of samples with the largest summed gain (Kadane's maximum subarray).

    Returns ``(first, last, total)`` (inclusive indices); ``total`` is 0 and the interval
    empty-like ``(0, 0)`` only if every gain is <= 0 (then the single best sample is given).
    """
    g = np.asarray(gain, float)
    if g.size == 0:
        return 0, 0, 0.0
    best, best_i, best_j = -np.inf, 0, 0
    run_sum, run_i = 0.0, 0
    for j, value in enumerate(g):
        if run_sum <= 0.0:
            run_sum, run_i = value, j
        else:
            run_sum += value
        if run_sum > best:
            best, best_i, best_j = run_sum, run_i, j
    return best_i, best_j, float(best)


JITTER_WINDOW_S = 5.0  # moving-average window whose complement is the "jitter" band


def high_pass(values: np.ndarray, *, window: int) -> np.ndarray:
    """Series minus its centred moving average over *window* samples (ends held)."""
    y = np.asarray(values, float)
    w = max(int(window) | 1, 3)  # odd, at least 3
    padded = np.pad(y, w // 2, mode="edge")
    return y - np.convolve(padded, np.ones(w) / w, mode="valid")


def jitter_power(values: np.ndarray, block: np.ndarray, *, window: int) -> np.ndarray:
    """Mean square of the high-pass series in each block (``block`` = block index of each
    sample, 0..n-1); blocks without samples give NaN."""
    h = high_pass(values, window=window) ** 2
    b = np.asarray(block)[:h.size]
    n = int(np.max(block)) + 1
    count = np.bincount(b, minlength=n).astype(float)
    total = np.bincount(b, weights=h, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def jitter_level_shift(record_power: np.ndarray, sim_power: np.ndarray, noise_power: float,
                       blocks: np.ndarray) -> float:
    """Mean over *blocks* of ``d_b = log(P_rec + pn) - log(P_sim + 2 pn)`` (see
    :func:`jitter_mismatch`): positive when the simulation jitters less than the record."""
    rec = np.log(record_power + noise_power)
    sim = np.log(sim_power + 2.0 * noise_power)
    m = np.asarray(blocks, bool)[:sim.size] & np.isfinite(sim) & np.isfinite(rec[:sim.size])
    return float(np.mean(rec[:sim.size][m] - sim[m])) if m.any() else 0.0


def jitter_mismatch(record_power: np.ndarray, sim_power: np.ndarray, noise_power: float,
                    blocks: np.ndarray) -> float:
    """Squared mean log ratio of the jitter levels of record and simulation over *blocks* (a
    boolean mask of blocks), plus its squared standard error.

    Per block ``b`` the level difference is ``d_b = log(P_rec + pn) - log(P_sim + 2 pn)``:
    the record's power holds its noise (``pn``, the high-pass power of the recorder's white
    noise), the simulation's gets the same added, and both get ``pn`` more so that blocks
    whose jitter is below the noise weigh little. The result is ``mean(d)^2 + var(d) / n``:
    the mean square error of the level shift estimated from the ``n`` blocks. A level shift
    common to the blocks (too much or too little damping everywhere) adds to it; which of two
    chaotic realisations of slack action is compared (the block-to-block scatter) only enters
    through the standard error, which shrinks with more blocks.
    """
    rec = np.log(record_power + noise_power)
    sim = np.log(sim_power + 2.0 * noise_power)
    m = np.asarray(blocks, bool)[:sim.size] & np.isfinite(sim) & np.isfinite(rec[:sim.size])
    if not m.any():
        return 0.0
    d = rec[:sim.size][m] - sim[m]
    spread = float(np.var(d, ddof=1)) / d.size if d.size > 1 else 0.0
    return float(np.mean(d)) ** 2 + spread
