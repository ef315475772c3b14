"""The placed parts' real geometry from an LDraw library: shared by the instruction pictures and the 3D scene.

One reader (:func:`pibrick.core.lego.ldraw_parts.read_part` through
:class:`~pibrick.server.rendering.ldraw_library.LdrawLibrary`) and one placement rule for both:

* :func:`part_triangles`: a catalogue part's triangles in its own LDraw frame (LDU) and their
  colour codes, from :meth:`~pibrick.server.rendering.ldraw_library.LdrawLibrary.picture_mesh`
  (the triangles inside pin and axle holes left out); a part without a library file (the
  ``ldraw_official`` False placeholders: EV3 brick, multiplexers, angle sensor) is a box of its
  catalogue envelope;
* :func:`placement`: the rotation and origin (LDU, catalogue/LDraw frame) of a
  :class:`~pibrick.core.lego.geometry.PlacedPart`: its orientation matrix, its origin from the
  envelope centre as the LDraw writer places it (``centre - M @ bbox_centre_ldu``);
* :func:`palette`: the library's ``LDConfig.ldr`` colours (``0 !COLOUR ... CODE c VALUE
  #rrggbb``), a code it lacks from :func:`~pibrick.core.lego.geometry.rgb_of`;
* :func:`part_colour_meshes`: a part placed in one colour as indexed meshes, one per RGB colour
  (shared vertices merged), cached per library, part and colour: what the scene sends.
"""

from __future__ import annotations

import re

import numpy as np
from pibrick.core.lego.catalogue import orientation, part
from pibrick.core.lego.geometry import PlacedPart, rgb_of

from .ldraw_library import LdrawLibrary

__all__ = ["LDU_PER_MM", "box_triangles", "palette", "part_colour_meshes", "part_triangles", "placement"]

#: LDraw units per millimetre (1 LDU = 0.4 mm).
LDU_PER_MM = 2.5
_COLOUR_RE = re.compile(r"^0\s+!COLOUR\s+\S+\s+CODE\s+(\d+)\s+VALUE\s+#([0-9A-Fa-f]{6})", re.MULTILINE)


def palette(lib: LdrawLibrary) -> dict[int, tuple[int, int, int]]:
    """RGB of the LDraw colour codes of the library's ``LDConfig.ldr`` (cached on the library)."""
    cached = getattr(lib, "_pibrick_palette", None)
    if cached is not None:
        return cached
    text = lib.source("../LDConfig.ldr") or _read_ldconfig(lib) or ""
    pal = {int(c): (int(v[0:2], 16), int(v[2:4], 16), int(v[4:6], 16)) for c, v in _COLOUR_RE.findall(text)}
    lib._pibrick_palette = pal  # type: ignore[attr-defined]
    return pal


def _read_ldconfig(lib: LdrawLibrary) -> str | None:
    path = lib.root / "LDConfig.ldr"
    return path.read_text(encoding="utf-8", errors="replace") if path.is_file() else None


def box_triangles(size_mm: tuple[float, float, float]) -> np.ndarray:
    """The 12 triangles (12, 3, 3) of a box of ``size_mm`` centred on the origin, LDU."""
    h = np.array(size_mm) * LDU_PER_MM / 2
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * h
    quads = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    tris = [(q[0], q[1], q[2]) for q in quads] + [(q[0], q[2], q[3]) for q in quads]
    return c[np.array(tris)]


def part_triangles(lib: LdrawLibrary, number: str) -> tuple[np.ndarray, np.ndarray]:
    """(triangles (n, 3, 3) LDU in the part's frame, colour codes (n,)) of a catalogue part
    (module docstring; 16: the colour the part is placed with)."""
    pt = part(number)
    mesh = lib.picture_mesh(pt.ldraw_file) if pt.ldraw_official else None
    if mesh is None or not len(mesh.triangles):
        tris = box_triangles(pt.bbox_mm) + np.array(pt.bbox_centre_ldu)
        return tris, np.full(len(tris), 16, dtype=np.int32)
    return mesh.triangles, mesh.tri_colours


def placement(p: PlacedPart, offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Rotation ``M`` (3, 3) and origin ``t`` (3,) in LDU of a placed part shifted by
    ``offset_mm`` (catalogue/LDraw frame): a point ``v`` of the part file lies at ``M v + t``."""
    m = np.array(orientation(p.orient)).reshape(3, 3)
    centre = (np.array((p.x_mm, p.y_mm, p.z_mm)) + np.array(offset_mm)) * LDU_PER_MM
    return m, centre - m @ np.array(part(p.part).bbox_centre_ldu)


def part_colour_meshes(
    lib: LdrawLibrary, number: str, colour: int
) -> tuple[tuple[tuple[int, int, int], np.ndarray, np.ndarray], ...]:
    """``(rgb, vertices (V, 3) LDU in the part's frame, faces (F, 3) uint32)`` per colour of a
    part placed in LDraw colour ``colour``: the triangles of :func:`part_triangles` with equal
    vertices merged (cached on the library per part and colour)."""
    cache = getattr(lib, "_pibrick_colour_meshes", None)
    if cache is None:
        cache = lib._pibrick_colour_meshes = {}  # type: ignore[attr-defined]
    key = (number, int(colour))
    hit = cache.get(key)
    if hit is not None:
        return hit
    tris, codes = part_triangles(lib, number)
    codes = np.where(codes == 16, int(colour), codes)
    pal = palette(lib)
    by_rgb: dict[tuple[int, int, int], list[int]] = {}
    for code in np.unique(codes):
        rgb = pal.get(int(code), rgb_of(int(code)))
        by_rgb.setdefault(rgb, []).append(int(code))
    out = []
    for rgb, group in sorted(by_rgb.items()):
        t = tris[np.isin(codes, group)]
        verts, inverse = np.unique(t.reshape(-1, 3), axis=0, return_inverse=True)
        out.append((rgb, verts, inverse.reshape(-1, 3).astype(np.uint32)))
    result = tuple(out)
    cache[key] = result
    return result
