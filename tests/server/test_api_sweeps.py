"""POST /api/v1/sweeps: the same numbers as /analysis's full_size.steady_state point by point,
nulls where there is no steady state, the 4xx answers naming the field, the client's numpy
arrays and ``pibrick sweep`` in process and against a real server process."""

from __future__ import annotations

import copy
import csv
import io
import json
import math

import numpy as np
import pytest
import tyre_reference
from pibrick.client import Client, SweepResult
from pibrick.core.models.single_track import critical_speed_mps
from pibrick.core.models.sweep import steady_state_sweep
from pibrick.server.app import create_app
from pibrick.server.cli import main
from pibrick.server.schemas import VehicleIn
from pibrick.server.services.physics import vehicle_to_core
from pibrick.server.services.sweeps import CSV_COLUMNS, MAX_POINTS, parse_speeds
from pibrick.server.settings import Settings
from pibrick_server_testdata import FULL_2AXLE, FULL_3AXLE

RTOL = 1e-12
FIELDS = ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m")

#: Oversteer: the CoG far back over a stiff front axle; critical speed about 7.1 m/s.
OVERSTEER = {
    "name": "oversteer",
    "mass_kg": 18000,
    "yaw_inertia_kgm2": 130000,
    "cog_station_m": 3.6,
    "axles": [
        {"station_m": 0.0, "cornering_stiffness_n_per_rad": 900000, "steer_ratio": 1.0},
        {"station_m": 4.0, "cornering_stiffness_n_per_rad": 200000, "steer_ratio": 0.0},
    ],
}

#: 8x4 with a steered second axle and a rear tandem.
FULL_4AXLE = {
    "name": "8x4",
    "mass_kg": 32000,
    "yaw_inertia_kgm2": 260000,
    "cog_station_m": 3.9,
    "axles": [
        {"station_m": 0.0, "cornering_stiffness_n_per_rad": 420000, "steer_ratio": 1.0},
        {"station_m": 1.95, "cornering_stiffness_n_per_rad": 420000, "steer_ratio": 0.8},
        {"station_m": 5.2, "cornering_stiffness_n_per_rad": 650000, "steer_ratio": 0.0},
        {"station_m": 6.55, "cornering_stiffness_n_per_rad": 650000, "steer_ratio": 0.0},
    ],
}

#: Null stiffnesses and inertia: estimated by translate.vehicle_to_core.
ESTIMATED = {"name": "estimated", "mass_kg": 12000, "cog_station_m": 1.9,
             "axles": [{"station_m": 0.0, "steer_ratio": 1.0}, {"station_m": 4.5}]}

VEHICLES = [FULL_2AXLE, FULL_3AXLE, FULL_4AXLE, ESTIMATED, OVERSTEER]
SPEEDS = [3.0, 6.5, 9.0, 12.5, 20.0, 33.3]
STEER_DEG = 2.5


def _sweep(client, vehicles=VEHICLES, speeds=SPEEDS, steer=STEER_DEG):
    r = client.post("/api/v1/sweeps", json={"vehicles": vehicles, "speeds_mps": speeds, "steer_deg": steer})
    assert r.status_code == 200, r.text
    assert b"NaN" not in r.content and b"Infinity" not in r.content
    return r.json()


