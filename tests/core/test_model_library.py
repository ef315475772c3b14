"""Every preset's LDraw model, and generated variants, placed with the real LDraw library.

The model (``model.mpd``) is flattened through its submodels and each part's triangles read from
the library (``ldraw_library`` fixture: ``$LDRAWDIR`` or this machine's copy), the embedded parts
without a library file from the MPD itself; the checks are in ``model_checks.py``:

* every tyre and rim turns about the lateral axis on a coaxial Technic axle through it;
* the straight beams along the chassis make two rails, one each side, spanning the wheelbase;
* the parts' contact graph (boxes of their real triangles within 2 LDU = 0.8 mm; cables left
  out) is one piece; for four presets, and a tractor whose fifth wheel stands clear of its motor
  (the semitrailer held by its kingpin alone), also with the real triangles (two triangles within
  2 LDU or crossing);
* no EV3 brick or motor overlaps a beam; a tandem's motor clears the EV3 brick and the
  differentials;
* every part's library title is its catalogue name.

All five presets, a configuration with a pusher axle and a tandem, and hypothesis-generated
variants of module kinds and stations (the ones the layout check accepts), tractors with a fifth
wheel and a semitrailer among them. Every drive axle's and tandem's motor finds a place on the
rails, on their lengthened rear end where the deck modules cover them (build.drive_motor_place_mm).
"""

from __future__ import annotations

import dataclasses

import model_checks as mc
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as hst
from pibrick.core.artefacts import ldraw
from pibrick.core.config.configuration import Module, ModuleKind
from pibrick.core.config.presets import preset_configuration, preset_ids
from pibrick.core.errors import PibrickError
from pibrick.core.lego.build import drive_motor_place_mm, lego_build


def _axle_span_ldu(config) -> tuple[float, float]:
    b = lego_build(config)
    stations = [s for pm in b.modules for s in pm.axle_stations_mm]
    return 2.5 * min(stations), 2.5 * max(stations)


def _motor_has_room(config) -> bool:
    """Whether every drive axle's motor found a free place on the rails (build.drive_motor_place_mm)."""
    b = lego_build(config)
    holes = (round((b.frame.front_mm + 4) / 8), round((b.frame.rear_mm - 4) / 8))
    return all(drive_motor_place_mm(b.modules, pm, holes) is not None for pm in b.modules)


def _check(config, library) -> None:
    assert _motor_has_room(config)
    parts = mc.placed_model(ldraw.mpd(config), library)
    first, last = _axle_span_ldu(config)
    assert mc.title_problems(parts, library) == []
    assert mc.wheel_problems(parts) == []
    assert mc.rail_problems(parts, first, last) == []
    comps = mc.contact_components(parts)
    loose = [[(p.number, tuple(((p.lo + p.hi) / 2).round(1))) for p in c] for c in sorted(comps, key=len)[:-1]]
    assert len(comps) == 1, f"{len(comps)} pieces; apart from the largest: {loose}"
    assert mc.device_overlaps(parts) == []


@pytest.mark.parametrize("pid", preset_ids())
def test_preset_model_with_the_real_library(ldraw_library, pid):
    _check(preset_configuration(pid), ldraw_library)


def test_tractor_semitrailer_motor_behind_the_fifth_wheel_on_the_lengthened_rails():
    # the EV3 brick (-8..104 mm) and the fifth wheel (116..172 mm) cover the rails over the drive
    # axle (120 mm) and the frame ends at 204 mm: the motor group (64 mm: the motor 55.2 mm, its long
    # pins 4 mm beyond each side) goes just behind the fifth wheel, centred at 208 mm (11 studs
    # behind the axle), its pins in holes 176 and 240 mm; 240 mm may not be the end hole (the end
    # beam's pin), so the rails get 6 holes more (last hole 248 mm)
    b = lego_build(preset_configuration("tractor-semitrailer"))
    drive = next(pm for pm in b.modules if pm.kind == ModuleKind.DRIVE_AXLE)
    assert drive_motor_place_mm(b.modules, drive, (-5, 31)) == 88.0
    assert (b.frame.front_mm, b.frame.rear_mm, b.frame.holes) == (-44.0, 252.0, 37)
    assert b.frame.target_rear_mm == 200.0


