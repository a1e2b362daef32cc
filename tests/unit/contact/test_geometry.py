"""Contact geometry against closed forms: cones and circular-arc profiles."""

import numpy as np
import pytest

from trainsim3d.contact.geometry import (ContactGeometry, WheelsetTrack, contact_table,
                                         en15302_conicity, equivalent_conicity,
                                         klingel_conicity)
from trainsim3d.contact.profiles import load_profile
from trainsim3d.errors import InputError

from .shapes import arc_rail, cone_wheel


def test_cone_on_round_rail_closed_form():
    # A cone (slope lambda) on a rail crown of radius R: a shift y moves the contact on each
    # wheel by y, and the roll phi = -dr / (2 e0) moves it further by (r0 + R) |phi| (the
    # lowest point of the tilted wheel circle by r0 phi, the tangent point on the crown by
    # R phi). Hence dr/dy = 2 lambda / (1 - lambda (r0 + R) / e0), e0 the half distance of the
    # contact points (derivation in the test; first order in phi). Tolerance 0.3 %: second-order
    # terms (lambda^2, phi^2) are below 0.1 %, the 0.1 mm grid with parabola refinement 0.1 %.
    slope = 0.05
    geo = ContactGeometry(cone_wheel(slope), arc_rail(0.3), WheelsetTrack(
        flange_back_y_m=-0.070, back_to_back_m=1.360, gauge_m=1.435, gauge_height_m=0.014))
    y = np.linspace(-0.003, 0.003, 13)
    table = contact_table(geo, y)
    fit = np.polyfit(y, table.rolling_radius_difference_m, 1)[0]
    e0 = float(table.rail_y_right_m[6])  # track position of the right contact at y = 0
    expect = 2 * slope / (1 - slope * (0.46 + 0.3) / e0)
    assert fit == pytest.approx(expect, rel=0.003)
    # contact angles equal the cone angle (plus or minus the small roll)
    assert np.allclose(table.angle_right_rad, np.arctan(slope), atol=2e-3)
    # symmetry: the left wheel mirrors the right
    assert table.radius_left_m == pytest.approx(table.radius_right_m[::-1], abs=1e-9)


def test_equivalent_conicity_of_a_cone_and_of_klingel():
    # dr = 2 lambda y -> gamma_e = lambda for every amplitude, by both methods
    # (harmonic: exact; Klingel: wavelength of a linear oscillator, integrator accuracy 1e-6)
    y = np.linspace(-0.01, 0.01, 401)
    dr = 2 * 0.15 * y
    assert equivalent_conicity(y, dr, [1e-3, 5e-3]) == pytest.approx([0.15, 0.15], rel=1e-9)
    assert klingel_conicity(y, dr, 3e-3, nominal_radius_m=0.46,
                            half_contact_distance_m=0.75) == pytest.approx(0.15, rel=1e-5)


def test_en15302_conicity_closed_forms():
    # (1) a cone: dr = 2 lambda y -> lambda at every amplitude, quadrature exact to 1e-6;
    # (2) the same cone on a wheelset with a radius offset c (different diameters): dr =
    #     2 lambda y + c oscillates about y = -c / (2 lambda) with the same wavelength, so the
    #     conicity is still lambda (amplitude = half peak-to-peak, not measured from y = 0);
    # (3) a dead band |y| < b with dr = 0 and slopes 2 lambda outside: the motion crosses the
    #     band at the speed it has on leaving the harmonic arcs, so (derived in closed form)
    #     gamma_e = lambda / (1 + 2 b / (pi (A - b)))^2, and 0 for A <= b.
    y = np.linspace(-0.012, 0.012, 2401)
    lam = 0.15
    assert en15302_conicity(y, 2 * lam * y, [1e-3, 5e-3]) == pytest.approx([lam, lam], rel=1e-6)
    shifted = en15302_conicity(y, 2 * lam * y + 0.3e-3, [1e-3, 4e-3])
    assert shifted == pytest.approx([lam, lam], rel=1e-6)
    b = 1.5e-3
    dead = 2 * lam * np.sign(y) * np.maximum(np.abs(y) - b, 0.0)
    for amp in (2e-3, 3e-3, 6e-3):
        expect = lam / (1 + 2 * b / (np.pi * (amp - b))) ** 2
        assert float(en15302_conicity(y, dead, amp)) == pytest.approx(expect, rel=2e-4)
    assert float(en15302_conicity(y, dead, 1e-3)) == 0.0
    with pytest.raises(InputError, match="beyond the table"):
        en15302_conicity(y, 2 * lam * y, 13e-3)
    with pytest.raises(InputError, match="change sign"):
        en15302_conicity(y, np.abs(y), 1e-3)