def _close(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= RTOL * max(abs(a), abs(b))


def _loc(r) -> list:
    return [tuple(d["loc"]) for d in r.json()["detail"]]


# -- the numbers -----------------------------------------------------------------------------


@pytest.mark.parametrize("scale_model", ["same body", "LEGO build"])
def test_every_point_equals_the_analysis_full_size_steady_state(client, scale_model):
    out = _sweep(client)
    assert out["speeds_mps"] == SPEEDS
    assert len(out["results"]) == len(VEHICLES)
    nulls = 0
    for i, v in enumerate(VEHICLES):
        if scale_model == "LEGO build" and v["name"] not in ("api example", "6x2"):
            continue
        res = out["results"][i]
        for j, u in enumerate(SPEEDS):
            body = {"full_size": v, "scale_model": copy.deepcopy(v) if scale_model == "same body" else None,
                    "speed_mps": u, "steer_deg": STEER_DEG}
            r = client.post("/api/v1/analysis", json=body)
            if r.status_code == 422:  # no steady state: the full-size vehicle is unstable at u
                assert ("body", "speed_mps") in _loc(r), r.text
                assert all(res[f][j] is None for f in FIELDS), (v["name"], u)
                nulls += 1
                continue
            assert r.status_code == 200, r.text
            ss = r.json()["full_size"]["steady_state"]
            for f in FIELDS:
                assert res[f][j] is not None and _close(res[f][j], ss[f]), (v["name"], u, f, res[f][j], ss[f])
    if scale_model == "same body":
        assert nulls > 0  # the oversteering truck above its critical speed


def test_nulls_exactly_from_the_critical_speed_on(client):
    vehicle, _ = vehicle_to_core(VehicleIn.model_validate(OVERSTEER), "v")
    uc = critical_speed_mps(vehicle)
    assert uc is not None and 5 < uc < 10
    speeds = [0.5 * uc, 0.99 * uc, 1.01 * uc, 2 * uc, 39.0]
    res = _sweep(client, [OVERSTEER], speeds)["results"][0]
    for f in FIELDS:
        assert [x is None for x in res[f]] == [False, False, True, True, True], f


def test_estimated_inputs_as_the_analysis_estimates_them(client):
    # the linear law: two rigid axles with stiffness proportional to the static loads are neutral
    # steer, R = L / delta at every speed
    linear = {**ESTIMATED, "tyre": "linear"}
    res = _sweep(client, [linear], [5.0, 30.0])["results"][0]
    for radius in res["turning_radius_m"]:
        assert radius == pytest.approx(4.5 / math.radians(STEER_DEG), rel=1e-9)
    # the default tyre law (tests/core/tyre_reference.py; single front tyres, twin tyres on the driven
    # rear axle) understeers: R delta = L + K u^2 with the two-axle understeer gradient
    # K = m (l_r C_r - l_f C_f) / (L C_f C_r) (Gillespie)
    m, l_f, length = 12000.0, 1.9, 4.5
    l_r = length - l_f
    c_f = float(tyre_reference.truck_axle(m * 9.81 * l_r / length, 2))
    c_r = float(tyre_reference.truck_axle(m * 9.81 * l_f / length, 4))
    k = m * (l_r * c_r - l_f * c_f) / (length * c_f * c_r)
    assert k > 0
    speeds = [5.0, 30.0]
    res = _sweep(client, [ESTIMATED], speeds)["results"][0]
    for u, radius in zip(speeds, res["turning_radius_m"]):
        assert radius == pytest.approx((length + k * u * u) / math.radians(STEER_DEG), rel=1e-9)


def test_zero_steer_has_zero_yaw_rate_and_no_radius(client):
    res = _sweep(client, [FULL_2AXLE], [10.0], 0.0)["results"][0]
    assert res["yaw_rate_rad_s"] == [0.0] and res["turning_radius_m"] == [None]


def test_the_answer_is_the_core_sweep_of_the_translated_vehicles(client):
    out = _sweep(client)
    vehicles = [vehicle_to_core(VehicleIn.model_validate(v), "v")[0] for v in VEHICLES]
    sw = steady_state_sweep(vehicles, SPEEDS, math.radians(STEER_DEG))
    for f in FIELDS:
        got = np.array([[np.nan if x is None else x for x in row[f]] for row in out["results"]])
        np.testing.assert_array_equal(got, getattr(sw, f))


def test_resolving_complete_bodies_in_arrays_equals_one_vehicle_at_a_time():
    """resolve_vehicles (complete bodies packed straight from their numbers, estimated ones through
    vehicle_to_core) against pack_vehicles of vehicle_to_core of every body: the same arrays."""
    from pibrick.core.models.sweep import pack_vehicles
    from pibrick.server.services.sweeps import resolve_vehicles

    named = {**FULL_3AXLE, "tyre": "truck-335-65r22.5"}  # a tyre type: through vehicle_to_core
    lagged = copy.deepcopy(FULL_4AXLE)
    lagged["axles"][2]["relaxation_length_m"] = 0.9
    bodies = [VehicleIn.model_validate(v) for v in [*VEHICLES, named, lagged, ESTIMATED, FULL_2AXLE]]
    a = resolve_vehicles(bodies)
    b = pack_vehicles([vehicle_to_core(v, f"vehicles[{i}]")[0] for i, v in enumerate(bodies)])
    for f in ("x_m", "cornering_stiffness", "steer_ratios", "mass_kg", "yaw_inertia_kgm2", "n_axles"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


# -- the binary answer -----------------------------------------------------------------------


def _binary(client, vehicles=VEHICLES, speeds=SPEEDS, accept="application/msgpack"):
    return client.post("/api/v1/sweeps", json={"vehicles": vehicles, "speeds_mps": speeds, "steer_deg": STEER_DEG},
                       headers={"Accept": accept})


def test_the_binary_answer_carries_the_json_numbers_bit_for_bit(client):
    import msgspec

    out = _sweep(client)
    r = _binary(client)
    assert r.status_code == 200 and r.headers["content-type"] == "application/msgpack"
    assert r.headers["vary"] == "Accept"
    m = msgspec.msgpack.decode(r.content)  # the format as docs/api.md states it, read without the client
    assert (m["format"], m["n_vehicles"], m["n_speeds"], m["dtype"]) == ("pibrick-sweep/1", 5, 6, "<f8")
    assert np.frombuffer(m["speeds_mps"], "<f8").tolist() == SPEEDS
    for f in FIELDS:
        assert isinstance(m[f], bytes) and len(m[f]) == 5 * 6 * 8
        got = np.frombuffer(m[f], "<f8").reshape(5, 6)
        expected = np.array([[np.nan if x is None else x for x in row[f]] for row in out["results"]])
        np.testing.assert_array_equal(got, expected)  # NaN exactly where JSON has null
    assert np.isnan(np.frombuffer(m["yaw_rate_rad_s"], "<f8")[-1])  # the oversteering truck at 33 m/s
    # 4 arrays of 30 float64 and the speeds, plus the keys: no number written as text
    assert len(r.content) < 8 * (4 * 30 + 6) + 200


@pytest.mark.parametrize(
    ("accept", "binary"),
    [
        ("application/msgpack", True),
        ("application/x-msgpack", True),
        ("application/vnd.msgpack", True),
        ("application/msgpack, */*;q=0.1", True),
        ("application/json, application/msgpack;q=0.5", False),
        ("application/msgpack;q=0.5, application/json", False),
        ("application/msgpack, application/json", False),  # a tie keeps JSON
        ("application/msgpack;q=0", False),
        ("application/msgpack;q=nonsense", False),
        ("*/*", False),
        ("text/csv", False),
        ("", False),
    ],
)
def test_the_accept_header_chooses_the_answer(client, accept, binary):
    r = _binary(client, [FULL_2AXLE], [5.0], accept)
    assert r.status_code == 200
    assert r.headers["content-type"] == ("application/msgpack" if binary else "application/json")


def test_errors_stay_json_with_a_binary_accept(client):
    r = client.post("/api/v1/sweeps", json={"vehicles": [FULL_2AXLE], "speeds_mps": [-1.0], "steer_deg": 2},
                    headers={"Accept": "application/msgpack"})
    assert r.status_code == 422 and r.headers["content-type"] == "application/json"
    assert _loc(r) == [("body", "speeds_mps", 0)]


def test_the_openapi_operation_declares_the_binary_answer(client):
    op = client.get("/openapi.json").json()["paths"]["/api/v1/sweeps"]["post"]
    assert op["responses"]["200"]["content"]["application/msgpack"]["schema"] == {"type": "string", "format": "binary"}
    assert "float64" in op["responses"]["200"]["description"]


# -- pairs: full-size vehicles with their scale models ---------------------------------------

#: LEGO-sized models of FULL_2AXLE, FULL_3AXLE and FULL_4AXLE (about 1:25, stiffnesses not scaled
#: to match: the radius deviations are real), and one with null values the LEGO law estimates.
MODEL_2AXLE = {"name": "m2", "mass_kg": 1.2, "yaw_inertia_kgm2": 0.0052, "cog_station_m": 0.104,
               "axles": [{"station_m": 0.0, "cornering_stiffness_n_per_rad": 14.0, "steer_ratio": 1.0},
                         {"station_m": 0.16, "cornering_stiffness_n_per_rad": 21.0}]}
MODEL_3AXLE = {"name": "m3", "mass_kg": 1.6, "yaw_inertia_kgm2": 0.0085, "cog_station_m": 0.136,
               "axles": [{"station_m": 0.0, "cornering_stiffness_n_per_rad": 15.0, "steer_ratio": 1.0},
                         {"station_m": 0.168, "cornering_stiffness_n_per_rad": 20.0},
                         {"station_m": 0.222, "cornering_stiffness_n_per_rad": 14.0}]}
MODEL_ESTIMATED = {"name": "m-est", "mass_kg": 1.9, "cog_station_m": 0.15,
                   "axles": [{"station_m": 0.0, "steer_ratio": 1.0}, {"station_m": 0.078, "steer_ratio": 0.8},
                             {"station_m": 0.208}, {"station_m": 0.262}]}
PAIRS = [(FULL_2AXLE, MODEL_2AXLE), (FULL_3AXLE, MODEL_3AXLE), (FULL_4AXLE, MODEL_ESTIMATED)]
PAIR_SPEEDS = [4.0, 8.0, 13.9, 22.2, 30.0]


def _pair_sweep(client, pairs=PAIRS, speeds=PAIR_SPEEDS, accept="application/json"):
    body = {"vehicles": [f for f, _ in pairs], "scale_models": [m for _, m in pairs], "speeds_mps": speeds,
            "steer_deg": STEER_DEG}
    return client.post("/api/v1/sweeps", json=body, headers={"Accept": accept})


def test_every_pair_point_equals_the_analysis_of_that_pair(client):
    """Per pair and speed: the model's speed, the predicted full-size radius and the Pi groups of
    POST /analysis with that full_size and scale_model, to 1e-12; the radius deviation from the
    analysis' own two radii."""
    r = _pair_sweep(client)
    assert r.status_code == 200, r.text
    out = r.json()
    for (full, model), res in zip(PAIRS, out["results"]):
        for j, u in enumerate(PAIR_SPEEDS):
            a = client.post("/api/v1/analysis", json={"full_size": full, "scale_model": model, "speed_mps": u,
                                                      "steer_deg": STEER_DEG})
            assert a.status_code == 200, a.text
            a = a.json()
            assert _close(res["scale_model_speeds_mps"][j], a["scale_model_speed_mps"])
            assert _close(res["turning_radius_m"][j], a["full_size"]["steady_state"]["turning_radius_m"])
            predicted = a["predicted_full_size_turning_radius_m"]
            assert _close(res["predicted_turning_radius_m"][j], predicted), (full["name"], u)
            dev = 100.0 * (predicted / a["full_size"]["steady_state"]["turning_radius_m"] - 1.0)
            assert res["radius_deviation_percent"][j] == pytest.approx(dev, rel=1e-9, abs=1e-9)
            by_name = {g["name"]: g for g in a["pi_groups"]}
            assert [g["name"] for g in res["pi_groups"]] == list(by_name)
            for g in res["pi_groups"]:  # the same at every speed (one speed ratio per pair)
                assert g["deviation"] == pytest.approx(by_name[g["name"]]["deviation"], rel=1e-9, abs=1e-12)
        assert max(abs(d) for d in res["radius_deviation_percent"]) > 1.0  # real models, real deviations


def test_an_exactly_similar_model_predicts_the_full_size_radius_at_every_speed(client):
    """A model scaled with k_l = 20, k_m = 8000 and k_v = 5 (stations / 20, mass / 8000, inertia /
    (k_m k_l^2), stiffness / (k_m k_v^2 / k_l) so that every Pi_C matches at u_s = u_f / 5): every
    Pi group matches, so k_l R_s(u_f / k_v) = R_f at every speed (docs/physics.md section 9)."""
    k_l, k_m, k_v = 20.0, 8000.0, 5.0
    full = FULL_3AXLE
    model = {"name": "similar", "mass_kg": full["mass_kg"] / k_m,
             "yaw_inertia_kgm2": full["yaw_inertia_kgm2"] / (k_m * k_l * k_l),
             "cog_station_m": full["cog_station_m"] / k_l,
             "axles": [{"station_m": a["station_m"] / k_l, "steer_ratio": a["steer_ratio"],
                        "cornering_stiffness_n_per_rad": a["cornering_stiffness_n_per_rad"] / (k_m * k_v * k_v / k_l)}
                       for a in full["axles"]]}
    speeds = [2.0, 10.0, 25.0]
    res = _pair_sweep(client, [(full, model)], speeds).json()["results"][0]
    for u, us, rf, rp, dev in zip(speeds, res["scale_model_speeds_mps"], res["turning_radius_m"],
                                  res["predicted_turning_radius_m"], res["radius_deviation_percent"]):
        assert us == pytest.approx(u / k_v, rel=1e-12)
        assert rp == pytest.approx(rf, rel=1e-12)
        assert abs(dev) < 1e-9
    assert all(abs(g["deviation"]) < 1e-12 for g in res["pi_groups"])


def test_the_binary_pair_answer_carries_the_json_numbers(client):
    import msgspec

    text = _pair_sweep(client).json()
    m = msgspec.msgpack.decode(_pair_sweep(client, accept="application/msgpack").content)
    for f in ("scale_model_speeds_mps", "predicted_turning_radius_m", "radius_deviation_percent", *FIELDS):
        got = np.frombuffer(m[f], "<f8").reshape(len(PAIRS), len(PAIR_SPEEDS))
        np.testing.assert_array_equal(got, np.array([row[f] for row in text["results"]], dtype=float), err_msg=f)
    assert m["pi_groups"] == [row["pi_groups"] for row in text["results"]]
    api = Client("http://127.0.0.1", http=client)
    res = api.sweep([f for f, _ in PAIRS], PAIR_SPEEDS, STEER_DEG, scale_models=[m for _, m in PAIRS])
    res_json = api.sweep([f for f, _ in PAIRS], PAIR_SPEEDS, STEER_DEG, scale_models=[m for _, m in PAIRS],
                         binary=False)
    for f in ("predicted_turning_radius_m", "radius_deviation_percent", "scale_model_speeds_mps"):
        np.testing.assert_array_equal(getattr(res, f), getattr(res_json, f), err_msg=f)
    assert res.pi_groups == res_json.pi_groups == m["pi_groups"]
    assert api.sweep([FULL_2AXLE], [5.0], 2.0).pi_groups is None


def test_an_unstable_model_gives_nulls_in_its_pair_only(client):
    oversteer_model = {**MODEL_2AXLE, "cog_station_m": 0.15,
                       "axles": [{"station_m": 0.0, "cornering_stiffness_n_per_rad": 40.0, "steer_ratio": 1.0},
                                 {"station_m": 0.16, "cornering_stiffness_n_per_rad": 6.0}]}
    r = _pair_sweep(client, [(FULL_2AXLE, oversteer_model), (FULL_2AXLE, MODEL_2AXLE)])
    res = r.json()["results"]
    assert any(x is None for x in res[0]["predicted_turning_radius_m"])
    assert [x is None for x in res[0]["predicted_turning_radius_m"]] == [x is None for x in res[0]["radius_deviation_percent"]]
    assert all(x is not None for x in res[1]["predicted_turning_radius_m"])
    assert all(x is not None for x in res[0]["turning_radius_m"])  # the full-size truck is stable


@pytest.mark.parametrize(
    ("models", "loc", "words"),
    [
        ([MODEL_2AXLE], ["body", "scale_models"], "one scale model per vehicle"),
        ([MODEL_2AXLE, MODEL_3AXLE, MODEL_3AXLE], ["body", "scale_models", 1, "axles"], "scale_models[1].axles"),
        ([MODEL_2AXLE, MODEL_2AXLE, {**MODEL_3AXLE, "cog_station_m": 0.5}], ["body", "scale_models", 2,
                                                                             "cog_station_m"], "scale_models[2]"),
    ],
    ids=["one-model-for-three-vehicles", "axle-counts-differ", "model-cog-behind-last-axle"],
)
def test_bad_scale_models_are_422_naming_the_field(client, models, loc, words):
    r = client.post("/api/v1/sweeps", json={"vehicles": [FULL_2AXLE, FULL_2AXLE, FULL_3AXLE], "scale_models": models,
                                            "speeds_mps": [5.0], "steer_deg": 2})
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["loc"][:len(loc)] == loc and words in item["msg"], item


# -- bad input -------------------------------------------------------------------------------


def _post(client, vehicles, speeds=(5.0,), steer=STEER_DEG):
    return client.post("/api/v1/sweeps", json={"vehicles": list(vehicles), "speeds_mps": list(speeds),
                                               "steer_deg": steer})


def _raw(client, text: str):
    return client.post("/api/v1/sweeps", content=text.encode(), headers={"Content-Type": "application/json"})


def test_no_vehicles_and_too_many_vehicles_are_422_on_vehicles(client):
    for n in (0, 1001):
        r = _post(client, [FULL_2AXLE] * n)
        assert r.status_code == 422, n
        assert _loc(r) == [("body", "vehicles")], r.text


def test_too_many_speeds_is_422_on_speeds(client):
    r = _post(client, [FULL_2AXLE], [1.0] * 1001)
    assert r.status_code == 422 and _loc(r) == [("body", "speeds_mps")]


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_speeds_are_422_naming_the_element(client, token):
    body = f'{{"vehicles": [{json.dumps(FULL_2AXLE)}], "speeds_mps": [5.0, {token}], "steer_deg": 2}}'
    r = _raw(client, body)
    assert r.status_code == 422, r.text
    assert _loc(r) == [("body", "speeds_mps", 1)]
    assert "NaN" not in r.text and "Infinity" not in r.text


@pytest.mark.parametrize("speed", [0.0, -3.0, 100.5])
def test_speeds_out_of_range_are_422_naming_the_element(client, speed):
    r = _post(client, [FULL_2AXLE], [5.0, 6.0, speed])
    assert r.status_code == 422 and _loc(r) == [("body", "speeds_mps", 2)], r.text


def test_steer_out_of_range_is_422(client):
    r = _post(client, [FULL_2AXLE], steer=46.0)
    assert r.status_code == 422 and _loc(r) == [("body", "steer_deg")]


def test_an_axle_list_the_schema_refuses_names_the_vehicle(client):
    bad = {**FULL_2AXLE, "axles": FULL_2AXLE["axles"][:1]}
    r = _post(client, [FULL_2AXLE] * 3 + [bad])
    assert r.status_code == 422 and _loc(r) == [("body", "vehicles", 3, "axles")], r.text


@pytest.mark.parametrize(
    ("axles", "loc"),
    [
        ([{"station_m": 0.0, "cornering_stiffness_n_per_rad": 4e5, "steer_ratio": 1.0},
          {"station_m": 4.0, "cornering_stiffness_n_per_rad": 7e5},
          {"station_m": 3.0, "cornering_stiffness_n_per_rad": 7e5}], ("body", "vehicles", 3, "axles", 2, "station_m")),
        ([{"station_m": 0.0, "cornering_stiffness_n_per_rad": 4e5, "steer_ratio": 0.5},
          {"station_m": 4.0, "cornering_stiffness_n_per_rad": 7e5}], ("body", "vehicles", 3, "axles", 0, "steer_ratio")),
        ([{"station_m": 0.5, "cornering_stiffness_n_per_rad": 4e5, "steer_ratio": 1.0},
          {"station_m": 4.0, "cornering_stiffness_n_per_rad": 7e5}], ("body", "vehicles", 3, "axles", 0, "station_m")),
    ],
    ids=["out-of-order", "first-steer-ratio", "first-station"],
)
def test_an_axle_list_the_core_refuses_names_the_vehicle_and_axle(client, axles, loc):
    bad = {**FULL_2AXLE, "axles": axles}
    r = _post(client, [FULL_2AXLE] * 3 + [bad])
    assert r.status_code == 422, r.text
    assert _loc(r) == [loc]
    assert "vehicles[3].axles" in r.json()["detail"][0]["msg"]


@pytest.mark.parametrize("order", ["estimated body first", "complete body first"])
def test_the_first_body_at_fault_is_named_whichever_path_resolves_it(client, order):
    """A body to estimate and a complete body, both refused by the core (CoG behind the last axle):
    the answer names the first of them, as resolving the bodies one by one would."""
    estimated_bad = {**ESTIMATED, "cog_station_m": 5.0}
    complete_bad = {**FULL_2AXLE, "cog_station_m": 9.0}
    first, second = (estimated_bad, complete_bad) if order == "estimated body first" else (complete_bad, estimated_bad)
    r = _post(client, [FULL_3AXLE, first, FULL_2AXLE, second])
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["loc"][:3] == ["body", "vehicles", 1], item
    assert "vehicles[1]" in item["msg"]


def test_more_than_250000_points_is_413_with_a_detail(client):
    small = {"mass_kg": 1000, "yaw_inertia_kgm2": 1000, "cog_station_m": 1,
             "axles": [{"station_m": 0, "cornering_stiffness_n_per_rad": 1e5, "steer_ratio": 1},
                       {"station_m": 2, "cornering_stiffness_n_per_rad": 1e5}]}
    r = _post(client, [small] * 1000, [1.0 + 0.1 * k for k in range(251)])
    assert r.status_code == 413, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, str) and "251000" in detail and str(MAX_POINTS) in detail
    assert _post(client, [small] * 1000, [1.0 + 0.1 * k for k in range(250)]).status_code == 200


def test_a_sweep_body_over_1_mib_is_accepted(client, settings):
    """1000 twelve-axle trucks are about 1.4 MB of JSON: the sweep path takes bodies up to the
    upload limit, every other path keeps the body limit."""
    axles = [{"station_m": 0.0, "cornering_stiffness_n_per_rad": 412345.678901234, "steer_ratio": 1.0}]
    axles += [{"station_m": 1.2345678901 * k, "cornering_stiffness_n_per_rad": 412345.678901234 + k,
               "steer_ratio": 0.0} for k in range(1, 12)]
    truck = {"name": "twelve axles " + "x" * 80, "mass_kg": 40000, "yaw_inertia_kgm2": 400000,
             "cog_station_m": 6.0, "axles": axles}
    body = json.dumps({"vehicles": [truck] * 1000, "speeds_mps": [5.0, 10.0], "steer_deg": 2})
    assert len(body) > settings.max_body_bytes
    r = _raw(client, body)
    assert r.status_code == 200, r.text[:300]
    assert len(r.json()["results"]) == 1000
    r = client.post("/api/v1/similarity-scales", content=body.encode(), headers={"Content-Type": "application/json"})
    assert r.status_code == 413


def test_a_body_over_the_sweep_limit_is_413_naming_it(tmp_path):
    from fastapi.testclient import TestClient

    app = create_app(Settings(data_dir=tmp_path / "data", max_body_bytes=2048, max_upload_bytes=4096))
    body = json.dumps({"vehicles": [FULL_2AXLE] * 20, "speeds_mps": [5.0], "steer_deg": 2})
    assert len(body) > 4096
    with TestClient(app, base_url="http://127.0.0.1") as c:
        r = _raw(c, body)
        assert r.status_code == 413
        assert "4096 bytes" in r.json()["detail"] and "PIBRICK_MAX_UPLOAD_BYTES" in r.json()["detail"]
        r = c.post("/api/v1/sweeps", content=b"vehicles", headers={"Content-Type": "text/plain"})
        assert r.status_code == 415


def test_the_openapi_operation_documents_the_answers(client):
    op = client.get("/openapi.json").json()["paths"]["/api/v1/sweeps"]["post"]
    assert {"200", "413", "415", "422"} <= set(op["responses"])
    assert op["requestBody"]["content"]["application/json"]["schema"]["$ref"].endswith("/SweepRequest")
    assert op["responses"]["200"]["content"]["application/json"]["schema"]["$ref"].endswith("/SweepResponse")


# -- client ----------------------------------------------------------------------------------


def test_the_client_returns_the_answer_as_numpy_arrays(client):
    out = _sweep(client)
    api = Client("http://127.0.0.1", http=client)
    res = api.sweep(VEHICLES, np.array(SPEEDS), STEER_DEG)
    assert isinstance(res, SweepResult)
    np.testing.assert_array_equal(res.speeds_mps, SPEEDS)
    for f in FIELDS:
        arr = getattr(res, f)
        assert arr.shape == (len(VEHICLES), len(SPEEDS)) and arr.dtype == float
        expected = np.array([[np.nan if x is None else x for x in row[f]] for row in out["results"]])
        np.testing.assert_array_equal(arr, expected)
    assert np.isnan(res.yaw_rate_rad_s[-1, -1])  # the oversteering truck at 33 m/s


def test_the_client_decodes_both_answers_to_the_same_arrays(client):
    api = Client("http://127.0.0.1", http=client)
    binary = api.sweep(VEHICLES, SPEEDS, STEER_DEG)
    text = api.sweep(VEHICLES, SPEEDS, STEER_DEG, binary=False)
    for f in ("speeds_mps", *FIELDS):
        np.testing.assert_array_equal(getattr(binary, f), getattr(text, f), err_msg=f)
        assert getattr(binary, f).dtype == np.float64


def test_the_client_raises_the_api_error(client):
    from pibrick.client import PibrickAPIError

    api = Client("http://127.0.0.1", http=client)
    with pytest.raises(PibrickAPIError) as info:
        api.sweep([FULL_2AXLE], [5.0, -1.0], 2.0)
    assert info.value.status_code == 422 and info.value.messages == ["speeds_mps.1: Input should be greater than 0 m/s"]  # the unit of the field


# -- CLI -------------------------------------------------------------------------------------


def test_parse_speeds():
    assert parse_speeds("1:30:0.5") == [1.0 + 0.5 * k for k in range(59)]
    assert parse_speeds("0.1:0.5:0.1") == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert parse_speeds("5,10, 12.5") == [5.0, 10.0, 12.5]
    assert parse_speeds("7") == [7.0]


def _vehicles_file(tmp_path, data) -> str:
    p = tmp_path / "vehicles.json"
    p.write_text(json.dumps(data), encoding="utf-8")
    return str(p)


def test_cli_in_process_writes_the_api_numbers(tmp_path, client, capsys):
    path = _vehicles_file(tmp_path, {"vehicles": VEHICLES})
    out = tmp_path / "sweep.csv"
    assert main(["sweep", path, "--speeds", ",".join(map(str, SPEEDS)), "--steer-deg", str(STEER_DEG),
                 "-o", str(out)]) == 0
    rows = list(csv.reader(io.StringIO(out.read_text(encoding="utf-8"))))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == 1 + len(VEHICLES) * len(SPEEDS)
    api = _sweep(client)
    for row in rows[1:]:
        i, j = int(row[0]), SPEEDS.index(float(row[2]))
        assert row[1] == VEHICLES[i].get("name", "vehicle")
        for k, f in enumerate(FIELDS):
            x = api["results"][i][f][j]
            assert row[3 + k] == ("" if x is None else repr(x))
    assert "wrote 30 rows" in capsys.readouterr().err


def test_cli_errors_name_the_vehicle_of_the_file(tmp_path, capsys):
    bad = {**FULL_2AXLE, "cog_station_m": 9.0}
    path = _vehicles_file(tmp_path, [FULL_2AXLE] * 5 + [bad])
    out = tmp_path / "sweep.csv"
    assert main(["sweep", path, "--speeds", "5:10:5", "--chunk", "2", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "vehicles.5.cog_station_m" in err and "vehicles[5].cog_station_m" in err
    assert not out.exists() and not (tmp_path / "sweep.csv.part").exists()
    assert main(["sweep", path, "--speeds", "5:x:1"]) == 2
    assert main(["sweep", str(tmp_path / "missing.json"), "--speeds", "5"]) == 2


def test_cli_progress_bar_for_a_large_sweep(tmp_path, capsys):
    path = _vehicles_file(tmp_path, [FULL_2AXLE, FULL_3AXLE] * 100)
    out = tmp_path / "sweep.csv"
    assert main(["sweep", path, "--speeds", "1:30:0.5", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "sweep: 100%" in err and "200/200" in err
    assert out.read_text(encoding="utf-8").count("\n") == 1 + 200 * 59


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    from pibrick.server.devserver import ServerProcess, ServerStartError

    data = tmp_path_factory.mktemp("sweep-server")
    try:
        srv = ServerProcess(data, env={"PIBRICK_SCENE": "0"}, timeout_s=60).start()
    except ServerStartError as exc:
        pytest.fail(str(exc))
    yield srv.url
    srv.stop()


def test_cli_with_a_server_writes_the_same_csv(tmp_path, server):
    path = _vehicles_file(tmp_path, VEHICLES * 3)
    local, remote = tmp_path / "local.csv", tmp_path / "remote.csv"
    args = ["sweep", path, "--speeds", "1:40:0.5", "--steer-deg", "-1.5"]
    assert main([*args, "-o", str(local)]) == 0
    assert main([*args, "--server", server, "--chunk", "4", "-o", str(remote)]) == 0
    text = local.read_text(encoding="utf-8")
    assert text == remote.read_text(encoding="utf-8")
    assert ",,,," in text  # the oversteering truck above its critical speed


def test_cli_pair_sweep_in_process_and_through_a_server(tmp_path, client, server):
    """``--scale-models``: the pair columns hold the API's pair numbers, in process and with a
    server (chunks of 2 pairs) the same CSV."""
    from pibrick.server.services.sweeps import PAIR_CSV_COLUMNS

    vehicles = _vehicles_file(tmp_path, [f for f, _ in PAIRS])
    models = tmp_path / "models.json"
    models.write_text(json.dumps({"vehicles": [m for _, m in PAIRS]}), encoding="utf-8")
    local, remote = tmp_path / "local.csv", tmp_path / "remote.csv"
    args = ["sweep", vehicles, "--speeds", ",".join(map(str, PAIR_SPEEDS)), "--steer-deg", str(STEER_DEG),
            "--scale-models", str(models)]
    assert main([*args, "-o", str(local)]) == 0
    assert main([*args, "--server", server, "--chunk", "2", "-o", str(remote)]) == 0
    assert local.read_text(encoding="utf-8") == remote.read_text(encoding="utf-8")
    rows = list(csv.reader(io.StringIO(local.read_text(encoding="utf-8"))))
    assert tuple(rows[0]) == CSV_COLUMNS + PAIR_CSV_COLUMNS
    api = _pair_sweep(client).json()["results"]
    for row in rows[1:]:
        i, j = int(row[0]), PAIR_SPEEDS.index(float(row[2]))
        assert row[7] == PAIRS[i][1]["name"]
        for k, f in enumerate(("scale_model_speeds_mps", "predicted_turning_radius_m", "radius_deviation_percent")):
            assert row[8 + k] == repr(api[i][f][j]), (i, j, f)


def test_cli_pair_sweep_needs_one_model_per_vehicle(tmp_path, capsys):
    vehicles = _vehicles_file(tmp_path, [FULL_2AXLE, FULL_3AXLE])
    models = tmp_path / "models.json"
    models.write_text(json.dumps([MODEL_2AXLE]), encoding="utf-8")
    assert main(["sweep", vehicles, "--speeds", "5", "--scale-models", str(models)]) == 2
    assert "1 for 2 vehicles" in capsys.readouterr().err


def test_cli_with_a_server_names_the_vehicle_of_the_file(tmp_path, server, capsys):
    bad = {**FULL_2AXLE, "axles": [FULL_2AXLE["axles"][1], FULL_2AXLE["axles"][0]]}
    path = _vehicles_file(tmp_path, [FULL_2AXLE] * 5 + [bad])
    assert main(["sweep", path, "--speeds", "5", "--server", server, "--chunk", "4"]) == 2
    err = capsys.readouterr().err
    assert "422" in err and "vehicles[5].axles[0]" in err


def test_the_client_against_the_server_process(server):
    with Client(server) as api:
        res = api.sweep(VEHICLES, SPEEDS, STEER_DEG)
    vehicles = [vehicle_to_core(VehicleIn.model_validate(v), "v")[0] for v in VEHICLES]
    sw = steady_state_sweep(vehicles, SPEEDS, math.radians(STEER_DEG))
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(res, f), getattr(sw, f))
