"""TEST RIG, not product contact: linear springs holding each wheelset where the rails are.

Until the wheel-rail contact element exists, the wagon tests stand each wheelset on a linear
rig: at each wheel, a spring-damper from the axle point above the nominal tread contact point
(on the spin axis, so spin does not move it) to ground, stiff vertically (as a Hertz contact
and rail pad in series, order 1e9 N/m), softer laterally and longitudinally (as rail lateral
stiffness and creep would hold it). It knows nothing of profiles, creep or flange contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trainsim3d.mbs.bogie import SIDES, axle_frame
from trainsim3d.mbs.connectors import ConnectorHandle, add_spring_damper, element_force
from trainsim3d.mbs.system import MbsModel
from trainsim3d.mbs.wheelset import WheelsetHandle

VERTICAL_N_PER_M = 1.0e9
LATERAL_N_PER_M = 2.0e7
LONGITUDINAL_N_PER_M = 2.0e7
DAMPING_NS_PER_M = 2.0e5
SPIN_NM_PER_RAD = 1.0e6


@dataclass(frozen=True)
class Rig:
    wheels: tuple[tuple[WheelsetHandle, str, ConnectorHandle], ...]
    frames: tuple[np.ndarray, ...]

    def total_force_n(self, model: MbsModel) -> np.ndarray:
        """Sum of the rig's forces on the wheelsets, global axes (N)."""
        # the wheelset (marker 1) receives minus the spring force, given in the element axes
        return sum(frame @ -element_force(model, el)[:3]
                   for frame, (_, _, el) in zip(self.frames, self.wheels))

    def wheel_loads_n(self, model: MbsModel) -> dict[str, float]:
        """Vertical force of the rig on each wheel (N, up positive), ``v1_ws1_left`` ..."""
        # element y points down: the spring force along y is the load pressing the rig down
        return {f"v{ws.vehicle}_ws{ws.index}_{side}": float(element_force(model, el)[1])
                for ws, side, el in self.wheels}

    def wheel_lateral_forces_n(self, model: MbsModel) -> dict[str, float]:
        """Lateral force of the rig on each wheel (N, along the axle to the left)."""
        # the wheelset (marker 1) receives minus the spring force; element z is the axle
        return {f"v{ws.vehicle}_ws{ws.index}_{side}": -float(element_force(model, el)[2])
                for ws, side, el in self.wheels}


def add_rig(model: MbsModel, wheelsets, *, vertical_n_per_m: float = VERTICAL_N_PER_M,
            lateral_n_per_m: float = LATERAL_N_PER_M) -> Rig:
    wheels, frames = [], []
    for ws in wheelsets:
        pos = model.position(ws.body)
        rot = model.rotation(ws.body)
        for side, sign in SIDES:
            point = pos + sign * ws.contact_half_spacing_m * rot[:, 1]
            el = add_spring_damper(
                model, (None, ws.body), name=f"rig_{ws.body.name}_{side}", point_m=point,
                frame=axle_frame(rot),
                stiffness=(LONGITUDINAL_N_PER_M, vertical_n_per_m, lateral_n_per_m, 0, 0,
                           SPIN_NM_PER_RAD),
                damping=(DAMPING_NS_PER_M,) * 3 + (0.0,) * 3)
            wheels.append((ws, side, el))
            frames.append(axle_frame(rot))
    return Rig(wheels=tuple(wheels), frames=tuple(frames))
