"""LEGO build instructions of a configuration: numbered steps with pictures, final assembly, BOM.

:func:`build_instructions` turns a configuration's :class:`~pibrick.core.lego.build.LegoBuild` into
plain frozen data for the HTML/PDF templates: one :class:`ModuleInstructions` per buildable unit
(the frame first, then every module in configuration order), each step with the parts it adds
(part number, name, colour, quantity) and an isometric SVG picture; the final assembly (every
module at its snapped station, in studs and millimetres) with an isometric and a plan picture;
the complete bill of materials (:attr:`LegoBuild.bom`). ``pictures=False`` leaves the isometric
pictures out (empty strings) for a caller that draws its own.

Pictures (:func:`isometric_svg`)
    Drawn from :mod:`pibrick.core.lego.geometry` (the primitives of the 3D scene), so no parts library
    is needed. View from the front-right, above (the camera direction ``(-1, -1, 1)`` in the
    geometry frame x rearward, y left, z up): screen ``u = (y - x) / sqrt 2``,
    ``v = -(x + y + 2 z) / sqrt 6`` (SVG y down), depth ``(-x - y + z) / sqrt 3`` (larger is
    nearer). Painter's algorithm: primitives sorted far to near by the depth of their centre,
    each drawn by its camera-facing faces (a box: front ``-x``, right ``-y`` and top ``+z``; a
    cylinder: a 16-sided prism, its facing side quads then its facing end cap). Parts new in the
    step are drawn in their LDraw colour with a red outline; parts of earlier steps greyed; later
    steps' parts are not drawn. Centre-depth sorting can misorder long thin parts that cross
    (a known limit of the painter's algorithm, acceptable for these pictures).

SVG text is built here (pure): every piece of user text goes through :func:`xml_escape`
(``& < > " '``), numbers are written with two decimals, so the same build gives the same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from pibrick.core.config.configuration import Configuration, ModuleKind
from pibrick.core.errors import InvalidParameter
from pibrick.core.lego.build import LegoBuild, lego_build
from pibrick.core.lego.catalogue import STUD_MM, WEIGHT_PART, ballast_elements, part
from pibrick.core.lego.geometry import (
    Box,
    Cylinder,
    Design,
    PlacedPart,
    Primitive,
    design_primitives,
    frame_design,
    module_design,
)
from pibrick.core.lego.semitrailer import lego_semitrailer, trailer_designs

__all__ = [
    "LDRAW_COLOUR_NAMES",
    "InstructionStep",
    "Instructions",
    "ModuleInstructions",
    "StationRow",
    "StepPart",
    "ballast_design",
    "build_instructions",
    "colour_name",
    "isometric_svg",
    "plan_svg",
    "xml_escape",
]

#: Names of the LDraw colour codes the catalogue uses (LDraw LDConfig.ldr names).
LDRAW_COLOUR_NAMES: dict[int, str] = {
    0: "Black",
    1: "Blue",
    4: "Red",
    14: "Yellow",
    15: "White",
    16: "Main colour",
    71: "Light Bluish Grey",
    72: "Dark Bluish Grey",
}

_SQ2 = math.sqrt(2.0)
_SQ3 = math.sqrt(3.0)
_SQ6 = math.sqrt(6.0)
_GREY = (0xD6, 0xD8, 0xDA)
_HIGHLIGHT = "#d01012"
_SIDES = 16


# ------------------------------------------------------------------------------------------------
# data
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class StepPart:
    """Parts of one number and colour added in a step."""

    part: str
    name: str
    colour: int
    colour_name: str
    quantity: int
    lego: bool


@dataclass(frozen=True, slots=True)
class InstructionStep:
    """One numbered step: its title, the parts it adds and its picture (an SVG document string)."""

    number: int
    title: str
    parts: tuple[StepPart, ...]
    svg: str


@dataclass(frozen=True, slots=True)
class ModuleInstructions:
    """The steps of one buildable unit (``kind`` ``"frame"`` for the frame)."""

    id: str
    title: str
    kind: str
    steps: tuple[InstructionStep, ...]
    parts: tuple[StepPart, ...]


@dataclass(frozen=True, slots=True)
class StationRow:
    """Where a module goes on the frame: LEGO stations in mm and studs (8 mm), full-size in m."""

    id: str
    title: str
    kind: str
    station_mm: float
    station_studs: float
    axle_stations_mm: tuple[float, ...]
    axle_stations_studs: tuple[float, ...]
    full_station_m: float
    snap_error_mm: float
    extent_mm: tuple[float, float]


@dataclass(frozen=True, slots=True)
class Instructions:
    """Everything the instruction templates show (module docstring)."""

    config_name: str
    length_scale: float
    modules: tuple[ModuleInstructions, ...]
    stations: tuple[StationRow, ...]
    frame_front_mm: float
    frame_rear_mm: float
    frame_holes: int
    assembly_svg: str
    plan_svg: str
    build: LegoBuild
    #: Parts of the LEGO semitrailer (a configuration with a trailer; core/lego/semitrailer.py),
    #: which ``build.bom`` (the tractor) does not list.
    trailer_parts: tuple[StepPart, ...] = ()
    #: LEGO station of the semitrailer's kingpin (the fifth wheel's), mm; None without a trailer.
    trailer_kingpin_mm: float | None = None


# ------------------------------------------------------------------------------------------------
# SVG
# ------------------------------------------------------------------------------------------------
def xml_escape(text: object) -> str:
    """``text`` safe as XML character data and attribute value (``& < > " '`` escaped, controls dropped)."""
    s = "".join(ch for ch in str(text) if ch in "\t\n" or ord(ch) >= 32)
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;").replace("'", "&#39;")


def colour_name(code: int) -> str:
    """Name of an LDraw colour code (``"LDraw colour N"`` when not in :data:`LDRAW_COLOUR_NAMES`)."""
    return LDRAW_COLOUR_NAMES.get(int(code), f"LDraw colour {int(code)}")


def _f(v: float) -> str:
    s = f"{v:.2f}"
    return "0.00" if s == "-0.00" else s


def _project(p: tuple[float, float, float]) -> tuple[float, float]:
    x, y, z = p
    return ((y - x) / _SQ2, -(x + y + 2.0 * z) / _SQ6)


def _depth(p: tuple[float, float, float]) -> float:
    x, y, z = p
    return (-x - y + z) / _SQ3


def _shade(rgb: tuple[int, int, int], k: float) -> str:
    return "#" + "".join(f"{max(0, min(255, round(c * k))):02x}" for c in rgb)


def _mix(rgb: tuple[int, int, int], other: tuple[int, int, int], t: float) -> tuple[int, int, int]:
    return tuple(round(a + (b - a) * t) for a, b in zip(rgb, other))  # type: ignore[return-value]


_VIEW = (-1.0, -1.0, 1.0)  # towards the camera


def _faces(prim: Primitive, offset: tuple[float, float, float]) -> list[tuple[list[tuple[float, float, float]], float]]:
    """Camera-facing faces as (3D polygon, brightness)."""
    c = tuple(prim.centre_mm[i] + offset[i] for i in range(3))
    out = []
    if isinstance(prim, Box):
        hx, hy, hz = (s / 2 for s in prim.size_mm)
        x0, x1, y0, y1, z0, z1 = c[0] - hx, c[0] + hx, c[1] - hy, c[1] + hy, c[2] - hz, c[2] + hz
        out.append(([(x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1)], 0.82))  # front (-x)
        out.append(([(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)], 0.66))  # right (-y)
        out.append(([(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)], 1.0))  # top (+z)
        return out
    axis = "xyz".index(prim.axis)
    a, b = [i for i in range(3) if i != axis]
    r, half = prim.radius_mm, prim.length_mm / 2

    def point(theta: float, t: float) -> tuple[float, float, float]:
        p = [0.0, 0.0, 0.0]
        p[axis] = c[axis] + t
        p[a] = c[a] + r * math.cos(theta)
        p[b] = c[b] + r * math.sin(theta)
        return (p[0], p[1], p[2])

    step = 2 * math.pi / _SIDES
    for k in range(_SIDES):
        mid = (k + 0.5) * step
        normal = [0.0, 0.0, 0.0]
        normal[a], normal[b] = math.cos(mid), math.sin(mid)
        facing = sum(normal[i] * _VIEW[i] for i in range(3))
        if facing > 1e-12:
            t0, t1 = k * step, (k + 1) * step
            quad = [point(t0, -half), point(t1, -half), point(t1, half), point(t0, half)]
            out.append((quad, 0.55 + 0.4 * facing / _SQ2))
    end = -half if _VIEW[axis] < 0 else half
    out.append(([point(k * step, end) for k in range(_SIDES)], 0.9))
    return out


def isometric_svg(
    items: list[tuple[Primitive, tuple[float, float, float]]] | tuple,
    *,
    highlight_step: int | None = None,
    title: str = "",
    max_width_px: float = 520.0,
) -> str:
    """An isometric SVG document of primitives (view and painter's algorithm: module docstring).

    Parameters
    ----------
    items : sequence of (primitive, offset_mm)
        Each primitive with the offset of its module (geometry frame, mm).
    highlight_step : int or None
        Parts with this ``step`` are highlighted, parts with a smaller step greyed, larger steps
        left out. None: every part in its colour.
    title : str
        Accessible title (escaped).
    max_width_px : float
        Width of the picture; the height follows the drawing's aspect ratio.
    """
    shown = []
    for prim, off in items:
        if highlight_step is not None and prim.step > highlight_step:
            continue
        c = tuple(prim.centre_mm[i] + off[i] for i in range(3))
        # equal depths (a rim inside its tyre): the larger cylinder first, so the rim shows on the tyre
        size = -prim.radius_mm if isinstance(prim, Cylinder) else 0.0
        shown.append((_depth(c), size, len(shown), prim, off))
    if not shown:
        raise InvalidParameter("isometric_svg needs at least one primitive to draw", "items")
    shown.sort(key=lambda s: (s[0], s[1], s[2]))
    polys: list[str] = []
    us: list[float] = []
    vs: list[float] = []
    for _, _, _, prim, off in shown:
        new = highlight_step is None or prim.step == highlight_step
        rgb = prim.colour_rgb if new else _mix(prim.colour_rgb, _GREY, 0.75)
        stroke = _HIGHLIGHT if (highlight_step is not None and new) else ("#333333" if new else "#9a9ea3")
        width = "0.9" if (highlight_step is not None and new) else "0.35"
        faces = _faces(prim, off)
        for j, (poly, k) in enumerate(faces):
            pts = [_project(p) for p in poly]
            fill = _shade(rgb, k)
            facet = isinstance(prim, Cylinder) and j < len(faces) - 1  # side facets: outline only the cap
            line, lw = (fill, "0.2") if facet else (stroke, width)
            us += [p[0] for p in pts]
            vs += [p[1] for p in pts]
            d = " ".join(f"{_f(u)},{_f(v)}" for u, v in pts)
            polys.append(
                f'<polygon points="{d}" fill="{fill}" stroke="{line}" stroke-width="{lw}" '
                f'stroke-linejoin="round"><title>{xml_escape(prim.part)}</title></polygon>'
            )
    pad = 6.0
    u0, u1, v0, v1 = min(us) - pad, max(us) + pad, min(vs) - pad, max(vs) + pad
    w, h = u1 - u0, v1 - v0
    px_w = max_width_px
    px_h = px_w * h / w
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{_f(u0)} {_f(v0)} {_f(w)} {_f(h)}" '
        f'width="{_f(px_w)}" height="{_f(px_h)}" role="img">'
    )
    return head + f"<title>{xml_escape(title)}</title>" + "".join(polys) + "</svg>"


