"""A 3-D HXD1 under full traction on level tangent: against the 1-D engine, then at the
adhesion limit.

The same locomotive file (its [traction] envelope, evaluated by trainsim3d.forces.traction in
both models) and the same command (notch 12 of 12 from t = 0) in both models. Two known
differences are taken out by closed form, not by tolerance (as in test_mbs_braking):

- the 3-D model has no running resistance (TB/T 1407 terms are 1-D data), so the 1-D
  locomotive runs with its resistance set to zero;
- the 3-D wheelsets spin and the motors' rotors turn with them (Table 1 of MA_BAOSHEN reduced
  to the axle: 1 272 kg m^2 per axle): the motor torque also accelerates that inertia, so the
  3-D locomotive accelerates as a mass ``m + sum(I_spin / r^2)`` = 200 t + 8 x 1272 / 0.625^2
  = 226.05 t; the 1-D locomotive is given that mass (the 1-D adhesion cap, 0.39 m g, stays
  above the envelope's 576 kN at 60 km/h either way).

References
----------
MA_BAOSHEN, Table 1.
TRAIN_TRACK_2016, section 4 and eq. 3.
SHEN_HEDRICK_ELKINS_1983
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal.controls import ControlEvent
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.longitudinal.profile import level_straight_profile
from trainsim3d.longitudinal.solver import solve
from trainsim3d.mbs import ConsistVehicle, build_consist
from trainsim3d.mbs.locomotive import NotchSchedule
from trainsim3d.params.mbs_vehicle import load_mbs_vehicle
from trainsim3d.params.track3d import track3d_from_table
from trainsim3d.params.vehicles import load_vehicle
from trainsim3d.track import load_route
from trainsim3d.units import G_MPS2

START_KMH = 60.0


def _run(friction: float, duration_s: float, notch: float = 12):
    spec = load_vehicle("hxd1")
    loco = load_mbs_vehicle("hxd1")
    settings = track3d_from_table({"settle_s": 0.5, "output_interval_s": 0.05,
                                   "speed_control": False, "friction_top": friction},
                                  where="test [track3d]")
    consist = build_consist([ConsistVehicle(name="hxd1", wagon=loco, length_m=spec.length_m)],
                            load_route("level_tangent_10km"), settings=settings,
                            start_s_m=2000.0, speed_mps=START_KMH / 3.6,
                            traction=[(spec.traction, NotchSchedule([(0.0, notch)], notches=12))])
    return spec, loco, consist.run(duration_s, output_interval_s=0.05)


def _one_d(spec, loco, v0_mps: float, notch: float, duration_s: float) -> np.ndarray:
    """The 1-D locomotive's speeds (same sampling): no running resistance, the 3-D model's
    rotating inertia added to its mass (module docstring)."""
    spin = loco.axles * loco.wheelset.spin_inertia_kgm2 / loco.wheelset.radius_m ** 2
    free = dataclasses.replace(spec, mass_kg=spec.mass_kg + spin, resistance_a_n=0.0,
                               resistance_b_ns_per_m=0.0, resistance_c_ns2_per_m2=0.0,
                               curve_resistance_k_n_m=0.0)
    model = TrainModel(vehicles=(free,), connections=np.zeros((0, cp.N_PARAMS)),
                       profile=level_straight_profile())
    res = solve(model, [ControlEvent(time_s=0.0, notches={1: notch})], duration_s=duration_s,
                start_position_m=0.0, start_speed_mps=v0_mps, output_interval_s=0.05)
    return np.asarray(res.speed_mps)[:, 0]


def test_dynamic_brake_decelerates_as_the_1d_engine():
    """Notch -12: 461 kN of electric brake (the power limit 9.6 MW / 16.7 m/s lies above it),
    -461 / 8 x 0.625 = -36.0 kN m per axle; the speed drop within 2 % of the 1-D one (the
    reasons of the traction test; a drop of about 3 km/h in 1.5 s)."""
    spec, loco, h = _run(0.45, 1.5, notch=-12)
    v3 = h["v1_speed_kmh"] / 3.6
    for w in range(1, 9):
        np.testing.assert_allclose(h[f"v1_ws{w}_traction_torque_kNm"][1:],
                                   -461.0 / 8 * 0.625, rtol=1e-9)
    v1 = _one_d(spec, loco, float(v3[0]), -12, 1.5)
    assert v1[0] - v1[-1] > 0.8
    assert v3[0] - v3[-1] == pytest.approx(v1[0] - v1[-1], rel=2e-2)
    fx = sum(h[f"v1_ws{w}_creep_fx_kN"] for w in range(1, 9))
    assert np.all(fx[h["time_s"] > 0.5] < -350.0)  # the rails hold the locomotive back


def test_full_traction_accelerates_as_the_1d_engine():
    spec, loco, h = _run(0.45, 3.0)
    v3 = h["v1_speed_kmh"] / 3.6
    spin = loco.axles * loco.wheelset.spin_inertia_kgm2 / loco.wheelset.radius_m ** 2
    assert spin == pytest.approx(26051.0, rel=1e-3)
    v1 = _one_d(spec, loco, float(v3[0]), 12, 3.0)
    gain_1d, gain_3d = v1[-1] - v1[0], v3[-1] - v3[0]
    assert gain_1d > 5.0  # 60 -> about 83 km/h in 3 s: the power-limited part of the envelope
    # 1 %: the 3-D motors see their wheel's rim speed, (1 + creepage) times the forward speed
    # (creepage 0.16-0.27 % here), so their power-limited effort is lower by that much; the
    # creep losses take about as much again; the car body's speed also carries its pitch and
    # surge on the secondary (a few mm/s at 0.05 s sampling). Measured: gain ratio 0.998
    assert gain_3d == pytest.approx(gain_1d, rel=1e-2)
    np.testing.assert_allclose(v3, v1, rtol=1e-2)
    # below adhesion: the creepage stays in the micro-slip range (under 0.5 %)
    creep = np.array([h[f"v1_ws{w}_creep_x"] for w in range(1, 9)])
    assert np.max(np.abs(creep)) < 5e-3
    # the track receives the motors' effort less what spins the wheelsets up:
    # sum F_x = sum T / r - sum I a / r^2 (a = the measured acceleration), within 2 % late in
    # the run (body pitch oscillation on the secondary moves a few kN between axles and time)
    fx = sum(h[f"v1_ws{w}_creep_fx_kN"] for w in range(1, 9))
    torque = sum(h[f"v1_ws{w}_traction_torque_kNm"] for w in range(1, 9))
    acc = np.gradient(v3, h["time_s"])
    late = h["time_s"] > 1.0
    expect = torque / loco.wheelset.radius_m - 1e-3 * spin * acc
    np.testing.assert_allclose(fx[late], expect[late], rtol=2e-2)


def test_low_adhesion_wheelsets_slip_and_creep_force_saturates_at_mu_q():
    mu = 0.20
    spec, loco, h = _run(mu, 2.0)
    weight_kn = 1e-3 * spec.mass_kg * G_MPS2
    t = h["time_s"]
    fx = sum(h[f"v1_ws{w}_creep_fx_kN"] for w in range(1, 9))
    q = sum(h[k] for k in h if k.endswith("_Q_kN"))
    demand = sum(h[f"v1_ws{w}_traction_torque_kNm"] for w in range(1, 9)) \
        / loco.wheelset.radius_m
    slip = t >= 0.5
    # the demanded effort exceeds what the rail can give: 9.6 MW / 16.7 m/s = 576 kN at the
    # start against mu W = 0.2 x 1962 kN = 392 kN
    assert np.all(demand[slip] > 1.05 * mu * weight_kn)
    # every wheelset slips: from micro-slip (0.16-0.27 % carried 72 kN per axle on dry rail in
    # the test above) its creepage grows past 1 % within 0.5 s and stays there while the
    # demand exceeds mu Q (measured: 1.3-21 %; the creepage of the least excess falls late in
    # the run as the locomotive's speed grows faster than the slipping wheel's rim speed)
    creep = np.abs(np.array([h[f"v1_ws{w}_creep_x"] for w in range(1, 9)]))
    assert np.all(creep[:, 0] < 1e-3)
    assert np.all(creep[:, slip] > 1e-2)
    # the unloaded leading axle of each unit (the pitch of the body on its low traction rods
    # moves load rearwards) has the largest excess of demand over mu Q and slips most
    at_1s = np.argmin(np.abs(t - 1.0))
    assert creep[0, at_1s] > creep[3, at_1s] and creep[4, at_1s] > creep[7, at_1s]
    assert h["v1_ws1_left_Q_kN"][at_1s] < h["v1_ws4_left_Q_kN"][at_1s]
    # Shen-Hedrick-Elkins saturates at mu N: the track receives mu sum(Q) within 2 % (the
    # spin and lateral creepages share the friction budget a little; the sampled force and
    # load are those of the same instant). Measured: F_x / (mu Q) = 1.001 on every axle
    np.testing.assert_allclose(fx[slip], mu * q[slip], rtol=2e-2)
    for w in range(1, 9):
        qw = h[f"v1_ws{w}_left_Q_kN"] + h[f"v1_ws{w}_right_Q_kN"]
        np.testing.assert_allclose(h[f"v1_ws{w}_creep_fx_kN"][slip], mu * qw[slip], rtol=3e-2)
    # and the locomotive accelerates at mu g, not at the demand's (576 - 392) kN more
    v = h["v1_speed_kmh"] / 3.6
    gain = v[-1] - v[np.argmax(slip)]
    assert gain == pytest.approx(mu * G_MPS2 * (t[-1] - t[np.argmax(slip)]), rel=2e-2)
