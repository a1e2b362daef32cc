"""The fitters of the candidate causes: each fits a model extension's parameters.

The causes themselves (parameters, ranges, words, model change) are entries of
:data:`trainsim3d.validation.registry.CAUSES`, which names the fitter of each. A fitter takes
an :class:`~trainsim3d.validation.evaluate.Evaluator`, the extensions already in the model
(``base``, empty for the first diagnosis stage) and its registry entry, and returns a
:class:`CandidateFit`.

Fitting strategy (coarse to fine, since the objectives are not smooth everywhere):

- ``coupler_damping`` is fitted on the jitter mismatch of the instrumented coupler force
  (:meth:`Evaluator.jitter`), not on the pointwise residual: reduced or added damping shows as
  more or less high-frequency force (Chou & Xia 2007, section 3.6), and the slack train's
  chaos hides it from a pointwise comparison (the entry's ``statistic = "jitter"``);
- one-parameter causes: a grid over the plausible range (logarithmic for scale factors and
  speeds), then bounded Brent refinement between the best grid point's neighbours
  (``scipy.optimize.minimize_scalar``);
- ``input_offset``: the grid is centred on the offset reconciled from the common speed
  information (:func:`reconcile.estimate_offset_km`) and on zero;
- zone causes (``locomotive_fault``, ``adhesion_limit``): one simulation with the effect over
  the whole route shows its signature; the interval of the record where that signature best
  explains the nominal residual (maximum-gain interval, on the fitting part only) gives the
  starting zone, refined by Nelder-Mead (``scipy.optimize.minimize``); the faulty vehicle is
  then chosen among the locomotives of the group that fits best. ``locomotive_fault`` also
  starts from the zones of a linearised work-energy balance (:func:`linear_fault_zones`), and
  ``adhesion_limit`` starts only from its global locator (:func:`linear_adhesion_zones`: the
  coefficient and both edges at once, from the cap ``mu m g`` per locomotive against each
  locomotive's effort at the recorded speed), then Nelder-Mead.

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from trainsim3d.errors import InputError
from trainsim3d.forces.traction import (adhesion_limit_n, power_limited_dynamic_brake_n,
                                        power_limited_traction_n)
from trainsim3d.units import G_MPS2
from trainsim3d.validation.compare import max_gain_interval
from trainsim3d.validation.reconcile import estimate_offset_km

if TYPE_CHECKING:  # the evaluator is above the fitters
    from trainsim3d.validation.evaluate import Evaluator


class Cause(Protocol):
    """What a fitter reads of its cause: the registry's entry
    (:class:`trainsim3d.validation.registry.Cause`, which imports this module, so the fitters
    name only the attributes they use and do not import the registry back)."""

    name: str
    parameters: tuple
    statistic: str

    def extension(self, parameters: dict): ...

OFFSET_GRID_KM = (-0.2, -0.1, 0.0, 0.1, 0.2)
ZONE_MARGIN_KM = 0.1
ADHESION_POLISH_EVALUATIONS = 30  # Nelder-Mead simulations after the locator's starts


def _starts_explain_nothing(ev: Evaluator, base, tracked: _Tracked) -> bool:
    """Early stop of a hopeless zone fit: True when no start simulated so far lowers the
    fitting-part objective of *base* itself.

    The starts of a zone fit are read off the residual of the whole record (the global
    locators, the whole-route signature, the departure onset), so a zone the record holds
    shows in them (on the synthetic zone runs the best start already takes most of the
    gain); when none of them does better than no zone at all, the Nelder-Mead polish (24 to
    30 simulations) is skipped and the candidate reported at its best start: on the sample
    (a control-log offset) both zone fits polished their way back to a zone that changes
    nothing, held-out criterion exactly the parameter penalty. A cause is named only with a
    held-out gain of at least ``diagnose.MIN_GAIN`` at the solver step, which such a
    candidate does not approach."""
    return tracked.best()[1] >= ev.objective(tuple(base), part="fit")


@dataclass(frozen=True)
class CandidateFit:
    """A cause with the parameters fitted on the fitting part, and its objectives."""

    cause: str
    parameters: dict
    fit_objective: float
    test_objective: float
    n_parameters: int
    curve: dict = field(default_factory=dict)  # {"parameter", "values", "objective"}
    simulations: int = 0
    test_jitter: float = float("nan")  # jitter mismatch on the held-out part
    statistic: str = "objective"  # what the parameters were fitted on
    fine: bool = False  # fitted and scored at the solver's own step (not the fitting step)
    test_speed_objective: float = float("nan")  # speed channel's part of test_objective


class _Tracked:
    """Objective of one cause's parameters, remembering every point evaluated."""

    def __init__(self, ev: Evaluator, base, spec: Cause, *, part: str = "fit",
                 fine: bool = False):
        self.ev, self.base, self.spec, self.part = ev, tuple(base), spec, part
        self.cause = spec.name
        self.fine = fine
        self.statistic = spec.statistic
        self.points: list[tuple[dict, float]] = []

    def with_(self, params: dict) -> tuple:
        """The base extensions plus this cause with *params*."""
        return self.base + (self.spec.extension(params),)

    def __call__(self, params: dict) -> float:
        f = self.ev.jitter if self.statistic == "jitter" else self.ev.objective
        value = f(self.with_(params), part=self.part, fine=self.fine)
        self.points.append((dict(params), value))
        return value

    def best(self) -> tuple[dict, float]:
        return min(self.points, key=lambda p: p[1])

    def curve(self, name: str) -> dict:
        pts = sorted((p[name], v) for p, v in self.points)
        return {"parameter": name, "values": [float(a) for a, _ in pts],
                "objective": [float(b) for _, b in pts]}


