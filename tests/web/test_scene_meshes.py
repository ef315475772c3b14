"""The 3D scene with the parts' real LDraw meshes (an LDraw library configured) and without.

A real scene server on port 0 against a temporary store, a websocket client as the browser's
(tests/web/test_scene.py); the mesh handles the session added are read from the client's scene
(what viser sends: each ``MeshMessage`` carries the handle's vertices and faces).

Expected geometry comes from outside the scene code:

* the configuration's ``model.mpd`` (:mod:`pibrick.core.artefacts.ldraw`, the file LeoCAD renders):
  every part it places (:func:`~pibrick.core.lego.ldraw_parts.placed_parts`, its world rotation
  and origin in LDU) with its triangles from the library (the pictures' geometry, holes' inner
  triangles left out) or, for a part without an official file, from the MPD's own placeholder
  box; mapped to the scene by ``(x, y, z)_scene = (x, z, -y)_LDraw * 0.4 mm`` (1 LDU = 0.4 mm,
  LDraw y down, the scene's z up, web/scene/scene.py's frame). The scene must hold the same
  triangles (same count, same bounds, the same centroids per axis to 1 um).
* the tyre 44309's own file: its axis of rotation is LDraw z (read from the file),
  so in the scene its mesh spans the file's z extent across the chassis (scene y) and its
  diameter, 43.2 mm (the catalogue's LEGO tyre, the 1:25 scale of the presets:
  1.075 m / 43.2 mm), along and above the ground (scene x and z), centred on its placement.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from pibrick.core.artefacts.ldraw import mpd
from pibrick.core.config.presets import preset_configuration
from pibrick.core.config.serialization import configuration_to_dict
from pibrick.core.lego.build import lego_build
from pibrick.core.lego.catalogue import part
from pibrick.core.lego.geometry import module_design
from pibrick.core.lego.ldraw_parts import mpd_files, placed_parts, read_part
from pibrick.server.rendering.ldraw_pictures import _VIEW, _placed
from pibrick.server.storage import open_store
from pibrick.web.scene.meshes import LDU_M, SCENE_FROM_LDRAW, placed_part_meshes
from pibrick.web.scene.scene import MM, parts_note
from pibrick.web.scene.service import SceneService
from pibrick.web.scene.wsclient import SceneWsClient

_SHAPE = re.compile(r"^/(chassis/[^/]+(/motor)?|frame)/p\d+$")  # a simplified shape's node name


def _results_of(revision):
    return lambda m: f"**Revision {revision}**" in str(m.get("updates", {}).get("_markdown", ""))


@pytest.fixture
def store(tmp_path):
    s = open_store(None, tmp_path)
    yield s
    s.close()


def _open(store, preset, library):
    cfg = preset_configuration(preset)
    stored = store.create(cfg.name, configuration_to_dict(cfg))
    svc = SceneService(lambda: store, host="127.0.0.1", port=0, poll_interval_s=0.05, library=library).start()
    client = SceneWsClient(svc.port, stored.id).connect()
    (session,) = svc.wait_for_sessions(1)
    client.wait_for(_results_of(1), timeout=60)  # the results come first, the drawing after them
    deadline = time.monotonic() + 30
    while session.revision != 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    _quiet(client)
    return svc, client, session, cfg


def _quiet(client, for_s=0.3, timeout=30.0):
    """Wait until the client received nothing for ``for_s`` (the first drawing has arrived)."""
    deadline = time.monotonic() + timeout
    n, since = client.count(), time.monotonic()
    while time.monotonic() - since < for_s and time.monotonic() < deadline:
        time.sleep(0.02)
        if client.count() != n:
            n, since = client.count(), time.monotonic()


def _world_triangles(session, prefixes):
    """Scene triangles (n, 3, 3) of every mesh handle under ``prefixes``, with the positions of
    their ancestors added (the scene's nodes translate, they do not rotate)."""
    handles = session.client.scene._handle_from_node_name  # viser's registry of the client's nodes
    out = []
    for name, h in list(handles.items()):
        if not name.startswith(prefixes) or type(h).__name__ != "MeshHandle":
            continue
        offset = np.zeros(3)
        parts = name.split("/")
        for k in range(2, len(parts) + 1):
            node = handles.get("/".join(parts[:k]))
            if node is not None:
                assert np.allclose(node.wxyz, (1, 0, 0, 0))
                offset += np.asarray(node.position, dtype=float)
        out.append(np.asarray(h.vertices, dtype=float)[np.asarray(h.faces)] + offset)
    return np.concatenate(out)


def _mpd_triangles(cfg, lib):
    """Scene triangles of every part model.mpd places (module docstring)."""
    text = mpd(cfg)
    embedded = mpd_files(text)
    out = []
    for ref in placed_parts(text):
        key = ref.name.lower()
        if key in embedded:  # a placeholder box the MPD carries itself
            tris = read_part(key, lambda n: embedded.get(n.lower())).triangles
        else:
            tris = lib.picture_mesh(ref.name).triangles
        world = tris @ ref.matrix.T + ref.position
        out.append(world @ SCENE_FROM_LDRAW.T * LDU_M)
    return np.concatenate(out)


def test_with_a_library_the_scene_holds_the_triangles_of_every_part_of_the_ldraw_model(store, ldraw_library):
    svc, client, session, cfg = _open(store, "6x2-tag", ldraw_library)
    try:
        got = _world_triangles(session, ("/chassis/", "/frame/"))
        expected = _mpd_triangles(cfg, ldraw_library)
        # 6x2-tag: every part of model.mpd is drawn (frame beams, pins, end beams, 4 modules)
        assert len(got) == len(expected) > 100_000
        lo, hi = got.reshape(-1, 3).min(axis=0), got.reshape(-1, 3).max(axis=0)
        assert np.allclose(lo, expected.reshape(-1, 3).min(axis=0), atol=1e-6)
        assert np.allclose(hi, expected.reshape(-1, 3).max(axis=0), atol=1e-6)
        for k in range(3):  # the same triangles: their centroids agree per axis (float32 scene, 4-decimal MPD)
            assert np.allclose(np.sort(got.mean(axis=1)[:, k]), np.sort(expected.mean(axis=1)[:, k]), atol=1e-6)
        # no simplified shapes beside the meshes, and the panel says which parts are drawn
        names = set(session.client.scene._handle_from_node_name)
        assert not [n for n in names if _SHAPE.match(n)]
        assert "/chassis/drive/motor/parts/c0" in names and "/frame/beams/c0" in names
        assert session.gui_parts.content == parts_note(ldraw_library)
        assert "real LDraw meshes" in session.gui_parts.content
    finally:
        client.close()
        svc.stop()


def test_a_tyre_mesh_spans_its_ldraw_width_across_the_chassis_and_its_diameter_on_the_ground(ldraw_library):
    cfg = preset_configuration("6x2-tag")
    build = lego_build(cfg)
    pm = next(p for p in build.modules if p.id == "front")
    tyres = [p for p in module_design(build, pm).parts if p.part == "44309"]
    assert len(tyres) == 2
    f_lo, f_hi = read_part(part("44309").ldraw_file, ldraw_library.source).bounds  # the full file
    width_ldu = f_hi[2] - f_lo[2]
    for tyre in tyres:
        (nm,) = placed_part_meshes(ldraw_library, tyre)  # one colour: black rubber
        assert nm.rgb == (0x1B, 0x2A, 0x34)  # LDConfig.ldr's black (colour 0)
        lo, hi = nm.bounds
        assert hi[1] - lo[1] == pytest.approx(width_ldu * LDU_M, abs=1e-6)
        assert hi[0] - lo[0] == pytest.approx(0.0432, abs=0.5e-3)
        assert hi[2] - lo[2] == pytest.approx(0.0432, abs=0.5e-3)
        # centred on the placement (catalogue x rear, y down, z right -> scene x, -z, y), mm
        centre = 0.5 * (lo + hi)
        assert centre == pytest.approx((tyre.x_mm * MM, tyre.z_mm * MM, -tyre.y_mm * MM), abs=0.3e-3)


def test_the_scene_meshes_are_the_instruction_pictures_triangles(ldraw_library):
    cfg = preset_configuration("6x2-tag")
    build = lego_build(cfg)
    for pm in build.modules:
        for p in module_design(build, pm).parts:
            view, _ = _placed(ldraw_library, p, (0.0, 0.0, 0.0))  # the pictures' triangles in view coordinates
            tris = view.transpose(2, 1, 0) @ _VIEW  # back to the world (LDU): _VIEW is orthonormal
            want = tris @ SCENE_FROM_LDRAW.T * LDU_M
            got = np.concatenate([nm.vertices[nm.faces] for nm in placed_part_meshes(ldraw_library, p)])
            assert len(got) == len(want)
            for k in range(3):
                assert np.allclose(np.sort(got.mean(axis=1)[:, k]), np.sort(want.mean(axis=1)[:, k]), atol=1e-6)


def test_a_drag_with_meshes_moves_the_module_node_and_resends_no_module_mesh(store, ldraw_library):
    svc, client, session, _ = _open(store, "6x2-tag", ldraw_library)
    try:
        done = []
        session._on_change = lambda s, o: done.append(o) if o.phase == "end" else None
        n = client.count()
        client.drag("/chassis/drive", [0.104])
        deadline = time.monotonic() + 10
        while not done and time.monotonic() < deadline:
            time.sleep(0.01)
        assert done and done[0].position_mm == 104.0 and done[0].saved_revision == 2
        client.wait_for(_results_of(2), start=n)
        sent = [m for _, m in client.messages[n:]]
        assert not [m for m in sent if m.get("type") == "MeshMessage" and str(m.get("name", "")).startswith("/chassis/")]
        # the module's node (its gizmo, the parts its children) is where the drag left it
        assert session.handles["drive"].position[0] == pytest.approx(0.104)
        stations = {m["id"]: m["station_m"] for m in store.get(session.config_id).document["modules"]}
        assert stations["drive"] == pytest.approx(0.104 * 25.0)  # k_l = 25 for the presets
    finally:
        client.close()
        svc.stop()


def test_with_a_library_the_trailer_is_drawn_as_meshes_under_its_groups(store, ldraw_library):
    svc, client, session, _ = _open(store, "tractor-semitrailer", ldraw_library)
    try:
        names = set(session.client.scene._handle_from_node_name)
        for group in ("/trailer/frame", "/trailer/kingpin", "/trailer/axle1", "/trailer/axle2", "/trailer/axle3"):
            assert f"{group}/c0" in names
        assert not [n for n in names if re.match(r"^/trailer/.*/(p\d+|hanger_[lr])$", n)]
    finally:
        client.close()
        svc.stop()


def test_without_a_library_the_scene_keeps_the_shapes_and_says_so(store):
    svc, client, session, _ = _open(store, "6x2-tag", None)
    try:
        handles = session.client.scene._handle_from_node_name
        assert type(handles["/chassis/tag/p0"]).__name__ in ("BoxHandle", "MeshHandle")
        assert [n for n in handles if _SHAPE.match(n) and n.startswith("/frame/")]
        assert not any("/parts" in n or n.startswith("/frame/beams") for n in handles)
        assert "simplified shapes" in session.gui_parts.content and "LDRAWDIR" in session.gui_parts.content
        assert session.gui_parts_mode is None  # nothing to choose without a library
    finally:
        client.close()
        svc.stop()


def test_the_app_gives_its_scene_the_library_of_its_ldrawdir_setting(tmp_path, ldraw_dir):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient
    from pibrick.server.app import create_app
    from pibrick.server.settings import Settings

    on = create_app(Settings(data_dir=tmp_path / "a", scene_enabled=True, scene_port=0, ldraw_dir=ldraw_dir))
    with TestClient(on, base_url="http://127.0.0.1"):
        assert on.state.scene.library is not None and on.state.scene.library.root == ldraw_dir
    off = create_app(Settings(data_dir=tmp_path / "b", scene_enabled=True, scene_port=0, ldraw_dir=None))
    with TestClient(off, base_url="http://127.0.0.1"):
        assert off.state.scene.library is None
    empty = tmp_path / "not-a-library"  # a folder without parts/: the shapes
    empty.mkdir()
    bad = create_app(Settings(data_dir=tmp_path / "c", scene_enabled=True, scene_port=0, ldraw_dir=empty))
    with TestClient(bad, base_url="http://127.0.0.1"):
        assert bad.state.scene.library is None


def test_the_panel_switches_between_the_real_parts_and_the_shapes(store, ldraw_library):
    svc, client, session, _ = _open(store, "6x2-tag", ldraw_library)
    try:
        handles = session.client.scene._handle_from_node_name
        assert session.gui_parts_mode is not None and session.gui_parts_mode.value == "real parts"
        session.set_parts(False)
        assert "/chassis/tag/p0" in handles and "/frame/p0" in handles
        assert not [n for n in handles if "/parts/" in n or n.startswith("/frame/beams")]
        assert "simplified shapes" in session.gui_parts.content
        assert session.position_mm == {"front": 0.0, "drive": 120.0, "tag": 176.0, "ev3": 48.0}  # nothing moved
        session.set_parts(True)
        assert "/chassis/tag/parts/c0" in handles and "/frame/beams/c0" in handles
        assert not [n for n in handles if _SHAPE.match(n)]
        assert session.gui_parts.content == parts_note(ldraw_library)
    finally:
        client.close()
        svc.stop()
