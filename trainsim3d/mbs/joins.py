"""Plain longitudinal joins between neighbouring 3-D vehicles (until the 3-D couplers exist).

Neighbours are joined by a linear spring-damper between the rear draft key of the front vehicle
and the front draft key of the rear one, acting along the line between the two points:

    F = k (L - L0) + c dL/dt,        L = |p_front_key_of_rear - p_rear_key_of_front|,

with L0 the distance at build time (the join is unstressed in the start position). It carries
the train's longitudinal force and, through its direction, the small lateral component of a
straight bar between two keys; it has no slack, draft-gear hysteresis, swing-angle stop or
friction: those are the coupler issue's (trainsim3d.forces.couplers / coupler_lateral). The
defaults (k = 2e7 N/m, c = 2e5 N s/m) are representative of a draft gear's initial stiffness;
the two-vehicle axial mode of two 100 t wagons then lies at sqrt(2 k / m) / 2 pi = 3.2 Hz,
below the bogie modes, and c damps it at about 16 % of critical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii

from trainsim3d.errors import InputError
from trainsim3d.mbs.system import BodyHandle, MbsModel


@dataclass(frozen=True)
class JoinHandle:
    """A longitudinal join between two bodies (mbs/ only: holds the object index)."""

    name: str
    front_body: BodyHandle
    front_point_m: tuple[float, float, float]
    rear_body: BodyHandle
    rear_point_m: tuple[float, float, float]
    reference_length_m: float
    stiffness_n_per_m: float
    damping_ns_per_m: float
    _object: int


def add_longitudinal_join(model: MbsModel, name: str, *, front_body: BodyHandle,
                          front_point_m, rear_body: BodyHandle, rear_point_m,
                          stiffness_n_per_m: float, damping_ns_per_m: float) -> JoinHandle:
    """Join the front vehicle's rear key (*front_body*, *front_point_m* in body axes) to the
    rear vehicle's front key with a linear spring-damper, unstressed in the current pose."""
    if not (stiffness_n_per_m > 0.0 and math.isfinite(stiffness_n_per_m)):
        raise InputError(f"join {name}: stiffness {stiffness_n_per_m!r} N/m; expected > 0")
    if not (damping_ns_per_m >= 0.0 and math.isfinite(damping_ns_per_m)):
        raise InputError(f"join {name}: damping {damping_ns_per_m!r} N s/m; expected >= 0")
    p0 = model.position(front_body, front_point_m)
    p1 = model.position(rear_body, rear_point_m)
    length = float(np.linalg.norm(p1 - p0))
    if length < 1e-3:
        raise InputError(f"join {name}: the two draft keys coincide ({length:.2e} m apart); "
                         "a spring along their line needs them apart")
    m0 = model.body_marker(front_body, front_point_m)
    m1 = model.body_marker(rear_body, rear_point_m)
    obj = model.mbs.AddObject(eii.ObjectConnectorSpringDamper(
        markerNumbers=[m0, m1], referenceLength=length, stiffness=float(stiffness_n_per_m),
        damping=float(damping_ns_per_m)))
    return JoinHandle(name=name, front_body=front_body,
                      front_point_m=tuple(float(v) for v in front_point_m),
                      rear_body=rear_body, rear_point_m=tuple(float(v) for v in rear_point_m),
                      reference_length_m=length,
                      stiffness_n_per_m=float(stiffness_n_per_m),
                      damping_ns_per_m=float(damping_ns_per_m), _object=int(obj))


def join_force_n(model: MbsModel, join: JoinHandle) -> float:
    """The join's axial force (N, positive in tension) in the current configuration.

    Exudyn gives the force as a vector ``f u`` along ``u``, the unit vector from the first
    marker (front vehicle's rear key) to the second (measured: a spring stretched by 1 m at
    100 N/m with ``u = -x`` gives ``(-100, 0, 0)``, i.e. +100 N along ``u``); the tension is
    ``f = F . u``.
    """
    model.assemble()
    force = np.asarray(model.mbs.GetObjectOutput(join._object, exu.OutputVariableType.Force,
                                                 configuration=exu.ConfigurationType.Current))
    p0 = model.position(join.front_body, join.front_point_m)
    p1 = model.position(join.rear_body, join.rear_point_m)
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    return float(np.dot(force, u))
