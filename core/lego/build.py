"""From a configuration to the LEGO build and both vehicles.

* :func:`default_length_scale`: full-size / LEGO wheel diameter, rounded to a standard ratio.
* :func:`check_layout`: modules on the LEGO model must not overlap and must stay on the chassis.
* :func:`full_size_vehicle`: the full-size single-track :class:`~pibrick.core.models.vehicle.Vehicle`,
  with every estimate named in an assumptions list.
* :func:`lego_build`: snapped stations, frame, bill of materials, mass properties (docs/physics.md
  section 11), the scale-model vehicle, the devices it needs and feasibility checks with numbers.

Rules chosen here (docs/physics.md leaves them open)
----------------------------------------------------
Length scale
    ``k_l`` = full-size wheel diameter / LEGO tyre diameter (43.2 mm, tyre 44309), rounded to the
    nearest ratio of :data:`STANDARD_SCALES` in the logarithmic sense (nearest ``|ln k - ln r|``:
    a ratio is "near" by its relative, not absolute, difference). A 1.075 m 315/80 R22.5 tyre gives
    24.88 -> 1:25.
Snapping
    Every LEGO station is ``1000 s / k_l`` mm snapped to the nearest multiple of 8 mm (the Technic
    grid, :data:`~pibrick.core.lego.catalogue.STUD_MM`); ties round half to even (:func:`round`). The
    error ``snapped - exact`` is at most 4 mm. The two axles of a tandem are snapped one by one
    (both then sit on holes); the tandem's station is their midpoint.
Layout (:func:`check_layout`)
    An axle module occupies ``[first axle - f/2, last axle + f/2]`` along the chassis (``f`` its
    footprint, 48 mm for every axle: tyre 43.2 mm plus clearance). Two axle modules may touch but
    not overlap, i.e. neighbouring axles of different modules must be at least
    ``(f_a + f_b) / 2`` apart; a tandem's own LEGO spread must be at least one footprint. The deck
    modules (EV3 brick, battery box, fifth wheel) sit above the axles and must not overlap one
    another; ballast may go anywhere. Every module's extent must lie within the scaled chassis,
    ``1000 truck.chassis_front_station_m / k_l`` to ``1000 truck.chassis_rear_station_m / k_l`` mm.
Frame
    Two side rails (centre lines 24 mm either side of the centre line), each of two layers of
    straight thick beams (:data:`~pibrick.core.lego.catalogue.FRAME_BEAMS`) lying flat along the
    chassis (holes vertical), the outer layer stacked on the inner one, butt joined within a layer,
    with the joints of the outer layer staggered against the inner layer's. A rail has one hole per
    8 mm from the hole nearest the scaled chassis front to the hole nearest its rear (the beams'
    ends lie 4 mm beyond those holes); each layer is the fewest beams that add up to that many
    holes (one hole more if no sum fits). Friction pins 2780 join the layers, upright through both,
    at every second hole except the holes a module's pin goes into (``rail`` placements of
    ``modules.json``: axle carriers from below, deck modules from above) and the end holes; a
    9-hole beam across under each end of the rails is pinned into their end holes (two pins).
Drive motor
    A drive axle's EV3 large motor, and a tandem's one motor for both its axles, lies across the
    chassis on its side on top of the rails, a long pin into each rail beside it, its middle on a
    rail hole at the place nearest its axle (a tandem's: its pair centre) where no EV3 brick,
    battery box or fifth wheel stands (:func:`drive_motor_place_mm`); it drives the axle(s)
    through a shaft along the chassis (shaft and gears are not in the BOM). Where those modules cover the rails from around
    the axle to the frame's rear end (a tractor's EV3 brick and fifth wheel over its drive axle,
    the ``tractor-semitrailer`` preset), the rails are lengthened at the rear by the fewest holes
    that give the motor a place behind the rearmost of them (:func:`_motor_extension_holes`): the
    LEGO frame then reaches beyond the scaled chassis (6 holes more on that preset: 48 mm, 1.2 m
    full-size; it ends at 252 mm for a chassis ending at 200 mm), and its extra beams and pins count
    in the mass properties.
Mass properties
    Each module is a solid box (its ``box_mm``) at its LEGO station (a drive axle's or a
    tandem's motor included, wherever it sits), each frame beam a box along its rail, pins point masses,
    multiplexers point masses at the EV3 brick:
    :func:`~pibrick.core.estimation.mass.mass_properties` (docs/physics.md section 11). Part masses are
    estimates (``parts.json``).
Scale-model tyres
    ``C_i = c_alpha F_z,i`` with the LEGO coefficient
    :data:`~pibrick.core.estimation.tyres.DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD` (5.0 /rad, an
    estimate, see :mod:`pibrick.core.estimation`) and the model's static axle loads.

Every function is pure and deterministic.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pibrick.core._checks import MAX_POINTS
from pibrick.core.config.configuration import Configuration, Module, ModuleKind, Truck
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.errors import InfeasibleBuild, InvalidParameter, PibrickError
from pibrick.core.estimation.mass import (
    MassElement,
    MassProperties,
    _box_mass_properties,
    mass_properties,
    static_axle_loads,
)
from pibrick.core.estimation.tyres import (
    DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD,
    LEGO_TYRE,
    LEGO_TYRES_PER_AXLE,
    axle_cornering_stiffness,
)
from pibrick.core.lego.catalogue import (
    FRAME_BEAMS,
    LEGO_WHEEL_DIAMETER_MM,
    STUD_MM,
    WEIGHT_PART,
    ModuleSpec,
    ballast_elements,
    module_spec,
    module_specs,
    part,
)
from pibrick.core.models.steering_axle import (
    DEFAULT_LEGO_GEOMETRY,
    from_iso_steer_rad,
    reachable_range,
)
from pibrick.core.models.vehicle import Axle, Vehicle
from pibrick.core.similarity.analysis import AnalysisPair, prepare_pair

__all__ = [
    "COG_MISMATCH_LIMIT",
    "EV3_INPUT_PORTS",
    "EV3_LARGE_MOTOR_MAX_RPM",
    "EV3_LARGE_MOTOR_RUNNING_RPM",
    "EV3_OUTPUT_PORTS",
    "FRAME_LAYER_Y_MM",
    "FRAME_PIN_PART",
    "FRAME_RAIL_OFFSET_MM",
    "MOTOR_MUX_CHANNELS",
    "SENSOR_MUX_CHANNELS",
    "STANDARD_SCALES",
    "BomLine",
    "DeviceNeed",
    "Feasibility",
    "Frame",
    "FrameBeam",
    "LegoBuild",
    "LegoLayout",
    "MassBreakdown",
    "PlacedModule",
    "PortDemand",
    "check_layout",
    "default_length_scale",
    "drive_motor_offset_mm",
    "drive_motor_place_mm",
    "lego_build",
    "lego_build_findings",
    "lego_build_layout",
    "mass_breakdown",
    "port_demand",
    "snap_mm",
]

#: Length scales the default is rounded to (1:10 ... 1:50), common model-making ratios.
STANDARD_SCALES: tuple[float, ...] = (10, 12, 14, 16, 18, 20, 22, 24, 25, 28, 30, 32, 35, 40, 45, 50)

#: EV3 large motor speed under load, rpm: 160 to 170 rpm (LEGO spec relayed by TU Dresden
#: robolab). The lower end is the "ok" limit of the drive-speed check.
EV3_LARGE_MOTOR_RUNNING_RPM = 160.0
#: EV3 large motor maximum speed, rpm: measured 175 rpm, also ev3dev's figure.
#: Above it the check is an error; between 160 and 175 rpm a warning (no margin left).
EV3_LARGE_MOTOR_MAX_RPM = 175.0
#: EV3 ports: outputs A-D, inputs 1-4 (LEGO).
EV3_OUTPUT_PORTS = ("A", "B", "C", "D")
EV3_INPUT_PORTS = ("1", "2", "3", "4")
#: Mindsensors NXTMMX: 2 motors per input port, external battery (Mindsensors).
MOTOR_MUX_CHANNELS = 2
#: Mindsensors EV3SensorMux: 3 EV3 sensors per input port (Mindsensors).
SENSOR_MUX_CHANNELS = 3
#: Largest accepted difference of the CoG placement ``s_cg / l`` between the LEGO model and the
#: full-size truck before a warning suggests moving ballast (a choice of this module).
COG_MISMATCH_LIMIT = 0.05
#: Lateral offset of the frame rails' centre lines from the chassis centre line, mm (a choice:
#: 3 studs, rails 6 studs apart, so the axle carriers' holes (every 8 mm) meet them; both beam
#: layers of a rail at this offset, stacked: the inner layer at y 0..8 mm, the outer on top at -8..0).
FRAME_RAIL_OFFSET_MM = 24.0
#: Vertical centre of a rail's inner and outer beam layer, mm (catalogue frame, y down).
FRAME_LAYER_Y_MM = {"inner": 4.0, "outer": -4.0}

_DECK_KINDS = frozenset({ModuleKind.EV3_BRICK, ModuleKind.BATTERY, ModuleKind.FIFTH_WHEEL})
_END_BEAM = "40490"  # 9-hole beam closing each frame end
_END_BEAM_PINS = 2  # pins of an end beam, one up into each rail's end hole
_PIN = "2780"
#: The frame's pin (public for the optimiser's fast model of the frame pins a ballast tray displaces).
FRAME_PIN_PART = _PIN
_BALLAST_PART = "ballast"
_MUX_PARTS = {"motor_mux": "NXTMMX", "sensor_mux": "EV3SensorMux"}
_CABLE = "11146"
_EPS_MM = 1e-9


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class PlacedModule:
    """One module on the LEGO model.

    Attributes
    ----------
    index : int
        Position in ``config.modules``.
    id : str
    kind : ModuleKind
    spec : ModuleSpec
    full_station_m : float
        Full-size station, m (tandem: centre).
    exact_station_mm : float
        ``1000 full_station_m / k_l``, mm.
    station_mm : float
        Snapped LEGO station, mm (tandem: midpoint of its snapped axles).
    snap_error_mm : float
        ``station_mm - exact_station_mm``.
    axle_stations_mm, axle_exact_mm : tuple of float
        Snapped and exact LEGO stations of the module's axles (empty for non-axle modules).
    extent_mm : (float, float)
        Front and rear end of the module's footprint along the chassis, mm.
    mass_g : float
        Parts plus ballast, g.
    """

    index: int
    id: str
    kind: ModuleKind
    spec: ModuleSpec
    full_station_m: float
    exact_station_mm: float
    station_mm: float
    snap_error_mm: float
    axle_stations_mm: tuple[float, ...]
    axle_exact_mm: tuple[float, ...]
    extent_mm: tuple[float, float]
    mass_g: float

    @property
    def label(self) -> str:
        return f"modules[{self.index}] ({self.id}, {self.kind.value})"


@dataclass(frozen=True, slots=True)
class FrameBeam:
    """One beam of a frame rail: ``first_hole_mm`` / ``last_hole_mm`` are LEGO stations of its end
    holes; ``lateral_mm`` positive to the right and ``y_mm`` its centre height, y down (module
    frame of :mod:`pibrick.core.lego.catalogue`)."""

    rail: str
    layer: str
    part: str
    holes: int
    first_hole_mm: float
    last_hole_mm: float
    lateral_mm: float
    y_mm: float = 0.0

    @property
    def centre_mm(self) -> float:
        return 0.5 * (self.first_hole_mm + self.last_hole_mm)


@dataclass(frozen=True, slots=True)
class Frame:
    """The chassis frame: two rails of two staggered beam layers, end beams and pins.

    ``target_front_mm`` / ``target_rear_mm`` are the scaled chassis ends; ``front_mm`` /
    ``rear_mm`` the built frame's ends (4 mm beyond its end holes).
    """

    target_front_mm: float
    target_rear_mm: float
    front_mm: float
    rear_mm: float
    holes: int
    beams: tuple[FrameBeam, ...]
    parts: tuple[tuple[str, int], ...]
    pin_stations_mm: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class BomLine:
    """One line of the bill of materials. ``part`` ``"ballast"`` is the loose ballast (steel nuts) of
    the ballast trays, the mass their weight elements (``73843``, a part line) do not make up
    (:func:`~pibrick.core.lego.catalogue.ballast_elements`)."""

    part: str
    name: str
    quantity: int
    unit_mass_g: float
    mass_g: float
    mass_source: str


@dataclass(frozen=True, slots=True)
class DeviceNeed:
    """A device the build needs an EV3 port for (``port``: ``"output"``, ``"input"``, ``"none"``).

    ``id`` is ``"<module id>.<role>"``; multiplexers are listed with the EV3 brick's module.
    """

    id: str
    module_id: str
    role: str
    kind: str
    part: str
    port: str


@dataclass(frozen=True, slots=True)
class PortDemand:
    """Ports the devices need, and the multiplexers that make them fit.

    ``motors``: devices on output ports (motors and linear actuators); ``ev3_sensors``: EV3 UART
    sensors (gyro), which an EV3SensorMux can carry; ``i2c_devices``: I2C devices on input ports
    (PS2 interface). ``inputs_used`` counts the input ports after multiplexing (direct sensors,
    I2C devices and every multiplexer); ``fits`` says whether that is at most 4.
    """

    motors: int
    ev3_sensors: int
    i2c_devices: int
    motor_multiplexers: int
    sensor_multiplexers: int
    outputs_used: int
    inputs_used: int
    fits: bool


@dataclass(frozen=True, slots=True)
class Feasibility:
    """One feasibility check: ``level`` ``"ok"``, ``"warning"`` or ``"error"``; ``value`` and
    ``limit`` are the compared numbers (units in the message)."""

    level: str
    code: str
    message: str
    value: float | None = None
    limit: float | None = None


@dataclass(frozen=True, slots=True)
class LegoBuild:
    """The LEGO build of a configuration.

    Attributes
    ----------
    length_scale : float
        ``k_l`` used (full / LEGO).
    length_scale_source : str
        ``"configuration"`` or ``"default"`` (:func:`default_length_scale`).
    modules : tuple of PlacedModule
        In configuration order.
    frame : Frame
    bom : tuple of BomLine
        Sorted by part number (ballast weight elements ``73843`` included); the loose-ballast line,
        if any, last.
    mass_kg, cog_station_m, yaw_inertia_kgm2 : float
        Of the whole model (docs/physics.md section 11); station in m from its first axle.
    axle_loads_n : tuple of float
        Static axle loads of the model, N.
    cornering_coefficient_per_rad : float
    cornering_stiffness_n_per_rad : tuple of float
        ``C_i`` of the model's axles, N/rad.
    vehicle : Vehicle
        The scale-model single-track vehicle (stations in m from its first axle, snapped).
    devices : tuple of DeviceNeed
    ports : PortDemand
    scale_model_speed_mps : float
        Speed of the model for ``config.test_speed_mps`` used by the drive-speed check.
    feasibility : tuple of Feasibility
    assumptions : tuple of str
    """

    length_scale: float
    length_scale_source: str
    modules: tuple[PlacedModule, ...]
    frame: Frame
    bom: tuple[BomLine, ...]
    mass_kg: float
    cog_station_m: float
    yaw_inertia_kgm2: float
    axle_loads_n: tuple[float, ...]
    cornering_coefficient_per_rad: float
    cornering_stiffness_n_per_rad: tuple[float, ...]
    vehicle: Vehicle
    devices: tuple[DeviceNeed, ...]
    ports: PortDemand
    scale_model_speed_mps: float
    feasibility: tuple[Feasibility, ...]
    assumptions: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when no feasibility check is an error."""
        return not any(f.level == "error" for f in self.feasibility)

    @property
    def bom_mass_g(self) -> float:
        return math.fsum(line.mass_g for line in self.bom)

    def check(self, code: str) -> Feasibility:
        """The feasibility entry with this code (the first, if several)."""
        for f in self.feasibility:
            if f.code == code:
                return f
        raise InvalidParameter(f"no feasibility check {code!r}", "code")


