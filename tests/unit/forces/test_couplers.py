"""Coupler connection laws (``trainsim3d.forces.couplers``) against independent references.

References: the formulas of CHOU_XIA_2007 eq. 1 (linear spring-damper with slack, the declared
model of docs/measured-run-format.md), MA_BAOSHEN eqs. 9-16 (MT-2 friction gear) and eq. 19
(elastomer), the GE standard friction gear's loading and unloading table (inch, kip), and the work
integral of a force-deflection loop. Reference values are computed here with plain numpy from
the printed equations, not with the library's helpers.

References
----------
CHOU_XIA_2007
MA_BAOSHEN
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal import chain as ch  # the chain form of the laws (1-D bookkeeping)
from trainsim3d.longitudinal.model import linear_slack_row

K = 40e6
D = 0.4e6
SLACK = 0.0775
INCH_M = 0.0254
KIP_N = 4448.2216152605


def force(row, gap, rate, state=None):
    state = cp.new_state_rows(1) if state is None else state
    return cp.coupler_force_n(row[None, :], state, 0, gap, rate)


def drive(row, deflections, rate_magnitude, *, sign=1.0):
    """Quasi-static deflection history (beyond the row's slack): the gear force magnitude."""
    state = cp.new_state_rows(1)
    out = np.empty(len(deflections))
    prev = 0.0
    for i, x in enumerate(deflections):
        rate = rate_magnitude if x >= prev else -rate_magnitude
        gap = sign * (x + 0.5 * row[cp.P_SLACK])
        out[i] = sign * force(row, gap, sign * rate, state)
        prev = x
    return out


# ---- linear_slack ----------------------------------------------------------------------------

def test_linear_slack_dead_band_and_spring_damper():
    row = linear_slack_row(stiffness_n_per_m=K, damping_ns_per_m=D, slack_m=SLACK)
    # inside the dead band |gap| <= slack/2 the force is exactly zero, whatever the rate
    for gap in (-0.5 * SLACK, -0.01, 0.0, 0.02, 0.5 * SLACK):
        assert force(row, gap, 0.3) == 0.0
    # beyond: k (gap - sign(gap) slack/2) + d rate (CHOU_XIA_2007 eq. 1 with slack), exact to
    # rounding (1e-12 relative)
    for gap, rate in ((0.05, 0.01), (-0.06, -0.02), (0.1, -0.001), (-0.045, 0.003)):
        e = gap - math.copysign(0.5 * SLACK, gap)
        expected = K * e + D * rate
        assert force(row, gap, rate) == pytest.approx(expected, rel=1e-12)
        assert cp.linear_slack_force_n(gap, rate, K, D, SLACK) == pytest.approx(expected,
                                                                                rel=1e-12)


def test_linear_slack_never_opposite_to_gap():
    row = linear_slack_row(stiffness_n_per_m=K, damping_ns_per_m=D, slack_m=SLACK)
    rng = np.random.default_rng(1)
    gaps = rng.uniform(-0.15, 0.15, 2000)
    rates = rng.uniform(-2.0, 2.0, 2000)  # large rates: damping term dominates the spring
    clipped = 0
    for gap, rate in zip(gaps, rates):
        f = force(row, gap, rate)
        assert f * gap >= 0.0
        raw = K * (abs(gap) - 0.5 * SLACK) + D * rate * math.copysign(1.0, gap)
        clipped += abs(gap) > 0.5 * SLACK and raw < 0.0
    assert clipped > 50  # the sample really exercises the clipping


def test_end_stop_adds_stiffness_beyond_stroke():
    row = linear_slack_row(stiffness_n_per_m=K, damping_ns_per_m=0.0, slack_m=SLACK,
                           stop_deflection_m=0.05, stop_stiffness_n_per_m=1e9)
    gap = 0.5 * SLACK + 0.06  # 10 mm past the stroke
    assert force(row, gap, 0.0) == pytest.approx(K * 0.06 + 1e9 * 0.01, rel=1e-12)
    assert force(row, -gap, 0.0) == pytest.approx(-(K * 0.06 + 1e9 * 0.01), rel=1e-12)
    assert force(row, 0.5 * SLACK + 0.04, 0.0) == pytest.approx(K * 0.04, rel=1e-12)
    energy = cp.linear_slack_energy_j(gap, stiffness_n_per_m=K, slack_m=SLACK,
                                      stop_deflection_m=0.05, stop_stiffness_n_per_m=1e9)
    assert energy == pytest.approx(0.5 * K * 0.06 ** 2 + 0.5 * 1e9 * 0.01 ** 2, rel=1e-12)


# ---- MT-2 friction gear ----------------------------------------------------------------------

F0, TAU, X0, KDW, KT = 0.2e6, 2000.0, 0.002, 5.5e6, 1e8
LOAD_X = np.array([0.0, 0.04, 0.10, 0.14, 0.166])
LOAD_F = np.array([0.0, 0.25e6, 0.80e6, 1.40e6, 2.07e6])


def mt2_row(*, ctrans=0.0, lam=0.1e6, ve=0.01):
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.MODEL_MT2
    row[cp.P_STOP_DEFL] = 1e9
    row[[cp.P_F0, cp.P_TAU, cp.P_X0, cp.P_LAMBDA, cp.P_VE, cp.P_KDW, cp.P_KTRANS,
         cp.P_CTRANS]] = [F0, TAU, X0, lam, ve, KDW, KT, ctrans]
    row[cp.P_NLOAD] = len(LOAD_X)
    row[cp.P_LOAD_X:cp.P_LOAD_X + len(LOAD_X)] = LOAD_X
    row[cp.P_LOAD_F:cp.P_LOAD_F + len(LOAD_F)] = LOAD_F
    return row


def loading_branch(x):
    """MA_BAOSHEN eqs. 9-10 by hand: exponential preload ramp plus the loading table.

    References
    ----------
    MA_BAOSHEN
    """
    omega = F0 / (1.0 - math.exp(-TAU * X0))
    return omega * (1.0 - np.exp(-TAU * np.minimum(x, X0))) + np.interp(x, LOAD_X, LOAD_F)


# rate of 1 m/s = 100 v_e: the low-speed compensation of eq. 11 is lambda e^-100 ~ 4e-39 N
FAST = 1.0


def test_mt2_loading_branch_matches_eqs_9_to_11():
    row = mt2_row()
    x = np.array([0.001, 0.002, 0.03, 0.07, 0.12, 0.16])
    got = np.array([cp.mt2_loading_force(row[None, :], 0, xi, FAST) for xi in x])
    np.testing.assert_allclose(got, loading_branch(x), rtol=1e-12)
    # eq. 11 at rate 0: + lambda / 2; at rate v_e/2: + lambda e^-0.5 / (1 + e^-0.5); none at
    # rate >= v_e (eq. 15: F_u alone when the rate reaches v_e)
    assert cp.mt2_loading_force(row[None, :], 0, 0.07, 0.0) == pytest.approx(
        loading_branch(0.07) + 0.05e6, rel=1e-12)
    z = math.exp(-0.5)
    assert cp.mt2_loading_force(row[None, :], 0, 0.07, 0.005) == pytest.approx(
        loading_branch(0.07) + 0.1e6 * z / (1 + z), rel=1e-12)
    assert cp.mt2_loading_force(row[None, :], 0, 0.07, 0.01) == pytest.approx(
        loading_branch(0.07), rel=1e-12)
    # full stroke of the benchmark connection: F0 + 2.07 MN = 2.27 MN
    assert loading_branch(0.166) == pytest.approx(2.27e6, rel=1e-12)


def cycle(x_max, n, repeats, x_min):
    """0 -> x_max, then *repeats* times x_max -> x_min -> x_max."""
    up = np.linspace(x_min, x_max, n)
    path = [np.linspace(0.0, x_max, n)]
    for _ in range(repeats):
        path += [up[::-1][1:], up[1:]]
    return np.concatenate(path)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_mt2_continuous_and_between_branches_through_reversals(sign):
    row = mt2_row()
    row[cp.P_SLACK] = 0.01
    # partial cycles 0 -> 0.12 -> 0.03 -> 0.12 -> 0.03 ...  plus small reversals near the top
    x = np.concatenate([cycle(0.12, 3000, repeats=2, x_min=0.03),
                        0.12 + 0.004 * np.sin(np.linspace(0, 6 * np.pi, 600))])
    f = drive(row, x, FAST, sign=sign)
    fl = loading_branch(x)
    fu = np.minimum(KDW * x, fl)
    # continuity: no jump larger than the steepest slope the law may follow times the step
    # (k' on transitions, the eq. 10 ramp F0 tau/(1-e^-tau x0) = 4.07e8 N/m at the start,
    # table segments 1.5e7 N/m); + 1 N of rounding
    steepest = max(KT, F0 * TAU / (1 - math.exp(-TAU * X0)), 1.5e7)
    jumps = np.abs(np.diff(f))
    assert np.all(jumps <= steepest * np.abs(np.diff(x)) + 1.0)
    # bounded by the two branches (1e-6 relative: rounding of the clamps)
    assert np.all(f <= fl * (1 + 1e-9) + 1e-6)
    assert np.all(f >= fu * (1 - 1e-9) - 1e-6)
    # and really hysteretic: on the way down at 0.08 m it is far below the loading branch
    assert f[3000 + 1500] < 0.8 * loading_branch(x[3000 + 1500])


def test_mt2_slow_full_cycle_dissipates_the_area_between_branches():
    row = mt2_row()
    x_m = 0.12
    n = 20001
    up = np.linspace(0.0, x_m, n)
    x = np.concatenate([up, up[::-1][1:]])  # 0 -> x_m -> 0: a closed path
    f = drive(row, x, FAST)
    loop = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))  # closed-path work = loop area
    assert loop > 0.0
    # reference: area between loading and unloading branches over [0, x_m] (fine quadrature),
    # minus the corner the k' transition line cuts off at the reversal, a triangle of
    # vertical side dF = F_load(x_m) - k_dw x_m and width dF / (k' - k_dw)
    xs = np.linspace(0.0, x_m, 200001)
    gap_f = loading_branch(xs) - np.minimum(KDW * xs, loading_branch(xs))
    between = float(np.sum(0.5 * (gap_f[1:] + gap_f[:-1]) * np.diff(xs)))
    d_f = loading_branch(x_m) - KDW * x_m
    corner = 0.5 * d_f * d_f / (KT - KDW)
    # at the start the gear loads along k' x until it meets the (steeper) preload ramp, which
    # cuts off at most F0 * 2 x0 (a corner of height F0 and width < 2 x0); the path step
    # (6 um) adds a quadrature error below 0.1 %
    tolerance = F0 * 2 * X0 + 1e-3 * between
    assert loop == pytest.approx(between - corner, abs=tolerance)
    assert tolerance < 0.025 * between  # the check is sharp: 2.5 % of the loop area


