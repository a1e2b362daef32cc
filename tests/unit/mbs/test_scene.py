"""Body shapes follow the bodies; GLB round trip; PNG rendering headless."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from trainsim3d.errors import InputError
from trainsim3d.mbs.placement import track_pose
from trainsim3d.mbs.scene import Scene
from trainsim3d.mbs.system import MbsModel
from trainsim3d.report.scene3d import export_glb, render_png
from trainsim3d.track import load_route


def _model_with_box():
    route = load_route("curve_r300")
    s = route.start_m + 120.0
    p, rot = track_pose(route, s, height_m=2.0)
    model = MbsModel()
    body = model.add_rigid_body("car", mass_kg=1e4, inertia_kgm2=(1e4, 1e5, 1e5),
                                position_m=p, rotation=rot)
    scene = Scene()
    scene.add_box(body, (10.0, 3.0, 2.0), color=(200, 60, 40, 255))
    return model, body, scene, p, rot


def test_shape_is_placed_at_the_body_pose():
    """Box corners map through x = p + R x_local (rigid transformation, exact)."""
    model, body, scene, p, rot = _model_with_box()
    (placed,) = scene.meshes(model)
    local = trimesh.creation.box(extents=[10.0, 3.0, 2.0]).vertices
    assert np.allclose(placed.mesh.vertices, p + local @ rot.T, atol=1e-9)
    assert placed.mesh.volume == pytest.approx(60.0)
    with pytest.raises(InputError, match="has a shape already"):
        scene.add_box(body, (1, 1, 1))


def test_glb_round_trip_and_png(tmp_path):
    model, body, scene, p, rot = _model_with_box()
    meshes = scene.meshes(model)
    glb = export_glb(meshes, tmp_path / "scene.glb")
    loaded = trimesh.load(glb, force="scene")
    assert sum(len(g.faces) for g in loaded.geometry.values()) == 12
    bounds = np.asarray(loaded.bounds)
    assert np.allclose(bounds, meshes[0].mesh.bounds, atol=1e-5)
    png = render_png(meshes, tmp_path / "scene.png", title="a $weird$ name")
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.shape[0] == 675 and img.shape[1] == 1200
    # the body is drawn: some pixels are clearly red (the box colour, shaded)
    red = (img[..., 0] > 0.3) & (img[..., 1] < 0.5 * img[..., 0]) & (img[..., 2] < 0.5 * img[..., 0])
    assert red.sum() > 500
