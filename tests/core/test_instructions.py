"""LEGO build instructions and their isometric SVG pictures (core/artefacts/instructions.py)."""

import dataclasses
import math
import re
import xml.etree.ElementTree as ET

import pytest
from pibrick.core.artefacts import instructions as ins
from pibrick.core.config.presets import preset_configuration, preset_ids
from pibrick.core.errors import InvalidParameter
from pibrick.core.lego.build import lego_build
from pibrick.core.lego.geometry import Box, Cylinder, design_primitives, frame_design, module_design

SVG = "{http://www.w3.org/2000/svg}"
HIGHLIGHT = 'stroke="#d01012"'


def _parse(svg: str) -> ET.Element:
    root = ET.fromstring(svg)
    assert root.tag == SVG + "svg"
    return root


@pytest.mark.parametrize("pid", preset_ids())
def test_every_unit_and_step_of_every_preset(pid):
    c = preset_configuration(pid)
    b = lego_build(c)
    doc = ins.build_instructions(c, b)
    # a trailer adds its units last (tests/core/test_instructions_trailer.py checks them)
    trailer = [f"trailer_axle{j + 1}" for j in range(len(c.trailer.axle_offsets_m))] if c.trailer else []
    assert [m.id for m in doc.modules] == ["frame"] + [pm.id for pm in b.modules] + (["trailer_frame"] + trailer if trailer else [])
    designs = [frame_design(b)] + [module_design(b, pm) for pm in b.modules]
    for m, d in zip(doc.modules, designs):
        assert [s.number for s in m.steps] == list(range(1, len(d.steps) + 1))
        prims = design_primitives(d)
        for s, spec_step in zip(m.steps, d.steps):
            # the parts list of the step is the catalogue's step (same numbers and quantities)
            listed = {}
            for p in s.parts:
                listed[p.part] = listed.get(p.part, 0) + p.quantity
                assert p.name and p.colour_name and p.quantity > 0
            assert tuple(sorted(listed.items())) == spec_step.parts
            # the picture parses, draws something, and outlines exactly the new parts in red:
            # 3 faces per box, the end cap per cylinder
            root = _parse(s.svg)
            polys = root.findall(SVG + "polygon")
            assert polys
            new = [p for p in prims if p.step == s.number]
            expected = sum(3 if isinstance(p, Box) else 1 for p in new)
            assert s.svg.count(HIGHLIGHT) == expected
            # later steps' parts are not drawn
            drawn = [p for p in prims if p.step <= s.number]
            faces = sum(3 if isinstance(p, Box) else len(_cyl_faces(p)) for p in drawn)
            assert len(polys) == faces
        # the unit's parts add up over its steps
        total = {}
        for p in m.parts:
            total[p.part] = total.get(p.part, 0) + p.quantity
        assert sum(total.values()) == len(d.parts)


def _cyl_faces(p: Cylinder):
    return ins._faces(p, (0.0, 0.0, 0.0))


@pytest.mark.parametrize("pid", preset_ids())
def test_stations_in_studs_and_mm(pid):
    c = preset_configuration(pid)
    b = lego_build(c)
    doc = ins.build_instructions(c, b)
    for r, pm in zip(doc.stations, b.modules):
        assert r.id == pm.id and r.station_mm == pm.station_mm
        assert r.station_studs == pytest.approx(pm.station_mm / 8.0)  # 1 stud = 8 mm
        assert r.axle_stations_studs == pytest.approx([s / 8.0 for s in pm.axle_stations_mm])
    plan = _parse(doc.plan_svg)
    labels = [t.text for t in plan.iter(SVG + "text")]
    for pm in b.modules:
        assert any(t.startswith(f"{pm.id}: ") and f"{pm.station_mm:g} mm" in t for t in labels), labels
    assert _parse(doc.assembly_svg).findall(SVG + "polygon")


def test_projection_and_depth_order():
    # u = (y - x)/sqrt2, v = -(x + y + 2z)/sqrt6 (module docstring)
    assert ins._project((1.0, 0.0, 0.0)) == pytest.approx((-1 / math.sqrt(2), -1 / math.sqrt(6)))
    assert ins._project((0.0, 0.0, 1.0)) == pytest.approx((0.0, -2 / math.sqrt(6)))
    # a box nearer the camera (front-right-above = -x, -y, +z) is painted after a far one
    far = Box("far", (50.0, 50.0, 0.0), (8.0, 8.0, 8.0), (255, 0, 0), 4, 1)
    near = Box("near", (-50.0, -50.0, 0.0), (8.0, 8.0, 8.0), (0, 0, 255), 1, 1)
    svg = ins.isometric_svg([(near, (0.0, 0.0, 0.0)), (far, (0.0, 0.0, 0.0))])
    assert svg.index("<title>far</title>") < svg.index("<title>near</title>")
    # a rim inside its tyre (same centre) is painted after the tyre
    tyre = Cylinder("44309", (0.0, 0.0, 0.0), 21.6, 22.0, "y", (27, 42, 52), 0, 1)
    rim = Cylinder("56145", (0.0, 0.0, 0.0), 15.2, 20.0, "y", (160, 165, 169), 71, 1)
    svg = ins.isometric_svg([(rim, (0.0, 0.0, 0.0)), (tyre, (0.0, 0.0, 0.0))])
    assert svg.rindex("<title>44309</title>") < svg.index("<title>56145</title>")
    with pytest.raises(InvalidParameter, match="at least one primitive"):
        ins.isometric_svg([(far, (0.0, 0.0, 0.0))], highlight_step=0)


