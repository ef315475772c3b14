"""Frames per second of the 3D scene in Debian chromium (software WebGL here), shapes against real meshes.

An in-process scene server (:class:`pibrick.web.scene.service.SceneService` on 127.0.0.1, a
temporary SQLite store, the 6x2-tag preset) and a headless chromium page at 1280x800 (Playwright,
``/usr/bin/chromium``: without a GPU it renders WebGL with SwiftShader, as the tests do). After
the scene has drawn (the results panel shows revision 1, then 5 s), the page counts
``requestAnimationFrame`` callbacks for 3 s (viser renders every frame) twice: idle, then while
the mouse orbits the camera. Modes ``shapes`` (no library) and ``meshes`` (the parts' real LDraw
meshes, the library of ``LDRAWDIR`` or ``PIBRICK_BENCH_LDRAWDIR``) alternate
``PIBRICK_BENCH_ROUNDS`` times (default 2). Prints frames per second and the median frame
interval per mode; the machine's other work moves the figures, so compare the modes of one run.

For scale, each round also draws one synthetic mesh (a wavy square sheet, 0.2 m, of
``PIBRICK_BENCH_SHEET`` triangles, default 60,000; one ``add_mesh_simple`` on a bare viser server)
and counts its frames the same way (idle only).
"""

from __future__ import annotations

import itertools
import os
import statistics
import tempfile
import time
from pathlib import Path

__all__ = ["main"]

_CHROMIUM = "/usr/bin/chromium"
_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]
_COUNT_JS = """() => new Promise(done => { const t = []; const t0 = performance.now();
  function f(now) { t.push(now); if (now - t0 < 3000) requestAnimationFrame(f); else done(t); }
  requestAnimationFrame(f); })"""


def _frames(pw, library) -> list[tuple[str, float, float]]:
    """``(phase, frames per second, median frame interval ms)`` of one page, idle and orbiting."""
    from pibrick.core.config.presets import preset_configuration
    from pibrick.core.config.serialization import configuration_to_dict
    from pibrick.server.storage import open_store
    from pibrick.web.scene.service import SceneService

    out = []
    with tempfile.TemporaryDirectory(prefix="pibrick-bench-fps-") as tmp:
        store = open_store(None, Path(tmp))
        cfg = preset_configuration("6x2-tag")
        stored = store.create(cfg.name, configuration_to_dict(cfg))
        svc = SceneService(lambda: store, host="127.0.0.1", port=0, library=library).start()
        browser = pw.chromium.launch(executable_path=_CHROMIUM, headless=True, args=_ARGS)
        try:
            page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
            page.goto(svc.url(stored.id))
            page.wait_for_selector("canvas[data-engine]", timeout=60_000)
            (session,) = svc.wait_for_sessions(1, timeout=30)
            deadline = time.monotonic() + 60
            while "Revision 1" not in session.gui_results.content and time.monotonic() < deadline:
                time.sleep(0.05)
            page.wait_for_timeout(5000)
            box = page.locator("canvas[data-engine]").first.bounding_box()
            for phase in ("idle", "orbit"):
                if phase == "idle":
                    stamps = page.evaluate(_COUNT_JS)
                else:  # a left drag on the empty canvas orbits the camera: every frame draws anew
                    x0, y0 = box["x"] + 150, box["y"] + box["height"] - 100
                    page.mouse.move(x0, y0)
                    page.mouse.down()
                    pending = page.evaluate_handle(_COUNT_JS)
                    end, k = time.monotonic() + 3.2, 0
                    while time.monotonic() < end:
                        k += 1
                        page.mouse.move(x0 + 4 * (k % 20), y0 - 2 * (k % 10))
                        time.sleep(0.02)
                    page.mouse.up()
                    stamps = pending.json_value()
                gaps = [b - a for a, b in itertools.pairwise(stamps)]
                out.append((phase, len(stamps) / 3.0, statistics.median(gaps) if gaps else float("nan")))
        finally:
            browser.close()
            svc.stop()
            store.close()
    return out


def _sheet(n_triangles: int) -> tuple[object, object]:
    import numpy as np

    side = max(1, round((n_triangles / 2) ** 0.5))
    x = np.linspace(0.0, 0.2, side + 1)
    gx, gy = np.meshgrid(x, x)
    gz = 0.01 * np.sin(gx * 200) * np.cos(gy * 200)
    verts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1).astype(np.float32)
    i, j = np.meshgrid(np.arange(side), np.arange(side))
    a = (j * (side + 1) + i).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + side + 2], 1), np.stack([a, a + side + 2, a + side + 1], 1)])
    return verts, faces.astype(np.uint32)


def _sheet_frames(pw, n_triangles: int) -> float:
    """Frames per second (idle) of one synthetic mesh of ``n_triangles`` on a bare viser server."""
    import viser

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    verts, faces = _sheet(n_triangles)
    srv.scene.add_mesh_simple("/sheet", verts, faces, flat_shading=True, side="double", cast_shadow=False, receive_shadow=False)
    srv.initial_camera.position = (0.3, 0.3, 0.3)
    srv.initial_camera.look_at = (0.1, 0.1, 0.0)
    browser = pw.chromium.launch(executable_path=_CHROMIUM, headless=True, args=_ARGS)
    try:
        page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
        page.goto(f"http://127.0.0.1:{srv.get_port()}/")
        page.wait_for_selector("canvas[data-engine]", timeout=60_000)
        page.wait_for_timeout(5000)
        return len(page.evaluate(_COUNT_JS)) / 3.0
    finally:
        browser.close()
        srv.stop()


def main() -> dict[str, float]:
    from pibrick.server.rendering.ldraw_library import library_at
    from playwright.sync_api import sync_playwright

    root = os.environ.get("PIBRICK_BENCH_LDRAWDIR") or os.environ.get("LDRAWDIR")
    library = library_at(root) if root else None
    if library is None:
        print("no LDraw library (LDRAWDIR): only the shapes are measured")
    rounds = int(os.environ.get("PIBRICK_BENCH_ROUNDS", "2"))
    modes = {"shapes": None} if library is None else {"shapes": None, "meshes": library}
    seen: dict[str, list[tuple[str, float, float]]] = {m: [] for m in modes}
    sheet_n = int(os.environ.get("PIBRICK_BENCH_SHEET", "60000"))
    sheet: list[float] = []
    with sync_playwright() as pw:
        for _ in range(rounds):
            for mode, lib in modes.items():
                seen[mode] += _frames(pw, lib)
            sheet.append(_sheet_frames(pw, sheet_n))
    out: dict[str, float] = {}
    for mode, rows in seen.items():
        for phase in ("idle", "orbit"):
            fps = [r[1] for r in rows if r[0] == phase]
            gap = [r[2] for r in rows if r[0] == phase]
            print(f"{mode:<7} {phase:<6} frames/s {' / '.join(f'{v:.1f}' for v in fps)}   "
                  f"median frame interval {' / '.join(f'{v:.0f}' for v in gap)} ms")
            out[f"{mode}_{phase}_fps"] = statistics.median(fps)
    print(f"one synthetic mesh of {sheet_n} triangles: frames/s {' / '.join(f'{v:.1f}' for v in sheet)}")
    out["sheet_fps"] = statistics.median(sheet)
    return out


if __name__ == "__main__":
    main()
