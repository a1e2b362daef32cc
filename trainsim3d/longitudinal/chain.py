"""The chain form of a train's couplers: every connection in one compact loop (1-D kinematics).

The force laws are those of :mod:`trainsim3d.forces.couplers`; this module holds the 1-D
bookkeeping around them that the kernel of :mod:`trainsim3d.longitudinal.kernel` runs each
step: gaps and rates from the vehicle positions and speeds along the train, deduplicated
compact parameter sets (:func:`chain_sets`), table-segment hints, carried lower bounds of the
MT-2 loading force, and the first half of the coupler work (:func:`chain_forces_n`). It is bit
for bit the result of the row-wise laws (``tests/unit/longitudinal/test_chain.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trainsim3d.forces.couplers import (  # the law's pieces, shared with the row-wise form
    BOUND_MARGIN, MODEL_LINEAR_SLACK, MODEL_MT2, P_CTRANS, P_D, P_F0, P_K, P_KDW, P_KTRANS,
    P_LAMBDA, P_LOAD_F, P_LOAD_X, P_MODEL, P_NLOAD, P_SLACK, P_STOP_DEFL, P_STOP_K, P_TAU, P_VE,
    P_X0, S_DIR, S_FM, S_FPREV, S_MODE, S_XM, S_XPREV, TABLE_POINTS, _mt2_decide, _mt2_line,
    _mt2_shortcut, _mt2_shortcut_holds, _ramp_g_lower, ramp_bound_scale, reset_gear_state,
    slack_deflection)


# ---- the chain form: all connections of a train in one compact loop (solver kernel) ----------
# Each connection refers to a *set*: one row of a small contiguous array with only the values
# its law needs, in the order the loop reads them (a train has a few distinct connections, so
# the sets stay in L1 cache instead of 48-column rows, 6 cache lines each, per connection).
CHAIN_LINEAR_SLACK = 0
CHAIN_MT2 = 1
C_SLACK = 0
C_STOP_DEFL = 1
C_STOP_K = 2
C_K = 3
C_D = 4
C_F0 = 5
C_TAU = 6
C_X0 = 7
C_LAMBDA = 8
C_VE = 9
C_KDW = 10
C_KTRANS = 11
C_CTRANS = 12
C_RAMP_X = 13        # x0 where the eq. 10 ramp is active (F0 > 0, tau > 0), else -1 (never)
C_RAMP_SCALE = 14    # ramp_bound_scale(F0, tau, x0)
C_COMP_VE = 15       # v_e where the eq. 11 compensation can be < 0 (lambda < 0, v_e > 0), else -inf
C_NLOAD = 16         # loading-table points (>= 2)
C_BOUND_CACHE = 17   # 1: the lower bound of the loading force may be reused (see chain_forces_n)
C_SLOPE_T = 18       # bound of the slope of that lower bound where the ramp is inactive (N/m)
C_SLOPE_TR = 19      # ... and where it is active (table + ramp)
C_TX = 20            # loading table x, f, and the segment differences x[j+1]-x[j], f[j+1]-f[j]
C_TF = C_TX + TABLE_POINTS
C_TDX = C_TF + TABLE_POINTS
C_TDF = C_TDX + TABLE_POINTS
N_CHAIN = C_TDF + TABLE_POINTS
_TABLE_MASK = TABLE_POINTS - 1
assert TABLE_POINTS & _TABLE_MASK == 0


def chain_sets(params: np.ndarray):
    """``(kind, set_index, sets)`` for :func:`chain_forces_n`, or ``None`` when a connection's
    model has no chain form (elastomer, tabulated, an MT-2 loading table with fewer than 2
    points or decreasing x); then the solver uses :func:`coupler_rows_force_n`.

    Identical parameter rows share one set. Built once per solve.
    """
    params = np.asarray(params, dtype=float)
    nc = params.shape[0]
    if nc == 0:
        return None
    rows, inverse = np.unique(params, axis=0, return_inverse=True)
    sets = np.zeros((rows.shape[0], N_CHAIN))
    set_kind = np.zeros(rows.shape[0], dtype=np.int64)
    for r, row in enumerate(rows):
        model = int(row[P_MODEL])
        out = sets[r]
        out[C_SLACK], out[C_STOP_DEFL] = row[P_SLACK], row[P_STOP_DEFL]
        out[C_STOP_K] = row[P_STOP_K]
        out[C_K], out[C_D] = row[P_K], row[P_D]
        if model == MODEL_LINEAR_SLACK:
            set_kind[r] = CHAIN_LINEAR_SLACK
            continue
        n = int(row[P_NLOAD])
        tx = row[P_LOAD_X:P_LOAD_X + n]
        if model != MODEL_MT2 or n < 2 or np.any(np.diff(tx) < 0.0):
            return None
        set_kind[r] = CHAIN_MT2
        f0, tau, x0 = row[P_F0], row[P_TAU], row[P_X0]
        lam, ve = row[P_LAMBDA], row[P_VE]
        out[C_F0], out[C_TAU], out[C_X0], out[C_LAMBDA], out[C_VE] = f0, tau, x0, lam, ve
        out[C_KDW], out[C_KTRANS], out[C_CTRANS] = row[P_KDW], row[P_KTRANS], row[P_CTRANS]
        ramp = f0 > 0.0 and tau > 0.0
        out[C_RAMP_X] = x0 if ramp else -1.0
        out[C_RAMP_SCALE] = ramp_bound_scale(f0, tau, x0) if ramp else 0.0
        out[C_COMP_VE] = ve if (lam < 0.0 and ve > 0.0) else -math.inf
        out[C_NLOAD] = n
        tf = row[P_LOAD_F:P_LOAD_F + n]
        out[C_TX:C_TX + n] = tx
        out[C_TF:C_TF + n] = tf
        out[C_TDX:C_TDX + n - 1] = tx[1:] - tx[:-1]
        out[C_TDF:C_TDF + n - 1] = tf[1:] - tf[:-1]
        # the computed lower bound of the loading force, ``ramp bound + table``, is then
        # non-decreasing in x and its slope is at most table slope + F0-ramp slope
        tdx, tdf = out[C_TDX:C_TDX + n - 1], out[C_TDF:C_TDF + n - 1]
        if f0 >= 0.0 and tf[0] >= 0.0 and np.all(tdf >= 0.0) and np.all(tdx > 0.0):
            out[C_BOUND_CACHE] = 1.0
            slope_t = float(np.max(tdf / tdx))
            out[C_SLOPE_T] = slope_t * (1.0 + 1e-9)
            out[C_SLOPE_TR] = (slope_t + out[C_RAMP_SCALE] * tau) * (1.0 + 1e-9) if ramp \
                else out[C_SLOPE_T]
    # unsigned: numba indexes with it without the negative-index wrap-around (measured:
    # -1.3 ns per MT-2 connection-step)
    set_index = np.ascontiguousarray(inverse.reshape(-1).astype(np.uint64))
    return np.ascontiguousarray(set_kind[set_index]), set_index, sets


@njit(cache=True, error_model="numpy")
def chain_forces_n(x, v, half_len, kind, set_index, sets, state, seg, bound_ref, force_out,
                   dt_s, w_cpl):
    """Forces of all connections of a train from the vehicle positions and speeds, in one loop.

    Bit for bit the result of forming ``gap_k = x_k - x_{k+1} - (h_k + h_{k+1})``, the rate
    ``v_k - v_{k+1}`` and calling :func:`coupler_rows_force_n` (``linear_slack`` and MT-2 only,
    see :func:`chain_sets`), and of then subtracting the first half of the coupler work,
    ``0.5 F_k dt (v_k - v_{k+1})``, from ``w_cpl`` in the order of k (returned). It relies on:

    - the same operations in the same order on the same values: the set columns are copies of
      the row values, and the segment differences ``x[j+1]-x[j]``, ``f[j+1]-f[j]`` are the
      same subtractions :func:`table_value` does;
    - the table segment found from the hint ``seg[k]`` (last step's segment; any start value
      in ``[0, n-2]`` gives the same segment, since the table's x are non-decreasing) instead
      of a search from 0: the search stops at once in the common case;
    - the MT-2 shortcut with the ramp bound ``C_RAMP_SCALE * g_low`` (one multiplication),
      which is, like :func:`_ramp_preload_lower`, a lower bound of the rounded ramp, so the
      shortcut gives the exact result wherever it is taken (:func:`_mt2_gear_bounded`);
    - before that, the same test with a bound carried over from the last exact evaluation,
      ``bound_ref[k] = (x_ref, L(x_ref) (1 - 1e-12))``: the computed bound L(x) = ramp bound +
      table is non-decreasing in x for a non-negative, non-decreasing table (``C_BOUND_CACHE``)
      and its slope is below ``C_SLOPE_T`` (``C_SLOPE_TR`` on the ramp), so
      ``L(x_ref) (1 - 1e-12) - slope max(x_ref - x, 0)`` is a lower bound too (the margin
      covers the rounding of either evaluation). Between the branches and on the unloading
      line, the common case, the table lookup and the ramp bound are then skipped. Start
      with ``bound_ref[k] = (inf, -inf)`` (no bound yet).
    Updates ``state``, ``seg`` and ``bound_ref`` in place. ``set_index`` is unsigned (uint64)
    and the table indices are masked so that numba emits no negative-index wrap-around in the loop.
    """
    for k in range(x.shape[0] - 1):
        gap = x[k] - x[k + 1] - (half_len[k] + half_len[k + 1])
        dv = v[k] - v[k + 1]
        s = set_index[k]
        e = slack_deflection(gap, sets[s, C_SLACK])
        sign = 1.0 if e > 0.0 else -1.0
        xd = abs(e)
        rate = sign * dv
        magnitude = 0.0
        if kind[k] == CHAIN_LINEAR_SLACK:
            magnitude = max(sets[s, C_K] * xd + sets[s, C_D] * rate, 0.0)
        elif xd > 0.0:
            direction, f_m, x_m, line = _mt2_line(
                xd, rate, sets[s, C_KTRANS], sets[s, C_CTRANS], state[k, S_XPREV],
                state[k, S_FPREV], state[k, S_DIR], state[k, S_FM], state[k, S_XM])
            f_kdw = sets[s, C_KDW] * xd
            comp_ok = not (rate < sets[s, C_COMP_VE])
            # the lower bound of the loading force computed at x_ref, carried to xd
            x_ref = bound_ref[k, 0]
            bound = bound_ref[k, 1]
            if xd < x_ref:
                slope = sets[s, C_SLOPE_T] if xd >= sets[s, C_RAMP_X] else sets[s, C_SLOPE_TR]
                bound -= slope * (x_ref - xd)
            if _mt2_shortcut_holds(line, f_kdw, bound, comp_ok, direction):
                force, mode = _mt2_shortcut(line, f_kdw, direction)
            else:
                n = int(sets[s, C_NLOAD])
                j = seg[k]
                while j < n - 2 and sets[s, C_TX + ((j + 1) & _TABLE_MASK)] < xd:
                    j += 1
                while j > 0 and sets[s, C_TX + (j & _TABLE_MASK)] >= xd:
                    j -= 1
                seg[k] = j
                jm = j & _TABLE_MASK  # = j (0 <= j <= n - 2); the mask lets LLVM drop the
                tx0 = sets[s, C_TX + jm]  # negative-index wrap-around of each access
                f_table = sets[s, C_TF + jm]
                if xd > tx0:
                    f_table = f_table + sets[s, C_TDF + jm] * (xd - tx0) / sets[s, C_TDX + jm]
                lower = sets[s, C_F0]
                if xd < sets[s, C_RAMP_X]:
                    lower = max(sets[s, C_RAMP_SCALE] * _ramp_g_lower(sets[s, C_TAU] * xd), 0.0)
                lower += f_table
                if sets[s, C_BOUND_CACHE] != 0.0:
                    bound_ref[k, 0] = xd
                    bound_ref[k, 1] = lower * BOUND_MARGIN
                force, mode = _mt2_decide(xd, rate, f_table, lower, comp_ok, direction, line,
                                          f_kdw, sets[s, C_F0], sets[s, C_TAU], sets[s, C_X0],
                                          sets[s, C_LAMBDA], sets[s, C_VE])
            state[k, S_MODE] = mode
            state[k, S_FM] = f_m
            state[k, S_XM] = x_m
            state[k, S_DIR] = direction
            state[k, S_FPREV] = force
            state[k, S_XPREV] = xd
            magnitude = max(force + sets[s, C_D] * rate, 0.0)
        else:
            reset_gear_state(state, k)
        magnitude += sets[s, C_STOP_K] * max(xd - sets[s, C_STOP_DEFL], 0.0)
        f = sign * magnitude if xd > 0.0 else 0.0
        force_out[k] = f
        w_cpl -= 0.5 * f * dt_s * dv
    return w_cpl