def test_tandem_motor_clear_of_the_ev3_brick(ldraw_library):
    # the EV3 brick covers 112..224 mm and the tandem's pair centre is 228 mm (axles 200 and 256):
    # the motor group (36 mm each side of the motor's middle) goes to the first hole whose group
    # clears the brick, 264 mm (36 mm behind the pair centre), its long pins in holes 232 and 296 mm
    b = lego_build(preset_configuration("8x4-tandem-steer"))
    tandem = next(pm for pm in b.modules if pm.kind == ModuleKind.TANDEM_DRIVE)
    holes = (round((b.frame.front_mm + 4) / 8), round((b.frame.rear_mm - 4) / 8))
    assert drive_motor_place_mm(b.modules, tandem, holes) == 36.0
    parts = mc.placed_model(ldraw.mpd(preset_configuration("8x4-tandem-steer")), ldraw_library)
    motors = [p for p in parts if p.number == "95658"]
    bricks = [p for p in parts if p.number == "95646c01"]
    assert max(mc._depth(m, b) for m in motors for b in bricks) <= 0.5
    # nor does it cut a differential (62821) any more: it lies on the rails' top, 12 mm above their tops
    diffs = [p for p in parts if p.number == "62821"]
    assert max(mc._depth(m, d) for m in motors for d in diffs) <= 0.5


def _pusher_and_tandem():
    c = preset_configuration("6x4")
    mods = c.modules + (Module("pusher", ModuleKind.PUSHER_AXLE, 3.2, steer_ratio=0.0),)
    return dataclasses.replace(c, modules=mods)


def test_pusher_axle_and_tandem_with_the_real_library(ldraw_library):
    c = _pusher_and_tandem()
    kinds = {m.kind for m in c.modules}
    assert {ModuleKind.PUSHER_AXLE, ModuleKind.TANDEM_DRIVE} <= kinds
    _check(c, ldraw_library)


def test_steered_pusher_tag_and_deck_modules_with_the_real_library(ldraw_library):
    _check(mc.steered_pusher_tag_8x4(), ldraw_library)


_EXTRA = (ModuleKind.TAG_AXLE, ModuleKind.PUSHER_AXLE, ModuleKind.BALLAST, ModuleKind.BATTERY)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    base=hst.sampled_from(["4x2-tractor", "6x2-tag", "6x4"]),
    kind=hst.sampled_from(_EXTRA),
    station=hst.floats(min_value=0.5, max_value=6.0),
    steered=hst.booleans(),
    shift=hst.floats(min_value=-0.3, max_value=0.3),
)
def test_generated_variants_with_the_real_library(ldraw_library, base, kind, station, steered, shift):
    c = preset_configuration(base)
    moved = tuple(
        dataclasses.replace(m, station_m=m.station_m + shift) if m.kind == ModuleKind.EV3_BRICK else m for m in c.modules
    )
    ratio = 0.3 if steered and kind in (ModuleKind.TAG_AXLE, ModuleKind.PUSHER_AXLE) else 0.0
    try:
        extra = Module("extra", kind, station, steer_ratio=ratio, ballast_g=100.0 if kind == ModuleKind.BALLAST else 0.0)
        truck = dataclasses.replace(c.truck, chassis_length_m=c.truck.chassis_length_m + 1.0)
        config = dataclasses.replace(c, truck=truck, modules=moved + (extra,))
        lego_build(config)
    except PibrickError:
        assume(False)  # a configuration or layout the configurator rejects
    _check(config, ldraw_library)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    base=hst.sampled_from(["tractor-semitrailer", "4x2-tractor", "6x2-tag"]),
    gap=hst.floats(min_value=0.0, max_value=1.5),
    shift=hst.floats(min_value=-0.4, max_value=0.4),
    longer=hst.booleans(),
    battery=hst.booleans(),
)
def test_generated_tractors_with_a_fifth_wheel_with_the_real_library(ldraw_library, base, gap, shift, longer, battery):
    """Tractors with a fifth wheel and the preset's semitrailer: the EV3 brick moved, the fifth
    wheel ``gap`` m behind it, a longer chassis or not, a battery box behind the fifth wheel or not
    (the deck modules then may cover the rails over and around the drive axle, as on the preset)."""
    c = preset_configuration(base)
    k = lego_build(c).length_scale
    trailer = preset_configuration("tractor-semitrailer").trailer
    brick = next(m for m in c.modules if m.kind == ModuleKind.EV3_BRICK)
    # deck modules touch at (112 + 56) / 2 mm between the brick's and the fifth wheel's centres
    fifth = brick.station_m + shift + 0.084 * k + gap
    mods = tuple(
        dataclasses.replace(m, station_m=m.station_m + shift) if m.kind == ModuleKind.EV3_BRICK else m
        for m in c.modules
        if m.kind != ModuleKind.FIFTH_WHEEL
    ) + (Module("fifth", ModuleKind.FIFTH_WHEEL, fifth),)
    if battery:  # touching the fifth wheel at (56 + 72) / 2 mm
        mods += (Module("batt", ModuleKind.BATTERY, fifth + 0.064 * k),)
    truck = dataclasses.replace(c.truck, chassis_length_m=c.truck.chassis_length_m + (1.0 if longer else 0.0))
    try:
        config = dataclasses.replace(c, truck=truck, modules=mods, trailer=trailer)
        lego_build(config)
    except PibrickError:
        assume(False)  # a configuration or layout the configurator rejects
    _check(config, ldraw_library)


