"""Brake shoes on one wheelset held in two side frames (no rails: the shoes alone act).

The side frames are fixed to ground by stiff springs; the wheelset hangs in them on linear
primary springs with a free spin and is given a spin of 20 rad/s with no forward speed, so the
shoe friction works on the spin alone and every number has a closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.mbs.bogie import SIDES, axle_frame
from trainsim3d.mbs.brake_shoe import BrakeSignal, ShoeBrake, add_brake_shoes
from trainsim3d.mbs.connectors import add_spring_damper
from trainsim3d.mbs.system import MbsModel, SolverSettings
from trainsim3d.mbs.wheelset import WheelsetHandle
from trainsim3d.params.mbs import BrakeShoeData

RADIUS_M, HALF_M, SPIN_I = 0.42, 0.7465, 110.0
PRIMARY_X_N_PER_M, BOX_M = 1.0e7, 1.0
BLOCK_N, MU = 18500.0, 0.30
K_C = 2.0e7


def _rig(*, braked: bool, spin_radps: float, yaw_torque_nm: float = 0.0,
         compiled: bool = True):
    model = MbsModel(settings=SolverSettings(newton_absolute_tolerance=1e-2,
                                             compiled_laws=compiled))
    rot = np.eye(3)
    body = model.add_rigid_body("v1_ws1", mass_kg=1200.0, inertia_kgm2=(700.0, SPIN_I, 700.0),
                                position_m=(0.0, 0.0, RADIUS_M), rotation=rot,
                                angular_velocity_radps=(0.0, spin_radps, 0.0), gravity=False)
    ws = WheelsetHandle(body=body, vehicle=1, index=1, radius_m=RADIUS_M,
                        contact_half_spacing_m=HALF_M, start_s_m=0.0)
    frames = []
    for side, sign in SIDES:
        pos = np.array([0.0, sign * BOX_M, RADIUS_M])
        sf = model.add_rigid_body(f"sf_{side}", mass_kg=500.0, inertia_kgm2=(50, 300, 300),
                                  position_m=pos, gravity=False)
        # 1e9: stiffer ground springs (1e10, 1e11) stopped Newton in the first steps
        model.add_spring_to_ground(sf, stiffness=(1e9,) * 6, damping=(1e6,) * 3 + (1e4,) * 3)
        # primary: longitudinal k_x, stiff laterally and vertically, free spin (element z)
        add_spring_damper(model, (sf, body), name=f"primary_{side}", point_m=pos,
                          frame=axle_frame(rot),
                          stiffness=(PRIMARY_X_N_PER_M, 1e8, 1e8, 0, 0, 0),
                          damping=(2e4, 1e5, 1e5, 0, 0, 0))
        frames.append(sf)
    if yaw_torque_nm:
        model.add_torque(body, lambda t: (0.0, 0.0, yaw_torque_nm), body_fixed=False)
    shoes = None
    if braked:
        signal = BrakeSignal([(0.0, 1.0)], apply_rate_per_s=10.0, release_rate_per_s=1.0)
        shoes = add_brake_shoes(model, ws, side_frames=(frames[0], frames[1]), inward_sign=-1.0,
                                brake=ShoeBrake(block_force_max_n=BLOCK_N, blocks=2,
                                                friction_constant=MU),
                                data=BrakeShoeData(beam_contact_stiffness_n_per_m=K_C,
                                                   regularisation_speed_mps=0.01),
                                signal=signal)
    return model, ws, shoes


def _kinetic_energy_j(model, ws):
    v = model.velocity(ws.body)
    w = model.rotation(ws.body).T @ model.angular_velocity(ws.body)
    return 0.5 * 1200.0 * float(v @ v) + 0.5 * float(w @ (np.array([700.0, SPIN_I, 700.0]) * w))


def test_braking_moment_spin_down_and_work_balance():
    model, ws, shoes = _rig(braked=True, spin_radps=20.0)
    e0 = _kinetic_energy_j(model, ws)
    model.solve(0.4)  # the fraction reaches 1 at 0.1 s; the spin stays far from zero
    # closed form: two shoes, moment 2 mu N r against the spin (the sliding speed 8 m/s is
    # 800 times the regularisation speed: the friction is mu N to 0.1 %)
    moment = shoes.braking_moment_nm(model)
    # (and the shoes' 1 % share, below)
    assert moment == pytest.approx(2.0 * MU * BLOCK_N * RADIUS_M, rel=1e-2)
    out = shoes.sample(model)
    # each shoe within 1 % of N0: the braked, spinning wheelset yaws by micro-radians
    for side in ("left", "right"):
        assert out[f"v1_ws1_{side}_shoe_N_kN"] == pytest.approx(BLOCK_N / 1e3, rel=1e-2)
    # spin: the fraction ramps linearly to 1 in 0.1 s, then holds: the lost spin is
    # M (0.4 - 0.05) / I; 0.5 %: the first step's fraction and the primary's settling
    lost = 2.0 * MU * BLOCK_N * RADIUS_M * (0.4 - 0.05) / SPIN_I
    spin = float((model.rotation(ws.body).T @ model.angular_velocity(ws.body))[1])
    assert 20.0 - spin == pytest.approx(lost, rel=5e-3)
    # work balance: kinetic energy removed = shoe work + the primary springs' strain energy
    # (2 N0 outward on 2 x 1e7 N/m: 0.5 (37 kN)^2 / 2e7 = 34 J); 1 % of the energy removed
    removed = e0 - _kinetic_energy_j(model, ws)
    strain = 0.5 * (2.0 * BLOCK_N) ** 2 / (2.0 * PRIMARY_X_N_PER_M)
    assert shoes.work_j + strain == pytest.approx(removed, rel=1e-2)
    assert removed > 1e3


def test_compiled_shoes_equal_the_python_shoes():
    """The shoes as symbolic elements (the same law recorded once, the step's shoe force,
    share and friction as symbolic leaves) run as the Python elements do: a braked, yawed
    spin-down gives the same spin, yaw and shoe work to round-off amplified over 800 steps
    (1e-9 relative)."""
    out = {}
    for compiled in (True, False):
        model, ws, shoes = _rig(braked=True, spin_radps=20.0, yaw_torque_nm=2000.0,
                                compiled=compiled)
        model.solve(0.4)
        w = model.rotation(ws.body).T @ model.angular_velocity(ws.body)
        r = model.rotation(ws.body)
        out[compiled] = (float(w[1]), math.atan2(-r[0, 1], r[1, 1]), shoes.work_j)
    assert out[True] == pytest.approx(out[False], rel=1e-9)
    assert out[True][2] > 1e3  # the shoes worked


def test_shoes_restrain_wheelset_yaw_in_proportion_to_contact_stiffness():
    torque = 2000.0
    # primary yaw stiffness: two longitudinal springs at +-1 m, 2 k_x d^2 = 2e7 N m/rad
    k_primary = 2.0 * PRIMARY_X_N_PER_M * BOX_M ** 2
    k_shoes = 2.0 * K_C * HALF_M ** 2
    yaws = {}
    for braked in (False, True):
        model, ws, shoes = _rig(braked=braked, spin_radps=0.0, yaw_torque_nm=torque)
        model.solve(0.5)
        r = model.rotation(ws.body)
        yaws[braked] = math.atan2(-r[0, 1], r[1, 1])  # axle's turn about the vertical
    # free: T / k_primary (1 %: the residual decay after 0.5 s). Braked: T / (k_primary +
    # 2 k_c b^2) while both shoes bear (k_c b psi = 0.7 kN < N0 = 18.5 kN), with the beam's
    # ends guided by side frames that give: the unequal shoe reactions move and yaw them on
    # their 1e9 N/m and N m/rad ground springs (at the 1 m lever), in series with k_c: about
    # 2 k_c / 1e9 = 4 % from translation and yaw plus 1.5 % from their yaw in the measured
    # relative rotation; measured 3 % softer. 6 % bounds it; the shoes still take half the
    # yaw stiffness, a restraint far outside that tolerance
    assert yaws[False] == pytest.approx(torque / k_primary, rel=1e-2)
    assert yaws[True] == pytest.approx(torque / (k_primary + k_shoes), rel=6e-2)
    assert yaws[True] < 0.6 * yaws[False]


def test_brake_signal_and_bad_input():
    signal = BrakeSignal([(1.0, 0.5)], delay_s=0.5, apply_rate_per_s=0.25,
                         release_rate_per_s=0.1)
    # as the 1-D kernel: a step fills toward the target arrived by the step's end
    assert signal.step(0.5, 0.5) == 0.0          # arrives at 1.5 s, after this step
    assert signal.step(1.0, 0.5) == pytest.approx(0.125)  # linear filling at 1/4 per second
    assert signal.step(1.0, 0.5) == pytest.approx(0.125)  # same step again: unchanged
    assert signal.step(1.5, 1.0) == pytest.approx(0.375)
    with pytest.raises(InputError, match="filling curve"):
        BrakeSignal([], apply_rate_per_s=1.0, release_rate_per_s=1.0, filling_curve="cubic")
    with pytest.raises(InputError, match="friction law"):
        ShoeBrake(block_force_max_n=1.0, blocks=8, friction_law="wood")


def test_slip_factor_gives_the_power_of_the_shoe_forces():
    """The per-step power ``mu N |s|^2 / max(|s|, v_reg)`` (the update's fast form) equals the
    friction power ``-f . s`` of the law's own force vector, for sliding speeds below and
    above the regularisation speed (round-off: 1e-12 of the power)."""
    from trainsim3d.mbs.brake_shoe import _ShoeLaw, _ShoeState

    rng = np.random.default_rng(11)
    data = BrakeShoeData(beam_contact_stiffness_n_per_m=K_C, regularisation_speed_mps=0.01)
    state = _ShoeState()
    for _ in range(30):
        state.normal_n, state.share_n, state.mu = rng.uniform(0, 2e4), rng.uniform(-5e3, 5e3), 0.3
        law = _ShoeLaw(state, side_sign=rng.choice([-1.0, 1.0]), inward_sign=rng.choice([-1.0, 1.0]),
                       radius_m=RADIUS_M, half_spacing_m=HALF_M, data=data)
        scale = 10.0 ** rng.uniform(-4, 1)
        v, omega = rng.normal(0, scale, 3), rng.normal(0, scale, 3)
        normal, friction, _ = law.forces(np.zeros(3), np.zeros(3), v, omega)
        reference = law.power_w(v, omega, friction)
        fast = state.mu * normal * law.slip_factor(v, omega)
        assert fast == pytest.approx(reference, rel=1e-12, abs=1e-12)
