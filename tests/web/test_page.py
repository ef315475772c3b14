"""The configurator page and its server routes, through a TestClient (no browser).

* ``GET /``: labels with units for every field, presets, local assets only, the scene iframe
  (real port from ``app.state.scene_port``, else the setting; a note when no scene runs).
* ``POST /api/v1/configurations/analysis``: the same numbers as ``GET .../{id}/analysis`` of the
  stored configuration, feasibility of ``lego_build``, and plot data checked against independent
  values (the steady state of the analysis itself, the kinematic low-speed radius).
* ``GET /api/v1/configurations/{id}/revision``.
"""

from __future__ import annotations

import json
import math
import re
import types

import pytest
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.config.presets import preset_configuration, preset_dict, preset_ids
from pibrick.core.lego.build import lego_build
from pibrick.core.models.single_track import low_speed_radius
from pibrick.server.services.pages import MODULE_FIELDS, POLL_INTERVAL_MS, TRUCK_FIELDS


def test_page_is_html_with_labelled_fields_and_units(web_client):
    r = web_client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    html = r.text
    assert '<label for="f-truck-mass_kg">Mass [kg]</label>' in html
    for label in ("CoG station [m]", "Yaw inertia [kg m^2]", "Cornering coefficient [1/rad]", "Wheel diameter [m]",
                  "Chassis length [m]", "Test speed [m/s]", "Steer angle [deg]", "Length scale k_l [full/LEGO]"):
        assert f">{label}</label>" in html, label
    # every static input has a label pointing at it and a message slot next to it
    for input_id in re.findall(r'<input type="text" id="([^"]+)"', html):
        assert f'<label for="{input_id}">' in html, input_id
        assert f'id="e-{input_id}"' in html, input_id
    assert 'href="/docs"' in html and 'href="/openapi.json"' in html


def test_page_lists_every_preset(web_client):
    html = web_client.get("/").text
    for pid in preset_ids():
        assert f'<option value="{pid}"' in html


def test_page_loads_nothing_from_another_host_and_its_assets_exist(web_client):
    html = web_client.get("/").text
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    for asset, ctype in (("/static/dom.js", "javascript"), ("/static/app.js", "javascript"), ("/static/app.css", "text/css")):
        assert f'"{asset}"' in html
        r = web_client.get(asset)
        assert r.status_code == 200 and ctype in r.headers["content-type"]


def test_page_config_carries_module_fields_and_poll_interval(web_client):
    html = web_client.get("/").text
    raw = re.search(r'<body data-config="([^"]*)"', html).group(1)
    import html as html_mod

    cfg = json.loads(html_mod.unescape(raw))
    assert cfg["pollIntervalMs"] == POLL_INTERVAL_MS == 100  # bench/bench_page.py: drag release -> page p95 <= 300 ms
    assert [f["path"] for f in cfg["moduleFields"]] == [f[0] for f in MODULE_FIELDS]
    assert {"Station [m]", "Steer ratio [-]", "Cornering stiffness [N/rad]", "Tandem spread [m]", "Ballast [g]"} <= {
        f["label"] for f in cfg["moduleFields"]}
    assert "tandem_drive" in cfg["moduleKinds"]
    assert len(TRUCK_FIELDS) == 10


def test_the_tyre_law_is_a_select_of_every_truck_tyre_and_linear(web_client):
    """The truck's tyre law is chosen on the page: the truck tyre types of the core and "linear";
    the cornering coefficient says it applies to the linear law only."""
    from pibrick.core.estimation.tyres import TYRE_TYPES

    html = web_client.get("/").text
    select = re.search(r'<select id="f-truck-tyre"[^>]*>(.*?)</select>', html, re.DOTALL)
    assert select is not None and 'data-path="truck.tyre"' in html
    values = re.findall(r'<option value="([^"]+)"', select.group(1))
    assert values == [t for t in TYRE_TYPES if not t.startswith("lego")] + ["linear"]
    assert '<label for="f-truck-tyre">Tyre law</label>' in html
    assert "linear tyre law only" in html


def test_no_scene_running_hides_the_iframe(web_app, web_client):
    assert getattr(web_app.state, "scene", None) is None
    html = web_client.get("/").text
    assert "<iframe" not in html and 'id="scene-note"' in html


