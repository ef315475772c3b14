"""The LEGO semitrailer, designed from catalogue parts for a configuration with a trailer.

:func:`pibrick.core.lego.build.lego_build` builds the tractor only (the trailer is configuration
data). :func:`lego_semitrailer` builds the LEGO semitrailer from catalogue parts the same way
(:class:`LegoSemitrailer`: stations, frame, bill of materials, mass properties, loads and the
model's unit 2), :func:`trailer_designs` gives it as buildable units for the instructions, and
:func:`lego_combination` couples it to the LEGO tractor with the tractor's axle stiffnesses
re-estimated under the kingpin load.

The semitrailer
---------------
Its kingpin sits at the LEGO fifth wheel's snapped station; each trailer axle ``e_j`` behind the
kingpin is ``1000 e_j / k_l`` mm snapped to the 8 mm grid
(:func:`~pibrick.core.lego.build.snap_mm`) and is the catalogue's rigid axle module (the rigid
``tag_axle`` design: axle carrier, through axle, two wheels); neighbouring axles must be at least
one axle footprint (48 mm) apart. The frame is two side rails (centre lines 24 mm either side, as
the tractor's) of two stacked, staggered layers of straight beams from 3 studs ahead of the kingpin
to 3 studs behind the last axle, friction pins at every second hole, a 9-hole cross beam with a pin
into each rail at each end, and a kingpin plate (5 x 7 open frame with four pins up into the
rails) carrying the kingpin (an axle pin) on the centre line: the plate has no hole at its centre,
so a 5 x 3 H-shaped beam hangs in its opening (the H's side bars upright either side of the centre
line, each held by a long pin from one of the plate's side holes; its cross bar under the
plate, its middle hole vertical at the kingpin) and the kingpin's pin end goes up into that hole;
each axle hangs from the rails on two upright 7-hole beams. Mass,
CoG and yaw inertia follow from :func:`~pibrick.core.estimation.mass.mass_properties`
(docs/physics.md section 11) with part masses from ``parts.json`` (estimates). The full-size
trailer's length is not part of the configuration, so the LEGO frame ends just behind the last
axle; the trailer body above the frame is not built, and the LEGO trailer is far lighter relative
to its tractor than the full-size one (the combination analysis reports that mass ratio).

Loads and tyres
---------------
The kingpin load is ``F_k = m_2 g (e_bar - d)/e_bar`` (axle group as one support at its
centroid, load shared equally: the rule of
:func:`~pibrick.core.config.full_size.combination_from_configuration`); the LEGO trailer's CoG
must lie between the kingpin and that centroid. The LEGO tractor's axle loads include ``F_k`` at
the fifth wheel (rigid frame on equal axle springs, docs/physics.md section 11) and every LEGO
axle's stiffness is ``C = c_alpha,LEGO F_z`` with
:data:`~pibrick.core.estimation.tyres.DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD`, as for the
tractor alone; the LEGO tractor's own mass and yaw inertia are those of its build.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pibrick.core.config.configuration import Configuration, ModuleKind
from pibrick.core.errors import InfeasibleBuild, InvalidParameter, PibrickError
from pibrick.core.estimation.mass import MassElement, mass_properties, static_axle_loads
from pibrick.core.estimation.tyres import (
    LEGO_TYRE,
    LEGO_TYRES_PER_AXLE,
    axle_cornering_stiffness,
)
from pibrick.core.lego.build import (
    FRAME_RAIL_OFFSET_MM,
    LegoBuild,
    _decompose,
    _decompose_unconstrained,
    lego_build,
    snap_mm,
)
from pibrick.core.lego.catalogue import (
    FRAME_BEAMS,
    STUD_MM,
    BuildStep,
    ModuleSpec,
    module_spec,
    part,
)
from pibrick.core.lego.geometry import Design, PlacedPart, module_parts
from pibrick.core.models.articulated import (
    Combination,
    Semitrailer,
)
from pibrick.core.models.vehicle import G, Vehicle

__all__ = [
    "TRAILER_FRAME_LIFT_MM",
    "LegoSemitrailer",
    "lego_combination",
    "lego_semitrailer",
    "trailer_designs",
]


#: Height of the LEGO trailer's rails above the tractor's, mm (7 studs, measured where each rail's
#: two stacked beam layers meet): room under the trailer's rails for a drive axle's motor on its
#: side (40 mm) on the tractor's rails; the kingpin plate (8 mm) under the trailer's rails, the
#: kingpin holder's cross bar (8 mm) under it and the kingpin's axle end (8 mm) under that reach
#: down to the fifth wheel's 7-hole beams, 24 mm above the tractor's rails' middle; the axle carriers (their top 8 mm below the tractor-height rails'
#: middle) hang from the rails' underside on upright 7-hole beams (55.2 mm long, 56 mm of room).
TRAILER_FRAME_LIFT_MM = 56.0
#: Frame overhang of the LEGO trailer ahead of the kingpin and behind its last axle, studs.
_OVERHANG_STUDS = 3
# catalogue parts of the trailer beyond the frame beams and the axle modules
_HANGER = "32524"  # upright 7-hole beam from an axle carrier to a rail
_PIN = "2780"  # friction pin
_END_BEAM = "40490"  # 9-hole cross beam at each end of the frame
_KINGPIN_PLATE = "64179"  # 5 x 7 open frame under the rails at the kingpin
_KINGPIN = "43093"  # axle pin, its friction pin end up in the kingpin holder, its axle end down
_KINGPIN_HOLDER = "14720"  # 5 x 3 H-shaped beam hung in the kingpin plate's opening
_HOLDER_PIN = "6558"  # long pin from a plate side hole into the holder's side bar (two)
_PLATE_PIN_HOLES = (-2, 2)  # kingpin plate pins: rail holes (studs from the kingpin) they go up into


# --------------------------------------------------------------------------------------------
# the LEGO semitrailer
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class LegoSemitrailer:
    """The LEGO semitrailer built from catalogue parts (module docstring).

    Attributes
    ----------
    kingpin_station_mm : float
        LEGO station of the kingpin (= the fifth wheel's snapped station), mm from the LEGO
        tractor's first axle.
    axle_offsets_mm, axle_offsets_exact_mm : tuple of float
        Snapped and exact (``1000 e_j / k_l``) axle distances behind the kingpin, mm.
    frame_front_mm, frame_rear_mm : float
        Frame ends relative to the kingpin, mm (front < 0: ahead of it).
    frame_holes : int
        Holes per rail.
    frame_beams : tuple of (str, str, int, float, float)
        ``(rail, layer, holes, first hole mm, last hole mm)`` behind the kingpin per beam.
    parts : tuple of (str, int)
        Bill of materials (part number, quantity), sorted by part number.
    mass_kg, cog_offset_m, yaw_inertia_kgm2 : float
        ``m_2``, ``d`` (CoG behind the kingpin), ``I_2`` about the CoG.
    kingpin_load_n : float
    axle_loads_n, cornering_stiffness_n_per_rad : tuple of float
    semitrailer : Semitrailer
        The model's unit 2 (stations in m).
    """

    kingpin_station_mm: float
    axle_offsets_mm: tuple[float, ...]
    axle_offsets_exact_mm: tuple[float, ...]
    frame_front_mm: float
    frame_rear_mm: float
    frame_holes: int
    frame_beams: tuple[tuple[str, str, int, float, float], ...]
    parts: tuple[tuple[str, int], ...]
    mass_kg: float
    cog_offset_m: float
    yaw_inertia_kgm2: float
    kingpin_load_n: float
    axle_loads_n: tuple[float, ...]
    cornering_stiffness_n_per_rad: tuple[float, ...]
    semitrailer: Semitrailer

    @property
    def parts_mass_g(self) -> float:
        return math.fsum(part(n).mass_g * q for n, q in self.parts)


def _fifth_wheel_station_mm(build: LegoBuild) -> float:
    fifth = [p for p in build.modules if p.kind == ModuleKind.FIFTH_WHEEL]
    if len(fifth) != 1:
        raise InvalidParameter(
            f"modules must hold exactly one fifth_wheel module for a semitrailer, got {len(fifth)}", "modules", 1
        )
    return float(fifth[0].station_mm)


def lego_semitrailer(config: Configuration, build: LegoBuild | None = None) -> LegoSemitrailer:
    """Build the LEGO semitrailer of a configuration from catalogue parts (module docstring).

    Parameters
    ----------
    config : Configuration
        With a ``trailer`` and one ``fifth_wheel`` module.
    build : LegoBuild, optional
        ``lego_build(config)`` if already computed (its length scale and fifth-wheel station are
        used).

    Raises
    ------
    InvalidParameter
        No trailer (field ``trailer``) or not exactly one fifth wheel (field ``modules``).
    InfeasibleBuild
        Snapped trailer axles closer than one axle footprint (field ``trailer.axle_offsets_m[j]``),
        or the LEGO trailer's CoG not between the kingpin and its axle group's centroid (field
        ``trailer.axle_offsets_m``: the kingpin would carry no load).
    """
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    tr = config.trailer
    if tr is None:
        raise InvalidParameter("trailer: this configuration has no semitrailer", "trailer")
    if build is None:
        build = lego_build(config)
    k = build.length_scale
    kingpin_mm = _fifth_wheel_station_mm(build)
    axle_spec = module_spec(ModuleKind.TAG_AXLE, steered=False)
    exact = tuple(1000.0 * e / k for e in tr.axle_offsets_m)
    snapped = tuple(snap_mm(v) for v in exact)
    _check_axle_spacing(snapped, axle_spec.footprint_mm, k)

    j0, holes, inner, outer = _frame_layers(snapped)
    parts = _TrailerParts()
    _add_frame_rails(parts, j0, inner, outer)
    front_hole, rear_hole = _add_frame_pins_and_end_beams(parts, j0, holes, inner, outer)
    _add_kingpin_plate(parts)
    _add_axles(parts, axle_spec, snapped)
    mp = mass_properties(parts.elements)

    e_m = np.array(snapped) / 1000.0
    d = mp.cog_station_m
    kingpin_n, per_axle = _trailer_loads(mp.mass_kg, d, e_m)
    c2 = tuple(float(v) for v in axle_cornering_stiffness(per_axle, LEGO_TYRE, LEGO_TYRES_PER_AXLE))
    semi = Semitrailer(
        f"{tr.name} (LEGO 1:{k:g})", mp.mass_kg, mp.yaw_inertia_kgm2, d, tuple(float(v) for v in e_m), c2,
        LEGO_TYRE.relaxation_length_m,
    )
    return LegoSemitrailer(
        kingpin_station_mm=kingpin_mm,
        axle_offsets_mm=tuple(float(v) for v in snapped),
        axle_offsets_exact_mm=exact,
        frame_front_mm=front_hole - STUD_MM / 2,
        frame_rear_mm=rear_hole + STUD_MM / 2,
        frame_holes=holes,
        frame_beams=tuple(parts.beams),
        parts=tuple(sorted(parts.counts.items())),
        mass_kg=mp.mass_kg,
        cog_offset_m=d,
        yaw_inertia_kgm2=mp.yaw_inertia_kgm2,
        kingpin_load_n=kingpin_n,
        axle_loads_n=tuple(float(v) for v in per_axle),
        cornering_stiffness_n_per_rad=c2,
        semitrailer=semi,
    )


def _check_axle_spacing(snapped: tuple[float, ...], foot: float, k: float) -> None:
    """The snapped trailer axles are at least one axle footprint behind the kingpin and apart."""
    if snapped[0] < foot:
        raise InfeasibleBuild(
            f"trailer.axle_offsets_m[0]: the first LEGO trailer axle at {snapped[0]:g} mm behind the kingpin is closer "
            f"than one axle footprint ({foot:g} mm) to the kingpin (at most {foot * k / 1000.0:.3g} m full size needed)",
            "trailer.axle_offsets_m[0]",
            foot * k / 1000.0,
        )
    for j in range(1, len(snapped)):
        gap = snapped[j] - snapped[j - 1]
        if gap < foot:
            raise InfeasibleBuild(
                f"trailer.axle_offsets_m[{j}]: LEGO trailer axles {j} and {j + 1} are {gap:g} mm apart after snapping to "
                f"the 8 mm grid; a LEGO axle needs {foot:g} mm ({foot * k / 1000.0:.3g} m full size at 1:{k:g})",
                f"trailer.axle_offsets_m[{j}]",
                foot * k / 1000.0,
            )


def _frame_layers(snapped: tuple[float, ...]) -> tuple[int, int, tuple[int, ...], tuple[int, ...]]:
    """The rails' holes: ``(first hole in studs from the kingpin, holes per rail, inner layer's
    beam lengths, outer layer's beam lengths)``; holes every 8 mm from ``_OVERHANG_STUDS`` ahead
    of the kingpin to as far behind the last axle, the outer layer's joints staggered against
    the inner's."""
    j0 = -_OVERHANG_STUDS
    j1 = round(snapped[-1] / STUD_MM) + _OVERHANG_STUDS
    holes = j1 - j0 + 1
    inner = _decompose_unconstrained(holes)
    if inner is None:  # pragma: no cover - every count >= 5 is a sum of odd lengths 3..15 or one more
        holes += 1
        inner = _decompose_unconstrained(holes)
    assert inner is not None
    joints = frozenset(np.cumsum(inner[:-1]).tolist())
    outer = _decompose(holes, joints) or _decompose(holes + 1, joints) or inner
    return j0, holes, tuple(inner), tuple(outer)


@dataclass
class _TrailerParts:
    """What the LEGO semitrailer is built from so far: mass elements (in build order), part
    counts and the rails' beams."""

    elements: list[MassElement] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    beams: list[tuple[str, str, int, float, float]] = field(default_factory=list)

    def add(self, n: str, q: int = 1) -> None:
        self.counts[n] = self.counts.get(n, 0) + q


def _add_frame_rails(
    parts: _TrailerParts, j0: int, inner: tuple[int, ...], outer: tuple[int, ...]
) -> None:
    """Both side rails, each an inner and an outer layer of straight beams."""
    beam_part = dict(FRAME_BEAMS)
    stud_m = STUD_MM / 1000.0
    for side, sign in (("left", -1.0), ("right", 1.0)):
        for layer, seq in (("inner", inner), ("outer", outer)):
            start = j0
            for n in seq:
                first, last = start * STUD_MM, (start + n - 1) * STUD_MM
                parts.beams.append((side, layer, n, first, last))
                parts.add(beam_part[n])
                parts.elements.append(
                    MassElement(
                        f"trailer.frame.{side}.{layer}",
                        part(beam_part[n]).mass_g / 1000.0,
                        0.5 * (first + last) / 1000.0,
                        n * stud_m,
                        stud_m,
                        stud_m,
                        -sign * FRAME_RAIL_OFFSET_MM / 1000.0,
                    )
                )
                start += n


def _add_frame_pins_and_end_beams(
    parts: _TrailerParts, j0: int, holes: int, inner: tuple[int, ...], outer: tuple[int, ...]
) -> tuple[float, float]:
    """Friction pins through both layers at every second hole of both rails (except the end holes
    and the holes the kingpin plate's pins go into) and a cross beam with a pin up into each rail
    at each end; returns the stations of the frame's front and rear holes, mm from the kingpin."""
    stud_m = STUD_MM / 1000.0
    pin_g = part(_PIN).mass_g
    last_j = j0 + max(sum(inner), sum(outer)) - 1
    taken = {j0, last_j} | set(_PLATE_PIN_HOLES)
    pin_stations = [j * STUD_MM for j in range(j0, j0 + holes, 2) if j not in taken]
    for s_mm in pin_stations:
        for y in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM):
            parts.elements.append(MassElement("trailer.frame.pin", pin_g / 1000.0, s_mm / 1000.0, 0.0, 0.0, 0.0, y / 1000.0))
    parts.add(_PIN, 2 * len(pin_stations))
    front_hole, rear_hole = j0 * STUD_MM, (j0 + max(sum(inner), sum(outer)) - 1) * STUD_MM
    for s_mm in (front_hole, rear_hole):
        parts.elements.append(
            MassElement(
                "trailer.frame.end", (part(_END_BEAM).mass_g + 2 * pin_g) / 1000.0, s_mm / 1000.0, stud_m, 9 * stud_m
            )
        )
        parts.add(_END_BEAM)
        parts.add(_PIN, 2)
    return front_hole, rear_hole


