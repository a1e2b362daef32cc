"""Track as the 1-D train sees it: sine of the gradient and curvature along the kilometre point.

Both are stored as piecewise-linear functions of ``s_m`` (a breakpoint may repeat to encode a
step, as GIS tables have), together with their running integrals, so the solver can take either
the value at a vehicle's centre or its exact average over the vehicle's length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from trainsim3d.errors import InputError

MAX_PROFILE_POINTS = 50_000_000  # 1 m sampling of 50 000 km: 2 GB of profile arrays


@dataclass(frozen=True)
class TrackProfile:
    """Piecewise-linear ``sin(theta)`` and ``|curvature|`` against ``s_m``.

    ``s_m`` non-decreasing (repeats mark steps), values at the breakpoints; ``*_integral`` the
    running integrals from ``s_m[0]``; ``elevation_m`` equals the integral of ``sin(theta)``.
    """

    s_m: np.ndarray
    sin_grade: np.ndarray
    abs_curvature_per_m: np.ndarray
    sin_grade_integral: np.ndarray
    curvature_integral: np.ndarray
    source: str = ""

    @property
    def start_m(self) -> float:
        return float(self.s_m[0])

    @property
    def end_m(self) -> float:
        return float(self.s_m[-1])

    def sin_grade_at(self, s_m, *, half_length_m=0.0):
        """``sin(theta)`` at ``s_m``, or its exact mean over ``s_m +- half_length_m``."""
        return self._lookup(self.sin_grade, self.sin_grade_integral, s_m, half_length_m)

    def curvature_at(self, s_m, *, half_length_m=0.0):
        """``|curvature|`` at ``s_m``, or its exact mean over ``s_m +- half_length_m``."""
        return self._lookup(self.abs_curvature_per_m, self.curvature_integral, s_m,
                            half_length_m)

    def elevation_m(self, s_m):
        """Height above the start, ``z(s) = integral of sin(theta) ds`` (vectorised): the
        mean of ``sin(theta)`` between the start and ``s`` times the distance."""
        s = np.asarray(s_m, dtype=float)
        distance = s - self.s_m[0]
        mean = self._lookup(self.sin_grade, self.sin_grade_integral,
                            self.s_m[0] + 0.5 * distance, 0.5 * np.abs(distance))
        return mean * distance

    def _lookup(self, values, integral, s_m, half_length_m):
        s = np.atleast_1d(np.asarray(s_m, dtype=float)).ravel()
        half = np.broadcast_to(np.asarray(half_length_m, dtype=float), np.shape(s_m)).ravel()
        out = np.empty(s.shape)
        profile_lookup(self.s_m, values, integral, np.zeros((3, s.size), dtype=np.int64), s,
                       np.ascontiguousarray(half), out)
        return out.reshape(np.shape(s_m)) if np.ndim(s_m) else float(out[0])


def _integrals(s, values):
    ds = np.diff(s)
    seg = 0.5 * (values[1:] + values[:-1]) * ds
    return np.concatenate([[0.0], np.cumsum(seg)])


def profile_from_breakpoints(s_m, sin_grade, abs_curvature_per_m, *, source="") -> TrackProfile:
    """Build a profile from breakpoint arrays, checking order and finiteness."""
    s = np.asarray(s_m, dtype=float)
    g = np.asarray(sin_grade, dtype=float)
    c = np.abs(np.asarray(abs_curvature_per_m, dtype=float))
    if s.ndim != 1 or s.size < 2 or g.shape != s.shape or c.shape != s.shape:
        raise InputError(f"{source}: track profile needs at least two breakpoints of equal length")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(g)) and np.all(np.isfinite(c))):
        raise InputError(f"{source}: track profile has non-finite values")
    if np.any(np.diff(s) < 0):
        bad = int(np.argmax(np.diff(s) < 0)) + 1
        raise InputError(f"{source}: track profile kilometre points decrease at breakpoint {bad}"
                         f" ({s[bad]} m after {s[bad - 1]} m)")
    return TrackProfile(s, g, c, _integrals(s, g), _integrals(s, c), source)


def profile_from_alignment(alignment, *, spacing_m: float = 1.0, margin_m: float = 0.0
                           ) -> TrackProfile:
    """Sample an :class:`~trainsim3d.track.Alignment` (smooth) at ``spacing_m``.

    Vertical curves and clothoids are continuous, so linear interpolation between 1 m samples
    is accurate to far better than the resistance laws themselves.
    """
    n = max(int(np.ceil((alignment.end_m - alignment.start_m) / spacing_m)) + 1, 2)
    if n > MAX_PROFILE_POINTS:
        raise InputError(f"route '{getattr(alignment, 'name', 'alignment')}': "
                         f"{alignment.end_m - alignment.start_m:.4g} m sampled every "
                         f"{spacing_m:g} m needs {n:.3g} profile points, more than the "
                         f"{MAX_PROFILE_POINTS:.0e} a run holds")
    s = np.linspace(alignment.start_m, alignment.end_m, n)
    grade = np.asarray(alignment.gradient(s), dtype=float)
    curv = np.abs(np.asarray(alignment.curvature(s), dtype=float))
    sin_g = grade / np.sqrt(1.0 + grade * grade)
    if margin_m > 0:
        s = np.concatenate([[s[0] - margin_m], s, [s[-1] + margin_m]])
        sin_g = np.concatenate([[sin_g[0]], sin_g, [sin_g[-1]]])
        curv = np.concatenate([[curv[0]], curv, [curv[-1]]])
    return profile_from_breakpoints(s, sin_g, curv, source=getattr(alignment, "name", "alignment"))


ROUTE_MARGIN_M = 10000.0
"""End values are held this far (plus the train's length) beyond each end of a route."""


def route_profile(alignment, *, train_length_m: float) -> TrackProfile:
    """The 1-D profile of a run on *alignment*: :func:`profile_from_alignment` every metre,
    the end values held for ``train_length_m + ROUTE_MARGIN_M`` beyond each end (a train may
    stand with its rear behind the route's start). The one profile of every 1-D run on a
    route (a scenario's and a measured run's), so that a 1-D pass and a 3-D window on the
    same route see the same track."""
    return profile_from_alignment(alignment, spacing_m=1.0,
                                  margin_m=train_length_m + ROUTE_MARGIN_M)


def level_straight_profile(length_m: float = 1e6, *, grade: float = 0.0, start_m: float = -1e5
                           ) -> TrackProfile:
    """Uniform track (constant gradient, no curves): for closed-form checks."""
    sin_g = grade / np.sqrt(1.0 + grade * grade)
    return profile_from_breakpoints([start_m, start_m + length_m], [sin_g, sin_g], [0.0, 0.0],
                                    source="uniform track")


# ---- lookup used by the solver kernel and the methods above --------------------------------

@njit(cache=True, error_model="numpy")
def profile_lookup(s_table, values, integral, hint, x, half_len, out):
    """``out[i]``: value of the piecewise-linear profile at ``x[i]``, or its exact mean over
    ``[x[i] - h, x[i] + h]`` when ``half_len[i] = h > 0`` (from the running integral, which is
    quadratic within a segment; beyond the table the end values are held).

    ``hint`` (3 x n) caches each point's segment for the centre and the two ends, so a vehicle
    moving along costs O(1) per step. Written as one flat loop: numba then compiles it without
    reference counting of the table arrays (a version with small array-taking helpers was 15x
    slower inside the solver).
    """
    n_tab = s_table.shape[0]
    for i in range(x.shape[0]):
        h = half_len[i]
        total = 0.0
        for side in range(3 if h > 0.0 else 1):
            s = x[i] if side == 0 else (x[i] + h if side == 1 else x[i] - h)
            j = hint[side, i]
            while j < n_tab - 2 and s >= s_table[j + 1]:
                j += 1
            while j > 0 and s < s_table[j]:
                j -= 1
            hint[side, i] = j
            ds = s_table[j + 1] - s_table[j]
            u = s - s_table[j]
            uc = min(max(u, 0.0), ds)
            slope = (values[j + 1] - values[j]) / ds if ds > 0.0 else 0.0
            if side == 0:
                total = values[j] + slope * uc if ds > 0.0 else values[j + 1]
            else:
                edge = values[j] + slope * uc
                value = integral[j] + values[j] * uc + 0.5 * slope * uc * uc + (u - uc) * edge
                if side == 1:
                    total = value
                else:
                    total = (total - value) / (2.0 * h)
        out[i] = total
