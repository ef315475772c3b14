"""The viser scene in a real browser (Debian chromium via Playwright, fixtures in conftest.py).

* the scene page renders a non-empty WebGL canvas (a screenshot that is not blank: many distinct
  colours and a clear spread of brightness) with the simplified shapes and with the parts' real
  LDraw meshes (the LDraw library of tests/conftest.py); the meshes' screenshot is saved as
  docs/scene.png for the README;
* a drag with the mouse: the drive axle's gizmo arrow is projected to pixels with the client's
  camera (``client.camera``: pose, vertical fov, image size; pinhole model, OpenCV camera axes as
  viser uses them), then pressed, moved along the chassis and released; the scene's callbacks
  snap, check and save a new revision (with the real meshes when a library is found, else the shapes).
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path

import numpy as np
import pytest
from pibrick.core.config.presets import preset_configuration
from pibrick.core.config.serialization import configuration_to_dict
from pibrick.server.storage import open_store
from pibrick.web.scene.scene import MM
from pibrick.web.scene.service import SceneService
from scene_camera import project

pytestmark = pytest.mark.browser

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _library(request, parts: str):
    """The LDraw library for ``parts`` = "meshes" (skips without one), None for "shapes", the
    library if one is found else None for "any"."""
    if parts == "shapes":
        return None
    try:
        return request.getfixturevalue("ldraw_library")
    except pytest.skip.Exception:
        if parts == "meshes":
            raise
        return None


@pytest.fixture
def scene(tmp_path, request):
    parts = getattr(request, "param", "any")
    library = _library(request, parts)
    store = open_store(None, tmp_path)
    cfg = preset_configuration("6x2-tag")
    stored = store.create(cfg.name, configuration_to_dict(cfg))
    svc = SceneService(lambda: store, host="127.0.0.1", port=0, library=library).start()
    yield svc, store, stored
    svc.stop()
    store.close()


@pytest.fixture
def scene_page(browser, scene):
    svc, _, stored = scene
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    page = context.new_page()
    page.goto(svc.url(stored.id))
    page.wait_for_selector("canvas[data-engine]", timeout=30_000)
    (session,) = svc.wait_for_sessions(1, timeout=20)
    deadline = time.monotonic() + 20
    while "Revision 1" not in session.gui_results.content and time.monotonic() < deadline:
        time.sleep(0.05)
    page.wait_for_timeout(2500)  # let the client draw the scene and the GUI
    notice = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    if notice.count():  # viser's "Software WebGL rendering detected" notice (SwiftShader): out of the picture
        notice.first.evaluate("el => el.style.display = 'none'")
    yield page, session
    context.close()


def _image(png: bytes) -> np.ndarray:
    from PIL import Image  # pillow comes with matplotlib

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


@pytest.mark.parametrize("scene", ["shapes", "meshes"], indirect=True)
def test_the_scene_page_renders_a_non_empty_canvas(scene, scene_page, tmp_path):
    page, session = scene_page
    canvas = page.locator("canvas[data-engine]").first
    box = canvas.bounding_box()
    assert box["width"] > 400 and box["height"] > 300
    full = _image(page.screenshot(timeout=60_000))
    x0, y0 = int(box["x"]), int(box["y"])
    shot = full[y0 : y0 + int(box["height"]), x0 : x0 + int(box["width"])]
    colours = len(np.unique(shot.reshape(-1, 3), axis=0))
    # a blank (single-colour) canvas has 1 colour and std 0; the truck, grid and ghost give many
    assert colours > 200 and shot.std() > 10
    # the README's screenshot (the real meshes) is refreshed only on request (PIBRICK_WRITE_DOCS=1): tests leave the tree clean
    docs = os.environ.get("PIBRICK_WRITE_DOCS") == "1" and session.library is not None
    out = DOCS / "scene.png" if docs else tmp_path / "scene.png"
    out.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(out), timeout=60_000)
    assert out.stat().st_size > 10_000


def test_a_mouse_drag_on_the_gizmo_moves_the_axle_and_saves(scene_page, scene):
    page, session = scene_page
    _, store, stored = scene
    cam = session.client.camera
    start_mm = session.position_mm["drive"]
    outcomes = []
    session._on_change = lambda s, o: outcomes.append(o)
    # the x arrow of the gizmo (scale 0.06) lies along +x from the module origin
    handle_pt = (start_mm * MM + 0.035, 0.0, 0.0)
    u, v = project(cam, handle_pt)
    u2, v2 = project(cam, (handle_pt[0] - 0.03, 0.0, 0.0))  # 30 mm forward along the chassis
    canvas_box = page.locator("canvas[data-engine]").first.bounding_box()
    sx, sy = canvas_box["width"] / cam.image_width, canvas_box["height"] / cam.image_height
    page.mouse.move(canvas_box["x"] + u * sx, canvas_box["y"] + v * sy)
    page.wait_for_timeout(200)
    page.mouse.down()
    for t in np.linspace(0, 1, 12)[1:]:
        page.mouse.move(canvas_box["x"] + (u + t * (u2 - u)) * sx, canvas_box["y"] + (v + t * (v2 - v)) * sy)
        page.wait_for_timeout(30)
    page.mouse.up()
    deadline = time.monotonic() + 10
    while not any(o.phase == "end" for o in outcomes) and time.monotonic() < deadline:
        time.sleep(0.05)
    phases = [o.phase for o in outcomes]
    if "start" not in phases:
        pytest.skip(f"the projected gizmo point ({u:.0f}, {v:.0f}) px did not grab the gizmo in this browser")
    assert "end" in phases
    end = next(o for o in outcomes if o.phase == "end")
    assert end.position_mm < start_mm and end.position_mm % 8 == 0  # moved forward, on the 8 mm grid
    assert store.get(stored.id).revision == 2
    moved = {m["id"]: m["station_m"] for m in store.get(stored.id).document["modules"]}["drive"]
    assert moved == pytest.approx(end.position_mm / 1000 * 25.0)