def test_mt2_transition_coefficient_lowers_unloading_force():
    # eq. 14 as damping: while unloading at rate r, F_g is lowered by mu_c |r|
    row = mt2_row(ctrans=1e6)
    state = cp.new_state_rows(1)
    for xi in np.linspace(0.0, 0.1, 2001):
        force(row, xi, 0.05, state)
    f_top = force(row, 0.1, 0.05, state)
    f_down = force(row, 0.1 - 1e-5, -0.05, state)
    assert f_down == pytest.approx(f_top - KT * 1e-5 - 1e6 * 0.05, rel=1e-9)


def test_mt2_released_inside_slack_resets_state():
    row = mt2_row()
    row[cp.P_SLACK] = 0.01
    state = cp.new_state_rows(1)
    for xi in np.linspace(0.0, 0.08, 500):
        force(row, 0.005 + xi, 0.05, state)
    assert force(row, 0.0, -0.05, state) == 0.0
    np.testing.assert_array_equal(state, cp.new_state_rows(1))


# ---- elastomer (MA_BAOSHEN eq. 19) ------------------------------------------------------------

def elastomer_row(ev=0.05):
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.MODEL_ELASTOMER
    row[cp.P_STOP_DEFL] = 1e9
    row[cp.P_VE] = ev
    lx, lf = [0.0, 0.05, 0.1], [0.0, 0.5e6, 2.0e6]
    ux, uf = [0.0, 0.05, 0.1], [0.0, 0.2e6, 1.0e6]
    row[cp.P_NLOAD], row[cp.P_NUNL] = 3, 3
    row[cp.P_LOAD_X:cp.P_LOAD_X + 3], row[cp.P_LOAD_F:cp.P_LOAD_F + 3] = lx, lf
    row[cp.P_UNL_X:cp.P_UNL_X + 3], row[cp.P_UNL_F:cp.P_UNL_F + 3] = ux, uf
    return row


