"""Wheel-rail contact element: the contact forces of every wheel, evaluated inside the implicit solve.

Two ways into Exudyn, the same law and kinematics (:data:`ELEMENTS`, chosen by
:func:`add_wheel_rails`; tests/unit/mbs/test_wheel_rail_generic.py checks that they agree):

* ``generic`` (the default of consists): all wheelsets of one contact table in one
  ``ObjectGenericODE2`` (on track masses with every wheel's contact track mass as a further
  node). Its force function computes every wheel from the element's coordinates with one
  compiled call (the connector's kinematics redone in :func:`_wheelset_block` /
  :func:`_mass_wheel`); its Jacobian function returns forward differences of each wheelset's
  (each wheel's) block, computed in compiled code, positions and velocities, rotations as
  body-frame (Lie-group) increments. One Python call per Newton iteration and one per Jacobian
  for the whole model, instead of one per connector and 13-25 per connector and Jacobian.
* ``connectors`` (the reference path, :func:`add_wheel_rail`): each wheel an
  ``ObjectConnectorRigidBodySpringDamper`` between its rail marker (a ground anchor following
  the track, or the rail mass of :mod:`trainsim3d.mbs.rails`) and the wheelset centre, whose
  user function computes the whole contact force and moment of that wheel with the compiled
  kernel; on rigid track both wheels of a wheelset share one connector (:func:`_wheels_kernel`:
  measured on a loaded machine, 22 -> 14 us per connector call). Exudyn differentiates the
  connectors numerically when it updates its (modified-Newton) Jacobian.

Either way normal contact, flange contact and creep all sit inside the generalized-alpha solve
(the explicit alternative below is unstable).

Kinematics (track frame ``t`` forward, ``l`` left, ``u`` up, right-handed; the connector's joint
axes are ``(u, t, l)`` so that the spin axis is the joint's free ``z`` axis). From the relative
displacement ``d``, Tait-Bryan angles ``(psi, phi, .)`` and velocities ``v, w`` of the wheelset
centre relative to the rail marker, with the rail's irregularity ``(dl, du)`` at the wheel:

* lateral shift and yaw in the contact package's convention: ``y = -(d_l - dl)``,
  ``yaw = -psi``; height above the rail ``h = d_u - du``; roll ``phi`` (right side down);
* table lookup (:mod:`trainsim3d.mbs.contact_table`, bilinear in ``y`` and yaw) of the rigid
  axle height ``z_c0``, roll ``phi_0`` and, per patch ``k`` (tread, flange), gap ``g_k``,
  radius ``r_k``, angle ``delta_k``, rail coordinate, lead ``x_k``, ``K_H``, unit semi-axes;
* vertical approach ``dz_k = z_c0 - h - e_k (phi - phi_0)`` with ``e_k`` the lateral arm of the
  patch, normal penetration ``p_k = (dz_k - g_k) cos(delta_k)``, normal force (Hertz with Hunt
  & Crossley damping, :func:`trainsim3d.contact.hertz_normal_force`'s law)
  ``N_k = K_H p_k^(3/2) (1 + chi dp_k/dt)``;
* contact point ``r_k = (x_k, e_k, -r_k + e_k phi)`` from the centre (the roll term keeps
  ``r_k`` normal to the axle: without it the spin ``Omega`` times the tilt ``phi`` of the axle
  adds a false yaw rate ``Omega phi``, which doubled the yaw rate of a free wheelset against
  Klingel's kinematics), normal on the wheel
  ``n_k = (0, -s sin delta_k, cos delta_k)`` (``s`` = +1 left, -1 right wheel: the normal leans
  to the track centre on a flange), lateral tangent towards the field side
  ``b_k = (0, s cos delta_k, sin delta_k)``;
* creepages of the wheel relative to the rail from the slip velocity ``v_c = v + w x r_k`` at
  the contact point: ``xi = v_c . t / V``, ``eta = v_c . b_k / V``, spin
  ``phi_s = -s (w . n_k) / V`` (the convention of :func:`trainsim3d.contact.wheelset_rail_forces`:
  ``+sin(delta) / r`` on both wheels of a centred wheelset), ``V = max(|v_t|, v_min)``;
* creep forces ``(Fx, Fy, Mz)`` by the law chosen by name (the compiled laws of
  :data:`trainsim3d.contact.FAST_LAWS`), semi-axes ``a = a_1 N^(1/3)``; friction per rail, one
  value on the rail top (tread patch) and one on the gauge face (flange patch);
* force on the wheel ``F = sum N_k n_k + Fx t + Fy b_k``, moment about the centre
  ``sum r_k x F_k + Mz (-s n_k)``; the rail marker receives the opposite.

Outputs per wheel: ``Q`` and ``Y`` are the components of ``F`` along ``u`` and ``l`` (the
track frame at the wheel: rail force on the wheel, up and left positive).

Measured alternatives, the whole model: three loaded C80 on the R 300 m curve at 60 km/h
(33 vehicle bodies, 24 contacts, LM/CHN60 1:40, Shen-Hedrick-Elkins; generalized-alpha 5e-4
s, EigenSparse, one thread, exudyn 1.13.6; 0.5 s settle + 1 s), ``benchmarks/bench_mbs.py``
and ``bench_mbs_train.py`` on 2026-12-22 at load averages 10-17 on the 2-core machine (other
engineers' test suites; every figure is inflated by that load, compare within a column pair,
runs interleaved). CPU s per simulated second; "calls" = contact user-function calls per step
(all elements); "in contact" = CPU time inside those calls:

==================================  ==========================  ==========================
model                               ``connectors``              ``generic``
==================================  ==========================  ==========================
rigid track (33 bodies)             3.29, 3.22 (50 calls,       2.59 (3.8 calls,
                                    4.5-4.8 us each)            58-72 us each for 24 wheels)
``zhai_ballasted`` (105 bodies)     8.80, 8.08 (149 calls)      6.34 (4.2 calls)
rigid, plain joins (train bench)    2.67                        2.21
rigid, 3-D couplers + brake shoes   5.51                        4.63
==================================  ==========================  ==========================

Newton iterations (2.76 rigid, 3.16 on track masses) and Jacobian updates (0.031, 0.082 per
step) are the same for both: the compiled Jacobian is the one Exudyn computes (with rotations
perturbed additively instead of as Lie-group increments it took 3.12 iterations per step on
rigid track). Results agree to 1e-7 (test). Where the time goes on rigid track with the
generic element (py-spy samples, native frames, same model): Exudyn's residual of the other
connectors (suspension, wedges, centre plates: their kinematics and symbolic user functions)
about 40 %, the Python pre-step hooks about 24 % (rails 7 %, speed controller 6 %, samplers
5 %, settle dampers 4 %), Exudyn's Jacobians 8 %, the contact element 6-8 %; in a loop the
element's force call costs 34 us for 24 wheels (1.4 us a wheel) and its Jacobian 0.43 ms.

Track masses under a whole wagon (the first wheel-rail contact, issue 10): with the per-wheel
connectors Newton fails within 15 steps of the start (1 loaded C70 on the tangent before the
R 500 m curve at 60 km/h: at 0.007 s, 38 iterations); the generic element runs it (and 3
C70) through. Dropping the velocity part of the generic element's Jacobian (``f_v = 0``)
reproduces the failure (0.0075 s), perturbing rotations additively does not (it runs, with
8659 instead of 8304 iterations in 3000 steps): the creep forces' velocity derivative
``~f11 / V`` (about 7e5 N s/m at 16.7 m/s) against a rail mass of 36 kg outweighs its inertia
in the Newton matrix (``c gamma / (beta h)`` about 2.6e9 against ``m / (beta h^2)`` about
6e8), and the connectors' Jacobian evidently under-represents it. Not fixed: a wagon built at rest
(speed 0) fails within 0.01 s with either element, on rigid track as on track masses (1 C80:
rigid 0.0085 s for both elements; zhai_ballasted 0.0105 s generic, 0.007 s connectors), the
same with ``min_rolling_speed_mps`` 2 or without the normal damping: not the contact's
low-speed creep; not investigated further.

Earlier measurements on 12 free wheelsets (24 contacts, 100 kN per axle, 20 m/s, tangent,
``benchmarks/bench_mbs_contact.py``, 2026-12-15, load 4-6; connector rows only, the generic
element there had Exudyn's numerical Jacobian): one connector per wheelset 0.72 CPU s/s, per
wheel 0.74, an explicit pre-step evaluation held over the step 0.81 but unstable (the lateral
contact stiffness lagging one step let a free wheelset's lateral mode grow until it left the
table at 0.064 s), per wheel on ``moving_rail_mass`` 2.19 and on ``zhai_ballasted`` 2.92
(explicit diverged at 0.0055 s); a Jacobian update every step (Exudyn's
``modifiedNewtonJacUpdatePerStep``) made it worse (16 calls per step) or failed.

References
----------
KALKER_1990, Table E.3.
SHEN_HEDRICK_ELKINS_1983
HUNT_CROSSLEY_1975
ZHAI_WANG_CAI_2009 (wheel-rail normal and creep forces in a coupled vehicle-track model, rail
    velocities in the creepages) [recalled, not checked page by page].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from trainsim3d.contact import FAST_LAWS
from trainsim3d.contact.fast import creep_kernel, kalker_table, law_code  # compiled creep path
from trainsim3d.errors import InputError, unknown_name_error
from trainsim3d.mbs.contact_table import N_COLUMNS, WheelRailTable
from trainsim3d.mbs.system import MbsModel

import exudyn as exu  # noqa: E402  (mbs/ only)
import exudyn.itemInterface as eii  # noqa: E402

JOINT_ROTATION = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Marker axes ``(u, t, l)`` in body axes ``(t, l, u)``: joint ``x`` up, ``y`` forward,
``z`` along the axle (the free spin axis of the Tait-Bryan relative rotation)."""


