"""The compiled inner loop of the 1-D train: forces along the train and one time step.

Integration scheme (documented step choice, see
:func:`trainsim3d.longitudinal.solver.stable_step_s`):
semi-implicit (symplectic) Euler with a fixed step, ``v+ = v + dt F(x, v)/m``, ``x+ = x + dt v+``.
It is first order, conserves the energy of the undamped coupler chain to O(dt) without drift,
and is stable for ``dt < 2/omega_max``; the step is chosen far below that (and below the period
of the stiffest end stop), so the errors are controlled by the step halving tests.

Stick at standstill follows MA_BAOSHEN eq. 5: the resistive forces (running and curve resistance,
air brake) act against the velocity while moving; a vehicle at rest stays at rest while the
other forces ("F_pre": couplers, traction, grade) do not exceed them; a vehicle whose velocity
would change sign within a step is stopped at zero.

Speed (about 18 ns per vehicle-step with MT-2 gears, 13-14 with linear_slack, on the benchmark
of ``benchmarks/bench_longitudinal.py``; every item below is bit-identical to the plain loops):
the couplers run as one chain loop from compact parameter sets
(:func:`~trainsim3d.longitudinal.chain.chain_forces_n`); the per-vehicle constants, brake state,
outputs and current profile segment are rows of one per-call array, so the vehicle loop reads
one base pointer instead of ~20 array arguments reloaded from the stack; the segment search
runs only when a vehicle leaves its segment's window, the filling law only while a brake
fraction is away from its target, and the traction work only for locomotives.

References
----------
MA_BAOSHEN
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic

from trainsim3d.forces.brakes import FILLING_CURVES, block_friction, fill_toward, slew_toward
from trainsim3d.forces.couplers import N_STATE, coupler_rows_force_n
from trainsim3d.forces.resistance import curve_resistance_k_n, davis_abc_n, grade_force_sin_n
from trainsim3d.forces.traction import (adhesion_limit_n, dynamic_brake_fade, notch_table_effort_n,
                                        power_limited_dynamic_brake_n, power_limited_traction_n)
from trainsim3d.longitudinal.chain import chain_forces_n
from trainsim3d.longitudinal.profile import profile_lookup

# energy accumulator slots (J): work done on the vehicles by each force family
E_TRACTION = 0
E_DYNAMIC_BRAKE = 1
E_AIR_BRAKE = 2
E_RUNNING = 3
E_CURVE = 4
E_GRADE = 5
E_COUPLER = 6
N_ENERGY = 7

# rows of the per-step coupler extremes of :func:`advance`
EX_MAX_N = 0
EX_MAX_T = 1
EX_MAX_POS = 2
EX_MIN_N = 3
EX_MIN_T = 4
EX_MIN_POS = 5
N_EXTREME = 6

# columns of the per-call vehicle rows and profile-segment rows of :func:`advance`
VEH_MASS = 0
VEH_RES_A = 1
VEH_RES_B = 2
VEH_RES_C = 3
VEH_CURVE_K = 4
VEH_DELAY = 5
VEH_APPLY = 6
VEH_RELEASE = 7
VEH_BRAKE_FMAX = 8
VEH_LOCO = 9
VEH_NOTCH = 10
VEH_FILL_LINEAR = 11
VEH_BRAKE_FIXED = 12
VEH_BRAKE_FRAC = 13   # state and outputs kept in the rows during the call, written back at the end
VEH_TRACTION_OUT = 14
VEH_BRAKE_OUT = 15
VEH_SEG_LO = 16       # centre sampling: the vehicle's current profile segment (see advance)
VEH_SEG_HI = 17
VEH_SEG_S0 = 18
VEH_SEG_DS = 19
VEH_SEG_G0 = 20
VEH_SEG_SLOPE_G = 21
VEH_SEG_G1 = 22
VEH_SEG_C0 = 23
VEH_SEG_SLOPE_C = 24
VEH_SEG_C1 = 25
N_VEH = 26
SEG_S0 = 0
SEG_S1 = 1
SEG_DS = 2
SEG_G0 = 3
SEG_SLOPE_G = 4
SEG_G1 = 5
SEG_C0 = 6
SEG_SLOPE_C = 7
SEG_C1 = 8
N_SEG = 9

FILL_LINEAR = FILLING_CURVES["linear"]
# traction laws
TRACTION_POWER_LIMITED = 0
TRACTION_TABLE = 1
# air brake laws
BRAKE_FIXED_FORCE = 0
BRAKE_BLOCKS = 1


@njit(cache=True, error_model="numpy")
def coupler_forces(x, v, half_len, cpl_params, cpl_state, cpl_force, gaps, rates):
    """Forces of all couplers (tension positive) from the vehicle positions and speeds.

    One call of :func:`~trainsim3d.forces.couplers.coupler_rows_force_n` per step: the law
    (every model, the ``linear_slack`` one included) runs in its own compiled loop, which
    numba compiles without per-coupler reference counting of the parameter and state arrays.
    ``gaps`` and ``rates`` are work arrays of length n - 1.
    """
    nc = x.shape[0] - 1
    for k in range(nc):
        gaps[k] = x[k] - x[k + 1] - (half_len[k] + half_len[k + 1])
        rates[k] = v[k] - v[k + 1]
    coupler_rows_force_n(cpl_params, cpl_state, 0, gaps, rates, cpl_force)


@njit(cache=True, error_model="numpy")
def track_values(x, avg_half_len, prof_s, prof_g, prof_gi, prof_c, prof_ci, hints, sin_out,
                 curv_out):
    """Sine of the gradient and |curvature| at each vehicle (centre or length average)."""
    profile_lookup(prof_s, prof_g, prof_gi, hints[0:3], x, avg_half_len, sin_out)
    profile_lookup(prof_s, prof_c, prof_ci, hints[3:6], x, avg_half_len, curv_out)


@njit(cache=True, error_model="numpy")
def _segment_slopes(s_table, values, slope_out):
    """``(values[j+1] - values[j]) / ds`` of each profile segment (0 where ``ds = 0``), the same
    quotient :func:`~trainsim3d.longitudinal.profile.profile_lookup` forms on every call."""
    for j in range(s_table.shape[0] - 1):
        ds = s_table[j + 1] - s_table[j]
        slope_out[j] = (values[j + 1] - values[j]) / ds if ds > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def segment_table(prof_s, prof_g, prof_c):
    """The profile segments as rows for centre sampling: start, end, length, gradient and
    curvature at the start, their slopes, the values at the end (one base pointer for the
    search and the interpolation instead of five arrays; the same values and quotients
    :func:`~trainsim3d.longitudinal.profile.profile_lookup` forms, so the result is the same).
    Built once per train (:func:`advance` reads it)."""
    n_tab = prof_s.shape[0]
    seg_tab = np.zeros((max(n_tab - 1, 1), N_SEG))
    slope_g = np.empty(max(n_tab - 1, 0))
    slope_c = np.empty(max(n_tab - 1, 0))
    _segment_slopes(prof_s, prof_g, slope_g)
    _segment_slopes(prof_s, prof_c, slope_c)
    for j in range(n_tab - 1):
        seg_tab[j, SEG_S0] = prof_s[j]
        seg_tab[j, SEG_S1] = prof_s[j + 1]
        seg_tab[j, SEG_DS] = prof_s[j + 1] - prof_s[j]
        seg_tab[j, SEG_G0] = prof_g[j]
        seg_tab[j, SEG_SLOPE_G] = slope_g[j]
        seg_tab[j, SEG_G1] = prof_g[j + 1]
        seg_tab[j, SEG_C0] = prof_c[j]
        seg_tab[j, SEG_SLOPE_C] = slope_c[j]
        seg_tab[j, SEG_C1] = prof_c[j + 1]
    return seg_tab


@njit(cache=True, error_model="numpy")
def advance(vf, vi, tab_v, tab_f, db_tab_v, db_tab_f, adh, faults, prof, seg_tab, chain_kind,
            chain_set, chain_sets, cpl_params, cf, ev, n_ev, state_f, ev_idx, hint_i, bound_ref,
            ext_force, presc, dt_s, n_steps, trigger_lead_m, brake_reg_mps, work, refresh):
    """Advance the train state ``state_f`` (with its brake command cursors ``ev_idx``) in
    place by up to ``n_steps`` steps of ``dt_s``; return the number of steps taken (negative
    on divergence: ``-1 - steps``).

    The arguments are the packed arrays of :class:`~trainsim3d.longitudinal.state.PackedTrain`
    (fewer than 30, so that a call from compiled code passes them directly rather than as one
    built tuple, which cost about 1 us a call): ``vf``/``vi`` the per-vehicle float and int
    constant rows (``VF_*``, ``VI_*``), ``tab_v``/``tab_f`` and ``db_tab_v``/``db_tab_f`` the
    notch tables, ``adh`` (3 x n x k: from, to, coefficient) and ``faults`` (4 x n x k: from,
    to, t0, t1) the zones, ``prof`` (5 x m: s, sine of the grade, its integral, |curvature|,
    its integral), ``cpl_params`` the coupler rows, ``cf`` the control rows (``CF_*``), ``ev``
    (2 x cap) the brake commands so far (times, targets; ``n_ev`` used); ``state_f`` the
    float state in the layout of :func:`state_offsets`; ``hint_i`` (6 n + n - 1) the search
    hints of the profile and of the coupler tables and ``bound_ref`` the coupler bounds
    (hints only: any values give the same result).

    Stops early after the step in which the lead vehicle's centre reaches ``trigger_lead_m``
    (a position-triggered control change). The time (``state_f[0]``) is advanced by ``dt_s``
    per step (one addition per step, so the times do not depend on how the steps are split
    into calls).

    ``seg_tab``: the profile segments of :func:`segment_table` (built once per train).

    ``ext_force`` (n): an external force on each vehicle (N, along the track), added to the
    applied forces (an empty array: none). ``presc`` (3 x n, or 3 x 0): vehicles whose motion
    is prescribed (row 0 not zero); their position and speed at the end of the step are rows
    1 and 2 instead of the integrated values (the couplers see them on the next step).

    ``chain_kind``, ``chain_set``, ``chain_sets``: the compact connection sets of
    :func:`~trainsim3d.longitudinal.chain.chain_sets` (empty arrays when the train has a coupler
    model without a chain form); with them the couplers, gaps and the first half of the
    coupler work are one loop (:func:`~trainsim3d.longitudinal.chain.chain_forces_n`, bit-identical
    to the separate loops used otherwise).

    The coupler extremes (``N_EXTREME`` x n - 1 in the state) track every coupler's largest
    tension and compression over all steps, not only at output samples: rows ``EX_MAX_N``,
    ``EX_MAX_T``, ``EX_MAX_POS`` (force, time at the end of the step, coupler point = rear end
    of the front vehicle after the step, as an output sample would record them) and the same
    for the minimum; a row changes only on a strictly larger (smaller) force, so the first of
    equal peaks is kept.

    ``work`` (float, empty or :func:`work_size` long) and ``refresh``: the vehicle rows and the
    scratch arrays of the call. Empty (the batch solve): they are made and filled in each
    call. Given (the stepping API, one step per call): they persist from call to call, and
    the constant columns of the rows (which change only with the controls) and each
    vehicle's profile segment are refilled only when ``refresh`` is true (the caller sets it
    on the first call and whenever the controls change); the brake fractions and outputs
    are loaded from the state every call. The loop is the same either way, so the numbers
    are the same bit for bit.
    """
    n = vf.shape[1]
    nc = n - 1
    # views of the packed arrays under the names the loop reads
    o_x, o_v, o_b, o_f, o_cs, o_e, o_ex, o_tr, o_bo, o_end = state_offsets(n)
    clock = state_f[0:1]
    x = state_f[o_x:o_v]
    v = state_f[o_v:o_b]
    brake_frac = state_f[o_b:o_f]
    cpl_force = state_f[o_f:o_cs]
    cpl_state = state_f[o_cs:o_e].reshape((max(nc, 0), N_STATE))
    energy = state_f[o_e:o_ex]
    extremes = state_f[o_ex:o_tr].reshape((N_EXTREME, max(nc, 0)))
    traction_out = state_f[o_tr:o_bo]
    brake_out = state_f[o_bo:o_end]
    hints = hint_i[:6 * n].reshape((6, n))
    seg = hint_i[6 * n:6 * n + max(nc, 0)]
    mass = vf[VF_MASS]
    half_len = vf[VF_HALF_LEN]
    avg_half_len = vf[VF_AVG_HALF_LEN]
    res_a = vf[VF_RES_A]
    res_b = vf[VF_RES_B]
    res_c = vf[VF_RES_C]
    curve_k = vf[VF_CURVE_K]
    trac_fmax = vf[VF_TRAC_FMAX]
    trac_pmax = vf[VF_TRAC_PMAX]
    db_fmax = vf[VF_DB_FMAX]
    db_pmax = vf[VF_DB_PMAX]
    adh_mu = vf[VF_ADH_MU]
    blocks = vf[VF_BLOCKS]
    block_mu = vf[VF_BLOCK_MU]
    is_loco = vi[VI_LOCO]
    trac_law = vi[VI_TRAC_LAW]
    tab_n = vi[VI_TAB_N]
    tab_rows = vi[VI_TAB_ROWS]
    db_tab_n = vi[VI_DB_TAB_N]
    db_tab_rows = vi[VI_DB_TAB_ROWS]
    fill_curve = vi[VI_FILL_CURVE]
    brake_law = vi[VI_BRAKE_LAW]
    block_law = vi[VI_BLOCK_LAW]
    notch_frac = cf[CF_NOTCH]
    brake_delay = cf[CF_DELAY]
    apply_rate = cf[CF_APPLY]
    release_rate = cf[CF_RELEASE]
    brake_fmax = cf[CF_BRAKE_FMAX]
    block_kmax_n = cf[CF_BLOCK_KMAX]
    ev_t = ev[0]
    ev_target = ev[1]
    prof_s = prof[0]
    prof_g = prof[1]
    prof_gi = prof[2]
    prof_c = prof[3]
    prof_ci = prof[4]
    adh_from = adh[0]
    adh_to = adh[1]
    adh_zone_mu = adh[2]
    fault_from = faults[0]
    fault_to = faults[1]
    fault_t0 = faults[2]
    fault_t1 = faults[3]
    presc_on = presc[0]
    presc_x = presc[1]
    presc_v = presc[2]
    persistent = work.shape[0] > 0
    if persistent:
        veh, sin_all, curv_all, gaps, rates = _work_pieces(work, n)
        seg_hint = hints[0]  # (the segment of each vehicle is kept in its row between calls)
    else:
        veh = np.empty((n, N_VEH))
        sin_all = np.empty(n)
        curv_all = np.empty(n)
        gaps = np.empty(max(nc, 0))
        rates = np.empty(max(nc, 0))
        seg_hint = hints[0].copy()  # centre-sampling segment of each vehicle (hints rows 0, 3)
    chain = nc > 0 and chain_kind.shape[0] == nc
    # centre sampling (no length average): one segment search per vehicle serves the gradient
    # and the curvature (same breakpoints), with the segment slopes formed once per call
    centre = True
    for i in range(n):
        if avg_half_len[i] > 0.0:
            centre = False
    n_tab = prof_s.shape[0]
    has_ext = ext_force.shape[0] == n
    has_presc = presc_on.shape[0] == n
    t_s = clock[0]
    # the per-vehicle constants of this call as rows (the loop reads one row per vehicle
    # through one base pointer instead of ~15 array arguments, each reloaded from the stack)
    if refresh or not persistent:
        for i in range(n):
            veh[i, VEH_MASS] = mass[i]
            veh[i, VEH_RES_A] = res_a[i]
            veh[i, VEH_RES_B] = res_b[i]
            veh[i, VEH_RES_C] = res_c[i]
            veh[i, VEH_CURVE_K] = curve_k[i]
            veh[i, VEH_DELAY] = brake_delay[i]
            veh[i, VEH_APPLY] = apply_rate[i]
            veh[i, VEH_RELEASE] = release_rate[i]
            veh[i, VEH_BRAKE_FMAX] = brake_fmax[i]
            veh[i, VEH_LOCO] = 1.0 if is_loco[i] else 0.0
            veh[i, VEH_NOTCH] = notch_frac[i]
            veh[i, VEH_FILL_LINEAR] = 1.0 if fill_curve[i] == FILL_LINEAR else 0.0
            veh[i, VEH_BRAKE_FIXED] = 1.0 if brake_law[i] == BRAKE_FIXED_FORCE else 0.0
        if centre:
            for i in range(n):
                _load_segment(veh, i, seg_tab, seg_hint[i], n_tab)
    for i in range(n):
        veh[i, VEH_BRAKE_FRAC] = brake_frac[i]
        veh[i, VEH_TRACTION_OUT] = traction_out[i]
        veh[i, VEH_BRAKE_OUT] = brake_out[i]
    # work accumulators kept in registers, written back once at the end
    w_trac = 0.0
    w_db = 0.0
    w_air = 0.0
    w_run = 0.0
    w_curve = 0.0
    w_grade = 0.0
    w_cpl = 0.0
    steps = 0
    for _ in range(n_steps):
        t_next = t_s + dt_s
        # ---- couplers ----
        # coupler work, first half: the force over the mean of the old and new relative
        # speeds (second half after the update) so that the account matches the change of
        # kinetic energy, m (v+ - v)(v+ + v)/2; F dt v+ alone over-counts by F^2 dt^2 / 2m
        # every step of an oscillation (a drift of ~10 % of the traction work over 360 s)
        if chain:
            w_cpl = chain_forces_n(x, v, half_len, chain_kind, chain_set, chain_sets, cpl_state,
                                   seg, bound_ref, cpl_force, dt_s, w_cpl)
        else:
            coupler_forces(x, v, half_len, cpl_params, cpl_state, cpl_force, gaps, rates)
            for k in range(nc):
                w_cpl -= 0.5 * cpl_force[k] * dt_s * (v[k] - v[k + 1])
        if not centre:
            track_values(x, avg_half_len, prof_s, prof_g, prof_gi, prof_c, prof_ci, hints,
                         sin_all, curv_all)
        # ---- per vehicle ----
        for i in range(n):
            vi = v[i]
            m = veh[i, VEH_MASS]
            si = x[i]
            if centre:
                # profile_lookup at the centre (side 0), both profiles from one search
                # (the segment's values are kept in the vehicle's row; the search runs only
                # when the centre has left the window in which it would not move)
                if not (veh[i, VEH_SEG_LO] <= si < veh[i, VEH_SEG_HI]):
                    j = seg_hint[i]
                    while j < n_tab - 2 and si >= seg_tab[j, SEG_S1]:
                        j += 1
                    while j > 0 and si < seg_tab[j, SEG_S0]:
                        j -= 1
                    seg_hint[i] = j
                    _load_segment(veh, i, seg_tab, j, n_tab)
                ds = veh[i, VEH_SEG_DS]
                uc = min(max(si - veh[i, VEH_SEG_S0], 0.0), ds)
                if ds > 0.0:
                    sin_g = veh[i, VEH_SEG_G0] + veh[i, VEH_SEG_SLOPE_G] * uc
                    curv = veh[i, VEH_SEG_C0] + veh[i, VEH_SEG_SLOPE_C] * uc
                else:
                    sin_g = veh[i, VEH_SEG_G1]
                    curv = veh[i, VEH_SEG_C1]
            else:
                sin_g = sin_all[i]
                curv = curv_all[i]
            # coupler forces on this vehicle (the sum in the order of the coupler loop)
            f_cpl = 0.0
            if i > 0:
                f_cpl += cpl_force[i - 1]
            if i < nc:
                f_cpl -= cpl_force[i]
            f_grade = grade_force_sin_n(m, sin_g)
            f_trac = 0.0
            f_db = 0.0
            loco = veh[i, VEH_LOCO] != 0.0
            if loco:
                nf = veh[i, VEH_NOTCH]
                active = True
                for z in range(fault_from.shape[1]):
                    if fault_from[i, z] <= si <= fault_to[i, z] or \
                            fault_t0[i, z] <= t_s <= fault_t1[i, z]:
                        active = False
                if active and nf != 0.0:
                    mu = adh_mu[i]
                    for z in range(adh_from.shape[1]):
                        if adh_from[i, z] <= si <= adh_to[i, z]:
                            mu = min(mu, adh_zone_mu[i, z])
                    cap = adhesion_limit_n(m, mu)
                    if nf > 0.0:
                        if trac_law[i] == TRACTION_POWER_LIMITED:
                            f_trac = power_limited_traction_n(vi, nf, trac_fmax[i], trac_pmax[i])
                        else:
                            f_trac = notch_table_effort_n(vi, nf, tab_v, tab_f, i, tab_n[i],
                                                          tab_rows[i])
                        if f_trac > cap:
                            f_trac = cap
                    else:
                        if trac_law[i] == TRACTION_POWER_LIMITED:
                            f_db = power_limited_dynamic_brake_n(vi, -nf, db_fmax[i], db_pmax[i])
                        else:
                            f_db = notch_table_effort_n(vi, -nf, db_tab_v, db_tab_f, i,
                                                        db_tab_n[i], db_tab_rows[i])
                            f_db *= dynamic_brake_fade(vi)
                        if f_db > cap:
                            f_db = cap
            veh[i, VEH_TRACTION_OUT] = f_trac - f_db
            # ---- air brake: command arrival, cylinder filling, force ----
            j = ev_idx[i]
            while j + 1 < n_ev and ev_t[j + 1] + veh[i, VEH_DELAY] <= t_next + 1e-12:
                j += 1
            ev_idx[i] = j
            target = ev_target[j] if j >= 0 else 0.0
            b = veh[i, VEH_BRAKE_FRAC]
            if b != target:
                # (at its target the fraction stays there: both filling laws return the
                # target exactly, max(t, t - r dt) = t and t + 0 decay = t)
                if veh[i, VEH_FILL_LINEAR] != 0.0:
                    b = slew_toward(b, target, veh[i, VEH_APPLY], veh[i, VEH_RELEASE], dt_s)
                else:
                    b = fill_toward(fill_curve[i], b, target, apply_rate[i], release_rate[i],
                                    dt_s)
                veh[i, VEH_BRAKE_FRAC] = b
            f_air = 0.0
            if b > 0.0:
                if veh[i, VEH_BRAKE_FIXED] != 0.0:
                    f_air = b * veh[i, VEH_BRAKE_FMAX]
                    # min(1, |v| / v_reg), without the division at |v| >= v_reg (where the
                    # rounded quotient is >= 1 as well)
                    if brake_reg_mps > 0.0 and abs(vi) < brake_reg_mps:
                        f_air *= min(1.0, abs(vi) / brake_reg_mps)
                else:
                    k_block = b * block_kmax_n[i]
                    phi = block_friction(block_law[i], k_block / 1000.0, abs(vi) * 3.6,
                                         block_mu[i])
                    f_air = blocks[i] * k_block * phi
            veh[i, VEH_BRAKE_OUT] = f_air
            f_run = davis_abc_n(vi, veh[i, VEH_RES_A], veh[i, VEH_RES_B], veh[i, VEH_RES_C])
            f_curve = curve_resistance_k_n(veh[i, VEH_CURVE_K], curv)
            resist = f_run + f_air + f_curve
            applied = f_cpl + f_trac + f_grade
            if has_ext:
                applied += ext_force[i]
            # dynamic brake opposes motion; it is zero at rest (faded)
            if vi > 0.0:
                applied -= f_db
            elif vi < 0.0:
                applied += f_db
            # ---- stick-slip at standstill (MA_BAOSHEN eq. 5) ----
            if vi != 0.0:
                direction = 1.0 if vi > 0.0 else -1.0
                v_new = vi + dt_s * (applied - direction * resist) / m
                if v_new * direction < 0.0:
                    v_new = 0.0
            else:
                if applied > resist:
                    v_new = dt_s * (applied - resist) / m
                elif applied < -resist:
                    v_new = dt_s * (applied + resist) / m
                else:
                    v_new = 0.0
            if has_presc and presc_on[i] != 0.0:
                v_new = presc_v[i]
            # ---- work of each force over the step's displacement ----
            dx = dt_s * v_new
            if loco:
                # (other vehicles have f_trac = f_db = 0: adding 0 dx would change neither
                # sum, which start at +0.0 and so never are -0.0)
                w_trac += f_trac * dx
                if vi > 0.0:
                    w_db -= f_db * dx
                elif vi < 0.0:
                    w_db += f_db * dx
            # the resistive forces act against the motion over the step: -F |dx| each. (When
            # the velocity is clamped to zero, dx = 0 and they do no work; this equals the
            # exact remainder m (v+ - v)/dt - applied for every other step.)
            adx = abs(dx)
            w_air -= f_air * adx
            w_run -= f_run * adx
            w_curve -= f_curve * adx
            w_grade += f_grade * dx
            v[i] = v_new
            if not math.isfinite(v_new):
                clock[0] = t_s
                _store_work(energy, w_trac, w_db, w_air, w_run, w_curve, w_grade, w_cpl)
                _store_rows(veh, seg_hint, centre, brake_frac, traction_out, brake_out, hints)
                return -1 - steps
            # coupler work, second half (coupler i - 1: both new speeds known), and the
            # position update (the couplers of the next step see the new positions)
            if i > 0:
                w_cpl -= 0.5 * cpl_force[i - 1] * dt_s * (v[i - 1] - v_new)
                # extremes of coupler i - 1 (its front vehicle's position is already new)
                f_k = cpl_force[i - 1]
                if f_k > extremes[EX_MAX_N, i - 1]:
                    extremes[EX_MAX_N, i - 1] = f_k
                    extremes[EX_MAX_T, i - 1] = t_next
                    extremes[EX_MAX_POS, i - 1] = x[i - 1] - half_len[i - 1]
                elif f_k < extremes[EX_MIN_N, i - 1]:
                    extremes[EX_MIN_N, i - 1] = f_k
                    extremes[EX_MIN_T, i - 1] = t_next
                    extremes[EX_MIN_POS, i - 1] = x[i - 1] - half_len[i - 1]
            x[i] = si + dt_s * v_new
            if has_presc and presc_on[i] != 0.0:
                x[i] = presc_x[i]
        t_s = t_next
        steps += 1
        if x[0] >= trigger_lead_m:
            break
    clock[0] = t_s
    _store_work(energy, w_trac, w_db, w_air, w_run, w_curve, w_grade, w_cpl)
    _store_rows(veh, seg_hint, centre, brake_frac, traction_out, brake_out, hints)
    return steps


@njit(cache=True)
def work_size(n):
    """Length of the persistent ``work`` array of :func:`advance` for *n* vehicles: the
    vehicle rows, two per-vehicle and two per-coupler scratch arrays."""
    nc = max(n - 1, 0)
    return n * N_VEH + 2 * n + 2 * nc


@njit(cache=True, inline="always")
def _work_pieces(work, n):
    """Views of the persistent ``work`` array (:func:`work_size`): vehicle rows, sines,
    curvatures, gaps, rates."""
    nc = max(n - 1, 0)
    o = n * N_VEH
    return (work[:o].reshape((n, N_VEH)), work[o:o + n], work[o + n:o + 2 * n],
            work[o + 2 * n:o + 2 * n + nc], work[o + 2 * n + nc:o + 2 * n + 2 * nc])


@njit(cache=True, inline="always")
def _load_segment(veh, i, seg_tab, j, n_tab):
    """Copy profile segment *j* into the row of vehicle *i*, with the window
    ``[lo, hi)`` of centre positions for which the segment search from *j* stays at *j*
    (``lo = -inf`` for the first segment, ``hi = inf`` for the last)."""
    veh[i, VEH_SEG_LO] = seg_tab[j, SEG_S0] if j > 0 else -np.inf
    veh[i, VEH_SEG_HI] = seg_tab[j, SEG_S1] if j < n_tab - 2 else np.inf
    veh[i, VEH_SEG_S0] = seg_tab[j, SEG_S0]
    veh[i, VEH_SEG_DS] = seg_tab[j, SEG_DS]
    veh[i, VEH_SEG_G0] = seg_tab[j, SEG_G0]
    veh[i, VEH_SEG_SLOPE_G] = seg_tab[j, SEG_SLOPE_G]
    veh[i, VEH_SEG_G1] = seg_tab[j, SEG_G1]
    veh[i, VEH_SEG_C0] = seg_tab[j, SEG_C0]
    veh[i, VEH_SEG_SLOPE_C] = seg_tab[j, SEG_SLOPE_C]
    veh[i, VEH_SEG_C1] = seg_tab[j, SEG_C1]


@njit(cache=True, inline="always")
def _store_rows(veh, seg_hint, centre, brake_frac, traction_out, brake_out, hints):
    """Write the state and outputs kept in the vehicle rows during a call back to the arrays."""
    for i in range(veh.shape[0]):
        brake_frac[i] = veh[i, VEH_BRAKE_FRAC]
        traction_out[i] = veh[i, VEH_TRACTION_OUT]
        brake_out[i] = veh[i, VEH_BRAKE_OUT]
        if centre:
            hints[0, i] = seg_hint[i]
            hints[3, i] = seg_hint[i]


@njit(cache=True, inline="always")
def _store_work(energy, w_trac, w_db, w_air, w_run, w_curve, w_grade, w_cpl):
    energy[E_TRACTION] += w_trac
    energy[E_DYNAMIC_BRAKE] += w_db
    energy[E_AIR_BRAKE] += w_air
    energy[E_RUNNING] += w_run
    energy[E_CURVE] += w_curve
    energy[E_GRADE] += w_grade
    energy[E_COUPLER] += w_cpl


# ---- the packed arrays of advance: the train's constants and state in a few arrays ---------
# rows of the per-vehicle constant arrays of advance (packed once per train, see
# trainsim3d.longitudinal.state.PackedTrain)
VF_MASS = 0
VF_HALF_LEN = 1
VF_AVG_HALF_LEN = 2
VF_RES_A = 3
VF_RES_B = 4
VF_RES_C = 5
VF_CURVE_K = 6
VF_TRAC_FMAX = 7
VF_TRAC_PMAX = 8
VF_DB_FMAX = 9
VF_DB_PMAX = 10
VF_ADH_MU = 11
VF_BLOCKS = 12
VF_BLOCK_MU = 13
N_VF = 14
VI_LOCO = 0
VI_TRAC_LAW = 1
VI_TAB_N = 2
VI_TAB_ROWS = 3
VI_DB_TAB_N = 4
VI_DB_TAB_ROWS = 5
VI_FILL_CURVE = 6
VI_BRAKE_LAW = 7
VI_BLOCK_LAW = 8
N_VI = 9
# rows of the control arrays (changed only when a driving command applies)
CF_NOTCH = 0
CF_DELAY = 1
CF_APPLY = 2
CF_RELEASE = 3
CF_BRAKE_FMAX = 4
CF_BLOCK_KMAX = 5
N_CF = 6


@njit(cache=True, inline="always")
def state_offsets(n):
    """Offsets of the pieces of the float state buffer of a train of *n* vehicles: time,
    positions, speeds, brake fractions, coupler forces, coupler state rows, energy, coupler
    extremes, traction and air-brake outputs; the last entry is the buffer's length."""
    nc = max(n - 1, 0)
    o_x = 1
    o_v = o_x + n
    o_b = o_v + n
    o_f = o_b + n
    o_cs = o_f + nc
    o_e = o_cs + nc * N_STATE
    o_ex = o_e + N_ENERGY
    o_tr = o_ex + N_EXTREME * nc
    o_bo = o_tr + n
    return o_x, o_v, o_b, o_f, o_cs, o_e, o_ex, o_tr, o_bo, o_bo + n