def test_elastomer_eq19_branches_and_midpoint():
    row = elastomer_row()
    x = 0.075  # f_u = 1.25 MN, f_l = 0.6 MN by hand from the tables
    fu, fl = 1.25e6, 0.6e6
    # |dv| >= ev: the loading (dv > 0) or unloading (dv < 0) curve
    assert force(row, x, 0.2) == pytest.approx(fu, rel=1e-12)
    assert force(row, x, 0.05) == pytest.approx(fu, rel=1e-12)
    assert force(row, x, -0.2) == pytest.approx(fl, rel=1e-12)
    # dv = 0: the midpoint; |dv| < ev: linear in dv/ev (eq. 19 read as continuous: the printed
    # extra sign(dv) would make the force jump at dv = 0, which the text says it avoids)
    assert force(row, x, 0.0) == pytest.approx(0.5 * (fu + fl), rel=1e-12)
    assert force(row, x, 0.025) == pytest.approx(0.5 * (fu + fl) + 0.25 * (fu - fl), rel=1e-12)
    assert force(row, x, -0.025) == pytest.approx(0.5 * (fu + fl) - 0.25 * (fu - fl),
                                                  rel=1e-12)
    # compression: same magnitude, negative (eq. 16)
    assert force(row, -x, -0.2) == pytest.approx(-fu, rel=1e-12)


