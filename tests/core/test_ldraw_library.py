"""The catalogue against the real LDraw parts library: titles, envelopes, axes and holes.

Every expected fact is read from the part files themselves (``ldraw_library`` fixture,
tests/conftest.py): the title is a part file's first line, the envelope the bounding box of its
triangles, the holes and pins the Technic primitives (``peghole.dat``, ``beamhole.dat``,
``connhole.dat``, ``axlehole.dat``, ``confric*.dat``, ``axle.dat`` ...) it places through its
sub-files. The reader's own behaviour is checked on small hand-written files first.
"""

from __future__ import annotations

import numpy as np
import pytest
from pibrick.core.lego import catalogue as cat
from pibrick.core.lego.ldraw_parts import connection_kind, normalise_title, part_title, read_part

_AXIS = {"x": 0, "y": 1, "z": 2}


def _official():
    return [p for p in cat.parts() if p.ldraw_official]


# ------------------------------------------------------------------------------------------------
# the reader on hand-written files
# ------------------------------------------------------------------------------------------------
def test_title_runs_of_spaces_collapsed_case_kept():
    assert part_title("0 Technic Steering Wheel Bearing with  2 Pegholes\n0 Name: 11950.dat\n") == (
        "Technic Steering Wheel Bearing with 2 Pegholes"
    )
    assert normalise_title("  Technic Axle  4 ") == "Technic Axle 4"
    assert part_title("\n\n0 Tyre 22/ 30 x 30 ZR\n") == "Tyre 22/ 30 x 30 ZR"


def test_reader_transforms_sub_files_splits_quads_and_inherits_colour():
    files = {
        "main.dat": "0 Main\n1 4 10 0 0 0 0 1 0 1 0 -1 0 0 sub.dat\n4 16 0 0 0 1 0 0 1 1 0 0 1 0\n",
        "sub.dat": "0 Sub\n3 16 0 0 0 1 0 0 0 0 1\n2 24 0 0 0 1 0 0\n1 16 0 0 0 1 0 0 0 2 0 0 0 1 peghole.dat\n",
        "peghole.dat": "0 Peghole\n",
    }
    m = read_part("main.dat", files.get)
    assert m is not None and m.title == "Main"
    # the sub's triangle: rows of M = (0 0 1 / 0 1 0 / -1 0 0), plus (10, 0, 0)
    sub_tri = m.triangles[0]
    np.testing.assert_allclose(sub_tri, [[10, 0, 0], [10, 0, -1], [11, 0, 0]])
    assert m.tri_colours.tolist() == [4, 16, 16]  # the sub's 16 becomes 4; the own quad keeps 16
    assert len(m.triangles) == 3  # one sub triangle + a quad as two triangles
    assert m.edges.shape == (1, 2, 3)
    (c,) = m.connections
    assert c.kind == "pin_hole" and c.position == (10.0, 0.0, 0.0)
    assert c.axis == (0.0, 1.0, 0.0) and c.length == pytest.approx(2.0)


def test_reader_skips_missing_sub_files_and_returns_none_for_a_missing_part():
    m = read_part("a.dat", {"a.dat": "0 A\n1 16 0 0 0 1 0 0 0 1 0 0 0 1 nothere.dat\n3 16 0 0 0 1 0 0 0 1 0\n"}.get)
    assert m is not None and len(m.triangles) == 1
    assert read_part("none.dat", {}.get) is None


@pytest.mark.parametrize(
    "name, kind",
    [("peghole.dat", "pin_hole"), ("s\\npeghol9.dat", None), ("npeghol9.dat", "pin_hole"), ("beamhole.dat", "pin_hole"),
     ("axlehol4.dat", "axle_hole"), ("axl2hole.dat", "axle_hole"), ("confric5.dat", "pin"), ("axle.dat", "axle"),
     ("4-4cyli.dat", None)],
)
def test_connection_kinds(name, kind):
    expected = kind if not name.startswith("s\\") else "pin_hole"
    assert connection_kind(name) == expected


# ------------------------------------------------------------------------------------------------
# the catalogue against the library
# ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("number", [p.number for p in _official()])
def test_catalogue_name_is_the_part_files_title(ldraw_library, number):
    p = cat.part(number)
    title = ldraw_library.title(p.ldraw_file)
    assert title is not None, f"{p.ldraw_file} is not in the library"
    assert p.name == title


