"""Diagnosis of a measured run: which cause explains where the simulation departs.

Procedure (each step a plain function of the run and the candidates):

1. Nominal simulation (the declared model) against the record; noise levels of the record
   are estimated from the record itself (:func:`reconcile.noise_sigma`).
2. Every candidate cause is fitted on the *fitting part* of the record (alternate blocks,
   :func:`reconcile.split_blocks`) and scored on the *held-out part* with two statistics:
   the noise-normalised mean squared residual ``J`` of speed and instrumented coupler force
   (:func:`compare.normalised_mse`), and the *jitter mismatch* ``Q`` of the coupler force
   (:meth:`Evaluator.jitter`: per block, the squared log ratio of the record's and the
   simulation's power of force minus its 5 s moving average, the record's noise power
   accounted for). The declared slack train is chaotic: single force samples move by ~100 kN
   on a 1e-9 m/s change of the start speed, so ``J`` has a floor in slack-action transients
   that no parameter removes, while the jitter level per block converges. Causes that act on
   the train's mean motion (offset, resistance, mass, fault, brake delay, adhesion) are fitted
   on ``J``; ``coupler_damping``, whose signature is the level of jitter (Chou & Xia 2007,
   section 3.6), is fitted from the signed jitter level and scored on ``Q``, both at the
   solver's own step (``causes.fit_coupler_damping``; the registry entry's ``statistic``).
3. Ranking criterion (lower is better): ``log(S_test / S_test_nominal) + PARAM_PENALTY * k``
   with ``k`` the candidate's number of parameters and ``S`` the statistic that carries the
   cause's signature and that it was fitted on (``J`` for the mean-motion causes, ``Q`` for
   ``coupler_damping``); ``none`` scores 0. Both are held-out mismatches whose ratio to the
   nominal model's is 1 for a cause that explains nothing and tends to the record's floor
   (noise, resp. chaotic scatter of the block levels) for the true one, so their log ratios
   compare. A jitter cause must not spoil the mean motion: if it raises the speed part of the
   held-out ``J`` by more than ``1 / (1 - MIN_GAIN)`` it scores no gain. The held-out gain is
   ``1 - S_test / S_test_nominal``. The best
   ``CONFIRM_TOP`` candidates that improve the held-out part at the fitting step are scored
   again at the solver's own step (the coarse fitting step has its own error in slack-action
   transients, and its own chaotic realisation), and a cause is named only if it has a
   negative criterion there and its held-out gain is at least ``MIN_GAIN`` (a fitted effect
   that only follows the noise (or the chaos) of the fitting part does not carry over to the
   held-out part; the margin also absorbs model error shared by every candidate, e.g.
   integration differences in slack-action transients). Otherwise the diagnosis is ``none``.
   The runner-up is confirmed too unless the fitting step already puts it more than
   ``CONFIRM_MARGIN`` plus ``AMBIGUITY_SIGMAS`` standard deviations of the margin behind.
   A cause that cannot change the run at all (the registry entry's ``observable``: a brake
   delay without an air-brake application in the log) is scored as the nominal model, without
   simulations.
4. Confounded causes (:mod:`trainsim3d.validation.confounded`): the margin of the runner-up
   (its criterion minus the best's, at the solver step when both were confirmed) is given with
   its standard deviation from the held-out blocks (batch means of the paired per-block
   residuals). When both pass and the margin is below ``AMBIGUITY_SIGMAS`` standard
   deviations, the diagnosis is *ambiguous*: both causes are listed with their parameters,
   the evidence that would separate them is named (the coupler and the locomotive where the
   two explanations differ most, the speeds run in a zone), and the extended model shown is
   the better-ranked one's.
5. The chosen cause's parameters are polished on the whole record (not those fitted at the
   solver step already: :func:`_confirm`); the runners-up are fitted on top of the cause as
   confirmed, side by side with that polish, to tell whether a residual remains that a
   second cause explains.
6. Baseline and extended simulations at the solver's own step give the reported errors and
   the gain over the whole record, ``gain_pct = 100 (1 - sqrt(S_ext / S_base))`` with the
   chosen cause's statistic (the reduction of the RMS error; ``pointwise_gain_pct`` and
   ``jitter_gain_pct`` give both).

References
----------
CHOU_XIA_2007
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

from trainsim3d.errors import InputError, closest_name
from trainsim3d.validation.causes import CandidateFit, refine
from trainsim3d.validation.compare import (by_position, concentration, error_summary,
                                           normalised_mse, residuals)
from trainsim3d.validation.confounded import (AMBIGUITY_SIGMAS, ranking_margin,
                                              separating_evidence)
from trainsim3d.validation.evaluate import Evaluator
from trainsim3d.validation.package import MeasuredRun
from trainsim3d.validation.reconcile import estimate_offset_km
from trainsim3d.validation.registry import (CAUSES, DIAGNOSABLE, Extension, describe,
                                            fit_candidate)
from trainsim3d.validation.replay import ReplayResult

DEFAULT_CANDIDATES = DIAGNOSABLE
PARAM_PENALTY = 0.02  # log-units of held-out J per fitted parameter (2 % per parameter)
MIN_GAIN = 0.25  # held-out J must drop by at least this fraction to name a cause
RESIDUAL_RUNNERS_UP = 2  # second-stage candidates fitted on top of the chosen cause
RESIDUAL_NOISE_FACTOR = 3.0  # extended RMSE above this many noise sigmas: a residual remains
POLISH_EVALUATIONS = (6, 12)  # solver-step simulations polishing 1 / several parameters
CONFIRM_TOP = 2  # best candidates polished and re-scored at the solver's own step
# a runner-up more than this (plus AMBIGUITY_SIGMAS of the margin's standard deviation) behind
# the best at the fitting step is not confirmed at the solver step: the fitting step moves a
# candidate's criterion by less than 0.1 in the runs measured (0.003 to 0.045 for the zone
# causes on 206-vehicle runs), so such a margin does not reverse
CONFIRM_MARGIN = 1.0
MARGIN_METHOD = ("standard deviation of the held-out log margin from the paired per-block "
                 "differences of the normalised squared residual (held-out blocks as the "
                 "independent samples)")

@dataclass(frozen=True)
class RankedCandidate:
    fit: CandidateFit
    test_gain: float  # 1 - (J_test / J_test_nominal) (Q_test / Q_test_nominal)
    criterion: float

    def as_dict(self) -> dict:
        return {"cause": self.fit.cause, "parameters": _clean(self.fit.parameters),
                "n_parameters": self.fit.n_parameters,
                "fit_objective": self.fit.fit_objective,
                "test_objective": self.fit.test_objective,
                "test_jitter": self.fit.test_jitter, "fitted_on": self.fit.statistic,
                "test_gain_pct": 100.0 * self.test_gain, "criterion": self.criterion,
                "simulations": self.fit.simulations}


@dataclass(frozen=True)
class Diagnosis:
    run_name: str
    cause: str
    parameters: dict
    explanation: str
    baseline: dict  # error_summary of the nominal model (solver step)
    extended: dict  # error_summary of the extended model
    gain_pct: float  # reduction of the RMS error of the cause's statistic, whole record
    candidates: tuple  # RankedCandidate, best first
    nominal_test_objective: float
    noise_sigma: dict
    offset_estimate_km: float
    residual_remains: bool
    residual_notes: tuple
    second_stage: tuple  # RankedCandidate fitted on top of the chosen cause
    baseline_sim: ReplayResult = field(repr=False, default=None)
    extended_sim: ReplayResult = field(repr=False, default=None)
    concentration: tuple = ()
    by_position: dict = field(default_factory=dict)
    confirmed: dict = field(default_factory=dict)  # cause -> solver-step polish and score
    simulations: int = 0  # all simulations, fitting step and solver step
    fine_simulations: int = 0  # of which at the solver's own step
    wall_s: float = 0.0
    pointwise_gain_pct: float = 0.0  # 100 (1 - sqrt(J_ext / J_base)), whole record
    jitter_gain_pct: float = 0.0  # 100 (1 - sqrt(Q_ext / Q_base)), whole record
    # the runner-up at the solver step: its margin (criterion difference) and the margin's
    # standard deviation (confounded.ranking_margin), and whether the two are confounded
    runner_up: str = ""
    ranking_margin: float = float("nan")
    margin_sigma: float = float("nan")
    margin_step: str = "solver"  # where the margin was measured ("solver" or "fitting" step)
    ambiguous: bool = False
    confounded: tuple = ()  # ({"cause", "parameters", "explanation", ...}, ...) when ambiguous
    separating_evidence: tuple = ()  # ({"kind", "text", ...}, ...) when ambiguous
    # per (step "fit" or "fine", what was simulated): [simulations, of which restarted from a
    # saved nominal state, CPU s, record seconds simulated] (Evaluator.log, workers included)
    simulation_log: dict = field(default_factory=dict)

    @property
    def extensions(self) -> tuple:
        return () if self.cause == "none" else (Extension(self.cause, dict(self.parameters)),)

    def as_dict(self) -> dict:
        keep = ("speed_rmse_kmh", "coupler_A_rmse_kN")
        return {
            "run": self.run_name, "cause": self.cause, "parameters": _clean(self.parameters),
            "explanation": self.explanation,
            "baseline": {k: self.baseline[k] for k in keep},
            "extended": {k: self.extended[k] for k in keep},
            "gain_pct": self.gain_pct,
            "pointwise_gain_pct": self.pointwise_gain_pct,
            "jitter_gain_pct": self.jitter_gain_pct,
            "speed_gain_pct": _pct(self.baseline["speed_rmse_kmh"],
                                   self.extended["speed_rmse_kmh"]),
            "coupler_A_gain_pct": _pct(self.baseline["coupler_A_rmse_kN"],
                                       self.extended["coupler_A_rmse_kN"]),
            "baseline_peaks": {k: self.baseline[k] for k in self.baseline if k not in keep},
            "extended_peaks": {k: self.extended[k] for k in self.extended if k not in keep},
            "candidates": [c.as_dict() for c in self.candidates],
            "nominal_test_objective": self.nominal_test_objective,
            "residual_remains": self.residual_remains,
            "residual_notes": list(self.residual_notes),
            "second_stage": [c.as_dict() for c in self.second_stage],
            "confirmed_at_solver_step": self.confirmed,
            "noise_sigma": self.noise_sigma, "offset_estimate_km": self.offset_estimate_km,
            "baseline_concentration": list(self.concentration),
            "simulations": self.simulations,
            "solver_step_simulations": self.fine_simulations, "wall_s": self.wall_s,
            "criterion": {"param_penalty": PARAM_PENALTY, "min_gain": MIN_GAIN,
                          "held_out": "alternate blocks of the record",
                          "ambiguity_sigmas": AMBIGUITY_SIGMAS},
            "ambiguous": self.ambiguous,
            "ranking": {"runner_up": self.runner_up, "margin": _num(self.ranking_margin),
                        "margin_sigma": _num(self.margin_sigma), "step": self.margin_step,
                        "uncertainty": MARGIN_METHOD},
            "confounded_causes": list(self.confounded),
            "separating_evidence": list(self.separating_evidence),
            "simulations_by_kind": [
                {"step": step, "simulated": what, "simulations": int(v[0]),
                 "restarted": int(v[1]), "cpu_s": float(v[2]),
                 "record_s_simulated": float(v[3])}
                for (step, what), v in sorted(self.simulation_log.items())],
        }


def _clean(parameters: dict) -> dict:
    return {k: (int(v) if k == "vehicle" else float(v)) for k, v in parameters.items()}


def _num(x: float):
    return float(x) if math.isfinite(x) else None


def _pct(before: float, after: float) -> float:
    return 100.0 * (1.0 - after / before) if before > 0 else 0.0


def log_ratio(objective: float, jitter: float, nominal: tuple, *,
              statistic: str = "objective", speed_objective: float = float("nan")) -> float:
    """Held-out log mismatch ratio of a candidate (see the module docstring): ``log(J/J_n)``
    for a cause fitted on the pointwise objective, ``log(Q/Q_n)`` for a jitter cause (no
    gain if it raises the speed part of ``J`` by more than ``1 / (1 - MIN_GAIN)``).

    ``nominal`` is ``(J, Q[, J_speed])`` of the nominal model. The check on a jitter cause
    uses the speed only when both speed parts are given: a cause that restores the record's
    jitter also restores its share of unmatched slack action, so the pointwise force error
    rises at the truth (up to twice, two chaotic realisations of the same jitter against
    one), while the speed, the mean motion, must not suffer."""
    j_ref, q_ref, s_ref = (tuple(nominal) + (float("nan"), float("nan")))[:3]
    lj = math.log(max(objective / j_ref, 1e-12)) if j_ref > 0 else 0.0
    if statistic != "jitter":
        return lj
    if not (q_ref > 0 and math.isfinite(jitter)):
        return 0.0
    lq = math.log(max(jitter / q_ref, 1e-12))
    spoil = lj
    if math.isfinite(speed_objective) and s_ref > 0:
        spoil = math.log(max(speed_objective / s_ref, 1e-12))
    return max(lq, 0.0) if spoil > -math.log(1.0 - MIN_GAIN) else lq


def rank(fits, nominal_test, fine_nominal_test=None) -> list[RankedCandidate]:
    """Candidates ordered by the penalised held-out criterion (best first).

    ``nominal_test`` is ``(J_test, Q_test)`` of the nominal model at the fitting step,
    ``fine_nominal_test`` the same at the solver step, against which candidates fitted and
    scored at the solver step (``fit.fine``) are compared."""
    nominal = tuple(nominal_test) if isinstance(nominal_test, tuple) else (nominal_test,)
    ranked = []
    for f in fits:
        ref = nominal
        if getattr(f, "fine", False):
            if fine_nominal_test is None:
                raise ValueError(f"{f.cause} was scored at the solver step: give "
                                 "fine_nominal_test")
            ref = tuple(fine_nominal_test)
        lr = log_ratio(f.test_objective, f.test_jitter, ref, statistic=f.statistic,
                       speed_objective=f.test_speed_objective)
        crit = lr + PARAM_PENALTY * f.n_parameters
        ranked.append(RankedCandidate(fit=f, test_gain=1.0 - math.exp(lr), criterion=crit))
    ranked.sort(key=lambda r: (r.criterion, r.fit.cause))
    return ranked


def _fine_objectives(ev: Evaluator, extensions) -> dict:
    res = residuals(ev.run, ev.simulate_fine(extensions))
    out = {part: normalised_mse(res, ev.sigma, ev.mask(part)) for part in ("test", "all")}
    out["test_jitter"] = ev.jitter(extensions, part="test", fine=True)
    out["test_speed"] = ev.speed_objective(extensions, part="test", fine=True)
    return out


def _fine_gain(j: dict, ref: dict, statistic: str) -> float:
    return 1.0 - math.exp(log_ratio(j["test"], j["test_jitter"],
                                    (ref["test"], ref["test_jitter"], ref["test_speed"]),
                                    statistic=statistic, speed_objective=j["test_speed"]))


def default_workers() -> int:
    """Processes for the candidate fits: ``$TRAINSIM3D_WORKERS`` or the machine's cores
    (at most 4: there are only about that many expensive candidates)."""
    env = os.environ.get("TRAINSIM3D_WORKERS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            raise InputError(f"TRAINSIM3D_WORKERS must be a whole number, got {env!r}") from None
    return max(1, min(os.cpu_count() or 1, 4))


_SHARED: dict = {}  # in a worker process: the nominal simulations of the parent's evaluator


def _receive(shared: dict) -> None:
    _SHARED.clear()
    _SHARED.update(shared)


def _pool(workers: int, ev: Evaluator | None = None) -> ProcessPoolExecutor:
    """Worker processes for the fits (forked where the platform allows: the workers then
    share the compiled kernels already loaded). Each worker receives *ev*'s nominal
    simulations (:meth:`Evaluator.nominal_results`) and its solver-step ones once: the
    workers' evaluators start from them instead of simulating them again (the polish on the
    whole record starts where the confirmation ended), and restart zone causes from the
    nominal runs' saved states."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    shared = {**ev.solver_step_results(), **ev.nominal_results()} if ev is not None else {}
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(method),
                               initializer=_receive, initargs=(shared,))


