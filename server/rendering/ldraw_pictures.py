"""Pictures of LEGO designs drawn from the parts' real triangles (an LDraw library on disk).

A small software renderer with numpy: every placed part's triangles (from the library through
:class:`~pibrick.server.rendering.ldraw_library.LdrawLibrary`; a part without a library file is a
box of its catalogue envelope) are turned into the design's frame (the placement's rotation, its
origin from the envelope centre as the LDraw writer does; the triangles inside pin and axle holes
left out, :meth:`~pibrick.server.rendering.ldraw_library.LdrawLibrary.picture_mesh`), seen in an orthographic view from the
front left, above, and rasterised into a depth buffer. Each triangle is shaded by the angle
between its normal and a fixed light (two-sided, ambient 0.45 + diffuse 0.55); the outlines are
drawn where the part under a pixel changes or the depth jumps, as LPub3D-style instructions show
them. In a step picture the parts of earlier steps are faded towards white and the step's new
parts keep their colours, with a callout panel of the step's parts (one small picture of each,
``n x``) on the right. The output is PNG.

Colours come from the library's ``LDConfig.ldr`` (``0 !COLOUR ... CODE c VALUE #rrggbb``); 16 in
a part is the colour it is placed with.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pibrick.core.lego.catalogue import orientation, part
from pibrick.core.lego.geometry import PlacedPart, rgb_of
from PIL import Image, ImageDraw

from .ldraw_library import LdrawLibrary
from .ldraw_meshes import palette as _palette
from .ldraw_meshes import part_triangles as _part_triangles

__all__ = ["PictureItem", "render_design_png", "render_parts_png"]

_LDU_PER_MM = 2.5
_LIGHT = np.array([-0.45, -0.8, -0.35])  # towards the light: front, up, left (LDraw y down)
_SUB_PX = 16.0  # triangles are split until their screen box is at most this many pixels


@dataclass(frozen=True, slots=True)
class PictureItem:
    """A placed part of a picture: ``offset_mm`` shifts it (a module's station), ``faded`` draws it pale."""

    part: PlacedPart
    offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    faded: bool = False


def _placed(lib: LdrawLibrary, p: PlacedPart, offset: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """World triangles (LDU) and RGB (0-1) of one placed part, cached per library."""
    cache = getattr(lib, "_pibrick_placed", None)
    if cache is None:
        cache = lib._pibrick_placed = {}  # type: ignore[attr-defined]
    key = (p.part, p.x_mm, p.y_mm, p.z_mm, p.orient, p.colour, offset)
    hit = cache.get(key)
    if hit is not None:
        return hit
    t, c = _part_triangles(lib, p.part)
    m = np.array(orientation(p.orient)).reshape(3, 3)
    centre = (np.array((p.x_mm, p.y_mm, p.z_mm)) + np.array(offset)) * _LDU_PER_MM
    origin = centre - m @ np.array(part(p.part).bbox_centre_ldu)
    pal = _palette(lib)
    codes = np.where(c == 16, p.colour, c)
    uniq, inv = np.unique(codes, return_inverse=True)
    lut = np.array([pal.get(int(code), rgb_of(int(code))) for code in uniq], dtype=float).reshape(-1, 3) / 255.0
    out = (t @ m.T + origin, lut[inv.ravel()])
    if len(cache) > 4096:
        cache.clear()
    cache[key] = out
    return out


def _world(items: Sequence[PictureItem], lib: LdrawLibrary) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World triangles (LDU), their RGB (0-1), part index and fade flag."""
    tris, cols, ids, fade = [], [], [], []
    for k, it in enumerate(items):
        t, rgb = _placed(lib, it.part, tuple(float(v) for v in it.offset_mm))  # type: ignore[arg-type]
        tris.append(t)
        cols.append(rgb)
        ids.append(np.full(len(t), k, dtype=np.int32))
        fade.append(np.full(len(t), it.faded))
    if not tris:
        return np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int32), np.zeros(0, dtype=bool)
    return np.concatenate(tris), np.concatenate(cols), np.concatenate(ids), np.concatenate(fade)


def _view_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # camera ahead (-x), left (-z) and above (-y) of the model, looking at it
    f = np.array([1.0, 0.75, 1.0])
    f /= np.linalg.norm(f)
    up_world = np.array([0.0, -1.0, 0.0])
    right = np.cross(f, up_world)
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    return right, up, f


def _subdivide(p: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split screen triangles (n, 3, 3: x px, y px, depth) until each spans at most _SUB_PX pixels."""
    done_p, done_i = [], []
    for _ in range(12):
        span = (p[:, :, :2].max(axis=1) - p[:, :, :2].min(axis=1)).max(axis=1)
        small = span <= _SUB_PX
        done_p.append(p[small])
        done_i.append(idx[small])
        p, idx = p[~small], idx[~small]
        if not len(p):
            break
        a, b, c = p[:, 0], p[:, 1], p[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        p = np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
        idx = np.tile(idx, 4)
    done_p.append(p)
    done_i.append(idx)
    return np.concatenate(done_p), np.concatenate(done_i)


def _raster_bucket(
    t: np.ndarray, ti: np.ndarray, n: tuple[int, int], w: int, h: int, zbuf: np.ndarray, ibuf: np.ndarray
) -> None:
    """Rasterise screen triangles whose pixel box fits an ``n`` = (columns, rows) grid into the buffers."""
    gx, gy = np.meshgrid(np.arange(n[0]), np.arange(n[1]))
    gx, gy = gx.ravel(), gy.ravel()
    x0 = np.floor(t[:, :, 0].min(axis=1)).astype(np.int64)
    y0 = np.floor(t[:, :, 1].min(axis=1)).astype(np.int64)
    px = x0[:, None] + gx[None, :]
    py = y0[:, None] + gy[None, :]
    cx, cy = px + 0.5, py + 0.5
    (ax, ay, az), (bx, by, bz), (qx, qy, qz) = (t[:, k, :].T for k in range(3))
    den = (by - qy) * (ax - qx) + (qx - bx) * (ay - qy)
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    dx, dy = cx - qx[:, None], cy - qy[:, None]
    l1 = ((by - qy)[:, None] * dx + (qx - bx)[:, None] * dy) / den[:, None]
    l2 = ((qy - ay)[:, None] * dx + (ax - qx)[:, None] * dy) / den[:, None]
    l3 = 1.0 - l1 - l2
    inside = ok[:, None] & (l1 >= -1e-9) & (l2 >= -1e-9) & (l3 >= -1e-9) & (px >= 0) & (px < w) & (py >= 0) & (py < h)
    z = l1 * az[:, None] + l2 * bz[:, None] + l3 * qz[:, None]
    pix = (py * w + px)[inside]
    depth = z[inside]
    tid = np.broadcast_to(ti[:, None], inside.shape)[inside]
    _merge(pix, depth, tid, zbuf, ibuf)


def _merge(pix: np.ndarray, depth: np.ndarray, tid: np.ndarray, zbuf: np.ndarray, ibuf: np.ndarray) -> None:
    """Depth test of candidate pixels: the nearest candidate of each pixel wins (assigned far to
    near, so for repeated pixels the last, nearest one stays)."""
    sel = depth < zbuf[pix]
    pix, depth, tid = pix[sel], depth[sel], tid[sel]
    order = np.argsort(-depth, kind="stable")
    zbuf[pix[order]] = depth[order]
    ibuf[pix[order]] = tid[order]


def _rasterise(scr: np.ndarray, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Depth buffer and triangle index buffer (-1: background) of screen triangles."""
    scr, tri_of = _subdivide(scr, np.arange(len(scr)))
    zbuf = np.full(w * h, np.inf)
    ibuf = np.full(w * h, -1, dtype=np.int64)
    lo = np.floor(scr[:, :, :2].min(axis=1))
    cells = np.maximum(np.ceil(scr[:, :, :2].max(axis=1)) - lo, 1).astype(np.int64)  # (columns, rows)
    one = (cells[:, 0] == 1) & (cells[:, 1] == 1)  # inside one pixel: splat it there at its mean depth
    if one.any():
        t = scr[one]
        px, py = lo[one, 0].astype(np.int64), lo[one, 1].astype(np.int64)
        on = (px >= 0) & (px < w) & (py >= 0) & (py < h)
        _merge((py * w + px)[on], t[on, :, 2].mean(axis=1), tri_of[one][on], zbuf, ibuf)
    rest = np.nonzero(~one)[0]
    # coarse grid sizes (fewer, larger batches): 2, 3, 4, 6, 8, 12, 17 columns / rows
    sizes = np.array([1, 2, 3, 4, 6, 8, 12, int(_SUB_PX) + 1])
    grid = sizes[np.searchsorted(sizes, cells[rest])]
    key = grid[:, 0] * 64 + grid[:, 1]
    order = np.argsort(key, kind="stable")
    rest, key = rest[order], key[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    for a, b in zip(starts, np.r_[starts[1:], len(rest)]):
        sel = rest[a:b]
        n = (int(key[a] // 64), int(key[a] % 64))
        step = max(1, 400000 // (n[0] * n[1]))
        for s in range(0, len(sel), step):
            part_sel = sel[s : s + step]
            _raster_bucket(scr[part_sel], tri_of[part_sel], n, w, h, zbuf, ibuf)
    return zbuf.reshape(h, w), ibuf.reshape(h, w)


def _image(items: Sequence[PictureItem], lib: LdrawLibrary, w: int, h: int, margin: int = 8) -> Image.Image:
    tris, rgb, ids, fade = _world(items, lib)
    img = Image.new("RGB", (w, h), (255, 255, 255))
    if not len(tris):
        return img
    right, up, f = _view_axes()
    pts = tris.reshape(-1, 3)
    sx, sy, sz = pts @ right, -(pts @ up), pts @ f
    lo_x, hi_x, lo_y, hi_y = sx.min(), sx.max(), sy.min(), sy.max()
    scale = min((w - 2 * margin) / max(hi_x - lo_x, 1e-9), (h - 2 * margin) / max(hi_y - lo_y, 1e-9))
    ox = (w - scale * (hi_x - lo_x)) / 2 - scale * lo_x
    oy = (h - scale * (hi_y - lo_y)) / 2 - scale * lo_y
    scr = np.stack([sx * scale + ox, sy * scale + oy, sz], axis=1).reshape(-1, 3, 3)
    zbuf, ibuf = _rasterise(scr, w, h)
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    normal = normal / np.where(norm > 0, norm, 1.0)[:, None]
    light = _LIGHT / np.linalg.norm(_LIGHT)
    k = 0.45 + 0.55 * np.abs(normal @ light)
    shaded = np.clip(rgb * k[:, None], 0.0, 1.0)
    shaded[fade] = 0.35 * shaded[fade] + 0.65
    out = np.ones((h, w, 3))
    hit = ibuf >= 0
    out[hit] = shaded[ibuf[hit]]
    # outlines: a different part, or a depth jump, next to the pixel (LPub3D-like edges)
    part_of = np.where(hit, ids[np.maximum(ibuf, 0)], -1)
    zf = np.where(hit, zbuf, 1e9)
    edge = np.zeros((h, w), dtype=bool)
    jump = 6.0 / scale  # 6 px worth of depth
    for dy, dx in ((0, 1), (1, 0)):
        a, b = part_of[: h - dy, : w - dx], part_of[dy:, dx:]
        za, zb = zf[: h - dy, : w - dx], zf[dy:, dx:]
        e = (a != b) | (np.abs(za - zb) > jump * 8)
        edge[: h - dy, : w - dx] |= e
    faded_px = np.where(hit, fade[np.maximum(ibuf, 0)], False)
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
