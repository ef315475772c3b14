"""The LEGO semitrailer in the viser scene (web/scene/trailer.py), without a browser: a real scene
server on port 0 against a temporary store, read through its websocket (as tests/web/test_scene.py).

Expected positions come from the core's rules: trailer axles at the fifth wheel's snapped LEGO
station plus ``1000 e_j / k_l`` snapped to 8 mm (core/combination_analysis.py docstring;
tractor-semitrailer preset: e = 6.4, 7.7, 9.0 m at 1:25 -> 256, 304, 360 mm), the fifth wheel at
3.5 m / 25 = 140 mm -> 144 mm (half to even on the 8 mm grid).
"""

from __future__ import annotations

import pytest
from pibrick.core.config.presets import preset_configuration
from pibrick.core.config.serialization import configuration_to_dict
from pibrick.core.lego.build import lego_build
from pibrick.core.lego.geometry import Cylinder, build_primitives, primitive_bounds
from pibrick.core.lego.semitrailer import TRAILER_FRAME_LIFT_MM, lego_semitrailer
from pibrick.server.storage import open_store
from pibrick.web.scene.scene import MM
from pibrick.web.scene.service import SceneService
from pibrick.web.scene.trailer import draw_trailer, trailer_primitives
from pibrick.web.scene.wsclient import SceneWsClient


@pytest.fixture(scope="module")
def config():
    return preset_configuration("tractor-semitrailer")


def test_trailer_axles_sit_at_their_stations_behind_the_kingpin(config):
    lt = lego_semitrailer(config)
    assert lt.kingpin_station_mm == 144.0
    prims = dict(trailer_primitives(lt))
    for j, e in enumerate((256.0, 304.0, 360.0), start=1):
        wheels = [p for n, p in prims.items() if n.startswith(f"/trailer/axle{j}/") and isinstance(p, Cylinder)]
        assert len(wheels) == 4  # two rims and two tyres
        for w in wheels:
            assert w.centre_mm[0] == pytest.approx(144.0 + e)
        assert prims[f"/trailer/axle{j}/hanger_l"].centre_mm[0] == pytest.approx(144.0 + e)
    assert prims["/trailer/kingpin/p1"].centre_mm[0] == 144.0


def test_trailer_wheels_stand_on_the_tractor_wheels_ground_and_the_frame_is_lifted(config):
    build = lego_build(config)
    lt = lego_semitrailer(config, build)
    tractor_ground = min(
        primitive_bounds(p)[0][2] for _, _, ps in build_primitives(build) for p in ps if isinstance(p, Cylinder)
    )
    prims = trailer_primitives(lt)
    trailer_ground = min(primitive_bounds(p)[0][2] for _, p in prims if isinstance(p, Cylinder) and p.axis == "y")
    assert trailer_ground == pytest.approx(tractor_ground)
    frame = [p for n, p in prims if n.startswith("/trailer/frame/")]
    # the rails' two stacked layers 4 mm either side of the lift, the end beams under them (z up)
    holder = ("14720", "6558")  # the kingpin holder and its two long pins, drawn with the frame
    beams = [p for p in frame if p.part not in ("40490", *holder)]
    assert {p.centre_mm[2] for p in beams} == {TRAILER_FRAME_LIFT_MM - 4.0, TRAILER_FRAME_LIFT_MM + 4.0}
    assert {p.centre_mm[2] for p in frame if p.part == "40490"} == {TRAILER_FRAME_LIFT_MM - 12.0}
    # the H-shaped kingpin holder (23.2 mm tall) hangs 2.5 studs below the rails' middle, its two long
    # pins level with the kingpin plate (1.5 studs below), all at the kingpin (144 mm) within 8 mm
    got = sorted((p.part, p.centre_mm[2]) for p in frame if p.part in holder)
    assert got == [("14720", TRAILER_FRAME_LIFT_MM - 20.0), ("6558", TRAILER_FRAME_LIFT_MM - 12.0),
                   ("6558", TRAILER_FRAME_LIFT_MM - 12.0)]
    assert all(abs(p.centre_mm[0] - 144.0) <= 8.0 for p in frame if p.part in holder)
    # the frame spans from 3 studs ahead of the kingpin to 3 studs behind the last axle (+ half a
    # stud, less the 0.4 mm the LDraw beams end short of it: 40490 is z -/+89 LDU, not 90)
    lo = min(primitive_bounds(p)[0][0] for p in frame)
    hi = max(primitive_bounds(p)[1][0] for p in frame)
    assert lo == pytest.approx(144.0 - 24.0 - 4.0 + 0.4)
    assert hi == pytest.approx(144.0 + 360.0 + 24.0 + 4.0 - 0.4)


def test_no_trailer_draws_nothing():
    cfg = preset_configuration("6x2-tag")
    assert draw_trailer(object(), cfg, lego_build(cfg), lambda *a: pytest.fail("drawn")) == []


@pytest.fixture
def store(tmp_path):
    s = open_store(None, tmp_path)
    yield s
    s.close()


def test_scene_server_sends_the_trailer_under_its_scene_tree_name(store, config):
    stored = store.create(config.name, configuration_to_dict(config))
    svc = SceneService(lambda: store, host="127.0.0.1", port=0, poll_interval_s=0.05).start()
    try:
        with SceneWsClient(svc.port, stored.id) as c:
            svc.wait_for_sessions(1)
            c.wait_for(lambda m: "**Revision 1**" in str(m.get("updates", {}).get("_markdown", "")))
            # the trailer may be drawn after the revision text: wait for each node (TimeoutError if never sent)
            for n in ("/trailer/axle1/p0", "/trailer/axle3/hanger_r", "/trailer/frame/p0", "/trailer/kingpin/p0", "/trailer/kingpin/p1"):
                c.wait_for(lambda m, n=n: str(m.get("name", "")) == n)
            _, hanger = c.wait_for(lambda m: m.get("name") == "/trailer/axle2/hanger_l" and m.get("type") == "BoxMessage")
            props = hanger["props"]
            pos = props.get("position") or hanger.get("position")
            if pos is None:  # viser may send the pose as a separate message
                _, pm = c.wait_for(lambda m: m.get("type") == "SetPositionMessage" and m.get("name") == "/trailer/axle2/hanger_l")
                pos = pm["position"]
            assert pos[0] == pytest.approx((144.0 + 304.0) * MM)
    finally:
        svc.stop()
