"""Checks of a generated LDraw model against the real parts library (used by test_model_library.py).

The model's parts are flattened through its submodels (:func:`~pibrick.core.lego.ldraw_parts.placed_parts`)
and each part's geometry read from the library, or from the MPD itself for the embedded parts
without a library file. Every placement of the catalogue permutes axes, so the world bounding box
of a part's triangles is its oriented bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pibrick.core.lego import catalogue as cat
from pibrick.core.lego.ldraw_parts import mpd_files, placed_parts, read_part
from scipy.spatial import cKDTree

#: Contact tolerance: 2 LDU = 0.8 mm.
CONTACT_LDU = 2.0
AXLES = frozenset({"3705", "3706", "3707", "3708", "3737", "4519", "32062", "32073", "44294", "60485", "23948"})
ROUND = frozenset({"56145", "44309"})
BEAMS = frozenset(n for _, n in cat.FRAME_BEAMS)
DEVICES = frozenset({"95646c01", "95658", "99455"})
CABLES = frozenset({"11146"})


@dataclass
class Placed:
    number: str
    file: str
    matrix: np.ndarray
    position: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    #: the part's triangles in its own LDraw frame, LDU (n, 3, 3)
    local_triangles: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3, 3)))

    def axis(self, local: int) -> np.ndarray:
        return self.matrix[:, local]

    def triangles(self) -> np.ndarray:
        """The part's triangles placed in the model, LDU (n, 3, 3)."""
        return self.local_triangles @ self.matrix.T + self.position


def _number_of(file_name: str) -> str:
    by_file = {p.ldraw_file.lower(): p.number for p in cat.parts()}
    return by_file[file_name.lower()]


def placed_model(text: str, library) -> list[Placed]:
    embedded = mpd_files(text)

    def source(name: str):
        return embedded.get(name.strip().lower()) or library.source(name)

    cache: dict = {}
    meshes: dict = {}
    out = []
    for ref in placed_parts(text):
        key = ref.name.lower()
        if key not in meshes:
            meshes[key] = library.mesh(ref.name) if key not in embedded else read_part(ref.name, source, cache)
        mesh = meshes[key]
        assert mesh is not None, f"{ref.name} resolves neither in the library nor in the MPD"
        lo, hi = (np.array(v) for v in mesh.bounds)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        world = corners @ ref.matrix.T + ref.position
        out.append(Placed(_number_of(ref.name), ref.name, ref.matrix, ref.position, world.min(axis=0), world.max(axis=0),
                          mesh.triangles))
    return out


def _parallel(v: np.ndarray, axis: int) -> bool:
    return abs(abs(v[axis]) - 1.0) < 1e-6


def wheel_problems(parts: list[Placed]) -> list[str]:
    """Every tyre and rim turns about the lateral axis (world z) on a coaxial Technic axle whose
    length covers the middle of the wheel."""
    axles = [p for p in parts if p.number in AXLES]
    problems = []
    for w in (p for p in parts if p.number in ROUND):
        if not _parallel(w.axis(2), 2):
            problems.append(f"{w.number} at {w.position.round(1)}: rotation axis {w.axis(2).round(3)} is not lateral")
            continue
        c = (w.lo + w.hi) / 2
        ok = False
        for a in axles:
            if not _parallel(a.axis(0), 2):
                continue
            ac = (a.lo + a.hi) / 2
            if np.hypot(ac[0] - c[0], ac[1] - c[1]) < 0.5 and a.lo[2] <= c[2] <= a.hi[2]:
                ok = True
                break
        if not ok:
            problems.append(f"{w.number} centred at {c.round(1)} LDU has no coaxial lateral axle through it")
    return problems


def _covers(beams: list[Placed], first: float, last: float) -> bool:
    spans = sorted((b.lo[0], b.hi[0]) for b in beams)
    if spans[0][0] > first:
        return False
    reach = spans[0][1]
    for lo, hi in spans[1:]:
        if lo > reach + CONTACT_LDU:
            break
        reach = max(reach, hi)
    return reach >= last


def rail_problems(parts: list[Placed], first_axle_ldu: float, last_axle_ldu: float) -> list[str]:
    """The straight beams along the chassis (length, LDraw z, on world x) make two rails, one each
    side at the same lateral offset, each spanning the wheelbase without a gap (beams butt joined
    within :data:`CONTACT_LDU`)."""
    along = [p for p in parts if p.number in BEAMS and _parallel(p.axis(2), 0)]
    sides: dict[int, list[Placed]] = {}
    for b in along:
        sides.setdefault(round((b.lo[2] + b.hi[2]) / 2), []).append(b)
    rails = sorted(z for z, bs in sides.items() if _covers(bs, first_axle_ldu, last_axle_ldu))
    left = [z for z in rails if z < 0]
    right = [z for z in rails if z > 0]
    if len(left) != 1 or len(right) != 1 or left[0] != -right[0]:
        return [f"expected one rail each side spanning {first_axle_ldu}..{last_axle_ldu} LDU, got {rails} (beams along at {sorted(sides)})"]
    return []


