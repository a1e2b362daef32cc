"""A three-piece freight bogie on Exudyn: bolster, two side frames, two wheelsets with spin.

Bodies (names ``v{V}_b{B}_bolster``, ``v{V}_b{B}_side_frame_{left|right}``, wheelsets
``v{V}_ws{W}`` from :func:`~trainsim3d.mbs.wheelset.add_wheelset`), all placed by route position
with :func:`~trainsim3d.mbs.placement.track_pose` (curves and cant), unstrained as built.

Elements (six-axis, :mod:`trainsim3d.mbs.connectors`; force laws from
:mod:`trainsim3d.forces.suspension`):

``primary`` (4 per bogie)
    adapter and rubber pad at each axle box between side frame and wheelset, linear, with the
    wheel spin free (element z along the axle); stiffness per pad as the data give it.
``springs`` (2)
    the load-spring nest group of a side between side frame and bolster, linear: vertical
    ``n k_v``, shear ``n k_s`` along and across, and the group's rotational stiffness from its
    plan size ``L x W`` (roll ``n k_v W^2/12``, pitch ``n k_v L^2/12``, yaw
    ``n k_s (L^2 + W^2)/12``, the nests spread uniformly over the group).
``wedges`` (2)
    the friction wedges of a side, at the same point: their control springs (``n_w k_c``,
    linear) and the column friction of :func:`~trainsim3d.forces.suspension.
    wedge_friction_force_n` against vertical and lateral slip of the bolster on the side frame,
    with the normal force from the control-spring force through the wedge balance, so the
    damping rises with the load.

Not modelled (known): the wedges' longitudinal contact stiffness and the bogie's warp (lozenge)
stiffness (bolster and side frames are held longitudinally by the spring shear only), two-stage
(tare/loaded) spring nests, gaps and stops between bolster and side frame (lateral stops), the
cross-bracing bar. Regularised friction has no true stick: under a sustained load ``F`` below
the limit ``F_max`` a joint creeps at about ``v_eps F / F_max`` (measured: the body slides down
an 80 mm cant inside the 3 mm bowl clearance at about 2.5 mm/s until it rests on the rim).

References
----------
TRAIN_TRACK_2016, section 4 (freight wagon: car body, side frames, bolsters, wheelsets).
CURVING_BRAKING, section 3 (C80 on ZK6 three-piece bogies: rubber pads, coil springs,
    friction wedges, side bearings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trainsim3d.forces.suspension import FLOAT_OPS, wedge_friction_force_n
from trainsim3d.mbs.connectors import (ConnectorHandle, add_spring_damper, element_displacement,
                                       element_force)
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.mbs.wheelset import WheelsetHandle, add_wheelset
from trainsim3d.params.mbs import MbsWagon
from trainsim3d.track import Alignment

SIDES = (("left", 1.0), ("right", -1.0))


def axle_frame(rotation: np.ndarray) -> np.ndarray:
    """Element axes with z along the axle: x forward, y down, z to the left (right-handed)."""
    tangent, lateral, up = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    return np.column_stack([tangent, -up, lateral])


@dataclass(frozen=True)
class BogieHandle:
    """A bogie of a wagon: its bodies and elements. ``index`` 1 is the front bogie."""

    vehicle: int
    index: int
    centre_s_m: float
    bolster: BodyHandle
    side_frames: tuple[BodyHandle, BodyHandle]
    wheelsets: tuple[WheelsetHandle, WheelsetHandle]
    primary: tuple[ConnectorHandle, ...]
    springs: tuple[ConnectorHandle, ConnectorHandle]
    wedges: tuple[ConnectorHandle, ConnectorHandle]

    @property
    def prefix(self) -> str:
        return f"v{self.vehicle}_b{self.index}"

    def sample(self, model: MbsModel) -> dict[str, float]:
        """Suspension deflections (mm, compression positive) and wedge forces (kN)."""
        out: dict[str, float] = {}
        for (side, _), spring, wedge in zip(SIDES, self.springs, self.wedges):
            out[f"{self.prefix}_{side}_spring_defl_mm"] = \
                -1e3 * float(element_displacement(model, spring)[2])
            force = element_force(model, wedge)
            out[f"{self.prefix}_{side}_wedge_Fz_kN"] = -1e-3 * float(force[2])
        for element in self.primary:
            # element y points down: the wheelset rising against the side frame (-y) compresses
            out[f"{element.name}_defl_mm"] = -1e3 * float(element_displacement(model, element)[1])
        return out


def _wedge_law(wagon: MbsWagon):
    w = wagon.wedge
    k_control = w.per_side * w.control_spring_stiffness_n_per_m

    def law(d, phi, v, omega, ops=FLOAT_OPS):
        # linear both ways (the control springs stay compressed in service); a kink at the
        # unloaded build state would leave Newton without stiffness there
        control_n = -k_control * d[2]
        fy, fz = wedge_friction_force_n(v[2], control_n / max(w.per_side, 1),
                                        wedge_angle_rad=w.angle_rad,
                                        column_friction=w.column_friction,
                                        slope_friction=w.slope_friction,
                                        regularisation_speed_mps=w.regularisation_speed_mps,
                                        lateral_velocity_mps=v[1], ops=ops)
        # spring convention: the bolster (marker 1) receives minus the returned force
        return (0.0, -w.per_side * fy, -control_n - w.per_side * fz, 0.0, 0.0, 0.0)
    return law


def add_bogie(model: MbsModel, alignment: Alignment, *, wagon: MbsWagon, vehicle: int,
              index: int, s_m: float, first_wheelset: int, speed_mps: float = 0.0,
              scene: Scene | None = None) -> BogieHandle:
    """Add a three-piece bogie centred at route position ``s_m`` (plan metres), facing +s.

    ``first_wheelset`` is the 1-based place (from the vehicle's front) of its leading wheelset.
    With a *scene*, simple shapes of its bodies are registered for the pictures.
    """
    name = f"v{vehicle}_b{index}"
    half_base = 0.5 * wagon.bogie.wheelbase_m
    wheelsets = tuple(
        add_wheelset(model, alignment, vehicle=vehicle, index=first_wheelset + k,
                     s_m=s_m + sign * half_base, mass_kg=wagon.wheelset.mass_kg,
                     roll_yaw_inertia_kgm2=wagon.wheelset.roll_yaw_inertia_kgm2,
                     spin_inertia_kgm2=wagon.wheelset.spin_inertia_kgm2,
                     radius_m=wagon.wheelset.radius_m,
                     contact_half_spacing_m=wagon.wheelset.contact_half_spacing_m,
                     speed_mps=speed_mps)
        for k, sign in enumerate((1.0, -1.0)))
    pos, rot = track_pose(alignment, s_m, height_m=wagon.bolster.cg_height_m)
    # running along the curve: yaw rate V kappa about the track normal, and points left of the
    # centre line slower by the factor (1 - kappa y)
    kappa = float(alignment.curvature(float(s_m)))
    yaw_rate = speed_mps * kappa * rot[:, 2]
    bolster = model.add_rigid_body(f"{name}_bolster", mass_kg=wagon.bolster.mass_kg,
                                   inertia_kgm2=wagon.bolster.inertia_kgm2, position_m=pos,
                                   rotation=rot, velocity_mps=speed_mps * rot[:, 0],
                                   angular_velocity_radps=yaw_rate)
    hs = wagon.side_frame.half_spacing_m
    side_frames = []
    for side, sign in SIDES:
        pos, rot = track_pose(alignment, s_m, lateral_m=sign * hs,
                              height_m=wagon.side_frame.cg_height_m)
        side_frames.append(model.add_rigid_body(
            f"{name}_side_frame_{side}", mass_kg=wagon.side_frame.mass_kg,
            inertia_kgm2=wagon.side_frame.inertia_kgm2, position_m=pos, rotation=rot,
            velocity_mps=speed_mps * (1.0 - kappa * sign * hs) * rot[:, 0],
            angular_velocity_radps=yaw_rate))
    p = wagon.primary
    pad_k = (p.stiffness_x_n_per_m, p.stiffness_z_n_per_m, p.stiffness_y_n_per_m,
             p.roll_stiffness_nm_per_rad, p.yaw_stiffness_nm_per_rad, 0.0)
    pad_c = (p.damping_ns_per_m,) * 3 + (0.0,) * 3
    primary = []
    for ws in wheelsets:
        pos, rot = track_pose(alignment, ws.start_s_m, height_m=wagon.wheelset.radius_m)
        for (side, sign), frame_body in zip(SIDES, side_frames):
            primary.append(add_spring_damper(
                model, (frame_body, ws.body), name=f"v{vehicle}_ws{ws.index}_{side}_primary",
                point_m=pos + sign * hs * rot[:, 1], frame=axle_frame(rot),
                stiffness=pad_k, damping=pad_c))
    ls = wagon.load_springs
    n_kv, n_ks = ls.side_vertical_stiffness_n_per_m, ls.side_shear_stiffness_n_per_m
    spring_k = (n_ks, n_ks, n_kv, n_kv * ls.group_width_m ** 2 / 12.0,
                n_kv * ls.group_length_m ** 2 / 12.0,
                n_ks * (ls.group_length_m ** 2 + ls.group_width_m ** 2) / 12.0)
    spring_c = (ls.damping_ns_per_m,) * 3 + (0.0,) * 3
    springs, wedges = [], []
    for (side, sign), frame_body in zip(SIDES, side_frames):
        pos, rot = track_pose(alignment, s_m, lateral_m=sign * hs, height_m=ls.height_m)
        springs.append(add_spring_damper(model, (frame_body, bolster),
                                         name=f"{name}_{side}_springs", point_m=pos, frame=rot,
                                         stiffness=spring_k, damping=spring_c))
        wedges.append(add_spring_damper(model, (frame_body, bolster),
                                        name=f"{name}_{side}_wedges", point_m=pos, frame=rot,
                                        law=_wedge_law(wagon)))
    if scene is not None:
        scene.add_box(bolster, (0.45, 2.0 * hs + 0.3, 0.3), color=(70, 110, 170, 255))
        for frame_body in side_frames:
            scene.add_box(frame_body, (wagon.bogie.wheelbase_m + 0.6, 0.25, 0.35),
                          color=(60, 60, 70, 255))
        for ws in wheelsets:
            scene.add_wheelset_shape(ws.body, radius_m=wagon.wheelset.radius_m,
                                     half_spacing_m=wagon.wheelset.contact_half_spacing_m)
    return BogieHandle(vehicle=vehicle, index=index, centre_s_m=float(s_m), bolster=bolster,
                       side_frames=(side_frames[0], side_frames[1]),
                       wheelsets=(wheelsets[0], wheelsets[1]), primary=tuple(primary),
                       springs=(springs[0], springs[1]), wedges=(wedges[0], wedges[1]))