@dataclass(frozen=True)
class RailFriction:
    """Friction coefficients of one rail: on its top (tread contact) and its gauge face."""

    top: float
    gauge_face: float

    def __post_init__(self) -> None:
        for key in ("top", "gauge_face"):
            value = getattr(self, key)
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and 0.0 < value <= 1.0):
                raise InputError(f"rail friction {key} = {value!r}; expected a number in (0, 1]")


FRICTION_CONDITIONS = {
    "dry": RailFriction(top=0.45, gauge_face=0.45),
    "wet": RailFriction(top=0.25, gauge_face=0.25),
    "lubricated_flange": RailFriction(top=0.45, gauge_face=0.10),
}
"""Named rail conditions. Dry 0.45 and wet 0.25 are the static friction coefficients of
"Establishment and verification of three-dimensional dynamic model for heavy-haul train-track
coupled system", Vehicle System Dynamics 54(11), 1511-1537, 2016, section 4.1 (after its
eq. 2); 0.10 on a lubricated gauge face is a representative value (no source in the project)."""


def rail_friction(value) -> RailFriction:
    """A :class:`RailFriction` from a name of :data:`FRICTION_CONDITIONS`, a number (both
    surfaces), a ``(top, gauge_face)`` pair or a :class:`RailFriction`."""
    if isinstance(value, RailFriction):
        return value
    if isinstance(value, str):
        if value not in FRICTION_CONDITIONS:
            raise unknown_name_error("rail friction condition", value, FRICTION_CONDITIONS)
        return FRICTION_CONDITIONS[value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return RailFriction(top=float(value), gauge_face=float(value))
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return RailFriction(top=float(value[0]), gauge_face=float(value[1]))
    raise InputError(f"rail friction {value!r}; expected a condition name "
                     f"({', '.join(FRICTION_CONDITIONS)}), a number or (top, gauge_face)")


COUPLINGS = ("implicit", "explicit")
"""How contact forces enter Exudyn: ``implicit`` evaluates the kernel in the connector at every
Newton iteration (differentiated numerically by Exudyn); ``explicit`` evaluates it once per
step from the state at the start of the step and holds the force over the step (one pre-step
evaluation of all contacts; measured lag, see the module docstring)."""


@dataclass(frozen=True)
class WheelRailSettings:
    """Contact settings of a run.

    ``normal_damping_s_per_m`` is Hunt & Crossley's ``chi``: 5 s/m gives about 15 % of critical
    damping to a wheel bouncing on its Hertz spring under 50 kN (``c = chi N`` against
    ``2 sqrt(1.5 N / delta * m)``). ``min_rolling_speed_mps`` keeps creepages finite at standstill
    (below it the creep law acts as a stiff viscous damper). ``coupling``: :data:`COUPLINGS`.
    ``shared_connector``: on rigid track, one connector for both wheels of a wheelset (one
    Python call per evaluation instead of two); ``False`` gives one per wheel (measured).

    References
    ----------
    HUNT_CROSSLEY_1975
    """

    creep_law: str = "shen_hedrick_elkins"
    friction_left: RailFriction | str | float = "dry"
    friction_right: RailFriction | str | float = "dry"
    normal_damping_s_per_m: float = 5.0
    min_rolling_speed_mps: float = 0.5
    kinetic_ratio: float | None = None
    decay_s_per_m: float | None = None
    polach_k_a: float = 1.0
    polach_k_s: float = 1.0
    fastsim_grid: int = 20
    coupling: str = "implicit"
    shared_connector: bool = True

    def __post_init__(self) -> None:
        if self.coupling not in COUPLINGS:
            raise unknown_name_error("contact coupling", self.coupling, COUPLINGS,
                                     where="WheelRailSettings")
        if self.creep_law not in FAST_LAWS:
            raise unknown_name_error("creep law", self.creep_law, FAST_LAWS,
                                     where="WheelRailSettings")
        object.__setattr__(self, "friction_left", rail_friction(self.friction_left))
        object.__setattr__(self, "friction_right", rail_friction(self.friction_right))
        if not (self.normal_damping_s_per_m >= 0.0 and math.isfinite(self.normal_damping_s_per_m)):
            raise InputError(f"WheelRailSettings: normal_damping_s_per_m = "
                             f"{self.normal_damping_s_per_m!r}; expected >= 0 s/m")
        if not (self.min_rolling_speed_mps > 0.0):
            raise InputError(f"WheelRailSettings: min_rolling_speed_mps = "
                             f"{self.min_rolling_speed_mps!r}; expected > 0 m/s")

    def friction(self, side: str) -> RailFriction:
        return self.friction_left if side == "left" else self.friction_right

    def parameter_vector(self, side: str, table: WheelRailTable) -> np.ndarray:
        """The kernel's parameter array for one wheel (see :func:`_wheel_kernel`)."""
        law = self.creep_law
        kin = self.kinetic_ratio if self.kinetic_ratio is not None else (
            0.4 if law == "falling_friction" else 1.0)
        decay = self.decay_s_per_m if self.decay_s_per_m is not None else (
            0.6 if law == "falling_friction" else 0.0)
        fr = self.friction(side)
        return np.array([self.min_rolling_speed_mps, fr.top, fr.gauge_face,
                         self.normal_damping_s_per_m, table.shear_modulus_pa, table.poisson,
                         self.polach_k_a, self.polach_k_s, kin, decay, float(self.fastsim_grid),
                         float(law_code(law))])


N_DIAG = 16
DIAG_NAMES = ("Q_n", "Y_n", "Fx_n", "tread_N_n", "flange_N_n", "creep_x", "creep_y",
              "spin_per_m", "creep_fx_n", "creep_fy_n", "contact_l_m", "contact_angle_rad",
              "penetration_m", "y_rel_m", "yaw_rel_rad", "friction")
"""Kernel diagnostics per wheel: force on the wheel in track axes (``Q`` up, ``Y`` left,
``Fx`` forward), normal forces of the two patches, creepages/creep forces/position/angle of the
patch carrying the larger normal force, lateral shift (left positive) and yaw relative to the
rail, and the friction coefficient of that patch."""


@numba.njit(cache=True)
def _wheel_kernel(d_u, d_t, d_l, yaw, roll, v_u, v_t, v_l, w_u, w_t, w_l, side_sign,
                  y_axis, yaw_axis, vals, irr, par, ktab, work, out6, diag):  # pragma: no cover
    """Contact force/moment of one wheel (module docstring); writes ``out6`` (joint axes
    ``(u, t, l)``, the values Exudyn applies with a minus sign to the wheelset) and ``diag``.

    ``irr`` = rail lateral and vertical offset and their slopes along the track at the anchor,
    the forward speed of the rail's track mass and its yaw rate (``V kappa``: the track mass
    follows the wheelset and turns with the track frame; both 0 on rigid track, whose ground
    anchor neither moves nor turns), which are added back: the rail's material neither moves
    along the track nor turns, so the slip is taken with the wheelset's absolute velocity and
    angular velocity. On a curve the absolute yaw rate ``V kappa`` makes the outer wheel's
    contact run ``b V kappa`` faster than the centre, the longitudinal creepage ``b / R`` that
    the rolling-radius difference or the flange must take up;
    ``par`` = (v_min, mu_top, mu_gauge, chi, G, nu, k_a, k_s, A, B, fastsim n, law code).
    """
    s = side_sign
    w_u = w_u + irr[5]  # absolute yaw rate: a track mass's own turning added back
    dl = irr[0] + irr[2] * d_t
    du = irr[1] + irr[3] * d_t
    y_geo = -(d_l - dl)
    yaw_geo = -yaw
    h = d_u - du
    # bilinear weights, clamped to the table
    ny = y_axis.size
    nw = yaw_axis.size
    yc = min(max(y_geo, y_axis[0]), y_axis[ny - 1])
    wc = min(max(yaw_geo, yaw_axis[0]), yaw_axis[nw - 1])
    i = min(max(np.searchsorted(y_axis, yc, side="right") - 1, 0), ny - 2)
    j = min(max(np.searchsorted(yaw_axis, wc, side="right") - 1, 0), nw - 2)
    fy_ = (yc - y_axis[i]) / (y_axis[i + 1] - y_axis[i])
    fw = (wc - yaw_axis[j]) / (yaw_axis[j + 1] - yaw_axis[j])
    c00 = (1.0 - fy_) * (1.0 - fw)
    c01 = fy_ * (1.0 - fw)
    c10 = (1.0 - fy_) * fw
    c11 = fy_ * fw
    col = np.empty(vals.shape[0])
    for k in range(vals.shape[0]):
        col[k] = (c00 * vals[k, j, i] + c01 * vals[k, j, i + 1] + c10 * vals[k, j + 1, i]
                  + c11 * vals[k, j + 1, i + 1])
    roll0 = col[0]
    zc0 = col[1]
    v_t = v_t + irr[4]  # relative to the rail's material, not to its moving track mass
    speed = abs(v_t)
    v_ref = max(speed, par[0])
    chi = par[3]
    npc = 8
    n_arr = work[0]
    xi_arr = work[1]
    eta_arr = work[2]
    phi_arr = work[3]
    a_arr = work[4]
    b_arr = work[5]
    mu_arr = work[6]
    sp_arr = work[7]
    geo = np.empty((2, 9))  # per patch: rc_t, rc_l, rc_u, n_l, n_u, b_l, b_u, contact_l, angle
    pen_max = 0.0
    for k in range(2):
        base = 2 + k * npc
        gap = col[base]
        radius = col[base + 1]
        angle = col[base + 2]
        rail_y = col[base + 3]
        lead = col[base + 4]
        k_h = col[base + 5]
        a1 = col[base + 6]
        b1 = col[base + 7]
        contact_l = s * rail_y
        arm = contact_l + y_geo
        dz = zc0 - h - arm * (roll - roll0)
        sd = math.sin(angle)
        cd = math.cos(angle)
        pen = (dz - gap) * cd
        n_l = -s * sd
        n_u = cd
        b_l = s * cd
        b_u = sd
        rc_t = lead
        rc_l = arm
        rc_u = -radius + arm * roll  # the rolled axle lifts the left contacts (arm > 0)
        # slip velocity of the wheel at the contact point: v + w x r
        vc_t = v_t + (w_l * rc_u - w_u * rc_l)
        vc_l = v_l + (w_u * rc_t - w_t * rc_u)
        vc_u = v_u + (w_t * rc_l - w_l * rc_t)
        normal = 0.0
        if pen > 0.0:
            rate = (speed * (irr[2] * n_l + irr[3] * n_u)) - (vc_l * n_l + vc_u * n_u)
            normal = k_h * pen ** 1.5 * (1.0 + chi * rate)
            if normal < 0.0:
                normal = 0.0
            pen_max = max(pen_max, pen)
        n_arr[k] = normal
        xi_arr[k] = vc_t / v_ref
        eta_arr[k] = (vc_l * b_l + vc_u * b_u) / v_ref
        phi_arr[k] = -s * (w_l * n_l + w_u * n_u) / v_ref
        scale = normal ** (1.0 / 3.0) if normal > 0.0 else 1.0
        a_arr[k] = a1 * scale
        b_arr[k] = b1 * scale
        mu_arr[k] = par[1] if k == 0 else par[2]
        sp_arr[k] = v_ref
        geo[k, 0] = rc_t
        geo[k, 1] = rc_l
        geo[k, 2] = rc_u
        geo[k, 3] = n_l
        geo[k, 4] = n_u
        geo[k, 5] = b_l
        geo[k, 6] = b_u
        geo[k, 7] = contact_l
        geo[k, 8] = angle
    n_grid = int(par[10])
    creep = work[8:11]
    creep_kernel(int(par[11]), n_arr, xi_arr, eta_arr, phi_arr, a_arr, b_arr, mu_arr, sp_arr,
                 par[4], par[5], ktab, par[6], par[7], par[8], par[9], True, n_grid, n_grid,
                 creep)
    f_t = 0.0
    f_l = 0.0
    f_u = 0.0
    m_t = 0.0
    m_l = 0.0
    m_u = 0.0
    for k in range(2):
        normal = n_arr[k]
        if normal <= 0.0:
            continue
        fx = creep[0, k]
        fy = creep[1, k]
        mz = creep[2, k]
        rc_t, rc_l, rc_u = geo[k, 0], geo[k, 1], geo[k, 2]
        pt = fx
        pl = normal * geo[k, 3] + fy * geo[k, 5]
        pu = normal * geo[k, 4] + fy * geo[k, 6]
        f_t += pt
        f_l += pl
        f_u += pu
        m_t += rc_l * pu - rc_u * pl - s * mz * 0.0
        m_l += rc_u * pt - rc_t * pu - s * mz * geo[k, 3]
        m_u += rc_t * pl - rc_l * pt - s * mz * geo[k, 4]
    out6[0] = -f_u
    out6[1] = -f_t
    out6[2] = -f_l
    out6[3] = -m_u
    out6[4] = -m_t
    out6[5] = -m_l
    dom = 0 if n_arr[0] >= n_arr[1] else 1
    diag[0] = f_u
    diag[1] = f_l
    diag[2] = f_t
    diag[3] = n_arr[0]
    diag[4] = n_arr[1]
    diag[5] = xi_arr[dom]
    diag[6] = eta_arr[dom]
    diag[7] = phi_arr[dom]
    diag[8] = creep[0, dom] if n_arr[dom] > 0.0 else 0.0
    diag[9] = creep[1, dom] if n_arr[dom] > 0.0 else 0.0
    diag[10] = geo[dom, 7]
    diag[11] = geo[dom, 8]
    diag[12] = pen_max
    diag[13] = -y_geo
    diag[14] = yaw
    diag[15] = mu_arr[dom]


@numba.njit(cache=True)
def _wheels_kernel(d_u, d_t, d_l, yaw, roll, v_u, v_t, v_l, w_u, w_t, w_l, sides, y_axis,
                   yaw_axis, vals, irr, par, ktab, work, out6, diag):  # pragma: no cover
    """:func:`_wheel_kernel` for the ``k`` wheels of one connector in one compiled call (one
    Python-to-numba dispatch instead of ``k``: the dispatch of 21 arguments cost about as much
    as the kernel itself), their six values summed into ``out6``. Per wheel ``i``:
    ``sides[i]``, ``vals[i]``, ``irr[i]``, ``par[i]``, ``work[i]``, ``diag[i]``."""
    out6[:] = 0.0
    one = np.empty(6)
    for i in range(sides.size):
        _wheel_kernel(d_u, d_t, d_l, yaw, roll, v_u, v_t, v_l, w_u, w_t, w_l, sides[i], y_axis,
                      yaw_axis, vals[i], irr[i], par[i], ktab, work[i], one, diag[i])
        for c in range(6):
            out6[c] += one[c]


@dataclass(frozen=True)
class WheelContactHandle:
    """One wheel's contact element (Exudyn indices private)."""

    side: str
    _connector: int = field(repr=False)
    _call: object = field(repr=False)
    _group: object = field(default=None, repr=False)


@dataclass(frozen=True)
class WheelRailHandle:
    """The two contact elements of a wheelset and its output names ``v{V}_ws{W}_...``."""

    prefix: str
    left: WheelContactHandle
    right: WheelContactHandle
    _wheelset: object = field(repr=False)
    _rails: object = field(repr=False)

    def wheel_state(self, model: MbsModel, side: str) -> dict[str, float]:
        """Contact diagnostics of one wheel at the current state (SI, :data:`DIAG_NAMES`)."""
        wheel = self.left if side == "left" else self.right
        diag, _ = wheel._call(model.mbs, wheel._connector)
        return dict(zip(DIAG_NAMES, (float(v) for v in diag)))

    def sample(self, model: MbsModel) -> dict[str, float]:
        """Outputs at the current state, keyed ``v{V}_ws{W}_{left|right}_{Q|Y}_kN`` etc."""
        out: dict[str, float] = {}
        for side in ("left", "right"):
            st = self.wheel_state(model, side)
            p = f"{self.prefix}_{side}"
            out[f"{p}_Q_kN"] = st["Q_n"] * 1e-3
            out[f"{p}_Y_kN"] = st["Y_n"] * 1e-3
            out[f"{p}_Fx_kN"] = st["Fx_n"] * 1e-3
            out[f"{p}_tread_N_kN"] = st["tread_N_n"] * 1e-3
            out[f"{p}_flange_N_kN"] = st["flange_N_n"] * 1e-3
            out[f"{p}_creep_x"] = st["creep_x"]
            out[f"{p}_creep_y"] = st["creep_y"]
            out[f"{p}_spin_per_m"] = st["spin_per_m"]
            out[f"{p}_creep_fx_kN"] = st["creep_fx_n"] * 1e-3
            out[f"{p}_creep_fy_kN"] = st["creep_fy_n"] * 1e-3
            out[f"{p}_contact_y_mm"] = st["contact_l_m"] * 1e3
            out[f"{p}_contact_angle_deg"] = math.degrees(st["contact_angle_rad"])
        y_m, yaw_rad = self._rails.wheelset_relative_pose(model, self._wheelset)
        out[f"{self.prefix}_y_mm"] = y_m * 1e3
        out[f"{self.prefix}_yaw_mrad"] = yaw_rad * 1e3
        return out


def _kernel_args(side: str, table: WheelRailTable, settings: WheelRailSettings, seat,
                 ktab: np.ndarray) -> tuple:
    """The kernel's arguments after the kinematics for one wheel (arrays live, reused)."""
    vals = table.values[side]
    if vals.shape[0] != N_COLUMNS:
        raise InputError("add_wheel_rail: the contact table has the wrong layout")
    return (1.0 if side == "left" else -1.0, table.y_m, table.yaw_rad, vals,
            seat.irregularity(side), settings.parameter_vector(side, table), ktab,
            np.zeros((11, 2)))


def _state_function(args: tuple):
    """``state(mbs, connector) -> (diagnostics, force6)`` of one wheel at the current state."""
    diag = np.zeros(N_DIAG)
    ovt = exu.OutputVariableType

    def state(mbs, connector):
        get = mbs.GetObjectOutput
        d = get(connector, ovt.DisplacementLocal)
        rot = get(connector, ovt.Rotation)
        v = get(connector, ovt.VelocityLocal)
        w = get(connector, ovt.AngularVelocityLocal)
        out6 = np.zeros(6)
        _wheel_kernel(d[0], d[1], d[2], rot[0], rot[1], v[0], v[1], v[2], w[0], w[1], w[2],
                      *args, out6, diag)
        return diag.copy(), out6
    return state


_STACKED: dict[int, tuple] = {}


def _stacked_values(table: WheelRailTable) -> np.ndarray:
    """Both sides' table values as one ``(2, N_COLUMNS, yaw, y)`` array (once per table)."""
    entry = _STACKED.get(id(table))
    if entry is None or entry[0] is not table:
        entry = _STACKED[id(table)] = (table, np.ascontiguousarray(
            np.stack([table.values["left"], table.values["right"]])))
    return entry[1]


def _force_function(wheels: tuple[str, ...], table: WheelRailTable, settings: WheelRailSettings,
                    seat, ktab: np.ndarray):
    """The connector user function for one wheel, or for both wheels of a wheelset that share
    their rail marker (rigid track), with one compiled call per evaluation
    (:func:`_wheels_kernel`)."""
    rows = [0 if side == "left" else 1 for side in wheels]
    sel = slice(rows[0], rows[-1] + 1)
    sides = np.array([1.0, -1.0])[sel]
    vals = _stacked_values(table)[sel]
    irr = seat.irregularity_rows()[sel]  # live rows, updated by the rails each step
    par = np.stack([settings.parameter_vector(side, table) for side in ("left", "right")])[sel]
    work = np.zeros((len(rows), 11, 2))
    diag = np.zeros((len(rows), N_DIAG))
    out6 = np.zeros(6)
    y_axis, yaw_axis = table.y_m, table.yaw_rad
    kernel = _wheels_kernel

    def force(mbs, t, index, d, rot, v, w, *_unused):
        kernel(d[0], d[1], d[2], rot[0], rot[1], v[0], v[1], v[2], w[0], w[1], w[2], sides,
               y_axis, yaw_axis, vals, irr, par, ktab, work, out6, diag)
        return out6
    return force


def add_wheel_rail(model: MbsModel, wheelset, rails, table: WheelRailTable, *,
                   settings: WheelRailSettings | None = None) -> WheelRailHandle:
    """Add the two wheels' contact elements of *wheelset* on *rails* (see the module docstring).

    ``rails`` is a :class:`trainsim3d.mbs.rails.Rails`; the wheelset is attached to it here
    (its rail anchor, track masses and irregularity values are created). On rigid track both
    wheels share one connector (their common rail marker is the anchor); on track masses each
    wheel has its own, between its rail mass and the wheelset.
    """
    settings = settings or WheelRailSettings()
    seat = rails.attach(wheelset)
    wheel_marker = model.body_marker(wheelset.body, (0.0, 0.0, 0.0), JOINT_ROTATION)
    ktab = kalker_table(float(table.poisson))
    args = {side: _kernel_args(side, table, settings, seat, ktab) for side in ("left", "right")}
    states = {side: _state_function(args[side]) for side in ("left", "right")}
    shared = settings.shared_connector and seat.rail_marker("left") == seat.rail_marker("right")
    groups = [("left", "right")] if shared else [("left",), ("right",)]
    explicit = settings.coupling == "explicit"
    handles = {}
    for group in groups:
        held = np.zeros(6)

        def held_force(mbs, t, index, d, rot, v, w, *_unused, held=held):
            return held

        function = held_force if explicit else _force_function(group, table, settings, seat,
                                                                ktab)
        connector = int(model.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[seat.rail_marker(group[0]), wheel_marker],
            springForceTorqueUserFunction=function,
            visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False))))
        for side in group:
            handles[side] = WheelContactHandle(side=side, _connector=connector,
                                               _call=states[side])
        if explicit:
            def hold(_t_s, group=group, connector=connector, held=held):
                held[:] = sum(states[s](model.mbs, connector)[1] for s in group)
            model.add_pre_step(hold)
    # the table's lateral axis is the contact package's (to the right); margin of one step
    step = float(table.y_m[1] - table.y_m[0])
    rails.set_lateral_limits(wheelset, -float(table.y_m[-1]) + step,
                             -float(table.y_m[0]) - step)
    return WheelRailHandle(prefix=f"v{wheelset.vehicle}_ws{wheelset.index}",
                           left=handles["left"], right=handles["right"], _wheelset=wheelset,
                           _rails=rails)


