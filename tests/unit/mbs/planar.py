"""Hand model for the roll tests: the wagon's cross-section as five planar rigid bodies.

An independent lumped model written from the data file, not from the 3-D builder: because the
wagon is symmetric front to rear, a roll/sway motion that is the same at both bogies is
described exactly by one cross-section in which the two bogies are lumped (masses, inertias and
element stiffnesses added). Bodies (lateral y, height z, roll theta about the track axis):
the four wheelsets, the left and the right side frames, the two bolsters, the car body.
Elements act like the 3-D ones: displacement and force in the axes of their first body, forces
applied at the two attachment points (so the preloads' lever arms are in), linear springs and
dampers, the side bearings' preload; gravity on every body. Friction is not in it (the tests
that use it switch friction off).

``linearise`` finds the static equilibrium from the unloaded build state (Newton with a
finite-difference Jacobian) and returns mass, damping and stiffness matrices there; the roll
frequencies are the eigenvalues of that linear system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trainsim3d.params.mbs import MbsWagon
from trainsim3d.units import G_MPS2

from .rig import DAMPING_NS_PER_M, LATERAL_N_PER_M, VERTICAL_N_PER_M

BODIES = ("wheelsets", "side_frame_left", "side_frame_right", "bolsters", "body")


@dataclass(frozen=True)
class Element:
    body0: int  # -1: ground
    body1: int
    point: tuple[float, float]  # (y, z) at build
    k: tuple[float, float, float]  # lateral, vertical, roll
    c: tuple[float, float, float]
    preload_z: float = 0.0  # constant term of the vertical spring force (element convention)


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def cross_section(w: MbsWagon):
    """Build positions (n, 2), masses, roll inertias and elements of the lumped cross-section."""
    hs, b = w.side_frame.half_spacing_m, w.wheelset.contact_half_spacing_m
    r = w.wheelset.radius_m
    pos = np.array([[0.0, r], [hs, w.side_frame.cg_height_m], [-hs, w.side_frame.cg_height_m],
                    [0.0, w.bolster.cg_height_m], [0.0, w.body.cg_height_m]])
    mass = np.array([4 * w.wheelset.mass_kg, 2 * w.side_frame.mass_kg,
                     2 * w.side_frame.mass_kg, 2 * w.bolster.mass_kg, w.body.mass_kg])
    inertia = np.array([4 * w.wheelset.roll_yaw_inertia_kgm2, 2 * w.side_frame.inertia_kgm2[0],
                        2 * w.side_frame.inertia_kgm2[0], 2 * w.bolster.inertia_kgm2[0],
                        w.body.inertia_kgm2[0]])
    p, ls, wd, cp, sb = w.primary, w.load_springs, w.wedge, w.centre_plate, w.side_bearing
    els = []
    for sign, frame in ((1.0, 1), (-1.0, 2)):
        els.append(Element(-1, 0, (sign * b, r), (4 * LATERAL_N_PER_M, 4 * VERTICAL_N_PER_M, 0.0),
                           (4 * DAMPING_NS_PER_M, 4 * DAMPING_NS_PER_M, 0.0)))
        els.append(Element(frame, 0, (sign * hs, r),
                           (4 * p.stiffness_y_n_per_m, 4 * p.stiffness_z_n_per_m,
                            4 * p.roll_stiffness_nm_per_rad),
                           (4 * p.damping_ns_per_m, 4 * p.damping_ns_per_m, 0.0)))
        els.append(Element(frame, 3, (sign * hs, ls.height_m),
                           (2 * ls.side_shear_stiffness_n_per_m,
                            2 * (ls.side_vertical_stiffness_n_per_m
                                 + wd.per_side * wd.control_spring_stiffness_n_per_m),
                            2 * ls.side_vertical_stiffness_n_per_m * ls.group_width_m ** 2 / 12),
                           (2 * ls.damping_ns_per_m, 2 * ls.damping_ns_per_m, 0.0)))
        els.append(Element(3, 4, (sign * sb.half_spacing_m, sb.height_m),
                           (0.0, 2 * sb.stiffness_n_per_m, 0.0), (0.0, 0.0, 0.0),
                           preload_z=-2 * sb.preload_n))
    els.append(Element(3, 4, (0.0, cp.height_m),
                       (2 * cp.rim_stiffness_n_per_m, 2 * cp.vertical_stiffness_n_per_m,
                        2 * cp.tilt_stiffness_nm_per_rad),
                       (0.0, 2 * cp.vertical_damping_ns_per_m, 0.0)))
    return pos, mass, inertia, tuple(els)


class CrossSection:
    """Generalised forces of the lumped cross-section; state q = (y, z, theta) per body."""

    def __init__(self, w: MbsWagon):
        self.pos0, self.mass, self.inertia, self.elements = cross_section(w)
        self.n = len(self.mass)

    def forces(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        n = self.n
        x, th = q.reshape(n, 3)[:, :2], q.reshape(n, 3)[:, 2]
        xd, thd = qd.reshape(n, 3)[:, :2], qd.reshape(n, 3)[:, 2]
        out = np.zeros((n, 3))
        out[:, 1] -= self.mass * G_MPS2
        jay = np.array([[0.0, -1.0], [1.0, 0.0]])

        def state(i, point):
            if i < 0:
                return np.asarray(point, float), np.zeros(2), 0.0, 0.0, np.eye(2)
            rot = _rot(th[i])
            arm = rot @ (np.asarray(point) - self.pos0[i])
            return x[i] + arm, xd[i] + thd[i] * (jay @ arm), th[i], thd[i], rot

        for e in self.elements:
            p0, v0, t0, w0, r0 = state(e.body0, e.point)
            p1, v1, t1, w1, _ = state(e.body1, e.point)
            d = r0.T @ (p1 - p0)
            v = r0.T @ (v1 - v0)
            f = np.array([e.k[0] * d[0] + e.c[0] * v[0],
                          e.k[1] * d[1] + e.c[1] * v[1] + e.preload_z])
            moment = e.k[2] * (t1 - t0) + e.c[2] * (w1 - w0)
            force_on_1 = -(r0 @ f)
            for i, p, sign in ((e.body1, p1, 1.0), (e.body0, p0, -1.0)):
                if i < 0:
                    continue
                arm = p - x[i]
                out[i, :2] += sign * force_on_1
                out[i, 2] += sign * (arm[0] * force_on_1[1] - arm[1] * force_on_1[0]) \
                    - sign * moment
        return out.ravel()

    def equilibrium(self) -> np.ndarray:
        q = np.concatenate([np.column_stack([self.pos0, np.zeros(self.n)])]).ravel()
        zero = np.zeros_like(q)
        for _ in range(30):
            res = self.forces(q, zero)
            if np.max(np.abs(res)) < 1e-6 * self.mass.sum() * G_MPS2:
                return q
            jac = self._jacobian(lambda z: self.forces(z, zero), q)
            q = q - np.linalg.solve(jac, res)
        raise AssertionError("planar hand model: no static equilibrium found")

    @staticmethod
    def _jacobian(fun, q, step=1e-7):
        base = fun(q)
        jac = np.zeros((base.size, q.size))
        for j in range(q.size):
            dq = np.zeros_like(q)
            dq[j] = step
            jac[:, j] = (fun(q + dq) - fun(q - dq)) / (2 * step)
        return jac

    def linearise(self):
        """(q_eq, M, C, K) at the static equilibrium."""
        q = self.equilibrium()
        zero = np.zeros_like(q)
        stiffness = -self._jacobian(lambda z: self.forces(z, zero), q)
        damping = -self._jacobian(lambda z: self.forces(q, z), zero)
        mass = np.diag(np.column_stack([self.mass, self.mass, self.inertia]).ravel())
        return q, mass, damping, stiffness
