"""Speed controller (closed-loop error against the closed form) and longitudinal joins
(two-body axial mode against sqrt(k/mu), force against k * stretch)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.mbs.joins import add_longitudinal_join, join_force_n
from trainsim3d.mbs.speed_control import (SpeedController, add_point_force,
                                          attach_speed_controller, pi_gains, set_point_force)
from trainsim3d.mbs.system import MbsModel, SolverSettings


def test_pi_gains_place_the_poles():
    """Kp = 2 zeta omega M, Ki = omega^2 M: the roots of M s^2 + Kp s + Ki are (omega, zeta)."""
    g = pi_gains(80000.0, natural_frequency_radps=0.8, damping_ratio=0.7)
    roots = np.roots([80000.0, g.kp_ns_per_m, g.ki_n_per_m])
    assert abs(roots[0]) == pytest.approx(0.8, rel=1e-12)
    assert -roots[0].real / abs(roots[0]) == pytest.approx(0.7, rel=1e-12)
    with pytest.raises(InputError, match="mass_kg"):
        pi_gains(0.0)


def test_speed_error_under_a_resistance_step_matches_the_closed_form():
    """A 50 t body (no gravity) at 16.7 m/s meets a 20 kN resistance at t = 0; with zeta = 1
    the speed error is e(t) = (F_r/M) t exp(-omega t), and 0 in the steady state."""
    mass, speed, resistance, omega = 5.0e4, 60 / 3.6, 2.0e4, 2.0
    model = MbsModel(settings=SolverSettings(step_s=1e-3), gravity_mps2=0.0)
    body = model.add_rigid_body("car", mass_kg=mass, inertia_kgm2=(1e5, 1e6, 1e6),
                                position_m=(0.0, 0.0, 0.0), velocity_mps=(speed, 0.0, 0.0))
    controller = SpeedController(pi_gains(mass, natural_frequency_radps=omega),
                                 target_speed_mps=speed, step_s=model.settings.step_s)
    front = add_point_force(model, body, (5.0, 0.0, 0.0))
    rear = add_point_force(model, body, (-5.0, 0.0, 0.0))
    drag = add_point_force(model, body)
    set_point_force(model, drag, (-resistance, 0.0, 0.0))
    attach_speed_controller(model, controller, lead_body=body,
                            tangent=lambda: np.array([1.0, 0.0, 0.0]), front=front, rear=rear)
    times, errors = [], []
    model.add_sampler(0.05, lambda t: (times.append(t),
                                       errors.append(speed - model.velocity(body)[0])))
    model.solve(6.0)
    t = np.array(times)
    e = np.array(errors)
    expected = resistance / mass * t * np.exp(-omega * t)
    peak = resistance / (mass * omega * math.e)
    # The controller acts one step late (omega dt = 2e-3) and integrates its error by forward
    # Euler: both shift e(t) by O(omega dt) of its peak; 1 % of the peak bounds that.
    assert np.max(np.abs(e - expected)) < 0.01 * peak
    assert e.max() == pytest.approx(peak, rel=0.01)
    # the integral takes over the whole resistance: F -> F_r
    assert controller.force_n == pytest.approx(resistance, rel=0.01)


def test_join_axial_mode_and_force():
    """Two free bodies (no gravity) joined by 2 m of spring, moving apart at 5 cm/s: the stretch
    oscillates at omega = sqrt(k / mu), mu = m1 m2 / (m1 + m2); the join force is k * stretch."""
    m1, m2, k = 6.0e4, 9.0e4, 2.0e7
    model = MbsModel(settings=SolverSettings(step_s=2e-4, spectral_radius=1.0),
                     gravity_mps2=0.0)
    # rigid-body velocities giving the stretch rate 0.05 m/s with zero momentum
    rate = 0.05
    mu = m1 * m2 / (m1 + m2)
    a = model.add_rigid_body("a", mass_kg=m1, inertia_kgm2=(1e5, 1e6, 1e6),
                             position_m=(0.0, 0.0, 0.0),
                             velocity_mps=(rate * m2 / (m1 + m2), 0.0, 0.0))
    b = model.add_rigid_body("b", mass_kg=m2, inertia_kgm2=(1e5, 1e6, 1e6),
                             position_m=(-10.0, 0.0, 0.0),
                             velocity_mps=(-rate * m1 / (m1 + m2), 0.0, 0.0))
    join = add_longitudinal_join(model, "a|b", front_body=a, front_point_m=(-4.0, 0.0, 0.0),
                                 rear_body=b, rear_point_m=(4.0, 0.0, 0.0),
                                 stiffness_n_per_m=k, damping_ns_per_m=0.0)
    assert join.reference_length_m == pytest.approx(2.0)
    times, stretch, force = [], [], []

    def sample(t):
        times.append(t)
        gap = model.position(a, (-4.0, 0, 0))[0] - model.position(b, (4.0, 0, 0))[0]
        stretch.append(gap - 2.0)
        force.append(join_force_n(model, join))

    model.add_sampler(2e-3, sample)
    omega = math.sqrt(k / mu)
    model.solve(2.0 * 2 * math.pi / omega)
    s = np.array(stretch)
    expected = rate / omega * np.sin(omega * np.array(times))
    # trapezoidal (spectral radius 1) period error ~ (omega dt)^2 / 12 = 2e-5 per period:
    # 0.5 % of the amplitude covers two periods with margin
    assert np.max(np.abs(s - expected)) < 0.005 * rate / omega
    # force = k * stretch (sign: positive in tension), to 0.1 % of its amplitude
    assert np.max(np.abs(np.array(force) - k * s)) < 1e-3 * k * rate / omega
    with pytest.raises(InputError, match="coincide"):
        add_longitudinal_join(model, "x", front_body=a, front_point_m=(0, 0, 0), rear_body=a,
                              rear_point_m=(0, 0, 0), stiffness_n_per_m=k, damping_ns_per_m=0)
