"""The fitting objective: simulations of a measured run under extensions, cached and counted.

The objective of a set of extensions is the noise-normalised mean squared residual of speed and
instrumented coupler force (:func:`trainsim3d.validation.compare.normalised_mse`) over one part
of the record: the fitting part or the held-out part (:func:`reconcile.split_blocks`).

Its chaos-robust companion is the *jitter mismatch* (:meth:`Evaluator.jitter`): per block of
the record, the power of the instrumented coupler force minus its moving average over
``compare.JITTER_WINDOW_S`` seconds, compared between record and simulation as a squared log
ratio (:func:`compare.jitter_mismatch`), the record's noise power (from its quiet blocks,
:func:`reconcile.noise_floor_sigma`) accounted for. The slack train is chaotic (a 1e-9 m/s
change of the start speed moves single force samples by ~100 kN), so pointwise force
residuals have a floor no parameter removes; the jitter level per block does converge.
"""

from __future__ import annotations

import time

import numpy as np

from trainsim3d.longitudinal.solver import stable_step_s
from trainsim3d.validation.compare import (JITTER_WINDOW_S, Residuals, jitter_level_shift,
                                           record_channels,
                                           jitter_mismatch, jitter_power, normalised_mse,
                                           residuals)
from trainsim3d.validation.package import MeasuredRun
from trainsim3d.validation.reconcile import noise_floor_sigma, noise_sigma, split_blocks
from trainsim3d.validation.replay import (ModelChanges, ReplayResult, build_replay_model,
                                          model_changes, replay)

FIT_STEP_CAP_S = 0.02
# fraction of the explicit stability limits used by the fitting step: 2/omega_max of the
# stiffest coupler mode and m_min/(2 d_max) of the damping term (solver.stable_step_s uses
# 0.1 and 0.25 of them for the reported runs)
FIT_STEP_FRACTION = 0.5
SIGMA_FLOOR = {"speed_kmh": 0.02, "coupler_A_kN": 0.5}  # never trust a record below these


def fitting_step_s(run: MeasuredRun, extensions=(), *,
                   changes: ModelChanges | None = None) -> float:
    """A coarse but stable step for the fitting loops (a few times the reporting step)."""
    model, _ = build_replay_model(run, extensions, changes=changes)
    return float(stable_step_s(model, fraction=FIT_STEP_FRACTION, max_step_s=FIT_STEP_CAP_S))


def _key(extensions) -> tuple:
    return tuple((e.cause, tuple(sorted((k, round(float(v), 9)) for k, v in
                                        e.parameters.items()))) for e in extensions)


