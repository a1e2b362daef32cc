"""Wheel-rail contact element: one Exudyn connector per wheel, evaluated inside the implicit solve.

Each wheel is an ``ObjectConnectorRigidBodySpringDamper`` between its rail marker (a ground
anchor following the track, or the rail mass of :mod:`trainsim3d.mbs.rails`) and the wheelset
centre, whose user function computes the whole contact force and moment of that wheel with a
compiled (numba) kernel; on rigid track both wheels of a wheelset share one connector, and its
user function makes one compiled call for both (:func:`_wheels_kernel`: measured on a loaded
machine, 22 -> 14 us per connector call, the dispatch of the kernel's 21 arguments having cost
about as much as the kernel). The force is evaluated at every Newton iteration, and Exudyn
differentiates the connector numerically when it updates its (modified-Newton) Jacobian
(measured: about 13 extra calls per update), so normal contact, flange contact and creep all sit
inside the generalized-alpha solve (the explicit alternative below is unstable, this is not).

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

How contact forces get into Exudyn: measured on 12 free wheelsets (24 contacts, 100 kN per
axle, 20 m/s, tangent, LM/CHN60), generalized-alpha at 5e-4 s, one thread, exudyn 1.13.6,
``benchmarks/bench_mbs_contact.py`` on 2026-12-15 with the 2-core machine loaded by other
users (load average 4-6): wall times are inflated two- to threefold, CPU times are the
figures to compare (two runs agreed within 20 %). "calls" = user-function calls per connector
(or per generic element) per step; "contact" = share of wall time in those calls.

=============================================  ======  =====  =======  =======  =====  =======
alternative                                    bodies  conn.  CPU s/s  wall s/s calls  contact
=============================================  ======  =====  =======  =======  =====  =======
implicit, one connector per wheelset, rigid        12     12    0.72     1.80    3.27     43 %
implicit, one connector per wheel, rigid           12     24    0.74     1.88    2.85     31 %
explicit (one pre-step evaluation, held), rigid    12     12    0.81*    2.05    1.00      0 %
implicit generic ODE2, all 24 contacts, rigid      12      1    0.67     2.04    2.70
implicit per wheel, ``moving_rail_mass``           60     24    2.19     4.62    5.39     27 %
implicit per wheel, ``zhai_ballasted``             84     24    2.92     7.03    5.83     17 %
explicit per wheel, ``zhai_ballasted``             84     24   diverged at 0.0055 s
=============================================  ======  =====  =======  =======  =====  =======

Accuracy (largest lateral difference over 1 s of a free wheelset with a 2 mm start offset
from the connector element at 1e-4 s): implicit connectors and generic ODE2 1.5 um (y after
1 s -1.1083 mm for both, -1.1098 at 1e-4 s); explicit (*) is unstable: the lateral contact
stiffness lagging one step let the lateral mode grow until the wheelset left the table at
0.064 s. Chosen: implicit connectors, one per wheelset on rigid track and one per wheel on
track masses; the generic ODE2 element (same kernel, benchmark only) costs the same and would
need a collective handle of all wheelsets. Not measured: a built-in connector whose stiffness
is updated in the pre-step with creep explicit (with a user function the connector's stiffness
and damping matrices only reach the function as arguments: Newton's iterations were the same
for 0, 2e8 and 1.1e9 N/m). Track masses cost more through more Newton iterations (5-6 calls
per step) and their stiff links; a Jacobian update every step (Exudyn's
``modifiedNewtonJacUpdatePerStep``) made it worse (16 calls per step on rigid track) or failed.
Against the issue's budget (whole three-wagon model at most 2 s per simulated second, aim 1):
rigid track fits (0.7 for the contacts plus about 0.13 for the wagons' springs), track masses
do not yet (2.2-2.9 for the contacts and track alone).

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
