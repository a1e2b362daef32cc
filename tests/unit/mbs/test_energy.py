"""The 3-D energy account against closed forms: a body on a spring-damper under gravity, a
spinning body, a point force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.mbs.connectors import add_spring_damper
from trainsim3d.mbs.energy import EnergyAccount, category, linear_strain_energy_j
from trainsim3d.mbs.speed_control import add_point_force, set_point_force
from trainsim3d.mbs.system import MbsModel, SolverSettings


def _oscillator(*, damping: float, spin_radps: float = 0.0, push_n: float = 0.0):
    """A 100 kg body on a vertical spring-damper to ground (k = 1e5 N/m: 5 Hz), started
    unstrained and at rest, so it drops onto its spring; optionally spinning about its own
    (free) z axis and pushed along x by a constant force set each step."""
    model = MbsModel(settings=SolverSettings(step_s=5e-4, spectral_radius=1.0))
    body = model.add_rigid_body("b", mass_kg=100.0, inertia_kgm2=(1.0, 2.0, 3.0),
                                position_m=(0.0, 0.0, 1.0),
                                angular_velocity_radps=(0.0, 0.0, spin_radps))
    add_spring_damper(model, (None, body), name="v1_b1_left_springs", point_m=(0.0, 0.0, 1.0),
                      frame=np.eye(3), stiffness=(0.0, 1e4, 1e5, 1e6, 1e6, 0.0),
                      damping=(0.0, 0.0, damping, 0.0, 0.0, 0.0))
    if push_n:
        force = add_point_force(model, body)
        model.add_pre_step(lambda t: set_point_force(model, force, np.array([push_n, 0, 0])))
    return model, body


def test_energy_account_closes_on_a_damped_drop():
    model, _ = _oscillator(damping=2e3)
    account = EnergyAccount(model)
    model.solve(1.0)
    s = account.close()
    assert s.unaccounted == ()
    # the static deflection m g / k = 9.81 mm; after 1 s at damping ratio 0.32 the body rests
    # there: the spring holds U = 1/2 k x^2, gravity gave m g x, the damper took the rest
    x = 100.0 * 9.80665 / 1e5
    assert s.strain_change_j == pytest.approx(0.5 * 1e5 * x ** 2, rel=1e-3)
    assert s.potential_change_j == pytest.approx(-100.0 * 9.80665 * x, rel=1e-3)
    damper = s.work_j["load springs"] - s.strain_change_j
    assert damper == pytest.approx(0.5 * 1e5 * x ** 2, rel=2e-3)
    # work-energy theorem: the residual is the trapezoid's error (spectral radius 1: the
    # integrator conserves), below 1e-4 of the energy moved
    assert abs(s.residual_j) < 1e-4 * abs(s.potential_change_j)


def test_energy_account_books_rotation_and_a_point_force():
    model, body = _oscillator(damping=2e3, spin_radps=10.0, push_n=50.0)
    account = EnergyAccount(model)
    assert account.initial == {}
    model.solve(0.5)
    s = account.close()
    # the spin about the free axis is kept: T_rot = 1/2 I w^2 = 150 J at the start and end
    assert account.initial["rotation_j"] == pytest.approx(150.0, rel=1e-9)
    assert account.final["rotation_j"] == pytest.approx(150.0, rel=1e-6)
    # 50 N along x (no stiffness there) for 0.5 s on 100 kg: x = F t^2 / 2 m = 6.25 cm, the
    # force's work F x = 3.125 J booked as the loads' absorbed work -3.125 J
    assert s.work_j["loads"] == pytest.approx(-50.0 * 50.0 * 0.25 / 200.0, rel=1e-3)
    assert abs(s.residual_j) < 1e-4 * abs(s.potential_change_j)


def test_energy_helpers():
    assert category("v2_ws3_left_shoe") == "brake shoes"
    assert category("c4_key_front") == "couplers"
    assert category("v1_b2_side_bearing_left") == "side bearings"
    assert category("object17") == "other"
    k = np.array([2.0, 0, 0, 0, 0, 4.0])
    o = np.array([1.0, 0, 0, 0, 0, 0])
    assert linear_strain_energy_j(k, o, np.array([0.5, 9, 9, 9, 9, 1.0])) == \
        pytest.approx(0.25 + 2.0 + 0.5)
    assert math.isfinite(linear_strain_energy_j(k, o, np.zeros(6)))


def test_energy_account_books_an_axial_join():
    """Two 1 t bodies in free space (no gravity) closing at 1 m/s on a damped axial join:
    the join takes the relative motion's energy 1/4 m dv^2 = 250 J; whatever it holds as
    strain at the end is its 1/2 k (L - L0)^2."""
    from trainsim3d.mbs.joins import add_longitudinal_join

    model = MbsModel(settings=SolverSettings(step_s=5e-4, spectral_radius=1.0),
                     gravity_mps2=0.0)
    a = model.add_rigid_body("a", mass_kg=1000.0, inertia_kgm2=(1.0, 1.0, 1.0),
                             position_m=(0.0, 0.0, 0.0), velocity_mps=(-0.5, 0.0, 0.0))
    b = model.add_rigid_body("b", mass_kg=1000.0, inertia_kgm2=(1.0, 1.0, 1.0),
                             position_m=(-2.0, 0.0, 0.0), velocity_mps=(0.5, 0.0, 0.0))
    add_longitudinal_join(model, "join1", front_body=a, front_point_m=(0, 0, 0), rear_body=b,
                          rear_point_m=(0, 0, 0), stiffness_n_per_m=1e5, damping_ns_per_m=5e3)
    account = EnergyAccount(model)
    model.solve(2.0)
    s = account.close()
    assert s.unaccounted == ()
    assert s.kinetic_removed_j == pytest.approx(250.0, rel=1e-3)  # damping ratio 0.35 over 2 s
    assert s.work_j["other"] == pytest.approx(250.0, rel=1e-3)
    assert abs(s.residual_j) < 1e-4 * 250.0