class Evaluator:
    """Simulates *run* under lists of extensions at a coarse step, caching and counting."""

    def __init__(self, run: MeasuredRun, *, block_s: float = 30.0,
                 sigma: dict | None = None):
        self.run = run
        rec = record_channels(run)
        self.sigma = sigma or {
            "speed_kmh": max(noise_sigma(rec["speed_kmh"]), SIGMA_FLOOR["speed_kmh"]),
            "coupler_A_kN": max(noise_sigma(rec["coupler_A_kN"]), SIGMA_FLOOR["coupler_A_kN"])}
        self.fit_mask, self.test_mask = split_blocks(rec["time_s"], block_s=block_s)
        self.all_mask = np.ones(len(rec["time_s"]), dtype=bool)
        t = np.asarray(rec["time_s"], float)
        self.block = np.floor((t - t[0]) / block_s).astype(int)
        n_blocks = int(self.block.max()) + 1
        self.block_masks = {"fit": np.arange(n_blocks) % 2 == 0,
                            "test": np.arange(n_blocks) % 2 == 1,
                            "all": np.ones(n_blocks, dtype=bool)}
        interval = float(np.median(np.diff(t))) if t.size > 1 else 1.0
        self.jitter_window = max(int(round(JITTER_WINDOW_S / interval)) | 1, 3)
        force = rec["coupler_A_kN"]
        self.force_noise_kn = max(noise_floor_sigma(force, t, block_s=block_s),
                                  SIGMA_FLOOR["coupler_A_kN"])
        # high-pass power of white noise: s^2 (1 - 1/w) for a w-sample moving average
        self.jitter_noise_power = self.force_noise_kn ** 2 * (1.0 - 1.0 / self.jitter_window)
        self.record_jitter = jitter_power(force, self.block, window=self.jitter_window)
        self.simulations = 0
        self.fine_simulations = 0
        # per (step, what was simulated): [simulations, of which restarted, CPU s, simulated
        # record s] (what :func:`simulation_log` reports; workers' logs are merged in)
        self.log: dict = {}
        self._cache: dict = {}
        self._steps: dict = {}

    def step_s(self, extensions) -> float:
        # the step is taken from the declared train with only the coupler damping changed
        # (the scale the extensions make), so that every other cause is fitted at one step
        scale = model_changes(self.run, extensions).damping_scale
        key = round(scale, 6)
        if key not in self._steps:
            self._steps[key] = fitting_step_s(self.run,
                                              changes=ModelChanges(damping_scale=scale))
        return self._steps[key]

    def _replay(self, extensions: tuple, *, fine: bool) -> ReplayResult:
        """One simulation: the nominal model's is kept to restart others from (a run that
        only adds fault or adhesion zones starts from its state saved before a locomotive
        reaches them: :func:`~trainsim3d.validation.replay.replay`, the same numbers as the
        run from t = 0)."""
        kind = "fine" if fine else "fit"
        bases = tuple(v for k, v in self._cache.items()
                      if (k[:1] == ("fine",)) == fine and v.restart_base is not None)
        cpu = time.process_time()
        sim = replay(self.run, extensions, dt_s=None if fine else self.step_s(extensions),
                     keep_checkpoints=not extensions, restart_from=bases)
        entry = self.log.setdefault((kind, "+".join(e.cause for e in extensions) or "nominal"),
                                    [0, 0, 0.0, 0.0])
        t = sim.time_s
        entry[0] += 1
        entry[1] += int(sim.restarted_at_s > float(t[0]))
        entry[2] += time.process_time() - cpu
        entry[3] += float(t[-1] - max(sim.restarted_at_s, t[0]))
        return sim

    def simulate(self, extensions=()) -> ReplayResult:
        extensions = tuple(extensions)
        key = _key(extensions)
        if key not in self._cache:
            self._cache[key] = self._replay(extensions, fine=False)
            self.simulations += 1
        return self._cache[key]

    def simulate_fine(self, extensions=()) -> ReplayResult:
        """Simulation at the solver's own (reporting) step (cached and counted apart)."""
        extensions = tuple(extensions)
        key = ("fine",) + _key(extensions)
        if key not in self._cache:
            self._cache[key] = self._replay(extensions, fine=True)
            self.fine_simulations += 1
        return self._cache[key]

    def nominal_results(self) -> dict:
        """The cached nominal simulations (both steps) with their saved states, to hand to
        another evaluator of the same run (:meth:`add_solver_step_results`) so that it
        neither simulates them again nor restarts without them."""
        return {k: v for k, v in self._cache.items() if k in ((), ("fine",))}

    def merge_log(self, log: dict) -> None:
        """Add another evaluator's :attr:`log` (a worker's) to this one's."""
        for key, values in log.items():
            entry = self.log.setdefault(key, [0, 0, 0.0, 0.0])
            for i, v in enumerate(values):
                entry[i] += v

    def solver_step_results(self) -> dict:
        """The cached solver-step simulations (to hand to another evaluator of the same run)."""
        return {k: v for k, v in self._cache.items() if k and k[0] == "fine"}

    def cached_results(self, extension_lists, *, fine: bool = False) -> dict:
        """The cached simulations of *extension_lists* (to hand to another evaluator of the
        same run with :meth:`add_solver_step_results`)."""
        keys = [(("fine",) if fine else ()) + _key(tuple(e)) for e in extension_lists]
        return {k: self._cache[k] for k in keys if k in self._cache}

    def add_solver_step_results(self, results: dict) -> None:
        """Take over simulations made by another evaluator of the same run (solver-step ones,
        or the nominal ones of :meth:`nominal_results`; not counted again: the other
        evaluator counted them)."""
        for key, value in results.items():
            self._cache.setdefault(key, value)

    def residuals(self, extensions=(), *, fine: bool = False) -> Residuals:
        sim = self.simulate_fine(extensions) if fine else self.simulate(extensions)
        return residuals(self.run, sim)

    def mask(self, part: str) -> np.ndarray:
        return {"fit": self.fit_mask, "test": self.test_mask, "all": self.all_mask}[part]

    def objective(self, extensions=(), *, part: str = "fit", fine: bool = False) -> float:
        return normalised_mse(self.residuals(extensions, fine=fine), self.sigma,
                              self.mask(part))

    def jitter(self, extensions=(), *, part: str = "fit", fine: bool = False) -> float:
        """Jitter mismatch of the instrumented coupler force over *part*'s blocks."""
        sim = self.simulate_fine(extensions) if fine else self.simulate(extensions)
        power = jitter_power(sim.coupler_a_kn, self.block, window=self.jitter_window)
        return jitter_mismatch(self.record_jitter, power, self.jitter_noise_power,
                               self.block_masks[part])

    def speed_objective(self, extensions=(), *, part: str = "test",
                        fine: bool = False) -> float:
        """The speed channel's part of :meth:`objective` (the train's mean motion)."""
        return normalised_mse(self.residuals(extensions, fine=fine), self.sigma,
                              self.mask(part), channels=("speed_kmh",))

    def jitter_shift(self, extensions=(), *, part: str = "fit", fine: bool = False) -> float:
        """Signed jitter level shift (record minus simulation, log power) over *part*."""
        sim = self.simulate_fine(extensions) if fine else self.simulate(extensions)
        power = jitter_power(sim.coupler_a_kn, self.block, window=self.jitter_window)
        return jitter_level_shift(self.record_jitter, power, self.jitter_noise_power,
                                  self.block_masks[part])

    def scores(self, extensions=(), *, part: str = "test", fine: bool = False) -> tuple:
        """``(objective, jitter)`` of *extensions* over *part*."""
        return (self.objective(extensions, part=part, fine=fine),
                self.jitter(extensions, part=part, fine=fine))

    @property
    def total_simulations(self) -> int:
        return self.simulations + self.fine_simulations
