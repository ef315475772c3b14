"""Pictures of LEGO designs drawn from the parts' real triangles (an LDraw library on disk).

A small software renderer with numpy: every placed part's triangles (from the library through
:class:`~pibrick.server.rendering.ldraw_library.LdrawLibrary`; a part without a library file is a
box of its catalogue envelope) are turned into the design's frame (the placement's rotation, its
origin from the envelope centre as the LDraw writer does; the triangles inside pin and axle holes
left out, :meth:`~pibrick.server.rendering.ldraw_library.LdrawLibrary.picture_mesh`), seen in an orthographic view from the
front left, above, and rasterised into a depth buffer in one vectorised pass over all the
picture's triangles (:func:`_rasterise`: one span per triangle and pixel row, no Python loop per
part or triangle). Each triangle is shaded by the angle between its normal and a fixed light
(two-sided, ambient 0.45 + diffuse 0.55); a placed part's view coordinates and shaded colours are
cached per library (:func:`_placed`), so each picture only scales, rasterises and composes. The
outlines are drawn where the part under a pixel changes or the depth jumps, as LPub3D-style
instructions show them. In a step picture the parts of earlier steps are faded towards white and
the step's new parts keep their colours, with a callout panel of the step's parts (one small
picture of each, ``n x``) on the right. The output is PNG.

Colours come from the library's ``LDConfig.ldr`` (``0 !COLOUR ... CODE c VALUE #rrggbb``); 16 in
a part is the colour it is placed with.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pibrick.core.lego.geometry import PlacedPart, rgb_of
from PIL import Image, ImageDraw

from .ldraw_library import LdrawLibrary
from .ldraw_meshes import palette as _palette
from .ldraw_meshes import part_triangles as _part_triangles
from .ldraw_meshes import placement

__all__ = ["PictureItem", "render_design_png", "render_parts_png"]

_LDU_PER_MM = 2.5
_LIGHT = np.array([-0.45, -0.8, -0.35])  # towards the light: front, up, left (LDraw y down)
_EPS_PX = 1e-7  # pixel centres this close outside a triangle still count as inside


@dataclass(frozen=True, slots=True)
class PictureItem:
    """A placed part of a picture: ``offset_mm`` shifts it (a module's station), ``faded`` draws it pale."""

    part: PlacedPart
    offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    faded: bool = False


def _view_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # camera ahead (-x), left (-z) and above (-y) of the model, looking at it
    f = np.array([1.0, 0.75, 1.0])
    f /= np.linalg.norm(f)
    up_world = np.array([0.0, -1.0, 0.0])
    right = np.cross(f, up_world)
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    return right, up, f


#: World (LDU) to view coordinates: rows screen right, screen down (y grows downwards), depth
#: (larger is farther); the picture then only scales and shifts the first two.
_VIEW = np.stack([_view_axes()[0], -_view_axes()[1], _view_axes()[2]])


def _placed(lib: LdrawLibrary, p: PlacedPart, offset: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """One placed part's triangles in view coordinates (:data:`_VIEW`, LDU; shape (3 coordinates,
    3 vertices, n triangles)) and their shaded RGB (0-1, (n, 3)), cached per library: neither
    depends on the picture's size or on the other parts. Shading: the angle between the
    triangle's normal and the light, two-sided, ambient 0.45 + diffuse 0.55."""
    cache = getattr(lib, "_pibrick_placed", None)
    if cache is None:
        cache = lib._pibrick_placed = {}  # type: ignore[attr-defined]
    key = (p.part, p.x_mm, p.y_mm, p.z_mm, p.orient, p.colour, offset)
    hit = cache.get(key)
    if hit is not None:
        return hit
    t, c = _part_triangles(lib, p.part)
    m, origin = placement(p, offset)  # the LDraw writer's placement, as the scene's
    pal = _palette(lib)
    codes = np.where(c == 16, p.colour, c)
    uniq, inv = np.unique(codes, return_inverse=True)
    lut = np.array([pal.get(int(code), rgb_of(int(code))) for code in uniq], dtype=float).reshape(-1, 3) / 255.0
    world = t @ m.T + origin
    normal = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    normal = normal / np.where(norm > 0, norm, 1.0)[:, None]
    k = 0.45 + 0.55 * np.abs(normal @ (_LIGHT / np.linalg.norm(_LIGHT)))
    shaded = np.clip(lut[inv.ravel()] * k[:, None], 0.0, 1.0)
    view = np.ascontiguousarray((world @ _VIEW.T).transpose(2, 1, 0))
    out = (view, shaded)
    if len(cache) > 4096:
        cache.clear()
    cache[key] = out
    return out


def _world(items: Sequence[PictureItem], lib: LdrawLibrary) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The items' triangles in view coordinates ((3, 3, n), :func:`_placed`), their shaded RGB
    and the index of the item each belongs to."""
    views, cols = [], []
    for it in items:
        v, rgb = _placed(lib, it.part, tuple(float(x) for x in it.offset_mm))  # type: ignore[arg-type]
        views.append(v)
        cols.append(rgb)
    if not views:
        return np.zeros((3, 3, 0)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    ids = np.repeat(np.arange(len(views)), [v.shape[2] for v in views])
    return np.concatenate(views, axis=2), np.concatenate(cols), ids


def _expand(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For ``counts[i]`` entries of each owner ``i``: (owner of each entry, its 0-based place in its owner)."""
    owner = np.repeat(np.arange(len(counts)), counts)
    start = np.cumsum(counts) - counts
    return owner, np.arange(len(owner)) - start[owner]


def _slope(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray) -> np.ndarray:
    """dx/dy of the edges (x0, y0)-(x1, y1); 0 for horizontal edges."""
    dy = y1 - y0
    flat = dy == 0
    return np.where(flat, 0.0, (x1 - x0) / np.where(flat, 1.0, dy))


def _rasterise(v: np.ndarray, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Depth buffer and triangle index buffer (-1: background) of screen triangles ``v``
    ((3, 3, n): x px, y px and depth, smaller nearer, of each triangle's 3 vertices), all
    triangles in one vectorised pass.

    A triangle inside one pixel cell is splatted on that pixel at its mean depth (so thin
    features do not vanish). Every other triangle covers the pixel centres inside it (edges
    included): its vertices sorted by y, each pixel row it crosses is one span between its long
    edge (top to bottom vertex) and its short edge (top to middle, then middle to bottom), and
    each pixel of a span gets the depth of the triangle's plane there (an edge-on triangle, of
    no area on the screen, its mean depth). The nearest candidate of each pixel wins
    (``np.minimum.at`` over all candidates; of equal depths the later triangle's index stays).
    """
    zbuf = np.full(w * h, np.inf)
    ibuf = np.full(w * h, -1, dtype=np.int64)
    xs, ys, zs = v  # each (3 vertices, n)
    xmin, xmax = np.minimum(np.minimum(xs[0], xs[1]), xs[2]), np.maximum(np.maximum(xs[0], xs[1]), xs[2])
    ymin, ymax = np.minimum(np.minimum(ys[0], ys[1]), ys[2]), np.maximum(np.maximum(ys[0], ys[1]), ys[2])
    zmean = (zs[0] + zs[1] + zs[2]) / 3.0
    lox, loy = np.floor(xmin), np.floor(ymin)
    one = (np.ceil(xmax) - lox <= 1) & (np.ceil(ymax) - loy <= 1)
    pixs, depths, tids = [], [], []
    if one.any():
        px, py = lox[one].astype(np.int64), loy[one].astype(np.int64)
        on = (px >= 0) & (px < w) & (py >= 0) & (py < h)
        pixs.append((py * w + px)[on])
        depths.append(zmean[one][on])
        tids.append(np.flatnonzero(one)[on])
    r0 = np.maximum(np.ceil(ymin - 0.5 - _EPS_PX), 0)
    r1 = np.minimum(np.floor(ymax - 0.5 + _EPS_PX), h - 1)
    rest = np.flatnonzero(~one & (r1 >= r0))
    o = np.argsort(ys[:, rest], axis=0, kind="stable")  # a top, b middle, c bottom vertex
    (ax, bx, cx), (ay, by, cy), (az, bz, cz) = (np.take_along_axis(c[:, rest], o, axis=0) for c in (xs, ys, zs))
    den = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
    thin = np.abs(den) < 1e-6
    d = np.where(thin, 1.0, den)
    # the triangle's plane: depth = z0 + gx (x - cx) + gy (y - cy)
    gx = np.where(thin, 0.0, ((by - cy) * (az - cz) + (cy - ay) * (bz - cz)) / d)
    gy = np.where(thin, 0.0, ((cx - bx) * (az - cz) + (ax - cx) * (bz - cz)) / d)
    z0 = np.where(thin, zmean[rest], cz)
    s_ac, s_ab, s_bc = _slope(ax, ay, cx, cy), _slope(ax, ay, bx, by), _slope(bx, by, cx, cy)
    flat_bottom = by == cy  # the short edge is a-b on every row
    first = r0[rest].astype(np.int64)
    own, k = _expand(r1[rest].astype(np.int64) - first + 1)  # one entry per (triangle, pixel row)
    row = first[own] + k
    yc = row + 0.5
    x_long = ax[own] + (yc - ay[own]) * s_ac[own]
    upper = (yc < by[own]) | flat_bottom[own]
    x_short = np.where(upper, ax[own] + (yc - ay[own]) * s_ab[own], bx[own] + (yc - by[own]) * s_bc[own])
    c0 = np.maximum(np.ceil(np.minimum(x_long, x_short) - 0.5 - _EPS_PX), 0)
    c1 = np.minimum(np.floor(np.maximum(x_long, x_short) - 0.5 + _EPS_PX), w - 1)
    gx_row = gx[own]
    z_row = z0[own] + gx_row * (c0 + 0.5 - cx[own]) + gy[own] * (yc - cy[own])
    base = row * w + c0.astype(np.int64)
    own2, k2 = _expand(np.maximum(c1 - c0 + 1, 0).astype(np.int64))  # one entry per covered pixel
    pixs.append(base[own2] + k2)
    depths.append(z_row[own2] + gx_row[own2] * k2)
    tids.append(rest[own[own2]])
    pix, depth, tid = np.concatenate(pixs), np.concatenate(depths), np.concatenate(tids)
    np.minimum.at(zbuf, pix, depth)
    win = depth == zbuf[pix]
    ibuf[pix[win]] = tid[win]
    return zbuf.reshape(h, w), ibuf.reshape(h, w)


def _image(items: Sequence[PictureItem], lib: LdrawLibrary, w: int, h: int, margin: int = 8) -> Image.Image:
    view, shaded, ids = _world(items, lib)
    if not len(ids):
        return Image.new("RGB", (w, h), (255, 255, 255))
    sx, sy = view[0], view[1]
    lo_x, hi_x, lo_y, hi_y = sx.min(), sx.max(), sy.min(), sy.max()
    scale = min((w - 2 * margin) / max(hi_x - lo_x, 1e-9), (h - 2 * margin) / max(hi_y - lo_y, 1e-9))
    ox = (w - scale * (hi_x - lo_x)) / 2 - scale * lo_x
    oy = (h - scale * (hi_y - lo_y)) / 2 - scale * lo_y
    zbuf, ibuf = _rasterise(np.stack([sx * scale + ox, sy * scale + oy, view[2]]), w, h)
    hit = ibuf >= 0
    tri = ibuf[hit]
    part_of = np.full((h, w), -1, dtype=np.int64)
    part_of[hit] = ids[tri]
    faded_item = np.array([it.faded for it in items] + [False])
    faded_px = faded_item[part_of]  # index -1: the background, not faded
    out = np.ones((h, w, 3))
    out[hit] = shaded[tri]
    out[faded_px] = 0.35 * out[faded_px] + 0.65
    # outlines: a different part, or a depth jump, next to the pixel (LPub3D-like edges)
    zf = np.where(hit, zbuf, 1e9)
    edge = np.zeros((h, w), dtype=bool)
    jump = 6.0 / scale  # 6 px worth of depth
    for dy, dx in ((0, 1), (1, 0)):
        a, b = part_of[: h - dy, : w - dx], part_of[dy:, dx:]
        za, zb = zf[: h - dy, : w - dx], zf[dy:, dx:]
        e = (a != b) | (np.abs(za - zb) > jump * 8)
        edge[: h - dy, : w - dx] |= e
    out[edge & ~faded_px] = (0.12, 0.12, 0.12)
    out[edge & faded_px] = (0.6, 0.6, 0.6)
    return Image.fromarray((out * 255).round().astype(np.uint8))


def _png(img: Image.Image) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def render_parts_png(items: Sequence[PictureItem], lib: LdrawLibrary, width: int = 640, height: int = 400) -> bytes:
    """A PNG of the placed parts (module docstring), fitted to ``width`` x ``height`` pixels
    (cached: the same parts in the same library give the same picture)."""
    return _parts_png(tuple(items), lib, width, height)


@lru_cache(maxsize=64)
def _parts_png(items: tuple[PictureItem, ...], lib: LdrawLibrary, width: int, height: int) -> bytes:
    return _png(_image(items, lib, width, height))


def render_design_png(
    parts: Iterable[PlacedPart], step: int, lib: LdrawLibrary, width: int = 480, height: int = 280, callout_px: int = 110
) -> bytes:
    """A step picture of a design: the parts of steps up to ``step``, earlier steps faded, and a
    callout panel (``callout_px`` wide) of the step's new parts, one picture per part and colour.
    Cached (up to 512 pictures): a module whose parts did not change keeps its pictures."""
    return _design_png(tuple(parts), step, lib, width, height, callout_px)


@lru_cache(maxsize=512)
def _design_png(
    parts: tuple[PlacedPart, ...], step: int, lib: LdrawLibrary, width: int, height: int, callout_px: int
) -> bytes:
    shown = [p for p in parts if p.step <= step]
    items = [PictureItem(p, faded=p.step < step) for p in shown]
    main = _image(items, lib, width, height)
    new: dict[tuple[str, int], tuple[PlacedPart, int]] = {}
    for p in shown:
        if p.step == step:
            key = (p.part, p.colour)
            first, n = new.get(key, (p, 0))
            new[key] = (first, n + 1)
    rows = sorted(new.values(), key=lambda v: (v[0].part, v[0].colour))[:6]
    canvas = Image.new("RGB", (width + callout_px, height), (255, 255, 255))
    canvas.paste(main, (0, 0))
    draw = ImageDraw.Draw(canvas)
    draw.rectangle((width + 2, 2, width + callout_px - 3, height - 3), outline=(120, 120, 120))
    cell = (height - 8) // max(len(rows), 1)
    thumbs = getattr(lib, "_pibrick_thumbs", None)
    if thumbs is None:
        thumbs = lib._pibrick_thumbs = {}  # type: ignore[attr-defined]
    for r, (p, n) in enumerate(rows):
        size = (callout_px - 40, max(cell - 4, 8))
        key = (p.part, p.orient, p.colour, size)
        thumb = thumbs.get(key)
        if thumb is None:
            one = PlacedPart(p.part, 0.0, 0.0, 0.0, p.orient, p.colour, 1)
            thumb = thumbs[key] = _image([PictureItem(one)], lib, size[0], size[1], margin=3)
        y = 4 + r * cell
        canvas.paste(thumb, (width + 6, y))
        draw.text((width + callout_px - 32, y + cell // 2 - 6), f"{n}x", fill=(0, 0, 0))
    return _png(canvas)
