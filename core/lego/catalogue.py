"""LEGO part catalogue and module specifications (packaged data under ``core/data``).

Two JSON files, read once with :mod:`importlib.resources` and cached as frozen objects:

* ``parts.json``: the parts the modules use: part number, LDraw file, name, mass, envelope,
  default LDraw colour and where the mass comes from (``mass_source``: ``"weighed"``,
  ``"published"`` or ``"estimate"``; **every mass in this release is an estimate**, stated in the
  part's ``mass_note`` as the volume and density, or the component breakdown, assumed).
* ``modules.json``: one entry per :class:`~pibrick.core.config.configuration.ModuleKind` and variant
  (``rigid`` / ``steered`` for tag and pusher axles): parts with their positions relative to the
  module origin, numbered build steps, electrical devices, footprint along the chassis, width and
  the box used for mass properties (docs/physics.md section 11).

Module frame (positions in ``modules.json``): x along the chassis, positive rearward (the same
sense as a station, docs/physics.md section 1; the model's long axis is LDraw x); y the LDraw
vertical (negative is up); z lateral, positive to the right (right-handed with x rearward and y
down). 1 stud = 20 LDU = 8 mm (LDraw). A placement's position is the centre of the part's
envelope; its orientation maps the part's own LDraw axes (``ldraw_axes`` in ``parts.json``: a
beam's length runs along its z, an axle's along its x, a wheel turns about its z) to the module
frame, so a beam along the chassis is ``along`` and an axle across it ``across``.

Nothing here is mutable: the loaders are :func:`functools.lru_cache`'d and return tuples,
frozen dataclasses and read-only mappings.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from types import MappingProxyType
from typing import Any

from pibrick.core.config.configuration import ModuleKind
from pibrick.core.errors import InvalidParameter

__all__ = [
    "ABS_DENSITY_G_PER_CM3",
    "FRAME_BEAMS",
    "LEGO_WHEEL_DIAMETER_MM",
    "MASS_SOURCES",
    "STUD_MM",
    "TYRE_PART",
    "WEIGHT_ELEMENTS_PER_TRAY",
    "WEIGHT_PART",
    "WHEEL_PART",
    "BuildStep",
    "DeviceSpec",
    "ModuleSpec",
    "Part",
    "PartPlacement",
    "ballast_elements",
    "module_spec",
    "module_specs",
    "orientation",
    "part",
    "parts",
    "validate_catalogue",
    "weight_element_count",
]

#: Technic grid pitch (hole spacing of a beam), mm: 1 stud = 20 LDU = 8 mm (LDraw).
STUD_MM = 8.0

#: Density of ABS used for every ``"estimate"`` mass of a plastic part, g/cm^3.
ABS_DENSITY_G_PER_CM3 = 1.05

#: Default wheel rim and tyre: wheel 56145 with tyre 44309.
WHEEL_PART = "56145"
TYRE_PART = "44309"

#: Outer diameter of the default LEGO tyre 44309, mm. Source: the LDraw part 44309.dat ("Tyre 22/ 30
#: x 30 ZR"), 108 LDU across its x and y (its rotation axis is z) = 43.2 mm; tests check it
#: against the library.
LEGO_WHEEL_DIAMETER_MM = 43.2

#: Straight thick Technic beams available for the frame: (holes, part number).
#: A beam of n holes is ``8 n`` mm long overall, ``8 (n - 1)`` mm between its end holes.
FRAME_BEAMS: tuple[tuple[int, str], ...] = (
    (3, "32523"),
    (5, "32316"),
    (7, "32524"),
    (9, "40490"),
    (11, "32525"),
    (13, "41239"),
    (15, "32278"),
)

#: The LEGO weight element used as ballast (``parts.json``: Brick 2 x 4 x 2 with Weight, 50 g estimated).
WEIGHT_PART = "73843"
#: Most weight elements one ballast tray (5 x 7 open frame, 56 x 40 mm) holds: two 2 x 4 bricks
#: side by side (32 mm of its 40 mm width), two layers high (a choice of this module).
WEIGHT_ELEMENTS_PER_TRAY = 4

MASS_SOURCES = ("weighed", "published", "estimate")
_PORTS = ("output", "input", "none")


# ------------------------------------------------------------------------------------------------
# data classes
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Part:
    """One catalogue part.

    Attributes
    ----------
    number : str
        Part number (LEGO design number, or the vendor's name for third-party hardware).
    ldraw_file : str
        LDraw file name (``"32524.dat"``); for parts without an official LDraw file
        (``ldraw_official`` False) the name of the placeholder subfile the LDraw writer supplies.
    name : str
    category : str
    mass_g : float
        Mass, g (> 0).
    mass_source : str
        ``"weighed"``, ``"published"`` or ``"estimate"``.
    mass_note : str
        How the mass was obtained (citation, or the volume/density assumed).
    bbox_mm : (float, float, float)
        Envelope in the part's own LDraw axes (x, y, z), mm, nominal on the 8 mm grid.
    default_colour : int
        LDraw colour code.
    lego : bool
        False for third-party hardware (Actuonix, Mindsensors).
    ldraw_official : bool
    name_check : str
        Where the number/name were checked (or that they were not).
    bbox_centre_ldu : (float, float, float)
        Centre of the envelope in the part's own LDraw frame, LDU (an official part's origin is its
        author's choice, not always the middle of its triangles); (0, 0, 0) for the others.
    ldraw_axes : mapping of str to str
        Role (``"length"``, ``"holes"``, ``"rotation"``, ...) to the axis (``"x"``, ``"-y"``, ...) of
        the part's own LDraw frame it runs along; empty when not stated.
    """

    number: str
    ldraw_file: str
    name: str
    category: str
    mass_g: float
    mass_source: str
    mass_note: str
    bbox_mm: tuple[float, float, float]
    default_colour: int
    lego: bool
    ldraw_official: bool
    name_check: str
    bbox_centre_ldu: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ldraw_axes: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, slots=True)
class PartPlacement:
    """One part placed in a module, in the module frame (module docstring), mm.

    The position is the centre of the part's envelope (``bbox_mm`` about ``bbox_centre_ldu``) in
    the module frame; the LDraw writer turns it into the part's origin. ``axle`` is 0 or 1 for the
    parts of a tandem that sit relative to the front or rear axle of the pair; None: relative to
    the module origin. ``orient`` names an entry of :func:`orientation`. ``colour`` None: the
    part's default colour. ``rail`` True: a pin that goes into a frame rail's hole (the frame
    leaves that hole free of its own pins). ``group`` names parts placed together at a place
    chosen per build (``"motor"``: a drive axle's or a tandem's motor, moved along the rails to where nothing
    else sits above them, :func:`~pibrick.core.lego.build.drive_motor_offset_mm`).
    """

    part: str
    x_mm: float
    y_mm: float
    z_mm: float
    orient: str = "identity"
    axle: int | None = None
    colour: int | None = None
    rail: bool = False
    group: str | None = None


@dataclass(frozen=True, slots=True)
class BuildStep:
    """A numbered build step: the parts it adds, as (part number, quantity) sorted by number."""

    number: int
    title: str
    parts: tuple[tuple[str, int], ...]


@dataclass(frozen=True, slots=True)
class DeviceSpec:
    """An electrical device of a module.

    ``role`` names it within the module (``"drive_motor"``); ``kind`` is one of
    ``large_motor``, ``medium_motor``, ``linear_actuator``, ``gyro_sensor``, ``ps2_receiver``,
    ``ev3_brick``; ``port`` is the EV3 port type it needs: ``"output"``, ``"input"`` or
    ``"none"``.
    """

    role: str
    kind: str
    part: str
    port: str


@dataclass(frozen=True, slots=True)
class ModuleSpec:
    """The LEGO design of one module kind (and variant).

    Attributes
    ----------
    kind : ModuleKind
    variant : str
        ``"steered"``, ``"rigid"`` or ``"default"``.
    name, description : str
    placements : tuple of PartPlacement
    steps : tuple of BuildStep
        Together they add every placed part exactly once (checked by :func:`validate_catalogue`).
    devices : tuple of DeviceSpec
    footprint_mm : float
        Length along the chassis one axle of the module (or the module) occupies, mm; a multiple
        of 8 mm. For axles: tyre diameter 43.2 mm plus clearance -> 48 mm. A tandem occupies its
        LEGO spread plus this footprint.
    width_mm, height_mm : float
    box_mm : (float, float, float)
        Length, width, height of the solid box used for mass properties (docs/physics.md section 11).
    steered : bool
    axles : int
        Axles the module carries (0, 1 or 2).
    nominal_spread_mm : float or None
        Tandem only: spread the positions in ``placements`` were drawn for.
    mass_g : float
        Sum of the part masses, g (computed from ``parts.json``).
    """

    kind: ModuleKind
    variant: str
    name: str
    description: str
    placements: tuple[PartPlacement, ...]
    steps: tuple[BuildStep, ...]
    devices: tuple[DeviceSpec, ...]
    footprint_mm: float
    width_mm: float
    height_mm: float
    box_mm: tuple[float, float, float]
    steered: bool
    axles: int
    nominal_spread_mm: float | None
    mass_g: float

    @property
    def parts(self) -> tuple[tuple[str, int], ...]:
        """(part number, quantity) of every part in the module, sorted by part number."""
        return _count(p.part for p in self.placements)


# ------------------------------------------------------------------------------------------------
# loading
# ------------------------------------------------------------------------------------------------
def _count(numbers) -> tuple[tuple[str, int], ...]:
    counts: dict[str, int] = {}
    for n in numbers:
        counts[n] = counts.get(n, 0) + 1
    return tuple(sorted(counts.items()))


def _read_json(name: str) -> Any:
    text = resources.files("pibrick.core.data").joinpath(name).read_text(encoding="utf-8")
    return json.loads(text)


@lru_cache(maxsize=1)
def _parts_data() -> Any:
    return _read_json("parts.json")


@lru_cache(maxsize=1)
def _modules_data() -> Any:
    return _read_json("modules.json")


def _part_from(d: Mapping[str, Any]) -> Part:
    return Part(
        number=str(d["number"]),
        ldraw_file=str(d["ldraw_file"]),
        name=str(d["name"]),
        category=str(d["category"]),
        mass_g=float(d["mass_g"]),
        mass_source=str(d["mass_source"]),
        mass_note=str(d["mass_note"]),
        bbox_mm=tuple(float(v) for v in d["bbox_mm"]),  # type: ignore[arg-type]
        default_colour=int(d["default_colour"]),
        lego=bool(d["lego"]),
        ldraw_official=bool(d["ldraw_official"]),
        name_check=str(d["name_check"]),
        bbox_centre_ldu=tuple(float(v) for v in d.get("bbox_centre_ldu", (0.0, 0.0, 0.0))),  # type: ignore[arg-type]
        ldraw_axes=MappingProxyType({str(k): str(v) for k, v in d.get("ldraw_axes", {}).items()}),
    )


@lru_cache(maxsize=1)
def _part_map() -> Mapping[str, Part]:
    return MappingProxyType({p.number: p for p in (_part_from(d) for d in _parts_data()["parts"])})


def _spec_from(d: Mapping[str, Any], part_map: Mapping[str, Part]) -> ModuleSpec:
    placements = tuple(
        PartPlacement(
            part=str(p["part"]),
            x_mm=float(p["x_mm"]),
            y_mm=float(p["y_mm"]),
            z_mm=float(p["z_mm"]),
            orient=str(p.get("orient", "identity")),
            axle=None if p.get("axle") is None else int(p["axle"]),
            colour=None if p.get("colour") is None else int(p["colour"]),
            rail=bool(p.get("rail", False)),
            group=None if p.get("group") is None else str(p["group"]),
        )
        for p in d["placements"]
    )
    steps = tuple(
        BuildStep(
            number=int(s["number"]),
            title=str(s["title"]),
            parts=tuple(sorted((str(q["part"]), int(q["quantity"])) for q in s["parts"])),
        )
        for s in d["steps"]
    )
    devices = tuple(DeviceSpec(str(v["role"]), str(v["kind"]), str(v["part"]), str(v["port"])) for v in d["devices"])
    mass = math.fsum(part_map[p.part].mass_g for p in placements if p.part in part_map)
    spread = d.get("nominal_spread_mm")
    return ModuleSpec(
        kind=ModuleKind(d["kind"]),
        variant=str(d["variant"]),
        name=str(d["name"]),
        description=str(d["description"]),
        placements=placements,
        steps=steps,
        devices=devices,
        footprint_mm=float(d["footprint_mm"]),
        width_mm=float(d["width_mm"]),
        height_mm=float(d["height_mm"]),
        box_mm=tuple(float(v) for v in d["box_mm"]),  # type: ignore[arg-type]
        steered=bool(d["steered"]),
        axles=int(d["axles"]),
        nominal_spread_mm=None if spread is None else float(spread),
        mass_g=mass,
    )


@lru_cache(maxsize=1)
def _spec_map() -> Mapping[tuple[ModuleKind, str], ModuleSpec]:
    pm = _part_map()
    specs = (_spec_from(d, pm) for d in _modules_data()["modules"])
    return MappingProxyType({(s.kind, s.variant): s for s in specs})


@lru_cache(maxsize=1)
def _orientations() -> Mapping[str, tuple[float, ...]]:
    return MappingProxyType({k: tuple(float(x) for x in v) for k, v in _modules_data()["orientations"].items()})


# ------------------------------------------------------------------------------------------------
# public access
# ------------------------------------------------------------------------------------------------
def parts() -> tuple[Part, ...]:
    """Every catalogue part, sorted by part number."""
    return tuple(sorted(_part_map().values(), key=lambda p: p.number))


def part(number: str) -> Part:
    """The part with this number; :class:`InvalidParameter` (field ``part``) if unknown."""
    try:
        return _part_map()[str(number)]
    except KeyError:
        raise InvalidParameter(f"part {number!r} is not in the catalogue ({len(_part_map())} parts)", "part") from None


def weight_element_count(ballast_g: float) -> int | None:
    """How many :data:`WEIGHT_PART` elements make ``ballast_g`` (None unless a whole number of
    them, 1 to :data:`WEIGHT_ELEMENTS_PER_TRAY`, does to within 1e-6 g)."""
    unit = part(WEIGHT_PART).mass_g
    n = round(float(ballast_g) / unit)
    if 1 <= n <= WEIGHT_ELEMENTS_PER_TRAY and abs(n * unit - float(ballast_g)) <= 1e-6:
        return int(n)
    return None


def ballast_elements(ballast_g: float) -> tuple[int, float]:
    """Split one ballast tray's ``ballast_g`` into weight elements and loose ballast.

    Returns ``(n, loose_g)``: ``n`` :data:`WEIGHT_PART` elements, as many whole ones as
    ``ballast_g`` holds (to within 1e-6 g) up to :data:`WEIGHT_ELEMENTS_PER_TRAY`, and the rest
    ``loose_g = ballast_g - n m_element`` as loose ballast (e.g. steel nuts; 0 when below 1e-6 g).
    For a whole number of elements that fits (:func:`weight_element_count`) ``loose_g`` is 0; the
    bill of materials, the LDraw model and the instructions all use this split (a choice of this
    module: LEGO elements for as much of the mass as they can carry, nuts for the remainder).
    """
    g = float(ballast_g)
    if not math.isfinite(g) or g < 0:
        raise InvalidParameter(f"ballast_g must be a finite mass of at least 0 g, got {ballast_g!r}", "ballast_g", 0.0)
    unit = part(WEIGHT_PART).mass_g
    n = min(WEIGHT_ELEMENTS_PER_TRAY, math.floor((g + 1e-6) / unit))
    loose = g - n * unit
    return n, (loose if loose > 1e-6 else 0.0)


def module_specs() -> tuple[ModuleSpec, ...]:
    """Every module specification, sorted by kind and variant."""
    return tuple(v for _, v in sorted(_spec_map().items(), key=lambda kv: (kv[0][0].value, kv[0][1])))


def module_spec(kind: ModuleKind | str, steered: bool | None = None) -> ModuleSpec:
    """The LEGO design of a module kind.

    Parameters
    ----------
    kind : ModuleKind or str
    steered : bool or None
        Tag and pusher axles come as ``rigid`` and ``steered`` variants; None or False selects the
        rigid one. The steer axle is always steered; other kinds have one design and a steered
        variant of them is an error (there is no steered drive axle in the catalogue).

    Raises
    ------
    InvalidParameter
        Unknown kind (field ``kind``) or a variant that does not exist (field ``steer_ratio``).
    """
    try:
        k = ModuleKind(kind)
    except ValueError:
        kinds = ", ".join(m.value for m in ModuleKind)
        raise InvalidParameter(f"kind {kind!r} is not one of: {kinds}", "kind") from None
    specs = _spec_map()
    if k == ModuleKind.STEER_AXLE:
        return specs[(k, "steered")]
    if (k, "rigid") in specs or (k, "steered") in specs:
        variant = "steered" if steered else "rigid"
        if (k, variant) not in specs:
            raise InvalidParameter(f"the catalogue has no {variant} {k.value} module", "steer_ratio")
        return specs[(k, variant)]
    if steered:
        raise InvalidParameter(f"the catalogue has no steered {k.value} module", "steer_ratio")
    return specs[(k, "default")]


def orientation(name: str) -> tuple[float, ...]:
    """Rotation matrix (LDraw ``a b c d e f g h i``, row-major) of a placement orientation name."""
    try:
        return _orientations()[name]
    except KeyError:
        raise InvalidParameter(f"orientation {name!r} is not one of: {', '.join(sorted(_orientations()))}", "orient") from None


def validate_catalogue(parts_data: Any = None, modules_data: Any = None) -> tuple[str, ...]:
    """Consistency problems of the catalogue data (empty when it is sound).

    Checks: unique part numbers; positive finite masses; a known ``mass_source``; an estimate or
    a citation in every ``mass_note``; LDraw file names ending in ``.dat``; a positive envelope;
    every module kind present (tag/pusher in both variants); every placed part and every device
    part in the catalogue; steps numbered 1..n whose part counts add up exactly to the placed
    parts; device ports known; footprints positive multiples of 8 mm; known orientations; tandem
    placements tagged with axle 0 or 1 only.

    Parameters
    ----------
    parts_data, modules_data : parsed JSON or None
        None: the packaged files.
    """
    pd = _parts_data() if parts_data is None else parts_data
    md = _modules_data() if modules_data is None else modules_data
    problems: list[str] = []
    numbers: set[str] = set()
    for i, p in enumerate(pd["parts"]):
        n = str(p.get("number"))
        if n in numbers:
            problems.append(f"parts[{i}] {n}: duplicate part number")
        numbers.add(n)
        m = p.get("mass_g")
        if not isinstance(m, (int, float)) or not math.isfinite(m) or m <= 0:
            problems.append(f"parts[{i}] {n}: mass_g must be a positive number, got {m!r}")
        if p.get("mass_source") not in MASS_SOURCES:
            problems.append(f"parts[{i}] {n}: mass_source {p.get('mass_source')!r} is not one of {MASS_SOURCES}")
        note = str(p.get("mass_note", ""))
        if p.get("mass_source") == "estimate" and not note.startswith("estimate"):
            problems.append(f"parts[{i}] {n}: an estimated mass needs a mass_note starting 'estimate'")
        if not note:
            problems.append(f"parts[{i}] {n}: mass_note is empty")
        if not str(p.get("ldraw_file", "")).endswith(".dat"):
            problems.append(f"parts[{i}] {n}: ldraw_file must end in .dat")
        bbox = p.get("bbox_mm", ())
        if len(bbox) != 3 or any(not (isinstance(v, (int, float)) and v > 0) for v in bbox):
            problems.append(f"parts[{i}] {n}: bbox_mm must be three positive lengths")
    orients = set(md.get("orientations", {}))
    present: set[tuple[str, str]] = set()
    for j, mod in enumerate(md["modules"]):
        tag = f"modules[{j}] {mod.get('kind')}/{mod.get('variant')}"
        present.add((str(mod.get("kind")), str(mod.get("variant"))))
        placed = _count(str(p["part"]) for p in mod["placements"])
        for n, _ in placed:
            if n not in numbers:
                problems.append(f"{tag}: placed part {n} is not in the catalogue")
        stepped: dict[str, int] = {}
        for k, s in enumerate(mod["steps"], 1):
            if s.get("number") != k:
                problems.append(f"{tag}: step {k} is numbered {s.get('number')}")
            if not s.get("parts"):
                problems.append(f"{tag}: step {k} adds no parts")
            for q in s.get("parts", ()):
                stepped[str(q["part"])] = stepped.get(str(q["part"]), 0) + int(q["quantity"])
        if tuple(sorted(stepped.items())) != placed:
            problems.append(f"{tag}: steps add {sorted(stepped.items())} but the module places {list(placed)}")
        for v in mod["devices"]:
            if str(v["part"]) not in numbers:
                problems.append(f"{tag}: device part {v['part']} is not in the catalogue")
            if v.get("port") not in _PORTS:
                problems.append(f"{tag}: device {v.get('role')} port {v.get('port')!r} is not one of {_PORTS}")
            if str(v["part"]) not in dict(placed):
                problems.append(f"{tag}: device part {v['part']} is not placed in the module")
        fp = mod.get("footprint_mm")
        if not isinstance(fp, (int, float)) or fp <= 0 or fp % STUD_MM:
            problems.append(f"{tag}: footprint_mm must be a positive multiple of 8 mm, got {fp!r}")
        for p in mod["placements"]:
            if p.get("orient", "identity") not in orients:
                problems.append(f"{tag}: placement of {p['part']} has unknown orientation {p.get('orient')!r}")
            if p.get("axle") not in (None, 0, 1) or (p.get("axle") is not None and mod.get("axles") != 2):
                problems.append(f"{tag}: placement of {p['part']} has axle tag {p.get('axle')!r}")
    for k in ModuleKind:
        variants = {v for kk, v in present if kk == k.value}
        if not variants:
            problems.append(f"module kind {k.value} has no entry")
        if k in (ModuleKind.TAG_AXLE, ModuleKind.PUSHER_AXLE) and variants != {"rigid", "steered"}:
            problems.append(f"module kind {k.value} needs rigid and steered variants, has {sorted(variants)}")
    return tuple(problems)