def test_wheelset_without_roll_puts_each_wheel_on_its_rail():
    # wheelset_roll=False: roll 0 and both wheels touch (zero first gap), the Annex E
    # simplification; with roll the S1002/UIC60 wheelset at 3 mm rolls by -0.18 mrad (CONTACT)
    geo = ContactGeometry("S1002", "UIC60", wheelset_roll=False)
    sol = geo.solve(3e-3)
    assert sol.roll_rad == 0.0
    assert sol.left[0].gap_m == pytest.approx(0.0, abs=1e-9)
    assert sol.right[0].gap_m == pytest.approx(0.0, abs=1e-9)
    rolled = ContactGeometry("S1002", "UIC60").solve(3e-3)
    assert rolled.roll_rad == pytest.approx(-0.00018030, rel=0.10)
    table = contact_table(geo, np.array([-3e-3, 0.0, 3e-3]))
    assert table.meta["wheelset_roll"] is False
    assert table.rolling_radius_difference_m[2] == pytest.approx(
        -table.rolling_radius_difference_m[0], abs=1e-9)


def test_s1002_uic60_flange_jump_and_roll():
    # CONTACT's inputs for case A-2.2 (examples/mbench_a22_right.inp, Vollebregt, Apache-2.0)
    # give the wheelset roll from its own geometry; ours must match within 10 % (the roll grows
    # ~20x from tread to flange, so 10 % is a sharp check of the placement and of the search),
    # and the flange contact (angle > 60 deg) must start between 6.0 and 6.5 mm as there.
    geo = ContactGeometry("S1002", "UIC60")
    contact_roll = {1.0: -0.00005049, 3.0: -0.00018030, 6.0: -0.00062720, 6.5: -0.00437600,
                    8.0: -0.00860600, 10.0: -0.01126431}
    for y_mm, roll in contact_roll.items():
        assert geo.solve(y_mm * 1e-3).roll_rad == pytest.approx(roll, rel=0.10)
    assert np.degrees(geo.solve(6.0e-3).right[0].contact_angle_rad) < 30
    assert np.degrees(geo.solve(6.5e-3).right[0].contact_angle_rad) > 60


def test_bad_geometry_input():
    with pytest.raises(InputError, match="needs a wheel and a rail"):
        ContactGeometry(load_profile("UIC60"), load_profile("UIC60"))
    with pytest.raises(InputError, match="gauge_m must be a positive"):
        WheelsetTrack(gauge_m=-1.0)
    with pytest.raises(InputError, match="amplitude"):
        equivalent_conicity(np.linspace(-1e-3, 1e-3, 5), np.zeros(5), 5e-3)


def test_inclined_rail_with_vertical_sides_is_trimmed_at_the_ends_only():
    # the idealised CONTACT rail has vertical head sides; inclined 1:40 they lean past vertical
    # and are trimmed as the readers trim vertical ends: the surface keeps its lateral extent
    # to within the 1:40 lean of the side (31.5 mm of side height x 1/40 = 0.8 mm)
    from trainsim3d.contact.profiles import load_profile, profile_as_graph

    rail = load_profile("R300_WIDE", kind="rail")
    theta = 1.0 / 40.0
    y = np.cos(theta) * rail.y_m + np.sin(theta) * rail.z_m
    z = -np.sin(theta) * rail.y_m + np.cos(theta) * rail.z_m
    gy, gz = profile_as_graph(y, z, where="test")
    assert np.all(np.diff(gy) > 0)
    assert gy[0] - y.min() < 0.8e-3 and y.max() - gy[-1] < 0.8e-3
    # the kept points are the rotated points themselves, unchanged
    k = int(np.flatnonzero(y == gy[0])[0])
    assert np.array_equal(gy, y[k:k + gy.size]) and np.array_equal(gz, z[k:k + gz.size])
    geometry = ContactGeometry("S1002", "R300_WIDE", WheelsetTrack(rail_inclination_rad=theta))
    assert np.all(np.diff(geometry.side.rail_y_m) > 0)
