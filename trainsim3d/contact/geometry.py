"""Wheelset-track contact geometry: contact points, rolling radii, contact angles, curvatures.

Frames. Track: ``Y`` lateral to the right (from the left rail towards the right rail), ``Z``
upwards. Each wheel and rail profile is given in the :mod:`profiles` convention (``y`` to its
field side, ``z`` down); the right-hand side uses it as is and the left-hand side mirrored.

Placement (as CONTACT's wheelset module, Vollebregt, user guide section 4): the wheel profile's
flange back ``flange_back_y_m`` lies at ``back_to_back_m / 2`` from the wheelset centre; the rail
is inclined inwards by ``rail_inclination_rad`` and placed so that its gauge face, at
``gauge_height_m`` below the rail top, lies at ``gauge_m / 2``.

Contact search (rigid; the rail straight along the track, i.e. a cylinder along ``x``). A
wheelset at lateral shift ``y``, roll ``phi`` (positive: right side down) and yaw ``psi``
(positive: nose to the right, as :mod:`wheelset`; the right wheel moves back) has its axle
along ``a = (-sin psi cos phi, cos psi cos phi, -sin phi)`` in track axes (``x`` forward, ``Y``
right, ``Z`` up). Each wheel is a surface of revolution about it: the profile point ``u`` is
the circle of radius ``r(u) = r0 + z_w(u)`` about the axle point ``Yw(u) a``, with
``Yw`` the lateral position in the wheelset. The surface normal there lies in the meridian
plane, ``n ~ rho - r'(Yw) a`` (``rho`` the unit radius vector, ``r' = dr/dYw``). The rail is a
cylinder along ``x``, so its normal has no ``x`` component, and at a contact the two normals
are parallel: ``n_x = 0``, i.e. ``rho_x = r' a_x``. This picks one point of every circle, the
*contact locus* (trace line) of the wheel, independent of the rail (Wang Kai-wen 1984, "The
track of wheel contact points and the calculation of wheel/rail geometric contact parameters",
J. Southwest Jiaotong Univ. no. 1; the same contact-locus search is described in Iwnicki (ed.),
Handbook of Railway Vehicle Dynamics, 2006, ch. 4 [recalled, not checked page by page]; and
the surface-parametrisation view of both bodies, of which this is the straight-rail case, in
Shabana, Zaazaa & Sugiyama, Railroad Vehicle Dynamics: A Computational Approach, 2008, ch. 3-4
[recalled]). The derivation is written out here; the code is our own. With the downward unit
vector ``d = (sin psi sin phi, -cos psi sin phi, -cos phi)`` and the wheelset's forward axis
``f = (cos psi, sin psi, 0)`` (both normal to ``a``), ``rho = cos(t) d + sin(t) f`` and the
condition reads ``cos(psi) sin(t) + sin(psi) sin(phi) cos(t) = -r' sin(psi) cos(phi)``::

    t = asin(C / hypot(A, B)) - atan2(B, A),   A = cos psi, B = sin psi sin phi,
                                               C = -r' sin psi cos phi
    Y(u) = y + Yw cos(psi) cos(phi) + r (sin(t) sin(psi) - cos(t) cos(psi) sin(phi))
    Z(u) = Zc - Yw sin(phi) - r cos(t) cos(phi)
    x_c(u) = r sin(t)          (lead: ahead of the axle along the wheelset's forward axis f)

For ``psi = 0``: ``t = 0`` and ``Y = y + Yw cos(phi) - r sin(phi)``, ``Z = Zc - Yw sin(phi) -
r cos(phi)``, the lowest point of each circle (the former 2-D search, reproduced bit for bit).
For a cone of angle ``gamma`` without roll, ``sin(t) = tan(gamma) tan(psi)`` on every circle:
the lead is ``x_c = r tan(gamma) tan(psi)``, positive (ahead) on the right wheel for a nose to
the right, and ``-`` that on the left wheel; a flange at 70 deg on ``r = 0.49`` m leads by
13 mm at 10 mrad. In the track frame the contact point lies at ``x = x_c cos(psi) - Yw sin(psi)
cos(phi) + ...`` (the wheel's own centre is displaced by ``-Yw sin(psi)``); ``x_c`` as defined
is what a wheelset model needs for its moment arms. Profile points where no ``t`` exists
(``|C| > hypot(A, B)``: flanks steeper than ``atan(1 / sin(psi))``) are not candidates.
The vertical gap ``Z(u) - Z_rail(Y(u))`` along the locus is minimised over ``u``; the global
minimum of the gap over the whole wheel surface lies on the locus (there the tangent planes are
parallel), so the search is exact for a straight rail. ``|psi| <= 0.05`` rad is accepted: the
flange lead grows to 86 mm there, and a rail curved to 100 m radius departs from its tangent by
``x^2 / (2 R) = 37`` um over that length, as much as the elastic approach of a wheel-rail
contact; larger yaw would need the curved rail (not modelled).

The vertical gap has its minimum 0 on both sides: ``Zc`` follows from each side for a given
roll, and the roll is the root of the difference (Brent). Local minima of the gap within
``multi_point_gap_m`` of the first contact are kept as further contact points (tread and
flange: two-point contact).

At each contact: rolling radius ``r``, contact angle ``delta`` (positive when the contact normal
leans towards the track centre, as on a flange), the curvature sums of the Hertz gap
``A = cos(delta) / (2 r)`` (rolling direction, straight rail) and
``B = (k_rail + k_wheel) / 2`` (lateral; profile curvatures, positive when convex towards the
other body), and the lead ``x_c``. The contact angle is that of the rail normal in the rail's
cross-section, exact with yaw; the curvatures are those of the profiles at the contact point
(with yaw the wheel's section changes by terms of order ``(psi tan(delta))^2``, below 1 % of
``A`` and ``B`` for a 75 deg flange at 25 mrad, not included).

References
----------
VOLLEBREGT_CONTACT
WANG_1984
IWNICKI_2006
SHABANA_2008
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy.optimize import brentq

from trainsim3d.contact.profiles import Profile, load_profile, profile_as_graph, \
    profile_slope_and_curvature, resample_profile
from trainsim3d.errors import InputError


@dataclass(frozen=True)
class WheelsetTrack:
    """Nominal dimensions of a wheelset on its track (SI).

    Defaults are the Manchester benchmark (S1002 / UIC60 1:40 already canted in the file):
    radius 0.46 m, back-to-back 1.360 m, gauge 1.435 m measured 0.014 m below the rail top.
    ``flange_back_y_m`` (y of the flange back in the wheel profile) defaults to the wheel
    profile's own value when it states one, else -0.070 m (S1002 and LM: rolling circle 70 mm
    from the flange back; CONTACT's FBPOS of the benchmark).
    ``radius_left_m`` / ``radius_right_m`` give the two wheels different nominal radii (wheels
    turned to different diameters); each defaults to ``nominal_radius_m``.

    References
    ----------
    MANCHESTER_CONTACT_BENCHMARK
    VOLLEBREGT_CONTACT
    """

    nominal_radius_m: float = 0.46
    back_to_back_m: float = 1.360
    flange_back_y_m: float | None = None
    gauge_m: float = 1.435
    gauge_height_m: float = 0.014
    rail_inclination_rad: float = 0.0
    radius_left_m: float | None = None
    radius_right_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("nominal_radius_m", "back_to_back_m", "gauge_m", "gauge_height_m",
                     "radius_left_m", "radius_right_m"):
            value = getattr(self, name)
            if value is None and name.startswith("radius_"):
                continue
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value) and value > 0.0):
                raise InputError(f"WheelsetTrack: {name} must be a positive number, got {value!r}")
        if not -0.2 < self.rail_inclination_rad < 0.2:
            raise InputError("WheelsetTrack: rail_inclination_rad must be within +-0.2 rad, got "
                             f"{self.rail_inclination_rad!r}")

    def radius_m(self, side: str) -> float:
        """Nominal radius of the ``"left"`` or ``"right"`` wheel."""
        value = self.radius_left_m if side == "left" else self.radius_right_m
        return self.nominal_radius_m if value is None else float(value)


@dataclass(frozen=True)
class _Side:
    """A wheel and its rail prepared on a grid, in the right-hand local frame."""

    u_m: np.ndarray       # wheel profile lateral coordinate
    wheel_y_m: np.ndarray  # lateral position in the wheelset (right side, positive)
    radius_m: np.ndarray
    wheel_slope: np.ndarray  # dr/du (= dz/dy of the wheel profile)
    wheel_curv: np.ndarray  # convex towards the rail: positive
    rail_y_m: np.ndarray   # track lateral (right rail)
    rail_zup_m: np.ndarray  # rail surface height (up)
    rail_slope: np.ndarray  # dZ/dY of the rail surface
    rail_curv: np.ndarray   # convex towards the wheel: positive


def _prepare(wheel: Profile, rail: Profile, setup: WheelsetTrack, step_m: float,
             radius_m: float) -> _Side:
    if wheel.kind != "wheel" or rail.kind != "rail":
        raise InputError(f"contact geometry needs a wheel and a rail profile, got {wheel.kind} "
                         f"'{wheel.name}' and {rail.kind} '{rail.name}'")
    w = resample_profile(wheel, step_m=step_m)
    w_slope, w_curv = profile_slope_and_curvature(w)
    # rail: incline inwards (rotate so that the head leans towards the track centre, i.e. the
    # field side rises) about the profile origin, then place the gauge face
    theta = setup.rail_inclination_rad
    ry = math.cos(theta) * rail.y_m + math.sin(theta) * rail.z_m
    rz = -math.sin(theta) * rail.y_m + math.cos(theta) * rail.z_m
    # a head side that was vertical leans past vertical once inclined: trim it as the readers
    # trim vertical ends, so that the inclined rail is still a graph z(y)
    ry, rz = profile_as_graph(ry, rz, where=f"rail profile '{rail.name}' inclined "
                                            f"{theta:.4g} rad")
    inclined = Profile(rail.name, "rail", ry, rz, rail.source)
    r = resample_profile(inclined, step_m=step_m)
    _, r_curv = profile_slope_and_curvature(r)
    top = float(r.z_m.min())
    depth = top + setup.gauge_height_m
    gauge_side = r.y_m <= r.y_m[np.argmin(r.z_m)]
    yy, zz = r.y_m[gauge_side], r.z_m[gauge_side]
    if zz.max() < depth:
        raise InputError(f"rail profile '{rail.name}' does not reach the gauge height "
                         f"{setup.gauge_height_m * 1e3:g} mm below its top")
    # first point (from the crown outwards) as deep as the gauge height
    idx = np.flatnonzero(zz >= depth)[-1]
    y_gauge = float(np.interp(depth, [zz[idx + 1], zz[idx]], [yy[idx + 1], yy[idx]])) \
        if idx + 1 < yy.size else float(yy[idx])
    rail_offset = setup.gauge_m / 2.0 - y_gauge
    back = setup.flange_back_y_m
    if back is None:
        back = wheel.flange_back_y_m if wheel.flange_back_y_m is not None else -0.070
    wheel_offset = setup.back_to_back_m / 2.0 - back
    return _Side(u_m=w.y_m, wheel_y_m=wheel_offset + w.y_m,
                 radius_m=radius_m + w.z_m, wheel_slope=w_slope, wheel_curv=-w_curv,
                 rail_y_m=rail_offset + r.y_m, rail_zup_m=-r.z_m,
                 rail_slope=-np.gradient(r.z_m, r.y_m), rail_curv=r_curv)


def _wheel_curve(side: _Side, sign: float, y_m: float, roll_rad: float, yaw_rad: float = 0.0):
    """Contact locus of one wheel (sign +1 right, -1 left): track ``Y``, ``Z`` (for Zc = 0) and
    lead ``x_c`` of each profile point (module docstring); ``nan`` where the locus has no point.
    """
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    yw = sign * side.wheel_y_m  # the left profile is mirrored
    radius = side.radius_m
    if yaw_rad == 0.0:
        # t = 0: the lowest point of each circle
        big_y = y_m + yw * c - radius * s
        big_z = -yw * s - radius * c
        return big_y, big_z, np.zeros_like(big_y)
    slope = sign * side.wheel_slope  # dr/dYw
    a_coef, b_coef = cy, sy * s
    norm = math.hypot(a_coef, b_coef)
    ratio = -slope * sy * c / norm
    valid = np.abs(ratio) <= 1.0
    t = np.arcsin(np.where(valid, ratio, 0.0)) - math.atan2(b_coef, a_coef)
    ct, st = np.cos(t), np.sin(t)
    big_y = y_m + yw * (cy * c) + radius * (st * sy - ct * (cy * s))
    big_z = -yw * s - radius * ct * c
    lead = radius * st
    big_y = np.where(valid, big_y, np.nan)
    return big_y, big_z, lead


def _gap(side: _Side, sign: float, y_m: float, roll_rad: float, yaw_rad: float = 0.0):
    big_y, big_z, lead = _wheel_curve(side, sign, y_m, roll_rad, yaw_rad)
    local = sign * big_y  # rail local lateral (mirrored for the left)
    rail_z = np.interp(local, side.rail_y_m, side.rail_zup_m, left=np.nan, right=np.nan)
    gap = big_z - rail_z
    return np.where(np.isfinite(gap), gap, np.inf), local, lead


def _lowest(gap: np.ndarray) -> tuple[float, float]:
    """Index (fractional, parabola through the 3 points) and value of the smallest gap."""
    i = int(np.argmin(gap))
    if 0 < i < gap.size - 1 and np.all(np.isfinite(gap[i - 1:i + 2])):
        g0, g1, g2 = gap[i - 1], gap[i], gap[i + 1]
        den = g0 - 2.0 * g1 + g2
        if den > 0.0:
            off = 0.5 * (g0 - g2) / den
            return i + off, g1 - 0.25 * (g0 - g2) * off
    return float(i), float(gap[i])


@dataclass(frozen=True)
class ContactPoint:
    """One contact point of one wheel (SI; see the module docstring for conventions)."""

    wheel_y_m: float       # wheel profile coordinate u
    rail_y_m: float        # rail profile coordinate (local, field side positive)
    rolling_radius_m: float
    contact_angle_rad: float
    curvature_x_per_m: float  # A of the Hertz gap
    curvature_y_per_m: float  # B of the Hertz gap
    gap_m: float              # rigid vertical gap (0 for the first contact)
    x_m: float = 0.0          # lead x_c: ahead of the axle along the wheelset's forward axis


@dataclass(frozen=True)
class WheelsetContact:
    """Contact geometry of a wheelset at one lateral shift and yaw."""

    y_m: float
    roll_rad: float
    axle_height_m: float
    left: tuple[ContactPoint, ...]
    right: tuple[ContactPoint, ...]
    yaw_rad: float = 0.0


def _points(side: _Side, sign: float, y_m: float, roll_rad: float, zc: float,
            multi_gap_m: float, min_separation_m: float, yaw_rad: float = 0.0
            ) -> tuple[ContactPoint, ...]:
    gap, local, lead = _gap(side, sign, y_m, roll_rad, yaw_rad)
    gap = gap + zc
    step = float(side.u_m[1] - side.u_m[0])
    window = max(1, int(round(min_separation_m / step)))
    candidates = []
    finite = np.isfinite(gap)
    for i in np.flatnonzero(finite & (gap < gap[finite].min() + multi_gap_m)):
        lo, hi = max(0, i - window), min(gap.size, i + window + 1)
        if gap[i] <= gap[lo:hi].min():
            candidates.append(i)
    points = []
    for i in candidates:
        lo, hi = max(0, i - 1), min(gap.size, i + 2)
        frac, g_min = _lowest(gap[lo:hi])
        pos = lo + frac
        u = float(np.interp(pos, np.arange(side.u_m.size), side.u_m))
        radius = float(np.interp(pos, np.arange(side.u_m.size), side.radius_m))
        k_w = float(np.interp(pos, np.arange(side.u_m.size), side.wheel_curv))
        rail_local = float(np.interp(pos, np.arange(local.size), local))
        x_lead = float(np.interp(pos, np.arange(lead.size), lead))
        slope = float(np.interp(rail_local, side.rail_y_m, side.rail_slope))
        k_r = float(np.interp(rail_local, side.rail_y_m, side.rail_curv))
        # contact angle of the wheel profile relative to the wheelset axis plus the roll
        # rail slope in the local (right-hand) frame: the gauge face rises towards the field
        # side, so a flange contact has a large positive angle
        delta = math.atan(slope)
        a_curv = math.cos(delta) / (2.0 * radius)
        b_curv = 0.5 * (k_r + k_w)
        points.append(ContactPoint(wheel_y_m=u, rail_y_m=rail_local,
                                   rolling_radius_m=radius, contact_angle_rad=delta,
                                   curvature_x_per_m=a_curv,
                                   curvature_y_per_m=max(b_curv, 1e-3),
                                   gap_m=max(0.0, float(g_min)), x_m=x_lead))
    points.sort(key=lambda p: p.gap_m)
    return tuple(points)


class ContactGeometry:
    """Contact search for a wheel/rail profile pair on a wheelset (see the module docstring).

    Parameters
    ----------
    wheel, rail : Profile or str
        Profiles or their registered names / paths: the right wheel and rail, and the left
        ones too unless ``wheel_left`` / ``rail_left`` are given.
    setup : WheelsetTrack
        Wheelset and track dimensions (per-wheel radii: ``radius_left_m``, ``radius_right_m``).
    wheel_left, rail_left : Profile or str, optional
        A different left wheel or rail profile (given in the same right-hand convention, y to
        the field side; it is mirrored onto the left side like the default). A wheelset with
        two different wheels is not symmetric: its equilibrium lies off the track centre and
        ``dr(0) != 0`` (EN 15302 Annex E case E9).
    step_m : float
        Resampling step of both profiles (default 0.1 mm).
    multi_point_gap_m : float
        Further contact points are reported when their rigid gap is below this (default
        0.5 mm, several times the elastic approach of wheel-rail contacts).
    wheelset_roll : bool
        ``True`` (default): the rigid wheelset rolls so that both wheels touch their rails.
        ``False``: roll held at 0 and each wheel lowered onto its own rail, the simplification
        behind the rolling-radius-difference functions of EN 15302 Annex E (which the
        reference profiles reproduce within 0.1 mm this way, against 0.35 mm with roll; see
        tests/validation/test_contact_en15302.py). The reported axle height is then the mean
        of the two sides.

    References
    ----------
    EN_15302
    """

    def __init__(self, wheel: Profile | str, rail: Profile | str,
                 setup: WheelsetTrack | None = None, *, step_m: float = 1e-4,
                 multi_point_gap_m: float = 5e-4, min_separation_m: float = 4e-3,
                 wheelset_roll: bool = True, wheel_left: Profile | str | None = None,
                 rail_left: Profile | str | None = None) -> None:
        def load(value, kind):
            return value if isinstance(value, Profile) else load_profile(value, kind=kind)

        self.wheel = load(wheel, "wheel")
        self.rail = load(rail, "rail")
        self.wheel_left = self.wheel if wheel_left is None else load(wheel_left, "wheel")
        self.rail_left = self.rail if rail_left is None else load(rail_left, "rail")
        self.setup = setup or WheelsetTrack()
        self.side = _prepare(self.wheel, self.rail, self.setup, step_m,
                             self.setup.radius_m("right"))
        if (self.wheel_left is self.wheel and self.rail_left is self.rail
                and self.setup.radius_m("left") == self.setup.radius_m("right")):
            self.side_left = self.side
        else:
            self.side_left = _prepare(self.wheel_left, self.rail_left, self.setup, step_m,
                                      self.setup.radius_m("left"))
        self.step_m = step_m
        self.multi_point_gap_m = multi_point_gap_m
        self.min_separation_m = min_separation_m
        self.wheelset_roll = bool(wheelset_roll)

    def _side(self, sign: float) -> _Side:
        return self.side if sign > 0.0 else self.side_left

    def _zc(self, sign: float, y_m: float, roll_rad: float, yaw_rad: float = 0.0) -> float:
        gap, _, _ = _gap(self._side(sign), sign, y_m, roll_rad, yaw_rad)
        return -_lowest(gap)[1]

    def solve(self, y_m: float, yaw_rad: float = 0.0) -> WheelsetContact:
        """Roll, axle height and contact points at lateral shift ``y_m`` (to the right) and yaw
        ``yaw_rad`` (nose to the right; ``|yaw_rad| <= MAX_YAW_RAD``, see the module docstring).
        """
        if not (isinstance(y_m, (int, float, np.floating)) and math.isfinite(y_m)):
            raise InputError(f"ContactGeometry.solve: y_m must be a finite number, got {y_m!r}")
        check_yaw(yaw_rad, where="ContactGeometry.solve")
        yaw = float(yaw_rad)
        gap_kw = dict(multi_gap_m=self.multi_point_gap_m, min_separation_m=self.min_separation_m,
                      yaw_rad=yaw)
        if not self.wheelset_roll:
            zc_right, zc_left = self._zc(1.0, y_m, 0.0, yaw), self._zc(-1.0, y_m, 0.0, yaw)
            if not (np.isfinite(zc_right) and np.isfinite(zc_left)):
                raise InputError(f"ContactGeometry.solve: no contact found at y = "
                                 f"{y_m * 1e3:.2f} mm (profiles out of range)")
            right = _points(self.side, 1.0, y_m, 0.0, zc_right, **gap_kw)
            left = _points(self.side_left, -1.0, y_m, 0.0, zc_left, **gap_kw)
            return WheelsetContact(y_m=float(y_m), roll_rad=0.0,
                                   axle_height_m=0.5 * float(zc_right + zc_left),
                                   left=left, right=right, yaw_rad=yaw)

        def mismatch(roll: float) -> float:
            return self._zc(1.0, y_m, roll, yaw) - self._zc(-1.0, y_m, roll, yaw)

        lo, hi = -0.03, 0.03
        f_lo, f_hi = mismatch(lo), mismatch(hi)
        if not (np.isfinite(f_lo) and np.isfinite(f_hi)) or f_lo * f_hi > 0.0:
            raise InputError(f"ContactGeometry.solve: no two-wheel contact found at y = "
                             f"{y_m * 1e3:.2f} mm (flange climbed or profiles out of range)")
        roll = brentq(mismatch, lo, hi, xtol=1e-10)
        zc = self._zc(1.0, y_m, roll, yaw)
        right = _points(self.side, 1.0, y_m, roll, zc, **gap_kw)
        left = _points(self.side_left, -1.0, y_m, roll, zc, **gap_kw)
        return WheelsetContact(y_m=float(y_m), roll_rad=float(roll), axle_height_m=float(zc),
                               left=left, right=right, yaw_rad=yaw)


MAX_YAW_RAD = 0.05
"""Largest wheelset yaw accepted by the contact search (straight-rail limit, module docstring)."""


def check_yaw(yaw_rad, *, where: str) -> None:
    """Raise :class:`InputError` unless ``yaw_rad`` is a finite number within +-MAX_YAW_RAD."""
    if isinstance(yaw_rad, bool) or not isinstance(yaw_rad, (int, float, np.floating)) \
            or not math.isfinite(yaw_rad):
        raise InputError(f"{where}: yaw_rad must be a finite number (rad), got {yaw_rad!r}")
    if abs(yaw_rad) > MAX_YAW_RAD:
        raise InputError(f"{where}: yaw_rad = {yaw_rad!r} is beyond +-{MAX_YAW_RAD} rad, the "
                         "range of the straight-rail contact search (the flange lead would reach "
                         "past the length over which a curved rail is straight)")


@dataclass(frozen=True)
class ContactTable:
    """Precomputed first-contact geometry over lateral shifts (and yaw), for time integration.

    Without a yaw axis (``yaw_rad is None``, the default of :func:`contact_table`) the columns
    have one entry per ``y_m`` and hold the geometry at zero yaw. With one, each column has the
    shape ``(yaw_rad.size, y_m.size)`` and :meth:`lookup` interpolates bilinearly. ``*_left`` /
    ``*_right`` are the first (zero-gap) contact of each wheel; ``contact_x_*_m`` its lead
    ``x_c`` (module docstring). ``second_*`` hold a second contact point where one lies within
    the multi-point gap (else nan): its gap, radius, angle and lead.

    Which to use: the lead is odd in yaw and, to first order, ``r tan(delta) tan(psi)``, but
    near the flange the contact point itself moves with yaw (the flange circles move towards
    the gauge face by about ``r tan(delta) psi^2``, the wheel inwards by ``Yw (1 - cos psi)``;
    on S1002/UIC60 the tread-to-flange jump stays within 0.02 mm of its zero-yaw position up
    to 20 mrad, but the angle and radius just after it change by 22 mrad and 0.4 mm at 15
    mrad). A multibody integrator with wheelset yaw should therefore use a 2-D table over a few
    yaw values covering its angles of attack (e.g. -20 ... 20 mrad every 10 mrad): bilinear
    lookup then misses the direct search by at most 0.2 mm in the lead, against 1.2 mm for the
    zero-yaw table with the first-order lead correction (tests/unit/contact/test_geometry_yaw.py).
    """

    y_m: np.ndarray
    roll_rad: np.ndarray
    radius_left_m: np.ndarray
    radius_right_m: np.ndarray
    angle_left_rad: np.ndarray
    angle_right_rad: np.ndarray
    curv_x_left: np.ndarray
    curv_x_right: np.ndarray
    curv_y_left: np.ndarray
    curv_y_right: np.ndarray
    contact_y_left_m: np.ndarray   # wheel profile coordinate of the contact
    contact_y_right_m: np.ndarray
    rail_y_left_m: np.ndarray      # rail profile coordinate of the contact (placed, local)
    rail_y_right_m: np.ndarray
    contact_x_left_m: np.ndarray   # lead x_c of the contact (0 at zero yaw)
    contact_x_right_m: np.ndarray
    second_gap_left_m: np.ndarray
    second_gap_right_m: np.ndarray
    second_radius_left_m: np.ndarray
    second_radius_right_m: np.ndarray
    second_angle_left_rad: np.ndarray
    second_angle_right_rad: np.ndarray
    second_x_left_m: np.ndarray
    second_x_right_m: np.ndarray
    meta: dict = field(default_factory=dict)
    yaw_rad: np.ndarray | None = None

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        """Names of the tabulated columns (everything but the axes and ``meta``)."""
        return tuple(k for k in cls.__dataclass_fields__ if k not in ("y_m", "yaw_rad", "meta"))

    def lookup(self, name: str, y_m: np.ndarray | float, yaw_rad: np.ndarray | float | None = None
               ) -> np.ndarray:
        """Interpolate column ``name`` at ``y_m`` (and ``yaw_rad`` for a table with a yaw axis).

        Linear in ``y`` (bilinear in ``y`` and yaw), clamped to the table range. A table without
        a yaw axis accepts no ``yaw_rad`` (it holds zero yaw only); one with a yaw axis needs it.
        """
        if name not in _TABLE_COLUMNS:
            from trainsim3d.errors import unknown_name_error
            raise unknown_name_error("contact table column", name, self.columns(),
                                     where="ContactTable.lookup")
        values = getattr(self, name)
        if self.yaw_rad is None:
            if yaw_rad is not None:
                raise InputError("ContactTable.lookup: this table has no yaw axis (zero yaw "
                                 "only); build it with contact_table(..., yaw_rad=[...]) to look "
                                 "up at a yaw angle")
            return np.interp(y_m, self.y_m, values)
        if yaw_rad is None:
            raise InputError("ContactTable.lookup: this table has a yaw axis; give yaw_rad")
        return _bilinear(self.y_m, self.yaw_rad, values, y_m, yaw_rad)

    @property
    def rolling_radius_difference_m(self) -> np.ndarray:
        """``delta r = r_right - r_left`` (positive for a shift to the right)."""
        return self.radius_right_m - self.radius_left_m

    @property
    def contact_angle_difference_rad(self) -> np.ndarray:
        return self.angle_right_rad - self.angle_left_rad


@numba.njit(cache=True)
def _bilinear_kernel(x_axis, w_axis, values, x, w, out):  # pragma: no cover - compiled
    nx, nw = x_axis.size, w_axis.size
    for k in range(x.size):
        xc = min(max(x[k], x_axis[0]), x_axis[nx - 1])
        wc = min(max(w[k], w_axis[0]), w_axis[nw - 1])
        i = min(max(np.searchsorted(x_axis, xc, side="right") - 1, 0), nx - 2)
        j = min(max(np.searchsorted(w_axis, wc, side="right") - 1, 0), nw - 2)
        fx = (xc - x_axis[i]) / (x_axis[i + 1] - x_axis[i])
        fw = (wc - w_axis[j]) / (w_axis[j + 1] - w_axis[j])
        low = values[j, i] * (1.0 - fx) + values[j, i + 1] * fx
        high = values[j + 1, i] * (1.0 - fx) + values[j + 1, i + 1] * fx
        out[k] = low * (1.0 - fw) + high * fw


def _bilinear(x_axis: np.ndarray, w_axis: np.ndarray, values: np.ndarray, x, w) -> np.ndarray:
    """Bilinear interpolation of ``values[w, x]`` at points ``(x, w)``, clamped to the axes.

    Compiled (numba): about a microsecond for a dozen points, where numpy's fancy indexing
    costs tens. ``tests/unit/contact/test_geometry_yaw.py`` checks it against the direct search
    and at the nodes.
    """
    xb, wb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(w, dtype=float))
    flat_x = np.ascontiguousarray(xb).ravel()
    flat_w = np.ascontiguousarray(wb).ravel()
    out = np.empty(flat_x.size)
    _bilinear_kernel(x_axis, w_axis, values, flat_x, flat_w, out)
    return out.reshape(xb.shape)


_TABLE_COLUMNS = frozenset(ContactTable.columns())


def _table_row(sol: WheelsetContact, cols: dict[str, list[float]]) -> None:
    cols["roll_rad"].append(sol.roll_rad)
    for side_name, pts in (("left", sol.left), ("right", sol.right)):
        first = pts[0]
        cols[f"radius_{side_name}_m"].append(first.rolling_radius_m)
        cols[f"angle_{side_name}_rad"].append(first.contact_angle_rad)
        cols[f"curv_x_{side_name}"].append(first.curvature_x_per_m)
        cols[f"curv_y_{side_name}"].append(first.curvature_y_per_m)
        cols[f"contact_y_{side_name}_m"].append(first.wheel_y_m)
        cols[f"rail_y_{side_name}_m"].append(first.rail_y_m)
        cols[f"contact_x_{side_name}_m"].append(first.x_m)
        second = pts[1] if len(pts) > 1 else None
        cols[f"second_gap_{side_name}_m"].append(second.gap_m if second else np.nan)
        cols[f"second_radius_{side_name}_m"].append(
            second.rolling_radius_m if second else np.nan)
        cols[f"second_angle_{side_name}_rad"].append(
            second.contact_angle_rad if second else np.nan)
        cols[f"second_x_{side_name}_m"].append(second.x_m if second else np.nan)


def contact_table(geometry: ContactGeometry, y_m: np.ndarray, *,
                  yaw_rad: np.ndarray | None = None) -> ContactTable:
    """Solve the contact geometry at each lateral shift of ``y_m`` (strictly increasing).

    With ``yaw_rad`` (strictly increasing, at least 2 values within +-MAX_YAW_RAD) the table
    gets a yaw axis: every column is solved on the grid ``yaw_rad x y_m`` (see
    :class:`ContactTable` for when that is needed).
    """
    y = np.asarray(y_m, dtype=float)
    if y.ndim != 1 or y.size < 2 or np.any(~np.isfinite(y)) or np.any(np.diff(y) <= 0.0):
        raise InputError("contact_table: y_m must be a strictly increasing 1-D array of finite "
                         "numbers (at least 2)")
    yaws = None
    if yaw_rad is not None:
        yaws = np.asarray(yaw_rad, dtype=float)
        if yaws.ndim != 1 or yaws.size < 2 or np.any(np.diff(yaws) <= 0.0):
            raise InputError("contact_table: yaw_rad must be a strictly increasing 1-D array "
                             f"of at least 2 angles (rad), got {yaw_rad!r}")
        for value in yaws:
            check_yaw(float(value), where="contact geometry table")
    meta = {"wheel": geometry.wheel.name, "rail": geometry.rail.name,
            "wheel_left": geometry.wheel_left.name, "rail_left": geometry.rail_left.name,
            "wheelset_roll": geometry.wheelset_roll,
            "setup": geometry.setup.__dict__.copy()}
    rows = [0.0] if yaws is None else list(yaws)
    grids = []
    for yaw in rows:
        cols: dict[str, list[float]] = {k: [] for k in ContactTable.columns()}
        for value in y:
            _table_row(geometry.solve(float(value), yaw_rad=float(yaw)), cols)
        grids.append({k: np.array(v) for k, v in cols.items()})
    if yaws is None:
        return ContactTable(y_m=y, meta=meta, **grids[0])
    stacked = {k: np.vstack([g[k] for g in grids]) for k in ContactTable.columns()}
    return ContactTable(y_m=y, meta=meta, yaw_rad=yaws, **stacked)


# --------------------------------------------------------------------------------------------
# equivalent conicity


def equivalent_conicity(y_m: np.ndarray, delta_r_m: np.ndarray, amplitude_m: np.ndarray | float
                        ) -> np.ndarray:
    """Equivalent conicity by harmonic linearisation of the rolling-radius difference.

    ``gamma_e(y0) = 1/(2 y0) * (1/pi) * int_0^{2 pi} dr(y0 sin t) sin t dt``: the first Fourier
    coefficient of ``dr`` along a sinusoidal lateral motion of amplitude ``y0``, equal to the
    least-squares fit of ``2 gamma y`` to ``dr(y)`` weighted as that motion visits ``y``
    (the linear-regression method of EN 15302). ``dr = r_right - r_left`` for a shift ``y`` to
    the right. Evaluated with 720 points in ``t`` (spectral accuracy for smooth ``dr``).

    References
    ----------
    EN_15302
    """
    y = np.asarray(y_m, dtype=float)
    dr = np.asarray(delta_r_m, dtype=float)
    amps = np.atleast_1d(np.asarray(amplitude_m, dtype=float))
    if np.any(amps <= 0.0) or np.any(amps > max(abs(y[0]), abs(y[-1])) + 1e-12):
        raise InputError(f"equivalent conicity: amplitude must be in (0, {min(-y[0], y[-1]):g}] "
                         f"m (the table range), got {amplitude_m!r}")
    t = (np.arange(720) + 0.5) * (2 * np.pi / 720)
    out = np.empty(amps.shape)
    for k, amp in enumerate(amps):
        values = np.interp(amp * np.sin(t), y, dr)
        out[k] = np.mean(values * np.sin(t)) / amp
    return out.reshape(np.shape(amplitude_m))


def klingel_conicity(y_m: np.ndarray, delta_r_m: np.ndarray, amplitude_m: float, *,
                     nominal_radius_m: float, half_contact_distance_m: float) -> float:
    """Equivalent conicity from the wavelength of the nonlinear kinematic (Klingel) motion.

    Integrates ``y'' = -dr(y) / (2 e0 r0)`` (distance ``x`` along the track, ``dr =
    r_right - r_left``) from ``y = amplitude, y' = 0`` over one period, then
    ``gamma_e = (2 pi / lambda)^2 e0 r0`` (Klingel's formula inverted; EN 15302's definition of
    the equivalent conicity from the wavelength). Independent of the harmonic linearisation.

    References
    ----------
    EN_15302
    """
    from scipy.integrate import solve_ivp

    y = np.asarray(y_m, dtype=float)
    dr = np.asarray(delta_r_m, dtype=float)
    k = 1.0 / (2.0 * half_contact_distance_m * nominal_radius_m)

    def rhs(_x, state):
        return [state[1], -k * float(np.interp(state[0], y, dr))]

    def downward_zero(_x, state):
        return state[0]
    downward_zero.direction = -1.0
    downward_zero.terminal = 2

    sol = solve_ivp(rhs, (0.0, 5000.0), [amplitude_m, 0.0], events=downward_zero,
                    rtol=1e-9, atol=1e-12, max_step=0.25)
    crossings = sol.t_events[0]
    if crossings.size < 2:
        raise InputError("klingel_conicity: no oscillation found (is dr restoring?)")
    wavelength = float(crossings[1] - crossings[0])
    return (2.0 * math.pi / wavelength) ** 2 * half_contact_distance_m * nominal_radius_m


def _potential(y: np.ndarray, dr: np.ndarray, y_eq: float):
    """``V(q) = int_{y_eq}^{q} dr dy`` for piecewise-linear ``dr`` (exact: piecewise quadratic)."""
    nodes = np.concatenate([[0.0], np.cumsum(0.5 * (dr[1:] + dr[:-1]) * np.diff(y))])
    slope = np.diff(dr) / np.diff(y)

    def raw(q):
        q = np.asarray(q, dtype=float)
        i = np.clip(np.searchsorted(y, q, side="right") - 1, 0, y.size - 2)
        d = q - y[i]
        return nodes[i] + dr[i] * d + 0.5 * slope[i] * d * d

    offset = float(raw(y_eq))
    return lambda q: raw(q) - offset


def en15302_conicity(y_m: np.ndarray, delta_r_m: np.ndarray, amplitude_m: np.ndarray | float
                     ) -> np.ndarray:
    """Equivalent conicity by EN 15302's reference procedure (kinematic wavelength of ``dr``).

    The wheelset moves kinematically, ``y'' = -dr(y) / (2 e0 r0)`` (``dr = r_right - r_left``
    for a shift ``y`` to the right), between two turning points ``y_a < y_b`` of equal potential
    ``V(y) = int_{y_eq}^{y} dr dy`` around the equilibrium ``y_eq`` where ``dr`` changes sign
    (not 0 for asymmetric wheelsets: different diameters or profiles). The amplitude is half
    the peak-to-peak motion, ``(y_b - y_a) / 2``; the wavelength is

        ``lambda = 2 sqrt(2 e0 r0) int_{y_a}^{y_b} dy / sqrt(2 (V(y_b) - V(y)))``

    and ``gamma_e = (2 pi / lambda)^2 e0 r0`` (Klingel's formula inverted), in which ``e0 r0``
    cancels. ``dr`` is taken piecewise linear between the tabulated points (``V`` exactly
    piecewise quadratic). The integral is done with ``y = c + h sin(t)`` (regular at the
    turning points) by the midpoint rule on 4000 points. An amplitude inside a band where
    ``dr = 0`` gives 0 (no restoring force, infinite wavelength), as EN 15302 Annex E case E4.

    Parameters
    ----------
    y_m, delta_r_m : array
        The rolling-radius difference table (m), ``y_m`` strictly increasing, covering both
        turning points of every amplitude asked.
    amplitude_m : float or array
        Amplitudes (m), positive.

    References
    ----------
    EN_15302
    """
    y = np.asarray(y_m, dtype=float)
    dr = np.asarray(delta_r_m, dtype=float)
    if y.ndim != 1 or y.size != dr.size or y.size < 3 or np.any(np.diff(y) <= 0.0):
        raise InputError("en15302_conicity: y_m and delta_r_m must be 1-D of equal length "
                         "(>= 3), y_m strictly increasing")
    amps = np.atleast_1d(np.asarray(amplitude_m, dtype=float))
    if np.any(~np.isfinite(amps)) or np.any(amps <= 0.0):
        raise InputError(f"en15302_conicity: amplitudes must be positive, got {amplitude_m!r}")
    scale = float(np.max(np.abs(dr))) or 1.0
    tiny = 1e-9 * scale
    neg = np.flatnonzero(dr < -tiny)
    pos = np.flatnonzero(dr > tiny)
    if neg.size == 0 or pos.size == 0 or neg[-1] > pos[0]:
        raise InputError("en15302_conicity: dr must change sign once, from negative to "
                         "positive (a restoring rolling-radius difference)")
    # the band where dr is (numerically) zero: [lo_edge, hi_edge]
    i, j = int(neg[-1]), int(pos[0])
    lo_edge = y[i] + (y[i + 1] - y[i]) * (-dr[i]) / (dr[i + 1] - dr[i]) if j == i + 1 \
        else float(y[i + 1])
    hi_edge = lo_edge if j == i + 1 else float(y[j - 1])
    potential = _potential(y, dr, lo_edge)
    v_left, v_right = float(potential(y[0])), float(potential(y[-1]))
    band = hi_edge - lo_edge

    def turning(energy: float, side: float) -> float:
        if side > 0:
            return brentq(lambda q: float(potential(q)) - energy, hi_edge, float(y[-1]),
                          xtol=1e-12)
        return brentq(lambda q: float(potential(q)) - energy, float(y[0]), lo_edge, xtol=1e-12)

    def half_width(energy: float) -> float:
        return 0.5 * (turning(energy, 1.0) - turning(energy, -1.0))

    e_max = min(v_left, v_right)
    w_max = half_width(e_max)
    t = (np.arange(4000) + 0.5) * (np.pi / 4000) - 0.5 * np.pi
    out = np.empty(amps.shape)
    for k, amp in enumerate(amps):
        if amp <= 0.5 * band + 1e-15:
            out[k] = 0.0
            continue
        if amp > w_max:
            raise InputError(f"en15302_conicity: amplitude {amp * 1e3:.3g} mm needs turning "
                             f"points beyond the table (largest {w_max * 1e3:.3g} mm)")
        energy = brentq(lambda e: half_width(e) - amp, 0.0, e_max, xtol=1e-18, rtol=1e-13)
        y_a, y_b = turning(energy, -1.0), turning(energy, 1.0)
        centre, half = 0.5 * (y_a + y_b), 0.5 * (y_b - y_a)
        q = centre + half * np.sin(t)
        speed2 = 2.0 * (energy - potential(q))
        # midpoints never touch the turning points; guard round-off in flat stretches
        integrand = half * np.cos(t) / np.sqrt(np.maximum(speed2, 1e-300))
        half_period = float(np.sum(integrand) * (np.pi / t.size))
        # with 2 e0 r0 = 1: lambda = 2 * half_period, gamma = (2 pi / lambda)^2 / 2
        out[k] = 0.5 * (np.pi / half_period) ** 2
    return out.reshape(np.shape(amplitude_m))
