"""LDraw multi-part document (core/artefacts/ldraw.py), checked with an independent validator of the format.

The validator below implements the rules of the LDraw file format 1.0.2 (ldraw.org article 218)
and of MPD documents (article 47) as summarised in reference-data.md: line types 0-5 with 14 /
8 / 11 / 14 / 14 fields after the type, integer colours, non-singular type-1 matrices, every
subfile defined in the document or a library part, ``0 FILE`` / ``0 NOFILE`` pairing with the
main model first, ``0 STEP`` only after drawn lines. It shares no code with core/artefacts/ldraw.py.
"""

import dataclasses
import math
import re

import numpy as np
import pytest
from pibrick.core.artefacts import ldraw
from pibrick.core.config.configuration import ModuleKind
from pibrick.core.config.presets import preset_configuration, preset_ids
from pibrick.core.lego.build import lego_build
from pibrick.core.lego.catalogue import parts
from pibrick.core.lego.semitrailer import lego_semitrailer

LIBRARY = {p.ldraw_file.lower() for p in parts() if p.ldraw_official}
_FIELDS = {1: 13, 2: 7, 3: 10, 4: 13, 5: 13}  # numbers after the line type (colour included)


@dataclasses.dataclass
class LFile:
    name: str
    lines: list = dataclasses.field(default_factory=list)  # parsed drawing lines (type, colour, nums, file)
    steps: int = 0
    header: dict = dataclasses.field(default_factory=dict)


def validate_mpd(text: str) -> dict:
    """Parse and validate an MPD; returns {file name (lower case): LFile}. Raises AssertionError."""
    assert text.endswith("\n") and "\r" not in text, "LF line endings, final newline"
    assert all(32 <= ord(c) < 127 for c in text if c != "\n"), "printable ASCII only"
    files: dict[str, LFile] = {}
    order: list[str] = []
    cur: LFile | None = None
    drawn_since_step = False
    for no, raw in enumerate(text.split("\n")[:-1], 1):
        where = f"line {no}: {raw!r}"
        assert raw == raw.strip() and raw, f"{where}: empty or padded line"
        tok = raw.split()
        kind = int(tok[0])
        assert 0 <= kind <= 5, where
        if kind == 0:
            if len(tok) >= 3 and tok[1] == "FILE":
                assert cur is None, f"{where}: FILE before the previous NOFILE"
                name = raw.split(None, 2)[2]
                assert name.lower() not in files, f"{where}: duplicate FILE"
                cur = LFile(name)
                files[name.lower()] = cur
                order.append(name.lower())
                drawn_since_step = False
                continue
            assert cur is not None, f"{where}: line outside a FILE block"
            if tok[1:] == ["NOFILE"]:
                cur = None
                continue
            if tok[1:] == ["STEP"]:
                assert drawn_since_step, f"{where}: STEP without new lines since the last STEP"
                cur.steps += 1
                drawn_since_step = False
                continue
            m = re.match(r"0 (Name|Author): (.+)$", raw)
            if m:
                cur.header[m.group(1)] = m.group(2)
            elif tok[1] == "!LDRAW_ORG":
                cur.header["org"] = tok[2]
            elif "title" not in cur.header and not cur.lines:
                cur.header["title"] = raw[2:]
            continue
        assert cur is not None, f"{where}: line outside a FILE block"
        n = _FIELDS[kind]
        assert len(tok) >= 1 + n + (1 if kind == 1 else 0), f"{where}: too few fields"
        if kind != 1:
            assert len(tok) == 1 + n, f"{where}: wrong number of fields"
        assert re.fullmatch(r"-?\d+", tok[1]), f"{where}: colour must be an integer"
        nums = [float(v) for v in tok[2 : 1 + n]]
        assert all(math.isfinite(v) for v in nums), where
        file = raw.split(None, 14)[14] if kind == 1 else None
        if kind == 1:
            m3 = np.array(nums[3:12]).reshape(3, 3)
            assert abs(np.linalg.det(m3)) > 1e-9, f"{where}: singular matrix"
        if kind == 4:
            p = np.array(nums).reshape(4, 3)
            normal = np.cross(p[1] - p[0], p[2] - p[0])
            assert np.linalg.norm(normal) > 0, f"{where}: degenerate quad"
            assert abs(np.dot(normal, p[3] - p[0])) < 1e-6 * np.linalg.norm(normal) * 100, f"{where}: non-planar quad"
        if kind == 2:
            assert nums[0:3] != nums[3:6], f"{where}: zero-length line"
        cur.lines.append((kind, int(tok[1]), nums, file))
        drawn_since_step = True
    assert cur is None, "last FILE has no NOFILE"
    assert order, "no FILE"
    # headers: description, Name matching FILE, author, LDRAW_ORG
    for key in order:
        f = files[key]
        assert f.header.get("Name", "").lower() == key, f"{key}: 0 Name: must repeat the FILE name"
        assert f.header.get("Author") == "pibrick", key
        assert f.header.get("org") in ("Unofficial_Model", "Unofficial_Part"), key
        assert f.header.get("title"), key
    # references: defined here or a library part; every file reachable from the main, no cycles
    reached = set()

    def visit(key, stack):
        assert key not in stack, f"reference cycle through {key}"
        reached.add(key)
        for kind, _, _, ref in files[key].lines:
            if kind == 1:
                r = ref.lower()
                if r in files:
                    visit(r, stack | {key})
                else:
                    assert r in LIBRARY, f"{key}: {ref} is neither defined in the MPD nor a catalogue part file"

    visit(order[0], frozenset())
    assert reached == set(order), f"unreferenced files: {set(order) - reached}"
    return {"main": order[0], "order": order, "files": files}


