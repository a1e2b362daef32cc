"""Brake block friction (PASSENGER_BRAKING eqs. 14-15), block force (eq. 13), signal and filling.

Hand values worked out in the comments (rounding only: 1e-12 relative).

References
----------
PASSENGER_BRAKING
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.forces import brakes as br


def test_cast_iron_friction_eq14_by_hand():
    # F = 10 kN: 0.6 (16 + 100)/(80 + 100) = 0.386666...; at v = 0 the speed factor is 1
    assert br.cast_iron_block_friction(10.0, 0.0) == pytest.approx(0.6 * 116 / 180, rel=1e-12)
    # v = 100 km/h: speed factor (200)/(600) = 1/3 -> 0.128888...
    assert br.cast_iron_block_friction(10.0, 100.0) == pytest.approx(0.6 * 116 / 180 / 3,
                                                                      rel=1e-12)
    # F = 0: 0.6 at rest (the upper bound of the law)
    assert br.cast_iron_block_friction(0.0, 0.0) == pytest.approx(0.6, rel=1e-12)
    assert br.block_friction(1, 10.0, 100.0, 0.3) == br.cast_iron_block_friction(10.0, 100.0)


def test_composite_friction_eq15_by_hand():
    # F = 10 kN: 0.44 (30)/(60) = 0.22; v = 100 km/h: * 250/350 -> 0.157142857...
    assert br.composite_block_friction(10.0, 0.0) == pytest.approx(0.22, rel=1e-12)
    assert br.composite_block_friction(10.0, 100.0) == pytest.approx(0.22 * 250 / 350,
                                                                      rel=1e-12)
    assert br.block_friction(2, 10.0, -100.0, 0.3) == pytest.approx(0.22 * 250 / 350)
    assert br.block_friction(0, 10.0, 100.0, 0.3) == 0.3


def test_block_force_eq13_seeds002_numbers():
    # i = 12, eta 0.95, eta_cy 0.98, S 0.0993 m^2, F_sp 2473 N, 8 blocks per cylinder,
    # p = 380 kPa: 12 * 0.95 * (380e3 * 0.0993 * 0.98 - 2473) / 8
    #            = 11.4 * (36979.32 - 2473) / 8 = 11.4 * 34506.32 / 8 = 49171.506 N
    kw = dict(piston_area_m2=0.0993, leverage_ratio=12, rigging_efficiency=0.95,
              cylinder_efficiency=0.98, release_spring_n=2473.0, blocks_per_cylinder=8)
    assert br.block_force_from_cylinder_n(380e3, **kw) == pytest.approx(49171.506, rel=1e-9)
    # below the release spring (p S eta_cy < 2473 N, i.e. p < 25.4 kPa) the block is off
    p_off = 2473.0 / (0.0993 * 0.98)
    np.testing.assert_array_equal(br.block_force_from_cylinder_n([0.0, 0.99 * p_off], **kw),
                                  [0.0, 0.0])
    assert br.block_force_from_cylinder_n(1.01 * p_off, **kw) > 0.0


def test_chinese_block_formula_seeds001_eq4():
    # (pi/4) d^2 p eta gamma n_z / n_k, d = 356 mm, p = 350 kPa, eta 0.9, gamma 8.5, 1/8
    got = br.block_force_chinese_formula_n(350e3, cylinder_diameter_mm=356.0,
                                           leverage_ratio=8.5, rigging_efficiency=0.9,
                                           cylinders=1, blocks=8)
    expect = math.pi / 4 * 0.356 ** 2 * 350e3 * 0.9 * 8.5 / 8  # SI: m^2 * Pa = N
    assert got == pytest.approx(expect, rel=1e-12)


def test_signal_arrival_and_slew():
    np.testing.assert_allclose(br.signal_arrival_time_s([0.0, 2800.0],
                                                        propagation_speed_mps=280.0),
                               [0.0, 10.0])
    np.testing.assert_array_equal(br.signal_arrival_time_s([0.0, 2800.0],
                                                           propagation_speed_mps=math.inf),
                                  [0.0, 0.0])
    # 10 s full application: 0.1 per second, never past the target
    assert br.slew_toward(0.0, 1.0, 0.1, 0.2, 0.5) == pytest.approx(0.05)
    assert br.slew_toward(0.98, 1.0, 0.1, 0.2, 0.5) == 1.0
    assert br.slew_toward(0.5, 0.0, 0.1, 0.2, 0.5) == pytest.approx(0.4)


def test_cylinder_filling_curves_against_closed_forms():
    from trainsim3d.forces.brakes import fill_toward

    fill_s, dt = 8.0, 0.01
    rate = 1.0 / fill_s
    lin = exp = 0.0
    for step in range(1, 801):
        lin = fill_toward(0, lin, 1.0, rate, rate, dt)
        exp = fill_toward(1, exp, 1.0, rate, rate, dt)
        t = step * dt
        # linear: t / T up to the target; exponential: 1 - exp(-3 t / T), exact per step
        assert lin == pytest.approx(min(t / fill_s, 1.0), abs=1e-12)
        assert exp == pytest.approx(1.0 - np.exp(-3.0 * t / fill_s), abs=1e-12)
    assert exp == pytest.approx(0.9502, abs=1e-4)  # 95 % at the filling time
    # release toward zero at the release rate
    assert fill_toward(1, 1.0, 0.0, rate, 0.5, 1.0) == pytest.approx(np.exp(-1.5))
