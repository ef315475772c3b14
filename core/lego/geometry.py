"""Simplified part geometry of the LEGO build, shared by the 3D scene and the instruction pictures.

Every catalogue part becomes one primitive: wheels and tyres a :class:`Cylinder` along the
lateral axis, everything else a :class:`Box` of the part's envelope (``bbox_mm`` of
``parts.json``) turned by its placement orientation. No parts library is needed.

Frames
------
Catalogue / LDraw module frame (:mod:`pibrick.core.lego.catalogue`, ``modules.json``)
    ``x`` along the chassis, positive rearward; ``y`` the LDraw vertical, positive **down**; ``z``
    lateral, positive to the **right**; mm. :class:`PlacedPart` positions use this frame (the
    LDraw writer maps them to LDU with ``1 mm = 2.5 LDU``).
Geometry frame (every :class:`Box` and :class:`Cylinder`)
    ``x`` along the chassis towards the **rear** (the station direction, docs/physics.md section 1),
    ``y`` to the **left**, ``z`` **up**; mm. The map from the catalogue frame is
    ``(x, y, z)_geometry = (x, -z, -y)_catalogue``. Note that (rear, left, up) is a left-handed
    triple: a right-handed viewer shows it mirrored unless it plots ``-x`` (forward), i.e. uses
    the ISO 8855 vehicle axes (forward, left, up).
Origin
    A module's primitives are module-local: ``x = 0`` at the module's station (a tandem: the
    midpoint of its two axles), ``y = 0`` on the chassis centre line, ``z = 0`` at the height of
    the frame rails' centre line (the reference height of ``modules.json``; the top of the rails
    is at ``z = +4`` mm, :data:`FRAME_TOP_Z_MM`). :func:`build_primitives` gives each module's
    offset ``(station_mm, 0, 0)``; the frame's primitives (:func:`frame_primitives`) are already
    in chassis coordinates (``x`` = LEGO station, mm).

Steps
-----
A module's build steps list (part, quantity) but not which placement; the placements are
assigned to steps in order: step ``k`` takes the first ``quantity`` placements of each of its
part numbers that no earlier step took (:func:`module_parts`). The frame's steps are defined
here (:func:`frame_design`): inner beam layers, outer beam layers with the pins joining the
layers, end beams with their pins.

Flexible cables (:data:`FLEXIBLE_PARTS`): the EV3 cable 11146 is LDraw's fixed coiled shape; its
catalogue envelope is that coil's (:data:`CABLE_COIL_MM`).

Everything here is pure and deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

from pibrick.core.config.configuration import ModuleKind
from pibrick.core.errors import InvalidParameter
from pibrick.core.lego.build import (
    FRAME_RAIL_OFFSET_MM,
    LegoBuild,
    PlacedModule,
    drive_motor_offset_mm,
)
from pibrick.core.lego.catalogue import STUD_MM, BuildStep, ModuleSpec, orientation, part

__all__ = [
    "CABLE_COIL_MM",
    "FLEXIBLE_PARTS",
    "FRAME_TOP_Z_MM",
    "LDRAW_RGB",
    "ROUND_PARTS",
    "Box",
    "Cylinder",
    "Design",
    "PlacedPart",
    "Primitive",
    "build_primitives",
    "catalogue_to_geometry",
    "design_primitives",
    "frame_design",
    "frame_primitives",
    "module_design",
    "module_parts",
    "module_primitives",
    "part_primitive",
    "placed_size",
    "primitive_bounds",
    "rgb_of",
]

#: Height of the top of the frame rails above the module origin, mm (rails are 8 mm beams).
FRAME_TOP_Z_MM = STUD_MM / 2

#: Parts drawn as cylinders along the lateral axis (wheel rims and tyres).
ROUND_PARTS = frozenset({"56145", "44309"})

#: Parts too flexible for their catalogue envelope (a 35 cm cable): drawn as a coiled bundle.
FLEXIBLE_PARTS = frozenset({"11146"})

#: Coiled cable (x, y, z) in the part's own axes, mm: the bounding box of LDraw's 11146.dat (a fixed coil).
CABLE_COIL_MM = (66.4, 10.0, 64.6)

#: RGB of the LDraw colour codes the catalogue uses: LDraw's LDConfig.ldr values (0 black
#: #1B2A34, 1 blue #1E5AA8, 4 red #B40000, 14 yellow #FAC80A, 15 white #F4F4F4, 71 light bluish
#: grey #A0A5A9, 72 dark bluish grey #6C6E68); colour 16 (main colour) is drawn light grey.
LDRAW_RGB: dict[int, tuple[int, int, int]] = {
    0: (0x1B, 0x2A, 0x34),
    1: (0x1E, 0x5A, 0xA8),
    4: (0xB4, 0x00, 0x00),
    14: (0xFA, 0xC8, 0x0A),
    15: (0xF4, 0xF4, 0xF4),
    16: (0xC0, 0xC0, 0xC0),
    71: (0xA0, 0xA5, 0xA9),
    72: (0x6C, 0x6E, 0x68),
}
_UNKNOWN_RGB = (0xC0, 0xC0, 0xC0)

_FRAME_STEPS = (
    "Inner beam layer of both side rails (beams butt joined along the chassis)",
    "Outer beam layer on top of the inner one, joints staggered against it, pinned through both at every second hole",
    "End beams (9 holes) across under the front and the rear ends of the rails, a pin up into each rail",
)
_END_BEAM = "40490"
_PIN = "2780"


# ------------------------------------------------------------------------------------------------
# data classes
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box in the geometry frame (module docstring), mm.

    Attributes
    ----------
    part : str
        Catalogue part number.
    centre_mm : (float, float, float)
        Centre (x rearward, y left, z up), mm.
    size_mm : (float, float, float)
        Edge lengths along x, y, z, mm.
    colour_rgb : (int, int, int)
        0-255 each.
    ldraw_colour : int
        LDraw colour code.
    step : int
        Build step (1-based) of its module that adds the part.
    """

    part: str
    centre_mm: tuple[float, float, float]
    size_mm: tuple[float, float, float]
    colour_rgb: tuple[int, int, int]
    ldraw_colour: int
    step: int


