"""Tests of the tractor-semitrailer similarity analysis (pibrick.core.combination).

Independent results named in each test: the closed-form low-speed off-tracking
``R_2^2 = R_1^2 + c^2 - L_2^2`` with ``R_1 = L_1 / tan(delta)`` (docs/physics.md section 6), the
section 2 single-track model (:mod:`pibrick.core.models.single_track`) as the light-trailer limit, the
least-squares scale-model speed by ``scipy.optimize.minimize_scalar``, hand sums over the LEGO
trailer's parts (parts.json masses), ``scipy.signal.freqresp`` of the combination's state space,
and sign / speed invariances.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import tyre_reference
from pibrick.core.combination import analyse_combination
from pibrick.core.config.configuration import ModuleKind, Trailer
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.config.presets import preset_configuration
from pibrick.core.errors import InfeasibleBuild, InvalidParameter
from pibrick.core.lego.build import lego_build
from pibrick.core.lego.catalogue import module_spec, part
from pibrick.core.lego.semitrailer import lego_semitrailer
from pibrick.core.models import articulated as ar
from pibrick.core.models import single_track as st
from pibrick.core.models.vehicle import G
from pibrick.core.similarity.combination import compare_combination_pi_groups
from scipy.optimize import minimize_scalar


@pytest.fixture(scope="module")
def config():
    return preset_configuration("tractor-semitrailer")


@pytest.fixture(scope="module")
def result(config):
    return analyse_combination(config)


def test_no_trailer_is_an_error_naming_the_field():
    with pytest.raises(InvalidParameter) as e:
        analyse_combination(preset_configuration("6x2-tag"))
    assert e.value.field == "trailer"


def test_lego_trailer_axles_are_snapped_scaled_offsets(config, result):
    # 1000 e_j / 25 = 256, 308, 360 mm -> multiples of 8 mm: 256, 304 (308/8 = 38.5, half to even), 360
    lt = result.lego_trailer
    assert lt.axle_offsets_exact_mm == pytest.approx((256.0, 308.0, 360.0))
    assert lt.axle_offsets_mm == (256.0, 304.0, 360.0)
    assert lt.kingpin_station_mm == next(p.station_mm for p in lego_build(config).modules if p.kind == ModuleKind.FIFTH_WHEEL)


def test_lego_trailer_mass_is_the_sum_of_its_parts(result):
    lt = result.lego_trailer
    by_hand = sum(part(n).mass_g * q for n, q in lt.parts)
    assert lt.mass_kg * 1000.0 == pytest.approx(by_hand, rel=1e-12)
    # three rigid axle modules' parts are in the BOM
    axle = dict(module_spec(ModuleKind.TAG_AXLE, steered=False).parts)
    for n, q in axle.items():
        assert dict(lt.parts)[n] >= 3 * q
    # kingpin load by the lever rule about the CoG; the rest shared by the axles
    e_bar = np.mean(lt.axle_offsets_mm) / 1000.0
    fk = lt.mass_kg * G * (e_bar - lt.cog_offset_m) / e_bar
    assert lt.kingpin_load_n == pytest.approx(fk, rel=1e-12)
    assert sum(lt.axle_loads_n) + fk == pytest.approx(lt.mass_kg * G, rel=1e-12)
    # two LEGO tyres a axle on the load-dependent law (tests/core/tyre_reference.py)
    assert lt.cornering_stiffness_n_per_rad == pytest.approx(tyre_reference.lego_axle(lt.axle_loads_n), rel=1e-12)


def test_lego_combination_uses_the_built_tractor_and_trailer(config, result):
    b = lego_build(config)
    lego = result.scale_model.combination
    assert lego.tractor.mass_kg == b.mass_kg
    assert lego.tractor.yaw_inertia_kgm2 == b.yaw_inertia_kgm2
    assert lego.trailer.mass_kg == result.lego_trailer.mass_kg
    # the kingpin load raises the tractor's axle loads: the loads read back through the tyre law
    # (tests/core/tyre_reference.py) sum to m_1 g + F_k
    loads = tyre_reference.lego_load(lego.tractor.cornering_stiffness)
    assert float(loads.sum()) == pytest.approx(b.mass_kg * G + result.lego_trailer.kingpin_load_n, rel=1e-12)


@pytest.mark.parametrize("which", ["full_size", "scale_model"])
def test_off_tracking_is_the_closed_form(result, which):
    # R_1 = L_1 / tan(delta); R_2^2 = R_1^2 + c^2 - L_2^2 (docs/physics.md section 6)
    r = getattr(result, which)
    d = result.steer_rad
    r1 = r.tractor_wheelbase_m / math.tan(d)
    r2 = math.sqrt(r1 * r1 + r.hitch_offset_m**2 - r.trailer_wheelbase_m**2)
    assert r.off_tracking.tractor_radius_m == pytest.approx(r1, rel=1e-12)
    assert r.off_tracking.trailer_radius_m == pytest.approx(r2, rel=1e-12)
    assert r.off_tracking.off_tracking_m == pytest.approx(r1 - r2, rel=1e-9)


def test_off_tracking_geometry_from_the_preset_by_hand(result):
    # trailer tridem 6.4/7.7/9.0 m, equal stiffness: L_2 = sum e^2 / sum e (Winkler, reference-data.md)
    e = np.array([6.4, 7.7, 9.0])
    assert result.full_size.trailer_wheelbase_m == pytest.approx(float((e * e).sum() / e.sum()), rel=1e-12)
    # LEGO: the same from the snapped offsets
    e_s = np.array([0.256, 0.304, 0.360])
    assert result.scale_model.trailer_wheelbase_m == pytest.approx(float((e_s * e_s).sum() / e_s.sum()), rel=1e-12)
    assert result.off_tracking_scaled_up_m == pytest.approx(25.0 * result.scale_model.off_tracking.off_tracking_m)
    # a geometrically similar model off-tracks similarly: scaled-up within 10 % here (snapping, CoG differences)
    assert result.off_tracking_scaled_up_m == pytest.approx(result.full_size.off_tracking.off_tracking_m, rel=0.1)


def test_scale_model_speed_minimises_the_log_deviation_of_all_stiffness_groups(result):
    full, lego = result.full_size.combination, result.scale_model.combination
    u_f = result.full_speed_mps

    def cost(u_s):
        groups = compare_combination_pi_groups(full, lego, u_f, u_s)
        return sum(math.log(g.scale_model / g.full_size) ** 2 for g in groups if g.name.startswith("Pi_C"))

    best = minimize_scalar(cost, bounds=(0.01, 3.0), method="bounded", options={"xatol": 1e-10})
    assert result.scale_model_speed_mps == pytest.approx(best.x, rel=1e-6)
    assert result.speed_scale == pytest.approx(u_f / best.x, rel=1e-6)


def test_pi_groups_cover_trailer_inertia_hitch_and_trailer_stiffness(result):
    names = [g.name for g in result.pi_groups]
    for n in ("Pi_m,2", "Pi_I,2", "Pi_x,h", "Pi_c", "Pi_d,2", "Pi_e,2.1", "Pi_C,2.1", "Pi_C,2.3"):
        assert n in names
    pm = next(g for g in result.pi_groups if g.name == "Pi_m,2")
    assert pm.full_size == pytest.approx(33101.0 / 9841.0)
    # ballast to match m_2/m_1 at the LEGO model's masses
    lego = result.scale_model.combination
    need = (pm.full_size * lego.tractor.mass_kg - lego.trailer.mass_kg) * 1000.0
    assert result.ballast_to_match_mass_ratio_g == pytest.approx(need)
    assert need > 0


def test_steady_state_and_stability_at_the_test_speed(result):
    for r in (result.full_size, result.scale_model):
        assert r.stable
        # with the load-dependent tyres the full-size combination has an oscillatory critical speed
        # near 55 m/s (198 km/h), far above the test speeds; the search runs to 60 m/s
        cs = r.critical_speed
        assert cs is None or cs.speed_mps > 10 * result.full_speed_mps * (r.speed_mps / result.full_speed_mps)
        ss = r.steady_state
        # the linear model's steady state (x = -K^-1 E delta) by hand from the mass-matrix form
        _, kk, e = ar.mass_matrix_form(r.combination, r.speed_mps)
        xs = -np.linalg.solve(kk, e) * result.steer_rad
        assert ss.yaw_rate_rad_s == pytest.approx(xs[ar.R_1], rel=1e-12)
        assert ss.articulation_rad == pytest.approx(xs[ar.THETA], rel=1e-12)
        # low speed: the linear articulation is near the kinematic one
        assert ss.articulation_rad == pytest.approx(r.off_tracking.articulation_rad, rel=0.03)


def test_dimensionless_responses_match_the_lagged_state_space_transfer_function(result):
    """The responses the report draws and the gaps come from (with tyre lag, as the verdict's
    checks) against python-control's frequency response of the lagged state space."""
    import control
    from pibrick.core.models.articulated_lagged import lagged_combination_state_space

    for r in (result.full_size, result.scale_model):
        l1, u = r.tractor_reference_length_m, r.speed_mps
        w = r.response.dimensionless_frequency * u / l1
        h = control.frequency_response(control.ss(*lagged_combination_state_space(r.combination, u)), w).frdata
        for k, mag in ((1, "tractor_yaw_rate"), (2, "trailer_yaw_rate"), (3, "articulation")):
            scale = l1 / u if mag != "articulation" else 1.0
            np.testing.assert_allclose(getattr(r.response, f"{mag}_magnitude"), np.abs(h[k, 0]) * scale, rtol=1e-8)
            phase = np.degrees(np.unwrap(np.angle(h[k, 0])))
            diff = np.radians(getattr(r.response, f"{mag}_phase_deg") - phase)
            np.testing.assert_allclose((diff + np.pi) % (2 * np.pi) - np.pi, 0.0, atol=1e-8)  # up to whole turns


