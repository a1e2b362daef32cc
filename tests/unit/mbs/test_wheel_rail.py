"""Wheel-rail contact element on one wheelset against closed forms and force balances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.contact import contact_table, equivalent_conicity, hertz_ellipse
from trainsim3d.errors import InputError
from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.system import MbsModel
from trainsim3d.mbs.wheel_rail import WheelRailSettings, add_wheel_rail, rail_friction
from trainsim3d.mbs.wheelset import add_wheelset
from trainsim3d.track import load_route
from trainsim3d.track.support import load_track_model, support_stiffness

from .conftest import RADIUS_M, ROLL_YAW_INERTIA_KGM2, SPIN_INERTIA_KGM2, WHEELSET_MASS_KG

G = 9.81


def _wheelset_on_track(table, *, speed_mps, load_n, support="rigid", lateral_m=0.0,
                       yaw_rad=0.0, settings=None, half_spacing_m=0.7465):
    route = load_route("level_tangent_10km")
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=100.0, mass_kg=WHEELSET_MASS_KG,
                      roll_yaw_inertia_kgm2=ROLL_YAW_INERTIA_KGM2,
                      spin_inertia_kgm2=SPIN_INERTIA_KGM2, radius_m=RADIUS_M,
                      contact_half_spacing_m=half_spacing_m, speed_mps=speed_mps,
                      lateral_m=lateral_m, yaw_rad=yaw_rad)
    rails = Rails(model, route, support=support)
    handle = add_wheel_rail(model, ws, rails, table, settings=settings)
    model.add_force(ws.body, lambda t: (0.0, 0.0, -load_n))
    return model, ws, rails, handle


def test_static_wheel_loads_sum_to_weight_and_penetration_is_hertz(coarse_table,
                                                                   lm_chn60_geometry):
    load = 100e3
    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=5.0, load_n=load)
    model.solve(0.3)
    out = handle.sample(model)
    weight_kn = (load + WHEELSET_MASS_KG * G) * 1e-3
    # 0.1 %: the brief's limit; after 0.3 s the 200 Hz wheel bounce (15 % damped) is gone
    assert out["v1_ws1_left_Q_kN"] + out["v1_ws1_right_Q_kN"] == pytest.approx(weight_kn,
                                                                               rel=1e-3)
    # axle height against Hertz's approach for the patch's normal force: the axle sinks by
    # approach / cos(delta) below the rigid contact height (independent: Johnson's closed form
    # through hertz_ellipse, the rigid height from the contact search itself)
    rigid = lm_chn60_geometry.solve(0.0)
    point = rigid.left[0]
    normal = handle.wheel_state(model, "left")["tread_N_n"]
    _, _, approach = hertz_ellipse(point.curvature_x_per_m, point.curvature_y_per_m,
                                   normal_force_n=normal)
    sink = rigid.axle_height_m - model.position(ws.body)[2]
    # 1 %: the spin creep force's vertical share (~0.2 % of Q) and the 0.5 mm table grid
    assert sink == pytest.approx(float(approach) / math.cos(point.contact_angle_rad), rel=1e-2)


def test_braking_torque_balanced_by_creep_then_saturates_at_mu_q(coarse_table,
                                                                 lm_chn60_geometry):
    load = 100e3
    radius = lm_chn60_geometry.solve(0.0).left[0].rolling_radius_m
    torque = 4000.0  # N m: 9.5 kN of creep force, 20 % of mu Q: linear-ish range
    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=10.0, load_n=load)
    # the propulsive force T / r keeps the speed, so steady state needs Fx r = T exactly
    model.add_force(ws.body, lambda t: (torque / radius, 0.0, 0.0))
    model.add_torque(ws.body, lambda t: (0.0, -torque, 0.0))
    model.solve(0.6)
    out = handle.sample(model)
    fx = (out["v1_ws1_left_Fx_kN"] + out["v1_ws1_right_Fx_kN"]) * 1e3
    # 1 %: steady state of the spin (time constant I / (C r^2 / V) of a few ms) is reached;
    # the remainder is the rolling-radius change with the 0.1 mm lateral drift
    assert -fx == pytest.approx(torque / radius, rel=1e-2)
    assert out["v1_ws1_left_creep_x"] > 0.0  # the braked wheel turns slower: positive creep

    mu = rail_friction("dry").top
    big = 1.5 * mu * 2.0 * (load + WHEELSET_MASS_KG * G) / 2.0 * radius
    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=10.0, load_n=load)
    model.add_force(ws.body, lambda t: (mu * (load + WHEELSET_MASS_KG * G), 0.0, 0.0))
    model.add_torque(ws.body, lambda t: (0.0, -big, 0.0))
    model.solve(0.4)
    left = handle.wheel_state(model, "left")
    # Shen-Hedrick-Elkins saturates at mu N exactly once u >= 3; 1 % for the lateral share of
    # the resultant (spin creepage) and the normal force's small variation
    assert -left["creep_fx_n"] == pytest.approx(mu * left["tread_N_n"], rel=1e-2)


def test_free_wheelset_oscillates_at_klingel_wavelength(coarse_table, lm_chn60_geometry):
    amplitude = 3e-3
    speed = 5.0
    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=speed, load_n=100e3,
                                                  lateral_m=amplitude)
    ys, ss = [], []
    model.add_sampler(0.01, lambda t: (ys.append(rails.wheelset_relative_pose(model, ws)[0]),
                                       ss.append(rails.route_position_m(ws))))
    model.solve(7.0)
    y = np.array(ys)
    s = np.array(ss)
    up = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))
    assert up.size >= 2, "no full lateral cycle"
    s_cross = s[up] - y[up] * (s[up + 1] - s[up]) / (y[up + 1] - y[up])
    wavelength = float(np.mean(np.diff(s_cross)))
    table = contact_table(lm_chn60_geometry, np.linspace(-0.006, 0.006, 121))
    conicity = float(equivalent_conicity(table.y_m, table.rolling_radius_difference_m,
                                         amplitude))
    half = 0.5 * (table.rail_y_left_m[60] + table.rail_y_right_m[60])
    klingel = 2.0 * math.pi * math.sqrt(RADIUS_M * half / conicity)
    # 5 %: the brief's bound; the free wheelset's inertia and creep shift the kinematic
    # wavelength by (V / V_crit)^2-order terms, small at 5 m/s
    assert wavelength == pytest.approx(klingel, rel=0.05)


@pytest.mark.parametrize("support", ["moving_rail_mass", "zhai_ballasted"])
def test_track_mass_static_deflection_is_series_stiffness(coarse_table, support):
    load = 100e3
    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=10.0, load_n=load,
                                                  support=support)
    model.solve(0.5)
    q = handle.sample(model)["v1_ws1_left_Q_kN"] * 1e3
    track = load_track_model(support)
    k = (track.vertical_stiffness_npm if support == "moving_rail_mass"
         else support_stiffness(track, "vertical"))
    _, vertical = rails.track_mass_deflection(model, ws, "left")
    # 1 %: the vehicle-track bounce (35-150 Hz, 15-30 % damped) has decayed after 0.5 s; the
    # vertical share of the creep forces on the rail is below 0.2 % of Q
    assert -vertical == pytest.approx(q / k, rel=1e-2)


def test_bad_settings_are_rejected():
    with pytest.raises(InputError, match="creep law"):
        WheelRailSettings(creep_law="kalkerr")
    with pytest.raises(InputError, match="rail friction"):
        rail_friction("icy")
    with pytest.raises(InputError, match="gauge_face"):
        rail_friction((0.4, 1.5))


def test_different_left_and_right_wheels_carry_the_weight():
    from trainsim3d.contact import ContactGeometry, WheelsetTrack
    from trainsim3d.mbs.contact_table import build_wheel_rail_table

    setup = WheelsetTrack(nominal_radius_m=RADIUS_M, rail_inclination_rad=math.atan(1 / 40))
    geometry = ContactGeometry("LM", "CHN60", setup, multi_point_gap_m=5e-3,
                               wheel_left="AAR1B", rail_left="136RE")
    table = build_wheel_rail_table(geometry, y_step_m=5e-4, y_max_m=0.012,
                                   yaw_rad=(-0.02, 0.0, 0.02))
    settings = WheelRailSettings(friction_left="wet", friction_right="lubricated_flange",
                                 creep_law="polach")
    model, ws, rails, handle = _wheelset_on_track(table, speed_mps=5.0, load_n=100e3,
                                                  settings=settings)
    model.solve(0.4)
    out = handle.sample(model)
    weight_kn = (100e3 + WHEELSET_MASS_KG * G) * 1e-3
    # 0.1 %: vertical force balance at rest, whatever the two wheels' shapes
    assert out["v1_ws1_left_Q_kN"] + out["v1_ws1_right_Q_kN"] == pytest.approx(weight_kn,
                                                                               rel=1e-3)
    # lateral balance: the two wheels' Y cancel (no lateral load), within 1 % of one Y
    assert abs(out["v1_ws1_left_Y_kN"] + out["v1_ws1_right_Y_kN"]) < \
        0.01 * abs(out["v1_ws1_left_Y_kN"]) + 1e-3
    assert handle.wheel_state(model, "left")["friction"] == rail_friction("wet").top


def test_wheelset_pushed_over_the_flange_stops_with_a_named_error(coarse_table):
    from trainsim3d.errors import SolverError
    from trainsim3d.mbs.wheel_rail import JOINT_ROTATION

    model, ws, rails, handle = _wheelset_on_track(coarse_table, speed_mps=5.0, load_n=50e3,
                                                  yaw_rad=0.02, lateral_m=5e-3)
    lateral = load_route("level_tangent_10km").frame(100.0)[1]
    model.add_force(ws.body, lambda t: tuple(400e3 * min(t, 0.5) * lateral))
    model.add_spring_to_ground(ws.body, stiffness=(0, 0, 0, 1e8, 0, 0),
                               damping=(0, 0, 0, 1e5, 0, 0), local_rotation=JOINT_ROTATION)
    with pytest.raises(SolverError, match="v1_ws1' left the contact table"):
        model.solve(1.5)


def test_wheelset_follows_a_vertical_rail_irregularity(coarse_table):
    from trainsim3d.track import LocalDefect, no_irregularity

    amplitude, wavelength, start = 2e-3, 10.0, 101.0
    defect = LocalDefect("sine_wave", position_m=start, amplitude_m=amplitude,
                         length_m=wavelength, component="vertical", rail="both")
    route = load_route("level_tangent_10km")
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=100.0, mass_kg=WHEELSET_MASS_KG,
                      roll_yaw_inertia_kgm2=ROLL_YAW_INERTIA_KGM2,
                      spin_inertia_kgm2=SPIN_INERTIA_KGM2, radius_m=RADIUS_M,
                      contact_half_spacing_m=0.7465, speed_mps=5.0)
    rails = Rails(model, route, irregularity=no_irregularity().with_defects(defect))
    add_wheel_rail(model, ws, rails, coarse_table)
    model.add_force(ws.body, lambda t: (0.0, 0.0, -100e3))
    rows = []
    model.add_sampler(0.01, lambda t: rows.append((rails.route_position_m(ws),
                                                   model.position(ws.body)[2])))
    model.solve(2.2)
    s, z = np.array(rows).T
    rest = z[s < start].mean()
    inside = (s > start + 0.5) & (s < start + wavelength)
    expected = rest + amplitude * np.sin(2.0 * math.pi * (s[inside] - start) / wavelength)
    # 2 % of the amplitude (40 um): the axle rides on its rails; the wheel load varies by the
    # vertical acceleration A (2 pi V / L)^2 = 0.02 m/s^2 (0.2 %, a Hertz approach change below
    # 0.1 um) and the wheel bounce started at the defect's kink decays within 0.5 m
    assert np.max(np.abs(z[inside] - expected)) < 0.02 * amplitude  # measured: 10 um


@pytest.mark.parametrize("route_name, into_transition_m, speed_mps", [
    ("curve_r300", 40.0, 20.0),   # V^2/R - g sin(phi) = +0.68 m/s^2 (cant deficiency)
    ("curve_r300", 55.0, 8.0),    # -0.44 m/s^2 (cant excess)
    ("curve_r500", 35.0, 22.0),   # +0.45 m/s^2
    ("curve_r500", 45.0, 8.0),    # -0.40 m/s^2
])
def test_curving_lateral_forces_balance_the_unbalanced_lateral_force(fine_table, route_name,
                                                                    into_transition_m,
                                                                    speed_mps):
    """From the clothoid into the canted circular curve: in the steady part the sum of Y over
    both wheels balances the lateral loads, m V^2 kappa cos(phi) - (m g + W) sin(phi), for the
    wheelset's mass m and a vertical (global) axle load W (signs from the route's curvature
    kappa and roll phi). The vehicle form with m the whole vehicle is the wagon model's test;
    a free 10 t wheelset (its axle load as mass) chattered on its flange instead of settling."""
    route = load_route(route_name)
    # start inside the entry transition (the second element), wherever the route puts it
    s0_m = float(route.element_start_m[1]) + into_transition_m
    load = 100e3
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=s0_m, mass_kg=WHEELSET_MASS_KG,
                      roll_yaw_inertia_kgm2=ROLL_YAW_INERTIA_KGM2,
                      spin_inertia_kgm2=SPIN_INERTIA_KGM2, radius_m=RADIUS_M,
                      contact_half_spacing_m=0.7465, speed_mps=speed_mps)
    rails = Rails(model, route)
    handle = add_wheel_rail(model, ws, rails, fine_table)
    model.add_force(ws.body, lambda t: (0.0, 0.0, -load))
    rows = []

    def sample(t):
        out = handle.sample(model)
        s = rails.route_position_m(ws)
        v = float(np.linalg.norm(model.velocity(ws.body)))
        rows.append((t, out["v1_ws1_left_Y_kN"] + out["v1_ws1_right_Y_kN"],
                     float(route.curvature(s)), float(route.roll(s)), v))
    model.add_sampler(0.05, sample)
    model.solve(3.5)
    steady = [r for r in rows if r[0] >= 3.0]
    assert steady and all(abs(r[2]) > 0.0 for r in steady), "not yet in the circular curve"
    for _, y_sum_kn, curvature, roll, v in steady:
        expected = (WHEELSET_MASS_KG * v ** 2 * curvature * math.cos(roll)
                    - (WHEELSET_MASS_KG * G + load) * math.sin(roll)) * 1e-3
        # 3 %: the brief's bound; the steady wheelset has no lateral acceleration relative to
        # the track, so only the longitudinal creep's lateral share (yaw of a few mrad) and the
        # speed loss to rolling resistance (below 0.1 %) remain
        assert y_sum_kn == pytest.approx(expected, rel=0.03)


# 7 s of a free wheelset (70-100 s on the loaded 2-core machine): slow suite
@pytest.mark.slow
def test_free_wheelset_on_a_balanced_curve_runs_on_its_pure_rolling_line(tmp_path,
                                                                       coarse_table,
                                                                       lm_chn60_geometry):
    """On a curve at its balance speed (no net lateral load) a free wheelset must roll without
    longitudinal slip: the outer wheel covers (R + b) / R of the centre's path, so it runs
    shifted outwards where the rolling-radius difference is 2 r0 b / R (the pure rolling line,
    Wickens, Fundamentals of Rail Vehicle Dynamics, 2003, ch. 2). A contact element that took
    the slip relative to the turning track frame instead of the rails would keep the wheelset
    centred. Measured: rolling line -5.70 mm, mean shift -5.57 mm (with the slip relative to
    the turning frame: -0.001 mm)."""
    radius_m, speed_mps = 1000.0, 15.0
    half = 0.7465
    # balance: tan(phi) = V^2 / (g R), with the cant over the 1.5 m between the rails' centres
    cant_m = 1.5 * speed_mps ** 2 / (G * radius_m)
    route_file = tmp_path / "r1000.toml"
    route_file.write_text(f"""[meta]