@dataclass(frozen=True, slots=True)
class Cylinder:
    """A cylinder in the geometry frame, mm; ``axis`` is ``"x"``, ``"y"`` or ``"z"`` (wheels: ``"y"``).
    Other attributes as :class:`Box`; ``length_mm`` is measured along ``axis``."""

    part: str
    centre_mm: tuple[float, float, float]
    radius_mm: float
    length_mm: float
    axis: str
    colour_rgb: tuple[int, int, int]
    ldraw_colour: int
    step: int


Primitive = Box | Cylinder


@dataclass(frozen=True, slots=True)
class PlacedPart:
    """A part of a design in the catalogue/LDraw module frame (module docstring), mm.

    ``orient`` names a :func:`~pibrick.core.lego.catalogue.orientation`; ``colour`` is the LDraw
    colour code (resolved from the part's default); ``step`` the 1-based build step adding it.
    """

    part: str
    x_mm: float
    y_mm: float
    z_mm: float
    orient: str
    colour: int
    step: int


@dataclass(frozen=True, slots=True)
class Design:
    """A buildable unit (a module or the frame): its steps and its parts.

    ``id`` is the module id (``"frame"`` for the frame), ``title`` a human name, ``kind`` the
    module kind value (``"frame"`` for the frame). ``station_mm`` is where its origin sits on the
    chassis (the frame: 0, its parts are in chassis coordinates).
    """

    id: str
    title: str
    kind: str
    station_mm: float
    steps: tuple[BuildStep, ...]
    parts: tuple[PlacedPart, ...]