def test_greyed_earlier_parts():
    red = Box("a", (0.0, 0.0, 0.0), (8.0, 8.0, 8.0), (0xB4, 0, 0), 4, 1)
    blue = Box("b", (0.0, 20.0, 0.0), (8.0, 8.0, 8.0), (0x1E, 0x5A, 0xA8), 1, 2)
    svg = ins.isometric_svg([(red, (0, 0, 0)), (blue, (0, 0, 0))], highlight_step=2)
    # top face of the step-1 part: 75 % towards the grey #d6d8da (180 + 0.75 (214 - 180) = 205.5 -> 206 = ce)
    assert 'fill="#ce' in svg
    assert svg.count(HIGHLIGHT) == 3  # only the new box


def test_user_text_is_escaped_in_the_svg():
    c = dataclasses.replace(preset_configuration("4x2-tractor"), name='Evil </svg><script>alert("x")</script> & co')
    doc = ins.build_instructions(c)
    for svg in (doc.assembly_svg, doc.plan_svg):
        root = _parse(svg)
        assert root.find(SVG + "title").text.startswith('Evil </svg><script>alert("x")</script> & co')
        assert "<script" not in svg and "</svg><" not in svg[:-6]
    assert ins.xml_escape("<a href='x'>&\"") == "&lt;a href=&#39;x&#39;&gt;&amp;&quot;"


def test_same_input_same_text():
    a = ins.build_instructions(preset_configuration("8x4-tandem-steer"))
    b = ins.build_instructions(preset_configuration("8x4-tandem-steer"))
    assert a.assembly_svg == b.assembly_svg and a.plan_svg == b.plan_svg
    assert [s.svg for m in a.modules for s in m.steps] == [s.svg for m in b.modules for s in m.steps]
    assert not re.search(r"-0\.00\b", a.assembly_svg)


def test_without_pictures_the_steps_are_the_same_and_no_isometric_picture_is_drawn():
    # pictures=False is for the server's real-part pictures: everything but the isometric SVGs equal
    c = preset_configuration("tractor-semitrailer")
    a = ins.build_instructions(c)
    b = ins.build_instructions(c, pictures=False)
    assert b.assembly_svg == "" and all(s.svg == "" for m in b.modules for s in m.steps)
    assert b.plan_svg == a.plan_svg and b.stations == a.stations and b.trailer_parts == a.trailer_parts
    strip = [[dataclasses.replace(s, svg="") for s in m.steps] for m in a.modules]
    assert [list(m.steps) for m in b.modules] == strip
    assert [(m.id, m.title, m.kind, m.parts) for m in b.modules] == [(m.id, m.title, m.kind, m.parts) for m in a.modules]


def test_colour_names():
    assert ins.colour_name(72) == "Dark Bluish Grey" and ins.colour_name(999) == "LDraw colour 999"


def test_ballast_step_says_how_many_weight_elements_go_at_which_stud():
    from pibrick.core.config.configuration import Module, ModuleKind
    from pibrick.core.lego.catalogue import WEIGHT_PART

    c = preset_configuration("4x2-tractor")  # 1:25: stud 19 = 152 mm = 3.8 m full-size
    c = dataclasses.replace(
        c,
        modules=c.modules
        + (
            Module("ballast-opt-1", ModuleKind.BALLAST, 19 * 8 * 25 / 1000, ballast_g=100.0),
            Module("nuts", ModuleKind.BALLAST, 0.5, ballast_g=120.0),
        ),
    )
    doc = ins.build_instructions(c)
    by_id = {m.id: m for m in doc.modules}
    step = by_id["ballast-opt-1"].steps[-1]
    assert "2 x 73843" in step.title and "stud 19 (152 mm behind the first axle)" in step.title
    assert "100 g in all" in step.title
    assert {p.part: p.quantity for p in step.parts}[WEIGHT_PART] == 2
    assert {p.part: p.quantity for p in by_id["ballast-opt-1"].parts}[WEIGHT_PART] == 2
    # 120 g: two whole elements and 20 g of loose ballast (catalogue.ballast_elements)
    other = by_id["nuts"].steps[-1]
    assert "2 x 73843" in other.title and "20 g of loose ballast" in other.title and "120 g in all" in other.title
    assert "stud 2 (16 mm behind the first axle)" in other.title
    assert {p.part: p.quantity for p in other.parts}[WEIGHT_PART] == 2
    # the step's picture shows the elements (highlighted: new in this step)
    assert other.svg.count("<title>73843</title>") == 2 * 3  # three camera-facing faces per box