def _gap(a: Placed, b: Placed) -> float:
    return float(max(0.0, *(max(a.lo[i] - b.hi[i], b.lo[i] - a.hi[i]) for i in range(3))))


def _depth(a: Placed, b: Placed) -> float:
    return float(min(min(a.hi[i], b.hi[i]) - max(a.lo[i], b.lo[i]) for i in range(3)))


def contact_components(parts: list[Placed], triangles: bool = False) -> list[list[Placed]]:
    """Connected components of the parts (cables left out: LDraw's cables are fixed coiled
    shapes) when two parts touch if their boxes are within :data:`CONTACT_LDU`; with
    ``triangles``, if their real triangles are (:func:`meshes_meet`; slower: seconds a model)."""
    solid = [p for p in parts if p.number not in CABLES]
    n = len(solid)
    lo = np.array([p.lo for p in solid])
    hi = np.array([p.hi for p in solid])
    gap = np.maximum(lo[:, None, :] - hi[None, :, :], lo[None, :, :] - hi[:, None, :]).max(axis=2)
    adj = gap <= CONTACT_LDU
    if triangles:
        world: dict[int, np.ndarray] = {}
        for i, j in zip(*np.nonzero(np.triu(adj, 1))):
            for k in (i, j):
                if k not in world:
                    world[k] = solid[k].triangles()
            adj[i, j] = adj[j, i] = meshes_meet(world[i], world[j], CONTACT_LDU)
    seen = [False] * n
    comps = []
    for i in range(n):
        if seen[i]:
            continue
        stack, comp = [i], []
        seen[i] = True
        while stack:
            j = stack.pop()
            comp.append(solid[j])
            for k in np.nonzero(adj[j])[0]:
                if not seen[k]:
                    seen[k] = True
                    stack.append(int(k))
        comps.append(comp)
    return comps


def device_overlaps(parts: list[Placed], tolerance_ldu: float = 0.5) -> list[str]:
    """EV3 bricks and motors whose box overlaps a straight beam's by more than ``tolerance_ldu``
    in every direction."""
    beams = [p for p in parts if p.number in BEAMS]
    out = []
    for d in (p for p in parts if p.number in DEVICES):
        for b in beams:
            depth = _depth(d, b)
            if depth > tolerance_ldu:
                out.append(f"{d.number} at {d.position.round(1)} overlaps beam {b.number} at {b.position.round(1)} by {depth:.1f} LDU")
    return out


def title_problems(parts: list[Placed], library) -> list[str]:
    out = []
    for number in sorted({p.number for p in parts}):
        pt = cat.part(number)
        if pt.ldraw_official and library.title(pt.ldraw_file) != pt.name:
            out.append(f"{number}: catalogue {pt.name!r}, library {library.title(pt.ldraw_file)!r}")
    return out


# ------------------------------------------------------------------------------------------------
# the least distance between two parts' triangles
# ------------------------------------------------------------------------------------------------
def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    length2 = (d * d).sum(-1)
    t = np.clip(((p - a) * d).sum(-1) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + d * t[..., None]), axis=-1)