def test_scene_iframe_uses_the_real_port_of_the_running_scene(web_app, web_client):
    web_app.state.scene = types.SimpleNamespace(stop=lambda: None, port=18123)  # stands in for the viser scene
    web_app.state.scene_port = 18123  # viser moved to the next free port
    html = web_client.get("/").text
    # no src until a configuration is open (web/static/scene.js): the base the page builds it from
    assert '<iframe id="scene-frame" class="scene-frame" data-scene-base="http://localhost:18123/"' in html
    del web_app.state.scene_port  # no real port reported: the setting
    html = web_client.get("/").text
    assert f'data-scene-base="http://localhost:{web_app.state.settings.scene_port}/"' in html


@pytest.mark.parametrize(
    ("page_host", "scene_host"),
    [("127.0.0.1", "localhost"), ("localhost", "127.0.0.1"), ("trucks.example", "trucks.example")],
    ids=["ipv4-loopback", "localhost", "other-host"],
)
def test_scene_iframe_is_on_another_site_than_a_loopback_page(web_app, page_host, scene_host, tmp_path):
    # a cross-site iframe gets its own renderer process (pages.py: _OTHER_LOOPBACK_NAME)
    from fastapi.testclient import TestClient
    from pibrick.server.app import create_app
    from pibrick.server.settings import Settings

    if page_host == "trucks.example":  # a name beyond loopback must be an allowed host
        web_app = create_app(Settings(data_dir=tmp_path / "other", database_url=None, allowed_hosts="trucks.example"))
    web_app.state.scene = types.SimpleNamespace(stop=lambda: None, port=18124)
    web_app.state.scene_port = 18124
    with TestClient(web_app, base_url=f"http://{page_host}:8000") as c:
        r = c.get("/")
    assert f'data-scene-base="http://{scene_host}:18124/"' in r.text
    assert f"frame-src http://{scene_host}:18124;" in r.headers["content-security-policy"]


def test_docs_page_still_renders(web_client):
    r = web_client.get("/docs")
    assert r.status_code == 200 and "/api/v1/configurations/analysis" in r.text


@pytest.mark.parametrize("preset", ["6x2-tag", "8x4-tandem-steer"])
def test_preview_matches_the_stored_analysis(web_client, preset):
    stored = web_client.post("/api/v1/configurations", json={"preset": preset}).json()
    expected = web_client.get(f"/api/v1/configurations/{stored['id']}/analysis").json()
    got = web_client.post("/api/v1/configurations/analysis", json=stored)
    assert got.status_code == 200
    body = got.json()
    for key, value in expected.items():
        assert body[key] == value, key
    build = lego_build(preset_configuration(preset))
    assert [f["code"] for f in body["feasibility"]] == [f.code for f in build.feasibility]
    assert body["length_scale"] == build.length_scale
    assert [m["id"] for m in body["modules"]] == [m["id"] for m in stored["modules"]]


def test_preview_plot_data_agree_with_independent_values(web_client):
    doc = preset_dict("6x2-tag")
    a = web_client.post("/api/v1/configurations/analysis", json=doc).json()
    steer = math.radians(doc["steer_deg"])
    # frequency response at 0.05 rad/s ~ the steady-state gain r_ss / delta of the analysis
    # (the truck's yaw poles lie near 2-10 rad/s, so |G(0.05 j)| differs from G(0) by < 1 %)
    fr = a["frequency_response"]
    assert fr["frequencies_rad_s"][0] == pytest.approx(0.05)
    g0_full = a["full_size"]["steady_state"]["yaw_rate_rad_s"] / steer
    assert fr["full_size"]["magnitude"][0] == pytest.approx(abs(g0_full), rel=1e-2)
    # the scale model's curve is in full-size terms: its gain times the yaw-rate scale factor
    g0_model = a["scale_model"]["steady_state"]["yaw_rate_rad_s"] / steer * a["scale_factors"]["yaw_rate"]
    assert fr["scale_model"]["magnitude"][0] == pytest.approx(abs(g0_model), rel=1e-2)
    # radius vs speed: at the test speed the curves pass through the analysis' radii
    rv = a["radius_vs_speed"]
    i = rv["speeds_mps"].index(doc["test_speed_mps"])
    assert rv["full_size_m"][i] == pytest.approx(a["full_size"]["steady_state"]["turning_radius_m"], rel=1e-9)
    assert rv["predicted_from_scale_model_m"][i] == pytest.approx(a["predicted_full_size_turning_radius_m"], rel=1e-9)
    # and at 1 m/s the full-size radius is close to the kinematic low-speed radius (docs/physics.md, section 3.2)
    full, _ = full_size_vehicle(preset_configuration("6x2-tag"))
    assert rv["speeds_mps"][0] == 1.0
    assert rv["full_size_m"][0] == pytest.approx(low_speed_radius(full, steer), rel=2e-2)
    # yaw-rate gain vs speed: at the test speed the analysis' r_ss / delta (both vehicles, the
    # model's in full-size terms), and everywhere u / (R delta), the radius curve's kinematics
    assert rv["yaw_gain_full_size_per_s"][i] == pytest.approx(g0_full, rel=1e-12)
    assert rv["yaw_gain_predicted_from_scale_model_per_s"][i] == pytest.approx(g0_model, rel=1e-12)
    for u, radius, gain in zip(rv["speeds_mps"], rv["full_size_m"], rv["yaw_gain_full_size_per_s"]):
        assert gain == pytest.approx(u / (radius * steer), rel=1e-12)