# ------------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------------
def rgb_of(ldraw_colour: int) -> tuple[int, int, int]:
    """RGB of an LDraw colour code (:data:`LDRAW_RGB`; unknown codes light grey)."""
    return LDRAW_RGB.get(int(ldraw_colour), _UNKNOWN_RGB)


def catalogue_to_geometry(x_mm: float, y_mm: float, z_mm: float) -> tuple[float, float, float]:
    """Map a point of the catalogue/LDraw module frame to the geometry frame: ``(x, -z, -y)``."""
    return (float(x_mm), _nz(-float(z_mm)), _nz(-float(y_mm)))


def _nz(v: float) -> float:
    return v + 0.0  # turns -0.0 into 0.0 so equal inputs give equal reprs


def _envelope(number: str) -> tuple[float, float, float]:
    if number in FLEXIBLE_PARTS:
        return CABLE_COIL_MM
    return part(number).bbox_mm


def _default_axle_offsets(spec: ModuleSpec) -> tuple[float, ...]:
    if spec.axles == 2:
        half = 0.5 * float(spec.nominal_spread_mm or spec.footprint_mm)
        return (-half, half)
    return ()


def module_parts(
    spec: ModuleSpec, axle_offsets_mm: tuple[float, ...] | None = None, group_offsets_mm: dict[str, float] | None = None
) -> tuple[PlacedPart, ...]:
    """The module's parts with their build steps, in module-local catalogue coordinates.

    Parameters
    ----------
    spec : ModuleSpec
    axle_offsets_mm : tuple of float or None
        For a two-axle module (tandem): the axles' positions relative to the module origin along
        the chassis, mm. None: ``-/+ nominal_spread_mm / 2``. Placements tagged ``axle`` 0/1 are
        shifted by them.
    group_offsets_mm : dict or None
        Shift along the chassis, mm, of the placements of each ``group`` (a drive axle's or a tandem's motor:
        :func:`~pibrick.core.lego.build.drive_motor_offset_mm`); None or a missing group: 0.

    Raises
    ------
    InvalidParameter
        ``axle_offsets_mm`` of the wrong length (field ``axle_offsets_mm``), or steps that do not
        account for a placement (field ``steps``; :func:`~pibrick.core.lego.catalogue.validate_catalogue`
        rules this out for the packaged data).
    """
    offsets = _default_axle_offsets(spec) if axle_offsets_mm is None else tuple(float(v) for v in axle_offsets_mm)
    if any(p.axle is not None for p in spec.placements) and len(offsets) != spec.axles:
        raise InvalidParameter(
            f"axle_offsets_mm must give {spec.axles} offsets for the {spec.name} module, got {len(offsets)}", "axle_offsets_mm"
        )
    step_of: list[int | None] = [None] * len(spec.placements)
    for s in spec.steps:
        for number, qty in s.parts:
            left = qty
            for i, p in enumerate(spec.placements):
                if left == 0:
                    break
                if step_of[i] is None and p.part == number:
                    step_of[i] = s.number
                    left -= 1
            if left:
                raise InvalidParameter(f"{spec.name}: step {s.number} adds {qty} x {number} but the module places fewer", "steps")
    out = []
    for i, p in enumerate(spec.placements):
        st = step_of[i]
        if st is None:
            raise InvalidParameter(f"{spec.name}: no step adds the placement {i} of part {p.part}", "steps")
        dx = 0.0 if p.axle is None else offsets[p.axle]
        if p.group is not None and group_offsets_mm:
            dx += float(group_offsets_mm.get(p.group, 0.0))
        colour = part(p.part).default_colour if p.colour is None else p.colour
        out.append(PlacedPart(p.part, _nz(p.x_mm + dx), p.y_mm, p.z_mm, p.orient, colour, st))
    return tuple(out)


def _module_title(pm: PlacedModule) -> str:
    return f"{pm.spec.name} ({pm.id})"