@njit(cache=True, inline="always")
def _copy_into(src, dst):
    """``dst[:] = src`` as an element loop (1-D arrays of one length): numba compiles the loop
    to a vectorised copy, about 3 times faster than its slice assignment (measured on a state
    buffer of 3703 floats: 0.7 against 1.9 us)."""
    for j in range(src.shape[0]):
        dst[j] = src[j]


# ---- the flat entry of the stepping API: the constants in one float and one int array ------
# pieces of the flat constant arrays (rows of the layout table: offset, then up to 3 dims);
# float pieces first, then the int pieces
FL_VF, FL_TAB_V, FL_TAB_F, FL_DB_TAB_V, FL_DB_TAB_F, FL_ADH, FL_FAULTS, FL_PROF, FL_SEG_TAB, \
    FL_CHAIN_SETS, FL_COUPLERS, FL_BOUND_REF, FL_SCALARS = range(13)
FL_VI, FL_CHAIN_KIND, FL_HINTS = range(13, 16)
N_FLAT = 16
# entries of the FL_SCALARS piece
SC_DT = 0
SC_BRAKE_REG = 1
N_SC = 2


# ---- the stepping entry: one call with one small array of addresses --------------------------
# slots of the stepping frame (int64, :func:`advance_frame`): the addresses of the arrays a step
# reads and writes, their sizes, and two floats stored as their bits
FR_CST_F = 0       # flat float constants (FL_VF .. FL_SCALARS)
FR_CST_I = 1       # flat int constants (FL_VI .. FL_HINTS)
FR_LAYOUT = 2      # (N_FLAT, 4) layout table of the flat constants
FR_CHAIN_SET = 3   # (uint64) chain set of each coupler
FR_CF = 4          # (N_CF, n) control rows in force
FR_EV = 5          # (2, ev_cap) brake commands so far
FR_STATES = 6      # (2, state length) the two float state buffers (committed and pending)
FR_CURSORS = 7     # (2, n) their brake command cursors
FR_EXT = 8         # (n) external forces
FR_PRESC = 9       # (3, n) prescribed motion: on, position, speed
FR_WORK = 10       # (work_size(n)) persistent vehicle rows and scratch
FR_N = 11          # vehicles
FR_N_CST_F = 12
FR_N_CST_I = 13
FR_N_CHAIN_SET = 14
FR_EV_CAP = 15
FR_N_EV = 16
FR_REFRESH = 17    # 1: refill the constant columns of the vehicle rows (cleared by the call)
FR_NEXT_PLACED_M = 18  # (float) kilometre point of the next placed command (inf: none)
FR_NEXT_TIMED_S = 19   # (float) time of the next timed command (inf: none)
N_FRAME = 20
# bits of the ``code`` argument of advance_frame: bit 0 is the parity (the committed row)
STEP_EXT = 2        # apply the external forces of FR_EXT
STEP_PRESC = 4      # apply the prescribed motion of FR_PRESC
STEP_CHECKED = 8    # the driving schedule is applied: do not stop for a due command
# return values of advance_frame besides the steps taken (1) and divergence (< 0)
STEP_COMMAND_DUE = 0


