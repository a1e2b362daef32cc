"""MbsModel and the wheelset body against closed forms (free flight, rolling kinematics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError, SolverError
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wheelset import add_wheelset
from trainsim3d.track import load_route


def test_free_fall_and_spin_follow_closed_form():
    """A body thrown with a velocity and spin: z(t) = z0 + vz t - g t^2/2, spin unchanged.

    Generalized-alpha integrates constant acceleration exactly up to its O(h^2) start-up error
    on accelerations, so 1e-6 m over 0.2 s (h = 5e-4 s) is a generous bound.
    """
    model = MbsModel(settings=SolverSettings(step_s=5e-4))
    body = model.add_rigid_body("b", mass_kg=10.0, inertia_kgm2=(1.0, 2.0, 3.0),
                                position_m=(0.0, 0.0, 1.0), velocity_mps=(1.0, 0.0, 2.0),
                                angular_velocity_radps=(0.0, 3.0, 0.0))
    samples = []
    model.add_sampler(0.05, lambda t: samples.append((t, model.position(body)[2])))
    model.solve(0.2)
    t_end = 0.2
    z = model.position(body)[2]
    assert z == pytest.approx(1.0 + 2.0 * t_end - 0.5 * model.gravity_mps2 * t_end ** 2,
                              abs=1e-6)
    assert model.angular_velocity(body)[1] == pytest.approx(3.0, rel=1e-9)
    times = [t for t, _ in samples]
    assert times == pytest.approx([0.0, 0.05, 0.10, 0.15, 0.20], abs=1e-9)


def test_hooks_run_once_per_step():
    model = MbsModel(settings=SolverSettings(step_s=1e-3))
    model.add_rigid_body("b", mass_kg=1.0, inertia_kgm2=(1.0, 1.0, 1.0),
                         position_m=(0.0, 0.0, 0.0))
    calls = []
    model.add_pre_step(calls.append)
    model.solve(0.05)
    assert len(calls) == 50
    assert np.allclose(np.diff(calls), 1e-3)


def test_wheelset_rolls_without_slip_on_a_curve():
    """Spin omega = V/r0 about the axle: the nominal contact point has zero velocity."""
    route = load_route("curve_r300")
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=route.start_m + 50.0,
                      mass_kg=1200.0, roll_yaw_inertia_kgm2=700.0, spin_inertia_kgm2=110.0,
                      radius_m=0.42, contact_half_spacing_m=0.7465, speed_mps=20.0)
    tangent, lateral, up = (np.asarray(v) for v in route.frame(ws.start_s_m))
    v = model.velocity(ws.body)
    w = model.angular_velocity(ws.body)
    contact_velocity = v + np.cross(w, -ws.radius_m * up)
    assert np.linalg.norm(v) == pytest.approx(20.0)
    assert np.linalg.norm(contact_velocity) < 1e-9
    assert ws.tread_point_m("right")[1] == pytest.approx(-0.7465)


def test_bad_body_and_settings_are_refused():
    model = MbsModel()
    with pytest.raises(InputError, match="mass"):
        model.add_rigid_body("x", mass_kg=-1.0, inertia_kgm2=(1, 1, 1), position_m=(0, 0, 0))
    with pytest.raises(InputError, match="inertia"):
        model.add_rigid_body("x", mass_kg=1.0, inertia_kgm2=(1, -1, 1), position_m=(0, 0, 0))
    with pytest.raises(InputError, match="step_s"):
        SolverSettings(step_s=float("nan"))


def test_non_finite_state_is_a_named_divergence():
    """A hook that reports NaN stops the run with the time and the body, not silent success."""
    model = MbsModel(settings=SolverSettings(step_s=1e-3, check_finite_every=1))
    model.add_rigid_body("runaway", mass_kg=1.0, inertia_kgm2=(1.0, 1.0, 1.0),
                         position_m=(0.0, 0.0, 0.0))

    def hook(t):
        if t > 0.01:
            raise SolverError("body 'runaway': contact force is NaN")

    model.add_pre_step(hook)
    with pytest.raises(SolverError, match=r"t = 0\.01.*runaway"):
        model.solve(0.1)
    assert math.isfinite(model.settings.step_s)


def test_set_initial_velocity_kicks_a_rotated_body():
    """A body yawed 90 deg kicked with global v and omega: free flight keeps both (no torque on
    a body spinning about a principal axis); z follows v_z t - g t^2 / 2 (tolerance as above)."""
    model = MbsModel()
    yawed = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    body = model.add_rigid_body("kicked", mass_kg=2.0, inertia_kgm2=(1.0, 2.0, 3.0),
                                position_m=(0.0, 0.0, 0.0), rotation=yawed)
    model.set_initial_velocity(body, velocity_mps=(1.0, 0.0, 2.0),
                               angular_velocity_radps=(0.5, 0.0, 0.0))
    assert model.angular_velocity(body) == pytest.approx([0.5, 0.0, 0.0], abs=1e-12)
    model.solve(0.1)
    assert model.angular_velocity(body) == pytest.approx([0.5, 0.0, 0.0], abs=1e-9)
    assert model.position(body)[2] == pytest.approx(0.2 - 0.5 * model.gravity_mps2 * 0.01,
                                                    abs=1e-6)


def test_generalized_force_torque_and_stop_request_follow_closed_form():
    """A weightless body under a generalized force (2 N along global x, 3 N m about its own
    z axis, through one generic element): x = F t^2 / (2 m), w_z = M t / I_z exactly for
    constant loads (1e-6 relative: generalized-alpha integrates constant accelerations exactly
    but for its O(h^2) start-up error, 1e-6 of x at h = 1e-3 s over 0.1 s). A stop requested
    at t >= 0.1 s ends the run there without an error."""
    model = MbsModel(settings=SolverSettings(step_s=1e-3))
    body = model.add_rigid_body("b", mass_kg=4.0, inertia_kgm2=(1.0, 2.0, 6.0),
                                position_m=(0.0, 0.0, 0.0), gravity=False)
    model.add_generalized_force([body], lambda t, q, qt: np.array([2.0, 0, 0, 0, 0, 3.0]))
    model.add_pre_step(lambda t: model.request_stop("enough") if t >= 0.1 - 1e-9 else None)
    model.solve(1.0)
    assert model.stop_reason == "enough"
    t_end = float(model.mbs.systemData.GetTime())
    assert t_end == pytest.approx(0.1, abs=2e-3)
    assert model.position(body)[0] == pytest.approx(2.0 * t_end ** 2 / 8.0, rel=1e-6)
    assert model.angular_velocity(body)[2] == pytest.approx(3.0 * t_end / 6.0, rel=1e-6)
    assert model.reference_coordinates(body).shape == (6,)


def test_newton_failure_names_the_element_whose_force_jumped():
    """Two bodies on springs; from t = 0.02 s one element's law turns into a 1e9 N sign
    switch on its vertical displacement (no root Newton can converge to): the divergence
    message names that element and its body, not the other, calm one."""
    from trainsim3d.mbs.connectors import add_spring_damper

    model = MbsModel(settings=SolverSettings(step_s=1e-3, compiled_laws=False))
    switched = [False]
    calm = model.add_rigid_body("calm", mass_kg=10.0, inertia_kgm2=(1.0, 1.0, 1.0),
                                position_m=(0.0, 0.0, 0.0))
    wild = model.add_rigid_body("wild", mass_kg=10.0, inertia_kgm2=(1.0, 1.0, 1.0),
                                position_m=(5.0, 0.0, 0.0))

    def spring(d, phi, v, omega, ops):
        return tuple(1e5 * float(x) for x in d) + tuple(1e3 * float(x) for x in phi)

    def jumpy(d, phi, v, omega, ops):
        out = list(spring(d, phi, v, omega, ops))
        if switched[0]:
            out[2] = 1e9 * (1.0 if float(d[2]) + 1e-3 >= 0.0 else -1.0)
        return tuple(out)

    add_spring_damper(model, (None, calm), name="calm_spring", point_m=(0.0, 0.0, 0.0),
                      frame=np.eye(3), law=spring)
    add_spring_damper(model, (None, wild), name="wild_spring", point_m=(5.0, 0.0, 0.0),
                      frame=np.eye(3), law=jumpy)
    model.add_pre_step(lambda t: switched.__setitem__(0, t >= 0.02))
    with pytest.raises(SolverError) as info:
        model.solve(0.1)
    message = str(info.value)
    assert "element 'wild_spring'" in message and "body 'wild'" in message, message
