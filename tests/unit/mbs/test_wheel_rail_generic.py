"""The fast contact path (all wheelsets in one generic element, compiled Jacobian) against the
reference path (one connector per wheelset): the same forces at the same state, the same motion."""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.mbs.rails import Rails
from trainsim3d.mbs.system import MbsModel
from trainsim3d.mbs.wheel_rail import add_wheel_rails
from trainsim3d.mbs.wheelset import add_wheelset
from trainsim3d.track import load_route

from .conftest import RADIUS_M, ROLL_YAW_INERTIA_KGM2, SPIN_INERTIA_KGM2, WHEELSET_MASS_KG

# offsets (lateral m, yaw rad) that put wheels on the tread, near the flange root and on the
# flange (two-point contact), both sides
POSES = [(0.0, 0.0), (0.004, 0.003), (-0.007, -0.004), (0.0095, 0.006)]
# milder offsets for free motion (on the flange the built pose is a deep penetration)
MOTION_POSES = [(0.0, 0.0), (0.003, 0.002), (-0.004, -0.002), (0.005, 0.0)]


def _model(table, element, *, support, poses=POSES, route="curve_r300", s_m=3300.0):
    alignment = load_route(route)
    model = MbsModel()
    rails = Rails(model, alignment, support=support)
    sets = [add_wheelset(model, alignment, vehicle=1, index=k + 1, s_m=s_m + 3.0 * k,
                         mass_kg=WHEELSET_MASS_KG, roll_yaw_inertia_kgm2=ROLL_YAW_INERTIA_KGM2,
                         spin_inertia_kgm2=SPIN_INERTIA_KGM2, radius_m=RADIUS_M,
                         contact_half_spacing_m=0.7465, speed_mps=16.0, lateral_m=y,
                         yaw_rad=yaw)
            for k, (y, yaw) in enumerate(poses)]
    for ws in sets:
        model.add_force(ws.body, lambda t: (0.0, 0.0, -80e3))
    handles = add_wheel_rails(model, sets, rails, [table] * len(sets), element=element)
    return model, handles


SUPPORTS = ["rigid", "zhai_ballasted"]  # ground anchors; track masses (two bodies per wheel)


@pytest.mark.parametrize("support", SUPPORTS)
def test_same_forces_at_the_same_state(fine_table, support):
    """At the built state (wheels sunk into the rails by the build's static height, moving at
    16 m/s on the R 300 m curve with lateral shifts and yaw), every diagnostic of every wheel
    agrees: the two paths compute the same kinematics by different routes (Exudyn's connector
    outputs against Rodrigues' formula and the anchor frames in compiled code) and call the same
    kernel, so they differ by rounding only (1e-9 relative, plus 1e-6 absolute for quantities
    near zero such as spin creepage; forces are 1e4-1e5 N)."""
    ref_model, ref = _model(fine_table, "connectors", support=support)
    fast_model, fast = _model(fine_table, "generic", support=support)
    ref_model.assemble()
    fast_model.assemble()
    loaded = 0
    for a, b in zip(ref, fast):
        for side in ("left", "right"):
            sa = a.wheel_state(ref_model, side)
            sb = b.wheel_state(fast_model, side)
            for key in sa:
                assert sb[key] == pytest.approx(sa[key], rel=1e-9, abs=1e-6), (a.prefix, side,
                                                                                key)
            loaded += sa["flange_N_n"] > 0.0
    assert loaded >= 1  # the flange case is in it


@pytest.mark.parametrize("support", SUPPORTS)
def test_same_motion(fine_table, support):
    """0.1 s of free motion from those poses: lateral shift and yaw of every wheelset and the
    wheel forces agree. Both solves stop at Newton's tolerance (relative 1e-6 of MbsModel), with
    different Jacobians (the connectors' from Exudyn, the generic element's from the compiled
    differences) and so different Newton paths. Measured over 0.5 s: 2e-7 mm, 6e-8 mrad,
    1e-6 kN apart; the bounds (1e-4 mm, 1e-3 mrad, 1e-4 relative on Q and Y) leave room for
    other platforms' rounding and still fail on any change of the law or the kinematics (a
    1 % change of one wheel's force moves Q by 0.5 kN)."""
    results = []
    for element in ("connectors", "generic"):
        # on track masses the built pose starts from zero penetration on light rail masses and
        # the reference path's Newton fails with offsets (issue 10: known); centred wheelsets
        # on the curve still run into their flanging equilibrium
        poses = MOTION_POSES if support == "rigid" else [(0.0, 0.0)] * 4
        model, handles = _model(fine_table, element, support=support, poses=poses)
        model.solve(0.1)
        results.append([h.sample(model) for h in handles])
    for a, b in zip(*results):
        for key in a:
            if key.endswith("_y_mm"):
                assert b[key] == pytest.approx(a[key], abs=1e-4), key
            elif key.endswith("_yaw_mrad"):
                assert b[key] == pytest.approx(a[key], abs=1e-3), key
            elif key.endswith(("_Q_kN", "_Y_kN")):
                assert b[key] == pytest.approx(a[key], rel=1e-4, abs=1e-3), key
    assert np.isfinite([v for row in results[1] for v in row.values()]).all()


def test_whole_wagon_on_track_masses_passes_the_first_contact():
    """A loaded C70 on zhai_ballasted track, moving at 60 km/h on the tangent before the R 500 m
    curve: with the per-wheel connectors Newton failed within the first 15 steps (0.007 s,
    measured; their Jacobian lacks the creep forces' velocity derivative, which outweighs a
    36 kg rail mass's inertia). The generic element's Jacobian has it: 0.05 s (100 steps, past
    the first contact of every wheel and the first few contact bounces) run through, and every
    wheel carries load (the wagon has landed on its rails, not bounced off them)."""
    from trainsim3d.mbs import ConsistVehicle, build_consist
    from trainsim3d.params.mbs import load_mbs_wagon
    from trainsim3d.params.track3d import track3d_from_table
    from trainsim3d.params.vehicles import load_vehicle

    settings = track3d_from_table({"track_model": "zhai_ballasted", "settle_s": 0.04,
                                   "output_interval_s": 0.01}, where="test [track3d]")
    wagon = ConsistVehicle(name="c70", wagon=load_mbs_wagon("c70"),
                           length_m=load_vehicle("c70").length_m)
    consist = build_consist([wagon], load_route("curve_r500"), settings=settings,
                            start_s_m=250.0, speed_mps=60.0 / 3.6)
    histories = consist.run(0.01, output_interval_s=0.01)
    q_kn = [histories[f"v1_ws{w}_{side}_Q_kN"][-1] for w in range(1, 5)
            for side in ("left", "right")]
    assert np.isfinite(q_kn).all() and min(q_kn) > 10.0, q_kn