# --- all contacts of many wheelsets in one element (rigid track) --------------------------------

ELEMENTS = ("generic", "connectors")
"""How the contact elements enter Exudyn on rigid track (:func:`add_wheel_rails`):
``generic`` puts every wheelset of one contact table into one ``ObjectGenericODE2`` whose
force function evaluates all their wheels in one compiled call and whose Jacobian function
returns the compiled finite-difference Jacobian of each wheelset's block (one Python call per
Newton iteration and per Jacobian for the whole group); ``connectors`` is one connector per
wheelset on rigid track and one per wheel on track masses (:func:`add_wheel_rail`), the
reference path. On track masses the generic element's nodes are the wheelsets and every wheel's
contact track mass, and each wheel's Jacobian block couples its wheelset and its track mass."""

FD_RELATIVE_EPSILON = 1e-7
FD_MINIMUM_COORDINATE = 1e-2
"""Finite-difference steps of the generic element's Jacobian, ``eps = 1e-7 max(1e-2, |x|)``:
Exudyn's defaults for its own numerical differentiation (``numericalDifferentiation.
relativeEpsilon``, ``minimumCoordinateSize``), forward differences."""
ROTATION_INCREMENTS = True
"""Perturb rotations as body-frame increments ``R exp(eps e_i)`` (the Lie-group integrator's
unknowns) rather than additively on the rotation vector. Compile-time constant of the kernels;
measured on three C80 on rigid track: 2.76 Newton iterations per step with increments (as
with Exudyn's connectors), 3.12 additively (module docstring)."""


