"""Alignment geometry against closed forms: clothoid, circle, frames, vertical curves."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from trainsim3d.track import geometry as geo
from trainsim3d.track.alignment import ElementSpec as E
from trainsim3d.track.alignment import VerticalPoint as V
from trainsim3d.track.alignment import build_alignment
from trainsim3d.track.routes import load_route, route_names


def spiral_series(s, a2, terms=6):
    """Taylor series of the clothoid from zero curvature (the standard series gives two
    terms of each; continued: x = sum (-1)^n s^(4n+1) / ((4n+1) (2n)! (2A^2)^(2n)), y likewise)."""
    x = sum((-1) ** n * s ** (4 * n + 1) / ((4 * n + 1) * math.factorial(2 * n) * (2 * a2) ** (2 * n))
            for n in range(terms))
    y = sum((-1) ** n * s ** (4 * n + 3) / ((4 * n + 3) * math.factorial(2 * n + 1)
                                             * (2 * a2) ** (2 * n + 1)) for n in range(terms))
    return x, y


@pytest.mark.parametrize("radius, length", [(400.0, 80.0), (300.0, 70.0), (100.0, 120.0)])
def test_clothoid_end_point_and_heading_against_closed_form(radius, length):
    route = build_alignment([E("clothoid", length), E("circular", 50.0, radius_m=radius),
                             E("clothoid", length)])
    # heading at s = L is exactly L / (2R): the integral of the linear curvature
    assert route.heading(length) == pytest.approx(length / (2 * radius), rel=1e-14, abs=0)
    x, y, _ = route.position(length)
    xs, ys = spiral_series(length, radius * length)
    # six series terms: the first omitted term is below (L^2 / 2A^2)^12 L / 12! ~ 1e-12 L here
    assert x == pytest.approx(xs, abs=1e-9)
    assert y == pytest.approx(ys, abs=1e-9)
    # the standard two-term series: error of the order of the third term s^9/(3456 A^8)
    a2 = radius * length
    assert x == pytest.approx(length - length ** 5 / (40 * a2 ** 2), abs=2 * length ** 9 / (3456 * a2 ** 4))
    # curvature s / (R L) along the entry spiral
    s = np.linspace(0.0, length, 7)
    assert np.allclose(route.curvature(s), s / (radius * length), rtol=0, atol=1e-15)


def test_general_clothoid_against_numerical_integration():
    """A compound spiral (curvature 1/300 -> -1/500, through zero) against quad of cos/sin psi."""
    k0, k1, length, psi0 = 1 / 300, -1 / 500, 90.0, 0.3
    for s in (0.0, 17.0, 45.0, 90.0):
        dx, dy = geo.clothoid_offset(s, heading0_rad=psi0, curvature0_1pm=k0, curvature1_1pm=k1,
                                     length_m=length)

        def psi(u):
            return psi0 + k0 * u + (k1 - k0) * u * u / (2 * length)
        # quad reaches ~1e-13 relative on this smooth integrand
        assert float(dx) == pytest.approx(quad(lambda u: math.cos(psi(u)), 0, s, epsabs=1e-13)[0],
                                          abs=1e-10)
        assert float(dy) == pytest.approx(quad(lambda u: math.sin(psi(u)), 0, s, epsabs=1e-13)[0],
                                          abs=1e-10)


@pytest.mark.parametrize("length", [100.0, 1500.0])
@pytest.mark.parametrize("dk", [2e-4, 2e-6, 2e-8, 2e-10, 2e-12, 0.0])
def test_spirals_of_any_curvature_change_against_numerical_integration(length, dk):
    """From a strong spiral to a near-circle: the Fresnel form, its near-arc quadrature and the
    arc branch all agree with quad of (cos psi, sin psi) to 1e-10 m (quad reaches ~1e-13)."""
    k0, psi0 = 1 / 400, 0.2
    dx, dy = geo.clothoid_offset(length, heading0_rad=psi0, curvature0_1pm=k0,
                                 curvature1_1pm=k0 + dk, length_m=length)

    def psi(u):
        return psi0 + k0 * u + dk * u * u / (2 * length)
    opts = dict(epsabs=1e-13, epsrel=1e-13, limit=200)
    assert float(dx) == pytest.approx(quad(lambda u: math.cos(psi(u)), 0, length, **opts)[0], abs=1e-10)
    assert float(dy) == pytest.approx(quad(lambda u: math.sin(psi(u)), 0, length, **opts)[0], abs=1e-10)


def test_full_circle_closes_on_itself():
    radius = 250.0
    route = build_alignment([E("circular", 2 * math.pi * radius, radius_m=-radius)])
    start, end = route.position([route.start_m, route.end_m])
    # round-off of sin/cos of 2 pi times R: a few 1e-14 R
    assert np.linalg.norm(end - start) < 1e-10 * radius
    mid = route.position(math.pi * radius)
    assert np.linalg.norm(mid - start) == pytest.approx(2 * radius, rel=1e-12)  # diameter
    assert route.heading(route.end_m) == pytest.approx(-2 * math.pi, rel=1e-14)


@pytest.mark.parametrize("name", route_names())
def test_shipped_routes_are_continuous_at_every_joint(name):
    route = load_route(name)
    joints = route.joints_m
    # one ulp either side of each joint: the previous element's end against the next's start
    before, after = np.nextafter(joints, -np.inf), joints
    # no jump beyond round-off: one ulp of s (<= 7e-12 m at 47 km) times the steepest curvature
    # slope (5e-5 1/m^2) is 4e-16 1/m, against a curvature step of ~1e-3 1/m at a real jump
    assert np.max(np.abs(route.curvature(after) - route.curvature(before)), initial=0) < 1e-14
    assert np.max(np.abs(route.heading(after) - route.heading(before)), initial=0) < 1e-13
    # plan position: element start points are integrated exactly; round-off of ~1e4 m coordinates
    assert np.max(np.linalg.norm(route.position(after) - route.position(before), axis=-1),
                  initial=0) < 1e-9 * max(1.0, route.length_m)
    # cant: one ulp of s times the steepest run-off slope (0.085 m / 40 m) is 1.5e-14 m
    assert np.max(np.abs(route.cant(after) - route.cant(before)), initial=0) < 1e-12
    # position is the integral of the heading: compare with a trapezoidal integration
    s = np.linspace(route.start_m, route.end_m, 200001)
    psi = route.heading(s)
    h = s[1] - s[0]
    x = route.position(s[0])[0] + np.concatenate([[0], np.cumsum(0.5 * h * (np.cos(psi[1:]) + np.cos(psi[:-1])))])
    y = route.position(s[0])[1] + np.concatenate([[0], np.cumsum(0.5 * h * (np.sin(psi[1:]) + np.sin(psi[:-1])))])
    xyz = route.position(s)
    # trapezoid error ~ L h^2 max|kappa| / 12: below 1e-6 m for these routes
    assert np.max(np.hypot(xyz[:, 0] - x, xyz[:, 1] - y)) < 1e-5 * max(1.0, route.length_m / 1000)


def test_s_curve_changes_direction_through_zero_curvature():
    route = load_route("s_curve_r300")
    s = np.linspace(route.start_m, route.end_m, 5001)
    k = route.curvature(s)
    assert k.max() == pytest.approx(1 / 300, rel=1e-12)
    assert k.min() == pytest.approx(-1 / 300, rel=1e-12)
    inflection = route.element_start_m[4]
    assert route.curvature(inflection) == pytest.approx(0.0, abs=1e-15)
    assert route.cant(inflection) == pytest.approx(0.0, abs=1e-15)
    # cant follows the curvature in sign: right rail up in the left curve
    assert np.all(route.cant(s) * k >= 0)


def test_linear_runoff_is_proportional_to_curvature():
    route = load_route("curve_r400_h100_l80")
    s = np.linspace(250.0, 330.0, 41)
    assert np.allclose(route.cant(s), 0.100 * route.curvature(s) * 400.0, atol=1e-15)


@pytest.mark.parametrize("shape", sorted(geo.RUNOFF_SHAPES))
def test_runoff_shapes_run_from_zero_to_one_monotonically(shape):
    f = geo.RUNOFF_SHAPES[shape]
    t = np.linspace(0, 1, 101)
    assert f(0.0) == pytest.approx(0.0, abs=1e-15) and f(1.0) == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(f(t)) >= 0)
    # point symmetry f(t) + f(1 - t) = 1 for all three shapes
    assert np.allclose(f(t) + f(1 - t), 1.0, atol=1e-14)


def test_frame_is_orthonormal_right_handed_and_canted():
    route = build_alignment([E("clothoid", 80), E("circular", 200, radius_m=400, cant_m=0.1),
                             E("clothoid", 80)], vertical=[V(100, 0.01, 5000)])
    s = np.linspace(route.start_m, route.end_m, 1001)
    t, l, u = route.frame(s)
    for a in (t, l, u):
        assert np.allclose(np.linalg.norm(a, axis=-1), 1.0, atol=1e-14)
    assert np.allclose(np.cross(t, l), u, atol=1e-14)
    assert np.allclose(np.einsum("ij,ij->i", t, l), 0, atol=1e-14)
    # tangent is the derivative of the position (central difference, error ~ h^2 kappa^2)
    h = 1e-3
    inner = s[1:-1]
    dp = (route.position(inner + h) - route.position(inner - h)) / (2 * h)
    dp /= np.linalg.norm(dp, axis=-1, keepdims=True)
    assert np.allclose(dp, route.frame(inner)[0], atol=1e-8)
    # right rail raised by the cant, measured normal to the tangent: the world-z difference is
    # cant * cos(pitch) = cant / sqrt(1 + gradient^2)
    diff = route.rail_position(s, "right")[:, 2] - route.rail_position(s, "left")[:, 2]
    assert np.allclose(diff, route.cant(s) / np.sqrt(1 + route.gradient(s) ** 2), atol=1e-15)
    # the rails are gauge apart... measured between rail-head centres: the rail spacing
    dist = np.linalg.norm(route.rail_position(s, "right") - route.rail_position(s, "left"), axis=-1)
    assert np.allclose(dist, route.rail_spacing_m, atol=1e-12)


def test_vertical_curve_follows_eq13_and_keeps_elevation_continuous():
    radius, g1, g2, pvi = 10000.0, 0.0, -0.012, 1000.0
    route = build_alignment([E("tangent", 3000.0)], vertical=[V(pvi, g2, radius)])
    half = radius * abs(g2 - g1) / 2  # T = R |di| / 2 = 60 m
    x = np.linspace(0, 2 * half, 11)
    # eq. 13, convex curve (falling gradient): i(x) = i1 - x / R
    assert np.allclose(route.gradient(pvi - half + x), g1 - x / radius, atol=1e-15)
    # beyond the curve the grade line through the PVI: z = g2 (s - pvi) (tangent offsets vanish)
    s = np.array([pvi + half, 2000.0, 3000.0])
    assert np.allclose(route.elevation(s), g2 * (s - pvi), atol=1e-9)
    # the curve's external ordinate at the PVI is T^2 / (2R) below the tangents' intersection
    assert route.elevation(pvi) == pytest.approx(-half ** 2 / (2 * radius), abs=1e-12)
    # gradient is the derivative of elevation
    s = np.linspace(10, 2990, 300)
    dz = (route.elevation(s + 1e-3) - route.elevation(s - 1e-3)) / 2e-3
    assert np.allclose(dz, route.gradient(s), atol=1e-9)


def test_slope_route_descends_12_permille():
    route = load_route("slope_minus12_permille")
    assert route.gradient(4000.0) == pytest.approx(-0.012, abs=1e-15)
    assert route.elevation(route.end_m) - route.elevation(0) == pytest.approx(-0.012 * 7000, abs=1e-9)


def test_outside_the_route_is_an_error():
    route = load_route("curve_r500")
    with pytest.raises(ValueError, match="outside the route"):
        route.position([0.0, route.end_m + 1.0])


def test_compiled_frame_matches_the_numpy_reference():
    rng = np.random.default_rng(4)
    psi, grad, roll = rng.uniform(-7, 7, 1000), rng.uniform(-0.03, 0.03, 1000), rng.uniform(-0.1, 0.1, 1000)
    fast = geo.track_frame_fast(psi, grad, roll)
    slow = geo.track_frame(psi, grad, roll)
    for a, b in zip(fast, slow):
        # same formulas in the same order: equal to a few ulps
        assert np.allclose(a, b, rtol=0, atol=4e-16)
    # shapes follow the input
    assert geo.track_frame_fast(np.zeros((2, 3)), 0.0, 0.0)[0].shape == (2, 3, 3)
