"""Stepping API of the 1-D train: one step at a time, with external forces or prescribed motion.

For co-simulation (the mixed 1-D/3-D model calls it from Exudyn's pre-step hook): the train's
constants are packed once (:func:`~trainsim3d.longitudinal.state.pack_train`), and a
:class:`TrainStepper` advances a :class:`~trainsim3d.longitudinal.state.TrainState` by one
step of the packed step ``dt_s`` with the same kernel call as the batch solve
(:func:`trainsim3d.longitudinal.kernel.advance_packed`), so stepping gives the batch solve's
numbers bit for bit.

Idempotent-safe by an explicit commit: :meth:`TrainStepper.step` computes the next state from
the *committed* one into a pending state and returns the pending coupler forces; calling it
again (say, with the 3-D model's corrected forces) recomputes from the same committed state;
:meth:`TrainStepper.commit` makes the pending state the committed one. The driving schedule
(timed and kilometre-point commands) is applied before each step as the batch solve applies
it. Each step may carry

- ``external_force_n`` (n): forces on the vehicles along the track (N), e.g. the force of a
  3-D coupler on the 1-D vehicle beside the window; :func:`coupler_load_n` spreads a force at
  coupler k onto its two vehicles (tension pulls the front one back and the rear one on);
- ``prescribed`` (``{vehicle index: (position_m, speed_mps)}``): vehicles whose position and
  speed at the end of the step are given (the 3-D vehicles of the window), the couplers to
  them then act on their 1-D neighbours. The work account does not cover the motion of
  prescribed vehicles.

The forces returned by a step are those the kernel formed from the positions at the start of
the step (as a batch sample at the end of that step records them).
"""

from __future__ import annotations

import math

import numpy as np

from trainsim3d.errors import InputError, SolverError
from trainsim3d.longitudinal import kernel as kn
from trainsim3d.longitudinal.model import TrainModel
from trainsim3d.longitudinal.state import (NO_EXTERNAL_FORCE, NO_PRESCRIBED_MOTION, PackedTrain,
                                          TrainState, due_placed, due_timed, initial_state,
                                          new_hints, next_trigger_m, pack_train)
from trainsim3d.longitudinal.solver import stable_step_s


def coupler_load_n(n_vehicles: int, coupler: int, force_n: float, *,
                   out: np.ndarray | None = None) -> np.ndarray:
    """External vehicle forces of a force *force_n* (tension positive) acting at coupler
    *coupler* (0-based: between vehicles k and k + 1): ``-F`` on vehicle k, ``+F`` on k + 1,
    added to *out* (a new zero array when None)."""
    if not 0 <= coupler < n_vehicles - 1:
        raise InputError(f"coupler {coupler} does not exist: a train of {n_vehicles} vehicles has "
                         f"couplers 0..{n_vehicles - 2}")
    out = np.zeros(n_vehicles) if out is None else out
    out[coupler] -= force_n
    out[coupler + 1] += force_n
    return out