def _finish(ev: Evaluator, tracked: _Tracked, n_params: int, curve_name: str,
            sims_before: int) -> CandidateFit:
    params, fit_value = tracked.best()
    test_value, test_jitter = ev.scores(tracked.with_(params), part="test")
    test_speed = ev.speed_objective(tracked.with_(params), part="test")
    return CandidateFit(cause=tracked.cause, parameters=params, fit_objective=fit_value,
                        test_objective=test_value, n_parameters=n_params,
                        curve=tracked.curve(curve_name),
                        simulations=ev.simulations - sims_before, test_jitter=test_jitter,
                        statistic=tracked.statistic, test_speed_objective=test_speed)


def unobservable_fit(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    """A one-parameter cause that cannot change this run (its registry entry's
    ``observable`` says so, e.g. a brake delay with no air-brake application in the log):
    scored as *base* itself, with the parameter at the end of its fitting range nearest to
    the declared model, and no simulation beyond *base*'s (which the other fits share)."""
    (p,) = spec.parameters
    params = {p.name: float(p.fit_high)}
    before = ev.simulations
    fit_value = ev.objective(tuple(base), part="fit")
    test_value, test_jitter = ev.scores(tuple(base), part="test")
    return CandidateFit(cause=spec.name, parameters=params, fit_objective=fit_value,
                        test_objective=test_value, n_parameters=1,
                        simulations=ev.simulations - before, test_jitter=test_jitter,
                        statistic=spec.statistic,
                        test_speed_objective=ev.speed_objective(tuple(base), part="test"))


def _scalar_search(f, name: str, grid: np.ndarray, *, log: bool, xatol: float,
                   lo: float, hi: float, fixed: dict | None = None):
    fixed = fixed or {}
    to_u = math.log if log else (lambda x: x)
    from_u = math.exp if log else (lambda u: u)

    def g(u):
        return f({**fixed, name: float(from_u(u))})

    us = [to_u(x) for x in grid]
    values = [g(u) for u in us]
    j = int(np.argmin(values))
    a = us[max(j - 1, 0)]
    b = us[min(j + 1, len(us) - 1)]
    a, b = max(a, to_u(lo)), min(b, to_u(hi))
    if b > a:
        minimize_scalar(g, bounds=(a, b), method="bounded",
                        options={"xatol": xatol, "maxiter": 8})


def fit_scalar(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    """A one-parameter cause: grid over the parameter's fitting range, then Brent."""
    (p,) = spec.parameters
    lo, hi, n, log = p.fit_low, p.fit_high, p.grid_points, p.log
    before = ev.simulations
    tracked = _Tracked(ev, base, spec)
    grid = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    _scalar_search(tracked, p.name, grid, log=log, xatol=0.01 if log else 0.01 * (hi - lo),
                   lo=lo, hi=hi)
    return _finish(ev, tracked, 1, p.name, before)


DAMPING_REGRESSION_POINTS = 4  # grid points around the crossing the line is fitted to


def fit_coupler_damping(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    """Coupler damping scale from the level of force jitter, at the solver's own step.

    The slack train is chaotic, so the jitter mismatch of one simulation is a rough function
    of the damping (on a 30-min, 206-vehicle synthetic run with the damping at 0.3 of the
    declared value, the held-out mismatch was 0.012 at 0.30, 0.041 at 0.31 and 0.009 at 0.45
    against 0.064 at the declared damping), and the fitting step's own numerical dispersion
    shifts the level (there the same run scored 0.047 at the true damping against 0.049 at
    the declared one). So this fit runs at the solver step and estimates the scale from the
    *signed* level shift ``d(s)`` (record minus simulation, mean log power over the fitting
    blocks), which rises with the damping: a straight line through the grid points around
    its sign change, in ``log s``, averages the chaotic scatter of the single points, and its
    root is the estimate (the grid end nearest to ``d = 0`` when ``d`` does not change sign).
    The grid is the parameter's fitting range (registry: 0.1 to 10 on 9 log-spaced points).
    """
    before = ev.simulations + ev.fine_simulations
    tracked = _Tracked(ev, base, spec, fine=True)
    (p,) = spec.parameters
    grid = np.geomspace(p.fit_low, p.fit_high, p.grid_points)
    x = np.log(grid)
    shifts = []
    for scale in grid:
        params = {p.name: float(scale)}
        tracked(params)
        shifts.append(ev.jitter_shift(tracked.with_(params), part="fit", fine=True))
    d = np.array(shifts)
    crossings = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    if crossings.size:
        # the crossing nearest the middle of the crossings (chaos can add spurious ones)
        k = int(crossings[np.argmin(np.abs(crossings - np.median(crossings)))])
        half = DAMPING_REGRESSION_POINTS // 2
        sel = slice(max(k + 1 - half, 0), min(k + 1 + half, x.size))
        slope, intercept = np.polyfit(x[sel], d[sel], 1)
        root = -intercept / slope if slope > 0 else 0.5 * (x[k] + x[k + 1])
        estimate = float(np.exp(np.clip(root, x[0], x[-1])))
    else:
        estimate = float(grid[int(np.argmin(np.abs(d)))])
    params = {p.name: estimate}
    fit_value = tracked(params)
    extensions = tracked.with_(params)
    test_value, test_jitter = ev.scores(extensions, part="test", fine=True)
    return CandidateFit(cause=spec.name, parameters=params, fit_objective=fit_value,
                        test_objective=test_value, n_parameters=1,
                        curve=tracked.curve(p.name),
                        simulations=ev.simulations + ev.fine_simulations - before,
                        test_jitter=test_jitter, statistic="jitter", fine=True,
                        test_speed_objective=ev.speed_objective(extensions, part="test",
                                                                fine=True))


def fit_input_offset(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    before = ev.simulations
    tracked = _Tracked(ev, base, spec)
    already = sum(e.parameters["offset_km"] for e in base if e.cause == spec.name)
    try:
        estimate = estimate_offset_km(ev.run).offset_km - already
    except InputError:  # a log whose rows the record does not pass (e.g. a single row
        estimate = 0.0  # before the record starts): no speed information to reconcile
    centres = [estimate] if abs(estimate) < 1e-9 else [estimate, 0.0]
    seen = set()
    for c in centres:
        for d in OFFSET_GRID_KM:
            x = round(c + d, 6)
            if x not in seen:
                seen.add(x)
                tracked({"offset_km": x})
    best, _ = tracked.best()
    x0 = best["offset_km"]
    minimize_scalar(lambda x: tracked({"offset_km": float(x)}),
                    bounds=(x0 - 0.1, x0 + 0.1), method="bounded",
                    options={"xatol": 0.002, "maxiter": 8})
    return _finish(ev, tracked, 1, "offset_km", before)


def _route_km(ev: Evaluator) -> tuple[float, float, np.ndarray]:
    """Kilometre range the vehicles of the run cover, and each vehicle's distance (km) behind
    the lead vehicle's centre."""
    run = ev.run
    lengths = np.array([run.vehicle_types[t]["length_m"] for t in run.vehicle_type_names()])
    behind = np.concatenate([[0.0], np.cumsum(0.5 * (lengths[:-1] + lengths[1:]))]) / 1000.0
    d = run.recorded["position_m"] / 1000.0
    return float(d[0] - behind[-1] - ZONE_MARGIN_KM), float(d[-1] + ZONE_MARGIN_KM), behind


def _signature_interval(ev: Evaluator, base, extension) -> tuple[int, int, float]:
    """Interval of the record where the effect of *extension* (applied everywhere) best
    explains the residual of *base*: maximum-gain interval of the coupler-force residual
    improvement, over the fitting part (the held-out part contributes nothing)."""
    r0 = ev.residuals(base)
    r1 = ev.residuals(tuple(base) + (extension,))
    gains = []
    for name in ("coupler_A_kN", "speed_kmh"):
        g = (r0.channel(name) ** 2 - r1.channel(name) ** 2) / ev.sigma[name] ** 2
        gains.append(np.where(ev.fit_mask[:g.size], g, 0.0))
    first, last, total = max_gain_interval(gains[0])
    if total <= 0.0:  # the instrumented coupler does not see it: use the speed
        first, last, total = max_gain_interval(gains[1])
    return first, last, total


ONSET_SMOOTH_S = 30.0     # moving mean of the speed residual used to find where it departs
ONSET_SIGMAS = 4.0        # departure: the smoothed residual beyond this many noise sigmas ...
ONSET_PERSIST_S = 60.0    # ... for at least this long (slack-action transients are shorter)
FAULT_ZONE_LENGTHS_KM = (1.0, 2.5, 5.0, 10.0)


def _masked_moving_mean(values: np.ndarray, mask: np.ndarray, width: int) -> np.ndarray:
    """Moving mean over *width* samples of the masked samples only (0 where none)."""
    kernel = np.ones(max(width, 1))
    num = np.convolve(np.where(mask, values, 0.0), kernel, mode="same")
    den = np.convolve(mask.astype(float), kernel, mode="same")
    return np.where(den > 0, num / np.maximum(den, 1.0), 0.0)


def departure_index(ev: Evaluator, base) -> int | None:
    """First record sample where the simulation of *base* departs from the recorded speed:
    the moving mean (over ``ONSET_SMOOTH_S``) of the speed residual, on the fitting blocks,
    first exceeds ``ONSET_SIGMAS`` noise sigmas for ``ONSET_PERSIST_S`` on end, walked back to
    where it was below one sigma.

    A traction loss that starts late in a run shifts everything after it, so a model with the
    effect applied along the whole route explains no interval (the signature search fails);
    where the nominal model starts to depart does not depend on that.
    """
    r = ev.residuals(base).channel("speed_kmh")
    mask = ev.fit_mask[:r.size]
    mean = _masked_moving_mean(r, mask, int(round(ONSET_SMOOTH_S)))
    sigma = ev.sigma["speed_kmh"]
    above = np.abs(mean) > ONSET_SIGMAS * sigma
    persist = max(int(round(ONSET_PERSIST_S)), 1)
    run_length = 0
    i = -1
    first = -1
    for j in np.flatnonzero(mask):  # persistence counted over the fitting samples only
        if above[j]:
            first = j if run_length == 0 else first
            run_length += 1
        else:
            run_length = 0
        if run_length >= persist:
            i = int(first)
            break
    if i < 0:
        return None
    while i > 0 and abs(mean[i]) > sigma:
        i -= 1
    return i


LOCATOR_GRID_POINTS = 400  # time grid of the linear zone locator (pairs: ~80 000)
LOCATOR_CANDIDATES = 3     # starting zones it proposes per cause
LOCATOR_DISTINCT_KM = 0.3  # proposals closer than this at both edges count as one


def _speed_feedback_per_s(run, sim) -> np.ndarray:
    """Rate ``lambda(t)`` (1/s) at which a small lead-speed deficit of the whole train decays
    along the simulated trajectory *sim*: ``-(1/M) dF/dv`` of the forces that depend on the
    speed, i.e. the Davis ``cv`` terms, the aerodynamic drag as the package declares it, and
    the locomotives in their power-limited range (``F = n/N P / v``: ``dF/dv = -F/v``, for
    traction and dynamic brake alike; constant below the corner speed)."""
    names = run.vehicle_type_names()
    types = [run.vehicle_types[name] for name in names]
    masses = np.array([vt["mass_kg"] for vt in types])
    total = float(masses.sum())
    v = np.maximum(np.asarray(sim.speed_kmh, float) / 3.6, 1.0)
    rate = np.full(v.size, float(sum(vt["davis_cv_Ns_per_m_kg"] * m
                                     for vt, m in zip(types, masses))))
    if run.aerodynamic == "lead_vehicle_total_mass":
        rate += 2.0 * types[0]["davis_ca_Ns2_per_m2_kg"] * total * v
    elif run.aerodynamic == "per_vehicle":
        rate += 2.0 * float(sum(vt["davis_ca_Ns2_per_m2_kg"] * m
                                for vt, m in zip(types, masses))) * v
    for col, i in enumerate(_locomotives(run)):
        vt = types[i]
        force = sim.locomotive_force_n[:, col]
        corner_trac = vt["max_traction_power_W"] / max(vt["max_traction_N"], 1.0)
        corner_db = vt["max_dynamic_brake_power_W"] / max(vt["max_dynamic_brake_N"], 1.0)
        limited = np.where(force > 0.0, v > corner_trac, v > corner_db)
        rate += np.where(limited, force / v, 0.0)
    return rate / total


def linear_fault_zones(ev: Evaluator, base=(), *, candidates: int = LOCATOR_CANDIDATES) -> list:
    """Fault zones proposed by a linearised model of the speed deficit, best first:
    ``[(sse_reduction, vehicle, from_km, to_km), ...]``.

    Worked in the position domain, where the controls (set by kilometre point) and the
    gradients of the faulty and the nominal train line up: at the lead vehicle's kilometre
    point s the record's kinetic energy per unit mass ``e = v^2 / 2`` departs from the
    simulation of *base* by ``de(s)``. A locomotive that gives no force while it is in
    ``[a, b]`` removes the work of its force ``F_j`` (traction minus dynamic brake in the
    simulation) there; linearised about the simulation (work-energy balance of the rigid
    train, ``d(de)/ds = -F_j 1[a <= s_j <= b] / M - mu(s) de`` with the speed feedback
    ``mu = lambda / v`` of :func:`_speed_feedback_per_s`) and with ``u = exp(-integral mu)``
    and ``G = integral (-F_j / M) / u ds``: ``de = u (G(min(s, s_b)) - G(s_a))`` beyond
    ``s_a``. The smoothed residual ``de`` of the fitting blocks is compared with that for
    every pair ``s_a < s_b`` on a grid; with prefix sums each pair costs O(1), so the search
    is global. It exists because the full model's objective has separate minima where a zone
    edge sits in a dynamic-brake phase (losing the brake speeds the train up, losing traction
    slows it): measured on a 206-vehicle run, a fault over 15.0-18.0 km was polished to
    16.39-18.01 km (objective 20.8 against 4.9 at the truth) from the other starts.
    """
    sim = ev.simulate(base)
    if sim.locomotive_force_n is None or sim.locomotive_force_n.shape[1] == 0:
        return []
    run = ev.run
    n = sim.time_s.size
    s_km = np.maximum.accumulate(np.asarray(run.recorded["position_m"][:n] / 1000.0, float))
    sim_km = np.maximum.accumulate(np.asarray(sim.distance_km, float))
    if not s_km[-1] > s_km[0] or not sim_km[-1] > sim_km[0]:
        return []
    v_rec = np.asarray(run.recorded["speed_mps"][:n], float)
    v_sim = np.interp(s_km, sim_km, sim.speed_kmh) / 3.6
    mask = ev.fit_mask[:n] & (s_km <= sim_km[-1])
    interval = float(np.median(np.diff(sim.time_s))) if n > 1 else 1.0
    r = _masked_moving_mean(0.5 * (v_rec ** 2 - v_sim ** 2), mask,
                            int(round(ONSET_SMOOTH_S / interval)))
    w = mask.astype(float)
    total_mass = float(sum(run.vehicle_types[name]["mass_kg"]
                           for name in run.vehicle_type_names()))
    ds_m = np.diff(s_km, prepend=s_km[0]) * 1000.0
    mu = np.interp(s_km, sim_km, _speed_feedback_per_s(run, sim)) / np.maximum(v_sim, 1.0)
    u = np.exp(-np.minimum(np.cumsum(mu * ds_m), 600.0))
    grid = np.unique(np.linspace(0, n - 1, min(LOCATOR_GRID_POINTS, n)).astype(int))
    ia, ib = np.meshgrid(grid, grid, indexing="ij")
    valid = ib > ia

    def prefix(x):
        return np.concatenate([[0.0], np.cumsum(x)])

    p_wrr, p_wru, p_wuu = prefix(w * r * r), prefix(w * r * u), prefix(w * u * u)
    sse0 = p_wrr[-1]
    found = []
    for col, vehicle in enumerate(i + 1 for i in _locomotives(run)):
        force = np.interp(s_km, sim_km, sim.locomotive_force_n[:, col])
        behind_km = float(np.median(sim.distance_km - sim.locomotive_km[:, col]))
        g = np.cumsum(-force * ds_m / total_mass / u)
        q = r - u * g
        p_wqq, p_wuq = prefix(w * q * q), prefix(w * u * q)
        ga, gb = g[ia], g[ib]
        inside = (p_wqq[ib + 1] - p_wqq[ia] + 2.0 * ga * (p_wuq[ib + 1] - p_wuq[ia])
                  + ga * ga * (p_wuu[ib + 1] - p_wuu[ia]))
        d = gb - ga
        after = (p_wrr[-1] - p_wrr[ib + 1] - 2.0 * d * (p_wru[-1] - p_wru[ib + 1])
                 + d * d * (p_wuu[-1] - p_wuu[ib + 1]))
        sse = np.where(valid, p_wrr[ia] + inside + after, np.inf)
        for flat in np.argsort(sse, axis=None)[: 50 * candidates]:
            i, j = np.unravel_index(flat, sse.shape)
            found.append((float(sse0 - sse[i, j]), vehicle, float(s_km[ia[i, j]] - behind_km),
                          float(s_km[ib[i, j]] - behind_km)))
    found.sort(key=lambda z: -z[0])
    chosen: list = []
    for z in found:
        if z[0] <= 0.0:
            break
        if any(abs(z[2] - y[2]) < LOCATOR_DISTINCT_KM and abs(z[3] - y[3]) < LOCATOR_DISTINCT_KM
               for y in chosen):
            continue
        chosen.append(z)
        if len(chosen) >= candidates:
            break
    return chosen


ADHESION_MU_GRID = 28        # coefficients the adhesion locator tries (log-spaced)
ADHESION_MU_LOW = 0.02       # lowest coefficient it tries (ice; the registry allows 0.005)
ADHESION_EDGE_STEP_KM = 0.1  # grid of zone edges of the adhesion locator
ADHESION_ROWS = 400          # record samples it uses (every k-th: the residual is smoothed)
ADHESION_SPEED_SMOOTH_S = 10.0  # moving mean of the recorded speed the efforts are taken at


def _full_notch_effort_n(vt: dict, speed_mps: np.ndarray, braking: np.ndarray) -> np.ndarray:
    """Effort (N, >= 0) of a locomotive type at full notch and *speed_mps*: the traction law
    where not *braking*, the dynamic-brake law (with its fade) where it is, both the laws of
    :mod:`trainsim3d.forces.traction` (the declared model's ``power_limited`` law)."""
    out = np.empty(speed_mps.size)
    for k, (v, b) in enumerate(zip(speed_mps, braking)):
        if b:
            out[k] = power_limited_dynamic_brake_n(float(v), 1.0, vt["max_dynamic_brake_N"],
                                                   vt["max_dynamic_brake_power_W"])
        else:
            out[k] = power_limited_traction_n(float(v), 1.0, vt["max_traction_N"],
                                              vt["max_traction_power_W"])
    return out


def linear_adhesion_zones(ev: Evaluator, base=(), *,
                          candidates: int = LOCATOR_CANDIDATES) -> list:
    """Adhesion zones proposed by the work-energy balance of the train, best first:
    ``[(sse_reduction, adhesion_coefficient, from_km, to_km), ...]``; a global search over
    the coefficient and both zone edges, with no simulation beyond the one of *base*.

    Worked in the position domain like :func:`linear_fault_zones`: at the lead vehicle's
    kilometre point ``s`` the record's kinetic energy per unit mass ``e = v^2 / 2`` departs
    from the simulation's by ``de(s)``, and for the (rigid) train of mass ``M``
    ``d(de)/ds = K(s) / M - sum_j dF_j(s) 1[a <= s - beta_j <= b] / M``.
    ``K = sum_j (F_j(v_rec) - F_j(v_sim)) - (R(v_rec) - R(v_sim))`` is the change of the
    speed-dependent forces between the simulated and the recorded speed (every locomotive's
    effort at the notch it runs in the simulation, the Davis ``cv`` and aerodynamic terms),
    known from the record itself; ``beta_j`` is locomotive ``j``'s distance behind the lead.
    A cap does not depend on the speed: inside the zone the locomotive gives
    ``min(F_j(v_rec), mu m_j g)`` (:func:`~trainsim3d.forces.traction.adhesion_limit_n`, for
    traction and dynamic brake alike, as in the 1-D kernel), so the force it loses is
    ``dF_j = max(|F_j(v_rec)| - mu m_j g, 0)``, evaluated at the *recorded* speed: a
    linearisation about the simulation (as the fault locator makes) would keep the capped
    locomotive's power-curve feedback, which the cap removes. The effort at the recorded
    speed is the simulated one scaled by the full-notch envelope's ratio (the notch is
    linear in the law).

    With ``g_j(s) = integral dF_j / M ds``, locomotive ``j`` removes ``P_j(s, a + beta_j) -
    P_j(s, b + beta_j)`` from ``y(s) = de(s) - integral K / M ds``, where ``P_j(s, X) =
    (g_j(s) - g_j(X)) 1[s >= X]``. On a grid of edges ``z_k`` the columns ``Q_k = sum_j
    P_j(., z_k + beta_j)`` make every zone's prediction ``Q_b - Q_a``; the squared error of
    every pair ``a < b`` then follows from one Gram matrix ``Q^T W Q`` per coefficient (the
    fitting blocks weighted 1, the held-out blocks 0). The best pair of each coefficient on a
    log grid is kept; proposals closer than ``LOCATOR_DISTINCT_KM`` at both edges and within
    15 % in the coefficient count as one.

    References
    ----------
    CHOU_XIA_2007
    """
    sim = ev.simulate(base)
    run = ev.run
    locos = _locomotives(run)
    if sim.locomotive_force_n is None or not locos:
        return []
    names = run.vehicle_type_names()
    types = [run.vehicle_types[name] for name in names]
    n = sim.time_s.size
    s_km = np.maximum.accumulate(np.asarray(run.recorded["position_m"][:n] / 1000.0, float))
    sim_km = np.maximum.accumulate(np.asarray(sim.distance_km, float))
    if not s_km[-1] > s_km[0] or not sim_km[-1] > sim_km[0]:
        return []
    interval = float(np.median(np.diff(sim.time_s))) if n > 1 else 1.0
    everywhere = np.ones(n, dtype=bool)
    v_rec = _masked_moving_mean(np.asarray(run.recorded["speed_mps"][:n], float), everywhere,
                                int(round(ADHESION_SPEED_SMOOTH_S / interval)) | 1)
    v_rec = np.maximum(v_rec, 0.0)
    v_sim = np.interp(s_km, sim_km, sim.speed_kmh) / 3.6
    inside = ev.fit_mask[:n] & (s_km <= sim_km[-1])
    r = _masked_moving_mean(0.5 * (np.asarray(run.recorded["speed_mps"][:n], float) ** 2
                                   - v_sim ** 2), inside, int(round(ONSET_SMOOTH_S / interval)))
    masses = np.array([vt["mass_kg"] for vt in types])
    total_mass = float(masses.sum())
    ds_m = np.diff(s_km, prepend=s_km[0]) * 1000.0
    # K: speed-dependent forces at the recorded speed minus at the simulated one
    b_total = float(sum(vt["davis_cv_Ns_per_m_kg"] * m for vt, m in zip(types, masses)))
    if run.aerodynamic == "lead_vehicle_total_mass":
        c_total = types[0]["davis_ca_Ns2_per_m2_kg"] * total_mass
    elif run.aerodynamic == "per_vehicle":
        c_total = float(sum(vt["davis_ca_Ns2_per_m2_kg"] * m for vt, m in zip(types, masses)))
    else:
        c_total = 0.0
    known = -(b_total * (v_rec - v_sim) + c_total * (v_rec ** 2 - v_sim ** 2))
    effort_rec, betas = [], []
    for col, i in enumerate(locos):
        force = np.interp(s_km, sim_km, sim.locomotive_force_n[:, col])
        braking = force < 0.0
        at_sim = _full_notch_effort_n(types[i], v_sim, braking)
        at_rec = _full_notch_effort_n(types[i], v_rec, braking)
        ratio = np.where(at_sim > 0.0, at_rec / np.maximum(at_sim, 1e-9), 1.0)
        f_rec = force * ratio
        known += f_rec - force
        effort_rec.append(np.abs(f_rec))
        betas.append(float(np.median(sim.distance_km - sim.locomotive_km[:, col])))
    y = r - np.cumsum(known * ds_m) / total_mass
    lo_km, hi_km, _ = _route_km(ev)
    edges = np.arange(lo_km, hi_km + 1e-9, ADHESION_EDGE_STEP_KM)
    rows = np.unique(np.linspace(0, n - 1, min(ADHESION_ROWS, n)).astype(int))
    sw = np.sqrt(inside[rows].astype(float))
    yw = sw * y[rows]
    yy = float(yw @ yw)
    if not yy > 0.0:
        return []
    mu_full = max(max(vt["max_traction_N"], vt["max_dynamic_brake_N"])
                  / adhesion_limit_n(vt["mass_kg"], 1.0) for vt in (types[i] for i in locos))
    found = []
    pair = edges[None, :] > edges[:, None]  # [a, b] with a < b
    for mu in np.geomspace(ADHESION_MU_LOW, mu_full, ADHESION_MU_GRID):
        q = np.zeros((rows.size, edges.size))
        for col, i in enumerate(locos):
            lost = np.maximum(effort_rec[col] - adhesion_limit_n(masses[i], mu), 0.0)
            g = np.cumsum(lost * ds_m) / total_mass
            enter = edges + betas[col]  # lead position where the locomotive reaches an edge
            g_at = np.interp(enter, s_km, g)
            q += np.where(s_km[rows, None] >= enter[None, :], g[rows, None] - g_at[None, :],
                          0.0)
        v = sw[:, None] * q
        gram = v.T @ v
        c = yw @ v
        diag = np.diag(gram)
        # y predicted as Q_b - Q_a: sse = |y - Q_b + Q_a|^2
        sse = (yy + 2.0 * c[:, None] - 2.0 * c[None, :] + diag[:, None] + diag[None, :]
               - 2.0 * gram)
        sse = np.where(pair, sse, np.inf)
        for flat in np.argsort(sse, axis=None)[: 10 * candidates]:
            ia, ib = np.unravel_index(flat, sse.shape)
            found.append((float(yy - sse[ia, ib]), float(mu), float(edges[ia]),
                          float(edges[ib])))
    found.sort(key=lambda z: -z[0])
    chosen: list = []
    for z in found:
        if z[0] <= 0.0:
            break
        if any(abs(z[2] - w[2]) < LOCATOR_DISTINCT_KM and abs(z[3] - w[3]) < LOCATOR_DISTINCT_KM
               and abs(math.log(z[1] / w[1])) < 0.15 for w in chosen):
            continue
        chosen.append(z)
        if len(chosen) >= candidates:
            break
    return chosen


def _nelder_mead(f, x0, steps, *, maxfev: int):
    x0 = np.asarray(x0, float)
    simplex = [x0] + [x0 + np.eye(len(x0))[i] * steps[i] for i in range(len(x0))]
    minimize(f, x0, method="Nelder-Mead",
             options={"initial_simplex": np.array(simplex), "maxfev": maxfev,
                      "xatol": 0.005, "fatol": 1e-4})


def _locomotives(run) -> list[int]:
    """0-based indices of the locomotives, front to rear."""
    return [i for i, t in enumerate(run.vehicle_type_names())
            if run.vehicle_types[t]["kind"] == "locomotive"]


def fit_locomotive_fault(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    run = ev.run
    before = ev.simulations
    tracked = _Tracked(ev, base, spec)
    lo_km, hi_km, behind = _route_km(ev)
    groups = run.traction_groups()
    locos = [i + 1 for i in _locomotives(run)]
    by_group: dict[int, list[int]] = {}
    for v in locos:
        by_group.setdefault(groups[v - 1], []).append(v)
    d = run.recorded["position_m"] / 1000.0
    starts = []
    for group, members in sorted(by_group.items()):
        rep = members[0]
        whole = {"vehicle": rep, "from_km": lo_km, "to_km": hi_km}
        tracked(whole)
        first, last, total = _signature_interval(ev, base, spec.extension(whole))
        starts.append((total, group, rep, float(d[first] - behind[rep - 1]),
                       float(d[last] - behind[rep - 1])))
    starts.sort(reverse=True)
    _, group, rep, a0, b0 = starts[0]

    def f_zone(x, vehicle=rep):
        a, b = sorted((float(np.clip(x[0], lo_km, hi_km)), float(np.clip(x[1], lo_km, hi_km))))
        return tracked({"vehicle": vehicle, "from_km": round(a, 4), "to_km": round(b, 4)})

    f_zone((a0, b0))
    # second start: where the nominal model departs from the record, for each group's
    # representative and a few zone lengths (the signature search misses late zones)
    onset = departure_index(ev, base)
    if onset is not None:
        for members in by_group.values():
            start = float(d[onset] - behind[members[0] - 1])
            for length in FAULT_ZONE_LENGTHS_KM:
                f_zone((start, start + length), vehicle=members[0])
    # third start: the zones a linear model of the speed deficit proposes (global search)
    for _, vehicle, a, b in linear_fault_zones(ev, base):
        f_zone((a, b), vehicle=vehicle)
    if _starts_explain_nothing(ev, base, tracked):
        return _finish(ev, tracked, 3, "from_km", before)
    best, _ = tracked.best()
    rep = best["vehicle"]
    group = groups[rep - 1]
    _nelder_mead(lambda x: f_zone(x, vehicle=rep), (best["from_km"], best["to_km"]),
                 (0.3, 0.3), maxfev=24)
    best, _ = tracked.best()
    for v in by_group[group]:
        if v != best["vehicle"]:
            tracked({**best, "vehicle": v})
    return _finish(ev, tracked, 3, "from_km", before)


def fit_adhesion_limit(ev: Evaluator, base, spec: Cause) -> CandidateFit:
    """The adhesion cap: starting zones and coefficients from the global locator
    (:func:`linear_adhesion_zones`), each simulated, then Nelder-Mead on
    ``(log mu, from_km, to_km)`` from the best.

    Without the locator the fit scanned zone ends and coefficients from where a whole-route
    cap best explained the residual (about 120 simulations), and on a climb it could settle in
    a needle minimum near a stall or on a short zone with too low a coefficient; the locator's
    proposals come from the whole record at once. Where it proposes nothing (no locomotive
    effort above any cap), the whole-route signature gives the start."""
    run = ev.run
    before = ev.simulations
    tracked = _Tracked(ev, base, spec)
    lo_km, hi_km, behind = _route_km(ev)
    locos = _locomotives(run)

    def f_zone(x):
        a, b = sorted((float(np.clip(x[1], lo_km, hi_km)), float(np.clip(x[2], lo_km, hi_km))))
        mu = float(np.clip(math.exp(x[0]), 0.01, 2.0))
        return tracked({"adhesion_coefficient": round(mu, 5), "from_km": round(a, 4),
                        "to_km": round(b, 4)})

    proposals = linear_adhesion_zones(ev, base)
    for _, mu, a, b in proposals:
        f_zone((math.log(mu), a, b))
    if not proposals:
        names = run.vehicle_type_names()
        mu_full = min(max(run.vehicle_types[names[i]]["max_traction_N"],
                          run.vehicle_types[names[i]]["max_dynamic_brake_N"])
                      / (run.vehicle_types[names[i]]["mass_kg"] * G_MPS2) for i in locos)
        d = run.recorded["position_m"] / 1000.0
        whole = {"adhesion_coefficient": round(0.35 * mu_full, 4), "from_km": lo_km,
                 "to_km": hi_km}
        tracked(whole)
        first, last, _ = _signature_interval(ev, base, spec.extension(whole))
        a0, b0 = float(d[first]), float(d[last] - behind[locos[-1]])
        f_zone((math.log(whole["adhesion_coefficient"]), a0, max(b0, a0 + 0.2)))
    if _starts_explain_nothing(ev, base, tracked):
        return _finish(ev, tracked, 3, "adhesion_coefficient", before)
    best = tracked.best()[0]
    _nelder_mead(f_zone, (math.log(best["adhesion_coefficient"]), best["from_km"],
                          best["to_km"]), (0.1, 0.15, 0.15), maxfev=ADHESION_POLISH_EVALUATIONS)
    return _finish(ev, tracked, 3, "adhesion_coefficient", before)


REFINE_DIPS = 2  # further local minima of a one-parameter fit's curve scored at the solver step


def _best_dip_start(fit: CandidateFit, tracked, unpack, name: str, log: bool, u0: float
                    ) -> float:
    """Start of a one-parameter polish: of the fitted value and the next ``REFINE_DIPS``
    lowest local minima of the fitting-step curve (``fit.curve``), the one best at the
    solver's step. The fitting-step objective of a slack train is jagged (its chaotic
    realisation changes with the parameter), so its lowest dip can lie a factor 2 from the
    one the solver step confirms; measured on a brake-delay record of 142 m/s: fitting-step
    dips at 128, 160 and 252 m/s of about equal depth, solver-step objective 2.7 at 142 m/s
    against 5.5 at 252 m/s."""
    values = list(fit.curve.get("values", ()))
    objective = list(fit.curve.get("objective", ()))
    if fit.curve.get("parameter") != name or len(values) < 3:
        return u0
    dips = [k for k in range(len(values))
            if (k == 0 or objective[k] <= objective[k - 1])
            and (k == len(values) - 1 or objective[k] <= objective[k + 1])]
    dips = sorted(dips, key=lambda k: objective[k])
    start, best = u0, tracked.points[-1][1]
    for k in dips[1:1 + REFINE_DIPS]:
        u = math.log(values[k]) if log else values[k]
        value = tracked(unpack([u]))
        if value < best:
            start, best = u, value
    return start


def refine(fit: CandidateFit, ev: Evaluator, base=(), *, spec: Cause, part: str = "all",
           maxfev: int = 10, fine: bool = True) -> dict:
    """Polish a fit's continuous parameters on another part of the record (Nelder-Mead from
    the fitted values, at the solver's own step unless ``fine=False``; a discrete vehicle
    number stays). *spec* is the cause's registry entry: parameters it marks ``log`` are
    polished in ``log(value)``. Returns the best parameters seen, the fitted ones included."""
    tracked = _Tracked(ev, base, spec, part=part, fine=fine)
    names = [p.name for p in spec.parameters if not p.integer]
    fixed = {k: v for k, v in fit.parameters.items() if k not in names}
    positive = {p.name for p in spec.parameters if p.log}

    def unpack(x):
        p = dict(fixed)
        for n, u in zip(names, x):
            p[n] = float(math.exp(u)) if n in positive else float(u)
        if "from_km" in p and p["from_km"] > p["to_km"]:
            p["from_km"], p["to_km"] = p["to_km"], p["from_km"]
        return p

    x0 = [math.log(fit.parameters[n]) if n in positive else fit.parameters[n] for n in names]
    tracked(unpack(x0))
    if len(names) == 1:
        x0 = [_best_dip_start(fit, tracked, unpack, names[0], names[0] in positive, x0[0])]
        # the fitting step's bias can be a good part of the parameter: search a bracket
        # (+-15 % of a scale, +-50 m of an offset) rather than a small simplex
        half = 0.15 if names[0] in positive else 0.05
        minimize_scalar(lambda u: tracked(unpack([u])), bounds=(x0[0] - half, x0[0] + half),
                        method="bounded", options={"xatol": 0.004, "maxiter": maxfev})
    else:
        steps = [0.05 if n in positive else 0.1 for n in names]
        _nelder_mead(lambda x: tracked(unpack(x)), x0, steps, maxfev=maxfev)
    return tracked.best()[0]