# ------------------------------------------------------------------------------------------------
# scale and snapping
# ------------------------------------------------------------------------------------------------
def default_length_scale(truck: Truck) -> float:
    """Default LEGO length scale of a truck: ``D_full / D_LEGO`` rounded to a standard ratio.

    ``D_LEGO`` = 43.2 mm (tyre 44309, :data:`~pibrick.core.lego.catalogue.LEGO_WHEEL_DIAMETER_MM`); the
    ratio is rounded to the nearest of :data:`STANDARD_SCALES` by ``|ln k - ln r|`` (module
    docstring). 1.075 m / 43.2 mm = 24.88 -> 25.
    """
    if not isinstance(truck, Truck):
        raise InvalidParameter("truck must be a Truck", "truck")
    raw = truck.wheel_diameter_m * 1000.0 / LEGO_WHEEL_DIAMETER_MM
    return float(min(STANDARD_SCALES, key=lambda r: (abs(math.log(raw / r)), r)))


def snap_mm(value_mm: float) -> float:
    """Nearest multiple of the 8 mm Technic grid (ties to even multiples)."""
    return float(round(value_mm / STUD_MM) * STUD_MM)


def _scale_of(config: Configuration) -> tuple[float, str]:
    if config.length_scale is not None:
        return float(config.length_scale), "configuration"
    return default_length_scale(config.truck), "default"