@numba.njit(cache=True)
def _rotation_vector_matrix(r0, r1, r2):  # pragma: no cover - compiled
    """Rodrigues' formula: the rotation matrix of the rotation vector ``(r0, r1, r2)``."""
    th2 = r0 * r0 + r1 * r1 + r2 * r2
    th = math.sqrt(th2)
    if th < 1e-8:
        a = 1.0 - th2 / 6.0
        b = 0.5 - th2 / 24.0
    else:
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    m = np.empty((3, 3))
    m[0, 0] = 1.0 - b * (r1 * r1 + r2 * r2)
    m[1, 1] = 1.0 - b * (r0 * r0 + r2 * r2)
    m[2, 2] = 1.0 - b * (r0 * r0 + r1 * r1)
    m[0, 1] = -a * r2 + b * r0 * r1
    m[1, 0] = a * r2 + b * r0 * r1
    m[0, 2] = a * r1 + b * r0 * r2
    m[2, 0] = -a * r1 + b * r0 * r2
    m[1, 2] = -a * r0 + b * r1 * r2
    m[2, 1] = a * r0 + b * r1 * r2
    return m


@numba.njit(cache=True)
def _wheelset_block(k, q, qt, refs, slots, origins, frames, joint, sides, y_axis, yaw_axis,
                    vals, irr, par, ktab, work, diag, f6, drot):  # pragma: no cover - compiled
    """Generalized force ``f6`` (global force, body-frame moment) of the wheels of wheelset
    ``k`` from the element coordinates: the connector's kinematics (displacement, Tait-Bryan
    angles, velocity and angular velocity of the wheelset's joint frame relative to the ground
    anchor's, in the anchor's joint axes) and :func:`_wheel_kernel` for each wheel. ``drot``
    is a body-frame rotation increment applied on top (``R exp(drot)``: the Lie-group
    increment of the node's rotation, for the Jacobian)."""
    b = 6 * k
    s = slots[k]
    rb = _rotation_vector_matrix(refs[k, 3] + q[b + 3], refs[k, 4] + q[b + 4],
                                 refs[k, 5] + q[b + 5])
    if drot[0] != 0.0 or drot[1] != 0.0 or drot[2] != 0.0:
        rb = rb @ _rotation_vector_matrix(drot[0], drot[1], drot[2])
    jg = frames[s] @ joint
    dp = np.empty(3)
    for c in range(3):
        dp[c] = refs[k, c] + q[b + c] - origins[s, c]
    d = jg.T @ dp
    vj = jg.T @ qt[b:b + 3]
    wj = jg.T @ (rb @ qt[b + 3:b + 6])
    a = jg.T @ (rb @ joint)
    yaw = math.atan2(-a[1, 2], a[2, 2])
    roll = math.asin(min(max(a[0, 2], -1.0), 1.0))
    total = np.zeros(6)
    one = np.empty(6)
    for i in range(sides.size):
        _wheel_kernel(d[0], d[1], d[2], yaw, roll, vj[0], vj[1], vj[2], wj[0], wj[1], wj[2],
                      sides[i], y_axis, yaw_axis, vals[i], irr[k, i], par[i], ktab, work[i],
                      one, diag[k, i])
        for c in range(6):
            total[c] -= one[c]
    force = jg @ total[:3]
    moment = rb.T @ (jg @ total[3:])
    for c in range(3):
        f6[c] = force[c]
        f6[3 + c] = moment[c]