def _add_kingpin_plate(parts: _TrailerParts) -> None:
    """The kingpin plate under the rails at the kingpin, four pins, the kingpin holder (an H-shaped
    beam on two long pins) and the kingpin: one mass element at the kingpin."""
    stud_m = STUD_MM / 1000.0
    plate_g = (
        part(_KINGPIN_PLATE).mass_g + part(_KINGPIN).mass_g + 4 * part(_PIN).mass_g
        + part(_KINGPIN_HOLDER).mass_g + 2 * part(_HOLDER_PIN).mass_g
    )
    parts.elements.append(MassElement("trailer.kingpin", plate_g / 1000.0, 0.0, 7 * stud_m, 5 * stud_m, stud_m))
    parts.add(_KINGPIN_PLATE)
    parts.add(_KINGPIN)
    parts.add(_PIN, 4)
    parts.add(_KINGPIN_HOLDER)
    parts.add(_HOLDER_PIN, 2)


def _add_axles(parts: _TrailerParts, axle_spec: ModuleSpec, snapped: tuple[float, ...]) -> None:
    """A rigid axle module per trailer axle, hung from the rails on two beams with four pins."""
    stud_m = STUD_MM / 1000.0
    bl, bw, bh = (v / 1000.0 for v in axle_spec.box_mm)
    hanger_g = 2 * part(_HANGER).mass_g + 4 * part(_PIN).mass_g
    for j, s_mm in enumerate(snapped):
        parts.elements.append(MassElement(f"trailer.axle{j + 1}", axle_spec.mass_g / 1000.0, s_mm / 1000.0, bl, bw, bh))
        for n, q in axle_spec.parts:
            parts.add(n, q)
        parts.elements.append(
            MassElement(f"trailer.hangers{j + 1}", hanger_g / 1000.0, s_mm / 1000.0, stud_m, 2 * FRAME_RAIL_OFFSET_MM / 1000.0)
        )
        parts.add(_HANGER, 2)
        parts.add(_PIN, 4)