def plan_svg(build: LegoBuild, *, title: str = "", max_width_px: float = 640.0) -> str:
    """Plan view (from above, front to the left) of the frame and every module at its station.

    Module footprints (``extent_mm`` x ``width_mm``) as outlined rectangles, axles as lines across,
    a ruler along the frame every 5 studs (40 mm) labelled in studs and mm, and under each module
    its id and station in studs and mm. All text escaped.
    """
    fr = build.frame
    x0, x1 = fr.front_mm, fr.rear_mm
    half_w = max([96.0] + [pm.spec.width_mm / 2 for pm in build.modules])
    rows = len(build.modules)
    top = -half_w - 14.0
    bottom = half_w + 26.0 + 11.0 * rows
    left, right = x0 - 24.0, x1 + 24.0
    parts: list[str] = []
    # frame rails (plan: svg x = station, svg y = lateral to the right, so the left side is up)
    for b in fr.beams:
        y = b.lateral_mm
        parts.append(
            f'<rect x="{_f(b.first_hole_mm - 4)}" y="{_f(y - 4)}" width="{_f(b.holes * STUD_MM)}" height="8.00" '
            'fill="#6c6e68" fill-opacity="0.55" stroke="#333333" stroke-width="0.4"/>'
        )
    palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
    for i, pm in enumerate(build.modules):
        col = palette[i % len(palette)]
        hw = pm.spec.width_mm / 2
        lo, hi = pm.extent_mm
        parts.append(
            f'<rect x="{_f(lo)}" y="{_f(-hw)}" width="{_f(hi - lo)}" height="{_f(2 * hw)}" fill="{col}" '
            f'fill-opacity="0.12" stroke="{col}" stroke-width="0.8"/>'
        )
        for s in pm.axle_stations_mm:
            parts.append(f'<line x1="{_f(s)}" y1="{_f(-hw)}" x2="{_f(s)}" y2="{_f(hw)}" stroke="{col}" stroke-width="1.2"/>')
        parts.append(
            f'<line x1="{_f(pm.station_mm)}" y1="{_f(hw)}" x2="{_f(pm.station_mm)}" y2="{_f(half_w + 18 + 11 * i)}" '
            f'stroke="{col}" stroke-width="0.4" stroke-dasharray="2,1.5"/>'
        )
        label = f"{pm.id}: {_station_text(pm.station_mm)}"
        right_half = pm.station_mm > 0.5 * (x0 + x1)
        anchor = "end" if right_half else "start"
        tx = pm.station_mm - 1.5 if right_half else pm.station_mm + 1.5
        parts.append(
            f'<text x="{_f(tx)}" y="{_f(half_w + 21 + 11 * i)}" font-size="7" fill="{col}" text-anchor="{anchor}" '
            f'font-family="DejaVu Sans, sans-serif">{xml_escape(label)}</text>'
        )
    # ruler every 5 studs
    start = math.ceil(x0 / 40.0) * 40
    ruler_y = -half_w - 6.0
    parts.append(f'<line x1="{_f(x0)}" y1="{_f(ruler_y)}" x2="{_f(x1)}" y2="{_f(ruler_y)}" stroke="#333333" stroke-width="0.4"/>')
    s = start
    while s <= x1 + 1e-9:
        parts.append(f'<line x1="{_f(s)}" y1="{_f(ruler_y - 2)}" x2="{_f(s)}" y2="{_f(ruler_y + 2)}" stroke="#333333" stroke-width="0.4"/>')
        if round(s / STUD_MM) % 10 == 0:
            parts.append(
                f'<text x="{_f(s)}" y="{_f(ruler_y - 3)}" font-size="5" text-anchor="middle" fill="#333333" '
                f'font-family="DejaVu Sans, sans-serif">{round(s / STUD_MM)} studs / {round(s)} mm</text>'
            )
        s += 40.0
    parts.append(
        f'<text x="{_f(left + 2)}" y="{_f(bottom - 2)}" font-size="6" fill="#555555" font-family="DejaVu Sans, sans-serif">'
        "front (station 0 = first axle) to the left; seen from above, left side of the truck at the top</text>"
    )
    w, h = right - left, bottom - top
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{_f(left)} {_f(top)} {_f(w)} {_f(h)}" '
        f'width="{_f(max_width_px)}" height="{_f(max_width_px * h / w)}" role="img">'
    )
    return head + f"<title>{xml_escape(title)}</title>" + "".join(parts) + "</svg>"