# ---- tabulated friction gear: GE standard gear (loading/unloading table, inch -> kip) --------

GE_LOAD_IN = [0.0, 0.47, 0.74, 1.95, 4.94]
GE_LOAD_KIP = [0.0, 0.0, 27.0, 153.0, 304.0]
GE_UNL_IN = [0.74, 4.7]
GE_UNL_KIP = [27.0, 63.8]


def ge_row():
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.MODEL_TABULATED
    row[cp.P_STOP_DEFL] = 1e9
    row[cp.P_KTRANS] = 1e9
    row[cp.P_NLOAD], row[cp.P_NUNL] = 5, 2
    row[cp.P_LOAD_X:cp.P_LOAD_X + 5] = np.array(GE_LOAD_IN) * INCH_M
    row[cp.P_LOAD_F:cp.P_LOAD_F + 5] = np.array(GE_LOAD_KIP) * KIP_N
    row[cp.P_UNL_X:cp.P_UNL_X + 2] = np.array(GE_UNL_IN) * INCH_M
    row[cp.P_UNL_F:cp.P_UNL_F + 2] = np.array(GE_UNL_KIP) * KIP_N
    return row


def test_tabulated_ge_friction_gear_follows_published_table():
    row = ge_row()
    state = cp.new_state_rows(1)
    seen = {}
    x_in = np.round(np.arange(0.0, 4.94 + 1e-9, 0.001), 3)
    for xi in x_in:
        seen[("up", xi)] = force(row, xi * INCH_M, 0.1, state)
    for xi in x_in[::-1][1:]:
        seen[("down", xi)] = force(row, xi * INCH_M, -0.1, state)
    # loading branch at the table points (after the 27 kip jump at 0.74 in is climbed along
    # k' = 1e9 N/m, i.e. within 0.005 in); exact to 1e-9 relative
    for xi, kip in ((1.95, 153.0), (4.94, 304.0), (3.0, 153 + (304 - 153) * 1.05 / 2.99)):
        assert seen[("up", xi)] == pytest.approx(kip * KIP_N, rel=1e-9)
    assert seen[("up", 0.3)] == 0.0
    # unloading branch: 63.8 kip at 4.7 in (the transition from 304 kip takes
    # (304 - 64) kip / k' = 0.04 in), 27 kip at 0.74 in, linear between
    assert seen[("down", 4.7)] == pytest.approx(63.8 * KIP_N, rel=1e-9)
    assert seen[("down", 0.74)] == pytest.approx(27.0 * KIP_N, rel=1e-9)
    assert seen[("down", 2.72)] == pytest.approx((27 + 36.8 * 0.5) * KIP_N, rel=1e-9)
    # below 0.74 in the unloading force is capped by the loading branch (force between them)
    assert seen[("down", 0.6)] == pytest.approx(27 * 0.13 / 0.27 * KIP_N, rel=1e-9)


