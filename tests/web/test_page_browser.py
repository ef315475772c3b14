"""The configurator in a real browser: Debian chromium (Playwright) against a real server process.

Each test drives the page as an engineer would (keyboard or mouse) and checks the outcome through
the REST API, not only on the page: a created configuration is listed by the API, a save is a new
stored revision, downloads answer the media type the OpenAPI document declares.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import httpx
import pytest

PlaywrightTimeout = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed").TimeoutError

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]


def _analyses(page) -> int:
    return int(page.evaluate("Number(document.body.dataset.analysisCount || 0)"))


def _wait_analysis_after(page, count: int) -> None:
    page.wait_for_function(f"Number(document.body.dataset.analysisCount || 0) > {count}", timeout=10_000)


def _open_new(page, preset: str = "6x2-tag") -> str:
    """Create a configuration from ``preset`` in the page; returns its id."""
    page.goto("/")
    page.wait_for_selector("body[data-ready='1']")
    before = _analyses(page)
    page.select_option("#preset-select", preset)
    page.click("#create-from-preset")
    _wait_analysis_after(page, before)
    return page.evaluate("window.pibrick.state.id")


def test_page_loads_and_works_without_console_errors(scene_page, live_server):
    page = scene_page  # with the real 3D scene in its iframe
    page.goto("/")
    page.wait_for_selector("body[data-ready='1']")
    assert page.title().startswith("pibrick")
    _open_new(page, "4x2-tractor")
    page.fill("#f-steer_deg", "4")
    page.wait_for_timeout(1200)  # debounced analysis and two revision polls
    assert page.errors.unexpected() == []
    # every form control has a label
    unlabelled = page.evaluate("""[...document.querySelectorAll('#config-form input, #config-form select')]
        .filter(e => !document.querySelector(`label[for="${e.id}"]`)).map(e => e.id)""")
    assert unlabelled == []


def test_create_from_preset_with_the_keyboard(page, live_server):
    page.goto("/")
    page.wait_for_selector("body[data-ready='1']")
    page.focus("#preset-select")
    page.keyboard.press("End")  # last preset
    chosen = page.eval_on_selector("#preset-select", "s => s.value")
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.id") == "create-from-preset"
    page.keyboard.press("Enter")
    page.wait_for_function("document.body.dataset.analysisCount > 0")
    cid = page.evaluate("window.pibrick.state.id")
    stored = httpx.get(f"{live_server['url']}/api/v1/configurations/{cid}").json()
    assert stored["revision"] == 1
    assert page.input_value("#f-name") == stored["name"]
    assert page.input_value("#f-truck-mass_kg") == f"{stored['truck']['mass_kg']:g}"
    assert page.locator("#modules fieldset.module").count() == len(stored["modules"])
    listed = httpx.get(f"{live_server['url']}/api/v1/configurations", params={"search": stored["name"]}).json()
    assert cid in [c["id"] for c in listed]
    assert chosen  # the keyboard picked a preset


def test_changing_a_station_updates_the_results(page, live_server):
    _open_new(page, "6x2-tag")
    pi_before = page.inner_text("#r-pi")
    before = _analyses(page)
    page.fill("#f-modules-1-station_m", "2.8")  # the drive axle, module 2
    _wait_analysis_after(page, before)
    assert page.inner_text("#r-pi") != pi_before
    # the numbers shown are the server's for the edited configuration
    doc = page.evaluate("window.pibrick.state.doc")
    assert doc["modules"][1]["station_m"] == 2.8
    expected = httpx.post(f"{live_server['url']}/api/v1/configurations/analysis", json=doc).json()
    us = expected["scale_model_speed_mps"]
    assert page.inner_text("#r-speed").startswith(f"{float(f'{us:.3g}'):g} m/s")  # model speeds: 3 digits
    assert page.evaluate("document.body.dataset.dirty") == "1"
    # the three plots are drawn with two curves each
    for plot in ("#plot-frequency", "#plot-radius", "#plot-yaw-gain"):
        assert page.locator(f"{plot} path[data-series]").count() == 2


def test_choosing_the_linear_tyre_law_enables_its_coefficient_and_changes_the_analysis(page, live_server):
    _open_new(page, "6x2-tag")
    assert page.input_value("#f-truck-tyre") == "truck-335-65r22.5"
    assert page.is_disabled("#f-truck-cornering_coefficient_per_rad")  # not used by this law
    count = _analyses(page)
    page.select_option("#f-truck-tyre", "linear")
    _wait_analysis_after(page, count)
    assert page.is_enabled("#f-truck-cornering_coefficient_per_rad")
    doc = page.evaluate("window.pibrick.state.doc")
    assert doc["truck"]["tyre"] == "linear" and page.evaluate("document.body.dataset.dirty") == "1"
    # the page shows the server's answer for the linear law: the estimated stiffnesses differ
    url = f"{live_server['url']}/api/v1/configurations/analysis"
    linear = httpx.post(url, json=doc).json()
    tyre = httpx.post(url, json={**doc, "truck": {**doc["truck"], "tyre": "truck-335-65r22.5"}}).json()
    assert linear["scale_model_speed_mps"] != tyre["scale_model_speed_mps"]
    us = linear["scale_model_speed_mps"]
    assert page.inner_text("#r-speed").startswith(f"{float(f'{us:.3g}'):g} m/s")


def test_module_add_reorder_remove(page, live_server):
    _open_new(page, "6x2-tag")
    ids = lambda: page.evaluate("window.pibrick.state.doc.modules.map(m => m.id)")
    start = ids()
    page.select_option("#add-kind", "ballast")
    page.click("#add-module")
    assert ids() == start + ["ballast"]
    assert page.evaluate("document.activeElement.id") == f"f-modules-{len(start)}-station_m"
    page.click(f"[data-action='up'][data-index='{len(start)}']")
    assert ids() == start[:-1] + ["ballast", start[-1]]
    page.click(f"[data-action='remove'][data-index='{len(start) - 1}']")
    assert ids() == start
    before = _analyses(page)
    _wait_analysis_after(page, before - 1)


def test_bad_values_show_the_message_next_to_the_field(page, live_server):
    _open_new(page, "6x2-tag")
    # a station off the chassis: the server's 422 loc ["body", "modules", 2, "station_m"]
    page.fill("#f-modules-2-station_m", "9")
    msg = page.locator("#e-f-modules-2-station_m")
    msg.wait_for(state="visible")
    page.wait_for_function("document.getElementById('e-f-modules-2-station_m').textContent.includes('chassis')")
    assert page.get_attribute("#f-modules-2-station_m", "aria-invalid") == "true"
    assert page.locator("#results.stale").count() == 1
    # the message sits in the same field box as the input
    assert page.evaluate("document.getElementById('e-f-modules-2-station_m').parentElement"
                         " === document.getElementById('f-modules-2-station_m').parentElement")
    # NaN never leaves the page: the field says so
    page.fill("#f-truck-mass_kg", "NaN")
    assert "finite number" in page.inner_text("#e-f-truck-mass_kg")
    # a value outside the schema bounds: pydantic's message at truck.mass_kg
    page.fill("#f-truck-mass_kg", "10")
    page.wait_for_function("document.getElementById('e-f-truck-mass_kg').textContent.includes('500')")
    # fixing both clears the messages and the results come back
    before = _analyses(page)
    page.fill("#f-truck-mass_kg", "9841")
    page.fill("#f-modules-2-station_m", "4.37")
    _wait_analysis_after(page, before)
    assert page.inner_text("#e-f-modules-2-station_m") == "" and page.inner_text("#e-f-truck-mass_kg") == ""
    assert page.errors.unexpected(allowed_statuses=(422,)) == []


def test_save_creates_a_revision(page, live_server):
    cid = _open_new(page, "6x4")
    page.fill("#f-name", "6x4 saved from the page")
    page.fill("#f-modules-1-station_m", "3.3")
    page.click("#save")
    page.wait_for_function("document.body.dataset.revision === '2'")
    revs = httpx.get(f"{live_server['url']}/api/v1/configurations/{cid}/revisions").json()
    assert [r["revision"] for r in revs] == [1, 2]
    stored = httpx.get(f"{live_server['url']}/api/v1/configurations/{cid}").json()
    assert stored["name"] == "6x4 saved from the page" and stored["modules"][1]["station_m"] == 3.3
    assert "Saved revision 2" in page.inner_text("#save-state")
    assert page.evaluate("document.body.dataset.dirty") == "0"


def test_second_save_from_a_stale_tab_shows_the_conflict(page, make_page, live_server):
    cid = _open_new(page, "4x2-tractor")
    other = make_page()
    other.goto(f"/#config={cid}")
    other.wait_for_function("document.body.dataset.analysisCount > 0")
    other.fill("#f-steer_deg", "3")  # unsaved edits in the second tab
    page.fill("#f-steer_deg", "6")
    page.click("#save")
    page.wait_for_function("document.body.dataset.revision === '2'")
    other.click("#save")
    other.locator("#conflict").wait_for(state="visible")
    text = other.inner_text("#conflict-text")
    assert "revision 2" in text and "revision 1" in text
    assert httpx.get(f"{live_server['url']}/api/v1/configurations/{cid}").json()["steer_deg"] == 6
    other.click("#conflict-reload")
    other.wait_for_function("document.body.dataset.revision === '2'")
    assert other.input_value("#f-steer_deg") == "6"
    assert page.errors.unexpected() == []
    assert other.errors.unexpected(allowed_statuses=(412,)) == []


def test_a_save_elsewhere_reloads_the_clean_form(page, live_server):
    """Page and scene stay in step: a save through the API (what a drag in the scene does)
    shows up in the page within one poll interval plus a round trip."""
    cid = _open_new(page, "6x2-tag")
    url = f"{live_server['url']}/api/v1/configurations/{cid}"
    doc = httpx.get(url).json()
    doc["modules"][1]["station_m"] = 3.2
    t0 = time.perf_counter()
    assert httpx.put(url, json=doc, headers={"If-Match": "1"}).status_code == 200
    page.wait_for_function("document.body.dataset.revision === '2'", timeout=5000, polling=10)
    lag_s = time.perf_counter() - t0
    assert page.input_value("#f-modules-1-station_m") == "3.2"
    # expected: up to one poll interval (500 ms) + the revision GET + the configuration GET + render;
    # the bound leaves room for a machine shared with other test runs
    assert lag_s < 2.0
    med = page.evaluate("(() => { const t = window.pibrick.state.pollTimes.slice().sort((a, b) => a - b);"
                        " return t[Math.floor(t.length / 2)]; })()")
    print(f"\nsave elsewhere -> page updated in {lag_s * 1000:.0f} ms; poll round trip median {med:.1f} ms")


def test_download_links_answer_the_declared_content_types(page, live_server):
    _open_new(page, "6x2-tag")
    page.wait_for_selector("#downloads a[data-artefact]")
    spec = httpx.get(f"{live_server['url']}/openapi.json").json()
    registered = {p.rsplit("/", 1)[1] for p, item in spec["paths"].items()
                  if p.startswith("/api/v1/configurations/{config_id}/") and "artefacts" in item.get("get", {}).get("tags", [])}
    links = page.eval_on_selector_all(
        "#downloads a[data-artefact]", "as => as.map(a => [a.dataset.artefact, a.getAttribute('href'), a.dataset.mediaType])")
    assert {name for name, _, _ in links} == registered and "analysis" in registered
    for name, href, media in links:
        r = page.request.get(href, timeout=120_000)  # a first PDF render takes seconds on a busy machine
        assert r.status == 200, (name, r.status, r.text()[:300])
        assert r.headers["content-type"].split(";")[0] == (media or "application/json").split(";")[0], name
        assert len(r.body()) > 0


@pytest.mark.parametrize(("width", "height", "name"), [(1280, 800, "configurator.png"), (1920, 1080, "configurator-1920x1080.png")],
                         ids=["1280x800", "1920x1080"])
def test_screenshot(scene_page, live_server, tmp_path, width, height, name):
    page = scene_page
    page.set_viewport_size({"width": width, "height": height})
    cid = httpx.post(f"{live_server['url']}/api/v1/configurations", json={"preset": "tractor-semitrailer"}).json()["id"]
    page.goto(f"/#config={cid}")  # opened by its link: no clicks while the scene renders
    page.wait_for_function("document.body.dataset.analysisCount > 0", timeout=30_000)
    page.wait_for_selector("#plot-radius path[data-series]", state="attached")
    if page.locator("#scene-frame").count():
        # the scene is another helper's (tests/web/test_scene.py checks its canvas); here only give
        # it time to draw for the picture, and take the picture of the page either way
        try:
            page.frame_locator("#scene-frame").locator("canvas").first.wait_for(state="attached", timeout=20_000)
            page.wait_for_timeout(6000)  # the scene loads its configuration, frames it and fades in
            # viser's "Software WebGL rendering detected" notice (headless chromium has no GPU)
            # would cover the truck in the picture: close it when it is there
            notice = page.frame_locator("#scene-frame").get_by_text("Software WebGL rendering detected")
            if notice.count():
                box = notice.first.locator("xpath=ancestor::*[.//button][1]").locator("button").first
                if box.count():
                    box.click(timeout=5_000)
                    page.wait_for_timeout(800)
        except PlaywrightTimeout as exc:  # a slow software-GL scene must not fail the page test
            print(f"\nthe scene was not ready for the screenshot: {exc.message.splitlines()[0]}")
    # readable: no horizontal scrolling
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    # the README's screenshots are refreshed only on request (PIBRICK_WRITE_DOCS=1): tests leave the tree clean
    out = ROOT / "docs" / name if os.environ.get("PIBRICK_WRITE_DOCS") == "1" else tmp_path / name
    out.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(out))
    assert out.stat().st_size > 20_000
