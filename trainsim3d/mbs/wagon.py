"""A freight wagon on Exudyn: car body on two three-piece bogies, placed on the track.

:func:`add_wagon` builds, from a vehicle file's ``[mbs]`` data (:mod:`trainsim3d.params.mbs`),
the car body ``v{V}_body`` and two bogies (:func:`~trainsim3d.mbs.bogie.add_bogie`) centred at
route positions ``s +- d/2`` (``d`` the bogie-centre distance, the wagon facing +s), and the
body-bogie elements:

``centre_plate`` (one per bogie, between bolster and body at the plate)
    vertical contact stiffness and damping (bilateral: lift-off of the whole plate is not
    modelled, a negative ``centre_plate_Fz_kN`` shows where it would happen), the bowl's radial
    clearance then the rim, the rocking moment ``k phi`` clipped at ``F_v R``
    (:mod:`trainsim3d.forces.suspension`), and the friction as a per-step stick/slip law
    (:mod:`trainsim3d.forces.stick_slip`, :class:`CentrePlateLaw`): in-plane sliding at
    ``mu F_v`` and the friction moment ``(2/3) mu F_v R`` against relative yaw, each a stick
    spring whose anchor is committed once per accepted step.
``side_bearings`` (two per bogie at ``+- y_sb``)
    constant-contact: ``max(0, P_0 + k delta)`` vertically (preloaded as built), friction
    ``mu F`` against the body sliding over the bearing, which gives the yaw moment
    ``mu (F_l + F_r) y_sb`` against bogie rotation.

The body axis is the chord between the two bogie centres (a straight body on a curve), its up
axis the mean of the track's at the centres (cant). Every element is unstrained as built: gravity
then loads the wagon. Settle it dynamically: Exudyn's static solver did not converge on this
model (measured: Newton stalls near 1e-5 relative residual once the preloaded side bearings are
in, even with its stabiliser; the wheel spin and the friction-held directions have no static
stiffness), while a dynamic settle reaches rest in about 1 s. Near rest Newton needs an absolute
tolerance of about 1e-3 N: at 1e-6 N (the model default) a wagon at rest stopped after 1 s
because the residual's round-off floor on 1e9 N/m elements lies above it.

The handle gives what other builders need: the wheelsets in order from the front (contact
elements need only :class:`~trainsim3d.mbs.wheelset.WheelsetHandle`), the draft-key points on
the body (couplers), the axle-box points on each wheelset (brake-shoe reactions), and
:meth:`WagonHandle.sample` with the suspension deflections, element forces and body
accelerations by output name (``v{V}_...``).

References
----------
TRAIN_TRACK_2016, sections 4 and 4.3 (freight wagon model; draft keys of the coupler model).
CURVING_BRAKING, section 3 (3-D C80 wagon: car body, bolster, side frames, adapters,
    wheelsets; side bearings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import exudyn as exu

from trainsim3d.errors import InputError
from trainsim3d.forces.stick_slip import (stick_slip_force_2d_n, stick_slip_force_n,
                                          stick_slip_update, stick_slip_update_2d)
from trainsim3d.forces.suspension import (FLOAT_OPS, centre_plate_clearance_force_n,
                                          centre_plate_rocking_moment_nm,
                                          regularised_coulomb_2d_n, side_bearing_force_n)
from trainsim3d.mbs.bogie import SIDES, BogieHandle, add_bogie
from trainsim3d.mbs.connectors import ConnectorHandle, add_spring_damper, element_force
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.mbs.wheelset import WheelsetHandle
from trainsim3d.params.mbs import MbsWagon
from trainsim3d.track import Alignment


@dataclass(frozen=True)
class WagonHandle:
    """A wagon in a model. ``vehicle`` is its 1-based place in the consist."""

    vehicle: int
    name: str
    data: MbsWagon
    body: BodyHandle
    bogies: tuple[BogieHandle, BogieHandle]
    centre_plates: tuple[ConnectorHandle, ConnectorHandle]
    side_bearings: tuple[ConnectorHandle, ...]

    @property
    def wheelsets(self) -> tuple[WheelsetHandle, ...]:
        """The four wheelsets in order from the front (``v{V}_ws1`` .. ``v{V}_ws4``)."""
        return self.bogies[0].wheelsets + self.bogies[1].wheelsets

    def draft_key_point_m(self, end: str) -> np.ndarray:
        """Draft-key point of the ``"front"`` or ``"rear"`` coupler, in car-body axes (m)."""
        if end not in ("front", "rear"):
            raise InputError(f"draft key end '{end}' is not valid; valid: front, rear")
        sign = 1.0 if end == "front" else -1.0
        b = self.data.body
        return np.array([sign * b.draft_key_x_m, 0.0, b.draft_key_height_m - b.cg_height_m])

    def axle_box_points(self) -> tuple[tuple[WheelsetHandle, str, np.ndarray], ...]:
        """``(wheelset, side, point in wheelset axes)`` of the eight axle boxes (on the axle)."""
        hs = self.data.side_frame.half_spacing_m
        return tuple((ws, side, np.array([0.0, sign * hs, 0.0]))
                     for ws in self.wheelsets for side, sign in SIDES)

    def sample(self, model: MbsModel) -> dict[str, float]:
        """Output values by name: deflections (mm), element forces (kN, kN m), accelerations.

        ``v{V}_b{B}_{side}_spring_defl_mm`` (load springs, compression positive),
        ``v{V}_b{B}_{side}_wedge_Fz_kN`` (control springs and wedge friction on the bolster),
        ``v{V}_ws{W}_{side}_primary_defl_mm``, ``v{V}_b{B}_centre_plate_Fz_kN``,
        ``v{V}_b{B}_centre_plate_yaw_kNm`` (moment on the body), ``v{V}_b{B}_side_bearing_
        {side}_Fz_kN``, and ``v{V}_body_{x|y|z}_acc_mps2`` (car-body centre, body axes).
        """
        out: dict[str, float] = {}
        for bogie, plate in zip(self.bogies, self.centre_plates):
            out.update(bogie.sample(model))
            force = element_force(model, plate)
            out[f"{bogie.prefix}_centre_plate_Fz_kN"] = -1e-3 * float(force[2])
            out[f"{bogie.prefix}_centre_plate_yaw_kNm"] = -1e-3 * float(force[5])
        for bearing in self.side_bearings:
            out[f"{bearing.name}_Fz_kN"] = -1e-3 * float(element_force(model, bearing)[2])
        rot = model.rotation(self.body)
        acc = rot.T @ body_acceleration(model, self.body)
        for axis, value in zip("xyz", acc):
            out[f"v{self.vehicle}_body_{axis}_acc_mps2"] = float(value)
        return out


def body_acceleration(model: MbsModel, body: BodyHandle) -> np.ndarray:
    """Global acceleration of a body's centre (current configuration)."""
    model.assemble()
    return np.asarray(model.mbs.GetObjectOutputBody(
        body._object, exu.OutputVariableType.Acceleration, localPosition=[0.0, 0.0, 0.0],
        configuration=exu.ConfigurationType.Current))