def test_response_gaps_are_the_largest_gaps_over_the_band(result):
    """The gaps over the band where both models hold (the verdict's band rule: omega l_1/u up to
    min(10, l_1/sigma) over both units, here l_1/0.7 m for the full-size tractor's wheelbase)."""
    rf, rs = result.full_size.response, result.scale_model.response
    l1 = result.full_size.combination.tractor.reference_length_m
    assert result.band_high == pytest.approx(min(10.0, l1 / 0.7, result.scale_model.combination.tractor.reference_length_m
                                                 / 0.030), rel=1e-12)
    band = rf.dimensionless_frequency <= result.band_high * (1 + 1e-12)
    assert 0 < band.sum() < band.size
    for g in result.response_gaps:
        mf, ms = getattr(rf, f"{g.output}_magnitude")[band], getattr(rs, f"{g.output}_magnitude")[band]
        assert g.magnitude == pytest.approx(float(np.max(np.abs(ms - mf) / mf)))
        assert g.magnitude_at <= result.band_high * (1 + 1e-12)
        assert 0.0 <= g.phase_deg <= 180.0


def test_result_is_invariant_under_mirrored_steer(config, result):
    mirrored = analyse_combination(dataclasses.replace(config, steer_deg=-config.steer_deg))
    assert mirrored.scale_model_speed_mps == result.scale_model_speed_mps
    for a, b in ((mirrored.full_size, result.full_size), (mirrored.scale_model, result.scale_model)):
        assert a.off_tracking.off_tracking_m == pytest.approx(b.off_tracking.off_tracking_m, rel=1e-12)
        assert a.off_tracking.articulation_rad == pytest.approx(-b.off_tracking.articulation_rad, rel=1e-12)
        assert a.steady_state.yaw_rate_rad_s == pytest.approx(-b.steady_state.yaw_rate_rad_s, rel=1e-12)


