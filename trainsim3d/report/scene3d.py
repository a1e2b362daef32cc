"""3-D pictures of a run: GLB export and a headless PNG rendering of placed meshes.

The GLB (binary glTF, written by trimesh) opens in any glTF viewer and browser. The PNG is drawn
with matplotlib's 3-D polygons (no display, no OpenGL), shaded by the angle between each face
normal and a fixed light direction (Lambert): ``shade = 0.35 + 0.65 max(0, n . l)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh


def export_glb(meshes: Sequence, path: str | Path) -> Path:
    """Write placed meshes (objects with ``name``, ``mesh``, ``color``) as one GLB scene."""
    scene = trimesh.Scene()
    for item in meshes:
        mesh = item.mesh.copy()
        mesh.visual.face_colors = np.tile(np.array(item.color, dtype=np.uint8),
                                          (len(mesh.faces), 1))
        scene.add_geometry(mesh, node_name=item.name, geom_name=item.name)
    path = Path(path)
    path.write_bytes(scene.export(file_type="glb"))
    return path


def render_png(meshes: Sequence, path: str | Path, *, title: str = "",
               elevation_deg: float = 18.0, azimuth_deg: float = -60.0,
               size_px: tuple[int, int] = (1200, 675)) -> Path:
    """Render placed meshes to a PNG, headless, with equal axis scales."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)
    fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for item in meshes:
        mesh = item.mesh
        tris = mesh.vertices[mesh.faces]
        shade = 0.35 + 0.65 * np.clip(mesh.face_normals @ light, 0.0, None)
        rgb = np.asarray(item.color[:3], dtype=float) / 255.0
        colors = np.clip(shade[:, None] * rgb[None, :], 0.0, 1.0)
        ax.add_collection3d(Poly3DCollection(tris, facecolors=colors, edgecolors="none"))
        lo = np.minimum(lo, mesh.vertices.min(axis=0))
        hi = np.maximum(hi, mesh.vertices.max(axis=0))
    centre = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) if np.all(np.isfinite(hi - lo)) else 1.0
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elevation_deg, azim=azimuth_deg)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    if title:
        ax.set_title(title.replace("$", r"\$"))
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