class PlateFriction:
    """The centre plate's stick/slip state (:mod:`trainsim3d.forces.stick_slip`): the anchors of
    the in-plane slide (x, y) and of the relative yaw, and the friction limit ``mu F_v`` of the
    current step, as plain floats (the Python law) and as named leaves of Exudyn's symbolic
    expressions (the compiled law); :meth:`set` keeps the two equal."""

    def __init__(self, name: str) -> None:
        real = exu.symbolic.Real
        self.values = [0.0, 0.0, 0.0, 0.0]  # anchor x (m), anchor y (m), anchor yaw (rad), L (N)
        self.leaves = [real(f"{name}_anchor_x_m", 0.0), real(f"{name}_anchor_y_m", 0.0),
                       real(f"{name}_anchor_yaw_rad", 0.0), real(f"{name}_limit_n", 0.0)]

    def set(self, anchor_x_m: float, anchor_y_m: float, anchor_yaw_rad: float,
            limit_n: float) -> None:
        self.values = [float(anchor_x_m), float(anchor_y_m), float(anchor_yaw_rad),
                       float(limit_n)]
        for leaf, value in zip(self.leaves, self.values):
            leaf.SetValue(value)

    def read(self, ops):
        """The state as the law's *ops* need it (floats, or the symbolic leaves)."""
        return self.values if ops is FLOAT_OPS else self.leaves