@numba.njit(cache=True)
def _group_forces(q, qt, refs, slots, origins, frames, joint, sides, y_axis, yaw_axis, vals,
                  irr, par, ktab, work, diag, f):  # pragma: no cover - compiled
    """The generic element's force vector: :func:`_wheelset_block` for every wheelset."""
    f6 = np.empty(6)
    drot = np.zeros(3)
    for k in range(refs.shape[0]):
        _wheelset_block(k, q, qt, refs, slots, origins, frames, joint, sides, y_axis, yaw_axis,
                        vals, irr, par, ktab, work, diag, f6, drot)
        f[6 * k:6 * k + 6] = f6


@numba.njit(cache=True)
def _group_jacobian(q, qt, refs, slots, origins, frames, joint, sides, y_axis, yaw_axis, vals,
                    irr, par, ktab, work, diag, f_q, f_v, jac):  # pragma: no cover - compiled
    """Jacobian of the element's left-hand side (minus its forces) times ``f_q`` (positions)
    and ``f_v`` (velocities): forward differences of each wheelset's block, which depends on
    that wheelset's twelve coordinates only (the off-diagonal blocks are zero). Rotations are
    perturbed as body-frame increments (``R exp(eps e_i)``, the Lie-group integrator's
    unknowns), positions and all velocities additively."""
    jac[:, :] = 0.0
    f0 = np.empty(6)
    f1 = np.empty(6)
    qp = q.copy()
    vp = qt.copy()
    zero = np.zeros(3)
    drot = np.zeros(3)
    for k in range(refs.shape[0]):
        b = 6 * k
        _wheelset_block(k, q, qt, refs, slots, origins, frames, joint, sides, y_axis, yaw_axis,
                        vals, irr, par, ktab, work, diag, f0, zero)
        for i in range(6):
            for level in range(2):
                x = qp if level == 0 else vp
                factor = f_q if level == 0 else f_v
                if factor == 0.0:
                    continue
                local = level == 0 and i >= 3 and ROTATION_INCREMENTS
                x0 = x[b + i]
                eps = FD_RELATIVE_EPSILON * max(FD_MINIMUM_COORDINATE, 0.0 if local else abs(x0))
                if local:
                    drot[i - 3] = eps
                else:
                    x[b + i] = x0 + eps
                _wheelset_block(k, qp, vp, refs, slots, origins, frames, joint, sides, y_axis,
                                yaw_axis, vals, irr, par, ktab, work, diag, f1, drot)
                x[b + i] = x0
                drot[:] = 0.0
                for r in range(6):
                    jac[b + r, b + i] -= factor * (f1[r] - f0[r]) / eps


