"""The verdict an engineer signs (docs/physics.md sections 4.10, 9.8, 9.9, 11.3), each part against a
second method: the lagged frequency response against python-control on the lagged state space and
against the unlagged closed form in the limit sigma -> 0; the tyre law against its closed form
written out from its source (tests/core/tyre_reference.py); the verdict's rules on hand-made checks;
the one speed ratio of a tractor-semitrailer against the least-squares formula by hand; the radius
checks against the 2x2 steady state written out here."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import tyre_reference
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.config.presets import preset_configuration, preset_ids
from pibrick.core.errors import InvalidParameter
from pibrick.core.estimation.tyres import LEGO_TYRE, TRUCK_TYRE, axle_cornering_stiffness
from pibrick.core.models import single_track
from pibrick.core.models.lagged import lagged_responses, lagged_state_space
from pibrick.core.models.vehicle import Axle, Vehicle
from pibrick.core.signoff import configuration_signoff, manoeuvre_speeds
from pibrick.core.similarity.responses import BAND_HIGH, band_limit
from pibrick.core.similarity.verdict import Check, verdict_from_checks

G = 9.81


def _vehicle(sigma: float) -> Vehicle:
    # a 3-axle truck with a steered tag (k_3 = -0.3), all axles with relaxation length sigma
    return Vehicle("t", 18000.0, 130000.0, 2.6, (
        Axle(0.0, 400e3, 1.0, sigma), Axle(4.0, 700e3, 0.0, sigma), Axle(5.3, 350e3, -0.3, sigma)))


# ---------------------------------------------------------------------------------------------
# the lagged single-track model
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("u", [5.0, 15.0, 25.0])
def test_lagged_response_equals_python_control_on_the_lagged_state_space(u):
    v = _vehicle(0.7)
    w = np.logspace(-1.5, 1.5, 25)
    lr = lagged_responses(v, u, w)
    a, b, c, d = lagged_state_space(v, u)
    h = control.frequency_response(control.ss(a, b, c, d), w).frdata  # (3 outputs, 1 input, n)
    np.testing.assert_allclose(lr.sideslip, h[0, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(lr.yaw_rate, h[1, 0], rtol=1e-9)
    np.testing.assert_allclose(lr.lateral_acceleration, h[2, 0], rtol=1e-9)


def test_without_lag_the_response_is_the_single_track_closed_form():
    v = _vehicle(0.0)
    w = np.logspace(-1, 1, 9)
    lr = lagged_responses(v, 15.0, w)
    fr = single_track.frequency_response(v, 15.0, w)
    np.testing.assert_allclose(np.abs(lr.yaw_rate), fr.yaw_rate_magnitude, rtol=1e-12)
    np.testing.assert_allclose(np.degrees(np.angle(lr.sideslip)), fr.sideslip_phase_deg, atol=1e-9)


def test_the_lag_leaves_the_steady_state_and_adds_phase():
    lagged, plain = _vehicle(0.7), _vehicle(0.0)
    w = np.array([1e-6, 2.0])
    a, b = lagged_responses(lagged, 15.0, w), lagged_responses(plain, 15.0, w)
    ss = single_track.steady_state(plain, 15.0, 1.0)
    assert a.yaw_rate[0].real == pytest.approx(ss.yaw_rate_rad_s, rel=1e-6)
    assert a.lateral_acceleration[0].real == pytest.approx(ss.lateral_acceleration_mps2, rel=1e-6)
    assert np.angle(a.yaw_rate[1]) < np.angle(b.yaw_rate[1])  # the lagged force comes later


@pytest.mark.parametrize("u", [8.0, 22.0])
def test_lagged_step_equals_python_control_and_settles_on_the_steady_state(u):
    """lagged_step_steer (scipy.signal.lsim on the lagged state space) against python-control's
    step_response of the same system, and its end against the closed-form steady state (the lag
    does not change it)."""
    from pibrick.core.models.lagged import lagged_step_steer

    v, d = _vehicle(0.7), math.radians(2.0)
    t = np.linspace(0.0, 12.0, 1201)
    st = lagged_step_steer(v, u, d, t)
    resp = control.step_response(control.ss(*lagged_state_space(v, u)), t)
    y = np.asarray(resp.outputs).reshape(3, t.size) * d  # (3 outputs, n) per unit step
    np.testing.assert_allclose(st.sideslip_rad, y[0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(st.yaw_rate_rad_s, y[1], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(st.lateral_acceleration_mps2, y[2], rtol=1e-8, atol=1e-10)
    ss = single_track.steady_state(v, u, d)
    assert st.yaw_rate_rad_s[-1] == pytest.approx(ss.yaw_rate_rad_s, rel=1e-6)
    assert st.sideslip_rad[-1] == pytest.approx(ss.sideslip_rad, rel=1e-6)
    # every side force starts at zero: no lateral acceleration at t = 0, unlike the model without lag
    assert st.lateral_acceleration_mps2[0] == 0.0
    assert single_track.step_steer(v, u, d, t).lateral_acceleration_mps2[0] > 0.0


def test_lagged_step_tends_to_the_single_track_step_as_sigma_goes_to_zero():
    from pibrick.core.models.lagged import lagged_step_steer

    t = np.linspace(0.0, 6.0, 601)
    plain = single_track.step_steer(_vehicle(0.0), 15.0, 0.02, t).yaw_rate_rad_s
    errs = [np.max(np.abs(lagged_step_steer(_vehicle(s), 15.0, 0.02, t).yaw_rate_rad_s - plain)) for s in (1e-2, 1e-4)]
    assert errs[1] < 2e-2 * errs[0]  # first order in sigma: 100 x shorter, about 100 x closer
    assert errs[1] < 1e-4 * np.max(np.abs(plain))  # sigma = 0.1 mm: a lag of sigma/u = 7 us


def test_lagged_step_refuses_a_bad_grid_and_steer():
    from pibrick.core.models.lagged import lagged_step_steer

    v = _vehicle(0.7)
    for t in (np.array([0.0]), np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.1, 0.3]), np.array([0.0, np.nan])):
        with pytest.raises(InvalidParameter) as e:
            lagged_step_steer(v, 10.0, 0.02, t)
        assert e.value.field == "t_s"
    with pytest.raises(InvalidParameter) as e:
        lagged_step_steer(v, 10.0, math.nan, np.linspace(0, 1, 5))
    assert e.value.field == "steer_rad"


def test_lagged_state_space_needs_every_relaxation_length():
    with pytest.raises(InvalidParameter, match=r"axles\[0\].relaxation_length_m must be greater than 0 m") as e:
        lagged_state_space(_vehicle(0.0), 10.0)
    assert e.value.field == "axles[0].relaxation_length_m"


def test_band_rule_ends_where_the_path_frequency_reaches_one_over_sigma():
    full, scale = _vehicle(0.7), _vehicle(0.0)
    assert band_limit(full, scale) == pytest.approx(5.3 / 0.7, rel=1e-12)
    assert band_limit(_vehicle(0.0), _vehicle(0.0)) == BAND_HIGH
    assert band_limit(_vehicle(0.1), _vehicle(0.0)) == BAND_HIGH  # 5.3/0.1 = 53 > 10


# ---------------------------------------------------------------------------------------------
# the tyre law
# ---------------------------------------------------------------------------------------------
def test_tyre_law_is_the_magic_formula_closed_form():
    loads = np.array([0.0, 10e3, 35e3, 70e3, 110e3])
    for n in (2, 4):
        np.testing.assert_allclose(axle_cornering_stiffness(loads, TRUCK_TYRE, n), tyre_reference.truck_axle(loads, n), rtol=1e-13)
    np.testing.assert_allclose(axle_cornering_stiffness([1.0, 3.0, 6.0], LEGO_TYRE, 2), tyre_reference.lego_axle([1.0, 3.0, 6.0]), rtol=1e-13)
    assert LEGO_TYRE.nominal_coefficient_per_rad == pytest.approx(5.0, rel=1e-12)
    # nominal coefficient of the Goodyear tyre at FNOMIN: |PKY1| sin(2 atan(1/PKY2)) = 6.666 /rad
    assert TRUCK_TYRE.nominal_coefficient_per_rad == pytest.approx(9.5432 * math.sin(2 * math.atan(1 / 2.4559)), rel=1e-12)


def test_tyre_law_is_degressive_and_twin_tyres_carry_load_stiffer():
    f = np.linspace(1e3, 120e3, 50)
    coef = axle_cornering_stiffness(f, TRUCK_TYRE, 2) / f
    assert np.all(np.diff(coef) < 0)  # C/F_z falls with load
    # light-load limit 2 n c1 / (n c2) = 2 c1/c2 per unit load, whatever the tyre count
    assert axle_cornering_stiffness(1.0, TRUCK_TYRE, 4) == pytest.approx(2 * 9.5432 / 2.4559, rel=1e-6)
    # the same axle load on twin tyres is stiffer per newton than on singles
    assert axle_cornering_stiffness(110e3, TRUCK_TYRE, 4) > axle_cornering_stiffness(110e3, TRUCK_TYRE, 2)


def test_tyre_law_rejects_bad_counts_and_loads():
    with pytest.raises(InvalidParameter, match="tyres_per_axle must be a whole number from 1 to 8"):
        axle_cornering_stiffness(1e4, TRUCK_TYRE, 0)
    with pytest.raises(InvalidParameter, match="axle_load_n must be finite and at least 0 N"):
        axle_cornering_stiffness(-1.0, TRUCK_TYRE, 2)


def test_the_estimated_trucks_understeer():
    # single steer tyres, twin drive tyres and the degressive law: the understeer gradient of every
    # rigid preset's full-size model is positive (static balance sum x_i F_z,i = 0 no longer cancels)
    for pid in ("4x2-tractor", "6x2-tag", "6x4"):
        v, _ = full_size_vehicle(preset_configuration(pid))
        x, c = v.x_m, v.cornering_stiffness
        assert float(np.sum(x * c)) < 0.0, pid  # sum x_i C_i < 0: the rear axles are stiffer about the CoG


# ---------------------------------------------------------------------------------------------
# the verdict's rules
# ---------------------------------------------------------------------------------------------
def test_verdict_rules_on_hand_made_checks():
    checks = [Check("Pi_I", "pi_group", 2.5, False), Check("radius at 5.00 m/s", "steady_state", 4.0, False),
              Check("yaw-rate response", "response", 1.0, False)]
    v = verdict_from_checks(checks, 5.0)
    assert v.similar and v.achieved_percent == 5.0 and v.worst.check == "radius at 5.00 m/s"
    assert [c.within for c in v.checks] == [True, True, True]
    assert v.text.startswith("similar within 5 %: all 3 checks")
    assert "the spread from estimated inputs was not computed" not in v.text
    v3 = verdict_from_checks(checks, 3.0, uncertainty_computed=False)
    assert not v3.similar and [c.within for c in v3.checks] == [True, False, True]
    assert v3.text.startswith("not similar within 3 %: 1 of 3 checks") and v3.text.endswith("was not computed")
    worse = verdict_from_checks([*checks, Check("Pi_m,2", "pi_group", 91.9, False)], 5.0)
    assert worse.achieved_percent is None and worse.worst.check == "Pi_m,2"
    assert verdict_from_checks([Check("a", "pi_group", 20.0, False)]).achieved_percent == 20.0
    with pytest.raises(InvalidParameter, match="tolerance_percent must lie within 0"):
        verdict_from_checks(checks, 0.0)
    with pytest.raises(InvalidParameter, match="value_percent must be finite"):
        verdict_from_checks([Check("x", "pi_group", float("nan"), False)])


# ---------------------------------------------------------------------------------------------
# the signoff of a configuration
# ---------------------------------------------------------------------------------------------
def test_tractor_semitrailer_verdict_covers_the_trailer_with_one_speed():
    config = preset_configuration("tractor-semitrailer")
    so = configuration_signoff(config)
    v = so.verdict
    assert not v.similar
    names = {c.check for c in v.checks if c.kind == "pi_group"}
    for g in ("Pi_m,2", "Pi_I,2", "Pi_C,2.1", "Pi_C,2.2", "Pi_C,2.3", "Pi_C,1"):
        assert g in names
    # every compared group is a check with value 100 |deviation|
    by = {c.check: c for c in v.checks}
    for g in so.pi_groups:
        assert by[g.name].value_percent == pytest.approx(100 * abs(g.deviation), rel=1e-12)
    # one model speed: the least-squares match over every stiffness group of both units, by hand
    full, lego = so.combination.full_size.combination, so.combination.scale_model.combination
    cf = np.concatenate([full.tractor.cornering_stiffness, full.trailer.cornering_stiffness_n_per_rad])
    cs = np.concatenate([lego.tractor.cornering_stiffness, lego.trailer.cornering_stiffness_n_per_rad])
    qf = cf * full.tractor.reference_length_m / full.tractor.mass_kg
    qs = cs * lego.tractor.reference_length_m / lego.tractor.mass_kg
    ratio = math.sqrt(math.exp(np.mean(np.log(qs / qf))))
    u_f = config.test_speed_mps
    assert so.analysis.scale_model_speed_mps == pytest.approx(ratio * u_f, rel=1e-12)
    assert so.build.scale_model_speed_mps == pytest.approx(ratio * u_f, rel=1e-12)
    assert so.combination.scale_model_speed_mps == pytest.approx(ratio * u_f, rel=1e-12)
    # one radius check per distinct test speed, and the three combination responses
    assert [c.check for c in v.checks if c.kind == "steady_state"] == [f"radius at {u:.2f} m/s" for u in manoeuvre_speeds(config)]
    assert {c.check for c in v.checks if c.kind == "response"} == {
        "tractor yaw-rate response", "trailer yaw-rate response", "articulation response"}


def _radius_per_rad(v: Vehicle, u: float) -> float:
    # the 2x2 steady state of docs/physics.md section 4 written out: R delta = u / (r / delta)
    c, x, k = v.cornering_stiffness, v.x_m, v.steer_ratios
    m, iz = v.mass_kg, v.yaw_inertia_kgm2
    a = np.array([[-c.sum() / (m * u), -(x * c).sum() / (m * u * u) - 1.0],
                  [-(x * c).sum() / iz, -(x * x * c).sum() / (iz * u)]])
    b = np.array([(k * c).sum() / (m * u), (k * x * c).sum() / iz])
    r = -np.linalg.solve(a, b)[1]
    return u / r


def test_6x4_radius_checks_are_the_answer_own_radii():
    config = preset_configuration("6x4")
    so = configuration_signoff(config)
    k_l = so.analysis.scale_factors.length
    checks = [c for c in so.verdict.checks if c.kind == "steady_state"]
    assert len(checks) == len(manoeuvre_speeds(config))
    for chk, u in zip(checks, manoeuvre_speeds(config)):
        r_f = _radius_per_rad(so.full, u)
        r_s = _radius_per_rad(so.build.vehicle, u * so.speed_ratio)
        assert chk.value_percent == pytest.approx(100 * abs(k_l * r_s / r_f - 1.0), rel=1e-9)
    # the full-size 6x4 understeers: its radius grows with speed
    radii = [_radius_per_rad(so.full, u) for u in sorted(manoeuvre_speeds(config))]
    assert radii == sorted(radii) and radii[-1] > radii[0]


@pytest.mark.parametrize("pid", preset_ids())
def test_every_preset_verdict_is_consistent(pid):
    so = configuration_signoff(preset_configuration(pid))
    v = so.verdict
    assert v.similar == all(c.value_percent <= v.tolerance_percent for c in v.checks)
    assert v.worst.value_percent == max(c.value_percent for c in v.checks)
    kinds = {c.kind for c in v.checks}
    assert {"pi_group", "steady_state", "response"} <= kinds
    assert v.text.startswith("similar within") == v.similar
    assert {g.name for g in so.pi_groups} <= {c.check for c in v.checks}


def test_a_tighter_tolerance_can_only_fail_more():
    config = preset_configuration("6x2-tag")
    loose, tight = configuration_signoff(config, 20.0).verdict, configuration_signoff(config, 1.0).verdict
    assert sum(c.within for c in tight.checks) <= sum(c.within for c in loose.checks)
    assert loose.achieved_percent == tight.achieved_percent  # achieved does not depend on the tolerance