def module_design(build: LegoBuild, pm: PlacedModule) -> Design:
    """The :class:`Design` of one placed module of a build, with its LEGO axle offsets.

    The EV3 brick module that hosts multiplexers (``build.ports``) gets one more step adding
    them and their cables on the brick's deck (pibrick's choice of where they sit).
    """
    offsets = tuple(s - pm.station_mm for s in pm.axle_stations_mm) if pm.spec.axles == 2 else None
    holes = (round((build.frame.front_mm + STUD_MM / 2) / STUD_MM), round((build.frame.rear_mm - STUD_MM / 2) / STUD_MM))
    parts = list(module_parts(pm.spec, offsets, {"motor": drive_motor_offset_mm(build.modules, pm, holes)}))
    steps = list(pm.spec.steps)
    mux = [d for d in build.devices if d.module_id == pm.id and d.kind in ("motor_mux", "sensor_mux")]
    if mux and pm.kind == ModuleKind.EV3_BRICK:
        n = len(steps) + 1
        counts: dict[str, int] = {}
        # side by side along the chassis on top of the module's highest solid part (the coiled
        # cables on the brick are left out: LDraw's cable is a fixed coil, not a shelf)
        top = min(p.y_mm - placed_size(p)[1] / 2 for p in parts if p.part not in FLEXIBLE_PARTS)
        for j, d in enumerate(mux):
            x = _nz((j - 0.5 * (len(mux) - 1)) * 64.0)
            h = part(d.part).bbox_mm[1]
            parts.append(PlacedPart(d.part, x, top - h / 2, 0.0, "identity", part(d.part).default_colour, n))
            parts.append(PlacedPart("11146", x, top - h - CABLE_COIL_MM[1] / 2, 0.0, "identity", part("11146").default_colour, n))
            counts[d.part] = counts.get(d.part, 0) + 1
            counts["11146"] = counts.get("11146", 0) + 1
        steps.append(BuildStep(n, "Multiplexers on top of the EV3 brick, with their cables", tuple(sorted(counts.items()))))
    return Design(pm.id, _module_title(pm), pm.kind.value, pm.station_mm, tuple(steps), tuple(parts))


def frame_design(build: LegoBuild) -> Design:
    """The frame as a :class:`Design` (parts in chassis coordinates, ``x`` = LEGO station, mm).

    Beams lying flat along each rail (``along``: their length on the chassis axis, holes
    vertical) at their lateral offset (``FrameBeam.lateral_mm``, right positive) and layer height
    (``FrameBeam.y_mm``: the inner layer below, the outer on top); upright friction pins 2780
    through both layers at every pin station; a 9-hole end beam across under each end of the
    rails (at the first and the last hole, under the inner layer) with a pin up into each rail.
    Steps: inner layers, outer layers with the joining pins, end beams with their pins.
    """
    fr = build.frame
    parts: list[PlacedPart] = []

    def add(number: str, x: float, y: float, z: float, orient: str, step: int) -> None:
        parts.append(PlacedPart(number, _nz(x), y, _nz(z), orient, part(number).default_colour, step))

    for layer, st in (("inner", 1), ("outer", 2)):
        for b in fr.beams:
            if b.layer == layer:
                add(b.part, b.centre_mm, b.y_mm, b.lateral_mm, "along", st)
    for s in fr.pin_stations_mm:
        for sign in (-1.0, 1.0):
            add(_PIN, s, 0.0, sign * FRAME_RAIL_OFFSET_MM, "up", 2)
    for x in (fr.front_mm + STUD_MM / 2, fr.rear_mm - STUD_MM / 2):
        add(_END_BEAM, x, 1.5 * STUD_MM, 0.0, "identity", 3)
        for z in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM):
            add(_PIN, x, STUD_MM, z, "up", 3)
    steps = []
    for k, title in enumerate(_FRAME_STEPS, 1):
        counts: dict[str, int] = {}
        for p in parts:
            if p.step == k:
                counts[p.part] = counts.get(p.part, 0) + 1
        steps.append(BuildStep(k, title, tuple(sorted(counts.items()))))
    total: dict[str, int] = {}
    for p in parts:
        total[p.part] = total.get(p.part, 0) + 1
    if tuple(sorted(total.items())) != fr.parts:  # the frame of core.build and this design must agree
        raise InvalidParameter(f"frame design {sorted(total.items())} differs from the build's frame parts {list(fr.parts)}", "frame")
    return Design("frame", "Frame", "frame", 0.0, tuple(steps), tuple(parts))


