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
from numba import njit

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
def advance(clock, dt_s, n_steps, x, v, mass, half_len, avg_half_len,
            cpl_params, cpl_state, cpl_force, chain_kind, chain_set, chain_sets, seg, bound_ref,
            res_a, res_b, res_c, curve_k,
            prof_s, prof_g, prof_gi, prof_c, prof_ci, seg_tab, hints,
            is_loco, notch_frac, trac_law, trac_fmax, trac_pmax, db_fmax, db_pmax,
            tab_v, tab_f, tab_n, tab_rows, db_tab_v, db_tab_f, db_tab_n, db_tab_rows,
            adh_mu, adh_from, adh_to, adh_zone_mu,
            fault_from, fault_to, fault_t0, fault_t1,
            brake_frac, brake_delay, ev_t, ev_target, n_ev, ev_idx, apply_rate, release_rate,
            fill_curve, brake_law, brake_fmax, brake_reg_mps, blocks, block_kmax_n, block_law,
            block_mu, trigger_lead_m, energy, traction_out, brake_out, extremes,
            ext_force, presc_on, presc_x, presc_v):
    """Advance the train by up to ``n_steps`` steps; return the number of steps taken.

    Stops early after the step in which the lead vehicle's centre reaches ``trigger_lead_m``
    (a position-triggered control change). All arrays are modified in place; ``clock[0]`` is
    the time, advanced by ``dt_s`` per step (one addition per step, so the times do not depend
    on how the steps are split into calls).

    ``seg_tab``: the profile segments of :func:`segment_table` (built once per train);
    ``seg`` (int, n - 1) and ``bound_ref`` (n - 1 x 2): the chain loop's table-segment hints
    and carried lower bounds (hints only: any values give the same result).

    ``ext_force`` (n): an external force on each vehicle (N, along the track), added to the
    applied forces (an empty array: none). ``presc_on`` (n, or empty): vehicles whose motion
    is prescribed; their speed and position at the end of the step are ``presc_v`` and
    ``presc_x`` instead of the integrated values (the couplers see them on the next step).

    ``chain_kind``, ``chain_set``, ``chain_sets``: the compact connection sets of
    :func:`~trainsim3d.longitudinal.chain.chain_sets` (empty arrays when the train has a coupler
    model without a chain form); with them the couplers, gaps and the first half of the
    coupler work are one loop (:func:`~trainsim3d.longitudinal.chain.chain_forces_n`, bit-identical
    to the separate loops used otherwise).

    ``extremes`` (``N_EXTREME`` x n - 1) tracks every coupler's largest tension and
    compression over all steps, not only at output samples: rows ``EX_MAX_N``, ``EX_MAX_T``,
    ``EX_MAX_POS`` (force, time at the end of the step, coupler point = rear end of the front
    vehicle after the step, as an output sample would record them) and the same for the
    minimum; a row changes only on a strictly larger (smaller) force, so the first of equal
    peaks is kept.
    """
    n = x.shape[0]
    nc = n - 1
    sin_all = np.empty(n)
    curv_all = np.empty(n)
    gaps = np.empty(max(nc, 0))
    rates = np.empty(max(nc, 0))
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
    veh = np.empty((n, N_VEH))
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
        veh[i, VEH_BRAKE_FRAC] = brake_frac[i]
        veh[i, VEH_TRACTION_OUT] = traction_out[i]
        veh[i, VEH_BRAKE_OUT] = brake_out[i]
    seg_hint = hints[0].copy()  # centre-sampling segment of each vehicle (hints rows 0 and 3)
    if centre:
        for i in range(n):
            _load_segment(veh, i, seg_tab, seg_hint[i], n_tab)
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


# ---- the packed entry: one call with the train's constants and state in a few arrays -------
# rows of the per-vehicle constant arrays of advance_packed (packed once per train, see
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


@njit(cache=True, error_model="numpy")
def advance_packed(vf, vi, tab_v, tab_f, db_tab_v, db_tab_f, adh, faults, prof, seg_tab,
                   chain_kind, chain_set, chain_sets, cpl_params, cf, ev, n_ev,
                   src_f, dst_f, src_i, dst_i, copy, hint_i, bound_ref, ext_force, presc,
                   dt_s, n_steps, trigger_lead_m, brake_reg_mps):
    """:func:`advance` on packed arrays (the batch solve and the stepping API both call it).

    ``src_f``/``src_i``: the float state buffer (layout :func:`state_offsets`) and the brake
    command cursors (n); with ``copy`` they are first copied to ``dst_f``/``dst_i`` and the
    step is taken there (the source stays as it was), else ``dst`` is advanced in place.
    ``hint_i`` (6 n + n - 1): search hints of the profile and of the coupler tables, and
    ``bound_ref`` the coupler bounds, shared by every state of a train (hints only).
    ``ext_force`` (n or empty) and ``presc`` (3 x n: on, position, speed; or 3 x 0) as in
    :func:`advance`. Returns the number of steps taken (negative on divergence).
    """
    n = vf.shape[1]
    nc = max(n - 1, 0)
    if copy:
        dst_f[:] = src_f
        dst_i[:] = src_i
    o_x, o_v, o_b, o_f, o_cs, o_e, o_ex, o_tr, o_bo, o_end = state_offsets(n)
    cpl_state = dst_f[o_cs:o_e].reshape((nc, N_STATE))
    extremes = dst_f[o_ex:o_tr].reshape((N_EXTREME, nc))
    hints = hint_i[:6 * n].reshape((6, n))
    seg = hint_i[6 * n:6 * n + nc]
    return advance(
        dst_f[0:1], dt_s, n_steps, dst_f[o_x:o_v], dst_f[o_v:o_b], vf[VF_MASS], vf[VF_HALF_LEN],
        vf[VF_AVG_HALF_LEN], cpl_params, cpl_state, dst_f[o_f:o_cs], chain_kind, chain_set,
        chain_sets, seg, bound_ref, vf[VF_RES_A], vf[VF_RES_B], vf[VF_RES_C], vf[VF_CURVE_K],
        prof[0], prof[1], prof[2], prof[3], prof[4], seg_tab, hints,
        vi[VI_LOCO], cf[CF_NOTCH], vi[VI_TRAC_LAW], vf[VF_TRAC_FMAX], vf[VF_TRAC_PMAX],
        vf[VF_DB_FMAX], vf[VF_DB_PMAX], tab_v, tab_f, vi[VI_TAB_N], vi[VI_TAB_ROWS], db_tab_v,
        db_tab_f, vi[VI_DB_TAB_N], vi[VI_DB_TAB_ROWS], vf[VF_ADH_MU], adh[0], adh[1], adh[2],
        faults[0], faults[1], faults[2], faults[3],
        dst_f[o_b:o_f], cf[CF_DELAY], ev[0], ev[1], n_ev, dst_i, cf[CF_APPLY], cf[CF_RELEASE],
        vi[VI_FILL_CURVE], vi[VI_BRAKE_LAW], cf[CF_BRAKE_FMAX], brake_reg_mps, vf[VF_BLOCKS],
        cf[CF_BLOCK_KMAX], vi[VI_BLOCK_LAW], vf[VF_BLOCK_MU], trigger_lead_m, dst_f[o_e:o_ex],
        dst_f[o_tr:o_bo], dst_f[o_bo:o_end], extremes, ext_force, presc[0], presc[1], presc[2])
