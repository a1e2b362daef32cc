"""The 3-D coupler: bar between the draft keys on a steady curve under compression.

Two car bodies (no bogies: each is held on the curve by two stiff ground springs at its
bogie centres, free along the track but for 1e4 N/m) are pushed together by prescribed end
forces; the coupler between them then carries the compression F, and its swing angles and key
forces are compared with the closed-form chord geometry and the bar's equilibrium (eq. 9).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.forces.coupler_lateral import (draft_key_lateral_forces_n,
                                               rotary_stop_moment_nm,
                                               steady_curve_swing_angle_rad, tail_friction_n)
from trainsim3d.longitudinal.model import connection_params, linear_slack_row
from trainsim3d.mbs import coupler as coupler_module
from trainsim3d.mbs.connectors import add_spring_damper
from trainsim3d.mbs.coupler import CouplerSpec, add_coupler, add_end_coupler
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track.alignment import ElementSpec, build_alignment

R_M, HALF_BOGIE_M, KEY_M, LENGTH_M = 300.0, 4.1, 5.2, 12.0
GEAR_N_PER_M, SLACK_M, FORCE_N = 5e7, 0.02, 1e6


@dataclasses.dataclass(frozen=True)
class Car:
    vehicle: int
    body: object

    def draft_key_point_m(self, end):
        return np.array([KEY_M if end == "front" else -KEY_M, 0.0, 0.0])


def _two_cars_under_compression(coupler_end):
    route = build_alignment([ElementSpec("circular", 300.0, radius_m=R_M)])
    # 1e-2: Newton's scaled residual floor on the 1e9 N/m ground springs (as the wagon tests)
    model = MbsModel(settings=SolverSettings(newton_absolute_tolerance=1e-2))
    cars = []
    for k, s in enumerate((150.0, 150.0 - LENGTH_M), start=1):
        pf, _ = track_pose(route, s + HALF_BOGIE_M, height_m=1.0)
        pr, _ = track_pose(route, s - HALF_BOGIE_M, height_m=1.0)
        x = (pf - pr) / np.linalg.norm(pf - pr)
        z = np.array([0.0, 0.0, 1.0])
        body = model.add_rigid_body(f"v{k}_body", mass_kg=1e5, inertia_kgm2=(1e5, 1.5e6, 1.5e6),
                                    position_m=0.5 * (pf + pr),
                                    rotation=np.column_stack([x, np.cross(z, x), z]),
                                    gravity=False)
        for j, s_c in enumerate((s + HALF_BOGIE_M, s - HALF_BOGIE_M)):
            p, frame = track_pose(route, s_c, height_m=1.0)
            add_spring_damper(model, (None, body), name=f"ground{k}{j}", point_m=p, frame=frame,
                              stiffness=(1e4, 1e9, 1e9, 1e9, 0, 0),
                              damping=(1e4, 1e6, 1e6, 0, 0, 0))
        cars.append(Car(k, body))
    spec = CouplerSpec(draft_gear_row=linear_slack_row(stiffness_n_per_m=GEAR_N_PER_M,
                                                       damping_ns_per_m=2e6, slack_m=SLACK_M),
                       front=coupler_end, rear=coupler_end)
    coupler = add_coupler(model, cars[0], cars[1], spec=spec, number=1)

    def push(t_s):
        return -FORCE_N * min(1.0, t_s / 0.5)

    add_end_coupler(model, cars[0], end="front", number=1, force_n=push)
    add_end_coupler(model, cars[1], end="rear", number=2, force_n=push)
    model.solve(2.0)
    return model, coupler


def _frictionless():
    # no tail friction: eq. 9 without moments holds only if nothing else acts on the bar
    return dataclasses.replace(load_mbs_wagon("c80").coupler, tail_mu_stick=0.0,
                               tail_mu_slip=0.0, tail_stick_stiffness_n_per_m=0.0,
                               tail_stick_damping_ns_per_m=0.0)


def test_steady_curve_swing_angles_and_lateral_force():
    model, coupler = _two_cars_under_compression(_frictionless())
    out = coupler.sample(model)
    force = coupler.axial_force_n(model)
    # the cars' longitudinal balance: the end forces act along the car axes, the bar at theta
    # to them, so the bar carries F / cos(theta) (cos 1.1 deg = 0.9998); 0.2 % covers the
    # ground springs' 1e4 N/m over the 15 mm each car moves (150 N) and the gear's damping
    # transient left after 1.5 s at the full force (axial mode 3.6 Hz, damped 60 %)
    assert -force == pytest.approx(FORCE_N, rel=2e-3)
    # chord geometry with the bar shortened by the slack half and the gear deflection F / k
    lc = coupler.bar_length_m - (0.5 * SLACK_M + FORCE_N / GEAR_N_PER_M)
    theta = steady_curve_swing_angle_rad(R_M, half_bogie_distance_m=HALF_BOGIE_M,
                                         key_offset_m=KEY_M, bar_length_m=lc)
    front, rear = coupler.swing_angles_rad(model)
    # left curve: the bar turns clockwise from the front car's backward axis, counter-clockwise
    # from the rear car's forward axis
    assert front < 0.0 < rear
    # the mean of the two is the symmetric chord: 0.2 % (the two pins' lateral give, 20 kN
    # on 1e8 N/m = 0.2 mm over the 1.6 m bar, 1.3e-4 rad, cancels in the mean)
    assert 0.5 * (rear - front) == pytest.approx(theta, rel=2e-3)
    # each angle: the whole connection deflection g = 30 mm sits at K1, along the front car's
    # axis, so the bar's front end sits g sin(theta) ~ g theta off the symmetric chord across
    # the bar: each angle is off by up to g theta / Lc (1.9 % of theta), in opposite directions
    g = 0.5 * SLACK_M + FORCE_N / GEAR_N_PER_M
    for angle in (-front, rear):
        assert abs(angle - theta) <= g * theta / lc
    # eq. 9 without moments: H1 = -F sin(theta_1) on the front car, H2 = F sin(theta_2) on
    # the rear, F the measured axial force (tension positive) and the measured angles; 1 %
    h1, h2 = draft_key_lateral_forces_n(force, front, rear, bar_length_m=coupler.bar_length_m)
    assert out["c1_lateral_kN"] * 1e3 == pytest.approx(h1, rel=1e-2)
    assert out["c1_lateral_rear_kN"] * 1e3 == pytest.approx(h2, rel=1e-2)
    assert out["c1_force_kN"] == pytest.approx(1e-3 * force)


def test_rotary_stop_beyond_free_angle_follows_eq3_and_eq9():
    free = math.radians(0.5)  # below the 1.14 deg of the curve: both stops bear
    end = dataclasses.replace(_frictionless(), free_angle_rad=free,
                              stop_stiffness_nm_per_rad=2e7)
    model, coupler = _two_cars_under_compression(end)
    front, rear = coupler.swing_angles_rad(model)
    m_front, m_rear = coupler.key_moments_nm(model)
    # eq. 3 on the measured angles: the moment on each car is k_b (alpha - sign theta_max)
    # (the element's torque on the car); 1e-6 relative: the same angle enters both
    for angle, moment in ((front, m_front[2]), (rear, m_rear[2])):
        assert abs(angle) > free
        expected = rotary_stop_moment_nm(angle, free_angle_rad=free, stiffness_nm_per_rad=2e7)
        assert moment == pytest.approx(float(expected), rel=1e-6)
    # eq. 9 with the moments the cars apply to the bar (minus those on the cars): the bar's
    # equilibrium, to 1 % (the bar's mass, 800 kg, is at rest: no inertia term)
    force = coupler.axial_force_n(model)
    h1, h2 = draft_key_lateral_forces_n(force, front, rear, moment_front_nm=-m_front[2],
                                        moment_rear_nm=-m_rear[2],
                                        bar_length_m=coupler.bar_length_m)
    f1, f2 = coupler.key_forces_n(model)
    assert f1[1] == pytest.approx(h1, rel=1e-2)
    assert f2[1] == pytest.approx(h2, rel=1e-2)
    # the two stops' moments nearly cancel on a steady curve (opposite angles), yet their
    # shear (M1 + M2) / Lc changes H1 by about 20 %, twenty times the tolerance: not vacuous
    assert abs(h1 + force * math.sin(front)) > 0.1 * abs(force * math.sin(front))


def test_tail_friction_through_stick_and_slip_keeps_newton_converging():
    """Two cars on tangent track under 100 kN compression, the rear one shaken laterally
    (20 kN at 2 Hz on soft lateral springs): the bar's yaw against the rear car passes the
    tail's switch speed back and forth. With eq. 4 evaluated in every Newton iteration this
    solve stopped at 0.21 s (the stick and slip forces alternating between iterations, as in
    the C70 run on R 500 m that diverged at 4.57 s); with the regularised law it runs, and
    the tail moment is eq. 4's: the slip moment -sign(v) mu_slip Fc r whenever the tail
    slides faster than the switch speed, never more than mu_stick Fc r."""
    route = build_alignment([ElementSpec("tangent", 300.0)])
    model = MbsModel(settings=SolverSettings(newton_absolute_tolerance=1e-2))
    cars = []
    for k, s in enumerate((150.0, 150.0 - LENGTH_M), start=1):
        p, frame = track_pose(route, s, height_m=1.0)
        body = model.add_rigid_body(f"v{k}_body", mass_kg=1e5, inertia_kgm2=(1e5, 1.5e6, 1.5e6),
                                    position_m=p, rotation=frame, gravity=False)
        lateral = 1e9 if k == 1 else 1e6
        for j, s_c in enumerate((s + HALF_BOGIE_M, s - HALF_BOGIE_M)):
            pc, fr = track_pose(route, s_c, height_m=1.0)
            add_spring_damper(model, (None, body), name=f"ground{k}{j}", point_m=pc, frame=fr,
                              stiffness=(1e4, lateral, 1e9, 1e9, 0, 0),
                              damping=(1e4, 1e3, 1e6, 0, 0, 0))
        cars.append(Car(k, body))
    end = load_mbs_wagon("c80").coupler
    spec = CouplerSpec(draft_gear_row=linear_slack_row(stiffness_n_per_m=GEAR_N_PER_M,
                                                       damping_ns_per_m=2e6, slack_m=SLACK_M),
                       front=end, rear=end)
    coupler = add_coupler(model, cars[0], cars[1], spec=spec, number=1)

    def push(t_s):
        return -1e5 * min(1.0, t_s / 0.3)

    add_end_coupler(model, cars[0], end="front", number=1, force_n=push)
    add_end_coupler(model, cars[1], end="rear", number=2, force_n=push)
    model.add_force(cars[1].body, lambda t: (0.0, 2e4 * math.sin(4.0 * math.pi * t)
                                             * min(1.0, t / 0.3), 0.0))
    state = coupler._state
    r = end.tail_radius_m
    slipping, sticking = [], []

    def record(_t_s):  # after the coupler's commit (registered later): the step's start
        compression = max(-state.force_n, 0.0)
        if compression < 0.5e5:
            return
        yaw = coupler.swing_angles_rad(model)[1]
        rate = float(coupler_module._angular_velocity(model, state.k2)[2])
        moment = state.tail_rear.moment(compression, yaw, rate)
        if abs(r * rate) > end.tail_switch_speed_mps:
            eq4, _ = tail_friction_n(compression, 0.0, r * rate,
                                     stick_stiffness_n_per_m=end.tail_stick_stiffness_n_per_m,
                                     stick_damping_ns_per_m=end.tail_stick_damping_ns_per_m,
                                     switch_speed_mps=end.tail_switch_speed_mps,
                                     mu_stick=end.tail_mu_stick, mu_slip=end.tail_mu_slip)
            slipping.append((moment, r * eq4))
        else:
            sticking.append(abs(moment) / (end.tail_mu_stick * compression * r))

    model.add_pre_step(record)
    model.solve(2.0)
    # both branches visited many times (measured: about 2700 of 4000 steps sliding)
    assert len(slipping) > 500 and len(sticking) > 100
    got, expected = np.array(slipping).T
    assert got == pytest.approx(expected, rel=1e-9)
    assert max(sticking) <= 1.0 + 1e-12


def test_mt2_gear_loaded_slowly_gives_a_smooth_force():
    """Two cars on tangent track pushed together by end forces rising at 100 kN/s through the
    C80 connection's MT-2 gear (the 1-D engine's row): loaded slowly, the gear's low-speed
    compensation (MA_BAOSHEN eq. 11) falls with the deflection rate. With the law's rate taken
    at K1 it drove the bar's own axial mode on its K2 pin (negative damping): the force
    chattered, 318 steps with jumps above 5 kN and an RMS change of 5.8 kN per step (and the
    curving-under-braking run showed jumps of 33 kN between steps). With the connection's
    rate (car key to car key) the force follows the push: measured 4 such steps, RMS 0.7 kN
    per step, from the slack's closing (the gear's preload of 100 kN taken up at once)."""
    route = build_alignment([ElementSpec("tangent", 300.0)])
    model = MbsModel(settings=SolverSettings(newton_absolute_tolerance=1e-2))
    cars = []
    for k, s in enumerate((150.0, 150.0 - LENGTH_M), start=1):
        p, frame = track_pose(route, s, height_m=1.0)
        body = model.add_rigid_body(f"v{k}_body", mass_kg=1e5, inertia_kgm2=(1e5, 1.5e6, 1.5e6),
                                    position_m=p, rotation=frame, gravity=False)
        for j, s_c in enumerate((s + HALF_BOGIE_M, s - HALF_BOGIE_M)):
            pc, fr = track_pose(route, s_c, height_m=1.0)
            add_spring_damper(model, (None, body), name=f"ground{k}{j}", point_m=pc, frame=fr,
                              stiffness=(1e4, 1e9, 1e9, 1e9, 0, 0),
                              damping=(1e4, 1e6, 1e6, 0, 0, 0))
        cars.append(Car(k, body))
    c80 = load_vehicle("c80")
    spec = CouplerSpec(draft_gear_row=connection_params(c80, c80),
                       front=load_mbs_wagon("c80").coupler, rear=load_mbs_wagon("c80").coupler)
    coupler = add_coupler(model, cars[0], cars[1], spec=spec, number=1)
    add_end_coupler(model, cars[0], end="front", number=1, force_n=lambda t: -1e5 * t)
    add_end_coupler(model, cars[1], end="rear", number=2, force_n=lambda t: -1e5 * t)
    record = []
    model.add_pre_step(lambda t: record.append((coupler.axial_force_n(model),
                                                coupler._state.gap_m)))
    model.solve(4.0)
    force, gap = np.array(record).T
    loaded = gap[1:] < -0.006  # beyond the 10 mm slack's half: the gear deflects
    jumps = np.abs(np.diff(force))[loaded]
    assert loaded.sum() > 4000  # most of the 8000 steps
    assert (jumps > 5e3).sum() <= 20
    assert np.sqrt(np.mean(jumps ** 2)) < 1.5e3
    # and the force is what the push says: the cars' inertia takes a share of the end
    # forces' 400 kN while the gear is still closing; measured 400.2 kN at 4 s
    assert -force[-1] == pytest.approx(4e5, rel=0.02)


def test_bad_coupler_input_is_refused():
    end = load_mbs_wagon("c80").coupler
    with pytest.raises(InputError, match="draft_gear_row"):
        CouplerSpec(draft_gear_row=np.zeros(3), front=end, rear=end)
    model = MbsModel()
    a = Car(1, model.add_rigid_body("a", mass_kg=1.0, inertia_kgm2=(1, 1, 1),
                                    position_m=(0.0, 0.0, 0.0)))
    b = Car(2, model.add_rigid_body("b", mass_kg=1.0, inertia_kgm2=(1, 1, 1),
                                    position_m=(-30.0, 0.0, 0.0)))
    spec = CouplerSpec(draft_gear_row=linear_slack_row(stiffness_n_per_m=1e7,
                                                       damping_ns_per_m=0.0, slack_m=0.0),
                       front=end, rear=end)
    with pytest.raises(InputError, match="apart"):
        add_coupler(model, a, b, spec=spec, number=1)
    with pytest.raises(InputError, match="end"):
        add_end_coupler(model, a, end="side", number=1, force_n=lambda t: 0.0)
