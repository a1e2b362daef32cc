"""Speed holding of a 3-D run without a locomotive: a PI controller at the end draft keys.

A run of wagons alone would coast down under curve and rolling resistance; the engineer's
scenario says "at 60 km/h", so the run holds its start speed. The controller measures the lead
car body's speed along the track tangent, ``v``, and applies the longitudinal force

    F = Kp e + Ki integral(e dt),     e = v_ref - v,

split in halves between the first vehicle's front draft key and the last vehicle's rear draft
key, along the track tangent there (the places where a locomotive's coupler would act). The
gains follow from the closed loop of the whole consist as one mass M,

    M e'' + Kp e' + Ki e = 0   ->   Kp = 2 zeta omega M,   Ki = omega^2 M,

with the natural frequency ``omega`` (default 1 rad/s: slow against the suspension modes,
1-10 Hz, so the controller does not excite them) and damping ratio ``zeta`` (default 1: no
overshoot). For a resistance force F_r appearing at t = 0 the speed error is then

    e(t) = (F_r / M) t exp(-omega t)      (zeta = 1),

largest at t = 1/omega, F_r / (M omega e), and zero in the steady state: a constant curve
resistance costs no speed.

The force of a step is computed from the state at the start of that step (explicit, one step
late); at omega dt = 5e-4 this lag is negligible.

A braked 3-D run does not hold its speed: :mod:`trainsim3d.run3d` refuses a braking
schedule with the controller on.

References
----------
FRANKLIN_2019, section 4.3 (PI control of a first-order plant; second-order closed loop).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import exudyn.itemInterface as eii

from trainsim3d.errors import InputError
from trainsim3d.mbs.system import BodyHandle, MbsModel


@dataclass(frozen=True)
class PiGains:
    """Proportional (N s/m) and integral (N/m) gains of the speed controller."""

    kp_ns_per_m: float
    ki_n_per_m: float


def pi_gains(mass_kg: float, *, natural_frequency_radps: float = 1.0,
             damping_ratio: float = 1.0) -> PiGains:
    """Gains placing the closed-loop poles of a mass *mass_kg* at (omega, zeta).

    ``Kp = 2 zeta omega M``, ``Ki = omega^2 M`` (characteristic ``M s^2 + Kp s + Ki``).
    """
    for key, value in (("mass_kg", mass_kg), ("natural_frequency_radps",
                                              natural_frequency_radps),
                       ("damping_ratio", damping_ratio)):
        if not (value > 0.0 and math.isfinite(value)):
            raise InputError(f"speed controller: {key} = {value!r}; expected > 0")
    return PiGains(kp_ns_per_m=2.0 * damping_ratio * natural_frequency_radps * mass_kg,
                   ki_n_per_m=natural_frequency_radps ** 2 * mass_kg)


class SpeedController:
    """PI speed holding; call :meth:`update` once per step, read :attr:`force_n`.

    Parameters
    ----------
    gains
        From :func:`pi_gains`.
    target_speed_mps
        The speed to hold.
    step_s
        The fixed solver step (the integral's time step).
    """

    def __init__(self, gains: PiGains, *, target_speed_mps: float, step_s: float) -> None:
        self.gains = gains
        self.target_speed_mps = float(target_speed_mps)
        self.step_s = float(step_s)
        self.integral_m = 0.0
        self.force_n = 0.0
        self.enabled = True

    def update(self, speed_mps: float) -> float:
        """Advance the integral by one step with the measured speed; return the new force."""
        if not self.enabled:
            self.force_n = 0.0
            return 0.0
        error = self.target_speed_mps - float(speed_mps)
        self.integral_m += error * self.step_s
        self.force_n = self.gains.kp_ns_per_m * error + self.gains.ki_n_per_m * self.integral_m
        return self.force_n


@dataclass(frozen=True)
class PointForce:
    """A global force applied at a body point, set each step (mbs/ only: holds a load index)."""

    body: BodyHandle
    local_point_m: tuple[float, float, float]
    _load: int


def add_point_force(model: MbsModel, body: BodyHandle,
                    local_point_m=(0.0, 0.0, 0.0)) -> PointForce:
    """A force load at a body point, initially zero; set it with :func:`set_point_force`."""
    marker = model.body_marker(body, local_point_m)
    load = model.mbs.AddLoad(eii.LoadForceVector(markerNumber=marker,
                                                 loadVector=[0.0, 0.0, 0.0]))
    return PointForce(body=body, local_point_m=tuple(float(v) for v in local_point_m),
                      _load=int(load))


def set_point_force(model: MbsModel, force: PointForce, force_n: np.ndarray) -> None:
    """Set the global force vector (N) of *force* for the coming step."""
    model.mbs.SetLoadParameter(force._load, "loadVector",
                               np.asarray(force_n, dtype=float).tolist())


@dataclass(frozen=True)
class PointTorque:
    """A global torque applied to a body, set each step (mbs/ only: holds a load index)."""

    body: BodyHandle
    _load: int


def add_point_torque(model: MbsModel, body: BodyHandle) -> PointTorque:
    """A torque load on *body*, initially zero; set it with :func:`set_point_torque`."""
    marker = model.body_marker(body)
    load = model.mbs.AddLoad(eii.LoadTorqueVector(markerNumber=marker,
                                                  loadVector=[0.0, 0.0, 0.0]))
    return PointTorque(body=body, _load=int(load))


def set_point_torque(model: MbsModel, torque: PointTorque, torque_nm: np.ndarray) -> None:
    """Set the global torque vector (N m) of *torque* for the coming step."""
    model.mbs.SetLoadParameter(torque._load, "loadVector",
                               np.asarray(torque_nm, dtype=float).tolist())


def attach_speed_controller(model: MbsModel, controller: SpeedController, *,
                            lead_body: BodyHandle, tangent: Callable[[], np.ndarray],
                            front: PointForce, rear: PointForce,
                            front_tangent: Callable[[], np.ndarray] | None = None,
                            rear_tangent: Callable[[], np.ndarray] | None = None) -> None:
    """Register the controller as a pre-step hook of *model*.

    Each step: ``v = v_lead . t`` (``tangent()`` gives the current unit track tangent at the
    lead body), ``F = controller.update(v)``, and ``F t_k / 2`` at each of *front* and *rear*,
    ``t_k`` the track tangent at that key (``front_tangent()`` / ``rear_tangent()``; the lead
    body's tangent if not given).
    """

    def hook(t_s: float) -> None:
        t = np.asarray(tangent(), dtype=float)
        speed = float(np.dot(model.velocity(lead_body), t))
        half = 0.5 * controller.update(speed)
        t_front = t if front_tangent is None else np.asarray(front_tangent(), dtype=float)
        t_rear = t if rear_tangent is None else np.asarray(rear_tangent(), dtype=float)
        set_point_force(model, front, half * t_front)
        set_point_force(model, rear, half * t_rear)

    model.add_pre_step(hook)