def _trailer_loads(mass_kg: float, d: float, e_m: np.ndarray) -> tuple[float, np.ndarray]:
    """Kingpin load and per-axle loads of the LEGO trailer, N (axle group as one support at its
    centroid, load shared equally); the CoG ``d`` must lie between the kingpin and that centroid."""
    e_bar = float(e_m.mean())
    if not 0.0 < d < e_bar:
        raise InfeasibleBuild(
            f"trailer.axle_offsets_m: the LEGO trailer's CoG {d * 1000.0:.1f} mm behind the kingpin must lie between the "
            f"kingpin and its axle group's centroid at {e_bar * 1000.0:.1f} mm (else the kingpin carries no load)",
            "trailer.axle_offsets_m",
            e_bar,
        )
    w2 = mass_kg * G
    kingpin_n = w2 * (e_bar - d) / e_bar
    per_axle = np.full(e_m.size, (w2 - kingpin_n) / e_m.size)
    return kingpin_n, per_axle


def trailer_designs(lt: LegoSemitrailer) -> tuple[Design, ...]:
    """The LEGO semitrailer as buildable units for the instructions.

    One :class:`~pibrick.core.lego.geometry.Design` for the trailer frame (steps: inner beam layers,
    outer layers with their pins, end beams, kingpin plate with the kingpin holder and the kingpin) with its parts in
    catalogue coordinates about the kingpin (``station_mm`` = the kingpin's LEGO station), and one
    per trailer axle: the rigid axle module's own steps plus a step for its two hanger beams, at
    ``station_mm`` = kingpin + ``e_j``. Positions are approximate placements, like the catalogue's.

    Raises
    ------
    InvalidParameter
        The designs' parts differ from ``lt.parts`` (field ``trailer``; cannot happen for a
        semitrailer from :func:`lego_semitrailer`).
    """
    y_rail = -TRAILER_FRAME_LIFT_MM  # catalogue frame: y down; the rails' layers meet here
    beam_part = dict(FRAME_BEAMS)
    parts: list[PlacedPart] = []

    def add(number: str, x: float, y: float, z: float, orient: str, step: int, target: list[PlacedPart]) -> None:
        target.append(PlacedPart(number, x + 0.0, y, z + 0.0, orient, part(number).default_colour, step))

    for side, layer, holes, first, last in lt.frame_beams:
        sign = -1.0 if side == "left" else 1.0  # catalogue z: right positive
        dy = STUD_MM / 2 if layer == "inner" else -STUD_MM / 2  # the inner layer below, the outer on top
        add(beam_part[holes], 0.5 * (first + last), y_rail + dy, sign * FRAME_RAIL_OFFSET_MM, "along",
            1 if layer == "inner" else 2, parts)
    front_hole, rear_hole = lt.frame_front_mm + STUD_MM / 2, lt.frame_rear_mm - STUD_MM / 2
    j0, j1 = round(front_hole / STUD_MM), round(rear_hole / STUD_MM)
    for j in range(lt.frame_holes):
        if j % 2 == 0 and j0 + j not in {j0, j1, *_PLATE_PIN_HOLES}:
            for sign in (-1.0, 1.0):
                add(_PIN, front_hole + j * STUD_MM, y_rail, sign * FRAME_RAIL_OFFSET_MM, "up", 2, parts)
    for x in (front_hole, rear_hole):
        add(_END_BEAM, x, y_rail + 1.5 * STUD_MM, 0.0, "identity", 3, parts)
        for z in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM):
            add(_PIN, x, y_rail + STUD_MM, z, "up", 3, parts)
    add(_KINGPIN_PLATE, 0.0, y_rail + 1.5 * STUD_MM, 0.0, "identity", 4, parts)
    # the plate's face holes are at +/-2 studs along the chassis only; its long sides have side
    # holes along the chassis at the centre line and 2 studs either side of it. The H-shaped beam
    # stands in the opening ("up": its cross bar's holes vertical, its side bars upright 2 studs
    # either side of the centre line, their holes along the chassis): its cross bar under the
    # plate (its middle hole from 2 to 3 studs below the rails' middle), its side bars' top holes
    # level with the plate's side holes, a long pin from each of two opposite side holes through
    # the 1-stud gap into a side bar; its bottom 0.4 mm above the fifth wheel's beams
    add(_KINGPIN_HOLDER, 0.0, y_rail + 2.5 * STUD_MM, 0.0, "up", 4, parts)
    for sign in (-1.0, 1.0):
        add(_HOLDER_PIN, sign * STUD_MM, y_rail + 1.5 * STUD_MM, sign * 2 * STUD_MM, "identity", 4, parts)
    # the kingpin's friction pin end up in the holder's middle hole, its axle end down onto the socket
    add(_KINGPIN, 0.0, y_rail + 3 * STUD_MM, 0.0, "roll90", 4, parts)
    for j in _PLATE_PIN_HOLES:
        for z in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM):
            add(_PIN, j * STUD_MM, y_rail + STUD_MM, z, "up", 4, parts)
    titles = (
        "Inner beam layer of both trailer rails",
        "Outer beam layer of both trailer rails, joints staggered, pinned to the inner layer at every second hole",
        "End beams (9 holes) across under the front and the rear ends of the trailer rails, a pin up into each rail",
        "Kingpin plate (5 x 7 open frame) under the rails, pinned into them; an H-shaped beam in its opening on two long "
        "pins; the kingpin (axle pin) up into the H's middle hole, down onto the socket",
    )

    def steps_of(items: list[PlacedPart], names: tuple[str, ...], first: int = 1) -> tuple[BuildStep, ...]:
        out = []
        for k, title in enumerate(names, first):
            counts: dict[str, int] = {}
            for p in items:
                if p.step == k:
                    counts[p.part] = counts.get(p.part, 0) + 1
            out.append(BuildStep(k, title, tuple(sorted(counts.items()))))
        return tuple(out)

    designs = [
        Design("trailer_frame", "Semitrailer frame and kingpin", "trailer_frame", lt.kingpin_station_mm,
               steps_of(parts, titles), tuple(parts))
    ]
    spec = module_spec(ModuleKind.TAG_AXLE, steered=False)
    for j, e in enumerate(lt.axle_offsets_mm, start=1):
        axle_parts = list(module_parts(spec))
        n = len(spec.steps) + 1
        for sign in (-1.0, 1.0):
            # upright (its length, LDraw z, vertical; holes lateral) from the carrier's top (8 mm) up
            # to the rails' underside (y_rail + 8 mm), a pin across through each end hole (3 holes
            # from its middle)
            hanger_y = 0.5 * (STUD_MM + y_rail + STUD_MM)
            add(_HANGER, 0.0, hanger_y, sign * FRAME_RAIL_OFFSET_MM, "z_up", n, axle_parts)
            for y in (hanger_y - 3 * STUD_MM, hanger_y + 3 * STUD_MM):
                add(_PIN, 0.0, y, sign * FRAME_RAIL_OFFSET_MM, "across", n, axle_parts)
        counts: dict[str, int] = {}
        for p in axle_parts:
            if p.step == n:
                counts[p.part] = counts.get(p.part, 0) + 1
        steps = tuple(spec.steps) + (
            BuildStep(n, "Two upright 7-hole hanger beams from the axle carrier up to the trailer rails' underside, a "
                      "pin across through each end hole", tuple(sorted(counts.items()))),
        )
        designs.append(
            Design(f"trailer_axle{j}", f"Semitrailer axle {j} ({e:g} mm behind the kingpin)", "trailer_axle",
                   lt.kingpin_station_mm + e, steps, tuple(axle_parts))
        )
    total: dict[str, int] = {}
    for d in designs:
        for p in d.parts:
            total[p.part] = total.get(p.part, 0) + 1
    if tuple(sorted(total.items())) != lt.parts:
        raise InvalidParameter(
            f"trailer: the trailer designs place {sorted(total.items())} but the LEGO semitrailer lists {list(lt.parts)}",
            "trailer",
        )
    return tuple(designs)