def _worker_evaluator(run, block_s, sigma) -> Evaluator:
    ev = Evaluator(run, block_s=block_s, sigma=sigma)
    ev.add_solver_step_results(_SHARED)
    return ev


def _fit_in_worker(args) -> tuple:
    run, block_s, sigma, cause, base = args
    ev = _worker_evaluator(run, block_s, sigma)
    fit = fit_candidate(cause, ev, base)
    # the fitted model's simulation goes back with the fit (the ranking margin reads it)
    shared = ev.cached_results([tuple(base) + (Extension(cause, fit.parameters),)],
                               fine=fit.fine)
    return fit, ev.simulations, ev.fine_simulations, shared, ev.log


def _fit_all(ev: Evaluator, causes, base=(), *, workers: int, block_s: float, say) -> list:
    """Fit *causes* (on top of *base*), in worker processes when ``workers > 1``.

    Each fit is a pure function of the run, the cause and *base* (every worker builds its own
    :class:`Evaluator` with the same noise levels), so the results, returned in the order of
    *causes*, do not depend on the scheduling; only the simulation cache is not shared."""
    causes = list(causes)
    if workers <= 1 or len(causes) <= 1:
        out = []
        for cause in causes:
            say(f"fitting {cause}")
            out.append(fit_candidate(cause, ev, base))
        return out
    out = [None] * len(causes)
    # a cause that cannot change this run is scored here, from the base simulation that this
    # evaluator holds already (a worker would simulate it again)
    pooled = []
    for i, c in enumerate(causes):
        spec = CAUSES[c]
        if spec.observable is not None and not spec.observable(ev.run):
            out[i] = fit_candidate(c, ev, base)
        else:
            pooled.append(i)
    if not pooled:
        return out
    say(f"fitting {', '.join(causes[i] for i in pooled)} in "
        f"{min(workers, len(pooled))} processes")
    # the most expensive fits first (the registry's fit_cost), so that the pool's last task
    # is a short one
    order = sorted(pooled, key=lambda i: (CAUSES[causes[i]].fit_cost, i))
    tasks = [(ev.run, block_s, dict(ev.sigma), causes[i], tuple(base)) for i in order]
    with _pool(min(workers, len(pooled)), ev) as pool:
        done = list(pool.map(_fit_in_worker, tasks))
    for i, (fit, sims, fine_sims, shared, log) in zip(order, done):
        out[i] = fit
        ev.add_solver_step_results(shared)
        ev.merge_log(log)
        ev.simulations += sims
        ev.fine_simulations += fine_sims
    return out


