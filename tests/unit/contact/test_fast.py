"""The compiled path against the plain reference implementation on a grid of inputs."""

import itertools

import numpy as np
import pytest

from trainsim3d.contact.creep import creep_forces
from trainsim3d.contact.fast import (FAST_LAWS, creep_forces_fast, creep_kernel, kalker_table,
                                     law_code)
from trainsim3d.errors import InputError


def _grid():
    # creepages across linear, saturating and sliding regimes, both signs; spin from 0 to a
    # flange-like 2/m; ellipses on both sides of the Kalker table (a/b 0.05 ... 4)
    values = list(itertools.product([-0.02, -1e-3, 0.0, 3e-4, 0.05], [-0.01, 0.0, 2e-3],
                                    [-2.0, 0.0, 0.5], [(3e-3, 6e-2), (6e-3, 6e-3), (8e-3, 2e-3)]))
    xi, eta, phi, ab = zip(*values)
    a, b = zip(*ab)
    n = np.linspace(0.0, 1.2e5, len(values))  # includes an unloaded contact
    return dict(normal_force_n=n, creepage_x=np.array(xi), creepage_y=np.array(eta),
                spin_per_m=np.array(phi), a_m=np.array(a), b_m=np.array(b), friction=0.35,
                speed_mps=15.0)


@pytest.mark.parametrize("law", FAST_LAWS)
def test_fast_equals_reference(law):
    # same formulas in the same order: agreement to rounding (1e-9 of mu N)
    kw = _grid()
    extra = {"n_x": 10, "n_y": 10} if law == "fastsim" else {}
    if law == "polach":
        extra = {"k_a": 0.6, "k_s": 0.3, "kinetic_ratio": 0.4, "decay_s_per_m": 0.6}
    ref = creep_forces(law, **kw, **extra)
    fast = creep_forces_fast(law, **kw, **extra)
    scale = 0.35 * kw["normal_force_n"].max()
    for r, f in zip(ref, fast):
        assert np.max(np.abs(r - f)) <= 1e-9 * scale


def test_fastsim_falling_friction_matches_reference():
    kw = _grid()
    extra = {"n_x": 8, "n_y": 8, "kinetic_ratio": 0.38, "decay_s_per_m": 0.7}
    ref = creep_forces("fastsim", **kw, **extra)
    fast = creep_forces_fast("fastsim", **kw, **extra)
    for r, f in zip(ref, fast):
        assert np.max(np.abs(r - f)) <= 1e-9 * 0.35 * 1.2e5


def test_fast_checks_inputs():
    kw = _grid()
    with pytest.raises(InputError, match="friction"):
        creep_forces_fast("polach", **dict(kw, friction=0.0))
    with pytest.raises(InputError, match="unknown fast creep law"):
        creep_forces_fast("kalker", **kw)


@pytest.mark.parametrize("law", FAST_LAWS)
def test_public_kernel_equals_reference_and_checked_entry(law):
    # the compiled entry point that numba kernels call (law_code, kalker_table, creep_kernel),
    # fed by hand: against the plain reference laws (1e-9 of mu N: the same formulas in the
    # same order, so rounding only) and against creep_forces_fast, which must pass the same
    # arguments through (exact equality)
    kw = _grid()
    size = kw["normal_force_n"].size
    k_a, k_s, kin, decay = (0.6, 0.3, 0.4, 0.6) if law == "polach" else (1.0, 1.0, None, None)
    if law == "falling_friction":
        kin, decay = 0.4, 0.6
    extra = {"k_a": k_a, "k_s": k_s}
    if kin is not None:
        extra.update(kinetic_ratio=kin, decay_s_per_m=decay)
    grid = 10 if law == "fastsim" else 40
    if law == "fastsim":
        extra.update(n_x=grid, n_y=grid)
    out = np.empty((3, size))
    full = [np.asarray(kw[k], dtype=float) * np.ones(size) for k in
            ("creepage_x", "creepage_y", "spin_per_m", "a_m", "b_m", "friction", "speed_mps")]
    creep_kernel(law_code(law), kw["normal_force_n"], *full, 82e9, 0.28, kalker_table(0.28),
                 k_a, k_s, 1.0 if kin is None else kin, 0.0 if decay is None else decay, True,
                 grid, grid, out)
    ref = creep_forces(law, **kw, **extra)
    fast = creep_forces_fast(law, **kw, **extra)
    for i in range(3):
        assert np.max(np.abs(out[i] - ref[i])) <= 1e-9 * 0.35 * kw["normal_force_n"].max()
        assert np.array_equal(out[i], fast[i])


def test_law_code_names_the_laws():
    assert sorted(law_code(law) for law in FAST_LAWS) == list(range(len(FAST_LAWS)))
    with pytest.raises(InputError, match="unknown fast creep law 'kalker'"):
        law_code("kalker")