def _station_text(mm: float) -> str:
    studs = mm / STUD_MM
    st = f"{studs:g}" if float(studs).is_integer() else f"{studs:.1f}"
    return f"{st} studs = {mm:g} mm"


# ------------------------------------------------------------------------------------------------
# instructions
# ------------------------------------------------------------------------------------------------
def _step_parts(design: Design, step: int | None) -> tuple[StepPart, ...]:
    counts: dict[tuple[str, int], int] = {}
    for p in design.parts:
        if step is None or p.step == step:
            counts[(p.part, p.colour)] = counts.get((p.part, p.colour), 0) + 1
    out = []
    for (number, colour), q in sorted(counts.items()):
        pt = part(number)
        out.append(StepPart(number, pt.name, colour, colour_name(colour), q, pt.lego))
    return tuple(out)


def _module_instructions(design: Design, label: str, pictures: bool = True) -> ModuleInstructions:
    prims = design_primitives(design) if pictures else []
    if design.kind == "frame" and prims:
        # the frame's parts are in chassis coordinates; draw them about the frame's middle
        xs = [p.centre_mm[0] for p in prims]
        mid = -0.5 * (min(xs) + max(xs))
        offset = (mid, 0.0, 0.0)
    else:
        offset = (0.0, 0.0, 0.0)
    items = [(p, offset) for p in prims]
    steps = []
    for s in design.steps:
        svg = isometric_svg(items, highlight_step=s.number, title=f"{label}, step {s.number}: {s.title}") if pictures else ""
        steps.append(InstructionStep(s.number, s.title, _step_parts(design, s.number), svg))
        # the step's parts as listed by the catalogue must be what the pictures show
        listed = tuple(sorted(s.parts))
        shown: dict[str, int] = {}
        for sp in steps[-1].parts:
            shown[sp.part] = shown.get(sp.part, 0) + sp.quantity
        if tuple(sorted(shown.items())) != listed:
            raise InvalidParameter(f"{label}: step {s.number} lists {listed} but places {sorted(shown.items())}", "steps")
    return ModuleInstructions(design.id, design.title, design.kind, tuple(steps), _step_parts(design, None))