# ------------------------------------------------------------------------------------------------
# primitives
# ------------------------------------------------------------------------------------------------
def placed_size(p: PlacedPart) -> tuple[float, float, float]:
    """Size of a placed part's envelope along the catalogue/LDraw module axes (x, y, z), mm:
    ``|M|`` applied to the part's envelope (the orientations permute axes)."""
    m = orientation(p.orient)
    ex, ey, ez = _envelope(p.part)
    return tuple(abs(m[3 * r]) * ex + abs(m[3 * r + 1]) * ey + abs(m[3 * r + 2]) * ez for r in range(3))  # type: ignore[return-value]


def part_primitive(p: PlacedPart) -> Primitive:
    """The primitive of one placed part (geometry frame, centred on the part's position: the
    centre of its envelope)."""
    ex, ey, ez = _envelope(p.part)
    size_c = placed_size(p)
    centre = catalogue_to_geometry(p.x_mm, p.y_mm, p.z_mm)
    rgb = rgb_of(p.colour)
    if p.part in ROUND_PARTS:
        diameter = max(ex, ey, ez)
        width = min(ex, ey, ez)
        return Cylinder(p.part, centre, diameter / 2, width, "y", rgb, p.colour, p.step)
    size = (size_c[0], size_c[2], size_c[1])
    return Box(p.part, centre, size, rgb, p.colour, p.step)


def design_primitives(design: Design) -> tuple[Primitive, ...]:
    """Primitives of every part of a design, in the design's own coordinates."""
    return tuple(part_primitive(p) for p in design.parts)


def module_primitives(spec: ModuleSpec, axle_offsets_mm: tuple[float, ...] | None = None) -> tuple[Primitive, ...]:
    """Primitives of a module in module-local geometry coordinates (module docstring).

    Wheels and tyres (:data:`ROUND_PARTS`) are cylinders along ``y`` (diameter the largest and
    width the smallest envelope dimension); every other part a box of its envelope turned by its
    orientation. ``axle_offsets_mm`` as :func:`module_parts`.
    """
    return tuple(part_primitive(p) for p in module_parts(spec, axle_offsets_mm))


def frame_primitives(build: LegoBuild) -> tuple[Primitive, ...]:
    """Primitives of the frame (beams, end beams, pins) in chassis geometry coordinates (x = station)."""
    return design_primitives(frame_design(build))


def build_primitives(build: LegoBuild) -> tuple[tuple[str, tuple[float, float, float], tuple[Primitive, ...]], ...]:
    """``(module_id, offset_mm, primitives)`` per module of the build, in configuration order.

    ``offset_mm`` is ``(station_mm, 0, 0)``: the module's snapped LEGO station; the primitives are
    module-local (a tandem drawn with its snapped axle spread). The frame is not included: see
    :func:`frame_primitives`.
    """
    out = []
    for pm in build.modules:
        d = module_design(build, pm)
        out.append((pm.id, (float(pm.station_mm), 0.0, 0.0), design_primitives(d)))
    return tuple(out)


def primitive_bounds(prim: Primitive) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Axis-aligned bounds ``(lo, hi)`` of a primitive, mm."""
    c = prim.centre_mm
    if isinstance(prim, Box):
        h = tuple(s / 2 for s in prim.size_mm)
    else:
        r, half = prim.radius_mm, prim.length_mm / 2
        h = tuple(half if a == prim.axis else r for a in "xyz")
    return (tuple(c[i] - h[i] for i in range(3)), tuple(c[i] + h[i] for i in range(3)))  # type: ignore[return-value]