source = "test route"
[route]
max_cant_m = "150 mm"
[[elements]]
type = "tangent"
length_m = 40.0
[[elements]]
type = "clothoid"
length_m = 30.0
[[elements]]
type = "circular"
length_m = 300.0
radius_m = {radius_m}
cant_m = {cant_m}
[[elements]]
type = "clothoid"
length_m = 30.0
[[elements]]
type = "tangent"
length_m = 40.0
""")
    route = load_route(str(route_file))
    load = 100e3
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=20.0, mass_kg=WHEELSET_MASS_KG,
                      roll_yaw_inertia_kgm2=ROLL_YAW_INERTIA_KGM2,
                      spin_inertia_kgm2=SPIN_INERTIA_KGM2, radius_m=RADIUS_M,
                      contact_half_spacing_m=half, speed_mps=speed_mps)
    rails = Rails(model, route)
    add_wheel_rail(model, ws, rails, coarse_table)
    model.add_force(ws.body, lambda t: (0.0, 0.0, -load))
    rows = []
    model.add_sampler(0.01, lambda t: rows.append(
        (t, rails.route_position_m(ws), rails.wheelset_relative_pose(model, ws)[0])))
    model.solve(7.0)
    t, s, y = (np.array(c) for c in zip(*rows))
    steady = s > float(route.element_start_m[2]) + 20.0
    assert steady.sum() > 200, "not long enough in the circular curve"
    # the free wheelset's kinematic oscillation about its rolling line: average over whole
    # cycles (between the first and last upward crossing of the mean)
    ys, ss = y[steady], s[steady]
    centre = float(np.mean(ys))
    up = np.flatnonzero((ys[:-1] < centre) & (ys[1:] >= centre))
    if up.size >= 2:
        centre = float(np.mean(ys[up[0]:up[-1]]))
    kappa = float(route.curvature(float(ss[-1])))
    table = contact_table(lm_chn60_geometry, np.linspace(-0.008, 0.008, 161))
    # outer wheel larger by 2 r0 b kappa: r_left - r_right = -2 r0 b kappa (kappa > 0: left
    # curve, right rail outer)
    target = -2.0 * RADIUS_M * half * kappa
    dr = table.rolling_radius_difference_m
    order = np.argsort(dr)
    y_star = float(np.interp(target, dr[order], table.y_m[order]))
    assert abs(y_star) > 1e-3  # the check can tell a shift from a centred wheelset
    # 10 %: the oscillation's amplitude (about 1 mm) averages the slightly nonlinear
    # rolling-radius difference (LM/CHN60: its slope changes by about 10 % over +-2 mm); the
    # spin creep's lateral pull and the rolling resistance are second order
    print(f"pure rolling line: y* = {y_star * 1e3:.3f} mm, mean lateral shift "
          f"{centre * 1e3:.3f} mm over {up.size} cycles")
    assert centre == pytest.approx(y_star, rel=0.10), (centre, y_star)