@lru_cache(maxsize=1)
def _module_parts_table() -> dict[tuple[ModuleKind, str], tuple[ModuleSpec, tuple[tuple[str, int], ...]]]:
    """``(spec, spec.parts)`` of every catalogue module by (kind, variant): the packaged catalogue
    is constant (and loaded once, :mod:`.catalogue`), so its part counts are counted once."""
    return {(s.kind, s.variant): (s, s.parts) for s in module_specs()}


def _module_parts(spec: ModuleSpec) -> tuple[tuple[str, int], ...]:
    """``spec.parts``: from the table for the catalogue's own spec objects, counted otherwise."""
    entry = _module_parts_table().get((spec.kind, spec.variant))
    if entry is not None and entry[0] is spec:
        return entry[1]
    return spec.parts


def _spec_for(i: int, m: Module) -> ModuleSpec:
    steered = m.steer_ratio != 0.0
    try:
        return module_spec(m.kind, steered=steered)
    except InvalidParameter:
        raise InfeasibleBuild(
            f"modules[{i}] ({m.id}, {m.kind.value}): the catalogue has no steered {m.kind.value} module; "
            f"set steer_ratio to 0 (got {m.steer_ratio:g})",
            f"modules[{i}].steer_ratio",
            0.0,
        ) from None


def _place(config: Configuration, k: float) -> tuple[PlacedModule, ...]:
    out = []
    for i, m in enumerate(config.modules):
        spec = _spec_for(i, m)
        exact = m.station_m * 1000.0 / k
        axles_exact = tuple(s * 1000.0 / k for s in m.axle_stations_m())
        axles = tuple(snap_mm(s) for s in axles_exact)
        if axles:
            station = 0.5 * (axles[0] + axles[-1])
            extent = (axles[0] - spec.footprint_mm / 2, axles[-1] + spec.footprint_mm / 2)
        else:
            station = snap_mm(exact)
            extent = (station - spec.footprint_mm / 2, station + spec.footprint_mm / 2)
        mass = spec.mass_g + (m.ballast_g if m.kind == ModuleKind.BALLAST else 0.0)
        out.append(
            PlacedModule(i, m.id, m.kind, spec, m.station_m, exact, station, station - exact, axles, axles_exact, extent, mass)
        )
    return tuple(out)


_TRAILER_NOTE = (
    "this build (BOM, mass, axle loads, scale-model vehicle) is the tractor alone: the LEGO semitrailer is designed "
    "behind the fifth wheel by the combination analysis (its parts listed apart in the instructions, its own "
    "submodel in the LDraw model) and the articulated combination is analysed there"
)
_LOOSE_BALLAST_NAME = "Loose ballast (e.g. steel nuts), fixed in the ballast tray"


def _add_ballast(config: Configuration, placed: tuple[PlacedModule, ...], counts: dict[str, int]) -> float:
    """Add every ballast tray's weight elements (:func:`~pibrick.core.lego.catalogue.ballast_elements`)
    to the part ``counts``; return the trays' loose ballast in all, g (the BOM's ``"ballast"`` line)."""
    loose = []
    for p in placed:
        if p.kind == ModuleKind.BALLAST:
            n, g = ballast_elements(config.modules[p.index].ballast_g)
            if n:
                counts[WEIGHT_PART] = counts.get(WEIGHT_PART, 0) + n
            loose.append(g)
    return math.fsum(loose)


def _m_of(mm: float, k: float) -> str:
    return f"{mm * k / 1000.0:.2f} m"


def _check_layout(config: Configuration, k: float, placed: tuple[PlacedModule, ...]) -> None:
    t = config.truck
    front = t.chassis_front_station_m * 1000.0 / k
    rear = t.chassis_rear_station_m * 1000.0 / k
    sc = f"1:{k:g}"
    for p in placed:
        if p.kind == ModuleKind.TANDEM_DRIVE:
            spread = p.axle_stations_mm[1] - p.axle_stations_mm[0]
            if spread < p.spec.footprint_mm - _EPS_MM:
                m = config.modules[p.index]
                raise InfeasibleBuild(
                    f"{p.label}: tandem_spread_m {m.tandem_spread_m:.2f} m puts the axles {spread:.1f} mm apart on the "
                    f"{sc} model, less than the {p.spec.footprint_mm:.0f} mm ({_m_of(p.spec.footprint_mm, k)} full-size) "
                    f"their wheels need",
                    f"modules[{p.index}].tandem_spread_m",
                    p.spec.footprint_mm * k / 1000.0,
                )
    for p in placed:
        lo, hi = p.extent_mm
        where = f"{p.label} at {p.full_station_m:.2f} m ({p.station_mm:.1f} mm on the {sc} model)"
        if hi > rear + _EPS_MM:
            raise InfeasibleBuild(
                f"{where} lies beyond the chassis rear end at {t.chassis_rear_station_m:.2f} m: its "
                f"{p.spec.footprint_mm:.0f} mm footprint reaches {hi:.1f} mm ({_m_of(hi, k)}), the chassis ends at "
                f"{rear:.1f} mm",
                f"modules[{p.index}].station_m",
                t.chassis_rear_station_m,
            )
        if lo < front - _EPS_MM:
            raise InfeasibleBuild(
                f"{where} lies beyond the chassis front end at {t.chassis_front_station_m:.2f} m: its "
                f"{p.spec.footprint_mm:.0f} mm footprint reaches {lo:.1f} mm ({_m_of(lo, k)}), the chassis starts at "
                f"{front:.1f} mm",
                f"modules[{p.index}].station_m",
                t.chassis_front_station_m,
            )
    for group in (
        [p for p in placed if p.axle_stations_mm],
        [p for p in placed if p.kind in _DECK_KINDS],
    ):
        group = sorted(group, key=lambda p: (p.extent_mm[0], p.index))
        for a, b in itertools.pairwise(group):
            if b.extent_mm[0] < a.extent_mm[1] - _EPS_MM:
                if b.axle_stations_mm:
                    gap = b.axle_stations_mm[0] - a.axle_stations_mm[-1]
                    what = "axles"
                else:
                    gap = b.station_mm - a.station_mm
                    what = "centres"
                need = 0.5 * (a.spec.footprint_mm + b.spec.footprint_mm)
                raise InfeasibleBuild(
                    f"{b.label} at {b.full_station_m:.2f} m lies too close to {a.label} at {a.full_station_m:.2f} m: on "
                    f"the {sc} model their {what} are {gap:.1f} mm apart ({_m_of(gap, k)} full-size), their footprints "
                    f"need at least {need:.1f} mm ({_m_of(need, k)} full-size)",
                    f"modules[{b.index}].station_m",
                    a.full_station_m + need * k / 1000.0,
                )


def check_layout(config: Configuration) -> None:
    """Check that the modules fit on the LEGO model (rules in the module docstring).

    Raises
    ------
    InfeasibleBuild
        (an :class:`InvalidParameter`) naming ``modules[i].station_m`` (or
        ``modules[i].tandem_spread_m`` / ``.steer_ratio``), with the numbers in mm on the model
        and in m full-size, e.g. "modules[2] (tag, tag_axle) at 5.20 m (208.0 mm on the 1:25 model)
        lies beyond the chassis rear end at 4.80 m: ...".
    """
    k, _ = _scale_of(config)
    _check_layout(config, k, _place(config, k))


# ------------------------------------------------------------------------------------------------
# frame
# ------------------------------------------------------------------------------------------------
#: Beam lengths (holes) of :data:`FRAME_BEAMS`, longest first (the order the decomposition tries them).
_BEAM_LENGTHS: tuple[int, ...] = tuple(sorted((n for n, _ in FRAME_BEAMS), reverse=True))


#: Largest hole count for which :func:`_decompose_unconstrained` uses its closed form (the tests
#: compare it with the dynamic programme for every count up to here; a rail of 600 holes is a
#: 4.8 m model chassis, a 48 m truck at 1:10). Beyond it, and for other beam lengths, the programme runs.
_CLOSED_FORM_MAX_HOLES = 600