@numba.njit(cache=True)
def _mass_wheel(w, q, qt, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis, vals, irr, par,
                ktab, work, diag, joint, f12, drot_ws, drot_rail):  # pragma: no cover - compiled
    """Wheel ``w`` between its wheelset and its contact track mass (both element nodes): the
    connector's kinematics relative to the track mass's joint frame (displacement, Tait-Bryan
    angles, velocity and angular velocity differences in its axes), :func:`_wheel_kernel`, and
    the generalized forces ``f12`` on the wheelset (0:6) and the track mass (6:12): global
    forces, body-frame moments, the track mass taking the opposite force and moment at its
    centre as the connector applies them. ``drot_*``: body-frame rotation increments (see
    :func:`_wheelset_block`)."""
    k = wheel_ws[w]
    r = wheel_rail[w]
    i = 0 if sides[w] > 0.0 else 1
    bk = 6 * k
    br = 6 * r
    rk = _rotation_vector_matrix(refs[k, 3] + q[bk + 3], refs[k, 4] + q[bk + 4],
                                 refs[k, 5] + q[bk + 5])
    rr = _rotation_vector_matrix(refs[r, 3] + q[br + 3], refs[r, 4] + q[br + 4],
                                 refs[r, 5] + q[br + 5])
    if drot_ws[0] != 0.0 or drot_ws[1] != 0.0 or drot_ws[2] != 0.0:
        rk = rk @ _rotation_vector_matrix(drot_ws[0], drot_ws[1], drot_ws[2])
    if drot_rail[0] != 0.0 or drot_rail[1] != 0.0 or drot_rail[2] != 0.0:
        rr = rr @ _rotation_vector_matrix(drot_rail[0], drot_rail[1], drot_rail[2])
    j0 = rr @ joint
    dp = np.empty(3)
    dv = np.empty(3)
    for c in range(3):
        dp[c] = refs[k, c] + q[bk + c] - refs[r, c] - q[br + c]
        dv[c] = qt[bk + c] - qt[br + c]
    dw = rk @ qt[bk + 3:bk + 6] - rr @ qt[br + 3:br + 6]
    d = j0.T @ dp
    vj = j0.T @ dv
    wj = j0.T @ dw
    a = j0.T @ (rk @ joint)
    yaw = math.atan2(-a[1, 2], a[2, 2])
    roll = math.asin(min(max(a[0, 2], -1.0), 1.0))
    one = np.empty(6)
    _wheel_kernel(d[0], d[1], d[2], yaw, roll, vj[0], vj[1], vj[2], wj[0], wj[1], wj[2],
                  sides[w], y_axis, yaw_axis, vals[i], irr[w], par[i], ktab, work[w], one,
                  diag[w])
    force = j0 @ one[:3]  # the value Exudyn adds to the track mass; the wheelset gets minus
    moment = j0 @ one[3:]
    mk = rk.T @ moment
    mr = rr.T @ moment
    for c in range(3):
        f12[c] = -force[c]
        f12[3 + c] = -mk[c]
        f12[6 + c] = force[c]
        f12[9 + c] = mr[c]


