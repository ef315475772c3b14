"""A client generated from the served OpenAPI document, used against a real server.

A ``pibrick serve`` process on 127.0.0.1 (a free port, a temporary data folder) serves
``/openapi.json``; ``openapi-python-client generate --url .../openapi.json`` (with the generator
configuration shipped in ``docs/openapi-python-client.yaml``) must build a client from it without
a single warning; the generated package is imported and every operation of the document is
called through it at least once (:func:`test_every_operation_was_called`), PDF, LDraw and
program downloads and the PDF and CSV uploads included. The values are checked against
independent numbers (closed forms of docs/physics.md, the hand-solved Pi groups, the circle the
runs were drawn on) or against what the same server answered to another call.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import httpx
import numpy as np
import pytest
from pibrick.server.devserver import ServerProcess, ServerStartError
from pibrick.server.middleware import PUBLIC_API
from pibrick_server_testdata import FULL_2AXLE, scaled_vehicle

ROOT = Path(__file__).resolve().parents[2]
GENERATOR_CONFIG = ROOT / "docs" / "openapi-python-client.yaml"
PACKAGE = "pibrick_generated_client"
BIN = Path(sys.executable).parent

#: The generated operations called by the tests below (module names = operationIds).
CALLED: set[str] = set()


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    data = tmp_path_factory.mktemp("openapi-client-data")
    try:
        srv = ServerProcess(data, env={"PIBRICK_SCENE": "0"}, timeout_s=60).start()
    except ServerStartError as exc:
        pytest.fail(str(exc))
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def spec(server) -> dict:
    r = httpx.get(server.url + "/openapi.json", timeout=30)
    assert r.status_code == 200
    return r.json()


@pytest.fixture(scope="module")
def generation(server, tmp_path_factory):
    """``openapi-python-client generate`` from the served document: (output text, package dir)."""
    exe = BIN / "openapi-python-client"
    if not exe.exists():
        pytest.fail("openapi-python-client is not installed (it is in the test extra of pyproject.toml)")
    out_dir = tmp_path_factory.mktemp("generated") / PACKAGE
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}  # its ruff post-hooks
    proc = subprocess.run(
        [str(exe), "generate", "--url", server.url + "/openapi.json", "--meta", "none",
         "--output-path", str(out_dir), "--config", str(GENERATOR_CONFIG)],
        capture_output=True, text=True, env=env, timeout=300,
    )
    return proc, out_dir


@pytest.fixture(scope="module")
def gen(generation):
    """The generated package, imported."""
    proc, out_dir = generation
    assert proc.returncode == 0, proc.stdout + proc.stderr
    sys.path.insert(0, str(out_dir.parent))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(out_dir.parent))
        for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
            del sys.modules[name]


@pytest.fixture(scope="module")
def client(gen, server):
    with gen.Client(base_url=server.url, timeout=httpx.Timeout(120.0)) as c:
        yield c


def _op(gen, tag: str, operation: str):
    """The generated module of an operation (``api/<tag>/<operationId>.py``)."""
    return importlib.import_module(f"{PACKAGE}.api.{tag}.{operation}")


def call(gen, client, tag: str, operation: str, *args, **kwargs):
    """``sync_detailed`` of a generated operation; the answer (status, parsed body, headers)."""
    CALLED.add(operation)
    return _op(gen, tag, operation).sync_detailed(*args, client=client, **kwargs)


def model(gen, name: str):
    return getattr(importlib.import_module(f"{PACKAGE}.models"), name)


def assert_whole(r) -> None:
    """The parsed answer holds the whole JSON body: the document's model has every field (a field
    it lacks would be dropped, or kept only as an untyped extra)."""
    assert r.parsed.to_dict() == json.loads(r.content)




def _understeer_radius(u: float, steer_deg: float) -> float:
    """docs/physics.md section 2: R = (L + K u^2) / delta, K = m (l_r C_r - l_f C_f) / (L C_f C_r),
    for FULL_2AXLE (m 18000 kg, L 4 m, l_f 2.6 m, C_f 400 kN/rad, C_r 700 kN/rad)."""
    m, L, l_f, c_f, c_r = 18000.0, 4.0, 2.6, 400000.0, 700000.0
    K = m * ((L - l_f) * c_r - l_f * c_f) / (L * c_f * c_r)
    return (L + K * u**2) / math.radians(steer_deg)


# -- the document and the generation ------------------------------------------------------------


def test_the_served_document_generates_a_client_without_warnings(generation, spec):
    proc, out_dir = generation
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text
    assert "warning" not in text.lower(), text
    assert "ruff is not in PATH" not in text, text
    assert (out_dir / "client.py").exists() and (out_dir / "api" / "physics" / "analysis.py").exists()


def test_without_the_configuration_only_the_binary_media_types_are_unsupported(spec, tmp_path):
    """The generator's own limit (bodies: JSON, forms, multipart, octet-stream): without
    docs/openapi-python-client.yaml it warns about the PDF, LDraw and CSV media types, and nothing else."""
    path = tmp_path / "openapi.json"
    path.write_text(json.dumps(spec), encoding="utf-8")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.run(
        [str(BIN / "openapi-python-client"), "generate", "--path", str(path), "--meta", "none",
         "--output-path", str(tmp_path / "plain")],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = proc.stdout + proc.stderr
    unsupported = set(re.findall(r"Unsupported content[ _]type ([\w/.+-]+)", text))
    assert unsupported == {"application/pdf", "application/x-ldraw", "text/csv"}, text
    assert text.count("WARNING") == len(re.findall(r"Unsupported content[ _]type", text)), text


def test_the_document_is_valid_openapi(spec):
    validator = pytest.importorskip("openapi_spec_validator")
    validator.validate(spec)


def test_the_security_schemes_are_documented(spec):
    schemes = spec["components"]["securitySchemes"]
    assert (schemes["bearer"]["type"], schemes["bearer"]["scheme"]) == ("http", "bearer")
    assert (schemes["session"]["in"], schemes["session"]["name"]) == ("cookie", "pibrick_session")
    assert "security" not in spec["paths"]["/api/v1/health"]["get"]
    assert "security" not in spec["paths"]["/api/v1/session"]["post"]


def test_the_response_headers_are_documented(spec):
    paths = spec["paths"]
    assert set(paths["/api/v1/configurations"]["post"]["responses"]["201"]["headers"]) == {"Location", "ETag"}
    assert "ETag" in paths["/api/v1/configurations/{config_id}"]["put"]["responses"]["200"]["headers"]
    assert "ETag" in paths["/api/v1/configurations/{config_id}"]["put"]["responses"]["412"]["headers"]
    pdf = paths["/api/v1/configurations/{config_id}/report.pdf"]["get"]["responses"]["200"]
    assert set(pdf["headers"]) == {"X-Pibrick-Revision", "Content-Disposition"}
    assert pdf["content"] == {"application/pdf": {"schema": {"type": "string", "format": "binary"}}}
    assert "Retry-After" in paths["/api/v1/configurations/{config_id}/optimise"]["post"]["responses"]["503"]["headers"]
    assert "WWW-Authenticate" in paths["/api/v1/analysis"]["post"]["responses"]["401"]["headers"]


def test_operation_ids_are_unique_and_every_json_answer_has_a_schema(spec):
    ids = [op["operationId"] for item in spec["paths"].values() for op in item.values()]
    assert len(ids) == len(set(ids))
    for path, item in spec["paths"].items():
        for method, op in item.items():
            for status, resp in op["responses"].items():
                for media, content in resp.get("content", {}).items():
                    assert content.get("schema"), (method, path, status, media)
                if status.startswith("2") and method != "delete" and status != "204":
                    assert resp.get("content"), (method, path, status)
                if status.startswith("4"):
                    ref = resp["content"]["application/json"]["schema"]["$ref"]
                    assert ref == "#/components/schemas/ErrorResponse", (method, path, status)
            if (method.upper(), path) not in PUBLIC_API:  # everything but health and sign-in/out
                assert "401" in op["responses"], (method, path)
                assert op["security"] == [{"bearer": []}, {"session": []}, {}], (method, path)
            if method in ("post", "put", "delete"):  # the cross-origin guard
                assert "403" in op["responses"], (method, path)
            if "requestBody" in op:  # the body guard: size and content type
                assert {"413", "415", "422"} <= set(op["responses"]), (method, path)


# -- physics ------------------------------------------------------------------------------------


def test_physics_endpoints(gen, client):
    scale = scaled_vehicle(FULL_2AXLE, 25.0, 1 / 9000, 1 / 10000)
    body = model(gen, "AnalysisRequest").from_dict(
        {"full_size": FULL_2AXLE, "scale_model": scale, "length_scale": None, "speed_mps": 15.0, "steer_deg": 2.0}
    )
    r = call(gen, client, "physics", "analysis", body=body)
    assert r.status_code == 200 and isinstance(r.parsed, model(gen, "AnalysisResponse"))
    assert_whole(r)
    ss = r.parsed.full_size.steady_state
    R = _understeer_radius(15.0, 2.0)
    assert ss.turning_radius_m == pytest.approx(R, rel=1e-9)
    assert ss.yaw_rate_rad_s == pytest.approx(15.0 / R, rel=1e-9)
    assert r.parsed.scale_factors.length == pytest.approx(25.0, rel=1e-12)

    # G(jw) = (jw I - A)^-1 b with A, b of docs/physics.md section 2 (solved here by numpy)
    w, u = [0.1, 1.0, 10.0], 20.0
    body = model(gen, "FrequencyResponseRequest").from_dict({"vehicle": FULL_2AXLE, "speed_mps": u, "frequencies_rad_s": w})
    r = call(gen, client, "physics", "frequency_response", body=body)
    assert r.status_code == 200
    m, iz = 18000.0, 130000.0
    x, c = np.array([2.6, -1.4]), np.array([400000.0, 700000.0])
    A = np.array([[-c.sum() / (m * u), -(x * c).sum() / (m * u**2) - 1], [-(x * c).sum() / iz, -(x**2 * c).sum() / (iz * u)]])
    b = np.array([c[0] / (m * u), x[0] * c[0] / iz])
    G = np.array([np.linalg.solve(1j * wi * np.eye(2) - A, b) for wi in w])
    assert np.allclose(r.parsed.yaw_rate.magnitude, np.abs(G[:, 1]), rtol=1e-9)

    # hand-solved: C l/(m u^2) and I_z/(m l^2)
    mlt = {"m": {"M": 1}, "u": {"L": 1, "T": -1}, "l": {"L": 1}, "C": {"M": 1, "L": 1, "T": -2}, "I_z": {"M": 1, "L": 2}}
    body = model(gen, "PiGroupsRequest").from_dict(
        {"quantities": [{"symbol": k, "dimensions": d} for k, d in mlt.items()], "repeating": ["m", "u", "l"]}
    )
    r = call(gen, client, "physics", "pi_groups", body=body)
    assert r.status_code == 200 and r.parsed.rank == 3
    groups = {g.expression: g.exponents.to_dict() for g in r.parsed.groups}
    assert groups["C*l/(m*u^2)"] == {"C": "1", "m": "-1", "u": "-2", "l": "1"}
    assert groups["I_z/(m*l^2)"] == {"I_z": "1", "m": "-1", "l": "-2"}

    # docs/physics.md: k_m = k_rho k_l^3, k_F = k_m k_l / k_t^2
    body = model(gen, "SimilarityScalesRequest").from_dict({"length": 10, "time": 2, "density": 1.5})
    r = call(gen, client, "physics", "similarity_scales", body=body)
    assert r.status_code == 200
    k_m = 1.5 * 10.0**3
    assert r.parsed.velocity == pytest.approx(5.0, rel=1e-12) and r.parsed.mass == pytest.approx(k_m, rel=1e-12)
    assert r.parsed.force == pytest.approx(k_m * 10.0 / 4.0, rel=1e-12)


def test_steering_axle_endpoints(gen, client):
    geometry = {"actuator_arm_mm": 40.0, "actuator_anchor_lateral_mm": -100.0, "actuator_anchor_longitudinal_mm": 10.0,
                "kingpin_track_mm": 160.0, "steering_arm_mm": 24.0, "trapezoid_angle_deg": 15.0, "actuator_stroke_mm": None}
    # docs/physics.md section 5: l_0 = sqrt(L^2 + (l_a1 - l_d)^2) is the zero-steer length
    l0 = math.hypot(-100.0, 40.0 - 10.0)
    r = call(gen, client, "physics", "steering_angle",
             body=model(gen, "SteeringAngleRequest").from_dict({"geometry": geometry, "actuator_length_mm": l0}))
    assert r.status_code == 200
    assert r.parsed.right_deg == pytest.approx(0.0, abs=1e-7) and r.parsed.left_deg == pytest.approx(0.0, abs=1e-7)
    r = call(gen, client, "physics", "actuator_length",
             body=model(gen, "ActuatorLengthRequest").from_dict({"geometry": geometry, "ackermann_deg": 8.0}))
    assert r.status_code == 200
    back = call(gen, client, "physics", "steering_angle", body=model(gen, "SteeringAngleRequest").from_dict(
        {"geometry": geometry, "actuator_length_mm": r.parsed.actuator_length_mm})).parsed
    assert back.ackermann_deg == pytest.approx(8.0, abs=1e-8)


def test_sweeps(gen, client):
    body = model(gen, "SweepRequest").from_dict({"vehicles": [FULL_2AXLE], "speeds_mps": [10.0, 15.0], "steer_deg": 2.0})
    r = call(gen, client, "physics", "sweeps", body=body)
    assert r.status_code == 200
    radii = r.parsed.results[0].turning_radius_m
    assert radii == pytest.approx([_understeer_radius(10.0, 2.0), _understeer_radius(15.0, 2.0)], rel=1e-9)
    bad = model(gen, "SweepRequest").from_dict({"vehicles": [FULL_2AXLE], "speeds_mps": [10.0], "steer_deg": 50.0})
    r = call(gen, client, "physics", "sweeps", body=bad)
    assert r.status_code == 422 and r.parsed.detail[0].loc == ["body", "steer_deg"]


# -- service, session, presets --------------------------------------------------------------------


def test_health_and_session(gen, client):
    r = call(gen, client, "service", "health")
    assert r.status_code == 200 and r.parsed.status == "ok" and r.parsed.version
    r = call(gen, client, "session", "get_session")
    assert r.status_code == 200 and r.parsed.auth is False and r.parsed.user is None
    r = call(gen, client, "session", "sign_in", body=model(gen, "SignIn").from_dict({"name": "ann", "token": "x" * 20}))
    assert r.status_code == 409 and "authentication is off" in r.parsed.detail  # the off-by-default server
    r = call(gen, client, "session", "sign_out")
    assert r.status_code == 204


def test_presets(gen, client):
    r = call(gen, client, "presets", "list_presets")
    assert r.status_code == 200
    ids = [p.id for p in r.parsed]
    assert "6x2-tag" in ids
    r = call(gen, client, "presets", "get_preset", "6x2-tag")
    assert r.status_code == 200 and r.parsed.modules and r.parsed.truck.mass_kg > 0
    assert_whole(r)
    r = call(gen, client, "presets", "get_preset", "no-such-preset")
    assert r.status_code == 404 and "no-such-preset" in r.parsed.detail


# -- configurations -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def stored(gen, client):
    """A configuration created from a preset through the generated client."""
    r = call(gen, client, "configurations", "create_configuration",
             body=model(gen, "PresetRef").from_dict({"preset": "4x2-tractor", "name": "generated client"}))
    assert r.status_code == 201, r.content
    assert r.headers["Location"] == f"/api/v1/configurations/{r.parsed.id}"
    return r.parsed


def test_configuration_life_cycle(gen, client, stored):
    cid = stored.id
    assert stored.revision == 1 and stored.name == "generated client"
    r = call(gen, client, "configurations", "get_configuration", cid)
    assert r.status_code == 200 and r.parsed.to_dict() == stored.to_dict()

    write = model(gen, "ConfigurationWrite").from_dict({**stored.to_dict(), "name": "renamed"})
    r = call(gen, client, "configurations", "update_configuration", cid, body=write, if_match="1")
    assert r.status_code == 200 and r.parsed.revision == 2 and r.parsed.name == "renamed"
    assert r.headers["ETag"] == '"2"'  # a documented response header
    r = call(gen, client, "configurations", "update_configuration", cid, body=write, if_match="1")
    assert r.status_code == 412
    assert r.parsed.detail.current_revision == 2  # the typed 412 detail
    r = call(gen, client, "configurations", "update_configuration", cid, body=write)
    assert r.status_code == 428 and "If-Match" in r.parsed.detail

    r = call(gen, client, "configurations", "list_configurations", search="renamed")
    assert [c.id for c in r.parsed] == [cid]
    r = call(gen, client, "configurations", "list_revisions", cid)
    assert [v.revision for v in r.parsed] == [1, 2] and [v.name for v in r.parsed] == ["generated client", "renamed"]
    r = call(gen, client, "configurator", "current_revision", cid)
    assert r.status_code == 200 and r.parsed.revision == 2 and r.parsed.content_hash

    r = call(gen, client, "configurations", "delete_configuration", cid, if_match="2")
    assert r.status_code == 204
    r = call(gen, client, "configurations", "get_configuration", cid)
    assert r.status_code == 410 and "restore" in r.parsed.detail
    r = call(gen, client, "configurations", "list_configurations", deleted=True)
    assert cid in [c.id for c in r.parsed]
    r = call(gen, client, "configurations", "restore_configuration", cid)
    assert r.status_code == 200 and r.parsed.revision == 3 and r.parsed.name == "renamed"
    r = call(gen, client, "configurations", "restore_configuration", cid)
    assert r.status_code == 409


def test_unsaved_analysis_equals_the_stored_analysis_artefact(gen, client, stored):
    doc = call(gen, client, "configurations", "get_configuration", stored.id, revision=1).parsed.to_dict()
    r = call(gen, client, "configurator", "analyse_unsaved", body=model(gen, "ConfigurationWrite").from_dict(doc))
    assert r.status_code == 200, r.content
    assert_whole(r)
    stored_analysis = call(gen, client, "artefacts", "artefact_analysis", stored.id, revision=1)
    assert stored_analysis.status_code == 200
    assert_whole(stored_analysis)
    a, b = r.parsed, stored_analysis.parsed
    assert a.scale_factors.to_dict() == b.scale_factors.to_dict()
    assert a.predicted_full_size_turning_radius_m == b.predicted_full_size_turning_radius_m
    assert a.length_scale_source in ("configuration", "default") and 5.0 <= a.length_scale <= 60.0
    assert len(a.frequency_response.frequencies_rad_s) == 80  # docs/api.md: 80 points, 0.05 to 20 rad/s
    assert a.frequency_response.frequencies_rad_s[0] == pytest.approx(0.05, rel=1e-12)
    assert a.radius_vs_speed.test_speed_mps in a.radius_vs_speed.speeds_mps


# -- artefacts and the report ---------------------------------------------------------------------


def test_every_artefact_downloads(gen, client, stored):
    cid = stored.id
    r = call(gen, client, "artefacts", "artefact_portmap", cid)
    assert r.status_code == 200 and r.parsed.motors and {m.port for m in r.parsed.motors} <= set("ABCD")
    assert_whole(r)
    texts = {
        "artefact_robotc": "#pragma config",
        "artefact_pybricks": "from pybricks",
        "artefact_instructions": "<html",
        "artefact_handbook": "<html",
    }
    for op, marker in texts.items():
        r = call(gen, client, "artefacts", op, cid)
        assert r.status_code == 200 and isinstance(r.parsed, str) and marker in r.parsed, op
    File = gen.types.File
    for op, magic in (("artefact_instructions_pdf", b"%PDF-"), ("artefact_handbook_pdf", b"%PDF-"),
                      ("artefact_model_mpd", b"0 FILE ")):
        r = call(gen, client, "artefacts", op, cid)
        assert r.status_code == 200 and isinstance(r.parsed, File), op
        assert r.parsed.payload.read(len(magic)) == magic, op
    r = call(gen, client, "artefacts", "artefact_portmap", "no-such-id")
    assert r.status_code == 404 and isinstance(r.parsed, model(gen, "ErrorResponse"))


def test_report_pdfs_and_the_import_round_trip(gen, client, stored):
    File = gen.types.File
    r = call(gen, client, "report", "get_report", stored.id, revision=1)
    assert r.status_code == 200 and r.headers["X-Pibrick-Revision"] == "1"
    pdf = r.parsed.payload.read()
    assert pdf.startswith(b"%PDF-")

    doc = call(gen, client, "configurations", "get_configuration", stored.id, revision=1).parsed.to_dict()
    r = call(gen, client, "report", "post_report", body=model(gen, "ConfigurationWrite").from_dict(doc))
    assert r.status_code == 200 and r.headers["X-Pibrick-Revision"] == "unsaved"
    assert r.parsed.payload.read(5) == b"%PDF-"

    # the raw PDF body and the multipart upload both recreate revision 1's configuration
    r = call(gen, client, "report", "import_configuration",
             body=File(payload=pdf, file_name="report.pdf", mime_type="application/pdf"), x_pibrick_upload="1")
    assert r.status_code == 201, r.content
    assert r.parsed.id != stored.id and r.parsed.name == doc["name"] and r.parsed.truck.to_dict() == doc["truck"]
    files = model(gen, "ImportConfigurationFilesBody")(file=File(payload=pdf, file_name="r.pdf", mime_type="application/pdf"))
    r = call(gen, client, "report", "import_configuration", body=files, x_pibrick_upload="1")
    assert r.status_code == 201 and r.parsed.truck.to_dict() == doc["truck"]
    r = call(gen, client, "report", "import_configuration",
             body=File(payload=b"%PDF-1.7 not really", mime_type="application/pdf"), x_pibrick_upload="1")
    assert r.status_code == 422 and r.parsed.detail


# -- measured runs and validation -----------------------------------------------------------------


def _circle_csv(name: str, r: float, n: int = 16) -> bytes:
    """A full-size run on a circle of radius ``r`` about the origin (three quarters of it)."""
    rows = ["run,scale,speed_mps,steer_deg,x_m,y_m"]
    for k, phi in enumerate(np.radians(np.linspace(0.0, 270.0, n))):
        meta = "full_size,8.0,4.0" if k == 0 else ",,"
        rows.append(f"{name},{meta},{r * math.cos(phi)!r},{r * math.sin(phi)!r}")
    return ("\n".join(rows) + "\n").encode()


def test_runs_and_validation(gen, client):
    File = gen.types.File
    cfg = call(gen, client, "configurations", "create_configuration",
               body=model(gen, "PresetRef").from_dict({"preset": "4x2-tractor"})).parsed
    cid = cfg.id
    r = call(gen, client, "runs", "import_runs", cid,
             body=File(payload=_circle_csv("truck-1", 14.0), mime_type="text/csv"), x_pibrick_upload="1")
    assert r.status_code == 201, r.content
    assert r.parsed.revision == 2 and r.parsed.added == ["truck-1"]
    assert r.parsed.runs[0].fitted_radius_m == pytest.approx(14.0, rel=1e-9)  # the circle it was drawn on

    points = [[10.0 * math.cos(p), 10.0 * math.sin(p)] for p in np.radians(np.linspace(0.0, 180.0, 12))]
    body = model(gen, "ImportRunsJsonBody").from_dict(
        {"runs": [{"name": "truck-2", "scale": "full_size", "speed_mps": 6.0, "steer_deg": 5.0, "points_m": points}]}
    )
    r = call(gen, client, "runs", "import_runs", cid, body=body, if_match="2")
    assert r.status_code == 201 and r.parsed.revision == 3 and [x.name for x in r.parsed.runs] == ["truck-1", "truck-2"]
    assert r.parsed.runs[1].fitted_radius_m == pytest.approx(10.0, rel=1e-9)

    r = call(gen, client, "runs", "list_runs", cid)
    assert_whole(r)
    assert r.status_code == 200 and [x.input_ for x in r.parsed.runs] == ["xy", "xy"]
    r = call(gen, client, "runs", "get_run", cid, "truck-2")
    assert r.status_code == 200 and r.parsed.summary.n_points == 12 and r.parsed.run.to_dict()["speed_mps"] == 6.0
    r = call(gen, client, "runs", "get_validation", cid)
    assert r.status_code == 200
    assert_whole(r)
    fits = {x.name: x.circle.radius_m for x in r.parsed.runs}
    assert fits == pytest.approx({"truck-1": 14.0, "truck-2": 10.0}, rel=1e-9)
    for x in r.parsed.runs:
        if x.model_radius_m is not None:  # docs/api.md: accuracy = 1 - |R_model - R_measured| / R_measured
            assert x.accuracy == pytest.approx(1 - abs(x.model_radius_m - x.measured_radius_m) / x.measured_radius_m,
                                               rel=1e-9)
    r = call(gen, client, "runs", "delete_run", cid, "truck-1", if_match="3")
    assert r.status_code == 200 and r.parsed.removed == "truck-1" and [x.name for x in r.parsed.runs] == ["truck-2"]
    r = call(gen, client, "runs", "get_run", cid, "truck-1")
    assert r.status_code == 404


# -- optimiser jobs -------------------------------------------------------------------------------


def test_optimiser_job_submit_poll_apply(gen, client):
    cfg = call(gen, client, "configurations", "create_configuration",
               body=model(gen, "PresetRef").from_dict({"preset": "4x2-tractor"})).parsed
    opts = model(gen, "OptimiseOptionsIn").from_dict({"variables": ["ballast", "scale"]})
    r = call(gen, client, "optimise", "start_optimisation", cfg.id, body=opts)
    assert r.status_code == 202, r.content
    job = r.parsed
    assert r.headers["Location"] == f"/api/v1/jobs/{job.id}" and job.configuration_id == cfg.id and job.revision == 1
    deadline = time.monotonic() + 120
    while job.status.value not in ("done", "failed", "cancelled"):
        assert time.monotonic() < deadline, job.to_dict()
        time.sleep(0.1)
        r = call(gen, client, "optimise", "get_job", job.id)
        assert r.status_code == 200
        job = r.parsed
    assert job.status.value == "done" and job.progress == 1.0, job.to_dict()
    r = call(gen, client, "optimise", "cancel_job", job.id)
    assert r.status_code == 409  # already finished
    r = call(gen, client, "optimise", "apply_job", job.id)
    assert r.status_code == 200 and r.parsed.revision == 2
    applied = r.parsed.to_dict()
    assert applied["optimisation"] == job.result.to_dict()["configuration"]["optimisation"]
    r = call(gen, client, "optimise", "get_job", "no-such-job")
    assert r.status_code == 404


def test_every_operation_was_called(spec):
    ops = {op["operationId"] for item in spec["paths"].values() for op in item.values()}
    missing = sorted(ops - CALLED)
    if len(CALLED) < 5:
        pytest.skip("run with the whole module")
    assert not missing, f"operations of /openapi.json no test above called: {missing}"
    print(json.dumps(sorted(CALLED)))


# -- authentication on: the bearer scheme and the 401s --------------------------------------------


def test_with_authentication_on_the_token_opens_what_401_closes(gen, tmp_path):
    """A second server with PIBRICK_AUTH=on and one user (added to its store before it starts):
    the generated ``AuthenticatedClient`` with the token gets the analysis; the plain ``Client``
    gets the documented 401, parsed as ``ErrorResponse``; signing in answers the session."""
    from pibrick.server.services import auth
    from pibrick.server.storage import open_store

    data = tmp_path / "auth-data"
    data.mkdir()
    store = open_store(None, data)
    try:
        token = auth.add_user(store, "ana")[1]
    finally:
        store.close()
    try:
        srv = ServerProcess(data, env={"PIBRICK_SCENE": "0", "PIBRICK_AUTH": "on"}, timeout_s=60).start()
    except ServerStartError as exc:
        pytest.fail(str(exc))
    try:
        body = model(gen, "SimilarityScalesRequest").from_dict({"length": 10, "time": 2, "density": 1.5})
        with gen.Client(base_url=srv.url, timeout=httpx.Timeout(60.0)) as anon:
            r = call(gen, anon, "physics", "similarity_scales", body=body)
            assert r.status_code == 401 and isinstance(r.parsed, model(gen, "ErrorResponse"))
            assert "authentication required" in r.parsed.detail and r.headers["WWW-Authenticate"].startswith("Bearer")
            r = call(gen, anon, "session", "sign_in", body=model(gen, "SignIn").from_dict({"name": "ana", "token": token}))
            assert r.status_code == 200 and r.parsed.auth is True and r.parsed.user == "ana"
            r = call(gen, anon, "session", "sign_in", body=model(gen, "SignIn").from_dict({"name": "ana", "token": "x" * 43}))
            assert r.status_code == 401 and r.parsed.detail == "unknown name or token"
        with gen.AuthenticatedClient(base_url=srv.url, token=token, timeout=httpx.Timeout(60.0)) as ana:
            r = call(gen, ana, "physics", "similarity_scales", body=body)
            assert r.status_code == 200 and r.parsed.velocity == pytest.approx(5.0, rel=1e-12)  # k_l / k_t
            r = call(gen, ana, "configurations", "create_configuration",
                     body=model(gen, "PresetRef").from_dict({"preset": "4x2-tractor"}))
            assert r.status_code == 201
            r = call(gen, ana, "configurations", "list_revisions", r.parsed.id)
            assert [v.author for v in r.parsed] == ["ana"]  # the token's user
    finally:
        srv.stop()