class TrainStepper:
    """Advance a 1-D train one step at a time (see the module docstring).

    ``TrainStepper(model, controls, start_position_m=..., start_speed_mps=..., dt_s=None)``;
    :attr:`state` is the committed :class:`~trainsim3d.longitudinal.state.TrainState`,
    :attr:`pending` the last computed one (``None`` after a commit).
    """

    def __init__(self, model: TrainModel, controls=(), *, start_position_m: float,
                 start_speed_mps: float, dt_s: float | None = None):
        dt = stable_step_s(model) if dt_s is None else float(dt_s)
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"time step must be > 0 s, got {dt_s!r}")
        self.packed: PackedTrain = pack_train(model, dt_s=dt)
        self.state: TrainState = initial_state(self.packed, start_position_m=start_position_m,
                                               start_speed_mps=start_speed_mps,
                                               controls=controls)
        self._hints = new_hints(self.packed)
        self._scratch = self.state.copy()
        p = self.packed
        # the constant arguments of the kernel call, gathered once
        self._constants = (p.vf, p.vi, p.tab_v, p.tab_f, p.db_tab_v, p.db_tab_f, p.adhesion,
                           p.faults, p.profile, p.seg_tab, p.chain_kind, p.chain_set,
                           p.chain_sets, p.couplers)
        self._brake_reg = p.model.brakes.speed_regularisation_mps
        self._events_of = None
        self._next_timed_s = math.inf
        self._next_placed_m = math.inf
        self.pending: TrainState | None = None
        self._prescribed = np.zeros((3, self.packed.n_vehicles))
        self.steps = 0

    @property
    def dt_s(self) -> float:
        return self.packed.dt_s

    @property
    def n_vehicles(self) -> int:
        return self.packed.n_vehicles

    def _prescription(self, prescribed) -> np.ndarray:
        if not prescribed:
            return NO_PRESCRIBED_MOTION
        p = self._prescribed
        p[0] = 0.0
        for vehicle, (position_m, speed_mps) in prescribed.items():
            if not 0 <= vehicle < self.n_vehicles:
                raise InputError(f"prescribed vehicle {vehicle} does not exist (0.."
                                 f"{self.n_vehicles - 1})")
            p[0, vehicle] = 1.0
            p[1, vehicle] = position_m
            p[2, vehicle] = speed_mps
        return p

    def step(self, *, external_force_n: np.ndarray | None = None,
             prescribed: dict | None = None) -> np.ndarray:
        """Compute the state one step after the committed one; return its coupler forces
        (N, tension positive; a view valid until the next call). The committed state does
        not change until :meth:`commit`."""
        committed = self.state
        ctl = committed.controls
        if ctl is not self._events_of:  # the next command's trigger, once per controls object
            self._events_of = ctl
            self._next_timed_s = ctl.timed[ctl.timed_next].time_s \
                if ctl.timed_next < len(ctl.timed) else math.inf
            self._next_placed_m = next_trigger_m(ctl)
        t_s = committed.buffer[0]
        # (a superset of the exact tests of due_placed / due_timed, which decide)
        if committed.x[0] >= self._next_placed_m or \
                (self._next_timed_s - t_s) / self.packed.dt_s <= 0.5 + 1e-9:
            ctl = due_placed(self.packed, ctl, time_s=float(t_s), lead_m=float(committed.x[0]))
            ctl = due_timed(self.packed, ctl, time_s=float(t_s))
            if ctl is not committed.controls:  # a command applies: the committed state
                committed = TrainState(committed.buffer, committed.cursors, ctl)  # keeps its own
        pending = self._scratch
        force = NO_EXTERNAL_FORCE
        if external_force_n is not None:
            force = np.ascontiguousarray(external_force_n, dtype=float)
            if force.shape != (self.n_vehicles,):
                raise InputError(f"external_force_n: expected {self.n_vehicles} forces (one per "
                                 f"vehicle), got shape {force.shape}")
        presc = NO_PRESCRIBED_MOTION if not prescribed else self._prescription(prescribed)
        done = kn.advance_packed(*self._constants, ctl.cf, ctl.ev, ctl.n_ev, committed.buffer,
                                 pending.buffer, committed.cursors, pending.cursors, True,
                                 self._hints[0], self._hints[1], force, presc, self.packed.dt_s,
                                 1, self._next_placed_m if ctl is self._events_of
                                 else next_trigger_m(ctl), self._brake_reg)
        pending.controls = ctl
        if done < 0:
            raise SolverError(f"1-D step diverged at t = {committed.t_s:.3f} s (non-finite "
                              f"speed); try a smaller time step than {self.dt_s:g} s")
        self.pending = pending
        return pending.coupler_force_n

    def commit(self) -> TrainState:
        """Make the last computed step the committed state (and return it); the old committed
        buffers become the scratch of the next step."""
        if self.pending is None:
            raise InputError("commit without a step: call step() first")
        self.state, self._scratch = self.pending, self.state
        self.pending = None
        self.steps += 1
        return self.state
