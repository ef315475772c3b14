"""Simplified part geometry (core/lego/geometry.py)."""

import dataclasses

import model_checks as mc
import pytest
from pibrick.core.config.configuration import ModuleKind
from pibrick.core.config.presets import preset_configuration, preset_ids
from pibrick.core.errors import InvalidParameter
from pibrick.core.lego import geometry as g
from pibrick.core.lego.build import FRAME_RAIL_OFFSET_MM, drive_motor_offset_mm, lego_build
from pibrick.core.lego.catalogue import module_specs, part

SPECS = module_specs()
SPEC_IDS = [f"{s.kind.value}-{s.variant}" for s in SPECS]


def _mux_config():
    """The 8x4 preset plus a steered pusher and tag and a battery box (model_checks): one NXTMMX."""
    return mc.steered_pusher_tag_8x4()


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_primitive_sizes_are_the_catalogue_envelopes(spec):
    # orientations only permute axes, so a box's edge lengths are the catalogue bbox_mm permuted;
    # wheels/tyres: diameter = largest, width = smallest envelope dimension
    prims = g.module_primitives(spec)
    assert len(prims) == len(spec.placements)
    for pr, pl in zip(prims, spec.placements):
        assert pr.part == pl.part
        bbox = part(pl.part).bbox_mm
        if pl.part in g.FLEXIBLE_PARTS:
            assert sorted(pr.size_mm) == sorted(g.CABLE_COIL_MM)
        elif isinstance(pr, g.Cylinder):
            assert pl.part in g.ROUND_PARTS and pr.axis == "y"
            assert pr.radius_mm == pytest.approx(max(bbox) / 2) and pr.length_mm == pytest.approx(min(bbox))
        else:
            assert sorted(pr.size_mm) == pytest.approx(sorted(bbox))


def test_hand_placed_parts_of_the_steer_axle():
    spec = next(s for s in SPECS if s.kind == ModuleKind.STEER_AXLE)
    prims = g.module_primitives(spec)
    # 7x11 frame 39794 (LDraw bbox x 56, y 8, z 88 mm: its long side on z) 'identity' under the
    # rails, centred 12 mm below the rails' middle (y down): 56 along, 88 across, 8 high, geometry z -12
    frame = next(p for p in prims if p.part == "39794")
    assert frame.centre_mm == (0.0, 0.0, -12.0) and frame.size_mm == (56.0, 88.0, 8.0)
    # tie rod 32278 'identity' (its length on LDraw z: across) at catalogue (24, 20, 0): geometry (24, 0, -20)
    rod = next(p for p in prims if p.part == "32278")
    assert rod.centre_mm == (24.0, 0.0, -20.0) and rod.size_mm == pytest.approx((7.2, 119.2, 8.0))
    # tyres at catalogue z = -/+76 and the axle height y = 18.4: geometry y = +/-76, z = -18.4
    tyres = sorted((p for p in prims if p.part == "44309"), key=lambda p: p.centre_mm[1])
    assert [t.centre_mm for t in tyres] == [(0.0, -76.0, -18.4), (0.0, 76.0, -18.4)]
    assert tyres[0].radius_mm == pytest.approx(21.6)  # 43.2 mm tyre (catalogue LEGO_WHEEL_DIAMETER_MM)
    assert tyres[0].colour_rgb == g.LDRAW_RGB[0] and tyres[0].ldraw_colour == 0


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_steps_account_for_every_part(spec):
    prims = g.module_primitives(spec)
    for s in spec.steps:
        counts = {}
        for p in prims:
            if p.step == s.number:
                counts[p.part] = counts.get(p.part, 0) + 1
        assert tuple(sorted(counts.items())) == s.parts
    assert {p.step for p in prims} == {s.number for s in spec.steps}


@pytest.mark.parametrize("pid", preset_ids())
def test_modules_lie_within_their_footprint(pid):
    b = lego_build(preset_configuration(pid))
    holes = (round((b.frame.front_mm + 4.0) / 8.0), round((b.frame.rear_mm - 4.0) / 8.0))
    for (mid, off, prims), pm in zip(g.build_primitives(b), b.modules):
        assert mid == pm.id
        lo_x, hi_x = pm.extent_mm[0] - pm.station_mm, pm.extent_mm[1] - pm.station_mm
        motor = drive_motor_offset_mm(b.modules, pm, holes)
        groups = [pl.group for pl in pm.spec.placements]
        for j, p in enumerate(prims):
            if p.part in g.FLEXIBLE_PARTS:
                continue  # LDraw's EV3 cable is a fixed 66 mm coil, wider than a 48 mm axle footprint
            if j < len(groups) and groups[j] == "motor":
                # a drive motor's group (the motor 55.2 mm, its 6.4 mm long pins 32 mm either side of its
                # middle: 35.2 mm) where build.drive_motor_offset_mm puts it: 88 mm behind its axle on
                # tractor-semitrailer
                lo, hi = g.primitive_bounds(p)
                assert motor - 35.2 - 1e-9 <= lo[0] and hi[0] <= motor + 35.2 + 1e-9, (mid, p)
                continue
            lo, hi = g.primitive_bounds(p)
            # laterally within the module width (catalogue width_mm)
            assert -pm.spec.width_mm / 2 - 1e-9 <= lo[1] and hi[1] <= pm.spec.width_mm / 2 + 1e-9, (mid, p)
            if p.part in g.ROUND_PARTS:
                # the wheels define the axle footprint (43.2 mm tyre in 48 mm): exactly inside
                assert lo_x - 1e-9 <= lo[0] and hi[0] <= hi_x + 1e-9, (mid, p)
            else:
                # parts overhang the footprint by at most 7 studs: the steering carrier (56 mm) and the
                # EV3 rails (120 mm for a 112 mm footprint); measured
                assert lo_x - 56.0 - 1e-9 <= lo[0] and hi[0] <= hi_x + 56.0 + 1e-9, (mid, p)


