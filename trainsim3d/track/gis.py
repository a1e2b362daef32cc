"""Reader for GIS track-feature tables (``track.csv`` of a measured-run package).

The format is Table 3 of Chou & Xia (Control Engineering Practice 15, 2007) as fixed in
``docs/measured-run-format.md``: rows ``km,magnitude,type`` with feature types

=====  ==========================  ===========================================================
type   feature                     magnitude
=====  ==========================  ===========================================================
1      beginning of slope          horizontal metres per metre of rise (negative: downhill,
                                   0: level)
2      beginning of curve          curve radius in metres, the sign gives the direction
3      end of curve                0
4 / 5  beginning / end of stop test initial speed in km/h
8      name of a location          text
=====  ==========================  ===========================================================

The result is a plain description (piecewise-constant gradient and curvature by kilometre
point) from which the 1-D profile and the 3-D alignment are both built.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.params.csvfile import cell_float, cell_int, read_csv_table

FEATURE_TYPES = {1: "slope", 2: "curve start", 3: "curve end", 4: "stop test start",
                 5: "stop test end", 8: "location name"}

KM_MIN, KM_MAX = -1.0e4, 1.0e4
"""Kilometre points accepted (km): longer than any railway line, short of an absurd number."""


@dataclass(frozen=True)
class GisFeatures:
    """Piecewise-constant track description read from a GIS feature table.

    ``slope_start_m``/``grade`` give the gradient (rise over run, uphill positive) from each
    start to the next; ``curve_start_m``, ``curve_end_m``, ``curve_radius_m`` give each curve
    (signed radius: positive and negative are the two directions). ``names`` are
    ``(s_m, text)`` location labels; ``stop_tests`` are ``(start_m, end_m, speed_kmh)``.
    """

    source: str
    start_m: float
    end_m: float
    slope_start_m: np.ndarray
    grade: np.ndarray
    curve_start_m: np.ndarray
    curve_end_m: np.ndarray
    curve_radius_m: np.ndarray
    names: tuple = field(default_factory=tuple)
    stop_tests: tuple = field(default_factory=tuple)

    def grade_at(self, s_m):
        """Gradient (rise/run) at kilometre points *s_m* in metres (vectorised)."""
        s_m = np.asarray(s_m, dtype=float)
        idx = np.searchsorted(self.slope_start_m, s_m, side="right") - 1
        return np.where(idx >= 0, self.grade[np.clip(idx, 0, None)], 0.0)

    def curvature_at(self, s_m):
        """Signed curvature 1/R at *s_m* (0 on tangents), vectorised."""
        s_m = np.asarray(s_m, dtype=float)
        out = np.zeros_like(s_m)
        for start, end, radius in zip(self.curve_start_m, self.curve_end_m, self.curve_radius_m):
            out = np.where((s_m >= start) & (s_m < end), 1.0 / radius, out)
        return out


def grade_from_run_per_rise(magnitude: float) -> float:
    """Rise over run from 'horizontal metres per metre of rise' (0 means level).

    A magnitude h means a rise of 1 m per h m horizontally, so tan(theta) = 1/h.
    """
    return 0.0 if magnitude == 0 else 1.0 / magnitude


def read_gis_features(path: str | Path) -> GisFeatures:
    """Read and check a GIS feature table; errors name the file, row and column."""
    path = Path(path)
    table = read_csv_table(path, expected="km,magnitude,type")
    missing = [c for c in ("km", "magnitude", "type") if c not in table.header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}; "
                         f"expected header km,magnitude,type, got {','.join(table.header)}")
    if not table.rows:
        raise InputError(f"{path}: no feature rows")
    slopes_s, slopes_g, c_start, c_end, c_rad, names, stops = [], [], [], [], [], [], []
    open_curve = None
    open_stop = None
    last_km = -math.inf
    kms = []
    for r in range(len(table.rows)):
        where = table.where(r)
        row = {name: table.cell(r, name) for name in ("km", "magnitude", "type")}
        km = cell_float(row["km"], where=f"{where}, column km", what="a kilometre point")
        ftype = cell_int(row["type"], where=f"{where}, column type",
                         what="a feature type (whole number: "
                              + ", ".join(f"{k} {v}" for k, v in FEATURE_TYPES.items()) + ")")
        if not KM_MIN <= km <= KM_MAX:
            raise InputError(f"{where}, column km: {km:g} km is out of range; expected "
                             f"[{KM_MIN:g}, {KM_MAX:g}] km (a unit mistake?)")
        if km < last_km:
            raise InputError(f"{where}: kilometre points must not decrease "
                             f"({km} km after {last_km} km)")
        last_km = km
        kms.append(km)
        s_m = km * 1000.0
        if ftype not in FEATURE_TYPES:
            raise InputError(f"{where}: unknown feature type {ftype}; valid: "
                             + ", ".join(f"{k} ({v})" for k, v in FEATURE_TYPES.items()))
        if ftype == 8:
            names.append((s_m, row["magnitude"]))
            continue
        magnitude = cell_float(row["magnitude"], where=f"{where}, column magnitude",
                               what=f"a number (magnitude of a {FEATURE_TYPES[ftype]})")
        if ftype == 1:
            if magnitude != 0 and abs(magnitude) < 10:
                raise InputError(f"{where}: slope magnitude {magnitude} m per m of rise is a "
                                 "gradient steeper than 10 %; expected |h| >= 10 or 0 (level)")
            slopes_s.append(s_m)
            slopes_g.append(grade_from_run_per_rise(magnitude))
        elif ftype == 2:
            if open_curve is not None:
                raise InputError(f"{where}: curve begins while the curve from "
                                 f"{open_curve[0] / 1000:.3f} km has not ended")
            if abs(magnitude) < 50:
                raise InputError(f"{where}: curve radius {magnitude} m is below 50 m; expected "
                                 "a signed radius in metres with |R| >= 50")
            open_curve = (s_m, magnitude)
        elif ftype == 3:
            if open_curve is None:
                raise InputError(f"{where}: end of curve without a beginning of curve")
            c_start.append(open_curve[0])
            c_end.append(s_m)
            c_rad.append(open_curve[1])
            open_curve = None
        elif ftype == 4:
            open_stop = (s_m, magnitude)
        elif ftype == 5:
            if open_stop is not None:
                stops.append((open_stop[0], s_m, open_stop[1]))
                open_stop = None
    end_m = max(kms) * 1000.0
    if open_curve is not None:
        raise InputError(f"{path}: curve beginning at {open_curve[0] / 1000:.3f} km never ends")
    return GisFeatures(
        source=str(path), start_m=min(kms) * 1000.0, end_m=end_m,
        slope_start_m=np.array(slopes_s, dtype=float), grade=np.array(slopes_g, dtype=float),
        curve_start_m=np.array(c_start, dtype=float), curve_end_m=np.array(c_end, dtype=float),
        curve_radius_m=np.array(c_rad, dtype=float), names=tuple(names), stop_tests=tuple(stops))
