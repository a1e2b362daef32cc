"""Longitudinal force laws of a coupler connection: slack, draft gears, end stops.

A *connection* joins two vehicles: the knuckle slack of both couplers plus the two draft gears in
series. Its characteristic is given for the whole connection (as Chou & Xia 2007 Table 1 and
MA_BAOSHEN give theirs). Every law works on

- ``gap_m``: distance between the vehicle centres minus the sum of their half lengths
  (positive: stretched), and its rate ``gap_rate_mps``;
- the *deflection* of the gear after the slack is taken up,
  ``x = |gap| - slack/2`` when ``|gap| > slack/2`` and 0 inside the dead band.

The force is positive in tension (draft) and negative in compression (buff).

Models (registered names in ``DRAFT_GEAR_MODELS``):

``linear_slack``
    Spring-damper with slack dead band, Chou & Xia (2007) eq. 1, as fixed by the declared model
    of ``docs/measured-run-format.md``: ``F = k e + d de/dt`` beyond the dead band, never of the
    opposite sign to the gap.
``mt2_friction``
    Piecewise loading / unloading / transition hysteresis of the MT-2 friction draft gear,
    MA_BAOSHEN eqs. 9-16, with the exponential preload ramp (eq. 10), the low-speed peak
    compensation (eq. 11) and the transition branch that fixes "locked unloading" (eqs. 13-14).
``elastomer``
    Hysteretic switching between loading and unloading curves, MA_BAOSHEN eq. 19.
``tabulated``
    Loading and unloading force-stroke tables with a steep transition line between them (the
    friction-gear model common in longitudinal train dynamics, e.g. Cole 2006, *Handbook of
    Railway Vehicle Dynamics*, ch. 9); the force always lies between the two branches.

All models add an end stop: beyond ``stop_deflection_m`` the gear is solid and a stiffness
``stop_stiffness_n_per_m`` acts in addition.

The functions are compiled with numba and take a parameter row and a state row (numpy arrays,
layout below) so that the solver kernel and Python callers share one implementation.

References
----------
CHOU_XIA_2007
MA_BAOSHEN
COLE_2006
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trainsim3d.params.coupler_layout import (  # noqa: F401  (the row layout, re-exported)
    DRAFT_GEAR_MODELS, MODEL_ELASTOMER, MODEL_LINEAR_SLACK, MODEL_MT2, MODEL_TABULATED, N_PARAMS,
    P_CTRANS, P_D, P_F0, P_K, P_KDW, P_KTRANS, P_LAMBDA, P_LOAD_F, P_LOAD_X, P_MODEL, P_NLOAD,
    P_NUNL, P_SLACK, P_STOP_DEFL, P_STOP_K, P_TAU, P_UNL_F, P_UNL_X, P_VE, P_X0, TABLE_POINTS)

# ---- state row layout -----------------------------------------------------------------------
S_MODE = 0           # 0 loading, 1 transition (falling from the loading branch), 2 unloading
S_FM = 1             # force at the last reversal (F_m of eq. 13), N
S_XM = 2             # deflection at the last reversal (x_m of eq. 13), m
S_FPREV = 3          # gear force magnitude at the previous step, N
S_XPREV = 4          # deflection at the previous step, m
S_DIR = 5            # direction of the previous deflection change (+1 loading, -1 unloading)
N_STATE = 6


@njit(cache=True, inline="always")
def table_value(params, k, n_index, x_offset, f_offset, x):
    """Piecewise-linear lookup in the table of row *k*, extrapolated linearly past its ends."""
    n = int(params[k, n_index])
    j = 0
    while j < n - 2 and params[k, x_offset + j + 1] < x:
        j += 1
    x0 = params[k, x_offset + j]
    f0 = params[k, f_offset + j]
    x1 = params[k, x_offset + j + 1] if n > 1 else x0 + 1.0
    f1 = params[k, f_offset + j + 1] if n > 1 else f0
    value = f0 + (f1 - f0) * (x - x0) / (x1 - x0) if x > x0 else f0
    return value if n > 0 else 0.0


@njit(cache=True, inline="always")
def slack_deflection(gap_m, slack_m):
    """Signed deflection beyond the dead band: ``gap - sign(gap) slack/2`` or 0 inside it."""
    half = 0.5 * slack_m
    return gap_m - half if gap_m > half else (gap_m + half if gap_m < -half else 0.0)


@njit(cache=True, inline="always")
def end_stop_force(params, k, deflection):
    """Extra force magnitude of the solid gear of row *k* beyond its stroke (N, >= 0)."""
    return params[k, P_STOP_K] * max(deflection - params[k, P_STOP_DEFL], 0.0)


@njit(cache=True, inline="always")
def linear_slack_force_n(gap_m, gap_rate_mps, stiffness_n_per_m, damping_ns_per_m, slack_m):
    """Chou & Xia (2007) eq. 1 with a slack dead band (format's declared model).

    ``F = k e + d de/dt`` with ``e = gap - sign(gap) slack/2`` beyond the dead band, 0 inside
    it, and clipped so that F never has the opposite sign to the gap (a damper cannot push a
    stretched coupler closed). Tension positive.

    References
    ----------
    CHOU_XIA_2007
    """
    e = slack_deflection(gap_m, slack_m)
    force = stiffness_n_per_m * e + damping_ns_per_m * gap_rate_mps
    clipped = max(force, 0.0) if e > 0.0 else min(force, 0.0)
    return clipped if e != 0.0 else 0.0


@njit(cache=True, inline="always")
def _mt2_loading_value(f0, tau, x0, lam, ve, table_force, x, rate):
    """Scalar core of :func:`mt2_loading_force` (eqs. 9-11) given the table value at *x*."""
    preload = f0
    if f0 > 0.0 and tau > 0.0 and x < x0:
        # on the ramp; past it w (1 - exp(-tau x0)) = F0 exactly, so no exponential is needed
        omega = f0 / (1.0 - math.exp(-tau * x0))
        preload = omega * (1.0 - math.exp(-tau * x))
    force = preload + table_force
    if ve > 0.0 and lam != 0.0 and rate < ve:
        z = math.exp(-abs(rate / ve))
        force += lam * z / (1.0 + z)
    return force


@njit(cache=True, inline="always")
def mt2_loading_force(params, k, x, rate):
    """Loading branch of the MT-2 gear, MA_BAOSHEN eqs. 9-11 (magnitude, N).

    ``F_u = F0_eff(x) + PL(x)`` where PL is the piecewise-linear loading table (eq. 9, the
    preload removed) and ``F0_eff = w (1 - exp(-tau min(x, x0)))`` ramps the preload in
    continuously (eq. 10, ``w`` chosen so that the ramp ends at F0). Below the critical
    deflection rate v_e the low-speed compensation of eq. 11 is added,
    ``F_e = lambda exp(-|r/v_e|) / (1 + exp(-|r/v_e|))`` (the printed ``dx/v_e`` read as the
    deflection *rate* over v_e, the only dimensionless reading).

    References
    ----------
    MA_BAOSHEN
    """
    table_force = table_value(params, k, P_NLOAD, P_LOAD_X, P_LOAD_F, x)
    return _mt2_loading_value(params[k, P_F0], params[k, P_TAU], params[k, P_X0],
                              params[k, P_LAMBDA], params[k, P_VE], table_force, x, rate)


@njit(cache=True, inline="always")
def _hysteresis(x, rate_term, f_load, f_unl, k_t, x_prev, f_prev, dir_prev, f_m, x_m):
    """Common state machine of the friction gears (magnitude of the gear force, N).

    On the loading branch while deflecting further; on a reversal the force leaves the branch
    along a steep transition line of stiffness k' starting from the reversal point (MA_BAOSHEN
    eqs. 13-14), until it meets the other branch, and follows that branch afterwards. The same
    rule applies on re-loading from the unloading branch, so the force is continuous.
    ``rate_term`` is the extra transition force of eq. 14 while unloading (0 for tables).
    Scalars in and out (no arrays), so that the compiled loop over couplers does no
    reference counting: returns ``(force, mode, F_m, x_m, direction)``.

    References
    ----------
    MA_BAOSHEN
    """
    direction = 1.0 if x > x_prev else (-1.0 if x < x_prev else dir_prev)
    f_unl = min(f_unl, f_load)
    if direction != dir_prev:
        # reversal: remember the turning point (F_m, x_m of eq. 13)
        f_m = f_prev
        x_m = x_prev
    force = f_m + k_t * (x - x_m)
    if direction > 0.0:
        mode = 0.0 if force >= f_load else 1.0
        force = max(min(force, f_load), f_unl)
    else:
        force += rate_term
        mode = 2.0 if force <= f_unl else 1.0
        force = min(max(force, f_unl), f_load)
    return force, mode, f_m, x_m, direction


# ---- cheap bounds of the MT-2 loading force (to skip its exponentials when they cannot matter) --
# g(u) = 1 - exp(-u) and exp(-u) at u = i / RAMP_NODES_PER_UNIT; g is increasing and concave, so
# the chord between two nodes lies below it and the tangent at a node above it.
RAMP_NODES_PER_UNIT = 8
RAMP_U_MAX = 40.0  # 1 - exp(-40) rounds to 1.0
_RAMP_U = np.arange(int(RAMP_U_MAX * RAMP_NODES_PER_UNIT) + 2) / RAMP_NODES_PER_UNIT
RAMP_G = 1.0 - np.exp(-_RAMP_U)
RAMP_E = np.exp(-_RAMP_U)
BOUND_MARGIN = 1.0 - 1e-12  # far beyond the few ulps of rounding in the exact expression
_RAMP_MASK = 511  # >= the largest node index, a power of 2 minus 1
assert _RAMP_U.shape[0] <= _RAMP_MASK + 1


@njit(cache=True, inline="always")
def _ramp_preload_lower(f0, tau, x0, x):
    """A lower bound (N) of the eq. 10 ramp ``F0 (1 - exp(-tau x)) / (1 - exp(-tau x0))`` for
    0 < x < x0, from the node tables (no exponential): chord of g at ``tau x`` over the tangent
    of g at ``tau x0``; within ~0.2 % of the exact value."""
    u = tau * x
    u0 = tau * x0
    g_low = RAMP_G[-1]
    if u < RAMP_U_MAX:
        i = int(u * RAMP_NODES_PER_UNIT) & _RAMP_MASK  # = the int (0 <= i < 321): no wrap-around
        ui = _RAMP_U[i]
        g_low = RAMP_G[i] + (RAMP_G[i + 1] - RAMP_G[i]) * ((u - ui) * RAMP_NODES_PER_UNIT)
    g_up = 1.0
    if u0 < RAMP_U_MAX:
        i0 = int(u0 * RAMP_NODES_PER_UNIT)
        g_up = min(RAMP_G[i0] + RAMP_E[i0] * (u0 - _RAMP_U[i0]), 1.0)
    return max(f0 * g_low / g_up * BOUND_MARGIN, 0.0)


@njit(cache=True, inline="always")
def _ramp_g_lower(u):
    """Lower bound of g(u) = 1 - exp(-u) for u >= 0: the chord between the two nodes of the
    table around *u* (g is concave, so the chord lies below it); no exponential."""
    g_low = RAMP_G[-1]
    if u < RAMP_U_MAX:
        i = int(u * RAMP_NODES_PER_UNIT) & _RAMP_MASK  # = the int (0 <= i < 321): no wrap-around
        ui = _RAMP_U[i]
        g_low = RAMP_G[i] + (RAMP_G[i + 1] - RAMP_G[i]) * ((u - ui) * RAMP_NODES_PER_UNIT)
    return g_low


def ramp_bound_scale(f0, tau, x0):
    """``F0 / g_up(tau x0)`` times the safety margin: a per-connection constant such that
    ``scale * _ramp_g_lower(tau x)`` is a lower bound of the eq. 10 ramp for 0 < x < x0
    (``g_up`` is the tangent of g at the node below ``tau x0``, which lies above g). The same
    bound as :func:`_ramp_preload_lower` with its division by ``g_up`` done once; the margin
    1e-12 covers the few ulps by which the rounding of either form can differ."""
    u0 = tau * x0
    g_up = 1.0
    if u0 < RAMP_U_MAX:
        i0 = int(u0 * RAMP_NODES_PER_UNIT)
        g_up = min(RAMP_G[i0] + RAMP_E[i0] * (u0 - _RAMP_U[i0]), 1.0)
    return f0 / g_up * BOUND_MARGIN


@njit(cache=True, inline="always")
def _mt2_line(x, rate, k_t, c_t, x_prev, f_prev, dir_prev, f_m, x_m):
    """Direction, reversal point and transition line of the MT-2 gear (eqs. 13-14 in rate
    form): returns ``(direction, F_m, x_m, line)``."""
    direction = 1.0 if x > x_prev else (-1.0 if x < x_prev else dir_prev)
    if direction != dir_prev:
        f_m = f_prev
        x_m = x_prev
    line = f_m + k_t * (x - x_m)
    if direction <= 0.0:
        line += c_t * rate
    return direction, f_m, x_m, line


@njit(cache=True, inline="always")
def _mt2_shortcut_holds(line, f_kdw, lower, comp_ok, direction):
    """True when the force is ``max(line, k_dw x)`` for any loading force >= ``lower``."""
    return comp_ok and f_kdw <= lower and (line < lower or (direction <= 0.0 and line == lower))


@njit(cache=True, inline="always")
def _mt2_shortcut(line, f_kdw, direction):
    """``(force, mode)`` between the branches or on the unloading line (the shortcut)."""
    force = max(line, f_kdw)
    mode = 2.0 if (direction <= 0.0 and line <= f_kdw) else 1.0
    return force, mode


@njit(cache=True, inline="always")
def _mt2_decide(x, rate, f_table, lower, comp_ok, direction, line, f_kdw, f0, tau, x0, lam, ve):
    """``(force, mode)`` of the MT-2 gear from its transition line: the shortcut where the
    lower bound ``lower`` of the loading force decides, else the full eqs. 9-12."""
    if _mt2_shortcut_holds(line, f_kdw, lower, comp_ok, direction):
        return _mt2_shortcut(line, f_kdw, direction)
    f_load = _mt2_loading_value(f0, tau, x0, lam, ve, f_table, x, rate)
    f_unl = min(f_kdw, f_load)
    if direction > 0.0:
        mode = 0.0 if line >= f_load else 1.0
        force = max(min(line, f_load), f_unl)
    else:
        mode = 2.0 if line <= f_unl else 1.0
        force = min(max(line, f_unl), f_load)
    return force, mode


@njit(cache=True, inline="always")
def _mt2_gear_bounded(x, rate, f_table, lower, comp_ok, f0, tau, x0, lam, ve, k_dw, k_t, c_t,
                      x_prev, f_prev, dir_prev, f_m, x_m):
    """:func:`_mt2_gear` given the lower bound ``lower`` of the loading force without the
    compensation, and ``comp_ok`` (the compensation of eq. 11 is known to be >= 0). Any valid
    lower bound gives the same bits; a tighter one takes the shortcut more often."""
    direction, f_m, x_m, line = _mt2_line(x, rate, k_t, c_t, x_prev, f_prev, dir_prev, f_m, x_m)
    force, mode = _mt2_decide(x, rate, f_table, lower, comp_ok, direction, line, k_dw * x, f0,
                              tau, x0, lam, ve)
    return force, mode, f_m, x_m, direction


@njit(cache=True, inline="always")
def _mt2_gear(x, rate, f_table, f0, tau, x0, lam, ve, k_dw, k_t, c_t, x_prev, f_prev, dir_prev,
              f_m, x_m):
    """MT-2 gear force magnitude (MA_BAOSHEN eqs. 9-14) and its new state, scalars only.

    The same result as :func:`_mt2_loading_value` followed by :func:`_hysteresis` with
    ``f_unl = k_dw x`` and ``rate_term = c_t rate``, bit for bit, but the loading force (two
    exponentials, eqs. 10-11) is evaluated only when it can change the result: the force is
    ``max(line, k_dw x)`` whenever the transition line and the unloading line lie below a lower
    bound of the loading force (the ramp by :func:`_ramp_preload_lower`, the compensation >= 0
    for lambda >= 0; rounding is monotone, so the bound also holds for the rounded values).
    That is the common case (between the branches, or on the unloading branch).
    Returns ``(force, mode, F_m, x_m, direction)``.

    References
    ----------
    MA_BAOSHEN
    """
    ramp = f0 > 0.0 and tau > 0.0 and x < x0
    lower = (_ramp_preload_lower(f0, tau, x0, x) if ramp else f0) + f_table
    comp_ok = lam >= 0.0 or not (ve > 0.0 and rate < ve)
    return _mt2_gear_bounded(x, rate, f_table, lower, comp_ok, f0, tau, x0, lam, ve, k_dw, k_t,
                             c_t, x_prev, f_prev, dir_prev, f_m, x_m)


@njit(cache=True, inline="always")
def reset_gear_state(state, k):
    """Gear of row *k* fully released (inside the slack dead band)."""
    state[k, S_MODE] = 0.0
    state[k, S_FM] = 0.0
    state[k, S_XM] = 0.0
    state[k, S_FPREV] = 0.0
    state[k, S_XPREV] = 0.0
    state[k, S_DIR] = 1.0


@njit(cache=True, error_model="numpy")
def coupler_rows_force_n(params, state, k_first, gap_m, gap_rate_mps, force_out):
    """Forces of connections ``k_first + j`` for the gaps ``gap_m[j]`` (tension positive, N).

    The loop over connections of :func:`coupler_force_n`; updates the state rows in place.
    The law is written here once, flat: the arrays are read and written in this loop only
    and the helpers take scalars (or, the table lookup, no branches around it), so numba
    compiles it without atomic reference counting of ``params`` / ``state`` per connection.
    (Inlined array-taking helpers nested in branches cost ~4-10 atomic inc/decrefs per
    connection: the MT-2 law ran at ~90 ns per coupler instead of ~20.)
    """
    for j in range(gap_m.shape[0]):
        k = k_first + j
        model = int(params[k, P_MODEL])
        e = slack_deflection(gap_m[j], params[k, P_SLACK])
        sign = 1.0 if e > 0.0 else -1.0
        x = abs(e)
        rate = sign * gap_rate_mps[j]  # deflection rate: positive while loaded further
        magnitude = 0.0
        if model == MODEL_LINEAR_SLACK:
            magnitude = max(params[k, P_K] * x + params[k, P_D] * rate, 0.0)
        elif x > 0.0:
            f_load = table_value(params, k, P_NLOAD, P_LOAD_X, P_LOAD_F, x)
            if model == MODEL_ELASTOMER:
                f_unl = table_value(params, k, P_NUNL, P_UNL_X, P_UNL_F, x)
                ev = params[k, P_VE]
                blend = min(max(rate / ev, -1.0), 1.0) if ev > 0.0 else \
                    (1.0 if rate > 0.0 else -1.0)
                magnitude = max(0.5 * (f_load + f_unl) + 0.5 * (f_load - f_unl) * blend
                                + params[k, P_D] * rate, 0.0)
            else:
                if model == MODEL_MT2:
                    # eq. 14 in rate form (rate < 0 while unloading)
                    force, mode, f_m, x_m, direction = _mt2_gear(
                        x, rate, f_load, params[k, P_F0], params[k, P_TAU], params[k, P_X0],
                        params[k, P_LAMBDA], params[k, P_VE], params[k, P_KDW],
                        params[k, P_KTRANS], params[k, P_CTRANS], state[k, S_XPREV],
                        state[k, S_FPREV], state[k, S_DIR], state[k, S_FM], state[k, S_XM])
                else:
                    f_unl = table_value(params, k, P_NUNL, P_UNL_X, P_UNL_F, x)
                    force, mode, f_m, x_m, direction = _hysteresis(
                        x, 0.0, f_load, f_unl, params[k, P_KTRANS], state[k, S_XPREV],
                        state[k, S_FPREV], state[k, S_DIR], state[k, S_FM], state[k, S_XM])
                state[k, S_MODE] = mode
                state[k, S_FM] = f_m
                state[k, S_XM] = x_m
                state[k, S_DIR] = direction
                state[k, S_FPREV] = force
                state[k, S_XPREV] = x
                magnitude = max(force + params[k, P_D] * rate, 0.0)
        if x == 0.0 and model != MODEL_LINEAR_SLACK:
            reset_gear_state(state, k)
        magnitude += end_stop_force(params, k, x)
        force_out[j] = sign * magnitude if x > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def coupler_force_n(params, state, k, gap_m, gap_rate_mps):
    """Force of coupler connection *k* (tension positive, N); updates ``state[k]`` in place.

    ``params`` and ``state`` are 2-D (one row per connection; pass ``row[None, :]`` and k = 0
    for a single one). Dispatches on ``params[k, P_MODEL]``; the sign rule of MA_BAOSHEN
    eq. 16 maps the gear force magnitude to the coupler force: tension for a stretched,
    compression for a closed gap. For many connections per step call
    :func:`coupler_rows_force_n` once (this wrapper allocates three 1-element arrays).

    References
    ----------
    MA_BAOSHEN
    """
    gap = np.empty(1)
    gap[0] = gap_m
    rate = np.empty(1)
    rate[0] = gap_rate_mps
    out = np.empty(1)
    coupler_rows_force_n(params, state, k, gap, rate, out)
    return out[0]


def new_state_rows(count: int) -> np.ndarray:
    """Fresh gear states (all released) for *count* connections."""
    state = np.zeros((count, N_STATE))
    state[:, S_DIR] = 1.0
    return state


def linear_slack_energy_j(gap_m, *, stiffness_n_per_m, slack_m, stop_deflection_m=math.inf,
                          stop_stiffness_n_per_m=0.0):
    """Elastic energy stored in a ``linear_slack`` connection, ``k e^2 / 2`` (+ end stop)."""
    gap = np.asarray(gap_m, dtype=float)
    e = np.maximum(np.abs(gap) - 0.5 * slack_m, 0.0)
    over = np.maximum(e - stop_deflection_m, 0.0) if math.isfinite(stop_deflection_m) else 0.0
    return 0.5 * stiffness_n_per_m * e * e + 0.5 * stop_stiffness_n_per_m * over * over
