"""Energy account of a 3-D run: kinetic, potential and strain energy, and every element's work.

An :class:`EnergyAccount` watches an :class:`~trainsim3d.mbs.system.MbsModel` from a start time
to the end of the solve and books, generically from Exudyn's own outputs (no force law is
touched or duplicated):

* **kinetic energy** of every rigid body, translation and rotation,
  ``T = 1/2 m v.v + 1/2 w_b . J w_b`` (``w_b`` the body-frame angular velocity, ``J`` the
  body's inertia tensor about its centre of mass);
* **potential energy** of gravity, ``V = -m g . p`` for every mass-proportional load (bodies
  built without weight, the track masses, have none);
* **strain energy** of the linear six-axis elements (no user function):
  ``U = 1/2 d.K d + o.d`` per element (diagonal stiffness ``K``, displacement and Tait-Bryan
  rotation ``d``, offset ``o``, the preload of a spring built unstrained), and of the linear
  axial spring-dampers (joins, traction rods), ``U = 1/2 k (L - L0)^2 + f0 (L - L0)``;
* the **work absorbed** by every force element, integrated per accepted step with the
  trapezoidal rule from its force and relative velocity,
  ``W = int (f . v_rel + m . w_rel) dt`` for a six-axis element (``f``, ``m`` its spring force
  and torque in marker-0 axes, Exudyn's sign: marker 1 receives ``-f``; ``v_rel``, ``w_rel``
  marker 1 relative to marker 0 in the same axes), ``W = int f dL/dt dt`` for an axial
  spring-damper (tension ``f``, length ``L``), and ``W = -int F . v dt`` for a load
  (force ``F`` at its point, or torque on its body). Wheel-rail contacts, brake shoes, coupler
  keys, wedges, centre plates, side bearings, springs, dampers and track links are all such
  elements, so their dissipation (creep, shoe friction, draft-gear hysteresis and tail
  friction, the suspension's friction) is in ``W``; for a linear element ``W - dU`` is its
  dissipation.

The power at the end of a step is taken with the forces of that step, before the per-step
updates of explicit elements (shoe force, coupler state, held contact forces) change them
(:meth:`~trainsim3d.mbs.system.MbsModel.add_step_observer`), and at the start of the next
with the new ones, so per-step force jumps do not leak into the sum.

Balance: ``dT + dV = -sum W`` (the work-energy theorem). ``closure`` reports
``dT + dV + sum W`` as a fraction of the kinetic energy removed; what stays is the time
integrator's own dissipation (generalized-alpha with spectral radius below 1 damps the
highest modes) and the trapezoid's error.

Elements the account cannot read (user-function loads without values, generic elements with a
force user function, other connector types) are listed in :attr:`EnergyAccount.unaccounted`.

References
----------
PASSENGER_BRAKING, eq. 12 (the brake moment whose work the shoes' elements carry).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu

from trainsim3d.errors import InputError
from trainsim3d.mbs.system import MbsModel

_OVT = exu.OutputVariableType
_CATEGORIES = (
    ("shoe", "brake shoes"), ("_key_", "couplers"), ("wedges", "wedges"),
    ("springs", "load springs"), ("centre_plate", "centre plates"),
    ("side_bearing", "side bearings"), ("primary", "primary suspension"),
    ("secondary", "secondary suspension"), ("traction_rod", "traction rods"),
)


def category(name: str) -> str:
    """The account's category of an element from its builder's name (``v1_ws2_left_shoe``
    -> ``"brake shoes"``); unnamed elements (Exudyn's ``object{N}``) are ``"other"``."""
    for key, label in _CATEGORIES:
        if key in name:
            return label
    if re.fullmatch(r"object\d+", name):
        return "other"
    return re.sub(r"^(v\d+_)?((ws|b)\d+_)?((left|right)_)?", "", name) or "other"


@dataclass
class _Element:
    kind: str       # "connector", "force", "torque", "generic", "generic_user"
    index: int
    label: str
    power_w: float = 0.0
    work_j: float = 0.0
    data: dict = field(default_factory=dict)


def linear_strain_energy_j(stiffness_diag: np.ndarray, offset: np.ndarray,
                           displacement: np.ndarray) -> float:
    """``U = 1/2 d.K d + o.d`` of a linear six-axis element (``d`` = displacement and
    Tait-Bryan rotation in its axes, ``K`` its diagonal stiffness, ``o`` its force offset)."""
    d = np.asarray(displacement, dtype=float)
    return float(0.5 * np.dot(stiffness_diag * d, d) + np.dot(offset, d))


class EnergyAccount:
    """The energy account of *model* from model time *start_s* (see the module docstring).

    Build it after every element is added and before the solve; call :meth:`close` after
    the solve. ``labels`` maps Exudyn object indices to categories for elements without a
    telling name (the wheel-rail contacts).
    """

    def __init__(self, model: MbsModel, *, start_s: float = 0.0,
                 labels: dict[int, str] | None = None) -> None:
        self.model = model
        self.start_s = float(start_s)
        self.unaccounted: list[str] = []
        self._elements: list[_Element] = []
        self._linear: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._axial: list[tuple[int, float, float, float]] = []
        self._bodies: list[tuple[int, float, np.ndarray]] = []
        self._weights: list[tuple[int, float, np.ndarray]] = []
        self._started = False
        self._closed = False
        self.initial: dict[str, float] = {}
        self.final: dict[str, float] = {}
        self._scan(labels or {})
        model.add_step_observer(self._before, self._after)

    # --- what the model holds ------------------------------------------------------------
    def _scan(self, labels: dict[int, str]) -> None:
        mbs = self.model.mbs
        sd = mbs.systemData
        for i in range(sd.NumberOfObjects()):
            obj = mbs.GetObject(i)
            kind = obj["objectType"]
            name = str(obj.get("name", f"object{i}"))
            if kind == "Ground":
                continue
            if kind == "RigidBody":
                com = np.asarray(obj["centerOfMass"], dtype=float)
                if np.any(com != 0.0):
                    self.unaccounted.append(f"{name}: rigid body with its centre of mass off "
                                            "its node")
                j = np.asarray(obj["inertia"], dtype=float)  # xx, yy, zz, yz, xz, xy
                tensor = np.array([[j[0], j[5], j[4]], [j[5], j[1], j[3]], [j[4], j[3], j[2]]])
                self._bodies.append((i, float(obj["mass"]), tensor))
            elif kind == "ConnectorRigidBodySpringDamper":
                # on a ground marker (the rails' anchors, re-placed by a hook each step) the
                # element's axes move between the two phases of a step: read afresh
                m0 = mbs.GetMarker(obj["markerNumbers"][0])
                moving = mbs.GetObject(int(m0.get("bodyNumber", 0)))["objectType"] == "Ground"
                self._elements.append(_Element("connector", i, labels.get(i, category(name)),
                                               data={"moving_axes": moving}))
                if not _has_function(obj.get("springForceTorqueUserFunction", 0)):
                    k = np.diag(np.asarray(obj["stiffness"], dtype=float))
                    if np.any(k != 0.0) or np.any(np.asarray(obj["offset"]) != 0.0):
                        self._linear.append((i, k, np.asarray(obj["offset"], dtype=float)))
            elif kind == "ConnectorSpringDamper" and not _has_function(
                    obj.get("springForceUserFunction", 0)):
                self._elements.append(_Element("axial", i, labels.get(i, category(name))))
                self._axial.append((i, float(obj["stiffness"]), float(obj["referenceLength"]),
                                    float(obj["force"])))
            elif kind == "GenericODE2" and not _has_function(obj.get("forceUserFunction", 0)):
                index = np.concatenate([mbs.GetNodeODE2Index(n) + np.arange(6)
                                        for n in obj["nodeNumbers"]])
                self._elements.append(_Element("generic", i, labels.get(i, "body loads"),
                                               data={"index": index}))
            elif kind == "GenericODE2" and callable(_python_function(
                    obj.get("forceUserFunction", 0))):
                # a user-function element (the wheel-rail contact groups): its generalized
                # force on its nodes' coordinates (on Lie-group nodes the rotation velocities
                # are the body-frame angular velocities, so f . q_t is the power it puts in)
                index = np.concatenate([mbs.GetNodeODE2Index(n) + np.arange(6)
                                        for n in obj["nodeNumbers"]])
                self._elements.append(_Element("generic_user", i,
                                               labels.get(i, category(name)),
                                               data={"index": index,
                                                     "function": _python_function(
                                                         obj["forceUserFunction"])}))
            else:
                self.unaccounted.append(f"{name}: {kind}")
        for i in range(sd.NumberOfLoads()):
            load = mbs.GetLoad(i)
            kind = load["loadType"]
            marker = mbs.GetMarker(load["markerNumber"])
            if kind == "MassProportional":
                body = int(marker["bodyNumber"])
                mass = float(mbs.GetObject(body)["mass"])
                self._weights.append((body, mass, np.asarray(load["loadVector"], dtype=float)))
                continue
            if kind not in ("ForceVector", "TorqueVector") or "bodyNumber" not in marker:
                self.unaccounted.append(f"{load['name']}: {kind} load")
                continue
            local = np.zeros(3)
            if "localHT" in marker:
                local = np.asarray(marker["localHT"], dtype=float)[:3, 3]
            elif "localPosition" in marker:
                local = np.asarray(marker["localPosition"], dtype=float)
            self._elements.append(_Element(
                "force" if kind == "ForceVector" else "torque", i, "loads",
                data={"body": int(marker["bodyNumber"]), "local": local.tolist(),
                      "body_fixed": bool(load.get("bodyFixed", False))}))

    # --- per step -------------------------------------------------------------------------
    def _powers(self, *, kinematics: bool = True) -> None:
        """Each element's absorbed power at the current state and forces. ``kinematics=False``
        reuses the relative velocities read last (the state has not moved since: the hooks
        between the two phases of a step change forces only)."""
        mbs = self.model.mbs
        get = mbs.GetObjectOutput
        body_out = mbs.GetObjectOutputBody
        q_t = None
        for e in self._elements:
            i, k = e.index, e.data
            if e.kind == "connector":
                if kinematics or k["moving_axes"]:
                    k["v"] = get(i, _OVT.VelocityLocal)
                    k["w"] = get(i, _OVT.AngularVelocityLocal)
                e.power_w = float(np.dot(get(i, _OVT.ForceLocal), k["v"])
                                  + np.dot(get(i, _OVT.TorqueLocal), k["w"]))
            elif e.kind == "axial":
                # Exudyn's force vector is the tension along the unit vector from marker 0
                # to marker 1, its velocity the relative velocity of marker 1: f dL/dt
                if kinematics:
                    k["v"] = get(i, _OVT.Velocity)
                e.power_w = float(np.dot(get(i, _OVT.Force), k["v"]))
            elif e.kind == "generic":
                if kinematics:
                    if q_t is None:
                        q_t = np.asarray(mbs.systemData.GetODE2Coordinates_t())
                    k["v"] = q_t[k["index"]]
                force = np.asarray(mbs.GetObjectParameter(i, "forceVector"), dtype=float)
                e.power_w = -float(np.dot(force, k["v"]))
            elif e.kind == "generic_user":
                sd = mbs.systemData
                if q_t is None:
                    q_t = np.asarray(sd.GetODE2Coordinates_t())
                if kinematics:
                    k["v"] = q_t[k["index"]]
                    k["q"] = np.asarray(sd.GetODE2Coordinates())[k["index"]]
                force = np.asarray(k["function"](mbs, sd.GetTime(), i, k["q"], k["v"]),
                                   dtype=float)
                e.power_w = -float(np.dot(force, k["v"]))
            else:
                if kinematics:
                    b = k["body"]
                    if e.kind == "force":
                        k["v"] = body_out(b, _OVT.Velocity, localPosition=k["local"])
                    else:
                        k["v"] = body_out(b, _OVT.AngularVelocityLocal if k["body_fixed"]
                                          else _OVT.AngularVelocity,
                                          localPosition=[0.0, 0.0, 0.0])
                e.power_w = -float(np.dot(np.asarray(mbs.GetLoadValues(i), dtype=float),
                                          k["v"]))

    def _before(self, t_s: float) -> None:
        if not self._started:
            return
        step = self.model.settings.step_s
        start = [e.power_w for e in self._elements]
        self._powers()
        for e, p0 in zip(self._elements, start):
            e.work_j += 0.5 * (p0 + e.power_w) * step

    def _after(self, t_s: float) -> None:
        if not self._started:
            if t_s < self.start_s - 0.5 * self.model.settings.step_s:
                return
            self._started = True
            self.initial = self.energies()
            self._powers()
            return
        self._powers(kinematics=False)

    def close(self) -> "EnergySummary":
        """Book the last step (its end power with its forces) and the final energies."""
        if not self._started:
            raise InputError("energy account: the run never reached the account's start time "
                             f"{self.start_s:g} s")
        if not self._closed:
            self._before(math.nan)
            self.final = self.energies()
            self._closed = True
        return self.summary()

    # --- energies ----------------------------------------------------------------------
    def energies(self) -> dict[str, float]:
        """``kinetic_j`` (with ``rotation_j`` its rotational part), ``potential_j`` and
        ``strain_j`` (linear elements) at the current state."""
        mbs = self.model.mbs
        body_out = mbs.GetObjectOutputBody
        origin = [0.0, 0.0, 0.0]
        kinetic = rotation = 0.0
        for i, mass, tensor in self._bodies:
            v = np.asarray(body_out(i, _OVT.Velocity, localPosition=origin))
            w = np.asarray(body_out(i, _OVT.AngularVelocityLocal, localPosition=origin))
            kinetic += 0.5 * mass * float(v @ v)
            rotation += 0.5 * float(w @ tensor @ w)
        potential = 0.0
        for i, mass, g in self._weights:
            p = np.asarray(body_out(i, _OVT.Position, localPosition=origin))
            potential -= mass * float(g @ p)
        strain = 0.0
        get = mbs.GetObjectOutput
        for i, k, offset in self._linear:
            d = np.concatenate([get(i, _OVT.DisplacementLocal), get(i, _OVT.Rotation)])
            strain += linear_strain_energy_j(k, offset, d)
        for i, k, length, preload in self._axial:
            stretch = float(get(i, _OVT.Distance)) - length
            strain += 0.5 * k * stretch ** 2 + preload * stretch
        return {"kinetic_j": kinetic + rotation, "rotation_j": rotation,
                "potential_j": potential, "strain_j": strain}

    def work_by_category_j(self) -> dict[str, float]:
        """Work absorbed since the start, summed per category (J)."""
        out: dict[str, float] = {}
        for e in self._elements:
            out[e.label] = out.get(e.label, 0.0) + e.work_j
        return out

    def summary(self) -> "EnergySummary":
        a, b = self.initial, self.final or self.energies()
        return EnergySummary(
            kinetic_removed_j=a["kinetic_j"] - b["kinetic_j"],
            potential_change_j=b["potential_j"] - a["potential_j"],
            strain_change_j=b["strain_j"] - a["strain_j"],
            work_j=self.work_by_category_j(), unaccounted=tuple(self.unaccounted))


@dataclass(frozen=True)
class EnergySummary:
    """The account over the run: kinetic energy removed, the potential and linear strain
    energy gained, and the work absorbed per category (J)."""

    kinetic_removed_j: float
    potential_change_j: float
    strain_change_j: float
    work_j: dict[str, float]
    unaccounted: tuple[str, ...] = ()

    @property
    def total_work_j(self) -> float:
        return float(sum(self.work_j.values()))

    @property
    def residual_j(self) -> float:
        """``dT + dV + sum W`` (zero for an exact account): energy the account misses."""
        return -self.kinetic_removed_j + self.potential_change_j + self.total_work_j

    @property
    def closure(self) -> float:
        """The residual as a fraction of the kinetic energy removed."""
        return self.residual_j / self.kinetic_removed_j

    def table(self) -> str:
        rows = [f"kinetic energy removed {self.kinetic_removed_j:12.1f} J",
                f"potential energy gained {self.potential_change_j:11.1f} J",
                f"linear strain gained   {self.strain_change_j:12.1f} J"]
        rows += [f"  work of {k:<22s} {v:12.1f} J" for k, v in sorted(self.work_j.items())]
        rows.append(f"residual {self.residual_j:.1f} J ({100 * self.closure:.3f} % of removed)")
        return "\n".join(rows)


def _has_function(value) -> bool:
    return not (value is None or value == 0 or value == "0")


def _python_function(value):
    """The Python callable of a user-function parameter (Exudyn returns ``{"function": f,
    "type": "Python"}``), or None."""
    if isinstance(value, dict):
        value = value.get("function")
    return value if callable(value) else None


def consist_energy_account(consist, *, start_s: float | None = None) -> EnergyAccount:
    """The account of a built :class:`~trainsim3d.mbs.consist.Consist3d`, from the run's
    ``t = 0`` (the end of the settle) unless *start_s* (model time) is given; its wheel-rail
    contact elements are booked as ``"contacts"``."""
    labels = {}
    for contact in consist.contacts:
        for wheel in (contact.left, contact.right):
            # a connector per wheel(set), or the generic element of the wheel's contact group
            element = wheel._connector if wheel._connector >= 0 else wheel._group.element
            labels[element] = "contacts"
    start = consist.settle_s if start_s is None else float(start_s)
    return EnergyAccount(consist.model, start_s=start, labels=labels)


def shoe_work_j(shoes: Iterable) -> float:
    """The brake shoes' own count of their dissipated work (J), for cross-checks."""
    return float(sum(s.work_j for s in shoes))