# ------------------------------------------------------------------------------------------------
# the contact graph from the parts' real triangles (model_checks.meshes_meet): a few seconds a model,
# so for two presets; the boxes above (a part's box is its oriented box: every placement permutes
# axes) also join parts whose boxes touch where their shapes do not (an axle in a frame's opening)
# ------------------------------------------------------------------------------------------------
def test_triangle_pair_distance_of_hand_made_triangles():
    import numpy as np

    a = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    # the same triangle 3 above: 3 (vertex above the face)
    assert mc.triangle_pair_distance(a, a + [0.0, 0.0, 3.0]) == pytest.approx([3.0])
    # a triangle with an edge through a's face at (0.2, 0.2, 0): crossing, 0
    through = np.array([[[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [5.0, 5.0, 1.0]]])
    assert mc.triangle_pair_distance(a, through) == pytest.approx([0.0])
    # edge to edge: a's edge on the x axis and b's lower edge (x = 0.5, z = 2, along y) are 2 apart
    # at (0.5, 0, 0) and (0.5, 0, 2); every vertex is farther from the other triangle (2.06 and more)
    b = np.array([[[0.5, -1.0, 2.0], [0.5, 1.0, 2.0], [0.5, 0.0, 5.0]]])
    assert mc.triangle_pair_distance(a, b) == pytest.approx([2.0])
    assert mc.meshes_meet(a, b, 2.0) and not mc.meshes_meet(a, b, 1.9)


@pytest.mark.parametrize("pid", ["6x2-tag", "tractor-semitrailer", "6x4", "8x4-tandem-steer"])
def test_preset_parts_touch_with_their_real_triangles(ldraw_library, pid):
    parts = mc.placed_model(ldraw.mpd(preset_configuration(pid)), ldraw_library)
    comps = mc.contact_components(parts, triangles=True)
    loose = [[(p.number, tuple(((p.lo + p.hi) / 2).round(1))) for p in c] for c in sorted(comps, key=len)[:-1]]
    assert len(comps) == 1, f"{len(comps)} pieces; apart from the largest: {loose}"


def test_semitrailer_held_by_its_kingpin_with_the_real_triangles(ldraw_library):
    # a 6x2 tractor with the fifth wheel behind its motor (not under the trailer): the trailer holds
    # on by its kingpin alone (the kingpin plate, the H-shaped beam in its opening on two long pins,
    # the kingpin's pin end in the H's middle hole, its axle end on the fifth wheel's socket axle)
    c = preset_configuration("6x2-tag")
    truck = dataclasses.replace(c.truck, chassis_length_m=c.truck.chassis_length_m + 1.0)
    config = dataclasses.replace(c, truck=truck, modules=c.modules + (Module("fifth", ModuleKind.FIFTH_WHEEL, 5.2),),
                                 trailer=preset_configuration("tractor-semitrailer").trailer)
    parts = mc.placed_model(ldraw.mpd(config), ldraw_library)
    assert len(mc.contact_components(parts)) == 1  # the boxes: one piece
    assert len(mc.contact_components(parts, triangles=True)) == 1


# ------------------------------------------------------------------------------------------------
# a real LDraw tool: LeoCAD (Debian's leocad) under xvfb-run
# ------------------------------------------------------------------------------------------------
def test_leocad_renders_a_preset_model(ldraw_dir, tmp_path):
    import shutil
    import subprocess

    import numpy as np
    from PIL import Image

    if shutil.which("leocad") is None or shutil.which("xvfb-run") is None:
        pytest.skip("LeoCAD or xvfb-run not installed (scripts/test-setup.sh installs them on Debian)")
    mpd = tmp_path / "model.mpd"
    mpd.write_bytes(ldraw.ldraw_text(preset_configuration("6x2-tag")))
    png = tmp_path / "model.png"
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "leocad", "-l", str(ldraw_dir), "-i", str(png),
           "-w", "640", "-h", "400", "--viewpoint", "home", "--shading", "full", str(mpd)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stderr
    assert f"Saved '{png}'" in done.stdout + done.stderr
    img = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    assert img.shape == (400, 640, 3)
    # the model fills a good part of the picture (LeoCAD's background is white): measured about 25 %
    drawn = (np.abs(img - 255.0).sum(axis=2) > 30).mean()
    assert drawn > 0.10
