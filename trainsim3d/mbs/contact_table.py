"""The wheel-rail contact table a multibody wheelset looks up at every evaluation.

:class:`~trainsim3d.contact.ContactGeometry` finds the rigid contact points of a wheelset at a
lateral shift ``y`` and yaw ``psi`` (the contact package's search; nothing is searched here).
This module samples it on a grid ``yaw x y`` and keeps, per wheel, what a penetration-based
normal contact needs and :class:`~trainsim3d.contact.ContactTable` does not hold: the rigid
axle height ``z_c0`` with its roll ``phi_0``, and the two contact patches sorted by *where* they
lie on the wheel rather than by gap (``tread``: field side of the flange root; ``flange``: the
flange), each with its rigid gap, rolling radius, contact angle, rail coordinate, lead, Hertz
constant ``K_H`` and unit-load semi-axes. Sorting by place keeps every column continuous in
``y`` where the first contact jumps from tread to flange (two-point contact), so bilinear
interpolation never blends a tread patch with a flange patch.

Hertz (Johnson, *Contact Mechanics*, 1985, section 4.2, through
:func:`trainsim3d.contact.hertz_ellipse`): ``N = K_H delta^(3/2)`` with ``K_H`` from the
curvature sums ``A, B``; the semi-axes scale as ``N^(1/3)``, so ``a = a_1 N^(1/3)`` with
``a_1`` the semi-axis at 1 N.

Conventions are the contact package's (module :mod:`trainsim3d.contact.geometry`): ``y`` to
the right, yaw positive nose to the right, roll positive right side down, heights up.

References
----------
JOHNSON_1985, section 4.2.
WANG_1984
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.contact import ContactGeometry, hertz_ellipse, hertz_stiffness
from trainsim3d.contact.profiles import profile_slope_and_curvature, resample_profile
from trainsim3d.errors import InputError

SIDES = ("left", "right")
PATCH_COLUMNS = ("gap_m", "radius_m", "angle_rad", "rail_y_m", "lead_m", "hertz_k",
                 "a1_m", "b1_m")
"""Columns per patch (tread, flange): rigid gap, rolling radius, contact angle, placed rail
coordinate (field side positive), lead along the wheelset's forward axis, Hertz ``K_H``
(N/m^1.5), semi-axes at 1 N along the rolling direction and laterally."""
N_COLUMNS = 2 + 2 * len(PATCH_COLUMNS)
"""Per wheel: roll ``phi_0``, axle height ``z_c0``, then the tread and the flange patch."""
FLANGE_ROOT_ANGLE_RAD = math.radians(20.0)
"""Wheel points nearer the flange than the first profile slope of 20 deg are flange points."""
ABSENT_GAP_M = 5e-3
"""Gap written where a patch does not exist at a grid point (beyond the search's reach)."""


@dataclass(frozen=True)
class WheelRailTable:
    """Sampled contact of one wheelset on its rails (see the module docstring).

    ``values[side]`` has the shape ``(N_COLUMNS, yaw.size, y.size)``; ``y_m`` and ``yaw_rad``
    are the axes in the contact package's convention.
    """

    y_m: np.ndarray
    yaw_rad: np.ndarray
    values: dict[str, np.ndarray]
    nominal_radius_m: float
    shear_modulus_pa: float
    poisson: float
    meta: dict = field(default_factory=dict)

    def column(self, side: str, name: str, patch: str | None = None) -> np.ndarray:
        """The grid ``(yaw, y)`` of one column: ``"roll_rad"``, ``"axle_height_m"`` or a patch
        column of :data:`PATCH_COLUMNS` for ``patch="tread"|"flange"``."""
        if side not in SIDES:
            raise InputError(f"wheel side '{side}' is not valid; valid: {', '.join(SIDES)}")
        return self.values[side][column_index(name, patch)]


def column_index(name: str, patch: str | None = None) -> int:
    """Row of column *name* in the value arrays (see :data:`N_COLUMNS`)."""
    if patch is None:
        heads = ("roll_rad", "axle_height_m")
        if name not in heads:
            raise InputError(f"contact table column '{name}' needs a patch (tread/flange); "
                             f"columns without: {', '.join(heads)}")
        return heads.index(name)
    if patch not in ("tread", "flange") or name not in PATCH_COLUMNS:
        raise InputError(f"contact table column '{patch}/{name}' is not valid; patches: tread, "
                         f"flange; columns: {', '.join(PATCH_COLUMNS)}")
    return 2 + (0 if patch == "tread" else len(PATCH_COLUMNS)) + PATCH_COLUMNS.index(name)


def _flange_root_u(geometry: ContactGeometry, side: str) -> float:
    """Wheel profile coordinate where the flange begins (profile convention, flange at -y)."""
    wheel = geometry.wheel_left if side == "left" else geometry.wheel
    w = resample_profile(wheel, step_m=1e-4)
    slope, _ = profile_slope_and_curvature(w)
    steep = np.flatnonzero(slope < -math.tan(FLANGE_ROOT_ANGLE_RAD))
    if steep.size == 0:
        raise InputError(f"wheel profile '{wheel.name}': no flange found (no slope steeper than "
                         f"{math.degrees(FLANGE_ROOT_ANGLE_RAD):.0f} deg on the flange side)")
    return float(w.y_m[steep.max()])


def _fill_absent(grid: np.ndarray, present: np.ndarray) -> None:
    """Copy each absent patch's geometry from the nearest present point along ``y`` (in place);
    its gap is set to :data:`ABSENT_GAP_M` so that it never carries load."""
    n_yaw, n_y = present.shape
    idx = np.arange(n_y)
    for j in range(n_yaw):
        ok = np.flatnonzero(present[j])
        if ok.size == 0:
            raise InputError("contact table: a patch is absent over a whole yaw row; widen the "
                             "lateral range or check the profiles")
        nearest = ok[np.abs(idx[:, None] - ok[None, :]).argmin(axis=1)]
        grid[:, j, :] = grid[:, j, nearest]
        grid[0, j, ~present[j]] = ABSENT_GAP_M


def build_wheel_rail_table(geometry: ContactGeometry, *, y_max_m: float = 0.02,
                           y_step_m: float = 2e-4,
                           yaw_rad=(-0.02, -0.01, -0.005, 0.0, 0.005, 0.01, 0.02),
                           shear_modulus_pa: float = 82e9, poisson: float = 0.28
                           ) -> WheelRailTable:
    """Sample ``geometry`` on ``yaw_rad x [-y_max, y_max]`` (step ``y_step_m``).

    The lateral range is cut where the search finds no two-wheel contact (flange climbed past
    its tip); lookups beyond the ends are clamped, so a wheelset that leaves the range has
    derailed (the caller checks it). ``geometry`` should use a ``multi_point_gap_m`` of a few
    millimetres so that both patches are reported near the flange root.
    """
    if not (0.0 < y_step_m < y_max_m <= 0.05):
        raise InputError(f"build_wheel_rail_table: need 0 < y_step_m < y_max_m <= 0.05 m, got "
                         f"y_step_m={y_step_m!r}, y_max_m={y_max_m!r}")
    yaws = np.asarray(yaw_rad, dtype=float)
    if yaws.ndim != 1 or yaws.size < 2 or np.any(np.diff(yaws) <= 0.0):
        raise InputError(f"build_wheel_rail_table: yaw_rad must be strictly increasing with at "
                         f"least 2 values, got {yaw_rad!r}")
    n_half = int(round(y_max_m / y_step_m))
    ys = np.arange(-n_half, n_half + 1) * y_step_m
    roots = {side: _flange_root_u(geometry, side) for side in SIDES}
    solutions: dict[tuple[int, int], object] = {}
    lo, hi = 0, ys.size - 1
    for j, yaw in enumerate(yaws):
        for i, y in enumerate(ys):
            try:
                solutions[j, i] = geometry.solve(float(y), yaw_rad=float(yaw))
            except InputError:
                if y < 0.0:
                    lo = max(lo, i + 1)
                else:
                    hi = min(hi, i - 1)
    if hi - lo < 4:
        raise InputError("build_wheel_rail_table: fewer than 5 lateral positions with two-wheel "
                         "contact; check the profiles and the wheelset/track dimensions")
    ys = ys[lo:hi + 1]
    values = {}
    for side in SIDES:
        grid = np.full((N_COLUMNS, yaws.size, ys.size), np.nan)
        present = {p: np.zeros((yaws.size, ys.size), dtype=bool) for p in ("tread", "flange")}
        curv = {p: np.full((2, yaws.size, ys.size), 1.0) for p in ("tread", "flange")}
        for j in range(yaws.size):
            for i in range(ys.size):
                sol = solutions[j, lo + i]
                grid[0, j, i] = sol.roll_rad
                grid[1, j, i] = sol.axle_height_m
                points = sol.left if side == "left" else sol.right
                for point in points:
                    patch = "flange" if point.wheel_y_m < roots[side] else "tread"
                    base = column_index("gap_m", patch)
                    if present[patch][j, i] and grid[base, j, i] <= point.gap_m:
                        continue  # keep the closer of two points on the same part of the wheel
                    present[patch][j, i] = True
                    grid[base:base + 5, j, i] = (point.gap_m, point.rolling_radius_m,
                                                 point.contact_angle_rad, point.rail_y_m, point.x_m)
                    curv[patch][:, j, i] = (point.curvature_x_per_m, point.curvature_y_per_m)
        for patch in ("tread", "flange"):
            base = column_index("gap_m", patch)
            k_h = hertz_stiffness(curv[patch][0], curv[patch][1],
                                  shear_modulus_pa=shear_modulus_pa, poisson=poisson)
            a1, b1, _ = hertz_ellipse(curv[patch][0], curv[patch][1], normal_force_n=1.0,
                                      shear_modulus_pa=shear_modulus_pa, poisson=poisson)
            grid[base + 5], grid[base + 6], grid[base + 7] = k_h, a1, b1
            block = grid[base:base + len(PATCH_COLUMNS)]
            _fill_absent(block, present[patch])
        values[side] = np.ascontiguousarray(grid)
    meta = {"wheel": geometry.wheel.name, "rail": geometry.rail.name,
            "wheel_left": geometry.wheel_left.name, "rail_left": geometry.rail_left.name,
            "y_step_m": y_step_m, "flange_root_u_m": roots}
    return WheelRailTable(y_m=np.ascontiguousarray(ys), yaw_rad=np.ascontiguousarray(yaws),
                          values=values, nominal_radius_m=geometry.setup.nominal_radius_m,
                          shear_modulus_pa=shear_modulus_pa, poisson=poisson, meta=meta)
