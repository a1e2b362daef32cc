"""The per-step stick/slip friction law against Coulomb's: stick below mu N, slip at mu N, the
energy dissipated in slip, and the in-plane (2-D) form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.forces import stick_slip as ss
from trainsim3d.forces.suspension import NUMPY_OPS

K, C, LIMIT = 5e8, 0.0, 9e4  # N/m, N s/m, N: the loaded centre plate's values


def _mass_on_contact(applied_n: float, *, mass_kg=4.5e4, damping=3e4, step_s=5e-4, steps=4000):
    """A mass on the contact under a constant force, semi-implicit: Newton's exact solve of
    each step's implicit Euler equation (the law is piecewise linear in x: bisection on the
    residual, 80 halvings), then the per-step commit. Returns positions and friction forces."""
    axis = ss.StickSlipAxis(stiffness_n_per_m=K, damping_ns_per_m=damping, dimensions=1)
    axis.commit([0.0], LIMIT)
    x, v, xs, fs = 0.0, 0.0, [], []
    for _ in range(steps):
        def residual(x1):
            v1 = (x1 - x) / step_s
            f = ss.stick_slip_force_n(x1 - axis.anchor[0], v1, stiffness_n_per_m=K,
                                      damping_ns_per_m=damping, force_limit_n=axis.limit_n)
            return mass_kg * (v1 - v) / step_s - applied_n - f
        lo, hi = x - 10.0, x + 10.0  # the residual rises monotonically in x1
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if residual(mid) < 0.0 else (lo, mid)
        x1 = 0.5 * (lo + hi)
        v1 = (x1 - x) / step_s
        fs.append(ss.stick_slip_force_n(x1 - axis.anchor[0], v1, stiffness_n_per_m=K,
                                        damping_ns_per_m=damping, force_limit_n=axis.limit_n))
        x, v = x1, v1
        axis.commit([x], LIMIT)
        xs.append(x)
    return np.array(xs), np.array(fs)


def test_stick_holds_a_force_below_mu_n_with_bounded_creep():
    """0.5 mu N applied at once: the contact holds it (the step response's overshoot, 1.7 F
    at 10 % damping, stays below mu N), the creep never exceeds mu N / k (0.18 mm) and settles
    at F / k (2 s are 33 periods of the 16.8 Hz stick mode, damped: the last sample within
    1 % of F / k), the friction force balancing F."""
    applied = 0.5 * LIMIT
    xs, fs = _mass_on_contact(applied)
    assert np.max(np.abs(xs)) <= LIMIT / K * (1.0 + 1e-9)
    assert xs[-1] == pytest.approx(applied / K, rel=0.01)
    assert fs[-1] == pytest.approx(-applied, rel=0.01)


def test_slip_gives_mu_n_and_the_coulomb_acceleration():
    """1.5 mu N applied: the friction settles at exactly -mu N (the clamp) and the mass
    accelerates at (F - mu N) / m: over the second second (once the stick spring has loaded,
    0.18 mm in about 11 ms) its speed gain equals the closed form to 1e-6 (implicit Euler is
    exact for a constant acceleration; the bisection solves to 1e-20 m)."""
    applied, mass, dt = 1.5 * LIMIT, 4.5e4, 5e-4
    xs, fs = _mass_on_contact(applied, mass_kg=mass)
    assert np.all(fs[len(fs) // 2:] == pytest.approx(-LIMIT, rel=1e-9))
    speed = np.diff(xs) / dt
    gain = speed[-1] - speed[len(speed) // 2 - 1]
    assert gain == pytest.approx((applied - LIMIT) / mass * 1.0, rel=1e-6)


def _dragged(path, limit_n=LIMIT, two_d=False):
    """Drive the contact along *path* (positions per step), commit every step; the work done
    on it (trapezoid of the force over each step's displacement), the elastic energy left in
    the spring and the distance slid (sum of the anchor's moves)."""
    dims = 2 if two_d else 1
    axis = ss.StickSlipAxis(stiffness_n_per_m=K, damping_ns_per_m=0.0, dimensions=dims)
    axis.commit(path[0], limit_n)

    def force(p):
        z = [p[i] - axis.anchor[i] for i in range(dims)]
        if two_d:
            return np.array(ss.stick_slip_force_2d_n(z[0], z[1], 0.0, 0.0, stiffness_n_per_m=K,
                                                     damping_ns_per_m=0.0,
                                                     force_limit_n=axis.limit_n))
        return np.array([ss.stick_slip_force_n(z[0], 0.0, stiffness_n_per_m=K,
                                               damping_ns_per_m=0.0,
                                               force_limit_n=axis.limit_n)])

    work, slid = 0.0, 0.0
    for p0, p1 in zip(path[:-1], path[1:]):
        # the work the driver does against the friction force over the step (force linear or
        # clamped along it: the trapezoid of 4 sub-intervals is exact on each linear piece)
        sub = np.linspace(0.0, 1.0, 5)
        pts = [np.asarray(p0) + s * (np.asarray(p1) - np.asarray(p0)) for s in sub]
        forces = [force(q) for q in pts]
        for q0, q1, f0, f1 in zip(pts[:-1], pts[1:], forces[:-1], forces[1:]):
            work -= 0.5 * float((f0 + f1) @ (q1 - q0))
        before = np.array(axis.anchor)
        axis.commit(p1, limit_n)
        slid += float(np.linalg.norm(np.array(axis.anchor) - before))
    z = np.asarray(path[-1]) - np.array(axis.anchor)
    return work, 0.5 * K * float(z @ z), slid


def test_energy_dissipated_in_slip_is_mu_n_times_the_distance_slid():
    """Out 2 mm, back 3 mm, out 1 mm in 2 um steps: work done = mu N x distance slid + the
    spring's energy at the end (the return mapping is exact for an elastic, perfectly plastic
    element; the trapezoid of the sub-intervals is exact on the linear pieces: 1e-6)."""
    legs = np.concatenate([np.linspace(0.0, 2e-3, 1001), np.linspace(2e-3, -1e-3, 1501)[1:],
                           np.linspace(-1e-3, 0.0, 501)[1:]])
    work, stored, slid = _dragged([[x] for x in legs])
    # slid: each leg minus the spring's travel across the band (L/k from rest, 2 L/k reversing)
    reach = LIMIT / K
    assert slid == pytest.approx((2e-3 - reach) + (3e-3 - 2 * reach) + (1e-3 - 2 * reach),
                                 rel=1e-6)
    assert work - stored == pytest.approx(LIMIT * slid, rel=1e-6)


def test_in_plane_slip_on_a_circle_is_mu_n_along_the_path():
    """Dragged round a 5 mm circle: the force has length mu N along the path once sliding and
    the dissipation is mu N x the distance slid (2-D return mapping; 1e-4: the chord of each
    of the 2000 steps against the arc; the anchor trails mu N / k behind on a circle
    smaller by (mu N / k)^2 / (2 r): 7e-4 of the path, inside the 2e-3 on the distance)."""
    angles = np.linspace(0.0, 2.0 * math.pi, 2001)
    path = [[5e-3 * (math.cos(a) - 1.0), 5e-3 * math.sin(a)] for a in angles]
    work, stored, slid = _dragged(path, two_d=True)
    assert work - stored == pytest.approx(LIMIT * slid, rel=1e-6)
    assert slid == pytest.approx(2.0 * math.pi * 5e-3 - LIMIT / K, rel=2e-3)
    fa, fb = ss.stick_slip_force_2d_n(3e-4, 4e-4, 0.0, 0.0, stiffness_n_per_m=K,
                                      damping_ns_per_m=0.0, force_limit_n=LIMIT)
    assert math.hypot(fa, fb) == pytest.approx(LIMIT, rel=1e-12)
    assert (fa / fb) == pytest.approx(0.75, rel=1e-12)  # opposing the trial vector (3, 4)


def test_the_law_on_arrays_equals_the_float_law_and_bad_input_is_refused():
    """NUMPY_OPS (the same expression as the compiled path's) gives the float values; a
    negative limit is no friction; a zero stiffness is refused."""
    z = np.array([-1e-3, -1e-5, 0.0, 1e-5, 1e-3])
    v = np.array([0.1, -0.01, 0.0, 0.02, -0.3])
    arr = ss.stick_slip_force_n(z, v, stiffness_n_per_m=K, damping_ns_per_m=3e4,
                                force_limit_n=LIMIT, ops=NUMPY_OPS)
    ref = [ss.stick_slip_force_n(float(a), float(b), stiffness_n_per_m=K, damping_ns_per_m=3e4,
                                 force_limit_n=LIMIT) for a, b in zip(z, v)]
    assert np.array_equal(arr, ref)
    assert ss.stick_slip_force_n(1e-3, 0.0, stiffness_n_per_m=K, damping_ns_per_m=0.0,
                                 force_limit_n=-5.0) == 0.0
    with pytest.raises(InputError, match="stiffness"):
        ss.StickSlipAxis(stiffness_n_per_m=0.0, damping_ns_per_m=0.0, dimensions=1)
