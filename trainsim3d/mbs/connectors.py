"""Six-axis spring-dampers between two bodies (or a body and ground), defined in a global frame.

Every suspension element of the wagon is one Exudyn ``ObjectConnectorRigidBodySpringDamper``
between two rigid markers that coincide, point and axes, in the configuration the model is
built in: the element is unstrained there, and its displacement ``d`` and Tait-Bryan rotation
``phi`` (marker 1 relative to marker 0, in marker-0 axes) measure the deflection from it. The
axes are chosen per element so that a free rotation (wheel spin) lies on the marker's z axis;
all other relative rotations stay small.

Sign convention (Exudyn's): the element returns the *spring* force ``f`` (and torque) in marker-0
axes, ``f = K d + D v`` for a linear element; marker 1 receives ``-f`` and marker 0 ``+f``. A
nonlinear law is a callable ``law(d, phi, v, omega, ops) -> (fx, fy, fz, mx, my, mz)`` in the
same convention, evaluated by Exudyn in every Newton iteration, written in the elementary
functions of ``ops`` (:class:`trainsim3d.forces.suspension.ScalarOps`).

Compiled laws (``SolverSettings.compiled_laws``, the default): the law is called once, at
build time, on Exudyn's symbolic scalars (:data:`SYMBOLIC_OPS`); the recorded expression is
Exudyn's symbolic user function, evaluated in C++ with no Python call per evaluation. The
same law with :data:`~trainsim3d.forces.suspension.FLOAT_OPS` is the Python reference
(``compiled_laws=False``); tests compare the two. Measured on three
loaded C80 (30 law elements: wedges, centre plates, side bearings): the Python path cost
5-12 us per call plus Exudyn's argument conversion, about 5 calls per element per step.

Measured pitfall (Exudyn 1.13.6): ``ComputeODE2Eigenvalues`` is wrong for elements with a
``law``: a single body on one law element that returns exactly ``K d`` gave eigenvalues
(-270, -179, 0, 279, 370, 1000) where the same built-in linear element gives (47.5, 48.8, 333,
1000, 1052, 2051) (rad^2/s^2, only the decoupled vertical one agrees). Time integration with
such elements is right (the wagon tests compare it with closed forms), so frequencies are
measured from free decay, not from Exudyn's linearisation.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii
from exudyn.advancedUtilities import CreateSymbolicUserFunction

from trainsim3d.errors import InputError
from trainsim3d.forces.suspension import FLOAT_OPS, ScalarOps
from trainsim3d.mbs.system import BodyHandle, MbsModel

ConnectorLaw = Callable[..., Sequence]
"""``law(d, phi, v, omega, ops)``: the element's spring force and torque in marker-0 axes."""

_esym = exu.symbolic


def _symbolic(value):
    return value if isinstance(value, _esym.Real) else _esym.Real(float(value))


def _symbolic_where(condition, a, b):
    return _esym.IfThenElse(_symbolic(condition), _symbolic(a), _symbolic(b))


def _symbolic_max(a, b):
    return _esym.max(_symbolic(a), _symbolic(b))


def _symbolic_min(a, b):
    return _esym.min(_symbolic(a), _symbolic(b))


SYMBOLIC_OPS = ScalarOps(sqrt=_esym.sqrt, maximum=_symbolic_max, minimum=_symbolic_min,
                         where=_symbolic_where)
"""Exudyn's symbolic scalars: a law called with these records its expression tree."""


@dataclass(frozen=True)
class ConnectorHandle:
    """One six-axis element; ``name`` is unique in the wagon (``"v1_b1_left_wedge"``)."""

    name: str
    _object: int = field(repr=False)


def _local(model: MbsModel, body: BodyHandle | None, point_m: np.ndarray,
           frame: np.ndarray) -> int:
    if body is None:
        return model.ground_marker(point_m, frame)
    rot = model.rotation(body)
    origin = model.position(body)
    return model.body_marker(body, rot.T @ (point_m - origin), rot.T @ frame)