def _decompose_unconstrained(holes: int) -> tuple[int, ...] | None:
    """:func:`_decompose` with no forbidden joint, in closed form for the odd lengths 3..15.

    ``k`` beams of odd length in ``[3, 15]`` add up to exactly the counts ``h = k (mod 2)`` with
    ``3k <= h <= 15k`` (start from ``k`` threes and lengthen one beam by 2 at a time), so the
    fewest beams is the least such ``k``; the longest possible shortest beam is the largest odd
    ``m <= h/k``; the rest ``h - k m`` (even) goes to the last beams, each up to 15 holes, which
    is the order the dynamic programme's tie-break (longest last beam first) produces.
    """
    if holes > _CLOSED_FORM_MAX_HOLES or _BEAM_LENGTHS != (15, 13, 11, 9, 7, 5, 3):
        return _decompose(holes, frozenset())
    if holes == 0:
        return ()
    if holes < 3 or holes == 4:
        return None
    k = -(-holes // 15)
    if (k - holes) % 2:
        k += 1
    m = holes // k
    if m % 2 == 0:
        m -= 1
    seq = [m] * k
    rest = holes - m * k
    i = k - 1
    while rest > 0:
        add = min(15 - m, rest)
        seq[i] += add
        rest -= add
        i -= 1
    return tuple(seq)


def _decompose(holes: int, forbidden: frozenset[int]) -> tuple[int, ...] | None:
    """Fewest beam lengths adding up to ``holes`` (among those, the one whose shortest beam is
    longest) with no joint (cumulative hole count) in ``forbidden``; None if impossible.

    Dynamic programme over the hole count: ``count[p]`` beams and ``shortest[p]`` shortest beam
    of the best sequence ending at joint ``p``, with a back pointer ``last[p]`` to its last beam
    (O(holes x beam lengths) integer work; the sequence is rebuilt once at the end). Ties keep
    the first candidate in the order of :data:`_BEAM_LENGTHS`, exactly as the straightforward
    version over tuples (tests/core/reference_implementations.py) does.
    """
    if holes < 0:
        return None
    big = holes + 1_000_000  # larger than any beam length: the "shortest beam" of the empty sequence
    count = [-1] * (holes + 1)  # -1: no sequence ends there
    shortest = [0] * (holes + 1)
    last = [0] * (holes + 1)
    count[0] = 0
    shortest[0] = big
    for pos in range(1, holes + 1):
        if pos != holes and pos in forbidden:
            continue
        best_c = -1
        best_s = 0
        best_n = 0
        for n in _BEAM_LENGTHS:
            prev = pos - n
            if prev < 0:
                continue
            pc = count[prev]
            if pc < 0:
                continue
            c = pc + 1
            sm = shortest[prev]
            if n < sm:  # noqa: PLR1730  (faster than min() in this inner loop)
                sm = n
            # fewest beams; among those, the shortest beam as long as possible
            if best_c < 0 or c < best_c or (c == best_c and sm > best_s):
                best_c, best_s, best_n = c, sm, n
        if best_c >= 0:
            count[pos], shortest[pos], last[pos] = best_c, best_s, best_n
    if count[holes] < 0:
        return None
    seq = []
    pos = holes
    while pos > 0:
        n = last[pos]
        seq.append(n)
        pos -= n
    return tuple(reversed(seq))


#: Half the length along the chassis of a drive axle's motor group, mm: the EV3 large motor across
#: the chassis on its side is 55.2 mm wide, its long pins (6.4 mm across) stand 32 mm either side of
#: its middle, so the group reaches 35.2 mm; 36 mm keeps the pins clear of a neighbouring deck module.
_MOTOR_HALF_MM = 36.0
#: Modules whose footprint the drive motor keeps clear of. Ballast trays are not among them: the
#: similarity optimiser places trays with a fast model in which a tray adds its mass and takes
#: its rail holes but moves nothing else, so a tray may stand over a motor (a known gap of the
#: LDraw model of optimised configurations).
_DECK_ABOVE = frozenset({ModuleKind.EV3_BRICK, ModuleKind.BATTERY, ModuleKind.FIFTH_WHEEL})
#: Modules with a motor group on the rails: a drive axle's motor and a tandem's (one for both axles).
_MOTOR_MODULES = frozenset({ModuleKind.DRIVE_AXLE, ModuleKind.TANDEM_DRIVE})


def drive_motor_offset_mm(
    placed: tuple[PlacedModule, ...], pm: PlacedModule, rail_holes: tuple[int, int] | None = None
) -> float:
    """:func:`drive_motor_place_mm`, 0 when no place is free (the motor then sits over its axle)."""
    at = drive_motor_place_mm(placed, pm, rail_holes)
    return 0.0 if at is None else at


def drive_motor_place_mm(
    placed: tuple[PlacedModule, ...], pm: PlacedModule, rail_holes: tuple[int, int] | None = None
) -> float | None:
    """Where a drive axle's or a tandem's motor group (``group`` ``"motor"`` placements) sits along
    the chassis relative to the module's station (a drive axle's axle, a tandem's pair centre), mm:
    the motor's middle on a rail hole (8 mm grid), the one nearest that station (ties: rearward),
    whose group (:data:`_MOTOR_HALF_MM` each side) clears every module of :data:`_DECK_ABOVE` (EV3
    brick, battery box, fifth wheel: their footprints; the motor, 40 mm tall, fits under a
    semitrailer's frame, :data:`~pibrick.core.lego.semitrailer.TRAILER_FRAME_LIFT_MM`), and whose
    long pins do not meet another module's pin in a rail hole (the axle carriers pin up into the
    rails from below; ballast trays apart, see :data:`_DECK_ABOVE`), nor the end holes (the end
    beams' pins), nor leave the rails
    (``rail_holes``: the first and the last hole, station / 8 mm; the search runs over the whole
    rail. None: the rails are not checked and the search stays within 160 mm of the station). None
    when no place clears them (:func:`lego_build` lengthens the frame so that one does,
    :func:`_motor_extension_holes`). Other modules: 0. A tandem's pair centre lies half a hole off
    the grid when its axles are an odd number of holes apart: its motor's offset is then 4 mm off
    a multiple of 8 mm."""
    if pm.kind not in _MOTOR_MODULES:
        return 0.0
    blocked = [p.extent_mm for p in placed if p.kind in _DECK_ABOVE and p.index != pm.index]
    pin_holes = [round(pl.x_mm / STUD_MM) for pl in pm.spec.placements if pl.rail and pl.group == "motor"]
    hole_near = round(pm.station_mm / STUD_MM)
    # rail holes other pins go into: every module's own pins (the motor's apart), but a ballast
    # tray's: the optimiser's fast model of the trays moves no motor (a tray may stand over one)
    taken = set()
    for p in placed:
        if p.kind == ModuleKind.BALLAST:
            continue
        for pl in p.spec.placements:
            if pl.rail and pl.group is None:
                base = p.station_mm if pl.axle is None else p.axle_stations_mm[pl.axle]
                taken.add(round((base + pl.x_mm) / STUD_MM))
    if rail_holes is None:
        cs = range(hole_near - 20, hole_near + 21)
    else:
        cs = range(rail_holes[0] - min(pin_holes), rail_holes[1] - max(pin_holes) + 1)
    for c in sorted(cs, key=lambda c: (abs(c * STUD_MM - pm.station_mm), -c)):
        holes = [c + h for h in pin_holes]
        if any(j in taken for j in holes):
            continue
        if rail_holes is not None and any(not rail_holes[0] < j < rail_holes[1] for j in holes):
            continue
        lo = c * STUD_MM - _MOTOR_HALF_MM
        hi = c * STUD_MM + _MOTOR_HALF_MM
        if all(hi <= a or lo >= b for a, b in blocked):
            return c * STUD_MM - pm.station_mm
    return None


def _motor_extension_holes(placed: tuple[PlacedModule, ...], rail_holes: tuple[int, int]) -> int:
    """Holes to add at the rear of rails from ``rail_holes`` (first, last) so that every drive
    axle's motor finds a place on them (:func:`drive_motor_place_mm`): 0 when each one does on the
    rails as they are; else the fewest that make one. Where the deck modules cover the rails over
    and around a drive axle up to the frame's rear end (a tractor's EV3 brick and fifth wheel), the
    motor then sits on the rails' lengthened rear end, behind the rearmost deck module, and drives
    its axle through a shaft along the chassis (not in the BOM, like its gears)."""
    drives = [p for p in placed if p.kind in _MOTOR_MODULES]
    first, last = rail_holes
    # the motor's group just behind the rearmost deck module, its pins clear of the end hole: enough
    ends = [p.extent_mm[1] for p in placed if p.kind in _DECK_ABOVE]
    reach = max([last, *(math.ceil((e + 2 * _MOTOR_HALF_MM) / STUD_MM) + 4 for e in ends)])
    for extra in range(reach - last + 1):
        if all(drive_motor_place_mm(placed, p, (first, last + extra)) is not None for p in drives):
            return extra
    return 0  # pragma: no cover - the rails reaching past every deck module leave a place


def _rail_pin_holes(placed: tuple[PlacedModule, ...], rail_holes: tuple[int, int] | None = None) -> frozenset[int]:
    """Rail holes (station / 8 mm) that modules' pins go into (``rail`` placements)."""
    out: set[int] = set()
    for p in placed:
        motor = drive_motor_offset_mm(placed, p, rail_holes)
        for pl in p.spec.placements:
            if pl.rail:
                base = p.station_mm if pl.axle is None else p.axle_stations_mm[pl.axle]
                shift = motor if pl.group == "motor" else 0.0
                out.add(round((base + pl.x_mm + shift) / STUD_MM))
    return frozenset(out)


def _layers(holes: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Beam lengths of a rail's inner and outer layer for ``holes`` holes (module docstring, Frame):
    the inner layer the fewest beams (one hole more if no sum fits), the outer layer's joints
    staggered against it."""
    inner = _decompose_unconstrained(holes)
    if inner is None:
        holes += 1
        inner = _decompose_unconstrained(holes)
    assert inner is not None  # every count >= 5 and 3 itself is a sum of odd lengths 3..15
    joints = frozenset(itertools.accumulate(inner[:-1]))
    outer = _decompose(holes, joints) or _decompose(holes + 1, joints) or inner
    return inner, outer


def _frame(config: Configuration, k: float, placed: tuple[PlacedModule, ...] = ()) -> Frame:
    t = config.truck
    target_front = t.chassis_front_station_m * 1000.0 / k
    target_rear = t.chassis_rear_station_m * 1000.0 / k
    j0 = round(target_front / STUD_MM)
    j1 = round(target_rear / STUD_MM)
    holes = max(j1 - j0 + 1, 3)
    inner, outer = _layers(holes)
    holes = sum(inner)
    # a drive motor the deck modules leave no place on the rails gets one on their lengthened rear end
    extra = _motor_extension_holes(placed, (j0, j0 + max(sum(inner), sum(outer)) - 1))
    if extra:
        holes = max(sum(inner), sum(outer)) + extra
        inner, outer = _layers(holes)
        holes = sum(inner)
    beam_part = dict(FRAME_BEAMS)
    beams: list[FrameBeam] = []
    for side, sign in (("left", -1.0), ("right", 1.0)):
        for layer, seq in (("inner", inner), ("outer", outer)):
            start = j0
            for n in seq:
                beams.append(
                    FrameBeam(
                        side, layer, beam_part[n], n, start * STUD_MM, (start + n - 1) * STUD_MM, sign * FRAME_RAIL_OFFSET_MM,
                        FRAME_LAYER_Y_MM[layer],
                    )
                )
                start += n
    last_j = j0 + max(sum(inner), sum(outer)) - 1
    last_hole = last_j * STUD_MM
    taken = _rail_pin_holes(placed, (j0, last_j)) | {j0, last_j}
    pin_stations = tuple(float(j * STUD_MM) for j in range(j0, j0 + holes, 2) if j not in taken)
    n_pins = 2 * len(pin_stations) + 2 * _END_BEAM_PINS
    counts: dict[str, int] = {}
    for b in beams:
        counts[b.part] = counts.get(b.part, 0) + 1
    counts[_END_BEAM] = counts.get(_END_BEAM, 0) + 2
    counts[_PIN] = counts.get(_PIN, 0) + n_pins
    return Frame(
        target_front_mm=target_front,
        target_rear_mm=target_rear,
        front_mm=j0 * STUD_MM - STUD_MM / 2,
        rear_mm=last_hole + STUD_MM / 2,
        holes=holes,
        beams=tuple(beams),
        parts=tuple(sorted(counts.items())),
        pin_stations_mm=pin_stations,
    )


# ------------------------------------------------------------------------------------------------
# devices and ports
# ------------------------------------------------------------------------------------------------
def _devices(placed: tuple[PlacedModule, ...]) -> list[DeviceNeed]:
    return [DeviceNeed(f"{p.id}.{d.role}", p.id, d.role, d.kind, d.part, d.port) for p in placed for d in p.spec.devices]


def port_demand(devices: list[DeviceNeed]) -> PortDemand:
    motors = sum(1 for d in devices if d.port == "output")
    ev3_sensors = sum(1 for d in devices if d.port == "input" and d.kind.endswith("_sensor"))
    i2c = sum(1 for d in devices if d.port == "input" and not d.kind.endswith("_sensor"))
    n_out = len(EV3_OUTPUT_PORTS)
    n_in = len(EV3_INPUT_PORTS)
    motor_mux = 0 if motors <= n_out else math.ceil((motors - n_out) / MOTOR_MUX_CHANNELS)
    options = []
    for sensor_mux in range(math.ceil(ev3_sensors / SENSOR_MUX_CHANNELS) + 1):
        direct = max(0, ev3_sensors - SENSOR_MUX_CHANNELS * sensor_mux)
        options.append((i2c + motor_mux + sensor_mux + direct, sensor_mux))
    fitting = [o for o in options if o[0] <= n_in]
    used, sensor_mux = min(fitting, key=lambda o: o[1]) if fitting else min(options)
    return PortDemand(motors, ev3_sensors, i2c, motor_mux, sensor_mux, min(motors, n_out), used, used <= n_in)


# ------------------------------------------------------------------------------------------------
# steering limit
# ------------------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def _steer_limits_deg() -> tuple[float, float]:
    """Reachable Ackermann range of the default LEGO steering axle, deg, positive = right
    (:func:`~pibrick.core.models.steering_axle.reachable_range` of ``DEFAULT_LEGO_GEOMETRY``)."""
    r = reachable_range(DEFAULT_LEGO_GEOMETRY)
    return (r.min_ackermann_deg, r.max_ackermann_deg)


# ------------------------------------------------------------------------------------------------
# mass properties
# ------------------------------------------------------------------------------------------------
#: One mass element as a plain row: the fields of :class:`~pibrick.core.estimation.mass.MassElement`
#: (name, mass kg, station m, length m, width m, height m, lateral m).
_MassRow = tuple[str, float, float, float, float, float, float]


def _mass_rows(placed: tuple[PlacedModule, ...], frame: Frame, extra_parts: list[tuple[str, float]]) -> list[_MassRow]:
    """The build's mass elements (module docstring, "Mass properties"), stations in m from the
    model's first axle, as rows of :class:`~pibrick.core.estimation.mass.MassElement` fields."""
    rows: list[_MassRow] = []
    for p in placed:
        length, width, height = (v / 1000.0 for v in p.spec.box_mm)
        if p.kind == ModuleKind.TANDEM_DRIVE:
            length = (p.axle_stations_mm[1] - p.axle_stations_mm[0] + p.spec.footprint_mm) / 1000.0
        rows.append((p.id, p.mass_g / 1000.0, p.station_mm / 1000.0, length, width, height, 0.0))
    stud_m = STUD_MM / 1000.0
    for b in frame.beams:
        mass = part(b.part).mass_g / 1000.0
        rows.append((f"frame.{b.rail}.{b.layer}", mass, b.centre_mm / 1000.0, b.holes * STUD_MM / 1000.0, stud_m, stud_m, -b.lateral_mm / 1000.0))
    beam9 = part(_END_BEAM).mass_g / 1000.0
    pin = part(_PIN).mass_g / 1000.0
    for s_mm in (frame.front_mm + STUD_MM / 2, frame.rear_mm - STUD_MM / 2):
        rows.append(("frame.end", beam9 + _END_BEAM_PINS * pin, s_mm / 1000.0, stud_m, 9 * STUD_MM / 1000.0, 0.0, 0.0))
    for s_mm in frame.pin_stations_mm:
        for y in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM):
            rows.append(("frame.pin", pin, s_mm / 1000.0, 0.0, 0.0, 0.0, y / 1000.0))
    for n, s_mm in extra_parts:
        rows.append((n, part(n).mass_g / 1000.0, s_mm / 1000.0, 0.0, 0.0, 0.0, 0.0))
    return rows


def _mass_table(placed: tuple[PlacedModule, ...], frame: Frame, extra_parts: list[tuple[str, float]]) -> np.ndarray:
    """:func:`_mass_rows` without the names as one ``(n, 6)`` float array (mass, station, length,
    width, height, lateral), the same numbers in the same order. The frame pins (most of the
    rows) are laid out with array operations: ``s_mm / 1000.0`` is the same IEEE division in
    numpy as in Python, so every entry equals its row's value exactly."""
    flat: list[float] = []
    for p in placed:
        length, width, height = (v / 1000.0 for v in p.spec.box_mm)
        if p.kind == ModuleKind.TANDEM_DRIVE:
            length = (p.axle_stations_mm[1] - p.axle_stations_mm[0] + p.spec.footprint_mm) / 1000.0
        flat += (p.mass_g / 1000.0, p.station_mm / 1000.0, length, width, height, 0.0)
    stud_m = STUD_MM / 1000.0
    for b in frame.beams:
        flat += (part(b.part).mass_g / 1000.0, b.centre_mm / 1000.0, b.holes * STUD_MM / 1000.0, stud_m, stud_m, -b.lateral_mm / 1000.0)
    beam9 = part(_END_BEAM).mass_g / 1000.0
    pin = part(_PIN).mass_g / 1000.0
    for s_mm in (frame.front_mm + STUD_MM / 2, frame.rear_mm - STUD_MM / 2):
        flat += (beam9 + _END_BEAM_PINS * pin, s_mm / 1000.0, stud_m, 9 * STUD_MM / 1000.0, 0.0, 0.0)
    head = np.array(flat, dtype=float).reshape(-1, 6)
    pins = np.zeros((2 * len(frame.pin_stations_mm), 6))
    pins[:, 0] = pin
    pins[:, 1] = np.repeat(np.array(frame.pin_stations_mm, dtype=float) / 1000.0, 2)
    pins[0::2, 5] = -FRAME_RAIL_OFFSET_MM / 1000.0
    pins[1::2, 5] = FRAME_RAIL_OFFSET_MM / 1000.0
    blocks = [head, pins]
    if extra_parts:
        extra = [(part(n).mass_g / 1000.0, s_mm / 1000.0, 0.0, 0.0, 0.0, 0.0) for n, s_mm in extra_parts]
        blocks.append(np.array(extra, dtype=float))
    return np.concatenate(blocks)


def _mass_properties(
    placed: tuple[PlacedModule, ...], frame: Frame, extra_parts: list[tuple[str, float]]
) -> MassProperties:
    """:func:`~pibrick.core.estimation.mass.mass_properties` of the build's elements (docs/physics.md
    section 11) without building and validating one :class:`~pibrick.core.estimation.mass.MassElement`
    per element.

    The table of :func:`_mass_table` is checked at once (finite numbers, masses > 0, extents
    >= 0); if any entry fails, the elements are built from :func:`_mass_rows` so that the error
    message is the element's own. The arithmetic is that of ``mass_properties`` operation for
    operation (same arrays, same numpy reductions), so the result is the same to the last bit
    (tests/core/test_optimised_paths_equal_references.py compares them).
    """
    table = _mass_table(placed, frame, extra_parts)
    n = table.shape[0]
    ok = 0 < n <= MAX_POINTS and np.isfinite(table).all()
    if not (ok and (table[:, 0] > 0.0).all() and (table[:, 2:5] >= 0.0).all()):
        return mass_properties([MassElement(*r) for r in _mass_rows(placed, frame, extra_parts)])
    # fresh contiguous columns, as mass_properties' own np.array(...) of each field
    return _box_mass_properties(
        table[:, 0].copy(), table[:, 1].copy(), table[:, 5].copy(), table[:, 2].copy(), table[:, 3].copy()
    )


# ------------------------------------------------------------------------------------------------
# the build
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class LegoLayout:
    """The part of a build that depends only on the layout (:class:`_LayoutKey`), not on the
    manoeuvre (test speed, steer angle, test cases, drive gear ratio, trailer)."""

    k: float
    k_source: str
    placed: tuple[PlacedModule, ...]
    frame: Frame
    bom: tuple[BomLine, ...]
    mp: MassProperties
    loads: tuple[float, ...]
    stiff: tuple[float, ...]
    lego: Vehicle
    full: Vehicle
    devices: tuple[DeviceNeed, ...]
    ports: PortDemand
    head_notes: tuple[str, ...]
    tail_notes: tuple[str, ...]
    brick_checks: tuple[Feasibility, ...]
    port_checks: tuple[Feasibility, ...]
    cog_check: Feasibility
    #: the full-size vehicle and the LEGO model prepared for the analysis (its speed ratio u_s/u_f
    #: gives the model speed of every manoeuvre)
    pair: AnalysisPair
    #: parts placed outside the modules and the frame (multiplexers and their cables): (part, station mm)
    extra_parts: tuple[tuple[str, float], ...] = ()


class _LayoutKey:
    """Memo key of :func:`_layout_memo`: the configuration fields the layout part of a build
    reads (name, truck, modules, length scale), compared by value, and the signs of its zeros;
    it carries the configuration so that the memo computes from it (dropped once stored)."""

    __slots__ = ("config", "hash", "key")

    def __init__(self, config: Configuration) -> None:
        t = config.truck
        # 0.0 == -0.0, but the sign of a zero shows in the build's numbers and messages: the
        # signs of the fields that may be zero are part of the key
        signs = [math.copysign(1.0, x) for x in (t.cog_station_m, t.front_overhang_m)]
        for m in config.modules:
            signs += (math.copysign(1.0, m.station_m), math.copysign(1.0, m.steer_ratio), math.copysign(1.0, m.ballast_g))
        if t.roll is not None:
            signs += (math.copysign(1.0, x) for x in (t.roll.sprung_height_m, t.roll.roll_damping_nms_per_rad,
                                                      t.roll.roll_yaw_product_kgm2))
        self.config = config
        self.key = (config.name, t, config.modules, config.length_scale, tuple(signs))
        self.hash = hash(self.key)

    def __hash__(self) -> int:
        return self.hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _LayoutKey) and self.key == other.key


