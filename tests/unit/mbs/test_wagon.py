"""The 3-D freight wagon on the linear test rig (tests/unit/mbs/rig.py), against hand calculations.

Every run starts from the unloaded build state; gravity then loads the wagon. Friction is
switched off (column friction 0) where a closed form of the frictionless suspension is the
reference, and the nests get settle damping where only the rest state matters (damping does not
change a static deflection). Newton's absolute tolerance is 1e-3 N (see trainsim3d.mbs.wagon:
at 1e-6 N a wagon at rest stops Newton at the residual's round-off floor); 1 mN is 1e-9 of the
weight, far below every tolerance here.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import curve_fit

from .planar import CrossSection
from .rig import DAMPING_NS_PER_M, VERTICAL_N_PER_M, add_rig
from trainsim3d.errors import InputError
from trainsim3d.mbs.connectors import add_spring_damper
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wagon import add_wagon, centre_plate_law, commit_friction, side_bearing_law
from trainsim3d.params.mbs import load_mbs_wagon
from trainsim3d.track import load_route
from trainsim3d.units import G_MPS2

SETTINGS = SolverSettings(newton_absolute_tolerance=1e-3)


def _variant(name, *, friction=True, nest_damping_ns_per_m=None):
    w = load_mbs_wagon(name)
    if not friction:
        w = dataclasses.replace(w, wedge=dataclasses.replace(w.wedge, column_friction=0.0))
    if nest_damping_ns_per_m is not None:
        w = dataclasses.replace(w, load_springs=dataclasses.replace(
            w.load_springs, damping_ns_per_m=nest_damping_ns_per_m))
    return w


def _build(w, route_name="level_tangent_10km"):
    route = load_route(route_name)
    model = MbsModel(settings=SETTINGS)
    wagon = add_wagon(model, route, wagon=w, vehicle=1, s_m=route.start_m + 100.0)
    rig = add_rig(model, wagon.wheelsets)
    return model, wagon, rig


@pytest.mark.parametrize("name", ["c80", "c80_tare", "c70", "c70_tare"])
def test_static_settling_matches_the_spring_rates(name):
    """At rest: wheel loads sum to the weight; each deflection is its share of the weight over
    its rate (nests and control springs of a side in parallel; pads in series below them).

    Settle damping 5e5 N s/m per side gives damping ratios 0.7 (loaded) to about 2 (tare): after
    1.5 s the slowest transient is below 1e-5 of the drop. Tolerances: 0.1 % on the load sum (the
    issue's figure; measured ~1e-7), 0.2 % on deflections (the rotation-vector model is exact
    for these linear elements; what remains is the settling transient).
    """
    w = _variant(name, friction=False, nest_damping_ns_per_m=5e5)
    model, wagon, rig = _build(w)
    model.solve(1.5)
    loads = rig.wheel_loads_n(model)
    assert len(loads) == 8
    assert sum(loads.values()) == pytest.approx(w.total_mass_kg * G_MPS2, rel=1e-3)
    out = wagon.sample(model)
    sprung_n = (w.body.mass_kg + 2.0 * w.bolster.mass_kg) * G_MPS2
    spring_mm = 1e3 * sprung_n / 4.0 / w.side_vertical_stiffness_n_per_m
    pad_mm = 1e3 * (sprung_n / 4.0 + w.side_frame.mass_kg * G_MPS2) / 2.0 \
        / w.primary.stiffness_z_n_per_m
    for b in (1, 2):
        for side in ("left", "right"):
            assert out[f"v1_b{b}_{side}_spring_defl_mm"] == pytest.approx(spring_mm, rel=2e-3)
        # the body's weight goes through the centre plate and the two side bearings
        carried = out[f"v1_b{b}_centre_plate_Fz_kN"] + out[f"v1_b{b}_side_bearing_left_Fz_kN"] \
            + out[f"v1_b{b}_side_bearing_right_Fz_kN"]
        assert carried == pytest.approx(1e-3 * w.body.mass_kg * G_MPS2 / 2.0, rel=2e-3)
    for ws in range(1, 5):
        assert out[f"v1_ws{ws}_left_primary_defl_mm"] == pytest.approx(pad_mm, rel=2e-3)
    # wheel loads are equal on a symmetric wagon at rest (each an eighth of the weight)
    assert np.ptp(list(loads.values())) < 1e-3 * w.total_mass_kg * G_MPS2 / 8.0


def test_settled_on_cant_the_rig_forces_balance_the_weight():
    """At rest in the R 500 m curve with 80 mm cant: the rig forces balance gravity as a vector
    (sum = W up), so in the track frame at the wagon centre Q = W cos(phi) and Y = -W sin(phi)
    (the rig holds the wagon against sliding down-slope to the low, left rail). Checks the
    placement on a canted curve and that no element leaks force. Tolerance 0.1 % of W. The run is
    3 s: the suspension settles in 1.5 s (damping ratio >= 0.7), but the regularised friction of
    plate and bearings lets the body creep down-slope inside the 3 mm bowl clearance (at about
    v_eps times the ratio of the down-slope force to the friction limit, ~2.5 mm/s) until it
    rests on the rim.
    """
    w = _variant("c80", friction=False, nest_damping_ns_per_m=5e5)
    route = load_route("curve_r500")
    model = MbsModel(settings=SETTINGS)
    s_m = 500.0
    wagon = add_wagon(model, route, wagon=w, vehicle=1, s_m=s_m)
    rig = add_rig(model, wagon.wheelsets)
    model.solve(3.0)
    weight = w.total_mass_kg * G_MPS2
    total = rig.total_force_n(model)
    assert total == pytest.approx([0.0, 0.0, weight], abs=1e-3 * weight)
    _, lateral, up = (np.asarray(v) for v in route.frame(s_m))
    sin_phi = -lateral[2]  # the left rail is the low one: the lateral axis points down-slope
    assert 0.05 < sin_phi < 0.06  # 80 mm over the 1.5 m rail spacing
    assert total @ up == pytest.approx(weight * math.sqrt(1.0 - sin_phi ** 2), abs=1e-3 * weight)
    assert total @ lateral == pytest.approx(-weight * sin_phi, abs=1e-3 * weight)
    loads = rig.wheel_loads_n(model)
    assert loads["v1_ws1_left"] > loads["v1_ws1_right"]  # the low rail carries more at rest


def _chain_bounce_hz(w):
    """Damped frequency of the lowest mode of the vertical chain ground-wheelsets-side
    frames-bolsters-body, lumped by hand from the data.

    Springs and dampers in parallel at each level: rig 8 wheels, pads 8, nests and control
    springs of 4 sides, 2 centre plates with 4 side bearings; masses 4 wheelsets, 4 side frames,
    2 bolsters, the body. Bounce is symmetric front to rear and left to right, so pitch and roll
    stay out. The frequency is the imaginary part of the eigenvalue of the first-order form.
    """
    k = [8 * VERTICAL_N_PER_M, 8 * w.primary.stiffness_z_n_per_m,
         4 * w.side_vertical_stiffness_n_per_m,
         2 * w.centre_plate.vertical_stiffness_n_per_m + 4 * w.side_bearing.stiffness_n_per_m]
    c = [8 * DAMPING_NS_PER_M, 8 * w.primary.damping_ns_per_m,
         4 * w.load_springs.damping_ns_per_m, 0.0]
    m = [4 * w.wheelset.mass_kg, 4 * w.side_frame.mass_kg, 2 * w.bolster.mass_kg, w.body.mass_kg]
    n = len(m)

    def chain(values):
        out = np.zeros((n, n))
        for i in range(n):
            out[i, i] += values[i]
            if i + 1 < n:
                out[i, i] += values[i + 1]
                out[i, i + 1] = out[i + 1, i] = -values[i + 1]
        return out
    minv = np.diag(1.0 / np.array(m))
    system = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ chain(k), -minv @ chain(c)]])
    lam = np.linalg.eigvals(system)
    return min(abs(v.imag) for v in lam if abs(v.imag) > 1e-6) / (2.0 * math.pi)


def _peak_frequency_hz(t, x):
    """Frequency from the spacing of the maxima of x (parabolic interpolation at each peak):
    the maxima of a damped linear mode are exactly one damped period apart."""
    idx = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    a, b, cc = x[idx - 1], x[idx], x[idx + 1]
    peaks = t[idx] + 0.5 * (a - cc) / (a - 2 * b + cc) * (t[1] - t[0])
    assert peaks.size >= 3
    return (peaks.size - 1) / (peaks[-1] - peaks[0])


@pytest.mark.parametrize("name", ["c80", "c80_tare", "c70", "c70_tare"])
def test_bounce_frequency_matches_the_hand_calculation(name):
    """Free bounce after the drop from the unloaded state, friction off.

    Nest damping 7e4 N s/m per side (damping ratio about 0.1 loaded, 0.25 tare) keeps the
    rebound from unloading the centre plate (an undamped drop rebounds to the unloaded state,
    where the plate's rocking limit F_v R vanishes). Tolerance 1 %: the chain has the same
    springs, dampers and masses; the 3-D model differs by the rotational terms, which a
    symmetric bounce does not load, and generalized-alpha's period error ((omega h)^2 ~ 1e-4 at
    h = 5e-4 s) is far smaller.
    """
    w = _variant(name, friction=False, nest_damping_ns_per_m=7e4)
    model, wagon, _ = _build(w)
    record = []
    model.add_sampler(5e-4, lambda t: record.append((t, model.position(wagon.body)[2])))
    model.solve(0.6 if name.endswith("_tare") else 1.6)
    t, z = (np.array(v) for v in zip(*record))
    measured = _peak_frequency_hz(t, z)
    expected = _chain_bounce_hz(w)
    assert 1.5 < expected < 8.0
    assert measured == pytest.approx(expected, rel=0.01)


def _two_mode_fit(t, x, guesses_hz, zetas):
    """Fit x(t) = c + sum of two damped oscillations; return the two frequencies (Hz)."""
    def model(t, c, a1, b1, s1, w1, a2, b2, s2, w2):
        return (c + np.exp(-s1 * t) * (a1 * np.cos(w1 * t) + b1 * np.sin(w1 * t))
                + np.exp(-s2 * t) * (a2 * np.cos(w2 * t) + b2 * np.sin(w2 * t)))
    w1, w2 = (2.0 * math.pi * f for f in guesses_hz)
    start = [0.0, 0.0, 1e-3, zetas[0] * w1, w1, 0.0, 1e-3, zetas[1] * w2, w2]
    p, _ = curve_fit(model, t, x, p0=start, maxfev=20000)
    residual = x - model(t, *p)
    return p[4] / (2.0 * math.pi), p[8] / (2.0 * math.pi), float(np.sqrt(np.mean(residual ** 2)))


@pytest.mark.parametrize("name", ["c80", "c70"])
def test_roll_frequencies_match_the_cross_section_hand_model(name):
    """C80 and C70 loaded, friction off, bowl clearance 0 (friction holds the plate under
    small motion in service; the hand model has no clearance), kicked at 0.02 rad/s in roll at
    the drop.

    Reference: the two sway (roll) modes of the lumped cross-section (tests/unit/mbs/planar.py),
    linearised at its own static equilibrium: lower sway about 0.89 Hz, upper sway about
    2.79 Hz for the C80 (the bounce, 2.30 Hz, is symmetric and does not show in the roll
    angle). Measured: the body roll angle fitted with two damped oscillations. Tolerance 1 %:
    the lumping is exact for a motion equal at both bogies, the fit leaves a residual below 1 %
    of the peak, and the rocking limit F_v R of the plate (about 76 kN m) is far from the
    moments of a 1 mrad roll. Tare wagons are not in this test: the C80 tare plate carries only
    about 17 kN (the preloaded side bearings take the rest), so the drop drives it onto its
    rocking limit and the roll is no longer linear.
    """
    w = load_mbs_wagon(name)
    w = dataclasses.replace(
        w, wedge=dataclasses.replace(w.wedge, column_friction=0.0),
        load_springs=dataclasses.replace(w.load_springs, damping_ns_per_m=7e4),
        centre_plate=dataclasses.replace(w.centre_plate, friction=0.0, radial_clearance_m=0.0),
        side_bearing=dataclasses.replace(w.side_bearing, friction=0.0))
    _, mass, damping, stiffness = CrossSection(w).linearise()
    n = mass.shape[0]
    first_order = np.block([[np.zeros((n, n)), np.eye(n)],
                            [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    lam, vec = np.linalg.eig(first_order)
    body_roll = n - 1  # the body is the last of the five planar bodies, roll its third coordinate
    sway = sorted((lam[i] for i in range(2 * n) if lam[i].imag > 0
                   and abs(vec[body_roll, i]) > 1e-3 * np.max(np.abs(vec[:n, i]))),
                  key=lambda v: v.imag)[:2]
    expected = [v.imag / (2.0 * math.pi) for v in sway]
    zetas = [-v.real / abs(v) for v in sway]
    assert 0.5 < expected[0] < 1.5 and 2.0 < expected[1] < 4.0

    model, wagon, _ = _build(w)
    axis = model.rotation(wagon.body)[:, 0]
    model.set_initial_velocity(wagon.body, velocity_mps=(0.0, 0.0, 0.0),
                               angular_velocity_radps=0.02 * axis)
    record = []
    model.add_sampler(2e-3, lambda t: record.append(
        (t, math.asin(model.rotation(wagon.body)[2, 1]))))
    model.solve(3.0)
    t, roll = (np.array(v) for v in zip(*record))
    f1, f2, rms = _two_mode_fit(t, roll, expected, zetas)
    assert rms < 0.01 * np.max(np.abs(roll))
    assert f1 == pytest.approx(expected[0], rel=0.01)
    assert f2 == pytest.approx(expected[1], rel=0.01)


def test_wedge_friction_follows_the_wedge_balance_and_rises_with_load():
    """During the first compression after the drop, the wedges' friction on the bolster equals
    mu_c N with N from the wedge balance of the control-spring force k_c delta (hand formula
    below), so it is proportional to the deflection and larger loaded than tare.

    At the sample of fastest compression the slip speed (~0.5 m/s) is 100x the regularisation
    speed (5 mm/s): the regularised law is within 1e-4 of Coulomb; tolerance 1 %.
    """
    ratios = {}
    for name in ("c80", "c80_tare"):
        w = _variant(name)
        model, wagon, _ = _build(w)
        record = []
        model.add_sampler(1e-3, lambda t: record.append(
            (t, wagon.sample(model)["v1_b1_left_spring_defl_mm"],
             wagon.sample(model)["v1_b1_left_wedge_Fz_kN"])))
        model.solve(0.25)
        t, defl_mm, wedge_kn = (np.array(v) for v in zip(*record))
        rate = np.gradient(defl_mm, t)
        i = int(np.argmax(rate))  # fastest compression (loading)
        assert rate[i] > 100.0  # mm/s
        wd = w.wedge
        control_n = wd.per_side * wd.control_spring_stiffness_n_per_m * 1e-3 * defl_mm[i]
        friction_n = 1e3 * wedge_kn[i] - control_n
        tan_t = math.tan(wd.angle_rad)
        mu_c, mu_s = wd.column_friction, wd.slope_friction
        per_wedge = control_n / wd.per_side
        normal = per_wedge * (1 - mu_s * tan_t) / (tan_t + mu_s - mu_c * (1 - mu_s * tan_t))
        assert friction_n == pytest.approx(wd.per_side * mu_c * normal, rel=0.01)
        ratios[name] = friction_n / defl_mm[i]
    # proportional to the deflection: the same friction per mm loaded and tare
    assert ratios["c80"] == pytest.approx(ratios["c80_tare"], rel=0.01)


def test_centre_plate_and_side_bearings_resist_yaw_with_the_closed_form_moment():
    """A body yawing on a fixed bolster: I_zz d(omega)/dt = -[(2/3) mu F_cp R + mu_sb (F_l + F_r)
    y_sb], with the weight shared between plate and preloaded bearings by their stiffness:
    delta = (W - 2 P_0) / (k_cp + 2 k_sb), F_cp = k_cp delta, F_sb = P_0 + k_sb delta.

    The bearings' regularisation speed is set 1e-4 (so the sign function is within 1e-5 of 1
    at omega >= 0.05 rad/s); the plate's stick/slip friction slides at its limit (its yaw
    spring loads in 1e-4 rad, 1.3 ms at 0.08 rad/s, and its limit lags the vertical force by
    one step); the plate's undamped vertical ringing (about 35 Hz) averages out of a linear fit
    over 0.4 s. Tolerance 1 %.
    """
    w = load_mbs_wagon("c80")
    w = dataclasses.replace(
        w, side_bearing=dataclasses.replace(w.side_bearing, regularisation_speed_mps=1e-4))
    model = MbsModel(settings=SETTINGS)
    mass, izz, lever = 40000.0, 4.0e5, 1.2
    cp, sb = w.centre_plate, w.side_bearing
    weight = mass * G_MPS2
    delta = (weight - 2 * sb.preload_n) / (cp.vertical_stiffness_n_per_m + 2 * sb.stiffness_n_per_m)
    # the body starts at its static deflection: dropped from the unloaded build state, the
    # plate's vertical force rang by +-200 kN at 35 Hz and the stick spring (yaw stiffness
    # k R^2 / 2) could not follow a limit changing that fast, measured 6 % under the mean
    body = model.add_rigid_body("body", mass_kg=mass, inertia_kgm2=(6e4, 4e5, izz),
                                position_m=(0.0, 0.0, cp.height_m + lever),
                                angular_velocity_radps=(0.0, 0.0, 0.08))
    eye = np.eye(3)
    plate_law = centre_plate_law(w)
    plate = add_spring_damper(model, (None, body), name="plate",
                              point_m=(0.0, 0.0, cp.height_m), frame=eye, law=plate_law)
    model.add_pre_step(lambda t: commit_friction(model, [(plate_law, plate)]))
    for sign in (1.0, -1.0):
        add_spring_damper(model, (None, body), name=f"sb{sign}",
                          point_m=(0.0, sign * sb.half_spacing_m, sb.height_m), frame=eye,
                          law=side_bearing_law(w))
    model.mbs.SetNodeParameter(body._node, "initialCoordinates", [0.0, 0.0, -delta, 0.0, 0.0, 0.0])
    record = []
    model.add_sampler(1e-3, lambda t: record.append((t, model.angular_velocity(body)[2])))
    model.solve(0.4)
    t, omega = (np.array(v) for v in zip(*record))
    slope = np.polyfit(t, omega, 1)[0]
    f_cp = cp.vertical_stiffness_n_per_m * delta
    f_sb = sb.preload_n + sb.stiffness_n_per_m * delta
    moment = (2.0 / 3.0) * cp.friction * f_cp * cp.radius_m \
        + sb.friction * 2 * f_sb * sb.half_spacing_m
    assert omega[-1] > 0.05
    assert slope == pytest.approx(-moment / izz, rel=0.01)


def test_handle_points_names_and_bad_placement():
    w = load_mbs_wagon("c70")
    route = load_route("curve_r500")
    model = MbsModel(settings=SETTINGS)
    scene = Scene()
    wagon = add_wagon(model, route, wagon=w, vehicle=2, s_m=route.start_m + 500.0, speed_mps=16.7,
                      scene=scene)
    assert len(scene) == 11  # body + 2 x (bolster, 2 side frames, 2 wheelsets)
    body_mesh = next(p.mesh for p in scene.meshes(model) if p.name == "v2_body")
    # the body box reaches from the centre plate up, its centre at the body's centre
    assert body_mesh.bounds.mean(axis=0) == pytest.approx(model.position(wagon.body), abs=1e-9)
    assert [ws.body.name for ws in wagon.wheelsets] == [f"v2_ws{i}" for i in range(1, 5)]
    assert [ws.start_s_m for ws in wagon.wheelsets] == pytest.approx(
        [route.start_m + 500.0 + d for d in (4.605 + 0.915, 4.605 - 0.915, -4.605 + 0.915,
                                            -4.605 - 0.915)])
    front = wagon.draft_key_point_m("front")
    assert front == pytest.approx([6.188, 0.0, 0.88 - 2.05])
    assert wagon.draft_key_point_m("rear")[0] == pytest.approx(-6.188)
    assert len(wagon.axle_box_points()) == 8
    # every wheelset sits on the track centre line at its own route position, radius above it
    for ws in wagon.wheelsets:
        expected = np.asarray(route.position(ws.start_s_m)) \
            + ws.radius_m * np.asarray(route.frame(ws.start_s_m)[2])
        assert np.linalg.norm(model.position(ws.body) - expected) < 1e-9
    # running in the circular curve: everything above the wheelsets yaws at V / R (R 500 m)
    for body in (wagon.body, wagon.bogies[0].bolster, wagon.bogies[1].side_frames[0]):
        assert model.angular_velocity(body) @ np.asarray(route.frame(route.start_m + 500.0)[2]) \
            == pytest.approx(16.7 / 500.0, rel=1e-3)
    with pytest.raises(InputError, match="draft key end"):
        wagon.draft_key_point_m("middle")
    with pytest.raises(InputError, match="does not fit on the route"):
        add_wagon(model, route, wagon=w, vehicle=3, s_m=route.start_m + 1.0)