# ---- MT-2 fast path: exponentials skipped only where they cannot change the result ----------

def _mt2_full_evaluation(row, state, gap, rate_gap):
    """The MT-2 law evaluated without any shortcut: eqs. 9-11 (both exponentials every call)
    and the hysteresis of eqs. 12-14, from the library's scalar pieces (the pre-shortcut code)."""
    p = row[None, :]
    e = cp.slack_deflection(gap, row[cp.P_SLACK])
    sign = 1.0 if e > 0.0 else -1.0
    x = abs(e)
    rate = sign * rate_gap
    if x == 0.0:
        state[:] = cp.new_state_rows(1)[0]
        return 0.0
    f_table = cp.table_value(p, 0, cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F, x)
    f_load = cp._mt2_loading_value(row[cp.P_F0], row[cp.P_TAU], row[cp.P_X0],
                                   row[cp.P_LAMBDA], row[cp.P_VE], f_table, x, rate)
    force_, mode, f_m, x_m, direction = cp._hysteresis(
        x, row[cp.P_CTRANS] * rate, f_load, row[cp.P_KDW] * x, row[cp.P_KTRANS],
        state[cp.S_XPREV], state[cp.S_FPREV], state[cp.S_DIR], state[cp.S_FM], state[cp.S_XM])
    state[:] = [mode, f_m, x_m, force_, x, direction]
    magnitude = max(force_ + row[cp.P_D] * rate, 0.0)
    magnitude += row[cp.P_STOP_K] * max(x - row[cp.P_STOP_DEFL], 0.0)
    return sign * magnitude


@pytest.mark.parametrize("lam, ve, ctrans, tau", [(0.1e6, 0.01, 1e5, 2000.0),
                                                   (-0.05e6, 0.01, 0.0, 2000.0),
                                                   (0.0, 0.0, 1e6, 500.0),
                                                   (0.1e6, 0.02, 1e5, 30000.0)])
def test_mt2_shortcut_is_bit_identical_to_the_full_evaluation(lam, ve, ctrans, tau):
    # a random walk through the dead band, the preload ramp, both branches and many reversals;
    # the compiled law (which skips the exponentials when a lower bound of the loading force
    # decides the result) must give the same bits and the same state as the full evaluation
    row = mt2_row(ctrans=ctrans, lam=lam, ve=ve)
    row[cp.P_TAU] = tau
    row[cp.P_SLACK] = 0.01
    row[cp.P_D] = 2e4
    row[cp.P_STOP_DEFL] = 0.166
    row[cp.P_STOP_K] = 2e8
    rng = np.random.default_rng(7)
    fast, full = cp.new_state_rows(1), cp.new_state_rows(1)[0]
    gap, rate = 0.0, 0.0
    for step in range(30000):
        if step < 20000:
            rate = 0.97 * rate + rng.normal(0.0, 0.004 if step % 4000 < 2000 else 0.03)
            gap = min(max(gap + 1e-3 * rate, -0.2), 0.2)
        else:  # small cycles on the preload ramp, where the bound is tightest
            rate = X0 * 20 * math.cos(step / 50.0) + rng.normal(0.0, 1e-4)
            gap = 0.005 + X0 * (0.5 + 0.45 * math.sin(step / 50.0)) + rng.normal(0.0, 1e-5)
        got = cp.coupler_force_n(row[None, :], fast, 0, gap, rate)
        want = _mt2_full_evaluation(row, full, gap, rate)
        assert got == want, (step, gap, rate)
        assert np.array_equal(fast[0], full), step