def _layout(config: Configuration) -> LegoLayout:
    """Scale, placement, layout checks, frame, devices and ports, BOM, mass properties, both
    vehicles and the manoeuvre-independent checks of :func:`lego_build`."""
    k, k_source = _scale_of(config)
    placed = _place(config, k)
    _check_layout(config, k, placed)
    frame = _frame(config, k, placed)
    head: list[str] = []
    if k_source == "default":
        raw = config.truck.wheel_diameter_m * 1000.0 / LEGO_WHEEL_DIAMETER_MM
        head.append(
            f"length scale 1:{k:g} by default: full-size wheel {config.truck.wheel_diameter_m:.3f} m / LEGO tyre "
            f"{LEGO_WHEEL_DIAMETER_MM:g} mm (44309) = {raw:.2f}, rounded to the nearest standard ratio"
        )
    head.append(
        "LEGO part masses are estimates (volume x ABS 1.05 g/cm^3, or a component breakdown for the electronics; "
        "the part catalogue states each): weigh the build and correct them"
    )
    devices = _devices(placed)
    ports = port_demand(devices)
    bricks = [p for p in placed if p.kind == ModuleKind.EV3_BRICK]
    host = bricks[0] if bricks else None
    extra_parts: list[tuple[str, float]] = []
    if host is not None:
        for kind, count in (("motor_mux", ports.motor_multiplexers), ("sensor_mux", ports.sensor_multiplexers)):
            for j in range(count):
                devices.append(DeviceNeed(f"{host.id}.{kind}{j + 1}", host.id, f"{kind}{j + 1}", kind, _MUX_PARTS[kind], "input"))
                extra_parts += [(_MUX_PARTS[kind], host.station_mm), (_CABLE, host.station_mm)]
    counts: dict[str, int] = {}
    for p in placed:
        for n, q in _module_parts(p.spec):
            counts[n] = counts.get(n, 0) + q
    for n, q in frame.parts:
        counts[n] = counts.get(n, 0) + q
    for n, _ in extra_parts:
        counts[n] = counts.get(n, 0) + 1
    loose_g = _add_ballast(config, placed, counts)
    bom = []
    for n in sorted(counts):
        pt = part(n)
        bom.append(BomLine(n, pt.name, counts[n], pt.mass_g, pt.mass_g * counts[n], pt.mass_source))
    if loose_g > 0:
        bom.append(BomLine(_BALLAST_PART, _LOOSE_BALLAST_NAME, 1, loose_g, loose_g, "configuration"))
    mp = _mass_properties(placed, frame, extra_parts)
    full, full_notes = full_size_vehicle(config)
    rows = []
    for p in placed:
        m = config.modules[p.index]
        for s in p.axle_stations_mm:
            rows.append((s / 1000.0, m.steer_ratio, p.index))
    rows.sort(key=lambda r: (r[0], r[2]))
    stations = [r[0] for r in rows]
    s_cg = mp.cog_station_m
    if not (stations[0] <= s_cg <= stations[-1]):
        raise InfeasibleBuild(
            f"the LEGO model's CoG at {s_cg * 1000:.1f} mm lies outside its axles ({stations[0] * 1000:.0f} to "
            f"{stations[-1] * 1000:.0f} mm): move the EV3 brick or add ballast between the axles",
            "modules",
            (stations[0], stations[-1]),
        )
    try:
        loads = static_axle_loads(mp.mass_kg, s_cg, stations)
    except PibrickError as e:
        raise InfeasibleBuild(f"the LEGO model cannot stand on its axles: {e.message}", "modules") from None
    stiff = tuple(float(c) for c in axle_cornering_stiffness(loads, LEGO_TYRE, LEGO_TYRES_PER_AXLE))
    sigma = LEGO_TYRE.relaxation_length_m
    lego = Vehicle(
        f"{config.name} (LEGO 1:{k:g})",
        mp.mass_kg,
        mp.yaw_inertia_kgm2,
        s_cg,
        tuple(Axle(s, c, kk, sigma) for (s, kk, _), c in zip(rows, stiff)),
    )
    tail = list(full_notes)
    tail.append(_LEGO_TYRE_NOTE)
    if len(stations) > 2:
        tail.append("LEGO static axle loads from a rigid frame on equal axle springs (statically indeterminate)")
    return LegoLayout(
        k=k,
        k_source=k_source,
        placed=placed,
        frame=frame,
        bom=tuple(bom),
        mp=mp,
        loads=tuple(float(f) for f in loads),
        stiff=stiff,
        lego=lego,
        full=full,
        devices=tuple(devices),
        ports=ports,
        head_notes=tuple(head),
        tail_notes=tuple(tail),
        brick_checks=tuple(_check_brick(bricks)),
        port_checks=tuple(_check_ports(ports, placed)),
        cog_check=_check_cog(full, lego),
        pair=prepare_pair(full, lego),
        extra_parts=tuple(extra_parts),
    )


