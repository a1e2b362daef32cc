"""The 3-D track alignment: plan elements, superelevation, vertical profile and gauge.

:class:`Alignment` is a thin, frozen object over the pure functions of
:mod:`trainsim3d.track.geometry`. Build it with :func:`build_alignment` from
:class:`ElementSpec` and :class:`VerticalPoint` lists (what :func:`trainsim3d.track.load_route`
does with a route file); every inconsistency raises :class:`~trainsim3d.errors.InputError`
naming the element.

Sign conventions are those of :mod:`trainsim3d.track.geometry`: positive curvature is a left
curve, positive cant raises the right rail, gradient is uphill positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.track import geometry as geo

ELEMENT_TYPES = ("tangent", "clothoid", "circular")
_TYPE_CODE = {name: i for i, name in enumerate(ELEMENT_TYPES)}
_JOINT_TOL_M = 1e-6  # declared element start points must meet the previous end this closely


@dataclass(frozen=True)
class ElementSpec:
    """One plan element of a route, as given by the user.

    Parameters
    ----------
    type
        ``"tangent"``, ``"clothoid"`` or ``"circular"``.
    length_m
        Plan length (m), > 0.
    radius_m
        Circular curves only: signed radius (m), positive for a left curve.
    cant_m
        Circular curves only: superelevation (m) of the outer rail over the inner one, >= 0.
        Its sign inside the :class:`Alignment` follows the curve direction.
    runoff
        Clothoids only: name of the run-off shape (:data:`geometry.RUNOFF_SHAPES`); ``None``
        takes the route default.
    runoff_length_m
        Clothoids only: length of the cant run-off, centred in the transition; ``None`` means
        the whole transition. Must not exceed ``length_m``.
    start_m
        Optional declared start kilometre point; checked against the previous element's end.
    label
        Optional name used in messages.

    A clothoid takes its start curvature and cant from the end of the previous element and its
    end values from the start of the next one; a clothoid next to another clothoid (or to a route
    end) meets it at zero curvature and zero cant, which makes reverse (S-) curves.
    """

    type: str
    length_m: float
    radius_m: float | None = None
    cant_m: float = 0.0
    runoff: str | None = None
    runoff_length_m: float | None = None
    start_m: float | None = None
    label: str = ""


@dataclass(frozen=True)
class VerticalPoint:
    """A point of gradient change (PVI) of the vertical profile.

    ``gradient`` (rise over run) holds from ``s_m`` on; ``radius_m`` > 0 inserts a vertical
    curve of that radius centred on the point (TRAIN_TRACK_2016 eq. 13), 0 joins the gradients
    sharply.

    References
    ----------
    TRAIN_TRACK_2016
    """

    s_m: float
    gradient: float
    radius_m: float = 0.0
    label: str = ""


def _element_name(index: int, spec: ElementSpec, s_m: float) -> str:
    label = f" '{spec.label}'" if spec.label else ""
    return f"element {index + 1}{label} ({spec.type} at {s_m:.3f} m)"


@dataclass(frozen=True, eq=False, repr=False)
class Alignment:
    """Geometrically exact 3-D centre line of a track with cant, gauge and vertical profile.

    All methods are vectorised over ``s_m`` (route kilometre point in metres, in plan) and valid
    on ``[start_m, end_m]``; points outside raise :class:`~trainsim3d.errors.InputError`.

    Sign conventions: :meth:`curvature` is positive for a **left** curve; :meth:`cant` is
    positive when the **right** rail is higher; :meth:`gradient` is ``dz/ds``, uphill positive.
    """

    name: str
    start_m: float
    end_m: float
    gauge_m: float
    rail_spacing_m: float
    # plan elements (arrays of one entry per element)
    element_type: np.ndarray
    element_start_m: np.ndarray
    element_length_m: np.ndarray
    curvature0_1pm: np.ndarray
    curvature1_1pm: np.ndarray
    x0_m: np.ndarray
    y0_m: np.ndarray
    heading0_rad: np.ndarray
    cant0_m: np.ndarray
    cant1_m: np.ndarray
    runoff_start_m: np.ndarray
    runoff_length_m: np.ndarray
    runoff_names: tuple
    runoff_code: np.ndarray
    # vertical profile pieces
    profile_start_m: np.ndarray
    profile_elevation_m: np.ndarray
    profile_gradient: np.ndarray
    profile_rate_1pm: np.ndarray
    source: str = ""

    def __repr__(self) -> str:
        return (f"Alignment(name={self.name!r}, start_m={self.start_m:.3f}, "
                f"end_m={self.end_m:.3f}, elements={self.element_start_m.size}, "
                f"gauge_m={self.gauge_m}, source={self.source!r})")

    # --- helpers ---
    def _checked(self, s_m) -> np.ndarray:
        s = np.asarray(s_m, dtype=float)
        if s.size:
            low, high = float(np.min(s)), float(np.max(s))
            tol = 1e-9 * max(1.0, abs(self.end_m))
            if not (low >= self.start_m - tol and high <= self.end_m + tol):
                raise InputError(f"route '{self.name}': kilometre points {low:.3f}..{high:.3f} m "
                                 f"outside the route [{self.start_m:.3f}, {self.end_m:.3f}] m")
        return s

    def _element_index(self, s: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(self.element_start_m, s, side="right") - 1
        return np.clip(idx, 0, self.element_start_m.size - 1)

    def _profile_index(self, s: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(self.profile_start_m, s, side="right") - 1
        return np.clip(idx, 0, self.profile_start_m.size - 1)

    @property
    def length_m(self) -> float:
        """Plan length of the route (m)."""
        return self.end_m - self.start_m

    @property
    def joints_m(self) -> np.ndarray:
        """Kilometre points where plan elements meet (interior joints only)."""
        return self.element_start_m[1:].copy()

    # --- plan ---
    def heading(self, s_m) -> np.ndarray:
        """Heading ``psi`` (rad) counter-clockwise from the ``x`` axis."""
        s = self._checked(s_m)
        return self._heading(s, self._element_index(s))

    def _heading(self, s: np.ndarray, i: np.ndarray) -> np.ndarray:
        return geo.linear_curvature_heading(
            s - self.element_start_m[i], heading0_rad=self.heading0_rad[i],
            curvature0_1pm=self.curvature0_1pm[i], curvature1_1pm=self.curvature1_1pm[i],
            length_m=self.element_length_m[i])

    def curvature(self, s_m) -> np.ndarray:
        """Signed horizontal curvature ``d psi / d s`` (1/m): **positive = left curve**."""
        s = self._checked(s_m)
        i = self._element_index(s)
        return geo.linear_curvature(s - self.element_start_m[i],
                                    curvature0_1pm=self.curvature0_1pm[i],
                                    curvature1_1pm=self.curvature1_1pm[i],
                                    length_m=self.element_length_m[i])

    def radius(self, s_m) -> np.ndarray:
        """Signed radius ``1 / curvature`` (m); ``inf`` on tangents."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.curvature(s_m)

    def plan_xy(self, s_m) -> tuple[np.ndarray, np.ndarray]:
        """Plan coordinates ``x, y`` (m) of the centre line."""
        s = self._checked(s_m)
        return self._plan_xy(s, self._element_index(s))

    def _plan_xy(self, s: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ds = s - self.element_start_m[i]
        psi0, k0, k1 = self.heading0_rad[i], self.curvature0_1pm[i], self.curvature1_1pm[i]
        spiral = self.element_type[i] == _TYPE_CODE["clothoid"]
        if np.all(spiral):
            dx, dy = geo.clothoid_offset(ds, heading0_rad=psi0, curvature0_1pm=k0,
                                         curvature1_1pm=k1, length_m=self.element_length_m[i])
        else:  # tangents and circles in closed form, clothoid points through Fresnel
            dx, dy = geo.arc_offset(ds, heading0_rad=psi0, curvature_1pm=k0)
            if np.any(spiral):
                dx[spiral], dy[spiral] = geo.clothoid_offset(
                    ds[spiral], heading0_rad=psi0[spiral], curvature0_1pm=k0[spiral],
                    curvature1_1pm=k1[spiral], length_m=self.element_length_m[i[spiral]])
        return self.x0_m[i] + dx, self.y0_m[i] + dy

    # --- cross section ---
    def cant(self, s_m) -> np.ndarray:
        """Signed cant (m): height of the **right** rail above the left one.

        Measured normal to the track tangent, ``cant = rail_spacing * sin(roll)``; on a gradient
        the world-``z`` difference of the rails is smaller by ``cos(pitch)`` (1 - 7e-5 at 12 ‰).
        """
        s = self._checked(s_m)
        return self._cant(s, self._element_index(s))

    def _cant(self, s: np.ndarray, i: np.ndarray) -> np.ndarray:
        t = np.clip((s - self.element_start_m[i] - self.runoff_start_m[i])
                    / self.runoff_length_m[i], 0.0, 1.0)
        if len(self.runoff_names) == 1:
            frac = geo.RUNOFF_SHAPES[self.runoff_names[0]](t)
        else:
            frac = np.empty(s.shape)
            code = self.runoff_code[i]
            for k, shape in enumerate(self.runoff_names):
                mask = code == k
                frac[mask] = geo.RUNOFF_SHAPES[shape](t[mask])
        c0 = self.cant0_m[i]
        return c0 + (self.cant1_m[i] - c0) * frac

    def roll(self, s_m) -> np.ndarray:
        """Roll angle ``arcsin(cant / rail_spacing)`` (rad), positive banking to the left."""
        return geo.cant_roll_angle(self.cant(s_m), rail_spacing_m=self.rail_spacing_m)

    # --- vertical ---
    def elevation(self, s_m) -> np.ndarray:
        """Elevation ``z`` (m) of the centre line (the vertical profile)."""
        s = self._checked(s_m)
        return self._profile(s)[0]

    def gradient(self, s_m) -> np.ndarray:
        """Gradient ``dz/ds`` (rise over run, **uphill positive** along increasing ``s``)."""
        s = self._checked(s_m)
        return self._profile(s)[1]

    def _profile(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        j = self._profile_index(s)
        return geo.parabolic_profile(s, start_m=self.profile_start_m[j],
                                     elevation0_m=self.profile_elevation_m[j],
                                     gradient0=self.profile_gradient[j],
                                     grade_rate_1pm=self.profile_rate_1pm[j])

    # --- 3-D ---
    def position(self, s_m) -> np.ndarray:
        """Centre-line points ``(x, y, z)`` (m), shape ``s.shape + (3,)``."""
        s = self._checked(s_m)
        out = np.empty(s.shape + (3,))
        out[..., 0], out[..., 1] = self._plan_xy(s, self._element_index(s))
        out[..., 2] = self._profile(s)[0]
        return out

    def frame(self, s_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit vectors ``(tangent, lateral, up)`` including gradient and cant, each ``(..., 3)``.

        ``lateral`` points to the left rail, ``up`` is normal to the canted running plane;
        ``tangent x lateral = up`` (:func:`geometry.track_frame`).
        """
        s = self._checked(s_m)
        i = self._element_index(s)
        roll = geo.cant_roll_angle(self._cant(s, i), rail_spacing_m=self.rail_spacing_m)
        return geo.track_frame_fast(self._heading(s, i), self._profile(s)[1], roll)

    def rail_position(self, s_m, side: str) -> np.ndarray:
        """Points of the ``"left"`` or ``"right"`` rail (at half the rail spacing), ``(..., 3)``."""
        if side not in ("left", "right"):
            raise InputError(f"rail side '{side}' is not valid; valid: left, right")
        sign = 0.5 if side == "left" else -0.5
        _, lateral, _ = self.frame(s_m)
        return self.position(s_m) + sign * self.rail_spacing_m * lateral


def _profile_pieces(vertical: Sequence[VerticalPoint], *, start_m: float, end_m: float,
                    start_elevation_m: float, start_gradient: float, where: str):
    """Piecewise-parabolic profile table from points of gradient change."""
    prev_g = start_gradient
    curves = []  # (begin, end, gradient before, gradient after, point index)
    for k, point in enumerate(vertical):
        name = f"{where}vertical point {k + 1}{' ' + repr(point.label) if point.label else ''}"
        if point.radius_m < 0 or not math.isfinite(point.radius_m):
            raise InputError(f"{name} at {point.s_m:.3f} m: vertical curve radius "
                             f"{point.radius_m} m is not allowed; expected >= 0 (0: no curve)")
        if not (start_m < point.s_m < end_m) and not (k == 0 and point.s_m == start_m
                                                      and point.radius_m == 0):
            raise InputError(f"{name}: s_m {point.s_m:.3f} m outside the route "
                             f"({start_m:.3f}, {end_m:.3f}) m")
        if k > 0 and point.s_m <= vertical[k - 1].s_m:
            raise InputError(f"{name}: s_m {point.s_m:.3f} m must exceed the previous point's "
                             f"{vertical[k - 1].s_m:.3f} m")
        half = float(geo.vertical_curve_tangent_length(point.radius_m, point.gradient - prev_g))
        begin, end = point.s_m - half, point.s_m + half
        if begin < start_m - 1e-9 or end > end_m + 1e-9:
            raise InputError(f"{name}: vertical curve {begin:.3f}..{end:.3f} m (R "
                             f"{point.radius_m} m) runs past the route ends")
        if curves and begin < curves[-1][1] - 1e-9:
            raise InputError(f"{name}: vertical curve {begin:.3f}..{end:.3f} m overlaps the one "
                             f"of point {curves[-1][4] + 1} ending at {curves[-1][1]:.3f} m")
        curves.append((begin, end, prev_g, point.gradient, k))
        prev_g = point.gradient
    pieces = [(start_m, start_elevation_m, start_gradient, 0.0)]
    for begin, end, g_before, g_after, _ in curves:
        if end > begin:
            _push_piece(pieces, begin, g_before, (g_after - g_before) / (end - begin))  # -+1/R
        _push_piece(pieces, end, g_after, 0.0)
    return tuple(np.array(column, dtype=float) for column in zip(*pieces))


def _push_piece(pieces: list, s_m: float, gradient: float, rate_1pm: float) -> None:
    """Start a new profile piece at *s_m*, continuous in elevation with the last one."""
    s0, z0, g0, r0 = pieces[-1]
    z = float(geo.parabolic_profile(s_m, start_m=s0, elevation0_m=z0, gradient0=g0,
                                    grade_rate_1pm=r0)[0])
    if s_m <= s0 + 1e-12:
        pieces[-1] = (s0, z0, gradient, rate_1pm)
    else:
        pieces.append((s_m, z, gradient, rate_1pm))


def build_alignment(elements: Sequence[ElementSpec], *, name: str = "route", start_m: float = 0.0,
                    gauge_m: float = 1.435, rail_spacing_m: float = 1.5, x0_m: float = 0.0,
                    y0_m: float = 0.0, heading0_rad: float = 0.0, start_elevation_m: float = 0.0,
                    start_gradient: float = 0.0, vertical: Sequence[VerticalPoint] = (),
                    max_cant_m: float = 0.180, min_radius_m: float = 50.0,
                    runoff: str = "linear", source: str = "", where: str = "") -> Alignment:
    """Check a list of elements and build the :class:`Alignment`.

    Parameters
    ----------
    elements
        Plan elements in order of increasing kilometre point.
    max_cant_m
        Limit on ``|cant|`` (m). The default 0.180 m is the usual upper limit for ballasted
        track (EN 13803 [recalled]); heavy-haul lines use less (set it in the route file).
    min_radius_m
        Smallest ``|radius|`` accepted for circular curves (m).
    runoff
        Default run-off shape name for clothoids.
    where
        Prefix for messages, normally the file name.

    Raises
    ------
    InputError
        Naming the element: a non-positive length, a missing, too small or superfluous radius,
        cant above ``max_cant_m`` or on a tangent, a cant step without a transition to run it off,
        a run-off longer than its transition, an unknown run-off shape, or a declared ``start_m``
        that overlaps the previous element or leaves a gap.
    """
    prefix = f"{where}: " if where else ""
    if not elements:
        raise InputError(f"{prefix}a route needs at least one element")
    if not (0.5 < gauge_m < 3.0) or not (gauge_m <= rail_spacing_m < 3.5):
        raise InputError(f"{prefix}gauge_m {gauge_m} m / rail_spacing_m {rail_spacing_m} m not "
                         "valid; expected 0.5 < gauge < 3 and gauge <= rail spacing < 3.5")
    geo.runoff_shape(runoff, where=f"{prefix}route runoff")
    n = len(elements)
    starts = np.empty(n)
    s = start_m
    kappa = np.zeros(n)  # constant curvature of tangents/curves (clothoids filled below)
    cant = np.zeros(n)
    for k, spec in enumerate(elements):
        label = prefix + _element_name(k, spec, s)
        if spec.type not in _TYPE_CODE:
            raise InputError(f"{label}: unknown element type '{spec.type}'; valid: "
                             + ", ".join(ELEMENT_TYPES))
        if not (spec.length_m > 0 and math.isfinite(spec.length_m)):
            raise InputError(f"{label}: length_m {spec.length_m} must be a positive number")
        if spec.start_m is not None:
            gap = spec.start_m - s
            if gap < -_JOINT_TOL_M:
                raise InputError(f"{label}: start_m {spec.start_m:.3f} m overlaps the previous "
                                 f"element, which ends at {s:.3f} m (by {-gap:.3f} m)")
            if gap > _JOINT_TOL_M:
                raise InputError(f"{label}: start_m {spec.start_m:.3f} m leaves a gap of "
                                 f"{gap:.3f} m after the previous element ending at {s:.3f} m")
        starts[k] = s
        if spec.type == "circular":
            if spec.radius_m is None or not math.isfinite(spec.radius_m) or spec.radius_m == 0:
                raise InputError(f"{label}: a circular curve needs a signed, finite, non-zero "
                                 f"radius_m (positive: left), got {spec.radius_m}")
            if abs(spec.radius_m) < min_radius_m:
                raise InputError(f"{label}: |radius_m| {abs(spec.radius_m)} m is below the "
                                 f"minimum {min_radius_m} m")
            if spec.cant_m < 0:
                raise InputError(f"{label}: cant_m {spec.cant_m} m is negative; give the "
                                 "superelevation of the outer rail (>= 0)")
            if spec.cant_m > max_cant_m:
                raise InputError(f"{label}: cant_m {spec.cant_m:.4f} m exceeds the limit "
                                 f"max_cant_m = {max_cant_m:.4f} m")
            kappa[k] = 1.0 / spec.radius_m
            cant[k] = math.copysign(spec.cant_m, spec.radius_m)
        else:
            if spec.radius_m is not None:
                raise InputError(f"{label}: radius_m is only for circular curves (a {spec.type}"
                                 " takes its curvature from its neighbours)")
            if spec.cant_m != 0:
                raise InputError(f"{label}: cant_m is only for circular curves (a {spec.type} "
                                 "has zero cant or runs it off from its neighbours)")
        if spec.type != "clothoid" and (spec.runoff is not None
                                        or spec.runoff_length_m is not None):
            raise InputError(f"{label}: runoff and runoff_length_m are only for clothoids")
        s += spec.length_m
    end_m = s
    k0, k1 = kappa.copy(), kappa.copy()
    c0, c1 = cant.copy(), cant.copy()
    ro_start, ro_len = np.zeros(n), np.array([e.length_m for e in elements], dtype=float)
    names: list[str] = [runoff]
    codes = np.zeros(n, dtype=np.int64)
    for k, spec in enumerate(elements):
        if spec.type != "clothoid":
            continue
        label = prefix + _element_name(k, spec, starts[k])
        prev_ok = k > 0 and elements[k - 1].type != "clothoid"
        next_ok = k + 1 < n and elements[k + 1].type != "clothoid"
        k0[k], c0[k] = (kappa[k - 1], cant[k - 1]) if prev_ok else (0.0, 0.0)
        k1[k], c1[k] = (kappa[k + 1], cant[k + 1]) if next_ok else (0.0, 0.0)
        length = spec.runoff_length_m if spec.runoff_length_m is not None else spec.length_m
        if not (length > 0 and math.isfinite(length)):
            raise InputError(f"{label}: runoff_length_m {length} must be a positive number")
        if length > spec.length_m + 1e-9:
            raise InputError(f"{label}: transition length {spec.length_m:.3f} m is shorter than "
                             f"its run-off runoff_length_m = {length:.3f} m")
        ro_start[k], ro_len[k] = 0.5 * (spec.length_m - length), length
        shape = spec.runoff or runoff
        geo.runoff_shape(shape, where=f"{label} runoff")
        if shape not in names:
            names.append(shape)
        codes[k] = names.index(shape)
    # a cant step at a joint between non-clothoid elements cannot be run off
    for k in range(1, n):
        if abs(c0[k] - c1[k - 1]) > 1e-12:
            label = prefix + _element_name(k, elements[k], starts[k])
            raise InputError(f"{label}: cant changes abruptly from {c1[k - 1]:.4f} m to "
                             f"{c0[k]:.4f} m; put a clothoid transition before it to run it off")
    if abs(c0[0]) > 0 or abs(c1[-1]) > 0:
        k = 0 if abs(c0[0]) > 0 else n - 1
        raise InputError(f"{prefix}{_element_name(k, elements[k], starts[k])}: a canted curve "
                         "at the route end needs a clothoid transition to run its cant off")
    # integrate start points exactly, element by element
    x0, y0, psi0 = np.empty(n), np.empty(n), np.empty(n)
    x, y, psi = x0_m, y0_m, heading0_rad
    for k, spec in enumerate(elements):
        x0[k], y0[k], psi0[k] = x, y, psi
        dx, dy = geo.clothoid_offset(spec.length_m, heading0_rad=psi, curvature0_1pm=k0[k],
                                     curvature1_1pm=k1[k], length_m=spec.length_m)
        x, y = x + float(dx), y + float(dy)
        psi = float(geo.linear_curvature_heading(spec.length_m, heading0_rad=psi,
                                                 curvature0_1pm=k0[k], curvature1_1pm=k1[k],
                                                 length_m=spec.length_m))
    profile = _profile_pieces(vertical, start_m=start_m, end_m=end_m,
                              start_elevation_m=start_elevation_m,
                              start_gradient=start_gradient, where=prefix)
    alignment = Alignment(
        name=name, start_m=start_m, end_m=end_m, gauge_m=gauge_m, rail_spacing_m=rail_spacing_m,
        element_type=np.array([_TYPE_CODE[e.type] for e in elements]), element_start_m=starts,
        element_length_m=np.array([e.length_m for e in elements], dtype=float),
        curvature0_1pm=k0, curvature1_1pm=k1, x0_m=x0, y0_m=y0, heading0_rad=psi0,
        cant0_m=c0, cant1_m=c1, runoff_start_m=ro_start, runoff_length_m=ro_len,
        runoff_names=tuple(names), runoff_code=codes, profile_start_m=profile[0], profile_elevation_m=profile[1],
        profile_gradient=profile[2], profile_rate_1pm=profile[3], source=source)
    return alignment
