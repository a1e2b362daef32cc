"""Shapes of the bodies of a 3-D model, placed at the model's current configuration.

Builders register a trimesh shape (in body axes, metres) for each body they create; at output
time :meth:`Scene.meshes` returns every shape moved to its body's current pose
``x_global = p + R x_local``, ready for :mod:`trainsim3d.report.scene3d` to export (GLB) and
render (PNG). Exudyn's own graphics are not used: the picture must be made headless.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from trainsim3d.errors import InputError
from trainsim3d.mbs.system import BodyHandle, MbsModel


@dataclass(frozen=True)
class PlacedMesh:
    """One body's mesh in global coordinates with its display colour (RGBA 0-255)."""

    name: str
    mesh: trimesh.Trimesh
    color: tuple[int, int, int, int]


class Scene:
    """The shapes of a model's bodies (body name -> local mesh and colour)."""

    def __init__(self) -> None:
        self._shapes: dict[str, tuple[BodyHandle, trimesh.Trimesh, tuple[int, int, int, int]]] = {}

    def add(self, body: BodyHandle, mesh: trimesh.Trimesh,
            color: tuple[int, int, int, int] = (150, 150, 160, 255)) -> None:
        """Register *mesh* (body axes) as the shape of *body*."""
        if body.name in self._shapes:
            raise InputError(f"3-D scene: body '{body.name}' has a shape already")
        if len(mesh.faces) == 0:
            raise InputError(f"3-D scene: the shape of body '{body.name}' has no faces")
        self._shapes[body.name] = (body, mesh.copy(), tuple(int(c) for c in color))

    def add_box(self, body: BodyHandle, extents_m, *, offset_m=(0.0, 0.0, 0.0),
                color=(150, 150, 160, 255)) -> None:
        """A box of ``extents_m`` (x, y, z) centred at ``offset_m`` in body axes."""
        box = trimesh.creation.box(extents=[float(e) for e in extents_m])
        box.apply_translation([float(v) for v in offset_m])
        self.add(body, box, color)

    def add_wheelset_shape(self, body: BodyHandle, *, radius_m: float, half_spacing_m: float,
                           color=(90, 90, 100, 255)) -> None:
        """Two wheels (discs about the body y axis) on an axle."""
        parts = []
        for sign in (1.0, -1.0):
            wheel = trimesh.creation.cylinder(radius=radius_m, height=0.14, sections=32)
            wheel.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
            wheel.apply_translation([0.0, sign * half_spacing_m, 0.0])
            parts.append(wheel)
        axle = trimesh.creation.cylinder(radius=0.09, height=2.0 * half_spacing_m + 0.3,
                                         sections=16)
        axle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
        parts.append(axle)
        self.add(body, trimesh.util.concatenate(parts), color)

    def __len__(self) -> int:
        return len(self._shapes)

    def meshes(self, model: MbsModel) -> list[PlacedMesh]:
        """Every shape moved to its body's current pose in *model*."""
        out = []
        for name, (body, mesh, color) in self._shapes.items():
            transform = np.eye(4)
            transform[:3, :3] = model.rotation(body)
            transform[:3, 3] = model.position(body)
            placed = mesh.copy()
            placed.apply_transform(transform)
            out.append(PlacedMesh(name=name, mesh=placed, color=color))
        return out