def _expanded_counts(doc) -> dict[str, int]:
    """Library parts and placeholder parts reached from the main model, with multiplicity."""
    files = doc["files"]
    counts: dict[str, int] = {}

    def walk(key, times):
        for kind, _, _, ref in files[key].lines:
            if kind != 1:
                continue
            r = ref.lower()
            if r in files and files[r].header.get("org") == "Unofficial_Model":
                walk(r, times)
            else:
                counts[r] = counts.get(r, 0) + times

    walk(doc["main"], 1)
    return counts


@pytest.mark.parametrize("pid", preset_ids())
def test_every_preset_passes_the_validator(pid):
    c = preset_configuration(pid)
    b = lego_build(c)
    text = ldraw.mpd(c)
    doc = validate_mpd(text)
    assert doc["main"] == ldraw.document_name(c)
    files = doc["files"]
    assert files["frame.ldr"].steps == 3
    # one STEP per build step in every module file, one per placement in the main model
    assert b.ports.motor_multiplexers + b.ports.sensor_multiplexers == 0  # presets need none
    for pm in b.modules:
        assert files[f"{pm.id}.ldr"].steps == len(pm.spec.steps)
    # + one step placing the semitrailer submodel (tractor-semitrailer)
    assert files[doc["main"]].steps == 1 + len(b.modules) + (c.trailer is not None)
    # modules at their snapped stations: x = 2.5 LDU/mm x station, y = z = 0, identity
    refs = {r.lower(): nums for kind, _, nums, r in files[doc["main"]].lines if kind == 1}
    for pm in b.modules:
        assert refs[f"{pm.id}.ldr"][:3] == pytest.approx([2.5 * pm.station_mm, 0.0, 0.0])
        assert refs[f"{pm.id}.ldr"][3:] == [1, 0, 0, 0, 1, 0, 0, 0, 1]
    # the parts of the document are the bill of materials (loose ballast is a mass, not a part)
    # plus, with a trailer, the LEGO semitrailer's parts (listed apart from the tractor's BOM)
    by_file = {p.ldraw_file.lower(): p.number for p in parts()}
    counts = {by_file[f]: n for f, n in _expanded_counts(doc).items()}
    expected = {line.part: line.quantity for line in b.bom if line.part != "ballast"}
    if c.trailer is not None:
        for n, q in lego_semitrailer(c, b).parts:
            expected[n] = expected.get(n, 0) + q
    assert counts == expected


def test_coordinates_and_matrices_of_a_known_part():
    c = preset_configuration("4x2-tractor")
    doc = validate_mpd(ldraw.mpd(c))
    front = doc["files"]["front.ldr"].lines
    # tie rod 32278 'identity' (its length, LDraw z, across the chassis) centred at (24, 20, 0) mm
    # (modules.json); 32278.dat is centred on its origin: (60, 50, 0) LDU, identity matrix
    rod = [nums for kind, _, nums, r in front if r == "32278.dat"]
    assert rod == [[60.0, 50.0, 0.0, 1, 0, 0, 0, 1, 0, 0, 0, 1]]
    # tyres 'identity' (their axis, LDraw z, lateral) 76 mm either side -> z = -/+190 LDU, at the
    # axle height 18.4 mm -> y = 46 LDU
    tyres = sorted(nums for kind, col, nums, r in front if r == "44309.dat")
    assert tyres == [[0.0, 46.0, -190.0, 1, 0, 0, 0, 1, 0, 0, 0, 1], [0.0, 46.0, 190.0, 1, 0, 0, 0, 1, 0, 0, 0, 1]]


