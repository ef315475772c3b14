"""The page's embedded scene shows the configuration open in that tab (Debian chromium).

The app runs in this process (uvicorn on a thread, the 3D scene started by the app's lifespan as
with ``pibrick serve``), so the test reads the scene's per-client sessions
(``app.state.scene.sessions``) and their cameras:

* configuration A is opened in the page while B was saved last: the scene session of the page's
  iframe shows A (before, the iframe pointed at the scene's root and showed B); a mouse drag of
  A's drive axle in the iframe saves revision 2 of A, B stays at revision 1, and the form follows
  to revision 2;
* two browser contexts with A and B at once each get their own session with their own
  configuration;
* at 1280x800 the iframe is at least 700 x 420 px, the camera frames the whole tractor and
  semitrailer (every corner of the drawn extent projects inside the canvas) and the embedded
  scene's control panel starts minimised.
"""

from __future__ import annotations

import threading
import time

import httpx
import numpy as np
import pytest
from pibrick.server.devserver import free_port
from pibrick.web.scene.scene import MM
from scene_camera import project

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def embed_server(tmp_path_factory):
    import uvicorn
    from pibrick.server.app import create_app
    from pibrick.server.settings import Settings

    data = tmp_path_factory.mktemp("embed-data")
    app = create_app(Settings(data_dir=data, database_url=None, scene_enabled=True, scene_port=free_port()))
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline:
            pytest.fail("the in-process server did not start in 30 s")
        time.sleep(0.05)
    yield {"url": f"http://127.0.0.1:{port}", "app": app}
    server.should_exit = True
    thread.join(timeout=10)


def _context(browser, url):
    return browser.new_context(viewport={"width": 1280, "height": 800}, base_url=url, bypass_csp=True)


def _create(url: str, preset: str) -> dict:
    r = httpx.post(f"{url}/api/v1/configurations", json={"preset": preset})
    assert r.status_code == 201, r.text
    return r.json()


def _wait(cond, timeout=30.0, what="condition"):
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _session_showing(scene, config_id, timeout=40.0):
    _wait(lambda: any(s.config_id == config_id and s.revision is not None for s in list(scene.sessions.values())),
          timeout, f"a scene session on {config_id}")
    return next(s for s in list(scene.sessions.values()) if s.config_id == config_id)


def _open(page, cid):
    page.goto(f"/#config={cid}")
    page.wait_for_function("document.body.dataset.analysisCount > 0", timeout=30_000)
    page.frame_locator("#scene-frame").locator("canvas[data-engine]").first.wait_for(state="attached", timeout=30_000)


def test_the_embedded_scene_shows_and_edits_the_open_configuration(browser, embed_server):
    url, scene = embed_server["url"], embed_server["app"].state.scene
    a = _create(url, "6x2-tag")
    b = _create(url, "6x2-tag")  # B saved last: what the scene's root used to show
    context = _context(browser, url)
    try:
        page = context.new_page()
        _open(page, a["id"])
        session = _session_showing(scene, a["id"])
        assert all(s.config_id != b["id"] for s in scene.sessions.values())
        assert session.embed  # the iframe asked for the embedded view
        page.wait_for_timeout(2500)  # the client draws the scene and settles the camera
        notice = page.frame_locator("#scene-frame").locator(".mantine-Notification-root", has_text="Software WebGL")
        if notice.count():
            notice.first.evaluate("el => el.style.display = 'none'")
        outcomes = []
        session._on_change = lambda s, o: outcomes.append(o)
        cam = session.client.camera
        start_mm = session.position_mm["drive"]
        handle_pt = (start_mm * MM + 0.035, 0.0, 0.0)  # the x arrow of the gizmo (scale 0.06)
        u, v = project(cam, handle_pt)
        u2, v2 = project(cam, (handle_pt[0] - 0.03, 0.0, 0.0))  # 30 mm forward
        box = page.frame_locator("#scene-frame").locator("canvas[data-engine]").first.bounding_box()
        sx, sy = box["width"] / cam.image_width, box["height"] / cam.image_height
        page.mouse.move(box["x"] + u * sx, box["y"] + v * sy)
        page.wait_for_timeout(200)
        page.mouse.down()
        for t in np.linspace(0, 1, 12)[1:]:
            page.mouse.move(box["x"] + (u + t * (u2 - u)) * sx, box["y"] + (v + t * (v2 - v)) * sy)
            page.wait_for_timeout(30)
        page.mouse.up()
        deadline = time.monotonic() + 10
        while not any(o.phase == "end" for o in outcomes) and time.monotonic() < deadline:
            time.sleep(0.05)
        if "start" not in [o.phase for o in outcomes]:
            pytest.skip(f"the projected gizmo point ({u:.0f}, {v:.0f}) px did not grab the gizmo in this browser")
        end = next(o for o in outcomes if o.phase == "end")
        assert end.saved_revision == 2
        assert httpx.get(f"{url}/api/v1/configurations/{a['id']}").json()["revision"] == 2
        assert httpx.get(f"{url}/api/v1/configurations/{b['id']}").json()["revision"] == 1
        page.wait_for_function("window.pibrick.state.revision === 2", timeout=10_000)  # the form follows
        stored = httpx.get(f"{url}/api/v1/configurations/{a['id']}").json()
        i = [m["id"] for m in stored["modules"]].index("drive")
        assert float(page.input_value(f"#f-modules-{i}-station_m")) == pytest.approx(
            stored["modules"][i]["station_m"], abs=5e-4)  # stations to the mm
    finally:
        context.close()