_LEGO_TYRE_NOTE = (
    f"LEGO axle cornering stiffnesses from the load-dependent tyre law C = n c1 sin(2 atan(F_z/(n c2))) of the "
    f"{LEGO_TYRE.name}, {LEGO_TYRES_PER_AXLE} tyres per axle ({LEGO_TYRE.nominal_coefficient_per_rad:.2g} /rad at "
    f"{LEGO_TYRE.nominal_load_n:g} N a tyre; an estimate: fit it from turning tests); relaxation length "
    f"{LEGO_TYRE.relaxation_length_m * 1000:.0f} mm (estimate)"
)


@lru_cache(maxsize=256)
def _layout_memo(key: _LayoutKey) -> LegoLayout:
    """:func:`_layout` memoised by the layout it depends on (a pure function of immutable,
    validated inputs; errors are raised again on every call, never stored). A sweep over
    speeds and steer angles of one truck builds its frame, BOM and mass properties once.
    The stored key lets go of its configuration (test cases, runs) once the layout is built."""
    config, key.config = key.config, None
    return _layout(config)


def lego_build(config: Configuration, scale_model_speed_mps: float | None = None) -> LegoBuild:
    """The LEGO build of a configuration (rules in the module docstring).

    Parameters
    ----------
    config : Configuration
    scale_model_speed_mps : float or None
        Speed of the model that corresponds to ``config.test_speed_mps`` (the analysis computes
        it). None: the Pi_C-matching speed of docs/physics.md section 9
        (:func:`~pibrick.core.similarity.groups.scale_model_speed`) of the two vehicles built here; it is
        the Froude speed ``u_f sqrt(l_s / l_f)`` when both have the same cornering coefficient and
        load distribution. Other test cases scale with the same speed ratio.

    Returns
    -------
    LegoBuild

    Raises
    ------
    InfeasibleBuild
        The layout does not fit (:func:`check_layout`), or the model's CoG lies outside its axles
        (it could not stand; the message names the CoG and the axles in mm).
    InvalidParameter
        A bad ``scale_model_speed_mps``.

    Notes
    -----
    The layout part (everything but the speed, steer and trailer checks) is memoised by the
    configuration's name, truck, modules and length scale (:func:`_layout_memo`); the result
    equals the build without the memo field for field
    (tests/core/test_optimised_paths_equal_references.py).
    """
    _check_build_args(config, scale_model_speed_mps)
    return _assemble(config, _layout_memo(_LayoutKey(config)), scale_model_speed_mps)


