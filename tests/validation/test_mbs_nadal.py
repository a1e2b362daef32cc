"""Flange climb of a wheelset held at an angle of attack against Nadal's limit.

Nadal's single-point flange-climb criterion (Nadal, M. J., "Locomotives a vapeur", Collection
Encyclopedie Scientifique, Paris, 1908 [recalled]; the form used in Iwnicki (ed.), Handbook of
Railway Vehicle Dynamics, 2006, chapter on derailment [recalled]): climbing starts when the
flanging wheel's ``Y/Q`` reaches ``(tan d - mu) / (1 + mu tan d)``, ``d`` the largest flange
contact angle on the climbing path and ``mu`` the friction on the gauge face, when the angle of attack is large
enough for the lateral creep force to saturate (about 10 mrad and more). At smaller angles of
attack the creep force is not saturated and a higher ``Y/Q`` is needed (the known trend behind
angle-of-attack-dependent climb limits, same handbook chapter [recalled]).

References
----------
NADAL_1908
IWNICKI_2006
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainsim3d.contact import ContactGeometry, WheelsetTrack
from trainsim3d.mbs.contact_table import build_wheel_rail_table
from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.system import MbsModel
from trainsim3d.mbs.wheel_rail import JOINT_ROTATION, add_wheel_rail, rail_friction
from trainsim3d.mbs.wheelset import add_wheelset
from trainsim3d.metrics import nadal_limit
from trainsim3d.track import load_route

LOAD_N = 100e3
PUSH_RATE_NPS = 40e3


@pytest.fixture(scope="module")
def geometry():
    setup = WheelsetTrack(nominal_radius_m=0.42, rail_inclination_rad=math.atan(1 / 40))
    return ContactGeometry("LM", "CHN60", setup, multi_point_gap_m=5e-3)


@pytest.fixture(scope="module")
def table(geometry):
    # yaw rows at the two held angles of attack (contact-package convention: -psi)
    return build_wheel_rail_table(geometry, y_step_m=2e-4, y_max_m=0.016,
                                  yaw_rad=(-0.01, -0.002, 0.0))


def _push(table, angle_of_attack_rad, duration_s):
    """Wheelset at 5 m/s, yaw held (nose to the left), pushed left by a rising force."""
    route = load_route("level_tangent_10km")
    model = MbsModel()
    ws = add_wheelset(model, route, vehicle=1, index=1, s_m=100.0, mass_kg=1200.0,
                      roll_yaw_inertia_kgm2=700.0, spin_inertia_kgm2=100.0, radius_m=0.42,
                      contact_half_spacing_m=0.7465, speed_mps=5.0, lateral_m=5e-3,
                      yaw_rad=angle_of_attack_rad)
    rails = Rails(model, route)
    handle = add_wheel_rail(model, ws, rails, table)
    lateral = route.frame(100.0)[1]
    model.add_force(ws.body, lambda t: (0.0, 0.0, -LOAD_N))
    model.add_force(ws.body, lambda t: tuple(PUSH_RATE_NPS * t * lateral))
    model.add_spring_to_ground(ws.body, stiffness=(0, 0, 0, 1e8, 0, 0),
                               damping=(0, 0, 0, 1e5, 0, 0), local_rotation=JOINT_ROTATION)
    rows = []

    def sample(t):
        st = handle.wheel_state(model, "left")
        y = rails.wheelset_relative_pose(model, ws)[0]
        rows.append((t, -st["Y_n"] / max(st["Q_n"], 1.0), st["tread_N_n"], st["Q_n"], y))
        if y > 0.010:
            model.request_stop("flange climbed past 10 mm")
    model.add_sampler(0.01, sample)
    model.solve(duration_s)
    return np.array(rows)


def _climb_onset(rows, settle_s=0.8):
    """First sample after the flange impact has settled where the tread carries no load: the
    wheel rides on its flange alone and starts up it. Returns (Y/Q there, index) or None."""
    late = np.flatnonzero((rows[:, 0] > settle_s) & (rows[:, 2] < 1e-3 * rows[:, 3])
                          & (rows[:, 3] > 0.0))
    return (float(rows[late[0], 1]), int(late[0])) if late.size else None


def _nadal_limit(geometry, angle_of_attack_rad, mu):
    angles = []
    for y in np.arange(4e-3, 12e-3, 1e-4):
        try:
            angles.append(geometry.solve(-float(y), yaw_rad=-angle_of_attack_rad)
                          .left[0].contact_angle_rad)
        except ValueError:
            break
    return float(nadal_limit(max(angles), mu))


def test_climb_starts_at_nadal_limit_and_later_at_small_angle_of_attack(geometry, table):
    mu = rail_friction("dry").gauge_face
    limit = _nadal_limit(geometry, 0.01, mu)  # 0.970 for the 68.4 deg LM flange, mu 0.45
    rows = _push(table, 0.01, 2.6)
    onset = _climb_onset(rows)
    assert onset is not None, "no flange climb within the push"
    ratio, _ = onset
    # 10 %: the brief's bound. Nadal ignores the longitudinal and spin creepages, which take
    # part of the friction and so raise the climbing Y/Q by a few per cent
    assert ratio == pytest.approx(limit, rel=0.10)

    small = _push(table, 0.002, 2.4)
    # at 2 mrad the creep force is far from saturation: Y/Q climbs 15 % beyond the 10 mrad
    # onset with the tread still loaded (no climb)
    beyond = small[:, 1] > 1.15 * ratio
    assert beyond.any(), "the push did not reach 1.15 times the 10 mrad climbing Y/Q"
    first = int(np.flatnonzero(beyond)[0])
    assert _climb_onset(small[:first + 1]) is None
    assert small[first, 2] > 0.05 * small[first, 3]
