"""Rails under the wheelsets: anchors following the alignment, irregularities, track masses.

Every wheelset attached to :class:`Rails` gets a ground *anchor*: a marker placed at the track
centre line at the wheelset's route position ``s`` with the track frame of
``Alignment.frame`` (tangent, lateral, up; cant and gradient included), re-placed once per
accepted step. ``s`` follows the wheelset centre ``p`` by one projection per step,
``s <- s + (p - c(s)) . t(s)`` (exact to ``kappa (p - c)^2``, below 1e-9 m for the 1 cm a
wheelset travels in a step on a 300 m curve). Within a step the anchor is fixed; the contact
element measures the wheelset relative to it, so the rail follows clothoids and cant.

Irregularities (:class:`trainsim3d.track.TrackIrregularity`: FRA realisations, local defects,
measured files) are evaluated per step at each wheel's rail, with their slope along the track
(central difference over 5 cm), and handed to the contact element as rail offsets
``(lateral, vertical)`` in the track frame.

Support models by name (``track/<name>.toml``, :mod:`trainsim3d.track.support`):

``rigid``
    the contact elements act between the anchor and the wheelset;
``moving_rail_mass``
    per wheel a rail mass with its lateral and vertical mass, spring and damper to the anchor
    (one body of the smaller mass plus, if the masses differ, a second body carrying the
    difference in the heavier direction only, tied to the first by a stiff link);
``zhai_ballasted``
    per wheel the rail of one sleeper bay (``m' a``) on the pad, half a sleeper on the ballast
    (vertical to the ballast block, lateral to ground), the ballast block on the subgrade
    (Zhai, Wang & Lin 2004, without shear coupling between blocks).

Track masses move along with their wheelset (a longitudinal spring to the wheelset, 30 Hz,
damping ratio 0.7; its reaction on the wheelset is the mass times the wheelset's longitudinal
acceleration, tens of newtons). Their rotations are held to the anchor and the directions not
in the model (the ballast block laterally) are tied to it by stiff links (:data:`STIFF_NPM`,
:data:`STIFF_ROT_NMPRAD`). Their weight is part of the track's reference state (no gravity on
them), so their static deflection is that of the wheel load alone:
``w = Q / k_series`` (:func:`trainsim3d.track.support.support_stiffness`).

References
----------
Zhai, W. M., Wang, K. Y. & Lin, J. H. (2004). Modelling and experiment of railway ballast
vibrations. J. Sound Vib. 270, 673-683.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trainsim3d.errors import InputError, unknown_name_error
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.track import Alignment, TRACK_MODELS, TrackIrregularity, load_track_model
from trainsim3d.track.support import MovingRailMass, RigidTrack, ZhaiBallastedTrack

import exudyn as exu  # noqa: E402  (mbs/ only)
import exudyn.itemInterface as eii  # noqa: E402

SIDES = ("left", "right")
STIFF_NPM = 1e9
"""Stiffness of the links that hold track masses where the model has no degree of freedom."""
STIFF_ROT_NMPRAD = 1e7
"""Rotational stiffness holding track masses to the track frame."""
LINK_DAMPING_RATIO = 0.2
FOLLOW_HZ = 30.0
FOLLOW_DAMPING_RATIO = 0.7
JOINT_ROTATION = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Joint axes (up, forward, left) in track-frame body axes (forward, left, up)."""
SLOPE_STEP_M = 0.025


def _diag6(u=0.0, t=0.0, l=0.0, ru=0.0, rt=0.0, rl=0.0) -> list[list[float]]:
    return np.diag([u, t, l, ru, rt, rl]).tolist()


@dataclass(frozen=True)
class WheelsetSeat:
    """Where a wheelset's contact elements attach (indices private to mbs/)."""

    slot: int
    _rail_markers: dict = field(repr=False)
    _irregularity: dict = field(repr=False)
    track_bodies: tuple[BodyHandle, ...] = ()

    def rail_marker(self, side: str) -> int:
        return self._rail_markers[side]

    def irregularity(self, side: str) -> np.ndarray:
        """The live array ``(lateral, vertical, d lateral/ds, d vertical/ds)`` of a wheel's rail."""
        return self._irregularity[side]