@pytest.mark.parametrize("pid", preset_ids())
def test_offsets_are_the_snapped_stations(pid):
    b = lego_build(preset_configuration(pid))
    out = g.build_primitives(b)
    assert [o[0] for o in out] == [m.id for m in b.modules]
    for (mid, off, prims), pm in zip(out, b.modules):
        assert off == (pm.station_mm, 0.0, 0.0)
        assert off[0] % 8.0 == 0.0 or pm.kind == ModuleKind.TANDEM_DRIVE
        wheels = sorted({p.centre_mm[0] for p in prims if p.part == "44309"})
        # wheel centres sit on the snapped axles (build.py), relative to the module station
        assert wheels == pytest.approx([s - pm.station_mm for s in pm.axle_stations_mm])


def test_tandem_axle_offsets_follow_the_snapped_spread():
    b = lego_build(preset_configuration("8x4-tandem-steer"))
    pm = next(m for m in b.modules if m.kind == ModuleKind.TANDEM_DRIVE)
    assert pm.axle_stations_mm == (200.0, 256.0)  # build snapping (test_build / presets)
    prims = {m: p for m, _, p in g.build_primitives(b)}["tandem"]
    assert sorted({p.centre_mm[0] for p in prims if p.part == "64178"}) == [-28.0, 28.0]
    # without a build the nominal spread of modules.json (56 mm) is used
    nominal = g.module_primitives(pm.spec)
    assert sorted({p.centre_mm[0] for p in nominal if p.part == "64178"}) == [-28.0, 28.0]
    wider = g.module_primitives(pm.spec, (-32.0, 32.0))
    assert sorted({p.centre_mm[0] for p in wider if p.part == "64178"}) == [-32.0, 32.0]
    with pytest.raises(InvalidParameter, match="axle_offsets_mm must give 2 offsets"):
        g.module_primitives(pm.spec, (0.0,))


@pytest.mark.parametrize("pid", preset_ids())
def test_frame_primitives_match_the_frame(pid):
    b = lego_build(preset_configuration(pid))
    prims = g.frame_primitives(b)
    counts = {}
    for p in prims:
        counts[p.part] = counts.get(p.part, 0) + 1
    assert tuple(sorted(counts.items())) == b.frame.parts
    beams = [p for p in prims if p.step in (1, 2) and p.part != "2780"]
    lo = min(g.primitive_bounds(p)[0][0] for p in beams)
    hi = max(g.primitive_bounds(p)[1][0] for p in beams)
    # LDraw's beams end 0.4 mm short of the half stud beyond their end holes (40490: z -/+89 LDU)
    assert lo == pytest.approx(b.frame.front_mm + 0.4) and hi == pytest.approx(b.frame.rear_mm - 0.4)
    # rails 24 mm either side of the centre line, both layers stacked there: the inner one 4 mm below
    # the rails' middle, the outer 4 mm above (build.py FRAME_RAIL_OFFSET_MM, FRAME_LAYER_Y_MM)
    assert {abs(p.centre_mm[1]) for p in beams} == {FRAME_RAIL_OFFSET_MM}
    assert {p.centre_mm[2] for p in beams} == {-4.0, 4.0}
    for p in beams:  # flat along the chassis: 7.2 mm wide, 8 mm high (holes vertical)
        assert p.size_mm[1:] == pytest.approx((7.2, 8.0))
    assert {p.step for p in prims} == {1, 2, 3}


def test_multiplexers_join_the_ev3_module():
    b = lego_build(_mux_config())
    assert b.ports.motor_multiplexers == 1
    ev3 = next(m for m in b.modules if m.kind == ModuleKind.EV3_BRICK)
    d = g.module_design(b, ev3)
    assert d.steps[-1].parts == (("11146", 1), ("NXTMMX", 1))
    assert sum(1 for p in d.parts if p.part == "NXTMMX") == 1
    # design parts + mux parts = the module's BOM share
    # on top of the module's highest solid part (the brick; its coiled cables left out), geometry z up
    prims = g.design_primitives(d)
    top = max(p.centre_mm[2] + p.size_mm[2] / 2 for p in prims if p.step < d.steps[-1].number and p.part not in g.FLEXIBLE_PARTS)
    mux = next(p for p in prims if p.part == "NXTMMX")
    assert mux.centre_mm[2] - mux.size_mm[2] / 2 == pytest.approx(top)


def test_deterministic_and_frozen():
    b = lego_build(preset_configuration("6x4"))
    assert g.build_primitives(b) == g.build_primitives(lego_build(preset_configuration("6x4")))
    assert repr(g.frame_primitives(b)) == repr(g.frame_primitives(b))
    p = g.frame_primitives(b)[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.step = 3


def test_frame_conversion_and_colours():
    assert g.catalogue_to_geometry(1.0, 2.0, 3.0) == (1.0, -3.0, -2.0)
    assert g.catalogue_to_geometry(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)
    assert repr(g.catalogue_to_geometry(0.0, 0.0, 0.0)) == "(0.0, 0.0, 0.0)"  # no -0.0
    assert g.rgb_of(72) == (0x6C, 0x6E, 0x68) and g.rgb_of(999) == (0xC0, 0xC0, 0xC0)
