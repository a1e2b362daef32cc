"""A wheelset as a rigid body rolling on the track: mass, inertia, spin, tread points.

The body frame is the track frame at the start (x forward, y along the axle to the left, z up);
the wheelset spins about its y axis. Rolling without slip at forward speed ``V`` and nominal
rolling radius ``r0`` needs the spin

    omega = V / r0      (about the axle, i.e. along the track's lateral axis l),

because the contact point, at ``-r0 u`` from the centre, then has zero velocity:
``V t + omega l x (-r0 u) = V t - omega r0 t = 0``.

The handle exposes what later builders need: the body (for suspension connectors and axle
boxes), the nominal rolling radius, and the nominal tread contact points ``(0, +-b, -r0)`` in
body axes, where brake shoes act and contact elements attach.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trainsim3d.errors import InputError
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.track import Alignment


@dataclass(frozen=True)
class WheelsetHandle:
    """A wheelset in a model: its body and nominal geometry.

    ``vehicle`` and ``index`` are 1-based (the consist place and the wheelset's place from the
    vehicle's front), as in the output column names ``v{V}_ws{W}_...``.
    """

    body: BodyHandle
    vehicle: int
    index: int
    radius_m: float
    contact_half_spacing_m: float
    start_s_m: float

    def tread_point_m(self, side: str) -> np.ndarray:
        """Nominal tread contact point of the ``"left"`` or ``"right"`` wheel, body axes."""
        if side not in ("left", "right"):
            raise InputError(f"wheel side '{side}' is not valid; valid: left, right")
        sign = 1.0 if side == "left" else -1.0
        return np.array([0.0, sign * self.contact_half_spacing_m, -self.radius_m])


def add_wheelset(model: MbsModel, alignment: Alignment, *, vehicle: int, index: int, s_m: float,
                 mass_kg: float, roll_yaw_inertia_kgm2: float, spin_inertia_kgm2: float,
                 radius_m: float, contact_half_spacing_m: float, speed_mps: float = 0.0,
                 lateral_m: float = 0.0, yaw_rad: float = 0.0) -> WheelsetHandle:
    """Add a wheelset body on the track at route position ``s_m``, rolling at ``speed_mps``.

    Parameters
    ----------
    model
        The model to add to.
    alignment
        Track centre line; the wheelset centre is placed ``radius_m`` above the running plane
        and ``lateral_m`` to the left of the centre line.
    vehicle, index
        1-based consist place and place from the vehicle's front (naming: ``v{V}_ws{W}``).
    mass_kg, roll_yaw_inertia_kgm2, spin_inertia_kgm2
        Mass, moments of inertia about the roll/yaw axes (x, z) and about the axle (y).
    radius_m, contact_half_spacing_m
        Nominal rolling radius and half the lateral distance between the nominal contact
        points (about 0.75 m on standard gauge).
    speed_mps
        Initial forward speed; the spin is set to roll without slip.
    yaw_rad
        Initial yaw relative to the track (about the track's up axis, nose to the left
        positive); the velocity stays along the track tangent.
    """
    for key, value in (("mass_kg", mass_kg), ("roll_yaw_inertia_kgm2", roll_yaw_inertia_kgm2),
                       ("spin_inertia_kgm2", spin_inertia_kgm2), ("radius_m", radius_m),
                       ("contact_half_spacing_m", contact_half_spacing_m)):
        if not (value > 0.0 and math.isfinite(value)):
            raise InputError(f"wheelset v{vehicle}_ws{index}: {key} = {value!r}; expected > 0")
    position, rotation = track_pose(alignment, s_m, lateral_m=lateral_m, height_m=radius_m)
    if not (math.isfinite(yaw_rad) and abs(yaw_rad) <= 0.05):
        raise InputError(f"wheelset v{vehicle}_ws{index}: yaw_rad = {yaw_rad!r}; expected "
                         "within +-0.05 rad")
    tangent = rotation[:, 0]
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rotation = rotation @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    lateral = rotation[:, 1]
    body = model.add_rigid_body(
        f"v{vehicle}_ws{index}", mass_kg=mass_kg,
        inertia_kgm2=(roll_yaw_inertia_kgm2, spin_inertia_kgm2, roll_yaw_inertia_kgm2),
        position_m=position, rotation=rotation, velocity_mps=speed_mps * tangent,
        angular_velocity_radps=(speed_mps / radius_m) * lateral)
    return WheelsetHandle(body=body, vehicle=vehicle, index=index, radius_m=float(radius_m),
                          contact_half_spacing_m=float(contact_half_spacing_m),
                          start_s_m=float(s_m))