def _is_zone_cause(cause: str) -> bool:
    """A cause acting over a stretch of line only (its simulations restart from the nominal
    run's saved states)."""
    return "from_km" in CAUSES[cause].parameter_names


def _confirm(ev: Evaluator, fit: CandidateFit) -> tuple[dict, dict]:
    """Polish *fit* on the fitting part at the solver step; its solver-step objectives.

    A fit made at the solver step already (``fit.fine``: the jitter level of coupler
    damping) is scored as it is: polishing a chaotic statistic would pick noise."""
    polished = (dict(fit.parameters) if fit.fine else
                refine(fit, ev, spec=CAUSES[fit.cause], part="fit",
                       maxfev=POLISH_EVALUATIONS[fit.n_parameters > 1]))
    return polished, _fine_objectives(ev, (Extension(fit.cause, polished),))


def _confirm_in_worker(args) -> tuple:
    run, block_s, sigma, fit = args
    ev = _worker_evaluator(run, block_s, sigma)
    polished, j = _confirm(ev, fit)
    return polished, j, ev.simulations, ev.fine_simulations, ev.solver_step_results(), ev.log


def _confirm_all(ev: Evaluator, ranked_fits, *, workers: int, block_s: float) -> tuple:
    """Solver-step objectives of the nominal model and ``(polished, objectives)`` of each of
    *ranked_fits* (:func:`_confirm`), in worker processes when ``workers > 1``.

    Solver-step simulations cost about five fitting-step ones and these are independent, so
    the candidates are confirmed side by side while this process runs the nominal model; the
    workers' solver-step results join this evaluator's cache, so the results (and what is
    simulated afterwards) do not depend on the number of workers."""
    fits = [r.fit for r in ranked_fits]
    if workers <= 1 or not fits:
        return _fine_objectives(ev, ()), [_confirm(ev, f) for f in fits]
    if any(_is_zone_cause(f.cause) for f in fits):
        # a zone cause restarts from the nominal solver-step run's saved states: simulate it
        # first, so that the workers receive it
        ev.simulate_fine(())
    with _pool(min(workers, len(fits)), ev) as pool:
        futures = [pool.submit(_confirm_in_worker, (ev.run, block_s, dict(ev.sigma), f))
                   for f in fits]
        nominal = _fine_objectives(ev, ())
        done = [f.result() for f in futures]
    out = []
    for polished, j, sims, fine_sims, cached, log in done:
        ev.simulations += sims
        ev.fine_simulations += fine_sims
        ev.add_solver_step_results(cached)
        ev.merge_log(log)
        out.append((polished, j))
    return nominal, out