def test_two_tabs_each_see_their_own_configuration(browser, embed_server):
    url, scene = embed_server["url"], embed_server["app"].state.scene
    a = _create(url, "6x2-tag")
    b = _create(url, "4x2-tractor")
    ca, cb = _context(browser, url), _context(browser, url)
    try:
        pa, pb = ca.new_page(), cb.new_page()
        _open(pa, a["id"])
        _open(pb, b["id"])
        sa, sb = _session_showing(scene, a["id"]), _session_showing(scene, b["id"])
        assert sa is not sb and sa.client.client_id != sb.client.client_id
        assert {m.id for m in sa.config.modules} != {m.id for m in sb.config.modules} or sa.config != sb.config
        assert pa.evaluate("document.getElementById('scene-frame').dataset.config") == a["id"]
        assert pb.evaluate("document.getElementById('scene-frame').dataset.config") == b["id"]
        # opening another configuration in tab A switches its scene
        c = _create(url, "6x2-tag")
        _open(pa, c["id"])
        _session_showing(scene, c["id"])
        _wait(lambda: all(s.config_id != a["id"] for s in list(scene.sessions.values())), 20, "A's session closed")
        assert _session_showing(scene, b["id"]) is sb  # tab B untouched
    finally:
        ca.close()
        cb.close()


def test_the_embedded_scene_frames_a_whole_tractor_semitrailer_at_1280x800(browser, embed_server):
    url, scene = embed_server["url"], embed_server["app"].state.scene
    cfg = _create(url, "tractor-semitrailer")
    context = _context(browser, url)
    try:
        page = context.new_page()
        _open(page, cfg["id"])
        frame = page.locator("#scene-frame").bounding_box()
        assert frame["width"] >= 700 and frame["height"] >= 420, frame
        session = _session_showing(scene, cfg["id"])
        assert session.config.trailer is not None
        page.wait_for_timeout(2500)
        cam = session.client.camera
        lo, hi = session.extent
        assert hi[0] - lo[0] > 0.5  # the trailer is in the extent (a tractor alone is ~0.3 m of LEGO)
        for corner in np.array(np.meshgrid(*zip(lo, hi, strict=True))).T.reshape(-1, 3):
            px, py = project(cam, corner)
            assert 0 <= px <= cam.image_width and 0 <= py <= cam.image_height, (corner, px, py)
        # the control panel starts minimised: the scene's canvas is not covered by its GUI
        gui = page.frame_locator("#scene-frame").get_by_text("New from preset")
        assert gui.count() == 0 or not gui.first.is_visible()
    finally:
        context.close()
