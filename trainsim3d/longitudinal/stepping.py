"""Stepping API of the 1-D train: one step at a time, with external forces or prescribed motion.

For co-simulation (the mixed 1-D/3-D model calls it from Exudyn's pre-step hook): the train's
constants are packed once (:func:`~trainsim3d.longitudinal.state.pack_train`), and a
:class:`TrainStepper` advances a :class:`~trainsim3d.longitudinal.state.TrainState` by one
step of the packed step ``dt_s`` with the batch solve's kernel
(:func:`trainsim3d.longitudinal.kernel.advance`), so stepping gives the batch solve's numbers
bit for bit.

What a step costs beyond the kernel's own work is the fixed cost of one call from Python,
which is what limits a Python-driven step of a long train; it is kept small by doing each
part once: the constants are copied once into two flat arrays
(:func:`~trainsim3d.longitudinal.state.flatten_train`); the committed and the pending state
are the two rows of one buffer, a step writes the row ``1 - parity`` from the row ``parity``
and :meth:`TrainStepper.commit` flips the parity (no copy, no new objects); the kernel's
vehicle rows and scratch persist between steps (``work`` of
:func:`~trainsim3d.longitudinal.kernel.advance`), refilled only when the controls change;
every array is reached through one int64 frame of addresses set up here
(:func:`~trainsim3d.longitudinal.kernel.advance_frame`), whose compiled entry point is
called with the frame and one integer; and the driving schedule's test runs inside that
call, so Python applies commands only when it reports one may be due. The stepper owns
every array the frame points to.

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
from trainsim3d.longitudinal.state import (ControlState, PackedTrain, TrainState, due_placed,
                                          due_timed, flatten_train, initial_state, new_hints,
                                          next_trigger_m, pack_train)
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
    :attr:`state` is the committed :class:`~trainsim3d.longitudinal.state.TrainState`
    (read-only attribute; its arrays may be changed in place), :attr:`pending` the last
    computed one (``None`` after a commit).
    """

    def __init__(self, model: TrainModel, controls=(), *, start_position_m: float,
                 start_speed_mps: float, dt_s: float | None = None):
        dt = stable_step_s(model) if dt_s is None else float(dt_s)
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"time step must be > 0 s, got {dt_s!r}")
        self.packed: PackedTrain = pack_train(model, dt_s=dt)
        first = initial_state(self.packed, start_position_m=start_position_m,
                              start_speed_mps=start_speed_mps, controls=controls)
        n = self.packed.n_vehicles
        # the committed and the pending state: the two rows of one buffer (a step writes the
        # row 1 - parity from the row parity; commit flips the parity)
        self._buffers = np.zeros((2, first.buffer.size))
        self._buffers[0] = first.buffer
        self._cursors = np.zeros((2, n), dtype=np.int64)
        self._cursors[0] = first.cursors
        self._states = (TrainState(self._buffers[0], self._cursors[0], first.controls),
                        TrainState(self._buffers[1], self._cursors[1], first.controls))
        self._parity = 0
        self.pending: TrainState | None = None
        self.steps = 0
        # the arrays the kernel reaches through the frame, owned here for the stepper's life
        self._flat = flatten_train(self.packed, new_hints(self.packed))
        self._external = np.zeros(n)
        self._prescribed = np.zeros((3, n))
        self._work = np.zeros(kn.work_size(n))
        frame = np.zeros(kn.N_FRAME, dtype=np.int64)
        for slot, array in ((kn.FR_CST_F, self._flat.cst_f), (kn.FR_CST_I, self._flat.cst_i),
                            (kn.FR_LAYOUT, self._flat.layout),
                            (kn.FR_CHAIN_SET, self._flat.chain_set),
                            (kn.FR_STATES, self._buffers), (kn.FR_CURSORS, self._cursors),
                            (kn.FR_EXT, self._external), (kn.FR_PRESC, self._prescribed),
                            (kn.FR_WORK, self._work)):
            frame[slot] = _address(array)
        frame[kn.FR_N] = n
        frame[kn.FR_N_CST_F] = self._flat.cst_f.size
        frame[kn.FR_N_CST_I] = self._flat.cst_i.size
        frame[kn.FR_N_CHAIN_SET] = self._flat.chain_set.size
        self._frame = frame
        self._frame_f = frame.view(np.float64)  # (the two float slots)
        self._frame_controls = None
        self._load_controls(first.controls)
        # the compiled entry point of the kernel (compiled or loaded from the cache once): a
        # call skips the dispatcher's type resolution (about 0.3 us a call); the frame and
        # the code always have the compiled types
        self._advance = kn.advance_frame.compile(kn.ADVANCE_FRAME_SIGNATURE)

    @property
    def state(self) -> TrainState:
        return self._states[self._parity]

    @property
    def dt_s(self) -> float:
        return self.packed.dt_s

    @property
    def n_vehicles(self) -> int:
        return self.packed.n_vehicles

    def _load_controls(self, ctl: ControlState) -> None:
        """Point the frame at the control rows of *ctl* (kept referenced while in use)."""
        frame = self._frame
        frame[kn.FR_CF] = _address(ctl.cf)
        frame[kn.FR_EV] = _address(ctl.ev)
        frame[kn.FR_EV_CAP] = ctl.ev.shape[1]
        frame[kn.FR_N_EV] = ctl.n_ev
        frame[kn.FR_REFRESH] = 1
        self._frame_f[kn.FR_NEXT_PLACED_M] = next_trigger_m(ctl)
        self._frame_f[kn.FR_NEXT_TIMED_S] = ctl.timed[ctl.timed_next].time_s \
            if ctl.timed_next < len(ctl.timed) else math.inf
        self._frame_controls = ctl

    def _prescription(self, prescribed) -> None:
        p = self._prescribed
        p[0] = 0.0
        for vehicle, (position_m, speed_mps) in prescribed.items():
            if not 0 <= vehicle < self.n_vehicles:
                raise InputError(f"prescribed vehicle {vehicle} does not exist (0.."
                                 f"{self.n_vehicles - 1})")
            p[0, vehicle] = 1.0
            p[1, vehicle] = position_m
            p[2, vehicle] = speed_mps

    def step(self, *, external_force_n: np.ndarray | None = None,
             prescribed: dict | None = None) -> np.ndarray:
        """Compute the state one step after the committed one; return its coupler forces
        (N, tension positive; a view valid until the next call). The committed state does
        not change until :meth:`commit`."""
        parity = self._parity
        committed = self._states[parity]
        code = parity
        if external_force_n is not None:
            force = np.asarray(external_force_n, dtype=float)
            if force.shape != self._external.shape:
                raise InputError(f"external_force_n: expected {self.n_vehicles} forces (one per "
                                 f"vehicle), got shape {force.shape}")
            self._external[:] = force
            code |= kn.STEP_EXT
        if prescribed:
            self._prescription(prescribed)
            code |= kn.STEP_PRESC
        if committed.controls is not self._frame_controls:
            self._load_controls(committed.controls)  # after a step that was not committed
        done = self._advance(self._frame, code)
        if done != 1:
            done = self._command_or_divergence(committed, code, done)
        pending = self._states[1 - parity]
        pending.controls = self._frame_controls
        self.pending = pending
        return pending.coupler_force_n

    def _command_or_divergence(self, committed: TrainState, code: int, done: int) -> int:
        """The uncommon outcomes of a kernel call: a command may be due (apply the schedule
        in the batch solve's order, placed then timed, and step with it), or divergence."""
        if done == kn.STEP_COMMAND_DUE:
            ctl = committed.controls
            t_s = float(committed.buffer[0])
            ctl = due_placed(self.packed, ctl, time_s=t_s, lead_m=float(committed.x[0]))
            ctl = due_timed(self.packed, ctl, time_s=t_s)
            if ctl is not self._frame_controls:  # (the committed state keeps its own)
                self._load_controls(ctl)
            done = self._advance(self._frame, code | kn.STEP_CHECKED)
        if done < 0:
            self.pending = None
            raise SolverError(f"1-D step diverged at t = {committed.t_s:.3f} s (non-finite "
                              f"speed); try a smaller time step than {self.dt_s:g} s")
        return done

    def commit(self) -> TrainState:
        """Make the last computed step the committed state (and return it); the old committed
        row becomes the one the next step writes."""
        if self.pending is None:
            raise InputError("commit without a step: call step() first")
        self._parity = 1 - self._parity
        self.pending = None
        self.steps += 1
        return self._states[self._parity]


def _address(array: np.ndarray) -> int:
    """Address of the first element of a C-contiguous array (for the kernel's frame)."""
    if not array.flags.c_contiguous:
        raise TypeError("the stepping frame needs C-contiguous arrays")
    return int(array.ctypes.data)