class Rails:
    """The track under the wheelsets of one model (see the module docstring).

    Parameters
    ----------
    model, alignment
        The model and the track centre line.
    support
        ``"rigid"``, ``"moving_rail_mass"``, ``"zhai_ballasted"`` (parameters from
        ``track/<name>.toml``), a path to such a file, or a parameter object of
        :mod:`trainsim3d.track.support`.
    irregularity
        Rail irregularities, or None for a perfect track.
    """

    def __init__(self, model: MbsModel, alignment: Alignment, *, support="rigid",
                 irregularity: TrackIrregularity | None = None) -> None:
        if isinstance(support, (RigidTrack, MovingRailMass, ZhaiBallastedTrack)):
            self.support = support
        else:
            text = str(support)
            if text not in TRACK_MODELS and not text.endswith(".toml"):
                raise unknown_name_error("track support model", text, TRACK_MODELS)
            self.support = load_track_model(text)
        if irregularity is not None and not isinstance(irregularity, TrackIrregularity):
            raise InputError(f"Rails: irregularity must be a TrackIrregularity or None, got "
                             f"{type(irregularity).__name__}")
        self.model = model
        self.alignment = alignment
        self.irregularity = irregularity
        self._wheelsets: list = []
        self._nodes: list[int] = []
        self._refs: list[np.ndarray] = []
        self._anchors: list[int] = []
        self._seats: list[WheelsetSeat] = []
        self._s = np.zeros(0)
        self._origin = np.zeros((0, 3))
        self._frames = np.zeros((0, 3, 3))
        model.add_pre_step(self._update)

    # --- building ---
    def attach(self, wheelset) -> WheelsetSeat:
        """Create the anchor (and track masses) of *wheelset*; return where its wheels attach."""
        slot = len(self._wheelsets)
        s0 = float(wheelset.start_s_m)
        origin, rot = track_pose(self.alignment, s0)
        anchor = self.model.ground_marker(origin, rot @ JOINT_ROTATION)
        markers, bodies = {}, []
        speed = self.model.velocity(wheelset.body)
        for side in SIDES:
            if isinstance(self.support, RigidTrack):
                markers[side] = anchor
            else:
                contact_body, more = self._track_masses(wheelset, side, anchor, origin, rot,
                                                        speed)
                markers[side] = self.model.body_marker(contact_body, (0.0, 0.0, 0.0),
                                                       JOINT_ROTATION)
                bodies.extend([contact_body, *more])
        irr = {side: np.zeros(4) for side in SIDES}
        seat = WheelsetSeat(slot=slot, _rail_markers=markers, _irregularity=irr,
                            track_bodies=tuple(bodies))
        mbs = self.model.mbs
        node = wheelset.body._node
        self._wheelsets.append(wheelset)
        self._nodes.append(node)
        self._refs.append(np.asarray(mbs.GetNodeParameter(node, "referenceCoordinates"))[:3])
        self._anchors.append(anchor)
        self._seats.append(seat)
        self._s = np.append(self._s, s0)
        self._origin = np.vstack([self._origin, origin[None]])
        self._frames = np.concatenate([self._frames, rot[None]])
        self._set_irregularity(np.array([s0]), [seat])
        return seat

    def _body(self, name, mass_kg, origin, rot, speed):
        inertia = mass_kg * 0.01  # radius of gyration 0.1 m: rotations are held anyway
        return self.model.add_rigid_body(name, mass_kg=mass_kg, inertia_kgm2=(inertia,) * 3,
                                         position_m=origin, rotation=rot, velocity_mps=speed,
                                         gravity=False)

    def _link(self, marker0: int, marker1: int, stiffness, damping) -> None:
        self.model.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[marker0, marker1], stiffness=stiffness, damping=damping,
            visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))

    def _stiff(self, mass_kg: float) -> tuple[float, float, float, float]:
        """Stiff translational and rotational link constants with their damping."""
        c = 2.0 * LINK_DAMPING_RATIO * math.sqrt(STIFF_NPM * mass_kg)
        inertia = mass_kg * 0.01
        cr = 2.0 * LINK_DAMPING_RATIO * math.sqrt(STIFF_ROT_NMPRAD * inertia)
        return STIFF_NPM, c, STIFF_ROT_NMPRAD, cr

    def _track_masses(self, wheelset, side, anchor, origin, rot, speed):
        model = self.model
        name = f"{wheelset.body.name}_{side}_rail"
        sup = self.support
        wheel_marker = model.body_marker(wheelset.body, (0.0, 0.0, 0.0), JOINT_ROTATION)

        def mk(body):
            return model.body_marker(body, (0.0, 0.0, 0.0), JOINT_ROTATION)

        def follow(body, mass):
            k = mass * (2.0 * math.pi * FOLLOW_HZ) ** 2
            c = 2.0 * FOLLOW_DAMPING_RATIO * math.sqrt(k * mass)
            self._link(mk(body), wheel_marker, _diag6(t=k), _diag6(t=c))

        if isinstance(sup, MovingRailMass):
            m_small = min(sup.lateral_mass_kg, sup.vertical_mass_kg)
            rail = self._body(name, m_small, origin, rot, speed)
            ks, cs, kr, cr = self._stiff(m_small)
            self._link(anchor, mk(rail),
                       _diag6(u=sup.vertical_stiffness_npm, l=sup.lateral_stiffness_npm,
                              ru=kr, rt=kr, rl=kr),
                       _diag6(u=sup.vertical_damping_nspm, l=sup.lateral_damping_nspm,
                              ru=cr, rt=cr, rl=cr))
            follow(rail, m_small)
            extra = abs(sup.vertical_mass_kg - sup.lateral_mass_kg)
            if extra <= 1e-9 * m_small:
                return rail, []
            heavier_vertical = sup.vertical_mass_kg > sup.lateral_mass_kg
            more = self._body(f"{name}_extra", extra, origin, rot, speed)
            ks, cs, kr, cr = self._stiff(extra)
            carried = dict(u=ks) if heavier_vertical else dict(l=ks)
            carried_c = dict(u=cs) if heavier_vertical else dict(l=cs)
            held = dict(l=ks) if heavier_vertical else dict(u=ks)
            held_c = dict(l=cs) if heavier_vertical else dict(u=cs)
            self._link(mk(rail), mk(more), _diag6(t=ks, **carried), _diag6(t=cs, **carried_c))
            self._link(anchor, mk(more), _diag6(ru=kr, rt=kr, rl=kr, **held),
                       _diag6(ru=cr, rt=cr, rl=cr, **held_c))
            return rail, [more]
        if isinstance(sup, ZhaiBallastedTrack):
            m_rail = sup.rail_mass_per_length_kgpm * sup.sleeper_spacing_m
            rail = self._body(name, m_rail, origin, rot, speed)
            sleeper = self._body(f"{name}_sleeper", sup.sleeper_mass_kg, origin, rot, speed)
            ballast = self._body(f"{name}_ballast", sup.ballast_mass_kg, origin, rot, speed)
            _, _, kr, cr = self._stiff(m_rail)
            self._link(anchor, mk(rail), _diag6(ru=kr, rt=kr, rl=kr), _diag6(ru=cr, rt=cr, rl=cr))
            ks, cs, _, _ = self._stiff(sup.sleeper_mass_kg)
            self._link(mk(rail), mk(sleeper),
                       _diag6(u=sup.pad_vertical_stiffness_npm, t=ks,
                              l=sup.pad_lateral_stiffness_npm),
                       _diag6(u=sup.pad_vertical_damping_nspm, t=cs,
                              l=sup.pad_lateral_damping_nspm))
            _, _, kr, cr = self._stiff(sup.sleeper_mass_kg)
            self._link(anchor, mk(sleeper),
                       _diag6(l=sup.ballast_lateral_stiffness_npm, ru=kr, rt=kr, rl=kr),
                       _diag6(l=sup.ballast_lateral_damping_nspm, ru=cr, rt=cr, rl=cr))
            ks, cs, kr, cr = self._stiff(sup.ballast_mass_kg)
            self._link(mk(sleeper), mk(ballast),
                       _diag6(u=sup.ballast_vertical_stiffness_npm, t=ks),
                       _diag6(u=sup.ballast_vertical_damping_nspm, t=cs))
            self._link(anchor, mk(ballast),
                       _diag6(u=sup.subgrade_stiffness_npm, l=ks, ru=kr, rt=kr, rl=kr),
                       _diag6(u=sup.subgrade_damping_nspm, l=cs, ru=cr, rt=cr, rl=cr))
            follow(rail, m_rail)
            return rail, [sleeper, ballast]
        raise InputError(f"Rails: support model {type(sup).__name__} is not supported")

    # --- per step ---
    def _positions(self) -> np.ndarray:
        mbs = self.model.mbs
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        out = np.empty((len(self._nodes), 3))
        for k, node in enumerate(self._nodes):
            idx = mbs.GetNodeODE2Index(node)
            out[k] = self._refs[k] + q[idx:idx + 3]
        return out

    def _update(self, _t_s: float) -> None:
        if not self._nodes:
            return
        p = self._positions()
        tangent = self._frames[:, :, 0]
        self._s = self._s + np.einsum("ij,ij->i", p - self._origin, tangent)
        t, l, u = (np.atleast_2d(v) for v in self.alignment.frame(self._s))
        self._origin = np.atleast_2d(self.alignment.position(self._s))
        self._frames = np.stack([t, l, u], axis=2)
        mbs = self.model.mbs
        for k, marker in enumerate(self._anchors):
            ht = exu.HT(rotation=(self._frames[k] @ JOINT_ROTATION).tolist(),
                        translation=self._origin[k].tolist())
            mbs.SetMarkerParameter(marker, "localHT", ht)
        if self.irregularity is not None:
            self._set_irregularity(self._s, self._seats)

    def _set_irregularity(self, s_m: np.ndarray, seats) -> None:
        if self.irregularity is None:
            return
        h = SLOPE_STEP_M
        values = self.irregularity.at(np.concatenate([s_m, s_m - h, s_m + h]))
        n = s_m.size
        for side, lat, vert in (("left", values.left_lateral_m, values.left_vertical_m),
                                ("right", values.right_lateral_m, values.right_vertical_m)):
            lat = np.asarray(lat)
            vert = np.asarray(vert)
            for k, seat in enumerate(seats):
                arr = seat.irregularity(side)
                arr[0] = lat[k]
                arr[1] = vert[k]
                arr[2] = (lat[2 * n + k] - lat[n + k]) / (2.0 * h)
                arr[3] = (vert[2 * n + k] - vert[n + k]) / (2.0 * h)

    # --- outputs ---
    def wheelset_relative_pose(self, model: MbsModel, wheelset) -> tuple[float, float]:
        """Lateral shift (m, left positive) and yaw (rad, nose left positive) of a wheelset
        relative to the track frame at its anchor."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        frame = self._frames[slot]
        rel = frame.T @ (model.position(wheelset.body) - self._origin[slot])
        axle = frame.T @ model.rotation(wheelset.body)[:, 1]
        return float(rel[1]), float(math.atan2(-axle[0], axle[1]))

    def route_position_m(self, wheelset) -> float:
        """Current route position of a wheelset's anchor (m)."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        return float(self._s[slot])