#: The ballast tray's frame part (modules.json, ballast module): the weight elements sit on it.
_TRAY_PART = "64179"


def ballast_design(design: Design, ballast_g: float) -> Design:
    """A ballast module's design with its weight elements in the tray (the instructions and
    :mod:`pibrick.core.artefacts.ldraw` both draw this).

    ``n`` elements of :func:`~pibrick.core.lego.catalogue.ballast_elements` (the loose remainder is
    not drawn) are added to the design's last step ("ballast fixed in the tray"), stacked on the
    tray frame (``64179``, the 5 x 7 open frame) on the stud grid, module frame of
    :mod:`pibrick.core.lego.catalogue` (y down): 2 x 4 bricks along the chassis centred at ``x = 0``,
    two side by side (``z = -/+8`` mm, left first) per 19.2 mm layer, the first layer on the
    tray's top face; an odd last element sits on the centre line (``z = 0``), turned across the
    tray when it is the only one (a lone brick along the chassis would fit through the frame's
    3 x 5 opening). The last step's own parts (the axles holding the ballast) are lifted by the
    height of the stack so they lie across its top. ``n = 0``: ``design`` unchanged.

    Raises
    ------
    InvalidParameter
        ``design`` has no tray frame part (field ``design``).
    """
    n, _ = ballast_elements(ballast_g)
    if n == 0:
        return design
    trays = [p for p in design.parts if p.part == _TRAY_PART]
    if not trays:
        raise InvalidParameter(f"design: {design.id} has no ballast tray frame {_TRAY_PART} to hold weight elements", "design")
    top = min(p.y_mm - part(p.part).bbox_mm[1] / 2 for p in trays)  # y down: the top face has the smallest y
    w = part(WEIGHT_PART)
    _, height, width = w.bbox_mm
    last = design.steps[-1].number
    layers = (n + 1) // 2
    moved = tuple(replace(p, y_mm=p.y_mm - layers * height) if p.step == last else p for p in design.parts)
    added = []
    for k in range(n):
        layer = k // 2
        pair = n - 2 * layer >= 2
        z = (-0.5 if k % 2 == 0 else 0.5) * width if pair else 0.0
        orient = "across" if (not pair and layer == 0) else "identity"
        y = top - height / 2 - layer * height
        added.append(PlacedPart(w.number, 0.0, round(y, 6), z, orient, w.default_colour, last))
    counts = dict(design.steps[-1].parts)
    counts[w.number] = counts.get(w.number, 0) + n
    step = replace(design.steps[-1], parts=tuple(sorted(counts.items())))
    return replace(design, steps=design.steps[:-1] + (step,), parts=moved + tuple(added))