def _point_triangle(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` (k, 3) to triangles ``tri`` (k, 3, 3), pair by pair: to the
    plane where the point's projection falls inside, else to the nearest edge."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=-1)
    ok = norm > 1e-12
    unit = n / np.where(ok, norm, 1.0)[:, None]
    h = ((p - a) * unit).sum(-1)
    q = p - unit * h[:, None]
    inside = ok.copy()
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(v - u, q - u) * n).sum(-1) >= 0
    edges = np.minimum(np.minimum(_point_segment(p, a, b), _point_segment(p, b, c)), _point_segment(p, c, a))
    return np.where(inside, np.abs(h), edges)


def _segment_segment(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Least distance between segments pair by pair (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = (d1 * d1).sum(-1), (d2 * d2).sum(-1), (d2 * r).sum(-1)
    c, b = (d1 * r).sum(-1), (d1 * d2).sum(-1)
    den = a * e - b * b
    a_safe = np.where(a > 1e-12, a, 1.0)
    s = np.where(den > 1e-12, np.clip((b * f - c * e) / np.where(den > 1e-12, den, 1.0), 0.0, 1.0), 0.0)
    t = np.where(e > 1e-12, (b * s + f) / np.where(e > 1e-12, e, 1.0), 0.0)
    s = np.where(t < 0, np.clip(-c / a_safe, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a_safe, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm((p1 + d1 * s[:, None]) - (p2 + d2 * t[:, None]), axis=-1)


def _segment_crosses(p: np.ndarray, q: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Whether segment ``p``-``q`` crosses triangle ``tri``, pair by pair (Moeller-Trumbore)."""
    d = q - p
    a = tri[:, 0]
    e1, e2 = tri[:, 1] - a, tri[:, 2] - a
    h = np.cross(d, e2)
    det = (e1 * h).sum(-1)
    ok = np.abs(det) > 1e-12
    inv = 1.0 / np.where(ok, det, 1.0)
    s = p - a
    u = (s * h).sum(-1) * inv
    qq = np.cross(s, e1)
    v = (d * qq).sum(-1) * inv
    t = (e2 * qq).sum(-1) * inv
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


def triangle_pair_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least distance between triangle ``a[i]`` and ``b[i]`` (k pairs, (k, 3, 3) each), 0 where they
    cross: the least of the six vertex-triangle and nine edge-edge distances, which is the
    triangles' distance unless an edge of one passes through the other."""
    d = np.full(len(a), np.inf)
    for i in range(3):
        d = np.minimum(d, _point_triangle(a[:, i], b))
        d = np.minimum(d, _point_triangle(b[:, i], a))
        for j in range(3):
            d = np.minimum(d, _segment_segment(a[:, i], a[:, (i + 1) % 3], b[:, j], b[:, (j + 1) % 3]))
    cross = np.zeros(len(a), dtype=bool)
    for i in range(3):
        cross |= _segment_crosses(a[:, i], a[:, (i + 1) % 3], b)
        cross |= _segment_crosses(b[:, i], b[:, (i + 1) % 3], a)
    return np.where(cross, 0.0, d)


def meshes_meet(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether two triangle sets ((n, 3, 3), LDU) come within ``tol`` of each other or cross.

    Exact: two vertices within ``tol`` meet; else only the triangles within ``tol`` of both sets'
    common box can meet; of their pairs,
    those whose bounding spheres (centroid, farthest vertex) are more than ``tol`` apart cannot;
    the rest are measured nearest first (:func:`triangle_pair_distance`) until one meets.
    """
    lo = np.maximum(a.reshape(-1, 3).min(0), b.reshape(-1, 3).min(0)) - tol
    hi = np.minimum(a.reshape(-1, 3).max(0), b.reshape(-1, 3).max(0)) + tol
    a = a[((a.max(1) >= lo) & (a.min(1) <= hi)).all(1)]
    b = b[((b.max(1) >= lo) & (b.min(1) <= hi)).all(1)]
    if not len(a) or not len(b):
        return False
    # two vertices within tol: met (the common case of parts that touch, and cheap)
    va, vb = np.unique(a.reshape(-1, 3), axis=0), np.unique(b.reshape(-1, 3), axis=0)
    if np.isfinite(cKDTree(vb).query(va, distance_upper_bound=tol * (1 + 1e-9))[0]).any():
        return True
    ca, cb = a.mean(1), b.mean(1)
    ra = np.linalg.norm(a - ca[:, None], axis=-1).max(1)
    rb = np.linalg.norm(b - cb[:, None], axis=-1).max(1)
    # candidate pairs: a's small triangles by a ball search about b's centroids, its few large
    # ones (a long beam's side faces) against every triangle of b
    small = ra <= np.percentile(ra, 90)
    idx_small, idx_large = np.nonzero(small)[0], np.nonzero(~small)[0]
    near = cKDTree(ca[idx_small]).query_ball_point(cb, rb + ra[idx_small].max() + tol)
    counts = [len(x) for x in near]
    ib = np.concatenate([np.repeat(np.arange(len(b)), counts), np.tile(np.arange(len(b)), len(idx_large))])
    ia = np.concatenate([idx_small[np.concatenate([np.asarray(x, dtype=int) for x in near] + [np.zeros(0, int)])],
                         np.repeat(idx_large, len(b))])
    if not ia.size:
        return False
    bound = np.linalg.norm(ca[ia] - cb[ib], axis=-1) - ra[ia] - rb[ib]  # no closer than this
    keep = bound <= tol
    order = np.argsort(bound[keep], kind="stable")
    ia, ib = ia[keep][order], ib[keep][order]
    start, step = 0, 256
    while start < len(ia):
        if (triangle_pair_distance(a[ia[start:start + step]], b[ib[start:start + step]]) <= tol).any():
            return True
        start += step
        step = min(2 * step, 16384)
    return False


def steered_pusher_tag_8x4():
    """The 8x4-tandem-steer preset, 1 m longer, plus a steered pusher (k 0.3), a steered tag
    (k -0.3) and a battery box: 5 motors/actuators, so one NXTMMX motor multiplexer
    (ceil((5 - 4) / 2) = 1, the build's rule). Shared by the geometry, LDraw and library tests."""
    import dataclasses

    from pibrick.core.config.configuration import Module, ModuleKind
    from pibrick.core.config.presets import preset_configuration

    c = preset_configuration("8x4-tandem-steer")
    truck = dataclasses.replace(c.truck, chassis_length_m=c.truck.chassis_length_m + 1.0)
    mods = c.modules + (
        Module("pusher", ModuleKind.PUSHER_AXLE, 3.5, steer_ratio=0.3),
        Module("tag", ModuleKind.TAG_AXLE, 7.6, steer_ratio=-0.3),
        Module("batt", ModuleKind.BATTERY, 1.0),
    )
    return dataclasses.replace(c, truck=truck, modules=mods)