def _polish(ev: Evaluator, fit: CandidateFit, start_fit: CandidateFit) -> dict:
    """The chosen cause's parameters polished on the whole record at the solver step (a fit
    made at the solver step already stays as confirmed)."""
    if fit.fine:
        return dict(start_fit.parameters)
    return refine(start_fit, ev, spec=CAUSES[fit.cause], part="all",
                  maxfev=POLISH_EVALUATIONS[fit.n_parameters > 1])


def _polish_in_worker(args) -> tuple:
    run, block_s, sigma, fit, start_fit = args
    ev = _worker_evaluator(run, block_s, sigma)
    params = _polish(ev, fit, start_fit)
    shared = ev.cached_results([(Extension(fit.cause, params),)], fine=True)
    return params, ev.simulations, ev.fine_simulations, shared, ev.log


def _polish_and_second_stage(ev: Evaluator, fit, start_fit, others, stage_ext, *,
                             workers: int, block_s: float) -> tuple[dict, list]:
    """The polish of the chosen cause on the whole record (:func:`_polish`) and the
    second-stage fits of *others* on top of *stage_ext*, side by side when ``workers > 1``
    (they are independent: the second stage starts from the cause as confirmed)."""
    if workers <= 1 or fit.fine:
        params = _polish(ev, fit, start_fit)
        return params, _fit_all(ev, others, stage_ext, workers=workers, block_s=block_s,
                                say=lambda text: None)
    with _pool(1, ev) as pool:
        future = pool.submit(_polish_in_worker, (ev.run, block_s, dict(ev.sigma), fit,
                                                 start_fit))
        second = _fit_all(ev, others, stage_ext, workers=max(workers - 1, 1),
                          block_s=block_s, say=lambda text: None)
        params, sims, fine_sims, shared, log = future.result()
    ev.simulations += sims
    ev.fine_simulations += fine_sims
    ev.add_solver_step_results(shared)
    ev.merge_log(log)
    return params, second