def _ballast_step(mi: ModuleInstructions, ballast_g: float, station_mm: float) -> ModuleInstructions:
    """The ballast tray's last step says what goes in it and at which stud: the ``n`` weight
    elements (:data:`~pibrick.core.lego.catalogue.WEIGHT_PART`) and the loose remainder of
    :func:`~pibrick.core.lego.catalogue.ballast_elements` (the elements are parts of the step and of
    its picture, :func:`ballast_design`)."""
    studs = station_mm / STUD_MM
    side = "behind" if station_mm >= 0 else "ahead of"
    where = f"the tray sits at stud {studs:g} ({abs(station_mm):g} mm {side} the first axle)"
    n, loose = ballast_elements(ballast_g)
    w = part(WEIGHT_PART)
    if n:
        layers = (n + 1) // 2
        how = "across the tray" if n == 1 else ("side by side" if n == 2 else f"two side by side per layer, {layers} layers")
        what = f"{n} x {w.number} {w.name} ({w.mass_g:g} g each, {how})"
        if loose > 0:
            what += f" and {loose:g} g of loose ballast (e.g. steel nuts), {ballast_g:g} g in all, fixed in the tray"
        else:
            what += f", {ballast_g:g} g in all, fixed in the tray under the axles"
    elif loose > 0:
        what = f"{ballast_g:g} g of loose ballast (e.g. steel nuts) fixed in the tray"
    else:
        what = "no ballast in the tray (ballast_g is 0)"
    last = mi.steps[-1]
    step = replace(last, title=f"Ballast: {what}; {where}")
    return replace(mi, steps=mi.steps[:-1] + (step,))


