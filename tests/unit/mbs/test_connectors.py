"""Compiled (symbolic) suspension elements and vectorised state reads against the Python path."""

from __future__ import annotations

import numpy as np
import pytest

from trainsim3d.forces.suspension import FLOAT_OPS
from trainsim3d.mbs.bogie import _wedge_law
from trainsim3d.mbs.connectors import add_spring_damper, element_force
from trainsim3d.mbs.system import MbsModel, SolverSettings, rotation_matrices
from trainsim3d.mbs.wagon import centre_plate_law, side_bearing_law
from trainsim3d.params.mbs import load_mbs_wagon

import exudyn as exu


def _element_at(law, *, compiled: bool, q, q_t):
    """One body on one law element to ground, put at coordinates q, q_t; the element's six
    values and its kinematics (d, phi, v, omega) read from Exudyn."""
    model = MbsModel(settings=SolverSettings(compiled_laws=compiled))
    body = model.add_rigid_body("b", mass_kg=100.0, inertia_kgm2=(1.0, 2.0, 3.0),
                                position_m=(0.0, 0.0, 0.5))
    element = add_spring_damper(model, (None, body), name="e", point_m=(0.0, 0.0, 0.5),
                                frame=np.eye(3), law=law)
    model.assemble()
    sd = model.mbs.systemData
    for config in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetODE2Coordinates(list(q), configuration=config)
        sd.SetODE2Coordinates_t(list(q_t), configuration=config)
    get = model.mbs.GetObjectOutput
    ovt = exu.OutputVariableType
    kinematics = [np.asarray(get(element._object, v)) for v in
                  (ovt.DisplacementLocal, ovt.Rotation, ovt.VelocityLocal,
                   ovt.AngularVelocityLocal)]
    return element_force(model, element), kinematics


@pytest.mark.parametrize("which", ["wedges", "centre_plate", "side_bearing"])
def test_compiled_law_equals_the_python_law(which):
    """The symbolic element (recorded from the same law) gives the Python element's forces.

    40 random states spanning the laws' branches (bowl clearance 3 mm: offsets of 0-9 mm;
    loading and unloading wedges; rocking moments past their F_v R clip; bearings lifting off;
    the centre plate's stick/slip friction sticking and slipping, from a random committed
    state whose symbolic leaves the compiled element reads).
    Both evaluate the same IEEE operations, so they agree to round-off (1e-9 of the largest).
    The Python element itself is the law with plain floats at Exudyn's kinematics (exact).
    """
    wagon = load_mbs_wagon("c80")
    law = {"wedges": _wedge_law, "centre_plate": centre_plate_law,
           "side_bearing": side_bearing_law}[which](wagon)
    rng = np.random.default_rng(7)
    for _ in range(40):
        q = np.concatenate([rng.normal(0.0, 4e-3, 3), rng.normal(0.0, 4e-3, 3)])
        q_t = np.concatenate([rng.normal(0.0, 0.02, 3), rng.normal(0.0, 0.05, 3)])
        if which == "centre_plate":
            # a committed stick/slip state: anchors near the offsets, limits from 0 to 3 MN
            # (the trial force k |d - anchor| is about 2 MN: both the stick and slip branches)
            law.friction.set(*rng.normal(0.0, 4e-3, 3), rng.uniform(0.0, 3e6))
        compiled, _ = _element_at(law, compiled=True, q=q, q_t=q_t)
        python, (d, phi, v, w) = _element_at(law, compiled=False, q=q, q_t=q_t)
        scale = max(1.0, float(np.max(np.abs(python))))
        assert np.max(np.abs(compiled - python)) <= 1e-9 * scale
        direct = np.array([float(x) for x in law(d, phi, v, w, FLOAT_OPS)])
        assert np.max(np.abs(direct - python)) <= 1e-9 * scale


def test_body_kinematics_equal_the_per_body_reads():
    """Positions, rotations, velocities and global angular velocities from one coordinate read
    equal Exudyn's per-body outputs (round-off) for turned, spinning bodies."""
    model = MbsModel()
    rng = np.random.default_rng(3)
    bodies = []
    for k in range(4):
        axis = rng.normal(size=3)
        rot = rotation_matrices((0.7 * axis / np.linalg.norm(axis))[None])[0]
        bodies.append(model.add_rigid_body(f"b{k}", mass_kg=10.0, inertia_kgm2=(1.0, 2.0, 3.0),
                                           position_m=rng.normal(size=3), rotation=rot,
                                           velocity_mps=rng.normal(size=3),
                                           angular_velocity_radps=(0.0, 40.0, 1.0)))
    model.solve(0.05)
    p, r, v, w = model.body_kinematics(bodies)
    for k, body in enumerate(bodies):
        assert np.allclose(p[k], model.position(body), atol=1e-12)
        assert np.allclose(r[k], model.rotation(body), atol=1e-12)
        assert np.allclose(v[k], model.velocity(body), atol=1e-12)
        assert np.allclose(w[k], model.angular_velocity(body), atol=1e-11)


def test_rotation_matrices_are_rodrigues():
    """About z by 0.3 rad by hand; a zero vector gives the identity; orthonormal otherwise."""
    c, s = np.cos(0.3), np.sin(0.3)
    r = rotation_matrices(np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.0], [1.0, -2.0, 0.5]]))
    assert np.allclose(r[0], [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    assert np.allclose(r[1], np.eye(3), atol=0.0)
    assert np.allclose(r[2] @ r[2].T, np.eye(3), atol=1e-14)
