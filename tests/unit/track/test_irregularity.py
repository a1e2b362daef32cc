"""Irregularity containers, seeds, measured files and local defects."""

import numpy as np
import pytest

from trainsim3d.errors import InputError
from trainsim3d.track.irregularity import (LocalDefect, fra_irregularity, no_irregularity,
                                           read_measured_irregularity, rails_from_components)


def test_same_seed_same_realisation_other_seed_differs():
    a = fra_irregularity(100.0, 1100.0, track_class=5, seed=11)
    b = fra_irregularity(100.0, 1100.0, track_class=5, seed=11)
    c = fra_irregularity(100.0, 1100.0, track_class=5, seed=12)
    assert np.array_equal(a.left_vertical_m, b.left_vertical_m)
    assert np.array_equal(a.right_lateral_m, b.right_lateral_m)
    assert not np.allclose(a.left_vertical_m, c.left_vertical_m)
    assert a.s_m[0] == 100.0 and a.s_m[-1] == pytest.approx(1100.0)


def test_leaving_out_a_component_keeps_the_others():
    full = fra_irregularity(0.0, 500.0, track_class=3, seed=5).at(np.linspace(0, 500, 101))
    vert = fra_irregularity(0.0, 500.0, track_class=3, seed=5,
                            components=["vertical_profile"]).at(np.linspace(0, 500, 101))
    # equal up to the round-off of (zv - zc/2 + zv + zc/2) / 2
    assert np.allclose(full.vertical_profile_m, vert.vertical_profile_m, rtol=0, atol=1e-17)
    assert np.all(vert.alignment_m == 0) and np.all(vert.cross_level_m == 0)


def test_rail_values_invert_the_component_definitions():
    rng = np.random.default_rng(0)
    zv, zc, ya, yg = rng.normal(size=(4, 10))
    rails = rails_from_components(vertical_profile_m=zv, cross_level_m=zc, alignment_m=ya, gauge_m=yg)
    assert np.allclose(rails.vertical_profile_m, zv, atol=1e-15)
    assert np.allclose(rails.cross_level_m, zc, atol=1e-15)
    assert np.allclose(rails.alignment_m, ya, atol=1e-15)
    assert np.allclose(rails.gauge_m, yg, atol=1e-15)
    # cross level has the sign of cant: right rail higher is positive
    assert np.allclose(rails.right_vertical_m - rails.left_vertical_m, zc, atol=1e-15)


def test_fading_cosine_is_the_seeds002_type1_shape():
    a, length, b = 0.095, 6.0, 0.02
    defect = LocalDefect("fading_cosine", 500.0, a, length, decay_1pm2=b)
    x = np.linspace(-7.5, 7.5, 31)
    values = no_irregularity().with_defects(defect).at(500.0 + x)
    expected = a * np.cos(2 * np.pi * x / length) / (1 + b * x ** 2)
    # lateral, same on both rails (PASSENGER_BRAKING: both threads without shift)
    assert np.allclose(values.left_lateral_m, expected, atol=1e-15)
    assert np.allclose(values.right_lateral_m, expected, atol=1e-15)
    assert np.all(values.left_vertical_m == 0)
    # cut at 1.25 L where the cosine vanishes: continuous, zero outside
    assert abs(defect.value(500.0 + 7.5)) < 1e-15
    assert defect.value(500.0 + 7.6) == 0.0


def test_sine_wave_is_the_seeds002_type2_shape_over_one_period():
    defect = LocalDefect("sine_wave", 200.0, 0.08, 6.0)
    x = np.array([0.0, 1.5, 3.0, 4.5, 6.0, 6.1, -0.1])
    assert np.allclose(defect.value(200.0 + x), [0, 0.08, 0, -0.08, 0, 0, 0], atol=1e-15)


def test_dipped_joint_and_kink_angles():
    joint = LocalDefect("dipped_joint", 50.0, 0.004, 2.0, rail="left")
    kink = LocalDefect("lateral_kink", 80.0, 0.01, 10.0)
    irr = no_irregularity().with_defects(joint, kink)
    v = irr.at(np.array([49.0, 49.5, 50.0, 50.5, 51.0]))
    assert np.allclose(v.left_vertical_m, [0, -0.002, -0.004, -0.002, 0], atol=1e-15)
    assert np.all(v.right_vertical_m == 0)
    # dip angle: slope change 2 * depth / half length = 8 mrad
    h = 1e-6
    slope = lambda s: (irr.at(s + h).left_vertical_m - irr.at(s - h).left_vertical_m) / (2 * h)
    assert float(slope(50.5) - slope(49.5)) == pytest.approx(0.008, rel=1e-6)
    assert irr.at(80.0).alignment_m == pytest.approx(0.01, abs=1e-15)


def test_superposition_of_realisation_and_defects():
    base = fra_irregularity(0.0, 400.0, track_class=6, seed=3)
    bump = LocalDefect("lateral_kink", 100.0, 0.02, 4.0)
    both = base.with_defects(bump)
    s = np.linspace(90, 110, 81)
    assert np.allclose(both.at(s).left_lateral_m, base.at(s).left_lateral_m + bump.value(s), atol=1e-15)
    summed = base + base
    assert np.allclose(summed.at(s).gauge_m, 2 * base.at(s).gauge_m, atol=1e-15)


def test_bad_defects_are_named():
    with pytest.raises(InputError, match="did you mean 'dipped_joint'"):
        LocalDefect("dipped_jiont", 0.0, 0.01, 1.0)
    with pytest.raises(InputError, match="rail 'middle' is not valid"):
        LocalDefect("sine_wave", 0.0, 0.01, 1.0, rail="middle")


def test_measured_file_round_trip(tmp_path):
    path = tmp_path / "irr.csv"
    path.write_text("km,left_vertical_mm,right_vertical_mm,left_lateral_m,right_lateral_m\n"
                    "1.000,1.0,2.0,0.001,0.002\n1.010,-1.0,0.0,0.000,-0.001\n")
    irr = read_measured_irregularity(path)
    v = irr.at(np.array([1000.0, 1005.0, 1010.0]))
    assert np.allclose(v.left_vertical_m, [1e-3, 0, -1e-3], atol=1e-15)
    assert np.allclose(v.right_lateral_m, [2e-3, 0.5e-3, -1e-3], atol=1e-15)
    assert irr.at(2000.0).left_vertical_m == 0.0  # outside the record: no irregularity


def test_measured_file_errors_name_row_and_column(tmp_path):
    path = tmp_path / "irr.csv"
    path.write_text("s_m,left_vertical_m,right_vertical_m,left_lateral_m,right_lateral_m\n"
                    "0,0,0,0,0\n1,0,x,0,0\n")
    with pytest.raises(InputError,
                       match="row 3, column right_vertical_m: expected a number, got 'x'"):
        read_measured_irregularity(path)
    path.write_text("s_m,left_vertical_m,right_vertical_m,left_lateral_m,right_lateral_m\n"
                    "0,0,0,0,0\n0,0,0,0,0\n")
    with pytest.raises(InputError, match="row 3: position 0.0 m does not increase"):
        read_measured_irregularity(path)
    path.write_text("s_m,left_vertical_m\n0,0\n")
    with pytest.raises(InputError, match="missing column right_vertical_m"):
        read_measured_irregularity(path)


def test_bad_band_and_class():
    with pytest.raises(InputError, match="class 7"):
        fra_irregularity(0, 100, track_class=7, seed=1)
    with pytest.raises(InputError, match="wavelength_min_m"):
        fra_irregularity(0, 100, track_class=5, seed=1, wavelength_min_m=0.3, spacing_m=0.25)
