"""One Exudyn multibody system being built and solved: solver settings, bodies, hooks, checks.

Every 3-D model of trainsim3d is an :class:`MbsModel`. Builders (wheelsets, bogies, wagons,
contact elements, couplers) add bodies and connectors to it and register *pre-step hooks*
(called once per accepted time step with the time at the start of the step) and *samplers*
(called at output times). Exudyn object, node and marker indices stay inside this package:
builders return frozen handles whose index fields are private.

Solver settings are the ones measured for this kind of model (rotation-vector nodes,
generalized-alpha with spectral radius 0.8, Newton tolerances 1e-6, sparse linear solver, one
thread, fixed step 5e-4 s; see the package's measured notes in :mod:`trainsim3d.mbs`).

Divergence: an implicit solve that fails, and any non-finite coordinate (explicit integrators
return NaN and still report success), stops the run with a :class:`~trainsim3d.errors.
SolverError` that names the time, the body and what went wrong; NaN never passes silently.

Time in the hooks: Exudyn calls its pre-step function with the *end* time of the coming step and
calls it again when a step is repeated. :class:`MbsModel` hides both: hooks receive the start
time of each step and run exactly once per accepted step (the model uses fixed steps, no
adaptive step control).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.errors import InputError, SolverError
from trainsim3d.units import G_MPS2

os.environ.setdefault("EXUDYN_SUPPRESS_UI_WINDOW_OPEN", "1")

import exudyn as exu  # noqa: E402  (after the headless switch)
import exudyn.itemInterface as eii  # noqa: E402
import exudyn.utilities as eu  # noqa: E402

EXUDYN_VERSION: str = str(exu.__version__)
"""The Exudyn version the 3-D models run on (for the results' provenance)."""

PreStepHook = Callable[[float], None]
"""``hook(t_s)``: called once per accepted step with the time at the start of that step."""


def rotation_matrices(rotation_vectors: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(n, 3, 3)`` of rotation vectors ``(n, 3)`` (Rodrigues' formula).

    ``R = I + sin(a) K + (1 - cos(a)) K^2`` with ``a = |r|`` and ``K`` the cross-product
    matrix of ``r / a``; ``R = I + [r]x`` below ``a = 1e-12`` (exact to round-off there).
    """
    r = np.asarray(rotation_vectors, dtype=float)
    angle = np.linalg.norm(r, axis=1)
    small = angle < 1e-12
    safe = np.where(small, 1.0, angle)
    axis = r / safe[:, None]
    k = np.zeros((r.shape[0], 3, 3))
    k[:, 0, 1], k[:, 0, 2] = -axis[:, 2], axis[:, 1]
    k[:, 1, 0], k[:, 1, 2] = axis[:, 2], -axis[:, 0]
    k[:, 2, 0], k[:, 2, 1] = -axis[:, 1], axis[:, 0]
    sin = np.where(small, safe, np.sin(angle))[:, None, None]
    one_minus_cos = np.where(small, 0.0, 1.0 - np.cos(angle))[:, None, None]
    out = np.eye(3) + sin * k + one_minus_cos * (k @ k)
    if np.any(small):
        out[small] = np.eye(3) + k[small] * angle[small, None, None]
    return out


@dataclass(frozen=True)
class SolverSettings:
    """Time-integration settings of a 3-D run.

    ``step_s`` is fixed (no adaptive step): the 1-D coupling and the hooks rely on one call per
    step. ``newton_absolute_tolerance`` 1e-4 (Exudyn's scaled residual): with 1e-6 a wheelset
    on Hertz contact and moving rail masses (links of 1e8 N/m) stalled at its residual floor
    in a state at rest (measured); 1e-4 ran, and on rigid track both gave the same wheel loads
    to the 5 digits printed (55.886 kN). ``spectral_radius`` is generalized-alpha's numerical
    damping at infinite frequency. ``connector_jacobian_numerical`` sets Exudyn's numerical
    differentiation of connectors (no effect measured on the contact connectors).
    ``newton_contractivity``: modified Newton takes a new Jacobian when an iteration reduces
    the residual by less than this factor (Exudyn's ``modifiedNewtonContractivity``, default
    0.5). ``compiled_laws``: nonlinear suspension laws as Exudyn symbolic user functions (evaluated
    without Python; :mod:`trainsim3d.mbs.connectors`), else as Python user functions.
    """

    step_s: float = 5e-4
    spectral_radius: float = 0.8
    newton_relative_tolerance: float = 1e-6
    newton_absolute_tolerance: float = 1e-4
    newton_max_iterations: int = 25
    newton_contractivity: float = 0.5
    connector_jacobian_numerical: bool = False
    check_finite_every: int = 20
    compiled_laws: bool = True

    def __post_init__(self) -> None:
        if not (1e-6 <= self.step_s <= 0.01) or not math.isfinite(self.step_s):
            raise InputError(f"3-D solver step_s = {self.step_s!r} s is not valid; expected a "
                             "number between 1e-6 and 0.01 s (5e-4 s is the measured default)")
        if not (0.0 <= self.spectral_radius <= 1.0):
            raise InputError(f"3-D solver spectral_radius = {self.spectral_radius!r} is not "
                             "valid; expected 0..1")
        if not (0.0 < self.newton_contractivity < 1.0):
            raise InputError(f"3-D solver newton_contractivity = {self.newton_contractivity!r} "
                             "is not valid; expected a number between 0 and 1")
        if self.check_finite_every < 1:
            raise InputError("3-D solver check_finite_every must be at least 1 step")


@dataclass(frozen=True)
class BodyHandle:
    """A rigid body of the model. ``name`` is unique in the model (``"v1_ws2"``)."""

    name: str
    mass_kg: float
    _object: int = field(repr=False)
    _node: int = field(repr=False)
    _marker_centre: int = field(repr=False)


class MbsModel:
    """An Exudyn system under construction, then solved once.

    Parameters
    ----------
    settings
        Solver settings.
    gravity_mps2
        Magnitude of gravity, acting along global ``-z``.
    """

    def __init__(self, *, settings: SolverSettings | None = None,
                 gravity_mps2: float = G_MPS2) -> None:
        self.settings = settings or SolverSettings()
        self.gravity_mps2 = float(gravity_mps2)
        self._sc = exu.SystemContainer()
        self._mbs = self._sc.AddSystem()
        self._ground = self._mbs.CreateGround(referencePosition=[0.0, 0.0, 0.0])
        self.bodies: dict[str, BodyHandle] = {}
        self._node_to_body: dict[int, str] = {}
        self._hooks: list[PreStepHook] = []
        self._observers: list[tuple[PreStepHook, PreStepHook]] = []
        self._samplers: list[tuple[float, PreStepHook]] = []
        self._last_step_start = -math.inf
        self._steps_done = 0
        self._failure: str | None = None
        self._stop_reason: str | None = None
        self._assembled = False
        self._kept: list = []
        self._coordinates: tuple[np.ndarray, np.ndarray] | None = None
        self._in_hooks = False
        self._references: dict[int, np.ndarray] = {}
        self._node_index: dict[int, int] = {}
        self._accepted: tuple | None = None

    def keep_alive(self, item) -> None:
        """Hold a reference for the model's lifetime (symbolic user functions' trees)."""
        self._kept.append(item)

    # --- building -------------------------------------------------------------------------
    def add_rigid_body(self, name: str, *, mass_kg: float, inertia_kgm2: Sequence[float],
                       position_m: Sequence[float], rotation: np.ndarray | None = None,
                       velocity_mps: Sequence[float] = (0.0, 0.0, 0.0),
                       angular_velocity_radps: Sequence[float] = (0.0, 0.0, 0.0),
                       graphics: list | None = None, gravity: bool = True) -> BodyHandle:
        """Add a rigid body with a rotation-vector (Lie group) node; return its handle.

        ``inertia_kgm2`` is ``(Ixx, Iyy, Izz)`` about the centre of mass in body axes, or a
        full 3x3 tensor. ``rotation`` is the body-to-global rotation matrix (identity if None);
        ``velocity_mps`` and ``angular_velocity_radps`` are global. ``gravity=False`` leaves
        the body weightless (track masses, whose weight belongs to the track's reference state).
        """
        if name in self.bodies:
            raise InputError(f"3-D model: body name '{name}' is used twice")
        if not (mass_kg > 0.0 and math.isfinite(mass_kg)):
            raise InputError(f"3-D model: body '{name}' mass {mass_kg!r} kg; expected > 0")
        inertia = np.asarray(inertia_kgm2, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)) or \
                np.any(np.linalg.eigvalsh(0.5 * (inertia + inertia.T)) <= 0.0):
            raise InputError(f"3-D model: body '{name}' inertia {inertia_kgm2!r}; expected "
                             "three positive moments (kg m^2) or a positive-definite 3x3 tensor")
        rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        self._assembled = False
        obj = self._mbs.CreateRigidBody(
            inertia=eu.RigidBodyInertia(mass=float(mass_kg), inertiaTensor=inertia),
            referencePosition=[float(v) for v in position_m],
            referenceRotationMatrix=rot,
            initialVelocity=[float(v) for v in velocity_mps],
            initialAngularVelocity=[float(v) for v in angular_velocity_radps],
            gravity=[0.0, 0.0, -self.gravity_mps2 if gravity else 0.0],
            nodeType=exu.NodeType.RotationRotationVector,
            graphicsDataList=graphics or [])
        node = int(self._mbs.GetObject(obj)["nodeNumber"])
        marker = self._rigid_marker(int(obj), (0.0, 0.0, 0.0), None)
        handle = BodyHandle(name=name, mass_kg=float(mass_kg), _object=int(obj), _node=node,
                            _marker_centre=int(marker))
        self.bodies[name] = handle
        self._node_to_body[node] = name
        return handle

    def body_marker(self, body: BodyHandle, local_position_m: Sequence[float] = (0.0, 0.0, 0.0),
                    local_rotation: np.ndarray | None = None) -> int:
        """A rigid marker on *body* at a local point with a local frame (index, mbs/ only).

        ``local_rotation`` maps marker axes to body axes (identity if None). Connectors between
        two such markers act in the marker frames: put a free axis (wheel spin) on marker z.
        """
        return self._rigid_marker(body._object, local_position_m, local_rotation)

    def _rigid_marker(self, obj: int, position_m, rotation) -> int:
        self._assembled = False
        rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        ht = exu.HT(rotation=rot.tolist(), translation=[float(v) for v in position_m])
        return int(self._mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=obj, localHT=ht)))

    def set_initial_velocity(self, body: BodyHandle, *, velocity_mps: Sequence[float],
                             angular_velocity_radps: Sequence[float]) -> None:
        """Replace a body's initial velocity and angular velocity (both global), before solving.

        For perturbed starts (a kick to excite a mode); the node stores the angular velocity in
        body axes, so it is rotated with the body's current orientation.
        """
        rot = self.rotation(body)
        local = rot.T @ np.asarray(angular_velocity_radps, dtype=float)
        values = [float(v) for v in velocity_mps] + [float(v) for v in local]
        self._mbs.SetNodeParameter(body._node, "initialVelocities", values)
        self._assembled = False

    def ground_marker(self, position_m: Sequence[float] = (0.0, 0.0, 0.0),
                      rotation: np.ndarray | None = None) -> int:
        """A rigid marker fixed to ground at a global point and frame (index, mbs/ only)."""
        return self._rigid_marker(self._ground, position_m, rotation)

    def add_force(self, body: BodyHandle, force_n: Callable[[float], Sequence[float]], *,
                  local_position_m: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """Apply the global force ``force_n(t_s)`` (N, 3 components) at a body point."""
        marker = self._mbs.AddMarker(eii.MarkerBodyPosition(
            bodyNumber=body._object, localPosition=[float(v) for v in local_position_m]))
        self._assembled = False
        self._mbs.AddLoad(eii.LoadForceVector(
            markerNumber=marker, loadVector=[0.0, 0.0, 0.0], bodyFixed=False,
            loadVectorUserFunction=lambda mbs, t, load: [float(v) for v in force_n(t)]))

    def add_torque(self, body: BodyHandle, torque_nm: Callable[[float], Sequence[float]], *,
                   body_fixed: bool = True) -> None:
        """Apply the torque ``torque_nm(t_s)`` (N m, 3 components in body axes, or global
        axes with ``body_fixed=False``) to a body."""
        marker = self._rigid_marker(body._object, (0.0, 0.0, 0.0), None)
        self._mbs.AddLoad(eii.LoadTorqueVector(
            markerNumber=marker, loadVector=[0.0, 0.0, 0.0], bodyFixed=bool(body_fixed),
            loadVectorUserFunction=lambda mbs, t, load: [float(v) for v in torque_nm(t)]))

    def add_spring_to_ground(self, body: BodyHandle, *, stiffness: Sequence[float],
                             damping: Sequence[float],
                             local_rotation: np.ndarray | None = None) -> None:
        """A 6-axis spring-damper between a body and ground at the body's current pose.

        ``stiffness``/``damping`` are the diagonals (3 translations N/m, 3 Tait-Bryan angles
        N m/rad) in the joint axes, which are the body axes turned by ``local_rotation``; keep
        a free large rotation (wheel spin) on the joint's third axis.
        """
        rot = np.eye(3) if local_rotation is None else np.asarray(local_rotation, dtype=float)
        position = self.position(body)
        ground = self.ground_marker(position, self.rotation(body) @ rot)
        marker = self._rigid_marker(body._object, (0.0, 0.0, 0.0), rot)
        self._mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[ground, marker], stiffness=np.diag(stiffness).tolist(),
            damping=np.diag(damping).tolist(),
            visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))

    def add_generalized_force(self, bodies: Sequence[BodyHandle],
                              function: Callable[[float, np.ndarray, np.ndarray], np.ndarray]
                              ) -> None:
        """One force element over several bodies: ``function(t_s, q, q_t)`` returns the
        generalized forces of all their coordinates at once (an ``ObjectGenericODE2``).

        Per body (rotation-vector nodes) the six coordinates are the displacement from the
        reference position and the rotation vector added to the reference one (rotation matrix
        by Rodrigues' formula of their sum, see :meth:`reference_coordinates`), their rates the
        global velocity and the *body-frame* angular velocity; the generalized forces are the
        global force and the body-frame moment. Exudyn differentiates the element numerically
        over all its coordinates.
        """
        nodes = [b._node for b in bodies]
        size = 6 * len(nodes)
        zero = np.zeros((size, size))
        self._assembled = False
        self._mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=nodes, massMatrix=zero, stiffnessMatrix=zero, dampingMatrix=zero,
            forceVector=[0.0] * size,
            forceUserFunction=lambda mbs, t, index, q, q_t: function(t, np.asarray(q),
                                                                      np.asarray(q_t))))

    def add_body_loads(self, bodies: Sequence[BodyHandle]) -> int:
        """Forces and moments on several bodies' centres, set as one vector each step with
        :meth:`set_body_loads` (one ``ObjectGenericODE2`` without matrices: one Exudyn call
        per step for all of them, where a load per body and direction took one call each;
        measured 25 against 100 us per step for 21 bodies). Returns its index (mbs/ only)."""
        empty = exu.MatrixContainer()
        self._assembled = False
        return int(self._mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=[b._node for b in bodies], massMatrix=empty, stiffnessMatrix=empty,
            dampingMatrix=empty, forceVector=[0.0] * (6 * len(bodies)))))

    def set_body_loads(self, loads: int, rotations: np.ndarray, forces_n: np.ndarray,
                       moments_nm: np.ndarray) -> None:
        """Set the global forces ``(n, 3)`` and global moments ``(n, 3)`` of :meth:`add_body_loads`
        for the coming step; ``rotations`` ``(n, 3, 3)`` are the bodies' current rotation
        matrices (the element takes the moment in body axes, ``R^T M``)."""
        body_moments = np.einsum("kji,kj->ki", rotations, moments_nm)
        vector = np.concatenate([forces_n, body_moments], axis=1)
        self._mbs.SetObjectParameter(loads, "forceVector", vector.ravel().tolist())

    def reference_coordinates(self, body: BodyHandle) -> np.ndarray:
        """Reference position (3) and rotation vector (3) of a body's node."""
        return np.asarray(self._mbs.GetNodeParameter(body._node, "referenceCoordinates"),
                          dtype=float)

    @property
    def mbs(self):
        """The Exudyn ``MainSystem`` (for builders inside :mod:`trainsim3d.mbs` only)."""
        return self._mbs

    def add_pre_step(self, hook: PreStepHook) -> None:
        """Register ``hook(t_s)``, called once per accepted step, in registration order."""
        self._hooks.append(hook)

    def add_step_observer(self, before: PreStepHook, after: PreStepHook) -> None:
        """Register an observer of every accepted step: ``before(t_s)`` runs ahead of all
        samplers and hooks (the forces of the step just finished still set), ``after(t_s)``
        behind them (the forces of the coming step set). For energy accounts that integrate
        force times velocity across the per-step updates of explicit elements."""
        self._observers.append((before, after))

    def add_sampler(self, interval_s: float, sampler: PreStepHook) -> None:
        """Register ``sampler(t_s)``, called at t = 0, interval, 2 interval, ... and at the end."""
        if not (interval_s > 0.0 and math.isfinite(interval_s)):
            raise InputError(f"3-D output interval {interval_s!r} s; expected > 0")
        self._samplers.append((float(interval_s), sampler))

    def request_stop(self, reason: str) -> None:
        """End the running solve after the current step without an error (an event reached:
        a flange climbed, a target speed met); :attr:`stop_reason` keeps *reason*."""
        self._stop_reason = str(reason)

    @property
    def stop_reason(self) -> str | None:
        """Why the last solve ended early (``None`` if it ran to its end time)."""
        return self._stop_reason

    def assemble(self) -> None:
        """Make the system consistent (done by :meth:`solve` and the state accessors)."""
        if not self._assembled:
            self._mbs.SetPreStepUserFunction(self._pre_step)
            self._mbs.Assemble()
            self._assembled = True
            self._node_index.clear()

    # --- state access (for hooks and outputs) --------------------------------------------
    def step_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """All ODE2 coordinates and their rates (current configuration), read once per step.

        Inside the pre-step hooks the two arrays are read on the first call and shared by every
        hook of that step (read-only: do not modify them); elsewhere they are read afresh.
        Per body (rotation-vector node, see :meth:`node_index`) the six coordinates are the
        displacement from the reference position and the increment of the rotation vector,
        their rates the global velocity and the body-frame angular velocity.
        """
        if self._coordinates is not None:
            return self._coordinates
        sd = self._mbs.systemData
        coordinates = (np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t()))
        if self._in_hooks:
            self._coordinates = coordinates
        return coordinates

    def body_kinematics(self, bodies: Sequence[BodyHandle]
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Positions ``(n, 3)``, rotation matrices ``(n, 3, 3)``, velocities ``(n, 3)`` and
        global angular velocities ``(n, 3)`` of the bodies' centres, from
        :meth:`step_coordinates` in a few vectorised operations (no per-body Exudyn call; the
        same values as :meth:`position`, :meth:`rotation`, :meth:`velocity` and
        :meth:`angular_velocity`). The rotation is Rodrigues' formula of the reference rotation
        vector plus the coordinates' increment (:func:`rotation_matrices`).
        """
        q, q_t = self.step_coordinates()
        index = np.array([self.node_index(b) for b in bodies], dtype=int)[:, None] + np.arange(6)
        reference = np.array([self._reference(b) for b in bodies])
        coordinates = reference + q[index]
        rot = rotation_matrices(coordinates[:, 3:])
        rates = q_t[index]
        omega = np.einsum("kij,kj->ki", rot, rates[:, 3:])
        return coordinates[:, :3], rot, rates[:, :3], omega

    def _reference(self, body: BodyHandle) -> np.ndarray:
        ref = self._references.get(body._node)
        if ref is None:
            ref = self._references[body._node] = self.reference_coordinates(body)
        return ref

    def node_index(self, body: BodyHandle) -> int:
        """Index of a body's first ODE2 coordinate in :meth:`step_coordinates` (cached)."""
        index = self._node_index.get(body._node)
        if index is None:
            self.assemble()
            index = self._node_index[body._node] = int(self._mbs.GetNodeODE2Index(body._node))
        return index

    def position(self, body: BodyHandle, local_m: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Global position of a body point (current configuration)."""
        self.assemble()
        return np.asarray(self._mbs.GetObjectOutputBody(
            body._object, exu.OutputVariableType.Position, localPosition=list(local_m),
            configuration=exu.ConfigurationType.Current))

    def velocity(self, body: BodyHandle, local_m: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Global velocity of a body point (current configuration)."""
        self.assemble()
        return np.asarray(self._mbs.GetObjectOutputBody(
            body._object, exu.OutputVariableType.Velocity, localPosition=list(local_m),
            configuration=exu.ConfigurationType.Current))

    def rotation(self, body: BodyHandle) -> np.ndarray:
        """Body-to-global rotation matrix (current configuration)."""
        self.assemble()
        return np.asarray(self._mbs.GetObjectOutputBody(
            body._object, exu.OutputVariableType.RotationMatrix,
            localPosition=[0.0, 0.0, 0.0],
            configuration=exu.ConfigurationType.Current)).reshape(3, 3)

    def angular_velocity(self, body: BodyHandle) -> np.ndarray:
        """Global angular velocity (current configuration)."""
        self.assemble()
        return np.asarray(self._mbs.GetObjectOutputBody(
            body._object, exu.OutputVariableType.AngularVelocity,
            localPosition=[0.0, 0.0, 0.0], configuration=exu.ConfigurationType.Current))

    # --- solving --------------------------------------------------------------------------
    def _simulation_settings(self, end_time_s: float):
        s = self.settings
        ss = exu.SimulationSettings()
        ti = ss.timeIntegration
        ti.endTime = float(end_time_s)
        ti.numberOfSteps = max(1, int(round(end_time_s / s.step_s)))
        ti.adaptiveStep = False
        ti.verboseMode = 0
        ti.generalizedAlpha.spectralRadius = s.spectral_radius
        ti.newton.relativeTolerance = s.newton_relative_tolerance
        ti.newton.absoluteTolerance = s.newton_absolute_tolerance
        ti.newton.maxIterations = s.newton_max_iterations
        ti.newton.modifiedNewtonContractivity = s.newton_contractivity
        ti.newton.numericalDifferentiation.forODE2Connectors = s.connector_jacobian_numerical
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ss.parallel.numberOfThreads = 1
        ss.solution.file.write = False
        ss.solution.sensors.writePeriod = 1e9
        ss.show.computationTime = False
        ss.show.statistics = False
        return ss

    def _first_non_finite_body(self) -> str | None:
        q = np.asarray(self._mbs.systemData.GetODE2Coordinates())
        v = np.asarray(self._mbs.systemData.GetODE2Coordinates_t())
        if np.all(np.isfinite(q)) and np.all(np.isfinite(v)):
            return None
        for node, name in self._node_to_body.items():
            idx = self._mbs.GetNodeODE2Index(node)
            n = len(self._mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))
            if not (np.all(np.isfinite(q[idx:idx + n])) and np.all(np.isfinite(v[idx:idx + n]))):
                return name
        return "(a node that is not a named body)"

    def failure_report(self) -> str:
        """What moved in the step that failed: the body whose velocity and the connector
        element whose force changed most from the last accepted state to the solver's last
        iterate (both named), for the divergence message. Elements are evaluated at both
        states (their committed per-step state is the same in both); the current state is
        restored afterwards. Returns ``""`` when there is no accepted step to compare with or
        the state cannot be read."""
        if self._accepted is None:
            return ""
        t0, q0, v0 = self._accepted
        sd = self._mbs.systemData
        current = exu.ConfigurationType.Current
        try:
            q1, v1 = sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t()
            elements = self._element_forces()
            sd.SetODE2Coordinates(q0, configuration=current)
            sd.SetODE2Coordinates_t(v0, configuration=current)
            before = self._element_forces()
            sd.SetODE2Coordinates(q1, configuration=current)
            sd.SetODE2Coordinates_t(v1, configuration=current)
        except Exception:  # the state itself may be unreadable after a failure
            return ""
        dv = np.asarray(v1, dtype=float) - np.asarray(v0, dtype=float)
        worst_body, worst_dv = "", -1.0
        for node, name in self._node_to_body.items():
            idx = self._mbs.GetNodeODE2Index(node)
            change = float(np.linalg.norm(dv[idx:idx + 3]))
            if not math.isfinite(change):
                change = math.inf
            if change > worst_dv:
                worst_body, worst_dv = name, change
        parts = [f"in the failing step from t = {t0:.4f} s"]
        if worst_body:
            parts.append(f"the largest velocity change is of body '{worst_body}' "
                         f"({worst_dv:.3g} m/s)")
        jumps = []
        for name, force in elements.items():
            if name in before:
                change = float(np.max(np.abs(force - before[name])))
                jumps.append((change if math.isfinite(change) else math.inf, name))
        if jumps:
            change, name = max(jumps)
            parts.append(f"the largest force change is of element '{name}' "
                         f"({1e-3 * change:.4g} kN or kN m)")
        return ", ".join(parts)

    def _element_forces(self) -> dict[str, np.ndarray]:
        """Force and torque (local axes) of every connector element with those outputs."""
        out = {}
        ovt = exu.OutputVariableType
        for index in range(self._mbs.systemData.NumberOfObjects()):
            obj = self._mbs.GetObject(index)
            if not str(obj.get("objectType", "")).startswith("Connector"):
                continue
            try:
                force = np.asarray(self._mbs.GetObjectOutput(index, ovt.ForceLocal), dtype=float)
                torque = np.asarray(self._mbs.GetObjectOutput(index, ovt.TorqueLocal),
                                    dtype=float)
            except Exception:  # an element without these outputs
                continue
            out[str(obj.get("name", index))] = np.concatenate([force.ravel(), torque.ravel()])
        return out

    def _pre_step(self, mbs, t_end: float) -> bool:
        t0 = t_end - self.settings.step_s
        if t0 <= self._last_step_start + 0.25 * self.settings.step_s:
            return True  # the same step repeated: hooks ran for it already
        self._last_step_start = t0
        self._steps_done += 1
        sd = mbs.systemData
        # the converged state this step starts from (what failure_report compares against)
        q, q_t = np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t())
        self._accepted = (t0, q, q_t)
        if self._steps_done % self.settings.check_finite_every == 0:
            bad = self._first_non_finite_body()
            if bad is not None:
                self._failure = f"non-finite coordinates of body '{bad}'"
                return False
        self._in_hooks = True
        self._coordinates = (q, q_t)  # shared read-only by this step's hooks
        try:
            for before, _ in self._observers:
                before(t0)
            for interval, sampler in self._samplers:
                k = round(t0 / interval)
                if abs(t0 - k * interval) < 0.5 * self.settings.step_s:
                    sampler(t0)
            for hook in self._hooks:
                hook(t0)
            for _, after in self._observers:
                after(t0)
        except SolverError as exc:
            self._failure = str(exc)
            return False
        finally:
            self._in_hooks = False
            self._coordinates = None
        return self._stop_reason is None

    def solver_statistics(self) -> dict[str, int]:
        """Counters of the last solve: ``steps``, ``newton_iterations`` and ``jacobians``
        (Jacobian updates of the modified Newton method), all over the whole solve."""
        solver = self._mbs.sys.get("dynamicSolver")
        if solver is None:
            return {"steps": 0, "newton_iterations": 0, "jacobians": 0}
        it = solver.it
        return {"steps": int(it.currentStepIndex) - 1 if it.currentStepIndex > 0 else 0,
                "newton_iterations": int(it.newtonStepsCount),
                "jacobians": int(it.newtonJacobiCount)}

    def solve(self, end_time_s: float) -> None:
        """Integrate from t = 0 to *end_time_s* with the fixed-step generalized-alpha solver.

        Raises
        ------
        SolverError
            When Newton does not converge, a hook reports a failure, or a coordinate becomes
            non-finite; the message names the time and the body.
        """
        if not (end_time_s > 0.0 and math.isfinite(end_time_s)):
            raise InputError(f"3-D run duration {end_time_s!r} s; expected > 0")
        self.assemble()
        settings = self._simulation_settings(end_time_s)
        try:
            ok = self._mbs.SolveDynamic(settings,
                                        solverType=exu.DynamicSolverType.GeneralizedAlpha)
        except (RuntimeError, ValueError) as exc:
            ok = False
            if self._stop_reason is None:
                self._failure = self._failure or f"the solver stopped: {str(exc).splitlines()[0]}"
        t_now = float(self._mbs.systemData.GetTime())
        if self._stop_reason is not None and self._failure is None:
            return
        if self._failure is None and not ok:
            self._failure = "Newton iterations did not converge"
        if self._failure is None:
            bad = self._first_non_finite_body()
            if bad is not None:
                self._failure = f"non-finite coordinates of body '{bad}'"
        if self._failure is not None:
            where = self.failure_report()
            raise SolverError(f"3-D solve diverged at t = {t_now:.4f} s: {self._failure} "
                              f"(step {self.settings.step_s:g} s)" + (f"; {where}" if where
                                                                     else ""))
        for interval, sampler in self._samplers:
            k = round(t_now / interval)
            if abs(t_now - k * interval) < 0.5 * self.settings.step_s:
                sampler(t_now)
