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
ZHAI_WANG_LIN_2004
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from trainsim3d.errors import InputError, SolverError, unknown_name_error
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.system import BodyHandle, MbsModel
from trainsim3d.track import Alignment, TRACK_MODELS, TrackIrregularity, load_track_model
from trainsim3d.track.support import MovingRailMass, RigidTrack, ZhaiBallastedTrack

import exudyn.itemInterface as eii  # noqa: E402  (mbs/ only)

SIDES = ("left", "right")
STIFF_NPM = 1e8
"""Stiffness of the links that hold track masses where the model has no degree of freedom."""
STIFF_ROT_NMPRAD = 1e7
"""Rotational stiffness holding track masses to the track frame."""
LINK_DAMPING_RATIO = 0.2
FOLLOW_HZ = 30.0
FOLLOW_DAMPING_RATIO = 0.7
JOINT_ROTATION = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Joint axes (up, forward, left) in track-frame body axes (forward, left, up)."""
SLOPE_STEP_M = 0.025


TRACK_SAMPLE_M = 0.5
TRACK_CHUNK_M = 200.0


@numba.njit(cache=True)
def _track_at(s0, ds, pos, dpos, tan, lat, up, s, origin, frames):  # pragma: no cover
    """Centre line and frame at route positions ``s`` from samples every ``ds`` from ``s0``.

    Position: cubic Hermite through the samples and their derivatives (error of order
    ``ds^4 |p''''|``, far below a micrometre for ``ds`` = 0.5 m on any curve the alignment
    builds). Frame: linear interpolation of the sampled unit vectors, normalised (error of
    order ``(ds kappa)^2 / 8``, 3e-7 on a 300 m curve).
    """
    n = pos.shape[0]
    for k in range(s.size):
        x = (s[k] - s0) / ds
        i = min(max(int(math.floor(x)), 0), n - 2)
        f = x - i
        h00 = 2 * f ** 3 - 3 * f ** 2 + 1
        h10 = f ** 3 - 2 * f ** 2 + f
        h01 = -2 * f ** 3 + 3 * f ** 2
        h11 = f ** 3 - f ** 2
        for c in range(3):
            origin[k, c] = (h00 * pos[i, c] + h10 * ds * dpos[i, c] + h01 * pos[i + 1, c]
                            + h11 * ds * dpos[i + 1, c])
        for col, arr in ((0, tan), (1, lat), (2, up)):
            nx = (1 - f) * arr[i, 0] + f * arr[i + 1, 0]
            ny = (1 - f) * arr[i, 1] + f * arr[i + 1, 1]
            nz = (1 - f) * arr[i, 2] + f * arr[i + 1, 2]
            norm = math.sqrt(nx * nx + ny * ny + nz * nz)
            frames[k, 0, col] = nx / norm
            frames[k, 1, col] = ny / norm
            frames[k, 2, col] = nz / norm


@numba.njit(cache=True)
def _follow_step(q, qt, index, refs, lateral_offset, limits, s, samples, origin, frames,
                 ht, elements, rates, rigid, mass_index, speeds):  # pragma: no cover
    """One step of the anchors (the rails' pre-step in one compiled call).

    Per wheelset ``k``: its centre ``p = ref + q[index[k]]`` in the anchor's track frame
    (``rel = F^T (p - o)``); returns the first ``k`` whose lateral shift (less the rails' mean
    lateral offset) leaves ``limits[k]``, else -1, before anything is moved. Then
    ``s += rel_t``, the centre line and frame at the new ``s`` (:func:`_track_at` on
    ``samples = (s0, ds, pos, dpos, tan, lat, up)``), the anchors' transforms ``ht``, and on
    rigid track the frame's yaw rate ``(v . t) kappa(s)`` (``elements`` = start, k0, k1, L of
    the alignment's elements, its own piecewise-linear curvature law) into ``rates``, under
    track masses their forward speeds ``v . t`` into ``speeds`` and their yaw rates (the
    frame's, which they follow) into ``rates``.
    """
    n = s.size
    rel_t = np.empty(n)
    for k in range(n):
        d0 = refs[k, 0] + q[index[k, 0]] - origin[k, 0]
        d1 = refs[k, 1] + q[index[k, 1]] - origin[k, 1]
        d2 = refs[k, 2] + q[index[k, 2]] - origin[k, 2]
        rel_t[k] = frames[k, 0, 0] * d0 + frames[k, 1, 0] * d1 + frames[k, 2, 0] * d2
        lateral = (frames[k, 0, 1] * d0 + frames[k, 1, 1] * d1 + frames[k, 2, 1] * d2
                   - lateral_offset[k])
        if lateral < limits[k, 0] or lateral > limits[k, 1]:
            rates[k] = lateral
            return k
    for k in range(n):
        s[k] += rel_t[k]
    s0, ds, pos, dpos, tan, lat, up = samples
    _track_at(s0, ds, pos, dpos, tan, lat, up, s, origin, frames)
    start, k0, k1, length = elements
    for k in range(n):
        for i in range(3):
            # joint axes (up, forward, left) = frame @ JOINT_ROTATION
            ht[k, i, 0] = frames[k, i, 2]
            ht[k, i, 1] = frames[k, i, 0]
            ht[k, i, 2] = frames[k, i, 1]
            ht[k, i, 3] = origin[k, i]
        j = np.searchsorted(start, s[k], side="right") - 1
        j = min(max(j, 0), start.size - 1)
        kappa = k0[j] + (k1[j] - k0[j]) * ((s[k] - start[j]) / length[j])
        v_t = (qt[index[k, 0]] * frames[k, 0, 0] + qt[index[k, 1]] * frames[k, 1, 0]
               + qt[index[k, 2]] * frames[k, 2, 0])
        rates[k] = v_t * kappa
        if not rigid:
            for side in range(2):
                speeds[k, side] = (qt[mass_index[k, side, 0]] * frames[k, 0, 0]
                                   + qt[mass_index[k, side, 1]] * frames[k, 1, 0]
                                   + qt[mass_index[k, side, 2]] * frames[k, 2, 0])
    return -1


class _TrackSamples:
    """The alignment sampled every :data:`TRACK_SAMPLE_M` over the stretch the wheelsets use,
    extended by :data:`TRACK_CHUNK_M` when one runs past its end (``Alignment`` itself costs
    about 0.3 ms per call, too much once per step)."""

    def __init__(self, alignment: Alignment) -> None:
        self.alignment = alignment
        self.lo = math.inf
        self.hi = -math.inf
        self._elements = None

    def cover(self, s_min: float, s_max: float) -> None:
        if self.lo <= s_min and s_max <= self.hi:
            return
        lo = min(self.lo, s_min - TRACK_CHUNK_M)
        hi = max(self.hi, s_max + TRACK_CHUNK_M)
        lo = TRACK_SAMPLE_M * math.floor(lo / TRACK_SAMPLE_M)
        grid = lo + TRACK_SAMPLE_M * np.arange(int(math.ceil((hi - lo) / TRACK_SAMPLE_M)) + 1)
        start, end = float(self.alignment.start_m), float(self.alignment.end_m)
        grid = grid[(grid >= start) & (grid <= end)]
        if grid.size < 2:
            raise InputError(f"rails: route position {s_min:.1f}-{s_max:.1f} m is outside the "
                             f"alignment '{getattr(self.alignment, 'name', '')}'")
        eps = 1e-3
        inner = np.clip(grid, grid[0] + eps, grid[-1] - eps)
        self.pos = np.ascontiguousarray(self.alignment.position(grid))
        self.dpos = np.ascontiguousarray((self.alignment.position(inner + eps)
                                          - self.alignment.position(inner - eps)) / (2 * eps))
        t, l, u = self.alignment.frame(grid)
        self.tan, self.lat, self.up = (np.ascontiguousarray(v) for v in (t, l, u))
        self.s0 = float(grid[0])
        self.lo, self.hi = float(grid[0]), float(grid[-1])

    def elements(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The alignment's element starts, end curvatures and lengths (its piecewise-linear
        curvature law, :meth:`Alignment.curvature`), for :func:`_follow_step`."""
        a = self.alignment
        if self._elements is None:
            self._elements = tuple(np.ascontiguousarray(np.asarray(v, dtype=float)) for v in
                                   (a.element_start_m, a.curvature0_1pm, a.curvature1_1pm,
                                    a.element_length_m))
        return self._elements

    def arrays(self) -> tuple:
        """``(s0, ds, pos, dpos, tan, lat, up)`` for :func:`_track_at` (current cover)."""
        return (self.s0, TRACK_SAMPLE_M, self.pos, self.dpos, self.tan, self.lat, self.up)

    def at(self, s_m: np.ndarray, origin: np.ndarray, frames: np.ndarray) -> None:
        self.cover(float(s_m.min()), float(s_m.max()))
        _track_at(self.s0, TRACK_SAMPLE_M, self.pos, self.dpos, self.tan, self.lat, self.up,
                  s_m, origin, frames)


def _diag6(u=0.0, t=0.0, l=0.0, ru=0.0, rt=0.0, rl=0.0) -> list[list[float]]:
    return np.diag([u, t, l, ru, rt, rl]).tolist()


@dataclass(frozen=True)
class WheelsetSeat:
    """Where a wheelset's contact elements attach (indices private to mbs/)."""

    slot: int
    _rail_markers: dict = field(repr=False)
    _irregularity: dict = field(repr=False)
    _contact_nodes: dict = field(repr=False)
    track_bodies: tuple[BodyHandle, ...] = ()
    _anchor_used: list = field(default_factory=lambda: [True], repr=False)

    def rail_marker(self, side: str) -> int:
        """The marker a wheel's contact element attaches to (on rigid track the anchor, which
        is then re-placed every step; an element that reads the anchor frames directly, such
        as the generic contact element, leaves it alone and saves that Exudyn call)."""
        self._anchor_used[self.slot] = True
        return self._rail_markers[side]

    def irregularity(self, side: str) -> np.ndarray:
        """The live array of a wheel's rail: irregularity ``(lateral, vertical, d lateral/ds,
        d vertical/ds)``, the forward speed of its track mass (0 on rigid track), which the
        contact element adds back (the rail's material does not move along the track), and
        the yaw rate of its track mass (0 on rigid track), added back likewise (the rail's
        material does not turn)."""
        return self._irregularity[side]

    def irregularity_rows(self) -> np.ndarray:
        """Both rails' live arrays as the rows ``(left, right)`` of one ``(2, 6)`` array."""
        return self._irregularity["rows"]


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
        self._anchor_used: list[bool] = []
        self._seats: list[WheelsetSeat] = []
        self._s = np.zeros(0)
        self._origin = np.zeros((0, 3))
        self._frames = np.zeros((0, 3, 3))
        self._samples = _TrackSamples(alignment)
        self._ht = np.zeros((0, 4, 4))
        self._index: np.ndarray | None = None
        self._mass_index = np.zeros((0, 2, 3), dtype=int)
        self._irr_rows: list = []
        self._limits = np.zeros((0, 2))
        self._ref_array = np.zeros((0, 3))
        model.add_pre_step(self._update)

    # --- building ---
    def attach(self, wheelset) -> WheelsetSeat:
        """Create the anchor (and track masses) of *wheelset*; return where its wheels attach."""
        slot = len(self._wheelsets)
        s0 = float(wheelset.start_s_m)
        origin, rot = track_pose(self.alignment, s0)
        anchor = self.model.ground_marker(origin, rot @ JOINT_ROTATION)
        markers, bodies, nodes = {}, [], {}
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
                nodes[side] = contact_body._node
        rows = np.zeros((2, 6))
        irr = {"left": rows[0], "right": rows[1], "rows": rows}
        if not isinstance(self.support, RigidTrack):
            for side in SIDES:
                irr[side][4] = float(speed @ rot[:, 0])
        # the anchor's marker is re-placed each step only if something is attached to it
        self._anchor_used.append(not isinstance(self.support, RigidTrack))
        seat = WheelsetSeat(slot=slot, _rail_markers=markers, _irregularity=irr,
                            _contact_nodes=nodes, track_bodies=tuple(bodies),
                            _anchor_used=self._anchor_used)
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
        self._limits = np.vstack([self._limits, [[-np.inf, np.inf]]])
        self._set_irregularity(np.array([s0]), [seat])
        return seat

    def set_lateral_limits(self, wheelset, low_m: float, high_m: float) -> None:
        """Stop the run with a :class:`SolverError` when the wheelset's lateral shift relative
        to the track (left positive) leaves ``[low_m, high_m]`` (a contact table's range: past
        it the flange has climbed over, the wheelset derails)."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        self._limits[slot] = (float(low_m), float(high_m))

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
    def _step_indices(self) -> None:
        """Coordinate indices of the wheelsets' and contact track masses' positions (cached)."""
        model = self.model
        mbs = model.mbs
        self._index = np.array([mbs.GetNodeODE2Index(n) + np.arange(3) for n in self._nodes])
        self._ref_array = np.array(self._refs)
        if not isinstance(self.support, RigidTrack):
            self._mass_index = np.array([[mbs.GetNodeODE2Index(seat._contact_nodes[side])
                                          + np.arange(3) for side in SIDES]
                                         for seat in self._seats])
        self._irr_rows = [[seat.irregularity(side) for side in SIDES] for seat in self._seats]

    def _update(self, _t_s: float) -> None:
        if not self._nodes:
            return
        q, qt = self.model.step_coordinates()
        if self._index is None or self._index.shape[0] != len(self._nodes):
            self._step_indices()
            self._rates = np.zeros(len(self._nodes))
            self._speeds = np.zeros((len(self._nodes), 2))
        if self.irregularity is not None:
            # the contact table is relative to the rails: take off their mean lateral offset
            # (last step's values, 1 cm behind), else a wheelset following an alignment
            # irregularity of 15 mm counted as derailed at 20 mm off the ideal centre line
            offset = np.array([0.5 * (left[0] + right[0]) for left, right in self._irr_rows])
        else:
            offset = np.zeros(len(self._nodes))
        # the samples cover the coming step's positions (a wheelset moves < 1 m per step)
        self._samples.cover(float(self._s.min()) - 1.0, float(self._s.max()) + 1.0)
        ht = self._ht
        if ht.shape[0] != self._s.size:
            ht = self._ht = np.tile(np.eye(4), (self._s.size, 1, 1))
        rigid = isinstance(self.support, RigidTrack)
        bad = _follow_step(q, qt, self._index, self._ref_array, offset, self._limits, self._s,
                           self._samples.arrays(), self._origin, self._frames, ht,
                           self._samples.elements(), self._rates, rigid, self._mass_index,
                           self._speeds)
        if bad >= 0:
            name = self._wheelsets[bad].body.name
            lateral = self._rates[bad]
            raise SolverError(f"wheelset '{name}' left the contact table at a lateral shift of "
                              f"{lateral * 1e3:.1f} mm (range {self._limits[bad, 0] * 1e3:.1f} "
                              f"to {self._limits[bad, 1] * 1e3:.1f} mm): flange climbed, "
                              "derailed")
        mbs = self.model.mbs
        for k, marker in enumerate(self._anchors):
            if self._anchor_used[k]:
                mbs.SetMarkerParameter(marker, "localHT", ht[k])
        if self.irregularity is not None:
            self._set_irregularity(self._s, self._seats)
        if not rigid:
            # the track masses follow the wheelset along the track and turn with its frame
            # (V kappa about u); the contact element adds both back, as the rail's material
            # neither moves nor turns (the ground anchor of rigid track does neither: 0)
            for (left, right), (v_left, v_right), rate in zip(
                    self._irr_rows, self._speeds.tolist(), self._rates.tolist()):
                left[4] = v_left
                right[4] = v_right
                left[5] = rate
                right[5] = rate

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

    def track_mass_deflection(self, model: MbsModel, wheelset, side: str
                              ) -> tuple[float, float]:
        """Lateral (left positive) and vertical (up positive) displacement of a wheel's
        contact track mass from the track frame at its anchor (m); zeros on rigid track."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        seat = self._seats[slot]
        if isinstance(self.support, RigidTrack):
            return 0.0, 0.0
        body = next(b for b in seat.track_bodies if b._node == seat._contact_nodes[side])
        rel = self._frames[slot].T @ (model.position(body) - self._origin[slot])
        return float(rel[1]), float(rel[2])

    def anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """Live arrays of the anchors, in attachment order: centre-line points ``(n, 3)`` and
        track frames ``(n, 3, 3)`` (columns tangent, lateral, up), updated in place each step."""
        return self._origin, self._frames

    def route_position_m(self, wheelset) -> float:
        """Current route position of a wheelset's anchor (m)."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        return float(self._s[slot])

    def track_frame(self, wheelset) -> np.ndarray:
        """Current track frame at a wheelset's anchor: columns tangent, lateral, up (global)."""
        slot = next(k for k, w in enumerate(self._wheelsets) if w is wheelset)
        return self._frames[slot].copy()