def test_steering_wheel_bearings_are_what_the_library_says():
    # 11949 / 11950 are two different bearings (not a left/right pair), as their titles say
    assert cat.part("11949").name == "Technic Steering Wheel Bearing w/ 2 Pegholes & 2 Ball Joint Arms"
    assert cat.part("11950").name == "Technic Steering Wheel Bearing with 2 Pegholes"


def test_ev3_brick_mass_note_is_the_rechargeable_battery_one(ldraw_library):
    # 95646c01 is the brick with the rechargeable battery (its title), so its mass cannot count AA cells
    assert "Rechargeable Battery" in ldraw_library.title("95646c01.dat")
    note = cat.part("95646c01").mass_note
    assert "rechargeable" in note and "AA" not in note


def test_cable_and_battery_box_are_official_parts(ldraw_library):
    for number in ("11146", "58119"):
        p = cat.part(number)
        assert p.ldraw_official and p.ldraw_file == f"{number}.dat"
        assert ldraw_library.mesh(p.ldraw_file) is not None


def test_parts_without_a_library_file_are_not_in_the_library(ldraw_library):
    for p in cat.parts():
        if not p.ldraw_official:
            assert ldraw_library.source(f"{p.number}.dat") is None, p.number
            assert ldraw_library.source(p.ldraw_file) is None, p.number


@pytest.mark.parametrize("number", [p.number for p in _official()])
def test_envelope_is_the_bounding_box_of_the_triangles(ldraw_library, number):
    p = cat.part(number)
    lo, hi = ldraw_library.mesh(p.ldraw_file).bounds
    size_mm = (np.array(hi) - np.array(lo)) * 0.4
    centre = (np.array(hi) + np.array(lo)) / 2
    np.testing.assert_allclose(p.bbox_mm, size_mm, atol=0.051)
    np.testing.assert_allclose(p.bbox_centre_ldu, centre, atol=0.051)


def _parallel(a, axis_name: str) -> bool:
    i = _AXIS[axis_name.lstrip("-")]
    return abs(abs(a[i]) - 1.0) < 1e-6


@pytest.mark.parametrize("number", [p.number for p in _official() if "length" in p.ldraw_axes])
def test_length_axis_is_the_longest_extent(ldraw_library, number):
    p = cat.part(number)
    i = _AXIS[p.ldraw_axes["length"].lstrip("-")]
    assert p.bbox_mm[i] == max(p.bbox_mm), (p.ldraw_axes, p.bbox_mm)


@pytest.mark.parametrize("number", [p.number for p in _official() if "rotation" in p.ldraw_axes])
def test_round_parts_turn_about_their_rotation_axis(ldraw_library, number):
    # a wheel, tyre or differential: circular across its rotation axis (equal extents, centred on it)
    p = cat.part(number)
    i = _AXIS[p.ldraw_axes["rotation"]]
    others = [p.bbox_mm[j] for j in range(3) if j != i]
    assert others[0] == pytest.approx(others[1], abs=0.05)
    mesh = ldraw_library.mesh(p.ldraw_file)
    pts = mesh.triangles.reshape(-1, 3)
    radial = np.delete(pts, i, axis=1)
    r = np.linalg.norm(radial, axis=1).max() * 0.4
    assert r == pytest.approx(others[0] / 2, abs=0.2)
    holes = [c for c in mesh.connections if c.kind == "axle_hole"]
    for c in holes:  # the wheel's axle hole runs along the rotation axis through the centre
        assert _parallel(c.axis, p.ldraw_axes["rotation"]) and np.linalg.norm(np.delete(c.position, i)) < 1e-6


@pytest.mark.parametrize("holes, number", cat.FRAME_BEAMS + ((9, "40490"),))
def test_beam_holes_every_stud_along_its_length_axis(ldraw_library, holes, number):
    # the straight beam's holes: one every 20 LDU along z, centred on the origin, each along y
    mesh = ldraw_library.mesh(f"{number}.dat")
    centres = set()
    for c in mesh.connections:
        assert c.kind == "pin_hole" and _parallel(c.axis, "y")
        centres.add((round(c.position[0], 3) + 0.0, round(c.position[2], 3) + 0.0))
    expected = {(0.0, 20.0 * (k - (holes - 1) / 2)) for k in range(holes)}
    assert centres == expected
    assert cat.part(number).ldraw_axes == {"length": "z", "holes": "y"}