class CentrePlateLaw:
    """The centre plate's element law (body on bolster), in the element convention.

    Vertically a bilateral contact (a whole-plate lift-off is not modelled: ``F_v < 0`` in the
    output shows it; a one-sided law has no stiffness at the unloaded build state and stalls
    Newton there), horizontally the bowl's clearance then the rim, the rocking moments clipped
    at ``F_v R``; the friction is the per-step stick/slip law of
    :mod:`trainsim3d.forces.stick_slip`: in the plane a stick spring ``k`` (damping ``c``)
    clamped at ``mu F_v``, in yaw a torsional one ``k R^2 / 2`` (``c R^2 / 2``: the in-plane
    stiffness spread uniformly over the disc) clamped at ``(2/3) mu F_v R`` (the flat plate's
    sliding moment). ``F_v`` in the limits is the one committed at the start of the step.
    Measured: the friction regularised in the sliding speed (``mu F_v v / sqrt(v^2 +
    v_eps^2)``, ``v_eps`` 0.94 mm/s) stopped the curving-under-braking run 2.06 s and the
    C70 R 500 m one 3.8 s into their coupled spans: the leading bogie's plate bore on its rim
    and its sliding speed reversed inside the band, the friction swinging 150-160 kN between
    Newton iterations.

    :meth:`commit` (once per accepted step, from a pre-step hook) moves the anchors and takes
    the next step's limit from the converged state.

    References
    ----------
    HAESSIG_FRIEDLAND_1991 (reset-integrator friction).
    """

    def __init__(self, wagon: MbsWagon, name: str = "centre_plate") -> None:
        self.data = wagon.centre_plate
        self.friction = PlateFriction(name)

    def vertical_n(self, d, v):
        cp = self.data
        return -cp.vertical_stiffness_n_per_m * d[2] - cp.vertical_damping_ns_per_m * v[2]

    def __call__(self, d, phi, v, omega, ops=FLOAT_OPS):
        cp = self.data
        radius, tilt = cp.radius_m, cp.tilt_stiffness_nm_per_rad
        k, c = cp.stick_stiffness_n_per_m, cp.stick_damping_ns_per_m
        anchor_x, anchor_y, anchor_yaw, limit = self.friction.read(ops)
        vertical = self.vertical_n(d, v)
        rim_x, rim_y = centre_plate_clearance_force_n(d[0], d[1],
                                                      clearance_m=cp.radial_clearance_m,
                                                      stiffness_n_per_m=cp.rim_stiffness_n_per_m,
                                                      ops=ops)
        # stick/slip friction returns the force on the body's motion, i.e. minus the spring
        fx, fy = stick_slip_force_2d_n(d[0] - anchor_x, d[1] - anchor_y, v[0], v[1],
                                       stiffness_n_per_m=k, damping_ns_per_m=c,
                                       force_limit_n=limit, ops=ops)
        roll = centre_plate_rocking_moment_nm(phi[0], vertical_force_n=vertical,
                                              radius_m=radius, tilt_stiffness_nm_per_rad=tilt,
                                              ops=ops)
        pitch = centre_plate_rocking_moment_nm(phi[1], vertical_force_n=vertical,
                                               radius_m=radius, tilt_stiffness_nm_per_rad=tilt,
                                               ops=ops)
        half_r2 = 0.5 * radius * radius
        yaw = stick_slip_force_n(phi[2] - anchor_yaw, omega[2], stiffness_n_per_m=k * half_r2,
                                 damping_ns_per_m=c * half_r2,
                                 force_limit_n=(2.0 / 3.0) * radius * limit, ops=ops)
        # spring convention: the body (marker 1) receives minus the returned force and torque
        return (-rim_x - fx, -rim_y - fy, -vertical, -roll, -pitch, -yaw)

    def commit(self, d, phi, v) -> None:
        """Anchors and limit from a converged state (element kinematics, element axes)."""
        cp = self.data
        k = cp.stick_stiffness_n_per_m
        anchor_x, anchor_y, anchor_yaw, limit = self.friction.values
        za, zb = stick_slip_update_2d(float(d[0]) - anchor_x, float(d[1]) - anchor_y,
                                      stiffness_n_per_m=k, force_limit_n=limit)
        half_r2 = 0.5 * cp.radius_m ** 2
        zy = stick_slip_update(float(phi[2]) - anchor_yaw, stiffness_n_per_m=k * half_r2,
                               force_limit_n=(2.0 / 3.0) * cp.radius_m * limit)
        vertical = float(self.vertical_n([float(x) for x in d], [float(x) for x in v]))
        self.friction.set(float(d[0]) - za, float(d[1]) - zb, float(phi[2]) - zy,
                          cp.friction * max(vertical, 0.0))


def centre_plate_law(wagon: MbsWagon, name: str = "centre_plate") -> CentrePlateLaw:
    """The centre plate's element law (:class:`CentrePlateLaw`) with its own friction state."""
    return CentrePlateLaw(wagon, name)


def side_bearing_law(wagon: MbsWagon):
    """A constant-contact side bearing's element law (body on bolster)."""
    sb = wagon.side_bearing

    def law(d, phi, v, omega, ops=FLOAT_OPS):
        force = side_bearing_force_n(-d[2], preload_n=sb.preload_n,
                                     stiffness_n_per_m=sb.stiffness_n_per_m, ops=ops)
        fx, fy = regularised_coulomb_2d_n(v[0], v[1], force_limit_n=sb.friction * force,
                                          regularisation_speed_mps=sb.regularisation_speed_mps,
                                          ops=ops)
        return (-fx, -fy, -force, 0.0, 0.0, 0.0)
    return law