def test_mt2_ramp_lower_bound_is_below_and_close_to_the_preload():
    # the shortcut is exact only if the bound never exceeds the rounded eq. 10 value; it pays
    # only if it is close: chords of g(u) = 1 - exp(-u) 1/8 wide are within h^2/8 max|g''|
    # = 0.00195 of g, i.e. of the ramp amplitude w = F0 / g(tau x0)
    for tau, x0 in ((2000.0, 0.002), (50.0, 0.01), (1e5, 0.001), (300.0, 0.003)):
        omega = F0 / (1.0 - math.exp(-tau * x0))
        for x in np.linspace(0.0, x0, 2001)[1:-1]:
            exact = cp._mt2_loading_value(F0, tau, x0, 0.0, 0.0, 0.0, x, 0.0)
            low = cp._ramp_preload_lower(F0, tau, x0, x)
            assert low <= exact
            assert low >= exact - 2e-3 * omega


# ---- chain form (solver kernel): one loop over the train, bit-identical to the row law -------

def _chain_rows():
    rows = [linear_slack_row(stiffness_n_per_m=K, damping_ns_per_m=D, slack_m=0.02)]
    for lam, ve, ctrans, tau in ((0.1e6, 0.01, 1e5, 2000.0), (-0.05e6, 0.01, 0.0, 2000.0),
                                 (0.0, 0.0, 1e6, 500.0), (0.1e6, 0.02, 1e5, 30000.0)):
        row = mt2_row(ctrans=ctrans, lam=lam, ve=ve)
        row[cp.P_TAU] = tau
        row[cp.P_SLACK], row[cp.P_D] = 0.01, 2e4
        row[cp.P_STOP_DEFL], row[cp.P_STOP_K] = 0.166, 2e8
        rows.append(row)
    rows.append(rows[1].copy())  # a repeated row shares its set
    return np.array(rows)