def test_preview_maps_a_station_off_the_chassis_to_its_field(web_client):
    doc = preset_dict("6x2-tag")
    doc["modules"][2]["station_m"] = 9.0
    r = web_client.post("/api/v1/configurations/analysis", json=doc)
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "modules", 2, "station_m"]
    assert "chassis" in r.json()["detail"][0]["msg"]


def test_preview_rejects_nan_with_the_field_path(web_client):
    text = json.dumps(preset_dict("6x2-tag")).replace('"mass_kg": 9841.0', '"mass_kg": NaN')
    r = web_client.post("/api/v1/configurations/analysis", content=text, headers={"Content-Type": "application/json"})
    assert r.status_code == 422
    assert ["body", "truck", "mass_kg"] in [d["loc"] for d in r.json()["detail"]]


def test_revision_endpoint_follows_saves(web_client):
    c = web_client.post("/api/v1/configurations", json={"preset": "4x2-tractor"}).json()
    rev = web_client.get(f"/api/v1/configurations/{c['id']}/revision").json()
    assert rev == {"id": c["id"], "revision": 1, "content_hash": c["content_hash"], "updated_at": c["updated_at"]}
    c["name"] = "renamed"
    saved = web_client.put(f"/api/v1/configurations/{c['id']}", json=c, headers={"If-Match": "1"}).json()
    rev = web_client.get(f"/api/v1/configurations/{c['id']}/revision").json()
    assert rev["revision"] == 2 and rev["content_hash"] == saved["content_hash"]
    assert web_client.get("/api/v1/configurations/nope/revision").status_code == 404


def test_artefact_routes_are_tagged_for_the_download_buttons(web_client):
    # app.js lists every GET /api/v1/configurations/{config_id}/<name> tagged "artefacts"
    paths = web_client.get("/openapi.json").json()["paths"]
    tagged = {p.rsplit("/", 1)[1] for p, item in paths.items()
              if p.startswith("/api/v1/configurations/{config_id}/") and "artefacts" in item.get("get", {}).get("tags", [])}
    from pibrick.server.artefacts.registry import registered_artefacts

    assert tagged == set(registered_artefacts()) and "analysis" in tagged
    assert "revision" not in tagged and "revisions" not in tagged


def test_with_authentication_on_a_remote_page_says_the_scene_is_loopback_only(tmp_path):
    """The scene listens on 127.0.0.1 when authentication is on: a page requested by another host
    name embeds no iframe (it could not load) and says how to reach the scene; on loopback it does."""
    from fastapi.testclient import TestClient
    from pibrick.server.app import create_app
    from pibrick.server.settings import Settings

    app = create_app(Settings(data_dir=tmp_path / "d", database_url=None, auth="on",
                              allowed_hosts="trucks.example,127.0.0.1"))
    app.state.scene = types.SimpleNamespace(stop=lambda: None, port=18125)
    app.state.scene_port = 18125
    with TestClient(app, base_url="http://trucks.example:8000") as c:
        remote = c.get("/")
        local = c.get("/", headers={"Host": "127.0.0.1:8000"})
    assert remote.status_code == 200 and 'id="scene-frame"' not in remote.text
    assert "loopback interface only" in remote.text and "ssh -L 18125:127.0.0.1:18125" in remote.text
    assert "frame-src 'none'" in remote.headers["content-security-policy"]
    assert 'data-scene-base="http://localhost:18125/"' in local.text


def test_the_page_serves_the_repository_runs_example(web_client):
    """The runs panel's example download (/static/runs-example.csv) is examples/runs-example.csv."""
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "runs-example.csv"
    r = web_client.get("/static/runs-example.csv")
    assert r.status_code == 200 and r.text == example.read_text()
    assert 'href="/static/runs-example.csv"' in web_client.get("/").text