def commit_friction(model: MbsModel, elements) -> None:
    """Commit the stick/slip state of ``(law, element)`` pairs from the converged state (a
    pre-step hook: the model calls it once per accepted step, not again when a step is
    repeated)."""
    get = model.mbs.GetObjectOutput
    ovt = exu.OutputVariableType
    for law, element in elements:
        obj = element._object
        law.commit(get(obj, ovt.DisplacementLocal), get(obj, ovt.Rotation),
                   get(obj, ovt.VelocityLocal))


def add_wagon(model: MbsModel, alignment: Alignment, *, wagon: MbsWagon, vehicle: int,
              s_m: float, speed_mps: float = 0.0, scene: Scene | None = None) -> WagonHandle:
    """Add a wagon whose body centre is at route position ``s_m``, facing +s, at ``speed_mps``.

    With a *scene*, simple shapes of its bodies are registered for the pictures (the car body
    as a box between the draft keys, from the centre-plate height up, symmetric about its
    centre of gravity).

    Raises
    ------
    InputError
        When the wagon does not lie on the route (``s_m -+ d/2 -+ a/2`` outside it).
    """
    half = 0.5 * wagon.bogie.centre_distance_m
    reach = half + 0.5 * wagon.bogie.wheelbase_m
    start, end = float(alignment.start_m), float(alignment.end_m)
    if not (start <= s_m - reach and s_m + reach <= end):
        raise InputError(f"wagon v{vehicle} at s = {s_m} m does not fit on the route "
                         f"({start}..{end} m; its wheelsets reach +-{reach:.3f} m)")
    front = add_bogie(model, alignment, wagon=wagon, vehicle=vehicle, index=1, s_m=s_m + half,
                      first_wheelset=1, speed_mps=speed_mps, scene=scene)
    rear = add_bogie(model, alignment, wagon=wagon, vehicle=vehicle, index=2, s_m=s_m - half,
                     first_wheelset=3, speed_mps=speed_mps, scene=scene)
    b = wagon.body
    p_front, r_front = track_pose(alignment, s_m + half, height_m=b.cg_height_m)
    p_rear, r_rear = track_pose(alignment, s_m - half, height_m=b.cg_height_m)
    x_axis = (p_front - p_rear) / np.linalg.norm(p_front - p_rear)
    up = r_front[:, 2] + r_rear[:, 2]
    z_axis = up - (up @ x_axis) * x_axis
    z_axis /= np.linalg.norm(z_axis)
    rot = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    body = model.add_rigid_body(f"v{vehicle}_body", mass_kg=b.mass_kg,
                                inertia_kgm2=b.inertia_kgm2, position_m=0.5 * (p_front + p_rear),
                                rotation=rot, velocity_mps=speed_mps * x_axis,
                                angular_velocity_radps=speed_mps
                                * float(alignment.curvature(float(s_m))) * z_axis)
    if scene is not None:
        height = 2.0 * (b.cg_height_m - wagon.centre_plate.height_m)
        scene.add_box(body, (2.0 * b.draft_key_x_m, 2.0 * wagon.side_frame.half_spacing_m + 1.1,
                             height), color=(180, 70, 50, 255))
    plates, bearings, plate_laws = [], [], []
    for bogie in (front, rear):
        pos, frame = track_pose(alignment, bogie.centre_s_m, height_m=wagon.centre_plate.height_m)
        law = centre_plate_law(wagon, f"{bogie.prefix}_centre_plate")
        plate_laws.append(law)
        plates.append(add_spring_damper(model, (bogie.bolster, body),
                                        name=f"{bogie.prefix}_centre_plate", point_m=pos,
                                        frame=frame, law=law))
        for side, sign in SIDES:
            pos, frame = track_pose(alignment, bogie.centre_s_m,
                                    lateral_m=sign * wagon.side_bearing.half_spacing_m,
                                    height_m=wagon.side_bearing.height_m)
            bearings.append(add_spring_damper(model, (bogie.bolster, body),
                                              name=f"{bogie.prefix}_side_bearing_{side}",
                                              point_m=pos, frame=frame,
                                              law=side_bearing_law(wagon)))
    model.add_pre_step(lambda t_s: commit_friction(model, tuple(zip(plate_laws, plates))))
    return WagonHandle(vehicle=vehicle, name=wagon.name, data=wagon, body=body,
                       bogies=(front, rear), centre_plates=(plates[0], plates[1]),
                       side_bearings=tuple(bearings))