def lego_build_layout(config: Configuration) -> LegoLayout:
    """The part of :func:`lego_build` that depends on the layout only (memoised like there);
    :func:`lego_build_findings` gives the build's findings from it at one manoeuvre. A caller that analyses one truck at many
    manoeuvres (the server's ``POST /analysis``) resolves its layout once.

    Raises
    ------
    InfeasibleBuild, InvalidParameter
        As :func:`lego_build`.
    """
    _check_build_args(config, None)
    return _layout_memo(_LayoutKey(config))


def _check_build_args(config: object, scale_model_speed_mps: float | None) -> None:
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    if scale_model_speed_mps is not None:
        u_given = float(scale_model_speed_mps)
        if not math.isfinite(u_given) or u_given <= 0:
            raise InvalidParameter(
                f"scale_model_speed_mps must be greater than 0 m/s, got {scale_model_speed_mps!r}", "scale_model_speed_mps", 0.0
            )


def _assemble(config: Configuration, lay: LegoLayout, scale_model_speed_mps: float | None) -> LegoBuild:
    """A :class:`LegoBuild` from the layout part and the manoeuvre of ``config`` (the speed, steer
    and trailer checks run here, per call)."""
    speeds = [(config.test_speed_mps, "test_speed_mps")] + [
        (tc.speed_mps, f"test_cases[{i}]") for i, tc in enumerate(config.test_cases)
    ]
    steers = [(config.steer_deg, "steer_deg")] + [(tc.steer_deg, f"test_cases[{i}].steer_deg") for i, tc in enumerate(config.test_cases)]
    u_s, assumptions, checks = _findings(config, lay, speeds, steers, scale_model_speed_mps)
    return LegoBuild(
        length_scale=lay.k,
        length_scale_source=lay.k_source,
        modules=lay.placed,
        frame=lay.frame,
        bom=lay.bom,
        mass_kg=lay.mp.mass_kg,
        cog_station_m=lay.mp.cog_station_m,
        yaw_inertia_kgm2=lay.mp.yaw_inertia_kgm2,
        axle_loads_n=lay.loads,
        cornering_coefficient_per_rad=DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD,
        cornering_stiffness_n_per_rad=lay.stiff,
        vehicle=lay.lego,
        devices=lay.devices,
        ports=lay.ports,
        scale_model_speed_mps=u_s,
        feasibility=checks,
        assumptions=assumptions,
    )


def _findings(
    config: Configuration,
    lay: LegoLayout,
    speeds: list[tuple[float, str]],
    steers: list[tuple[float, str]],
    scale_model_speed_mps: float | None,
) -> tuple[float, tuple[str, ...], tuple[Feasibility, ...]]:
    """The model speed, the assumptions and the feasibility findings of a build at its manoeuvres:
    ``speeds`` and ``steers`` list ``(value, field)`` with the headline manoeuvre first
    (``test_speed_mps``, ``steer_deg``), then the test cases."""
    assumptions = [*lay.head_notes, *lay.tail_notes]
    checks: list[Feasibility] = list(lay.brick_checks)
    u_test = speeds[0][0]
    if scale_model_speed_mps is None:
        # scale_model_speed(lay.full, lay.lego, u) = u * its speed ratio (the pair is checked in _layout)
        u_s = float(u_test) * lay.pair.speed_ratio
        assumptions.append(
            f"scale-model speed {u_s:.3f} m/s for {u_test:.2f} m/s full-size from the Pi_C-matching rule "
            "(least-squares match of the cornering-stiffness groups) on the vehicles built here"
        )
    else:
        u_s = float(scale_model_speed_mps)
    checks.append(_check_speed(speeds, config.drive_gear_ratio, u_s))
    checks += _check_steer(steers, config, lay.placed)
    checks += lay.port_checks
    checks.append(lay.cog_check)
    if config.trailer is not None:
        fw = any(p.kind == ModuleKind.FIFTH_WHEEL for p in lay.placed)
        checks.append(
            Feasibility(
                "warning",
                "trailer",
                _TRAILER_NOTE + ("" if fw else "; the tractor has no fifth_wheel module, so there is no LEGO semitrailer"),
            )
        )
    return u_s, tuple(assumptions), tuple(checks)


def lego_build_findings(
    layout: LegoLayout, config: Configuration, speed_mps: float, steer_deg: float
) -> tuple[tuple[str, ...], tuple[Feasibility, ...]]:
    """``(assumptions, feasibility)`` of ``lego_build(c)`` for ``c`` = ``config`` driven at
    the one manoeuvre ``(speed_mps, steer_deg)`` (its test speed, steer angle and only test case),
    without making ``c`` or the build: the server's ``POST /analysis`` of a Vehicle body. The
    caller has checked the manoeuvre (as :class:`~pibrick.core.config.configuration.TestCase` does);
    ``layout`` is :func:`lego_build_layout` of ``config`` (or of a configuration with the same
    layout); tests/server/test_analysis_fast_path.py compares the notes with the full build's."""
    # the test case repeats the headline manoeuvre, and a repeat never wins over the first entry
    # (max and the worst-margin search keep the first of equals): one entry each
    _, assumptions, checks = _findings(config, layout, [(speed_mps, "test_speed_mps")], [(steer_deg, "steer_deg")], None)
    return assumptions, checks


def _check_brick(bricks: list[PlacedModule]) -> list[Feasibility]:
    if len(bricks) == 1:
        return [Feasibility("ok", "ev3_brick", f"one EV3 brick ({bricks[0].id})", 1.0, 1.0)]
    if not bricks:
        return [Feasibility("error", "ev3_brick", "the build has no ev3_brick module: add one", 0.0, 1.0)]
    ids = ", ".join(p.label for p in bricks)
    return [Feasibility("error", "ev3_brick", f"the build has {len(bricks)} ev3_brick modules ({ids}); one is supported", float(len(bricks)), 1.0)]