def test_chain_forces_are_bit_identical_to_the_row_law():
    # random walks of the vehicle positions through the dead band, the preload ramp, both
    # branches and many reversals, then slow sweeps down and up the whole stroke (where the
    # carried lower bound decides most steps): forces, gear states and the first half of the
    # coupler work
    # of chain_forces_n equal gap/rate arrays + coupler_rows_force_n + the work loop, bit for bit
    params = _chain_rows()
    nc = params.shape[0]
    kind, set_index, sets = ch.chain_sets(params)
    assert sets.shape[0] == nc - 1
    half_len = np.linspace(6.0, 11.0, nc + 1)
    rng = np.random.default_rng(3)
    s_chain, s_rows = cp.new_state_rows(nc), cp.new_state_rows(nc)
    seg = np.zeros(nc, dtype=np.int64)
    bound_ref = np.empty((nc, 2))
    bound_ref[:, 0], bound_ref[:, 1] = np.inf, -np.inf
    f_chain, f_rows = np.empty(nc), np.empty(nc)
    gaps = np.zeros(nc)
    rates = np.zeros(nc)
    w_chain = w_rows = 0.0
    dt = 1e-3
    for step in range(26000):
        if step >= 20000:  # slow sweeps over the stroke, 0.17 m per 3000 steps
            phase = (step - 20000) % 6000
            rates = np.full(nc, 0.17 / 3.0) * (1.0 if phase < 3000 else -1.0)
            rates += rng.normal(0.0, 1e-3, nc)
            gaps = np.clip(gaps + 1e-3 * rates, -0.2, 0.2)
        elif step < 14000:
            rates = 0.97 * rates + rng.normal(0.0, 0.004 if step % 4000 < 2000 else 0.03, nc)
            gaps = np.clip(gaps + 1e-3 * rates, -0.2, 0.2)
        else:  # small cycles on the preload ramp
            rates = X0 * 20 * math.cos(step / 50.0) + rng.normal(0.0, 1e-4, nc)
            gaps = 0.005 + X0 * (0.5 + 0.45 * math.sin(step / 50.0)) + rng.normal(0.0, 1e-5, nc)
        x = np.concatenate([[0.0], -np.cumsum(gaps + half_len[:-1] + half_len[1:])])
        v = np.concatenate([[1.0], 1.0 - np.cumsum(rates)])
        w_chain = ch.chain_forces_n(x, v, half_len, kind, set_index, sets, s_chain, seg,
                                    bound_ref, f_chain, dt, w_chain)
        g = x[:-1] - x[1:] - (half_len[:-1] + half_len[1:])
        cp.coupler_rows_force_n(params, s_rows, 0, g, v[:-1] - v[1:], f_rows)
        for k in range(nc):
            w_rows -= 0.5 * f_rows[k] * dt * (v[k] - v[k + 1])
        assert np.array_equal(f_chain, f_rows), step
        assert np.array_equal(s_chain, s_rows), step
        assert w_chain == w_rows, step
    assert np.any(f_chain != 0.0)


def test_chain_sets_only_for_models_with_a_chain_form():
    assert ch.chain_sets(np.array([elastomer_row()])) is None
    assert ch.chain_sets(np.array([ge_row()])) is None
    assert ch.chain_sets(np.zeros((0, cp.N_PARAMS))) is None


def test_chain_carried_bound_stays_below_the_loading_force():
    # the bound chain_forces_n carries from x_ref to x, L(x_ref) (1 - 1e-12) - slope (x_ref - x)
    # for x < x_ref and L(x_ref) (1 - 1e-12) above it, must never exceed the rounded loading
    # force of eqs. 9-10 at x (else the shortcut would not be exact); checked on pairs across
    # the preload ramp, its end and the table's breakpoints, for a gentle and a steep ramp
    for tau in (2000.0, 30000.0):
        row = mt2_row()
        row[cp.P_TAU] = tau
        kind, set_index, sets = ch.chain_sets(row[None, :])
        c = sets[0]
        assert c[ch.C_BOUND_CACHE] == 1.0
        p = row[None, :]

        def lower(x):  # the chain loop's evaluation (ramp bound + table)
            ramp = c[ch.C_F0]
            if x < c[ch.C_RAMP_X]:
                ramp = max(c[ch.C_RAMP_SCALE] * cp._ramp_g_lower(c[ch.C_TAU] * x), 0.0)
            return ramp + cp.table_value(p, 0, cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F, x)

        def exact(x):
            f_table = cp.table_value(p, 0, cp.P_NLOAD, cp.P_LOAD_X, cp.P_LOAD_F, x)
            return cp._mt2_loading_value(F0, tau, X0, 0.0, 0.0, f_table, x, 0.0)

        xs = np.concatenate([np.linspace(1e-7, 3 * X0, 301), LOAD_X[1:] - 1e-9, LOAD_X[1:],
                             LOAD_X[1:] + 1e-9, np.linspace(0.0, 0.2, 201)[1:]])
        ex = np.array([exact(x) for x in xs])
        for x_ref in xs[::3]:
            ref = lower(x_ref) * cp.BOUND_MARGIN
            assert ref <= exact(x_ref)
            slope = np.where(xs >= c[ch.C_RAMP_X], c[ch.C_SLOPE_T], c[ch.C_SLOPE_TR])
            carried = np.where(xs < x_ref, ref - slope * (x_ref - xs), ref)
            assert np.all(carried <= ex), x_ref