def build_instructions(config: Configuration, build: LegoBuild | None = None, *, pictures: bool = True) -> Instructions:
    """The build instructions of a configuration (module docstring).

    Parameters
    ----------
    config : Configuration
    build : LegoBuild or None
        ``lego_build(config)`` when None.
    pictures : bool
        False: no isometric pictures (every step's ``svg`` and ``assembly_svg`` empty; the plan
        is drawn), for a caller that draws its own (the real-part pictures of the server).

    Raises
    ------
    InfeasibleBuild
        As :func:`~pibrick.core.lego.build.lego_build`.
    """
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    b = lego_build(config) if build is None else build
    mods = [_module_instructions(frame_design(b), "Frame", pictures)]
    designs = []
    for pm in b.modules:
        d = module_design(b, pm)
        if pm.kind == ModuleKind.BALLAST:
            d = ballast_design(d, config.modules[pm.index].ballast_g)
        designs.append(d)
        mi = _module_instructions(d, d.title, pictures)
        if pm.kind == ModuleKind.BALLAST:
            mi = _ballast_step(mi, config.modules[pm.index].ballast_g, pm.station_mm)
        mods.append(mi)
    trailer: tuple[Design, ...] = ()
    if config.trailer is not None:  # the LEGO semitrailer behind the fifth wheel
        trailer = trailer_designs(lego_semitrailer(config, b))
        mods += [_module_instructions(d, d.title, pictures) for d in trailer]
    stations = tuple(
        StationRow(
            pm.id,
            f"{pm.spec.name} ({pm.id})",
            pm.kind.value,
            pm.station_mm,
            pm.station_mm / STUD_MM,
            pm.axle_stations_mm,
            tuple(s / STUD_MM for s in pm.axle_stations_mm),
            pm.full_station_m,
            pm.snap_error_mm,
            pm.extent_mm,
        )
        for pm in b.modules
    )
    name = str(config.name)
    assembly = ""
    if pictures:
        items = [(p, (0.0, 0.0, 0.0)) for p in design_primitives(frame_design(b))]
        for pm, d in zip(b.modules, designs):
            off = (pm.station_mm, 0.0, 0.0)
            items += [(p, off) for p in design_primitives(d)]
        for d in trailer:
            items += [(p, (d.station_mm, 0.0, 0.0)) for p in design_primitives(d)]
        assembly = isometric_svg(items, title=f"{name}: final assembly, 1:{b.length_scale:g}", max_width_px=640.0)
    plan = plan_svg(b, title=f"{name}: module stations on the frame")
    return Instructions(
        config_name=name,
        length_scale=b.length_scale,
        modules=tuple(mods),
        stations=stations,
        frame_front_mm=b.frame.front_mm,
        frame_rear_mm=b.frame.rear_mm,
        frame_holes=b.frame.holes,
        assembly_svg=assembly,
        plan_svg=plan,
        build=b,
        trailer_parts=_step_parts(Design("trailer", "", "trailer", 0.0, (), tuple(p for d in trailer for p in d.parts)), None),
        trailer_kingpin_mm=trailer[0].station_mm if trailer else None,
    )