def lego_combination(build: LegoBuild, trailer: LegoSemitrailer) -> Combination:
    """The LEGO tractor of ``build`` with its axle stiffnesses re-estimated under the kingpin load
    (module docstring) coupled to the LEGO semitrailer."""
    v = build.vehicle
    s_h = trailer.kingpin_station_mm / 1000.0
    w1 = v.mass_kg * G
    fk = trailer.kingpin_load_n
    s_comb = (w1 * v.cog_station_m + fk * s_h) / (w1 + fk)
    try:
        loads = static_axle_loads((w1 + fk) / G, s_comb, v.stations_m)
    except PibrickError as err:
        raise InfeasibleBuild(
            f"modules: with the LEGO kingpin load of {fk:.2f} N at the fifth wheel ({trailer.kingpin_station_mm:g} mm) "
            f"the LEGO tractor's axles cannot carry the load: {err.message}",
            "modules",
        ) from None
    stiff = axle_cornering_stiffness(loads, LEGO_TYRE, LEGO_TYRES_PER_AXLE)
    tractor = Vehicle.from_arrays(
        v.name, v.mass_kg, v.yaw_inertia_kgm2, v.cog_station_m, v.stations_m, stiff, v.steer_ratios, v.roll,
        [a.relaxation_length_m for a in v.axles],
    )
    return Combination(tractor, s_h, trailer.semitrailer)