@numba.njit(cache=True)
def _mass_forces(q, qt, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis, vals, irr, par,
                 ktab, work, diag, joint, f):  # pragma: no cover - compiled
    """The generic element's force vector on track masses: every wheel's :func:`_mass_wheel`."""
    f[:] = 0.0
    f12 = np.empty(12)
    zero = np.zeros(3)
    for w in range(sides.size):
        _mass_wheel(w, q, qt, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis, vals, irr,
                    par, ktab, work, diag, joint, f12, zero, zero)
        bk = 6 * wheel_ws[w]
        br = 6 * wheel_rail[w]
        for c in range(6):
            f[bk + c] += f12[c]
            f[br + c] += f12[6 + c]


@numba.njit(cache=True)
def _mass_jacobian(q, qt, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis, vals, irr, par,
                   ktab, work, diag, joint, f_q, f_v, jac):  # pragma: no cover - compiled
    """Jacobian of the track-mass element's left-hand side (see :func:`_group_jacobian`): per
    wheel, forward differences over the twelve coordinates (and twelve velocities) of its
    wheelset and its track mass, added into their rows and columns."""
    jac[:, :] = 0.0
    f0 = np.empty(12)
    f1 = np.empty(12)
    qp = q.copy()
    vp = qt.copy()
    zero = np.zeros(3)
    d_ws = np.zeros(3)
    d_rail = np.zeros(3)
    cols = np.empty(12, dtype=np.int64)
    for w in range(sides.size):
        bk = 6 * wheel_ws[w]
        br = 6 * wheel_rail[w]
        for c in range(6):
            cols[c] = bk + c
            cols[6 + c] = br + c
        _mass_wheel(w, q, qt, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis, vals, irr,
                    par, ktab, work, diag, joint, f0, zero, zero)
        for j in range(12):
            col = cols[j]
            rot = (j % 6) >= 3
            for level in range(2):
                factor = f_q if level == 0 else f_v
                if factor == 0.0:
                    continue
                x = qp if level == 0 else vp
                local = level == 0 and rot and ROTATION_INCREMENTS
                x0 = x[col]
                eps = FD_RELATIVE_EPSILON * max(FD_MINIMUM_COORDINATE, 0.0 if local else abs(x0))
                if local:
                    if j < 6:
                        d_ws[j - 3] = eps
                    else:
                        d_rail[j - 9] = eps
                else:
                    x[col] = x0 + eps
                _mass_wheel(w, qp, vp, refs, wheel_ws, wheel_rail, sides, y_axis, yaw_axis,
                            vals, irr, par, ktab, work, diag, joint, f1, d_ws, d_rail)
                x[col] = x0
                d_ws[:] = 0.0
                d_rail[:] = 0.0
                for row in range(12):
                    jac[cols[row], col] -= factor * (f1[row] - f0[row]) / eps