def test_an_off_centre_part_origin_is_placed_from_its_envelope_centre():
    # 95646c01.dat's triangles span y -19..108 LDU (centre 44.5, parts.json bbox_centre_ldu): the
    # brick 'along' centred at y = -16 - 50.8/2 = -41.4 mm = -103.5 LDU has its origin 44.5 LDU higher
    doc = validate_mpd(ldraw.mpd(preset_configuration("4x2-tractor")))
    (brick,) = [nums for kind, _, nums, r in doc["files"]["ev3.ldr"].lines if r == "95646c01.dat"]
    assert brick[:3] == pytest.approx([0.0, -103.5 - 44.5, 0.0])
    assert brick[3:] == [0, 0, 1, 0, 1, 0, -1, 0, 0]


def test_placeholders_are_boxes_of_the_envelope():
    doc = validate_mpd(ldraw.mpd(preset_configuration("4x2-tractor")))
    act = doc["files"]["pibrick-l12-ev3-50.dat"]
    quads = [nums for kind, _, nums, _ in act.lines if kind == 4]
    edges = [nums for kind, _, nums, _ in act.lines if kind == 2]
    assert len(quads) == 6 and len(edges) == 12
    pts = np.array(quads).reshape(-1, 3)
    # L12-EV3-50 envelope 102 x 18 x 15 mm (parts.json) x 2.5 LDU/mm
    assert (pts.max(axis=0) - pts.min(axis=0)).tolist() == pytest.approx([255.0, 45.0, 37.5])
    assert act.header["org"] == "Unofficial_Part"


def test_same_input_same_bytes_and_escaped_name():
    c = preset_configuration("6x2-tag")
    assert ldraw.ldraw_text(c) == ldraw.ldraw_text(preset_configuration("6x2-tag"))
    evil = dataclasses.replace(c, name="Evil </svg><script>alert(1)</script> \u00e9")
    doc = validate_mpd(ldraw.mpd(evil))
    assert doc["main"] == "evil-svg-script-alert-1-script.mpd"
    assert doc["files"][doc["main"]].header["title"].startswith("Evil </svg><script>alert(1)</script> ?")
    # Configuration refuses control characters in names; safe_text would still keep them off new lines
    assert ldraw.safe_text("a\n1 4 0 0 0 1 0 0 0 1 0 0 0 1 x.dat\r\u2028b") == "a 1 4 0 0 0 1 0 0 0 1 0 0 0 1 x.dat  b"


def test_validator_rejects_broken_documents():
    good = ldraw.mpd(preset_configuration("4x2-tractor"))
    validate_mpd(good)
    bad = [
        good.replace("0 NOFILE\n", "", 1),  # FILE without NOFILE
        good.replace("1 72 ", "1 x72 ", 1),  # colour not an integer
        good.replace(" 1 0 0 0 1 0 0 0 1 frame.ldr", " 0 0 0 0 0 0 0 0 0 frame.ldr", 1),  # singular matrix
        good.replace("32278.dat", "99999.dat", 1),  # unknown subfile
        good.replace("0 STEP\n0 NOFILE", "0 STEP\n0 STEP\n0 NOFILE", 1),  # empty step
        good.replace("\n", "\r\n"),  # CR LF (this writer promises LF)
    ]
    for text in bad:
        with pytest.raises((AssertionError, ValueError)):
            validate_mpd(text)


def test_numbers_format():
    assert ldraw._num(-0.0) == "0" and ldraw._num(2.50) == "2.5" and ldraw._num(-18.75) == "-18.75"
    assert ldraw._num(1e-7) == "0" and ldraw._num(100.0) == "100"


def test_multiplexer_build_passes_the_validator():
    import model_checks

    c = model_checks.steered_pusher_tag_8x4()  # needs one NXTMMX (test_geometry)
    b = lego_build(c)
    doc = validate_mpd(ldraw.mpd(c))
    assert "pibrick-nxtmmx.dat" in doc["files"] and "58119.dat" not in doc["files"]
    assert doc["files"]["ev3.ldr"].steps == 4
    by_file = {p.ldraw_file.lower(): p.number for p in parts()}
    counts = {by_file[f]: n for f, n in _expanded_counts(doc).items()}
    assert counts == {line.part: line.quantity for line in b.bom if line.part != "ballast"}


def _abs_parts(doc, key, offset=(0.0, 0.0, 0.0)):
    """(library/placeholder file, absolute x, y, z in LDU) of every part reached from ``key``
    (submodels placed with identity rotations, which the test checks on the way)."""
    files = doc["files"]
    out = []
    for kind, _, nums, ref in files[key].lines:
        if kind != 1:
            continue
        pos = tuple(o + v for o, v in zip(offset, nums[:3]))
        r = ref.lower()
        if r in files and files[r].header.get("org") == "Unofficial_Model":
            assert nums[3:] == [1, 0, 0, 0, 1, 0, 0, 0, 1]
            out += _abs_parts(doc, r, pos)
        else:
            out.append((r, *pos))
    return out


