"""Physics endpoints through HTTP, against independent numbers (closed forms, limiting cases)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import tyre_reference
from pibrick_server_testdata import FULL_2AXLE, FULL_3AXLE, scaled_vehicle


def _analysis(client, full, scale, speed=15.0, steer=2.0, length_scale=None):
    body = {"full_size": full, "scale_model": scale, "length_scale": length_scale, "speed_mps": speed, "steer_deg": steer}
    r = client.post("/api/v1/analysis", json=body)
    assert r.status_code == 200, r.text
    return r.json()


def test_two_axle_steady_state_matches_the_textbook_understeer_formula(client):
    # physics.md section 2: delta = L/R + K u^2 / R, K = m (l_r C_r - l_f C_f) / (L C_f C_r)
    u, delta = 15.0, math.radians(2.0)
    m, L, l_f = 18000.0, 4.0, 2.6
    l_r = L - l_f
    c_f, c_r = 400000.0, 700000.0
    K = m * (l_r * c_r - l_f * c_f) / (L * c_f * c_r)
    R = (L + K * u**2) / delta
    scale = scaled_vehicle(FULL_2AXLE, 25.0, 1 / 9000, 1 / 10000)
    res = _analysis(client, FULL_2AXLE, scale, u, 2.0)
    ss = res["full_size"]["steady_state"]
    assert ss["turning_radius_m"] == pytest.approx(R, rel=1e-9)
    assert ss["yaw_rate_rad_s"] == pytest.approx(u / R, rel=1e-9)
    assert ss["lateral_acceleration_mps2"] == pytest.approx(u**2 / R, rel=1e-9)
    # state matrix of physics.md section 2, written out here
    x = np.array([l_f, -l_r])
    c = np.array([c_f, c_r])
    A = [
        [-c.sum() / (m * u), -(x * c).sum() / (m * u**2) - 1],
        [-(x * c).sum() / 130000.0, -(x**2 * c).sum() / (130000.0 * u)],
    ]
    assert np.allclose(res["full_size"]["state_matrix"], A, rtol=1e-12)
    assert np.allclose(res["full_size"]["input_vector"], [c_f / (m * u), l_f * c_f / 130000.0], rtol=1e-12)
    eig = np.sort_complex(np.array([complex(e["re"], e["im"]) for e in res["full_size"]["eigenvalues"]]))
    ref = np.sort_complex(np.linalg.eigvals(np.array(A)))
    assert np.allclose(eig, ref, rtol=1e-9)


def test_a_similar_scale_model_reproduces_the_full_size_radius(client):
    # exact similarity (every Pi group equal) -> deviations 0, similarity error 0 and k_l R_s = R_f
    scale = scaled_vehicle(FULL_3AXLE, 25.0, 1 / 10000, 1 / 12000)
    res = _analysis(client, FULL_3AXLE, scale, 20.0, 1.5)
    assert res["scale_factors"]["length"] == pytest.approx(25.0, rel=1e-12)
    assert [g["name"] for g in res["pi_groups"]][:4] == ["Pi_I", "Pi_C,1", "Pi_C,2", "Pi_C,3"]
    for g in res["pi_groups"]:
        assert abs(g["deviation"]) < 1e-9, g
    assert res["predicted_full_size_turning_radius_m"] == pytest.approx(
        res["full_size"]["steady_state"]["turning_radius_m"], rel=1e-9
    )
    assert res["similarity_error"]["magnitude"] < 1e-9
    assert abs(res["similarity_error"]["phase_deg"]) < 1e-6
    # Pi_C equal: u_s^2 = u_f^2 (C_s l_s / m_s) / (C_f l_f / m_f) = 400 * 10000/(12000*25)
    assert res["scale_model_speed_mps"] == pytest.approx(20.0 * math.sqrt(10000 / 12000 / 25), rel=1e-9)


def test_negative_steer_turns_right(client):
    scale = scaled_vehicle(FULL_2AXLE, 25.0, 1 / 9000, 1 / 10000)
    res = _analysis(client, FULL_2AXLE, scale, 15.0, -2.0)
    assert res["full_size"]["steady_state"]["turning_radius_m"] < 0
    assert res["predicted_full_size_turning_radius_m"] < 0


def test_null_inertia_and_stiffness_are_estimated_and_said_so(client):
    full = copy.deepcopy(FULL_2AXLE)
    full["yaw_inertia_kgm2"] = None
    full["axles"][1]["cornering_stiffness_n_per_rad"] = None
    scale = scaled_vehicle(FULL_2AXLE, 25.0, 1 / 9000, 1 / 10000)
    res = _analysis(client, full, scale)
    text = " ".join(res["assumptions"])
    assert "full_size.yaw_inertia_kgm2 estimated" in text
    assert "full_size.axles[1].cornering_stiffness_n_per_rad estimated" in text
    # lever rule: rear load = m g l_f / L; the driven rear axle (the first rigid one behind the CoG)
    # on twin tyres with the truck tyre law (tests/core/tyre_reference.py)
    c_r = float(tyre_reference.truck_axle(18000 * 9.81 * 2.6 / 4.0, 4))
    b = res["full_size"]["state_matrix"][0][0]
    assert b == pytest.approx(-(400000 + c_r) / (18000 * 15.0), rel=1e-9)


def test_axle_count_mismatch_names_the_field(client):
    scale = scaled_vehicle(FULL_2AXLE, 25.0, 1 / 9000, 1 / 10000)
    body = {"full_size": FULL_3AXLE, "scale_model": scale, "speed_mps": 10, "steer_deg": 1}
    r = client.post("/api/v1/analysis", json=body)
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "scale_model", "axles"]


@pytest.mark.parametrize(
    ("patch", "loc", "text"),
    [
        pytest.param({"speed_mps": -1}, ["body", "speed_mps"], "greater than 0", id="negative-speed"),
        pytest.param({"speed_mps": "fast"}, ["body", "speed_mps"], "valid number", id="speed-not-a-number"),
        pytest.param({"steer_deg": 0}, ["body", "steer_deg"], "0.001", id="zero-steer"),
        pytest.param({"steer_deg": 90}, ["body", "steer_deg"], "less than or equal to 45", id="steer-out-of-range"),
        pytest.param({"bogus": 1}, ["body", "bogus"], "Extra inputs", id="unknown-field"),
    ],
)
def test_bad_analysis_bodies_answer_422_naming_the_field(client, patch, loc, text):
    body = {"full_size": FULL_2AXLE, "scale_model": scaled_vehicle(FULL_2AXLE, 25, 1e-4, 1e-4), "speed_mps": 10, "steer_deg": 1}
    body.update(patch)
    r = client.post("/api/v1/analysis", json=body)
    assert r.status_code == 422
    d = r.json()["detail"]
    assert any(e["loc"] == loc and text in e["msg"] for e in d), d


def test_core_domain_errors_carry_the_body_path(client):
    full = copy.deepcopy(FULL_3AXLE)
    full["axles"][2]["station_m"] = 4.0  # behind axle 2 at 4.2: not front to rear
    body = {"full_size": full, "scale_model": scaled_vehicle(FULL_3AXLE, 25, 1e-4, 1e-4), "speed_mps": 10, "steer_deg": 1}
    r = client.post("/api/v1/analysis", json=body)
    assert r.status_code == 422
    (err,) = r.json()["detail"]
    assert err["loc"] == ["body", "full_size", "axles", 2, "station_m"]
    assert "full_size.axles[2].station_m" in err["msg"]


def test_one_axle_vehicle_is_rejected_as_too_short_a_list(client):
    full = copy.deepcopy(FULL_2AXLE)
    full["axles"] = full["axles"][:1]
    r = client.post("/api/v1/analysis", json={"full_size": full, "speed_mps": 10, "steer_deg": 1})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "full_size", "axles"]


def test_lego_build_of_the_layout_when_scale_model_is_null(client, presets_available):
    body = {"full_size": FULL_3AXLE, "scale_model": None, "length_scale": 25, "speed_mps": 15, "steer_deg": 2}
    r = client.post("/api/v1/analysis", json=body)
    assert r.status_code == 200, r.text
    res = r.json()
    assert res["scale_factors"]["length"] == pytest.approx(25.0, rel=0.05)  # stations snap to the 8 mm grid
    assert len(res["scale_model"]["state_matrix"]) == 2
    assert any("LEGO build" in a for a in res["assumptions"])


# -- frequency response --------------------------------------------------------------------


def test_frequency_response_matches_the_state_space_transfer_function(client):
    w = [0.1, 0.5, 1.0, 3.0, 10.0]
    u = 20.0
    r = client.post("/api/v1/frequency-response", json={"vehicle": FULL_2AXLE, "speed_mps": u, "frequencies_rad_s": w})
    assert r.status_code == 200, r.text
    res = r.json()
    # G(jw) = (jw I - A)^-1 b with A, b of physics.md section 2 (solved here by numpy)
    m, iz = 18000.0, 130000.0
    x = np.array([2.6, -1.4])
    c = np.array([400000.0, 700000.0])
    k = np.array([1.0, 0.0])
    A = np.array([[-c.sum() / (m * u), -(x * c).sum() / (m * u**2) - 1], [-(x * c).sum() / iz, -(x**2 * c).sum() / (iz * u)]])
    b = np.array([(k * c).sum() / (m * u), (k * x * c).sum() / iz])
    G = np.array([np.linalg.solve(1j * wi * np.eye(2) - A, b) for wi in w])
    assert np.allclose(res["yaw_rate"]["magnitude"], np.abs(G[:, 1]), rtol=1e-9)
    assert np.allclose(res["sideslip"]["magnitude"], np.abs(G[:, 0]), rtol=1e-9)
    phase = np.degrees(np.unwrap(np.angle(G[:, 1])))
    assert np.allclose(res["yaw_rate"]["phase_deg"], phase, atol=1e-7)


@pytest.mark.parametrize(
    ("freqs", "text"),
    [
        pytest.param([], "at least 1", id="empty"),
        pytest.param([1.0] * 2001, "at most 2000", id="oversized"),
        pytest.param([2.0, 1.0], "strictly increasing", id="decreasing"),
    ],
)
def test_bad_frequency_lists_answer_422(client, freqs, text):
    r = client.post("/api/v1/frequency-response", json={"vehicle": FULL_2AXLE, "speed_mps": 10, "frequencies_rad_s": freqs})
    assert r.status_code == 422
    d = r.json()["detail"]
    assert d[0]["loc"] == ["body", "frequencies_rad_s"], d
    assert text in d[0]["msg"]


# -- Pi groups, scales, steering ----------------------------------------------------------------

_MLT = {"m": {"M": 1}, "u": {"L": 1, "T": -1}, "l": {"L": 1}, "C": {"M": 1, "L": 1, "T": -2}, "I_z": {"M": 1, "L": 2}}


def test_pi_groups_of_the_single_track_model(client):
    qs = [{"symbol": s, "dimensions": d} for s, d in _MLT.items()]
    r = client.post("/api/v1/pi-groups", json={"quantities": qs, "repeating": ["m", "u", "l"]})
    assert r.status_code == 200, r.text
    res = r.json()
    assert res["rank"] == 3
    # hand-solved: C l/(m u^2) and I_z/(m l^2)
    groups = {g["expression"]: g["exponents"] for g in res["groups"]}
    assert groups["C*l/(m*u^2)"] == {"C": "1", "m": "-1", "u": "-2", "l": "1"}
    assert groups["I_z/(m*l^2)"] == {"I_z": "1", "m": "-1", "l": "-2"}


def test_fractional_exponents_are_exact_strings(client):
    # g (L T^-2) with l repeating alone over L, T: omega = T^-1 -> omega * l^(1/2) * g^(-1/2)
    qs = [{"symbol": "l", "dimensions": {"L": 1}}, {"symbol": "g", "dimensions": {"L": 1, "T": -2}},
          {"symbol": "w", "dimensions": {"T": -1}}]
    res = client.post("/api/v1/pi-groups", json={"quantities": qs, "repeating": ["l", "g"]}).json()
    assert res["groups"][0]["exponents"] == {"w": "1", "l": "1/2", "g": "-1/2"}


def test_pi_groups_unknown_repeating_symbol_names_the_index(client):
    qs = [{"symbol": s, "dimensions": d} for s, d in _MLT.items()]
    r = client.post("/api/v1/pi-groups", json={"quantities": qs, "repeating": ["m", "v", "l"]})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "repeating", 1]


def test_similarity_scales_follow_prt_eq_1_to_11(client):
    r = client.post("/api/v1/similarity-scales", json={"length": 10, "time": 2, "density": 1.5})
    assert r.status_code == 200
    s = r.json()
    k_l, k_t, k_rho = 10.0, 2.0, 1.5
    k_m = k_rho * k_l**3
    k_f = k_m * k_l / k_t**2
    expected = {
        "area": k_l**2, "volume": k_l**3, "velocity": k_l / k_t, "acceleration": k_l / k_t**2, "mass": k_m,
        "moment_of_inertia": k_m * k_l**2, "force": k_f, "frequency": 1 / k_t, "stiffness": k_f / k_l,
        "damping": k_f * k_t / k_l, "torque": k_f * k_l, "torsional_stiffness": k_f * k_l,
        "torsional_damping": k_f * k_l * k_t, "power": k_f * k_l / k_t,
    }
    assert s == pytest.approx(expected, rel=1e-12)


def test_similarity_scales_overflow_is_422_not_infinity(client):
    r = client.post("/api/v1/similarity-scales", json={"length": 1e-200, "time": 1.0, "density": 1.0})
    assert r.status_code == 422


GEOMETRY = {
    "actuator_arm_mm": 40.0,
    "actuator_anchor_lateral_mm": -100.0,
    "actuator_anchor_longitudinal_mm": 10.0,
    "kingpin_track_mm": 160.0,
    "steering_arm_mm": 24.0,
    "trapezoid_angle_deg": 15.0,
    "actuator_stroke_mm": None,
}


def test_straight_ahead_actuator_length_gives_zero_steer(client):
    # physics.md section 5: l_0 = sqrt(L^2 + (l_a1 - l_d)^2) is the zero-steer length
    l0 = math.hypot(-100.0, 40.0 - 10.0)
    r = client.post("/api/v1/steering-axle/angle", json={"geometry": GEOMETRY, "actuator_length_mm": l0})
    assert r.status_code == 200, r.text
    res = r.json()
    assert res["right_deg"] == pytest.approx(0.0, abs=1e-7)
    assert res["left_deg"] == pytest.approx(0.0, abs=1e-7)


def test_actuator_length_and_angle_are_inverse(client):
    r = client.post("/api/v1/steering-axle/actuator-length", json={"geometry": GEOMETRY, "ackermann_deg": 8.0})
    assert r.status_code == 200, r.text
    res = r.json()
    back = client.post(
        "/api/v1/steering-axle/angle", json={"geometry": GEOMETRY, "actuator_length_mm": res["actuator_length_mm"]}
    ).json()
    assert back["ackermann_deg"] == pytest.approx(8.0, abs=1e-8)
    assert (back["right_deg"] + back["left_deg"]) / 2 == pytest.approx(8.0, abs=1e-8)  # eq. 3-12
    assert back["right_deg"] == pytest.approx(res["right_deg"], abs=1e-8)


def test_bad_geometry_names_the_geometry_field(client):
    g = dict(GEOMETRY, trapezoid_angle_deg=95.0)
    r = client.post("/api/v1/steering-axle/angle", json={"geometry": g, "actuator_length_mm": 100})
    assert r.status_code == 422
    err = r.json()["detail"][0]
    assert err["loc"] == ["body", "geometry", "trapezoid_angle_deg"]
    assert "90" in err["msg"]


def test_unreachable_angle_is_422(client):
    r = client.post("/api/v1/steering-axle/actuator-length", json={"geometry": GEOMETRY, "ackermann_deg": 89.0})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"][:2] == ["body", "ackermann_deg"]