@pytest.mark.parametrize("number", ["39794", "64178", "64179"])
def test_open_frames_lie_in_xz_with_vertical_holes(ldraw_library, number):
    mesh = ldraw_library.mesh(f"{number}.dat")
    vertical = [c for c in mesh.connections if _parallel(c.axis, "y")]
    assert len(vertical) >= 8
    for c in vertical:  # on the 10 LDU grid, in the 20 LDU thick frame
        assert abs(c.position[1]) <= 10.0  # the hole primitive at its centre or one per face
        assert c.position[0] % 10 == 0 and c.position[2] % 10 == 0
    assert cat.part(number).ldraw_axes["holes"] == "y"


def test_kingpin_plate_and_its_h_shaped_holder_have_the_holes_the_trailer_uses(ldraw_library):
    # 64179 (the semitrailer's kingpin plate, 5 holes along x, 7 along z): vertical (y) holes only at
    # x = -/+40 LDU (2 studs either side of its centre), none at its centre line x = 0; side holes
    # along x in its long sides at z = 0 and -/+40 LDU (where the holder's long pins go)
    plate = ldraw_library.mesh("64179.dat").connections
    vertical = {(c.position[0] + 0.0, c.position[2] + 0.0) for c in plate if _parallel(c.axis, "y")}
    assert {abs(x) for x, _ in vertical} == {40.0}
    side = {(c.position[0] + 0.0, c.position[2] + 0.0) for c in plate if _parallel(c.axis, "x")}
    assert side == {(x, z) for x in (-50.0, 50.0) for z in (-40.0, 0.0, 40.0)}
    # 14720: two 3-hole side bars at z = -/+40 LDU with holes along y, and the cross bar's three
    # holes (z = 0, -/+20) along x: placed "up", the cross bar's middle hole is vertical (the kingpin)
    h = ldraw_library.mesh("14720.dat").connections
    assert {(c.position[0] + 0.0, c.position[2] + 0.0) for c in h if _parallel(c.axis, "y")} == {
        (x, z) for x in (-20.0, 0.0, 20.0) for z in (-40.0, 40.0)
    }
    assert {(c.position[0] + 0.0, c.position[2] + 0.0) for c in h if _parallel(c.axis, "x")} == {
        (0.0, z) for z in (-20.0, 0.0, 20.0)
    }
    assert cat.part("14720").ldraw_axes["middle_holes"] == "x" and cat.part("14720").ldraw_axes["side_holes"] == "y"


# (32062, the notched axle 2, is drawn from axle-end and axle-hole primitives, not axle.dat)
@pytest.mark.parametrize("number", ["3705", "3706", "3708", "4519", "23948", "3737", "60485", "44294", "3707", "32073"])
def test_axles_run_along_x_over_their_whole_length(ldraw_library, number):
    p = cat.part(number)
    mesh = ldraw_library.mesh(p.ldraw_file)
    span = 0.0
    for c in mesh.connections:
        if c.kind == "axle":
            assert _parallel(c.axis, "x")
            span += c.length
    assert span * 0.4 == pytest.approx(p.bbox_mm[0], abs=0.05)


@pytest.mark.parametrize("number", ["2780", "6558", "43093"])
def test_pins_run_along_x(ldraw_library, number):
    mesh = ldraw_library.mesh(f"{number}.dat")
    pins = [c for c in mesh.connections if c.kind in ("pin", "axle")]
    assert pins and all(_parallel(c.axis, "x") for c in pins)
    assert cat.part(number).ldraw_axes == {"length": "x"}


@pytest.mark.parametrize(
    "number, role, kind",
    [("11949", "kingpin", None), ("11950", "kingpin", "pin_hole"), ("95658", "output", "axle_hole"),
     ("99455", "output", "axle_hole"), ("3713", "length", "axle_hole")],
)
def test_stated_hole_axes(ldraw_library, number, role, kind):
    p = cat.part(number)
    mesh = ldraw_library.mesh(p.ldraw_file)
    axis = p.ldraw_axes[role]
    if number in ("95658", "99455"):  # a motor's output: the axle hole at its origin
        holes = [c for c in mesh.connections if c.kind == kind and np.allclose(c.position, 0)]
    elif kind is None:  # 11949's kingpin holes: peghole.dat on its top and bottom faces (y = -/+30)
        holes = [c for c in mesh.connections if c.kind == "pin_hole" and abs(c.position[1]) == 30]
    else:
        holes = [c for c in mesh.connections if c.kind == kind]
    assert holes and all(_parallel(c.axis, axis) for c in holes), [(c.position, c.axis) for c in holes]