def _check_speed(speeds: list[tuple[float, str]], drive_gear_ratio: float, u_s: float) -> Feasibility:
    """The drive-speed check at the fastest of ``speeds`` (the test speed first, whose model speed
    is ``u_s``)."""
    u_f, where = max(speeds, key=lambda s: s[0])
    u_model = u_s * u_f / speeds[0][0]
    wheel_rpm = u_model / (math.pi * LEGO_WHEEL_DIAMETER_MM / 1000.0) * 60.0
    motor_rpm = wheel_rpm * drive_gear_ratio
    if motor_rpm <= EV3_LARGE_MOTOR_RUNNING_RPM:
        level, limit, verdict = "ok", EV3_LARGE_MOTOR_RUNNING_RPM, "within"
    elif motor_rpm <= EV3_LARGE_MOTOR_MAX_RPM:
        level, limit, verdict = "warning", EV3_LARGE_MOTOR_MAX_RPM, "above the loaded speed, at most"
    else:
        level, limit, verdict = "error", EV3_LARGE_MOTOR_MAX_RPM, "beyond"
    msg = (
        f"the fastest manoeuvre ({where}: {u_f:.2f} m/s = {u_f * 3.6:.0f} km/h full-size) needs {u_model:.3f} m/s on the "
        f"model: {wheel_rpm:.0f} rpm at the {LEGO_WHEEL_DIAMETER_MM:g} mm tyre, {motor_rpm:.0f} rpm at the motor with "
        f"drive_gear_ratio {drive_gear_ratio:g}; {verdict} the EV3 large motor's {EV3_LARGE_MOTOR_RUNNING_RPM:.0f}-170 rpm "
        f"under load ({EV3_LARGE_MOTOR_MAX_RPM:.0f} rpm max; LEGO figures relayed by TU Dresden, and ev3dev)"
    )
    if level != "ok":
        need = wheel_rpm / EV3_LARGE_MOTOR_RUNNING_RPM
        msg += f"; a drive_gear_ratio of at most {1.0 / need:.3g} or slower test speeds would fit"
    return Feasibility(level, "drive_speed", msg, motor_rpm, limit)


def _check_steer(
    wanted: list[tuple[float, str]], config: Configuration, placed: tuple[PlacedModule, ...]
) -> list[Feasibility]:
    """The steer-angle check of every steered module at the worst of the ``wanted`` angles."""
    lo, hi = _steer_limits_deg()
    out = []
    for p in placed:
        if not p.spec.steered:
            continue
        k = config.modules[p.index].steer_ratio
        worst = None
        for d, where in wanted:
            module_deg = math.degrees(from_iso_steer_rad(math.radians(k * d)))  # positive = right
            bound = hi if module_deg >= 0 else lo
            margin = abs(module_deg) / abs(bound)
            if worst is None or margin > worst[0]:
                worst = (margin, module_deg, bound, where, d)
        assert worst is not None
        margin, module_deg, bound, where, d = worst
        level = "ok" if margin <= 1.0 else "error"
        side = "right" if module_deg >= 0 else "left"
        out.append(
            Feasibility(
                level,
                "steer_angle",
                f"{p.label}: {where} {d:g} deg x steer ratio {k:g} asks {abs(module_deg):.1f} deg to the {side}; the LEGO "
                f"steering axle (the default LEGO steering linkage, Actuonix L12-EV3-50 stroke) reaches {abs(bound):.1f} deg "
                f"to the {side}",
                abs(module_deg),
                abs(bound),
            )
        )
    return out


def _check_ports(ports: PortDemand, placed: tuple[PlacedModule, ...]) -> list[Feasibility]:
    n_out, n_in = len(EV3_OUTPUT_PORTS), len(EV3_INPUT_PORTS)
    counts = (
        f"{ports.motors} motors/actuators for {n_out} output ports, {ports.ev3_sensors} EV3 sensors and "
        f"{ports.i2c_devices} I2C devices for {n_in} input ports"
    )
    out = []
    if not ports.fits:
        out.append(
            Feasibility(
                "error",
                "ports",
                f"{counts}: even with {ports.motor_multiplexers} NXTMMX motor and {ports.sensor_multiplexers} EV3SensorMux "
                f"sensor multiplexers {ports.inputs_used} input ports are needed",
                float(ports.inputs_used),
                float(n_in),
            )
        )
    elif ports.motor_multiplexers or ports.sensor_multiplexers:
        out.append(
            Feasibility(
                "warning",
                "ports",
                f"{counts}: needs {ports.motor_multiplexers} NXTMMX motor multiplexer(s) ({MOTOR_MUX_CHANNELS} motors each) "
                f"and {ports.sensor_multiplexers} EV3SensorMux ({SENSOR_MUX_CHANNELS} sensors each); "
                f"{ports.inputs_used} of {n_in} input ports used",
                float(ports.motors + ports.ev3_sensors + ports.i2c_devices),
                float(n_out + n_in),
            )
        )
    else:
        out.append(Feasibility("ok", "ports", f"{counts}: fits without multiplexers", float(ports.inputs_used), float(n_in)))
    if ports.motor_multiplexers and not any(p.kind == ModuleKind.BATTERY for p in placed):
        out.append(
            Feasibility(
                "error",
                "motor_mux_power",
                f"{ports.motor_multiplexers} NXTMMX motor multiplexer(s) need an external battery: add a battery module",
                0.0,
                1.0,
            )
        )
    return out


def _check_cog(full: Vehicle, lego: Vehicle) -> Feasibility:
    rf = full.cog_station_m / full.reference_length_m
    rs = lego.cog_station_m / lego.reference_length_m
    diff = rs - rf
    level = "ok" if abs(diff) <= COG_MISMATCH_LIMIT else "warning"
    msg = (
        f"CoG placement s_cg/l: LEGO model {rs:.3f} ({lego.cog_station_m * 1000:.1f} mm of {lego.reference_length_m * 1000:.0f} mm), "
        f"full-size {rf:.3f} ({full.cog_station_m:.2f} m of {full.reference_length_m:.2f} m)"
    )
    if level != "ok":
        msg += "; move the EV3 brick or ballast " + ("rearward" if diff < 0 else "forward") + " to match the Pi_x groups"
    return Feasibility(level, "cog_placement", msg, abs(diff), COG_MISMATCH_LIMIT)


# ------------------------------------------------------------------------------------------------
# the mass breakdown by catalogue part (the uncertainty spread samples the part masses)
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class MassBreakdown:
    """The build's mass elements (the rows of its mass properties) with each element's mass split by
    catalogue part: ``mass_kg = parts_kg @ 1 + fixed_kg`` per element.

    Attributes
    ----------
    table : ndarray, shape (n, 6)
        Per element: mass kg, station m, length m, width m, height m, lateral offset m.
    parts : tuple of str
        The distinct catalogue parts, in the columns of ``parts_kg``.
    parts_kg : ndarray, shape (n, len(parts))
        Mass of each part in each element, kg.
    fixed_kg : ndarray, shape (n,)
        Mass not from catalogue parts (a ballast tray's configured grams), kg.
    """

    table: np.ndarray
    parts: tuple[str, ...]
    parts_kg: np.ndarray
    fixed_kg: np.ndarray


def mass_breakdown(layout: LegoLayout) -> MassBreakdown:
    """The :class:`MassBreakdown` of a layout (:func:`lego_build_layout`); its element masses
    sum to the build's mass."""
    placed, frame, extra = layout.placed, layout.frame, list(layout.extra_parts)
    table = _mass_table(placed, frame, extra)
    rows: list[dict[str, float]] = []
    for p in placed:
        rows.append({n: float(q) for n, q in _module_parts(p.spec)})
    for b in frame.beams:
        rows.append({b.part: 1.0})
    for _ in range(2):
        rows.append({_END_BEAM: 1.0, _PIN: float(_END_BEAM_PINS)})
    rows += [{_PIN: 1.0}] * (2 * len(frame.pin_stations_mm))
    rows += [{n: 1.0} for n, _ in extra]
    names = tuple(sorted({n for r in rows for n in r}))
    col = {n: j for j, n in enumerate(names)}
    q = np.zeros((len(rows), len(names)))
    for i, r in enumerate(rows):
        for n, count in r.items():
            q[i, col[n]] += count * part(n).mass_g / 1000.0
    fixed = table[:, 0] - q.sum(axis=1)
    fixed = np.where(np.abs(fixed) < 1e-12, 0.0, fixed)
    if np.any(fixed < 0.0):  # pragma: no cover - the rows above mirror _mass_table's
        raise ValueError("mass_breakdown: an element's parts weigh more than the element")
    return MassBreakdown(table, names, q, fixed)
