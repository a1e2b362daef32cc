"""Track-support models against closed forms."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.linalg import eigh

from trainsim3d.errors import InputError
from trainsim3d.track.support import (MovingRailMass, RigidTrack, ZhaiBallastedTrack,
                                      foundation_modulus, load_track_model,
                                      moving_rail_mass_from_zhai, moving_rail_mass_matrices,
                                      moving_rail_mass_rhs, rail_mass_natural_frequency_hz,
                                      support_chain_matrices, support_stiffness,
                                      winkler_deflection, winkler_equivalent_mass,
                                      winkler_equivalent_stiffness)


@pytest.fixture(scope="module")
def zhai():
    return load_track_model("zhai_ballasted")


def test_file_holds_the_published_vertical_parameters(zhai):
    # ZHAI_WANG_LIN_2004 [read]
    assert isinstance(zhai, ZhaiBallastedTrack)
    assert (zhai.rail_youngs_modulus_pa, zhai.rail_second_moment_vertical_m4) == (2.059e11, 3.217e-5)
    assert (zhai.pad_vertical_stiffness_npm, zhai.pad_vertical_damping_nspm) == (65e6, 75e3)
    assert (zhai.sleeper_spacing_m, zhai.sleeper_mass_kg, zhai.ballast_mass_kg) == (0.6, 125.5, 531.4)
    assert zhai.ballast_vertical_stiffness_npm == pytest.approx(137.75e6, rel=1e-15)
    assert (zhai.subgrade_stiffness_npm, zhai.subgrade_damping_nspm) == (77.5e6, 31.15e3)


def test_static_deflection_of_the_series_chain(zhai):
    load = 100e3  # N on the rail
    m, c, k = support_chain_matrices(zhai, "vertical")
    q = np.linalg.solve(k, [load, 0, 0])
    kp, kb, kf = 65e6, 137.75e6, 77.5e6
    # each layer carries the whole load: rail deflection = F (1/kp + 1/kb + 1/kf)
    assert q[0] == pytest.approx(load * (1 / kp + 1 / kb + 1 / kf), rel=1e-12)
    assert q[2] == pytest.approx(load / kf, rel=1e-12)
    assert support_stiffness(zhai) == pytest.approx(load / q[0], rel=1e-12)
    assert np.allclose(k, k.T) and np.allclose(c, c.T) and np.all(np.diag(m) > 0)
    m, c, k = support_chain_matrices(zhai, "lateral")
    q = np.linalg.solve(k, [load, 0])
    assert q[0] == pytest.approx(load * (1 / zhai.pad_lateral_stiffness_npm
                                         + 1 / zhai.ballast_lateral_stiffness_npm), rel=1e-12)


def test_winkler_beam_closed_forms(zhai):
    ei = zhai.bending_stiffness("vertical")
    kf = foundation_modulus(zhai, "vertical")
    beta = (kf / (4 * ei)) ** 0.25
    load = 100e3
    # equilibrium: the foundation reaction integrates to the load
    reaction = 2 * quad(lambda x: kf * float(winkler_deflection(x, load_n=load, bending_stiffness_nm2=ei,
                                                                 foundation_modulus_npm2=kf)), 0, 60 / beta)[0]
    assert reaction == pytest.approx(load, rel=1e-9)
    w0 = float(winkler_deflection(0.0, load_n=load, bending_stiffness_nm2=ei, foundation_modulus_npm2=kf))
    assert winkler_equivalent_stiffness(ei, kf) == pytest.approx(load / w0, rel=1e-14)
    assert winkler_equivalent_stiffness(ei, kf) == pytest.approx(8 * ei * beta ** 3, rel=1e-12)
    # first zero of the deflection at beta x = 3 pi / 4
    assert float(winkler_deflection(0.75 * np.pi / beta, load_n=load, bending_stiffness_nm2=ei,
                                    foundation_modulus_npm2=kf)) == pytest.approx(0.0, abs=1e-12 * w0)
    # equivalent mass = m' * integral (w/w0)^2 dx, integrated numerically
    shape2 = 2 * quad(lambda x: (float(winkler_deflection(x, load_n=load, bending_stiffness_nm2=ei,
                                                          foundation_modulus_npm2=kf)) / w0) ** 2, 0, 60 / beta)[0]
    assert winkler_equivalent_mass(60.64, ei, kf) == pytest.approx(60.64 * shape2, rel=1e-9)


def test_reduced_model_and_its_natural_frequency(zhai):
    reduced = moving_rail_mass_from_zhai(zhai, vertical_damping_nspm=0.0, lateral_damping_nspm=0.0)
    m, c, k = moving_rail_mass_matrices(reduced)
    # generalized eigenproblem of the 2-DOF model against sqrt(k/m) / (2 pi) per direction
    omega2 = eigh(k, m, eigvals_only=True)
    expected = sorted([rail_mass_natural_frequency_hz(reduced.lateral_mass_kg, reduced.lateral_stiffness_npm),
                       rail_mass_natural_frequency_hz(reduced.vertical_mass_kg, reduced.vertical_stiffness_npm)])
    assert np.sqrt(omega2) / (2 * np.pi) == pytest.approx(expected, rel=1e-12)


def test_rail_mass_ode_oscillates_at_its_natural_frequency():
    track = load_track_model("moving_rail_mass")
    assert isinstance(track, MovingRailMass)
    # PASSENGER_BRAKING Table 3
    assert (track.vertical_stiffness_npm, track.lateral_stiffness_npm) == (50e6, 20e6)
    light = MovingRailMass(track.vertical_mass_kg, track.lateral_mass_kg, track.vertical_stiffness_npm,
                           0.0, track.lateral_stiffness_npm, 0.0)
    f_v = rail_mass_natural_frequency_hz(light.vertical_mass_kg, light.vertical_stiffness_npm)
    period = 1 / f_v
    sol = solve_ivp(lambda t, y: moving_rail_mass_rhs(y, [0.0, 0.0], light), (0, period),
                    [0.0, 1e-3, 0.0, 0.0], rtol=1e-11, atol=1e-15)
    # undamped: after one period the vertical mass is back at its start (integrator error 1e-9)
    assert sol.y[1, -1] == pytest.approx(1e-3, rel=1e-6)
    # static equilibrium under a constant force: F / k
    rhs = moving_rail_mass_rhs([1e3 / light.lateral_stiffness_npm, 2e3 / light.vertical_stiffness_npm, 0, 0],
                               [1e3, 2e3], light)
    assert np.allclose(rhs, 0.0, atol=1e-9)
    # damped: the rhs carries -c v / m
    rhs = moving_rail_mass_rhs([0, 0, 0, 1.0], [0, 0], track)
    assert rhs[3] == pytest.approx(-track.vertical_damping_nspm / track.vertical_mass_kg, rel=1e-14)


def test_models_by_name_and_errors(tmp_path):
    assert isinstance(load_track_model("rigid"), RigidTrack)
    with pytest.raises(InputError, match="did you mean 'zhai_ballasted'"):
        load_track_model("zhai_balasted")
    bad = tmp_path / "t.toml"
    bad.write_text('[meta]\nsource = "x"\n[model]\nname = "moving_rail_mass"\n'
                   '[vertical]\nmass_kg = 80\nstiffness_npm = "50 MN/m"\ndamping_nspm = 1\n'
                   '[lateral]\nmass_kg = -5\nstiffness_npm = 1\ndamping_nspm = 1\n')
    with pytest.raises(InputError, match=r"\[lateral\] mass_kg: -5.0 kg is out of range"):
        load_track_model(bad)
