"""Reconciling the control log with the record: resampling, noise levels, kilometre offset.

The handwritten control log and the electronic record share one piece of information: the
speed. Chou & Xia (2007, section 3.3.1) reconcile the two data sets "via the common speed
information found in both"; :func:`estimate_offset_km` does that automatically: the speed the
technician wrote at control-log point ``km`` must equal the recorded speed at the true point
``km - offset_km``, so the offset is the shift that best matches the two speed curves.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.units import mps_to_kmh
from trainsim3d.validation.package import MeasuredRun

MAD_TO_SIGMA = 1.4826  # standard deviation of a Gaussian per median absolute deviation


def resample(time_s: np.ndarray, values: np.ndarray, at_time_s: np.ndarray) -> np.ndarray:
    """Linear interpolation of a series at other times (the ends are held)."""
    return np.interp(np.asarray(at_time_s, float), np.asarray(time_s, float),
                     np.asarray(values, float))


def value_at_position(distance_km: np.ndarray, values: np.ndarray,
                      at_km: np.ndarray) -> np.ndarray:
    """Values of a series at kilometre points (``distance_km`` non-decreasing; NaN outside).

    Standstill (repeated kilometre points) keeps the first sample at that point.
    """
    d = np.asarray(distance_km, float)
    keep = np.concatenate([[True], np.diff(d) > 0])
    out = np.interp(np.asarray(at_km, float), d[keep], np.asarray(values, float)[keep])
    return np.where((np.asarray(at_km) < d[0]) | (np.asarray(at_km) > d[-1]), np.nan, out)


def noise_sigma(values: np.ndarray) -> float:
    """Robust white-noise level of a sampled series.

    The second difference of a smooth signal plus white noise of deviation s has deviation
    ``s * sqrt(6)``; the median absolute deviation makes the estimate insensitive to the few
    fast transients (slack action) of the true signal.
    """
    y = np.asarray(values, float)
    if y.size < 5:
        raise InputError(f"noise estimate needs at least 5 samples, got {y.size}")
    d2 = np.diff(y, 2)
    return float(MAD_TO_SIGMA * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


@dataclass(frozen=True)
class OffsetEstimate:
    """Kilometre offset of the control log (control km = true km + offset_km)."""

    offset_km: float
    rms_mismatch_kmh: float  # speed mismatch at the best offset
    rms_mismatch_zero_kmh: float  # speed mismatch without an offset
    rows_used: int
    offsets_km: np.ndarray  # the scanned offsets
    mismatch_kmh: np.ndarray  # RMS speed mismatch at each scanned offset


def estimate_offset_km(run: MeasuredRun, *, max_offset_km: float = 5.0,
                       step_km: float = 0.01) -> OffsetEstimate:
    """Offset between the control log and the record from their common speed information.

    Scans offsets on a grid (coarse to fine: ``step_km``, then a tenth of it around the best)
    and returns the one where the logged speeds best match the recorded speed at
    ``km - offset``. Rows falling outside the record count at the mismatch of the worst row,
    so that an offset cannot win by pushing rows out of the record.
    """
    # kilometres and km/h: the offset and the mismatch are reported in the log's units
    c_km = run.controls["position_m"] / 1000.0
    c_v = mps_to_kmh(run.controls["speed_mps"])
    d = run.recorded["position_m"] / 1000.0
    v = mps_to_kmh(run.recorded["speed_mps"])

    def mismatch(offsets):
        out = np.empty(len(offsets))
        for j, off in enumerate(offsets):
            rec = value_at_position(d, v, c_km - off)
            err = np.abs(rec - c_v)
            inside = np.isfinite(err)
            if inside.sum() < max(2, len(c_km) // 3):
                out[j] = np.inf
                continue
            worst = np.max(err[inside])
            err = np.where(inside, err, worst)
            out[j] = float(np.sqrt(np.mean(err ** 2)))
        return out

    coarse = np.arange(-max_offset_km, max_offset_km + 0.5 * step_km, step_km)
    m_coarse = mismatch(coarse)
    if not np.any(np.isfinite(m_coarse)):
        raise InputError(f"{run.path}: controls.csv and recorded.csv share no kilometre range "
                         f"within +-{max_offset_km:g} km; cannot reconcile them")
    best = coarse[int(np.argmin(m_coarse))]
    fine = np.arange(best - step_km, best + step_km + 1e-9, step_km / 10.0)
    m_fine = mismatch(fine)
    j = int(np.argmin(m_fine))
    zero = mismatch(np.array([0.0]))[0]
    used = int(np.isfinite(value_at_position(d, v, c_km - fine[j])).sum())
    return OffsetEstimate(offset_km=float(fine[j]), rms_mismatch_kmh=float(m_fine[j]),
                          rms_mismatch_zero_kmh=float(zero), rows_used=used,
                          offsets_km=coarse, mismatch_kmh=m_coarse)


def split_blocks(time_s: np.ndarray, *, block_s: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the fitting part and the held-out part of a record.

    Alternate blocks of ``block_s`` seconds go to each part, so both parts cover the whole
    route (a fault or an adhesion zone is seen by both) while sharing no sample.
    """
    t = np.asarray(time_s, float)
    block = np.floor((t - t[0]) / block_s).astype(int)
    fit = block % 2 == 0
    return fit, ~fit


def noise_floor_sigma(values: np.ndarray, time_s: np.ndarray, *, block_s: float = 30.0,
                      quantile: float = 0.2) -> float:
    """White-noise level of a series whose true signal jitters over much of the record.

    :func:`noise_sigma` over the whole record counts the true signal's fast jitter (e.g. the
    slack action of a lightly damped coupler chain) as noise when the jitter fills most of
    the record. Here :func:`noise_sigma` is taken per block of ``block_s`` seconds and the
    ``quantile`` of the block values is returned (never above the whole-record value): the
    quiet blocks (steady running) show the recorder's noise alone.
    """
    y = np.asarray(values, float)
    t = np.asarray(time_s, float)
    whole = noise_sigma(y)
    block = np.floor((t - t[0]) / block_s).astype(int)
    per_block = [noise_sigma(y[block == b]) for b in np.unique(block)
                 if np.count_nonzero(block == b) >= 10]
    if not per_block:
        return whole
    return float(min(whole, np.quantile(per_block, quantile)))