class _ContactGroup:
    """The wheelsets of one contact table in one generic element (see :data:`ELEMENTS`)."""

    def __init__(self, model: MbsModel, rails, table: WheelRailTable,
                 settings: WheelRailSettings) -> None:
        self.model = model
        self.rails = rails
        self.table = table
        self.wheelsets: list = []
        self.seats: list = []
        self.sides = np.array([1.0, -1.0])
        self.vals = _stacked_values(table)
        self.par = np.stack([settings.parameter_vector(side, table) for side in SIDES_LR])
        self.ktab = kalker_table(float(table.poisson))
        self.work = np.zeros((2, 11, 2))
        self.element = -1
        self.calls = [0, 0]  # force, Jacobian evaluations

    def add(self, wheelset, seat) -> int:
        self.wheelsets.append(wheelset)
        self.seats.append(seat)
        return len(self.wheelsets) - 1

    def finish(self) -> None:
        """Create the element (after every wheelset of the group has been added)."""
        model = self.model
        n = len(self.wheelsets)
        self.refs = np.array([model.reference_coordinates(ws.body) for ws in self.wheelsets])
        self.slots = np.array([seat.slot for seat in self.seats], dtype=np.int64)
        self.irr = np.zeros((n, 2, 6))
        self.diag = np.zeros((n, 2, N_DIAG))
        self._add_element(model, [ws.body._node for ws in self.wheelsets])

    def _add_element(self, model: MbsModel, nodes: list[int]) -> None:
        """The generic ODE2 element on *nodes* (6 coordinates each), its force and Jacobian
        buffers, and the per-step copy of the rails' irregularity rows."""
        size = 6 * len(nodes)
        self.f = np.zeros(size)
        self.jac = np.zeros((size, size))
        self._index = None
        self._state_of = None
        self._state_diag = np.zeros_like(self.diag)
        self._state_f = np.zeros_like(self.f)
        self.gather()
        model.add_pre_step(lambda _t_s: self.gather())  # after the rails' own update
        empty = exu.MatrixContainer()
        model._assembled = False  # a new object: outputs assemble again before reading
        self.element = int(model.mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=nodes, massMatrix=empty, stiffnessMatrix=empty, dampingMatrix=empty,
            forceVector=[0.0] * size, forceUserFunction=self.force,
            jacobianUserFunction=self.jacobian,
            visualization=eii.VObjectGenericODE2(show=False))))

    def gather(self) -> None:
        """Copy the rails' live irregularity rows of every wheelset (once per step)."""
        for k, seat in enumerate(self.seats):
            self.irr[k] = seat.irregularity_rows()

    def _args(self):
        origins, frames = self.rails.anchors()
        t = self.table
        return (self.refs, self.slots, origins, frames, JOINT_ROTATION, self.sides, t.y_m,
                t.yaw_rad, self.vals, self.irr, self.par, self.ktab, self.work, self.diag)

    def _kernels(self):
        """The compiled force and Jacobian functions of this group's element."""
        return _group_forces, _group_jacobian

    def force(self, mbs, t, index, q, q_t):
        self.calls[0] += 1
        self._kernels()[0](np.asarray(q), np.asarray(q_t), *self._args(), self.f)
        return self.f

    def jacobian(self, mbs, t, index, q, q_t, f_q, f_v):
        self.calls[1] += 1
        self._kernels()[1](np.asarray(q), np.asarray(q_t), *self._args(), float(f_q),
                           float(f_v), self.jac)
        return self.jac

    def state(self, k: int, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Diagnostics of one wheel and the wheelset's generalized force, current state (all
        wheelsets evaluated once per coordinate read: a sample asks for every wheel)."""
        q_sys, qt_sys = self.model.step_coordinates()
        if self._state_of is not q_sys:
            if self._index is None:
                self._index = np.concatenate([self.model.node_index(ws.body) + np.arange(6)
                                              for ws in self.wheelsets])
            args = list(self._args())
            args[-1] = self._state_diag
            _group_forces(q_sys[self._index], qt_sys[self._index], *args, self._state_f)
            self._state_of = q_sys  # held: its id is not reused while it is compared
        i = 0 if side == "left" else 1
        return self._state_diag[k, i].copy(), self._state_f[6 * k:6 * k + 6].copy()


class _MassContactGroup(_ContactGroup):
    """The wheels of one contact table on track masses in one generic element: its nodes are
    the wheelsets and then each wheel's contact track mass (wheel ``w = 2 k + (0 left, 1
    right)`` of wheelset ``k`` on node ``n + w``)."""

    def finish(self) -> None:
        model = self.model
        n = len(self.wheelsets)
        rails_bodies = []
        for seat in self.seats:
            for side in SIDES_LR:
                node = seat._contact_nodes[side]
                rails_bodies.append(next(b for b in seat.track_bodies if b._node == node))
        bodies = [ws.body for ws in self.wheelsets] + rails_bodies
        self.bodies = bodies
        self.refs = np.array([model.reference_coordinates(b) for b in bodies])
        self.wheel_ws = np.repeat(np.arange(n, dtype=np.int64), 2)
        self.wheel_rail = n + np.arange(2 * n, dtype=np.int64)
        self.wheel_sides = np.tile(self.sides, n)
        self.irr = np.zeros((2 * n, 6))
        self.diag = np.zeros((2 * n, N_DIAG))
        self.work = np.zeros((2 * n, 11, 2))
        self._add_element(model, [b._node for b in bodies])

    def gather(self) -> None:
        for k, seat in enumerate(self.seats):
            self.irr[2 * k] = seat.irregularity("left")
            self.irr[2 * k + 1] = seat.irregularity("right")

    def _args(self):
        t = self.table
        return (self.refs, self.wheel_ws, self.wheel_rail, self.wheel_sides, t.y_m, t.yaw_rad,
                self.vals, self.irr, self.par, self.ktab, self.work, self.diag, JOINT_ROTATION)

    def _kernels(self):
        return _mass_forces, _mass_jacobian

    def state(self, k: int, side: str) -> tuple[np.ndarray, np.ndarray]:
        q_sys, qt_sys = self.model.step_coordinates()
        if self._state_of is not q_sys:
            if self._index is None:
                self._index = np.concatenate([self.model.node_index(b) + np.arange(6)
                                              for b in self.bodies])
            args = list(self._args())
            args[-2] = self._state_diag
            _mass_forces(q_sys[self._index], qt_sys[self._index], *args, self._state_f)
            self._state_of = q_sys
        w = 2 * k + (0 if side == "left" else 1)
        return self._state_diag[w].copy(), self._state_f[6 * k:6 * k + 6].copy()


SIDES_LR = ("left", "right")


def add_wheel_rails(model: MbsModel, wheelsets, rails, tables, *,
                    settings: WheelRailSettings | None = None,
                    element: str = "generic") -> list[WheelRailHandle]:
    """Add the contact elements of all *wheelsets* (``tables[i]`` the contact table of
    ``wheelsets[i]``) on *rails*: with ``element="generic"`` one generic element per table
    (:data:`ELEMENTS`; rigid track or track masses), with ``"connectors"`` (or the explicit
    coupling) :func:`add_wheel_rail` per wheelset. The same contact law and kinematics either
    way (tests/unit/mbs/test_wheel_rail_generic.py)."""
    if element not in ELEMENTS:
        raise unknown_name_error("wheel-rail element", element, ELEMENTS, where="add_wheel_rails")
    settings = settings or WheelRailSettings()
    from trainsim3d.track.support import RigidTrack

    if element == "connectors" or settings.coupling != "implicit":
        return [add_wheel_rail(model, ws, rails, table, settings=settings)
                for ws, table in zip(wheelsets, tables)]
    kind = _ContactGroup if isinstance(rails.support, RigidTrack) else _MassContactGroup
    groups: dict[int, _ContactGroup] = {}
    handles = []
    for ws, table in zip(wheelsets, tables):
        group = groups.get(id(table))
        if group is None:
            group = groups[id(table)] = kind(model, rails, table, settings)
        seat = rails.attach(ws)
        k = group.add(ws, seat)
        wheels = {side: WheelContactHandle(
            side=side, _connector=-1, _group=group,
            _call=(lambda mbs, _c, group=group, k=k, side=side: group.state(k, side)))
            for side in SIDES_LR}
        step = float(table.y_m[1] - table.y_m[0])
        rails.set_lateral_limits(ws, -float(table.y_m[-1]) + step, -float(table.y_m[0]) - step)
        handles.append(WheelRailHandle(prefix=f"v{ws.vehicle}_ws{ws.index}", left=wheels["left"],
                                       right=wheels["right"], _wheelset=ws, _rails=rails))
    for group in groups.values():
        group.finish()
    return handles


def time_contact_elements(model: MbsModel, handles) -> "callable":
    """Wrap the user functions of the contact elements of *handles* with a timer (benchmarks).

    Returns a function giving ``(calls, CPU seconds)`` spent inside them so far (force and
    Jacobian evaluations of generic elements, force evaluations of connectors). CPU time, not
    wall time: on a loaded machine a wall-clock timer counts the waits for a core. The timer
    adds two ``process_time`` calls per evaluation (about 1 us)."""
    import time

    calls, spent = [0], [0.0]

    def timed(fn):
        def wrapper(*args):
            t0 = time.process_time()
            out = fn(*args)
            spent[0] += time.process_time() - t0
            calls[0] += 1
            return out
        return wrapper

    mbs = model.mbs
    seen = set()
    for handle in handles:
        for wheel in (handle.left, handle.right):
            group = wheel._group
            if group is not None:
                if id(group) not in seen:
                    seen.add(id(group))
                    for name in ("forceUserFunction", "jacobianUserFunction"):
                        fn = mbs.GetObjectParameter(group.element, name)["function"]
                        mbs.SetObjectParameter(group.element, name, timed(fn))
            elif wheel._connector not in seen:
                seen.add(wheel._connector)
                name = "springForceTorqueUserFunction"
                fn = mbs.GetObjectParameter(wheel._connector, name)["function"]
                mbs.SetObjectParameter(wheel._connector, name, timed(fn))
    return lambda: (calls[0], spent[0])