@intrinsic
def _address_as_pointer(typingctx, address, dtype):
    """The integer *address* as a pointer to *dtype* (for :func:`numba.carray`)."""
    pointer_type = types.CPointer(dtype.dtype)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(pointer_type))

    return pointer_type(address, dtype), codegen


@njit(cache=True)
def _frame_f1(frame, slot, size):
    return carray(_address_as_pointer(frame[slot], types.float64), (size,))


@njit(cache=True)
def _frame_f2(frame, slot, rows, cols):
    return carray(_address_as_pointer(frame[slot], types.float64), (rows, cols))


@njit(cache=True, inline="always")
def _flat1(a, lay, k):
    return a[lay[k, 0]:lay[k, 0] + lay[k, 1]]


@njit(cache=True, inline="always")
def _flat2(a, lay, k):
    return a[lay[k, 0]:lay[k, 0] + lay[k, 1] * lay[k, 2]].reshape((lay[k, 1], lay[k, 2]))


@njit(cache=True, inline="always")
def _flat3(a, lay, k):
    size = lay[k, 1] * lay[k, 2] * lay[k, 3]
    return a[lay[k, 0]:lay[k, 0] + size].reshape((lay[k, 1], lay[k, 2], lay[k, 3]))


@njit(cache=True, error_model="numpy")
def advance_frame(frame, code):
    """One step of :func:`advance` for the stepping API, with every array reached
    through the addresses in the int64 ``frame`` (slots ``FR_*``): a call from Python passes
    one array and one integer (the cost of a call from Python grows with its arguments,
    about 0.1 us per array through the numba dispatcher, and dominated the step of a long
    train; the stepper calls the compiled entry point of ``ADVANCE_FRAME_SIGNATURE``, which
    also skips the dispatcher's type resolution).

    The step is taken from state buffer row ``parity = code & 1`` (the committed state) into
    row ``1 - parity`` (the pending one: first a copy of the committed one, then advanced in
    place), with the constants of the flat arrays (:func:`~trainsim3d.longitudinal.state.
    flatten_train`), the controls of ``FR_CF``/``FR_EV`` and the persistent vehicle rows of
    ``FR_WORK`` (refilled when ``frame[FR_REFRESH]`` is set). Bits ``STEP_EXT``,
    ``STEP_PRESC`` and ``STEP_CHECKED`` of ``code`` as named.

    Without ``STEP_CHECKED``, nothing is done and ``STEP_COMMAND_DUE`` returned when a driving
    command may be due at the committed state: the lead vehicle's centre at or past
    ``FR_NEXT_PLACED_M``, or ``FR_NEXT_TIMED_S`` within half a step (the quotient of
    :func:`~trainsim3d.longitudinal.state.due_timed`'s exact test, with a margin); the caller
    then applies the schedule and calls again with ``STEP_CHECKED``. Otherwise returns the
    steps taken (1), negative on divergence.

    The caller keeps every array of the frame alive (and in place) while the frame is used;
    the numbers are those of :func:`advance` on the same arrays, bit for bit.
    """
    parity = code & 1
    n = frame[FR_N]
    o_end = state_offsets(n)[-1]
    states = _frame_f2(frame, FR_STATES, 2, o_end)
    src_f = states[parity]
    cst_f = _frame_f1(frame, FR_CST_F, frame[FR_N_CST_F])
    lay = carray(_address_as_pointer(frame[FR_LAYOUT], types.int64), (N_FLAT, 4))
    sc = _flat1(cst_f, lay, FL_SCALARS)
    dt_s = sc[SC_DT]
    frame_f = frame.view(np.float64)
    next_placed_m = frame_f[FR_NEXT_PLACED_M]
    if not code & STEP_CHECKED:
        # (src_f[0] is the time, src_f[1] the lead vehicle's centre: state_offsets)
        if src_f[1] >= next_placed_m or \
                (frame_f[FR_NEXT_TIMED_S] - src_f[0]) / dt_s <= 0.5 + 1e-9:
            return STEP_COMMAND_DUE
    dst_f = states[1 - parity]
    cursors = carray(_address_as_pointer(frame[FR_CURSORS], types.int64), (2, n))
    cst_i = carray(_address_as_pointer(frame[FR_CST_I], types.int64), (frame[FR_N_CST_I],))
    chain_set = carray(_address_as_pointer(frame[FR_CHAIN_SET], types.uint64),
                       (frame[FR_N_CHAIN_SET],))
    cf = _frame_f2(frame, FR_CF, N_CF, n)
    ev = _frame_f2(frame, FR_EV, 2, frame[FR_EV_CAP])
    ext_force = _frame_f1(frame, FR_EXT, n if code & STEP_EXT else 0)
    presc = _frame_f2(frame, FR_PRESC, 3, n if code & STEP_PRESC else 0)
    work = _frame_f1(frame, FR_WORK, work_size(n))
    refresh = frame[FR_REFRESH] != 0
    frame[FR_REFRESH] = 0
    _copy_into(src_f, dst_f)
    _copy_into(cursors[parity], cursors[1 - parity])
    return advance(
        _flat2(cst_f, lay, FL_VF), _flat2(cst_i, lay, FL_VI), _flat2(cst_f, lay, FL_TAB_V),
        _flat3(cst_f, lay, FL_TAB_F), _flat2(cst_f, lay, FL_DB_TAB_V),
        _flat3(cst_f, lay, FL_DB_TAB_F), _flat3(cst_f, lay, FL_ADH),
        _flat3(cst_f, lay, FL_FAULTS), _flat2(cst_f, lay, FL_PROF),
        _flat2(cst_f, lay, FL_SEG_TAB), _flat1(cst_i, lay, FL_CHAIN_KIND), chain_set,
        _flat2(cst_f, lay, FL_CHAIN_SETS), _flat2(cst_f, lay, FL_COUPLERS), cf, ev,
        frame[FR_N_EV], dst_f, cursors[1 - parity], _flat1(cst_i, lay, FL_HINTS),
        _flat2(cst_f, lay, FL_BOUND_REF), ext_force, presc, dt_s, 1, next_placed_m,
        sc[SC_BRAKE_REG], work, refresh)


# the compiled signature of advance_frame, whose entry point the stepping API calls directly
ADVANCE_FRAME_SIGNATURE = (types.int64[::1], types.int64)