def test_semitrailer_is_its_own_submodel_with_the_instructions_parts():
    from pibrick.core.artefacts.instructions import build_instructions

    c = preset_configuration("tractor-semitrailer")
    b = lego_build(c)
    lt = lego_semitrailer(c, b)
    text = ldraw.mpd(c)
    assert text == ldraw.mpd(preset_configuration("tractor-semitrailer"))  # same configuration, same bytes
    doc = validate_mpd(text)
    files = doc["files"]
    main = files[doc["main"]].lines
    # referenced once from the main model, kingpin (the submodel's origin) at the fifth wheel's station
    refs = [nums for kind, _, nums, r in main if kind == 1 and r == "semitrailer.ldr"]
    fifth = next(pm for pm in b.modules if pm.kind == ModuleKind.FIFTH_WHEEL)
    assert lt.kingpin_station_mm == fifth.station_mm
    assert refs == [[2.5 * fifth.station_mm, 0.0, 0.0, 1, 0, 0, 0, 1, 0, 0, 0, 1]]
    # its parts are the instructions' "Semitrailer parts" list (part -> quantity, colours summed)
    listed: dict[str, int] = {}
    for sp in build_instructions(c, b).trailer_parts:
        listed[sp.part] = listed.get(sp.part, 0) + sp.quantity
    by_file = {p.ldraw_file.lower(): p.number for p in parts()}
    sub = {"main": "semitrailer.ldr", "files": files}
    assert {by_file[f]: n for f, n in _expanded_counts(sub).items()} == listed == dict(lt.parts)
    # one step per frame step (4) plus one per axle, each axle file at 2.5 e_j LDU behind the kingpin
    semi = files["semitrailer.ldr"]
    assert semi.steps == 4 + len(lt.axle_offsets_mm)
    axle_refs = [(r, nums[:3]) for kind, _, nums, r in semi.lines if kind == 1 and r.startswith("semitrailer-axle")]
    assert axle_refs == [(f"semitrailer-axle{j}.ldr", [2.5 * e, 0.0, 0.0]) for j, e in enumerate(lt.axle_offsets_mm, 1)]
    for j in range(1, len(lt.axle_offsets_mm) + 1):
        assert files[f"semitrailer-axle{j}.ldr"].steps == 4  # rigid tag axle's 3 steps + hangers
    # kingpin on the fifth wheel: the trailer's kingpin (43093 in its kingpin step) and the fifth
    # wheel's socket (the angle sensor's axle 3705) on the same vertical line, at the fifth wheel's
    # station on the centre line, the kingpin's lower end (8 mm below its centre) on the socket's
    # upper end (16 mm above its centre); LDraw y down, 2.5 LDU per mm
    at = (2.5 * fifth.station_mm, 0.0, 0.0)
    socket = [p for p in _abs_parts(doc, f"{fifth.id}.ldr", at) if p[0] == "3705.dat"]
    kingpin = [p for p in _abs_parts(doc, "semitrailer.ldr", at) if p[0] == "43093.dat"]
    assert len(socket) == 1 and len(kingpin) == 1
    for _, x, _, z in socket + kingpin:
        assert (x, z) == pytest.approx((2.5 * fifth.station_mm, 0.0))
    assert kingpin[0][2] + 2.5 * 8.0 == pytest.approx(socket[0][2] - 2.5 * 16.0)
    # trailer wheels at the snapped axle stations (2 tyres per axle, absolute x = 2.5 (kingpin + e_j))
    tyres = sorted({round(x, 6) for f, x, _, _ in _abs_parts(doc, "semitrailer.ldr") if f == "44309.dat"})
    assert tyres == pytest.approx([2.5 * e for e in lt.axle_offsets_mm])


def test_6x2_tag_mpd_bytes_pinned():
    import hashlib

    # sha256 and line count of the 6x2-tag MPD since the parts are placed as the LDraw library
    # draws them (positions are envelope centres, orientations from each part's own axes; the
    # model checks against the library are in test_model_library.py). A change of these bytes is a
    # change of the model: check it there, then update the figures here.
    text = ldraw.ldraw_text(preset_configuration("6x2-tag"))
    assert len(text.splitlines()) == 254
    assert hashlib.sha256(text).hexdigest() == "df1238743bafcd2405cda714b03b73fe0e081b2d5b0fa51d59b9a80ad2daad0f"
    assert b"semitrailer" not in text and b"73843" not in text


def test_trailer_file_names_are_reserved():
    c = preset_configuration("tractor-semitrailer")
    c = dataclasses.replace(c, modules=c.modules[:-1] + (dataclasses.replace(c.modules[-1], id="semitrailer"),))
    doc = validate_mpd(ldraw.mpd(c))
    assert "semitrailer-2.ldr" in doc["files"] and "semitrailer.ldr" in doc["files"]
    assert doc["files"]["semitrailer.ldr"].header["title"].startswith("Semitrailer ")