def _matrix(values: Sequence[float], what: str, name: str) -> list[list[float]]:
    diag = np.asarray(values, dtype=float)
    if diag.shape != (6,) or not np.all(np.isfinite(diag)) or np.any(diag < 0.0):
        raise InputError(f"3-D element '{name}': {what} {list(values)!r}; expected six "
                         "non-negative numbers (x, y, z, rx, ry, rz in the element's axes)")
    return np.diag(diag).tolist()


def add_spring_damper(model: MbsModel, bodies: tuple[BodyHandle | None, BodyHandle], *,
                      name: str, point_m: Sequence[float], frame: np.ndarray,
                      stiffness: Sequence[float] = (0.0,) * 6,
                      damping: Sequence[float] = (0.0,) * 6,
                      law: ConnectorLaw | None = None) -> ConnectorHandle:
    """Add a six-axis element between ``bodies = (body0, body1)`` (body0 None: ground).

    ``frame`` (3x3, columns the element's x, y, z axes in global coordinates) and ``point_m``
    define both markers in the current configuration. ``stiffness``/``damping`` are the
    diagonals (N/m, N s/m, N m/rad, N m s/rad) of the linear element; with a ``law`` they are
    ignored and the law gives the whole force, compiled to a symbolic user function when
    ``model.settings.compiled_laws`` (module docstring).
    """
    body0, body1 = bodies
    point = np.asarray(point_m, dtype=float)
    frame = np.asarray(frame, dtype=float)
    m0 = _local(model, body0, point, frame)
    m1 = _local(model, body1, point, frame)
    kwargs = dict(name=name, markerNumbers=[m0, m1],
                  stiffness=_matrix(stiffness, "stiffness", name),
                  damping=_matrix(damping, "damping", name))
    if law is not None:
        if model.settings.compiled_laws:
            kwargs["springForceTorqueUserFunction"] = compiled_user_function(model, law)
        else:
            def user_function(mbs, t, item, displacement, rotation, velocity, angular_velocity,
                              stiffness, damping, rot_j0, rot_j1, offset):
                return [float(v) for v in law(displacement, rotation, velocity,
                                              angular_velocity, FLOAT_OPS)]
            kwargs["springForceTorqueUserFunction"] = user_function
    obj = model.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(**kwargs))
    return ConnectorHandle(name=name, _object=int(obj))


def compiled_user_function(model: MbsModel, law: ConnectorLaw):
    """The law recorded as Exudyn's symbolic ``springForceTorqueUserFunction`` of an
    ``ObjectConnectorRigidBodySpringDamper`` (kept alive by the model: the expression tree
    must outlive the element). Values that change from step to step enter the law as named
    ``exudyn.symbolic.Real`` leaves whose ``SetValue`` the element sees at once."""
    def recorded(mbs, t, itemNumber, displacement, rotation, velocity, angularVelocity,
                 stiffness, damping, rotJ0, rotJ1, offset):
        return [value for value in law(displacement, rotation, velocity, angularVelocity,
                                       SYMBOLIC_OPS)]
    function = CreateSymbolicUserFunction(model.mbs, recorded, "springForceTorqueUserFunction",
                                          itemTypeName="ObjectConnectorRigidBodySpringDamper")
    model.keep_alive(function)
    return function


def element_force(model: MbsModel, element: ConnectorHandle) -> np.ndarray:
    """The element's spring force and torque (6,) in its own axes, current configuration."""
    model.assemble()
    force = model.mbs.GetObjectOutput(element._object, exu.OutputVariableType.ForceLocal)
    torque = model.mbs.GetObjectOutput(element._object, exu.OutputVariableType.TorqueLocal)
    return np.concatenate([np.asarray(force, dtype=float), np.asarray(torque, dtype=float)])


def element_displacement(model: MbsModel, element: ConnectorHandle) -> np.ndarray:
    """The element's displacement (3,) of marker 1 from marker 0, in the element's axes."""
    model.assemble()
    return np.asarray(model.mbs.GetObjectOutput(element._object,
                                                exu.OutputVariableType.DisplacementLocal),
                      dtype=float)