def test_scale_model_speed_is_proportional_to_the_test_speed(config, result):
    # Pi_C = C l/(m u^2): the least-squares rule gives u_s proportional to u_f (same builds)
    other = analyse_combination(dataclasses.replace(config, test_speed_mps=2.0 * config.test_speed_mps))
    assert other.scale_model_speed_mps == pytest.approx(2.0 * result.scale_model_speed_mps, rel=1e-12)
    assert [g.deviation for g in other.pi_groups] == pytest.approx([g.deviation for g in result.pi_groups], abs=1e-12)


def test_light_trailer_leaves_the_full_size_tractor_as_the_single_track_model(config):
    # a trailer of negligible mass, inertia and tyre stiffness: the tractor's response is section 2's
    light = Trailer("light", 1e-3, 1e-3, 2.0, (6.0,), (1e-3,))
    cfg = dataclasses.replace(config, trailer=light)
    res = analyse_combination(cfg)
    tractor, _ = full_size_vehicle(cfg)
    u, d = cfg.test_speed_mps, math.radians(cfg.steer_deg)
    ref = st.steady_state(tractor, u, d)
    assert res.full_size.steady_state.yaw_rate_rad_s == pytest.approx(ref.yaw_rate_rad_s, rel=1e-5)
    assert res.full_size.steady_state.sideslip_rad == pytest.approx(ref.sideslip_rad, rel=1e-5)
    # the responses have tyre lag on both units: the tractor's is the lagged single-track model's
    # (core.models.lagged, the complex-stiffness closed form), a construction of its own
    from pibrick.core.models.lagged import lagged_responses

    lr = lagged_responses(tractor, u, res.full_size.response.dimensionless_frequency * u / tractor.reference_length_m)
    np.testing.assert_allclose(
        res.full_size.response.tractor_yaw_rate_magnitude,
        np.abs(lr.yaw_rate) * tractor.reference_length_m / u,
        rtol=1e-4,
    )


def test_lego_trailer_axles_too_close_after_snapping_is_infeasible(config):
    tight = dataclasses.replace(config.trailer, axle_offsets_m=(6.4, 7.3, 8.6))  # 256, 292 -> 288 mm: 32 mm apart
    with pytest.raises(InfeasibleBuild) as e:
        lego_semitrailer(dataclasses.replace(config, trailer=tight))
    assert e.value.field == "trailer.axle_offsets_m[1]"
    assert "48 mm" in str(e.value)


def test_unstable_combination_has_no_steady_state_but_a_reason(config):
    # a heavy rear-biased trailer on the preset at a high speed: report instead of failing
    heavy = Trailer("rear-heavy", 33101.0, 573000.0, 7.0, (6.4, 7.7, 9.0), (30e3, 30e3, 30e3))
    res = analyse_combination(dataclasses.replace(config, trailer=heavy, test_speed_mps=25.0, test_cases=()))
    full = res.full_size
    assert not full.stable
    assert full.steady_state is None
    assert full.critical_speed is not None and full.critical_speed.speed_mps < 25.0
    assert any(a.startswith("full size: no steady state") for a in res.assumptions)