def check_candidates(candidates) -> None:
    """Every candidate must be a diagnosable cause of the registry."""
    for c in candidates:
        if c not in DIAGNOSABLE:
            raise InputError(f"--candidates: unknown candidate cause '{c}'"
                             f"{closest_name(c, DIAGNOSABLE)}; "
                             f"valid: {', '.join(DIAGNOSABLE)}")


def check_record_length(run: MeasuredRun, *, block_s: float) -> None:
    """The record must hold a fitting and a held-out block (two blocks of *block_s*) and the
    samples the noise estimate needs."""
    t = run.recorded["time_s"]
    if t.size < 10 or float(t[-1] - t[0]) < 2.0 * block_s:
        raise InputError(f"{run.path / 'recorded.csv'}: {t.size} samples over "
                         f"{float(t[-1] - t[0]):g} s; a diagnosis needs at least {2 * block_s:g} s "
                         f"(a fitting and a held-out block of {block_s:g} s) and 10 samples")


def diagnose(run: MeasuredRun, *, candidates=DEFAULT_CANDIDATES, block_s: float = 30.0,
             progress=None, workers: int | None = None) -> Diagnosis:
    """Diagnose *run*: fit every candidate cause, choose one (or ``none``), measure the gain.

    ``progress`` (optional callable taking a string) is told what is being fitted.
    ``workers``: processes fitting the candidates at once (default :func:`default_workers`);
    the diagnosis is the same for any number.
    """
    check_candidates(candidates)
    check_record_length(run, block_s=block_s)
    start = time.perf_counter()
    say = progress or (lambda text: None)
    ev = Evaluator(run, block_s=block_s)
    nominal_test = ev.scores((), part="test") + (ev.speed_objective((), part="test"),)
    workers = default_workers() if workers is None else max(1, int(workers))
    fits = _fit_all(ev, candidates, workers=workers, block_s=block_s, say=say)
    fine_test = (ev.scores((), part="test", fine=True)
                 + (ev.speed_objective((), part="test", fine=True),)
                 if any(f.fine for f in fits) else None)
    ranked = rank(fits, nominal_test, fine_test)
    # confirmation at the solver's own step: the fitting step is coarse, and its own error in
    # slack-action transients must not pass for a cause
    say("confirming the best candidates at the solver step")
    # the coarse step screens (any held-out improvement); the solver step decides: each
    # candidate is polished on the fitting part at the solver step, then scored
    screened = [r for r in ranked[:CONFIRM_TOP] if r.test_gain > 0.0]
    # the runner-up is confirmed too unless the fitting step puts it clearly behind: more than
    # CONFIRM_MARGIN plus AMBIGUITY_SIGMAS standard deviations of the margin
    to_confirm, coarse = screened[:1], None
    if len(screened) > 1:
        a, b = screened[0].fit, screened[1].fit
        close = True
        if a.statistic == b.statistic == "objective":
            m = ranking_margin(ev, (Extension(a.cause, a.parameters),),
                               (Extension(b.cause, b.parameters),), fine=False)
            coarse = (b.cause, screened[1].criterion - screened[0].criterion, m["sigma"])
            close = coarse[1] < CONFIRM_MARGIN + AMBIGUITY_SIGMAS * coarse[2]
        if close:
            to_confirm = screened
    fine_nominal, confirmations = _confirm_all(ev, to_confirm, workers=workers,
                                               block_s=block_s)
    best, best_fine = None, None
    confirmed: dict = {}

    def judge(r, polished, j):
        nonlocal best, best_fine
        gain = _fine_gain(j, fine_nominal, r.fit.statistic)
        crit = math.log(max(1.0 - gain, 1e-12)) + PARAM_PENALTY * r.fit.n_parameters
        confirmed[r.fit.cause] = {"parameters": _clean(polished), "test_gain_pct": 100 * gain,
                                  "criterion": crit}
        if crit < 0.0 and gain >= MIN_GAIN and (best_fine is None or crit < best_fine[0]):
            best, best_fine = r, (crit, polished)

    for r, (polished, j) in zip(to_confirm, confirmations):
        judge(r, polished, j)
    if best is None and len(to_confirm) < len(screened):
        # the leader did not confirm: the runner-up gets its turn
        extra = screened[len(to_confirm):]
        for r, (polished, j) in zip(extra, _confirm_all(ev, extra, workers=workers,
                                                        block_s=block_s)[1]):
            judge(r, polished, j)
        to_confirm = screened
    chosen = best is not None
    runner, margin, margin_sigma, ambiguous = "", math.nan, math.nan, False
    margin_step = "solver"
    confounded_with, evidence = (), ()
    if chosen and coarse is not None and coarse[0] not in confirmed:
        # the runner-up clearly behind at the fitting step: its margin from there
        runner, margin, margin_sigma, margin_step = coarse[0], coarse[1], coarse[2], "fitting"
    if chosen:
        # the runner-up at the solver step, and whether it is confounded with the best
        others_fine = [(c["criterion"], r) for r, c in
                       ((r, confirmed[r.fit.cause]) for r in to_confirm)
                       if r.fit.cause != best.fit.cause]
        if others_fine:
            crit2, r2 = min(others_fine, key=lambda x: x[0])
            runner = r2.fit.cause
            margin = crit2 - best_fine[0]
            c2 = confirmed[runner]
            passes = crit2 < 0.0 and c2["test_gain_pct"] >= 100.0 * MIN_GAIN
            pointwise = best.fit.statistic == r2.fit.statistic == "objective"
            if pointwise:
                ext_a = (Extension(best.fit.cause, best_fine[1]),)
                ext_b = (Extension(runner, c2["parameters"]),)
                m = ranking_margin(ev, ext_a, ext_b, fine=True)
                margin_sigma = m["sigma"]
                ambiguous = passes and margin < AMBIGUITY_SIGMAS * margin_sigma
                if ambiguous:
                    say(f"{best.fit.cause} and {runner} are confounded: naming the evidence "
                        "that would separate them")
                    evidence = tuple(separating_evidence(ev, ext_a[0], ext_b[0]))
                    confounded_with = tuple(
                        {"cause": name, "parameters": _clean(p),
                         "explanation": describe(name, p),
                         "test_gain_pct": confirmed[name]["test_gain_pct"],
                         "criterion": confirmed[name]["criterion"]}
                        for name, p in ((best.fit.cause, best_fine[1]),
                                        (runner, c2["parameters"])))
    notes = []
    second = []
    if chosen:
        cause = best.fit.cause
        start_fit = CandidateFit(cause=cause, parameters=best_fine[1],
                                 fit_objective=best.fit.fit_objective,
                                 test_objective=best.fit.test_objective,
                                 n_parameters=best.fit.n_parameters)
        # the second stage is fitted on top of the cause as confirmed (polished on the fitting
        # part at the solver step), so that it runs while the polish on the whole record does
        stage_ext = (Extension(cause, best_fine[1]),)
        chosen_test = (ev.scores(stage_ext, part="test")
                       + (ev.speed_objective(stage_ext, part="test"),))
        # (a cause confounded with the chosen one explains the same part of the record)
        others = [o.fit.cause for o in ranked[:1 + RESIDUAL_RUNNERS_UP]
                  if o.fit.cause != cause and o.test_gain >= MIN_GAIN
                  and not (ambiguous and o.fit.cause == runner)]
        say(f"polishing {cause} on the whole record"
            + (f"; fitting {', '.join(others)} on top of it" if others else ""))
        params, second = _polish_and_second_stage(ev, best.fit, start_fit, others, stage_ext,
                                                  workers=workers, block_s=block_s)
        chosen_ext = (Extension(cause, params),)
        chosen_fine_test = (ev.scores(stage_ext, part="test", fine=True)
                            + (ev.speed_objective(stage_ext, part="test", fine=True),)
                            if any(f.fine for f in second) else None)
        second_ranked = rank(second, chosen_test, chosen_fine_test)
        second = second_ranked
        for r in second_ranked:
            if r.criterion < 0.0 and r.test_gain >= MIN_GAIN:
                j2 = _fine_objectives(ev, chosen_ext + (Extension(r.fit.cause,
                                                                  r.fit.parameters),))
                j1 = _fine_objectives(ev, chosen_ext)
                further = _fine_gain(j2, j1, r.fit.statistic)
                if further < MIN_GAIN:
                    continue
                notes.append(f"a residual remains that {r.fit.cause} explains in part "
                             f"({describe(r.fit.cause, r.fit.parameters)}; held-out error "
                             f"down a further {100 * further:.0f} %)")
    else:
        cause, params, chosen_ext = "none", {}, ()
    say("baseline and extended simulations at the solver step")
    base_sim = ev.simulate_fine(())
    ext_sim = ev.simulate_fine(chosen_ext)
    base_res = residuals(run, base_sim)
    ext_res = residuals(run, ext_sim)
    baseline = error_summary(base_res)
    extended = error_summary(ext_res)
    j_base = normalised_mse(base_res, ev.sigma)
    j_ext = normalised_mse(ext_res, ev.sigma)
    q_base = ev.jitter((), part="all", fine=True)
    q_ext = ev.jitter(chosen_ext, part="all", fine=True)
    pointwise_gain = _pct(math.sqrt(j_base), math.sqrt(j_ext))
    jitter_gain = _pct(math.sqrt(q_base), math.sqrt(q_ext))
    statistic = CAUSES[cause].statistic
    gain = jitter_gain if statistic == "jitter" else pointwise_gain
    for name, key in (("speed", "speed_rmse_kmh"), ("coupler_A force", "coupler_A_rmse_kN")):
        sigma = ev.sigma["speed_kmh" if name == "speed" else "coupler_A_kN"]
        if extended[key] > RESIDUAL_NOISE_FACTOR * sigma:
            notes.append(f"the {name} error left ({extended[key]:.3g}) is "
                         f"{extended[key] / sigma:.1f} times the record's noise")
    residual_remains = bool(notes) if cause != "none" else False
    if cause == "none" and baseline["speed_rmse_kmh"] > RESIDUAL_NOISE_FACTOR \
            * ev.sigma["speed_kmh"]:
        notes.insert(0, "no candidate cause explains the departure on the held-out part")
        residual_remains = True
    try:
        offset = estimate_offset_km(run).offset_km
    except InputError:
        offset = float("nan")
    explanation = describe(cause, params)
    if ambiguous:
        a, b = confounded_with
        explanation = (f"ambiguous: {a['cause']} ({a['explanation']}) or {b['cause']} "
                       f"({b['explanation']}) explain the record about equally well (held-out "
                       f"margin {margin:.3f} against a standard deviation of "
                       f"{margin_sigma:.3f}); the extended model shown is {cause}'s")
    return Diagnosis(
        run_name=run.name, cause=cause, parameters=_clean(params),
        explanation=explanation, baseline=baseline, extended=extended,
        gain_pct=gain, candidates=tuple(ranked), nominal_test_objective=nominal_test[0],
        noise_sigma=dict(ev.sigma), offset_estimate_km=offset,
        residual_remains=residual_remains, residual_notes=tuple(notes),
        second_stage=tuple(second), baseline_sim=base_sim, extended_sim=ext_sim,
        concentration=tuple(concentration(base_res)), by_position=by_position(base_res),
        confirmed=confirmed,
        simulations=ev.total_simulations, fine_simulations=ev.fine_simulations,
        wall_s=time.perf_counter() - start, pointwise_gain_pct=pointwise_gain,
        jitter_gain_pct=jitter_gain, runner_up=runner, ranking_margin=margin,
        margin_sigma=margin_sigma, margin_step=margin_step, ambiguous=ambiguous, confounded=confounded_with,
        separating_evidence=evidence,
        simulation_log={k: list(v) for k, v in ev.log.items()})
