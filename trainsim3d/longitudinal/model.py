"""The 1-D train as plain arrays: one row per vehicle, one coupler row per connection.

:class:`TrainModel` is the whole train (vehicles front to rear, coupler connections, track
profile, brake system) ready for :func:`trainsim3d.longitudinal.solver.solve` and the stepping
API of :mod:`trainsim3d.longitudinal.stepping`. The vehicles are
:class:`~trainsim3d.params.specs.VehicleSpec` (re-exported here with ``BrakeSpec`` and
``TractionSpec``; they live in ``params`` so that the 3-D builders read them without this
package).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.forces import couplers as cp
from trainsim3d.longitudinal.profile import TrackProfile
from trainsim3d.params.specs import (  # noqa: F401  (re-exported for callers of this module)
    TABLE_MAX, BrakeSpec, TractionSpec, VehicleSpec)


@dataclass(frozen=True)
class BrakeSystem:
    """Train brake system: ``"ecp"`` (command reaches every vehicle at once, unless a
    propagation speed is set to model a delay) or ``"pneumatic"`` (brake-pipe signal travelling
    at ``service_speed_mps`` / ``emergency_speed_mps``). ``initiation = "locomotives"``: with
    radio-controlled distributed power every locomotive vents the brake pipe too, the remote
    ones ``remote_delay_s`` after the lead (radio link and valve response), so each vehicle
    receives the signal from whichever locomotive's wave reaches it first (combined trains of
    TRAIN_TRACK_2016).

    References
    ----------
    TRAIN_TRACK_2016
    """

    system: str = "ecp"
    service_speed_mps: float = math.inf
    emergency_speed_mps: float = math.inf
    speed_regularisation_mps: float = 0.0
    initiation: str = "front"  # or "locomotives": every locomotive vents the pipe (radio DP)
    remote_delay_s: float = 0.0  # radio delay of the remote locomotives' venting

    def __post_init__(self):
        if self.system not in ("ecp", "pneumatic"):
            raise InputError(f"brake system must be 'ecp' or 'pneumatic', got {self.system!r}")
        if not (math.isfinite(self.remote_delay_s) and self.remote_delay_s >= 0):
            raise InputError(f"brake remote_delay_s must be >= 0 s, got {self.remote_delay_s!r}")
        if self.initiation not in ("front", "locomotives"):
            raise InputError("brake initiation must be 'front' or 'locomotives', got "
                             f"{self.initiation!r}")
        for name in ("service_speed_mps", "emergency_speed_mps"):
            value = getattr(self, name)
            if not value > 0:
                raise InputError(f"brake system {name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class Zone:
    """A kilometre-point interval ``[from_m, to_m]`` and/or a time interval ``[t0_s, t1_s]``
    of one vehicle, with a value. An interval left at its default is empty (never active)."""

    vehicle: int  # 0-based
    from_m: float = math.inf
    to_m: float = -math.inf
    t0_s: float = math.inf
    t1_s: float = -math.inf
    value: float = 0.0


@dataclass(frozen=True)
class TrainModel:
    """Everything the solver needs except the driving schedule and the start state."""

    vehicles: tuple
    connections: np.ndarray  # (n-1, N_PARAMS) coupler rows
    profile: TrackProfile
    brakes: BrakeSystem = field(default_factory=BrakeSystem)
    grade_sampling: str = "centre"  # or "length_average"
    faults: tuple = ()  # Zone: no traction / dynamic brake
    adhesion_zones: tuple = ()  # Zone: adhesion coefficient value
    name: str = ""

    def __post_init__(self):
        if len(self.vehicles) < 1:
            raise InputError("a train needs at least one vehicle")
        if self.connections.shape != (len(self.vehicles) - 1, cp.N_PARAMS):
            raise InputError(f"train '{self.name}': {len(self.vehicles)} vehicles need "
                             f"{len(self.vehicles) - 1} coupler connections, got "
                             f"{self.connections.shape[0]}")
        if self.grade_sampling not in ("centre", "length_average"):
            raise InputError(f"grade_sampling must be 'centre' or 'length_average', got "
                             f"{self.grade_sampling!r}")

    @property
    def n_vehicles(self) -> int:
        return len(self.vehicles)

    @property
    def total_mass_kg(self) -> float:
        return float(sum(v.mass_kg for v in self.vehicles))

    @property
    def length_m(self) -> float:
        return float(sum(v.length_m for v in self.vehicles))

    def locomotive_indices(self) -> list[int]:
        return [i for i, v in enumerate(self.vehicles) if v.kind == "locomotive"]


def connection_params(front: VehicleSpec, rear: VehicleSpec) -> np.ndarray:
    """Coupler row of the connection between *front* and *rear*.

    Same model on both sides: the mean of the two rows (for ``linear_slack`` this is the rule
    of ``docs/measured-run-format.md``: stiffness, damping and slack are the means). Different
    models: the connection behaves as the gear of the wagon side (the softer friction gear of
    a wagon governs a locomotive-wagon connection), else the rear vehicle's.
    """
    if front.coupler_model == rear.coupler_model:
        a, b = front.coupler_params, rear.coupler_params
        same_tables = (a[cp.P_NLOAD] == b[cp.P_NLOAD] and a[cp.P_NUNL] == b[cp.P_NUNL])
        if same_tables:
            row = 0.5 * (a + b)
            row[cp.P_MODEL] = a[cp.P_MODEL]
            row[cp.P_NLOAD] = a[cp.P_NLOAD]
            row[cp.P_NUNL] = a[cp.P_NUNL]
            return row
    if front.kind != "locomotive" and rear.kind == "locomotive":
        return front.coupler_params.copy()
    return rear.coupler_params.copy()


def build_connections(vehicles) -> np.ndarray:
    rows = [connection_params(vehicles[i], vehicles[i + 1]) for i in range(len(vehicles) - 1)]
    return np.array(rows).reshape(len(vehicles) - 1, cp.N_PARAMS)


def linear_slack_row(*, stiffness_n_per_m, damping_ns_per_m, slack_m,
                     stop_deflection_m=math.inf, stop_stiffness_n_per_m=0.0) -> np.ndarray:
    """Coupler row of the ``linear_slack`` model."""
    row = np.zeros(cp.N_PARAMS)
    row[cp.P_MODEL] = cp.MODEL_LINEAR_SLACK
    row[cp.P_K] = stiffness_n_per_m
    row[cp.P_D] = damping_ns_per_m
    row[cp.P_SLACK] = slack_m
    row[cp.P_STOP_DEFL] = stop_deflection_m if math.isfinite(stop_deflection_m) else 1e9
    row[cp.P_STOP_K] = stop_stiffness_n_per_m
    return row
