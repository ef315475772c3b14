"""The parts' real LDraw meshes in the 3D scene (when an LDraw library is configured).

The geometry is the instruction pictures' (:mod:`pibrick.server.rendering.ldraw_meshes`: the same
reader, the same part triangles, the same placement and colours); here it is only moved into the
scene frame and merged. A point ``v`` (LDU) of a part file placed with rotation ``M`` and origin
``t`` (:func:`~pibrick.server.rendering.ldraw_meshes.placement`, catalogue/LDraw frame: x rear,
y down, z right) lies in the scene (metres of the model: x rear, y right, z up) at

    ``S (M v + t) * 0.4e-3``,  ``S = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]``

(``(x, y, z)_scene = (x, z, -y)_catalogue``, as the boxes' ``_to_scene`` of the geometry frame;
``S`` is a proper rotation, so the triangles keep their winding). :func:`merged_meshes` merges
the parts of one scene node into one indexed mesh per RGB colour; the part meshes themselves are
read once per process and part and colour (cached on the library), so a rebuild only applies
the placements with numpy.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from pibrick.core.lego.geometry import PlacedPart
from pibrick.server.rendering.ldraw_library import LdrawLibrary
from pibrick.server.rendering.ldraw_meshes import part_colour_meshes, placement

__all__ = ["LDU_M", "SCENE_FROM_LDRAW", "NodeMesh", "merged_meshes", "placed_part_meshes"]

#: Scene units (metres of the model) per LDU.
LDU_M = 0.4e-3
#: Catalogue/LDraw axes (rear, down, right) -> scene axes (rear, right, up).
SCENE_FROM_LDRAW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True, slots=True)
class NodeMesh:
    """One colour of a scene node: ``vertices`` (V, 3) float32 scene units relative to the
    node, ``faces`` (F, 3) uint32."""

    rgb: tuple[int, int, int]
    vertices: np.ndarray
    faces: np.ndarray

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def placed_part_meshes(
    lib: LdrawLibrary, p: PlacedPart, offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> list[NodeMesh]:
    """The meshes (one per colour) of one placed part shifted by ``offset_mm`` (catalogue
    frame, mm), in scene units relative to the node it is drawn under."""
    m, t = placement(p, offset_mm)
    rot = SCENE_FROM_LDRAW @ m * LDU_M
    shift = SCENE_FROM_LDRAW @ t * LDU_M
    return [
        NodeMesh(rgb, (verts @ rot.T + shift).astype(np.float32), faces)
        for rgb, verts, faces in part_colour_meshes(lib, p.part, p.colour)
    ]


def merged_meshes(
    lib: LdrawLibrary, parts: Iterable[tuple[PlacedPart, tuple[float, float, float]]]
) -> list[NodeMesh]:
    """``(part, offset_mm)`` pairs drawn under one scene node, merged into one mesh per colour
    (in order of first appearance)."""
    groups: dict[tuple[int, int, int], list[NodeMesh]] = {}
    for p, offset in parts:
        for nm in placed_part_meshes(lib, p, offset):
            groups.setdefault(nm.rgb, []).append(nm)
    out = []
    for rgb, meshes in groups.items():
        starts = np.cumsum([0] + [len(nm.vertices) for nm in meshes[:-1]])
        verts = np.concatenate([nm.vertices for nm in meshes])
        faces = np.concatenate([nm.faces + np.uint32(s) for nm, s in zip(meshes, starts)])
        out.append(NodeMesh(rgb, verts, faces.astype(np.uint32)))
    return out
