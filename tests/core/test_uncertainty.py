"""The spread of estimated inputs (docs/physics.md section 9.10) against brute force: for sampled
points of the Latin hypercube each perturbed vehicle is built one at a time by the scalar paths
(MassElement boxes through estimation.mass_properties, static_axle_loads, the tyre law written out in
tests/core/tyre_reference.py, Vehicle objects) and compared by analyse(), radius_checks() and
compare_responses(); the vectorised families must equal them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import tyre_reference
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.config.presets import preset_configuration
from pibrick.core.estimation.mass import MassElement, mass_properties, static_axle_loads
from pibrick.core.lego.build import lego_build_layout, mass_breakdown
from pibrick.core.models.vehicle import Axle, G, Vehicle
from pibrick.core.signoff import configuration_signoff, manoeuvre_speeds
from pibrick.core.similarity.analysis import analyse
from pibrick.core.similarity.checks import radius_checks
from pibrick.core.similarity.responses import compare_responses
from pibrick.core.uncertainty import N_BAND_POINTS, N_SAMPLES, sample_families, spread_checks


def _brute_force(config, k: int, s) -> np.ndarray:
    layout = lego_build_layout(config)
    full0, _ = full_size_vehicle(config)
    mb = mass_breakdown(layout)
    names = [i.name for i in s.inputs]
    f = dict(zip(names, s.factors[k]))
    # LEGO: every element's parts scaled by their part's factor, as solid boxes
    part_f = np.array([f[f"mass of part {n}"] for n in mb.parts])
    masses = mb.parts_kg @ part_f + mb.fixed_kg
    elems = [MassElement(f"e{i}", float(mm), float(r[1]), float(r[2]), float(r[3]), float(r[4]), float(r[5]))
             for i, (mm, r) in enumerate(zip(masses, mb.table))]
    mp = mass_properties(elems)
    lego0 = layout.lego
    loads = static_axle_loads(mp.mass_kg, mp.cog_station_m, list(lego0.stations_m))
    c_s = f["LEGO tyre coefficient"] * tyre_reference.lego_axle(np.asarray(loads))
    sig_s = f["LEGO relaxation length"]
    lego = Vehicle("lego", mp.mass_kg, mp.yaw_inertia_kgm2, mp.cog_station_m, tuple(
        Axle(a.station_m, float(c), a.steer_ratio, a.relaxation_length_m * sig_s) for a, c in zip(lego0.axles, c_s)))
    # full size: estimated stiffnesses, estimated inertia and the relaxation length by their factors
    est = [m.cornering_stiffness_n_per_rad is None for m in _per_axle_modules(config)]
    c_f = [a.cornering_stiffness_n_per_rad * (f.get("full-size tyre coefficient", 1.0) if e else 1.0)
           for a, e in zip(full0.axles, est)]
    full = Vehicle("full", full0.mass_kg, full0.yaw_inertia_kgm2 * f.get("full-size yaw inertia", 1.0), full0.cog_station_m,
                   tuple(Axle(a.station_m, c, a.steer_ratio, a.relaxation_length_m * f.get("full-size relaxation length", 1.0))
                         for a, c in zip(full0.axles, c_f)))
    speeds = manoeuvre_speeds(config)
    a = analyse(full, lego, config.test_speed_mps, np.radians(config.steer_deg))
    pi = max(abs(g.deviation) for g in a.pi_groups if not g.name.startswith("k_"))
    ratio = a.scale_model_speed_mps / a.full_speed_mps
    rad = max(c.value_percent for c in radius_checks(full, lego, speeds, ratio, a.scale_factors.length)) / 100.0
    resp = max(rc.gap for u in speeds for rc in compare_responses(full, lego, u, u * ratio, N_BAND_POINTS))
    nominal = analyse(full0, lego0, config.test_speed_mps, np.radians(config.steer_deg))
    speed = abs(a.scale_model_speed_mps / nominal.scale_model_speed_mps - 1.0)
    return np.array([pi, rad, resp, speed])


def _per_axle_modules(config):
    rows = []
    for i, m in enumerate(config.modules):
        if m.is_axle:
            rows += [(st, i, m) for st in m.axle_stations_m()]
    rows.sort(key=lambda r: (r[0], r[1]))
    return [r[2] for r in rows]


@pytest.mark.parametrize("pid", ["6x2-tag", "6x4", "8x4-tandem-steer"])
def test_vectorised_families_equal_brute_force(pid):
    config = preset_configuration(pid)
    layout = lego_build_layout(config)
    full, _ = full_size_vehicle(config)
    s = sample_families(config, layout, full, manoeuvre_speeds(config))
    assert s.values.shape == (N_SAMPLES, 4)
    for k in (0, 7, 31, N_SAMPLES - 1):
        np.testing.assert_allclose(s.values[k], _brute_force(config, k, s), rtol=1e-9, atol=1e-12)


def test_nominal_spread_values_are_the_checks_without_spread():
    config = preset_configuration("6x4")
    so = configuration_signoff(config, uncertainty=False)
    layout = lego_build_layout(config)
    s = sample_families(config, layout, so.full, manoeuvre_speeds(config))
    checks = so.verdict.checks
    pi = max(c.value_percent for c in checks if c.kind == "pi_group" and not c.check.startswith("k_")) / 100
    rad = max(c.value_percent for c in checks if c.kind == "steady_state") / 100
    assert s.nominal[0] == pytest.approx(pi, rel=1e-9)
    assert s.nominal[1] == pytest.approx(rad, rel=1e-9)
    # the responses on the coarser 40-point grid reach at most the 120-point check's value
    resp = max(c.value_percent for c in checks if c.kind == "response") / 100
    assert s.nominal[2] <= resp * (1 + 1e-9) and s.nominal[2] > 0.8 * resp


def test_the_sampling_is_a_seeded_latin_hypercube_and_repeatable():
    config = preset_configuration("6x2-tag")
    layout = lego_build_layout(config)
    full, _ = full_size_vehicle(config)
    a = sample_families(config, layout, full, manoeuvre_speeds(config))
    b = sample_families(config, layout, full, manoeuvre_speeds(config))
    np.testing.assert_array_equal(a.values, b.values)
    # one point in every 1/N stratum of every input
    strata = np.floor(a.unit * N_SAMPLES).astype(int)
    for j in range(strata.shape[1]):
        assert sorted(strata[:, j]) == list(range(N_SAMPLES))
    lo = np.array([i.low for i in a.inputs])
    hi = np.array([i.high for i in a.inputs])
    assert np.all(a.factors >= lo) and np.all(a.factors <= hi)


def test_spread_checks_are_the_95th_percentile_and_name_the_dominant_input():
    config = preset_configuration("6x4")
    layout = lego_build_layout(config)
    full, _ = full_size_vehicle(config)
    speeds = manoeuvre_speeds(config)
    s = sample_families(config, layout, full, speeds)
    checks, spreads = spread_checks(config, layout, full, speeds)
    for j, (c, sp) in enumerate(zip(checks, spreads)):
        assert c.kind == "uncertainty"
        assert c.value_percent == pytest.approx(100 * np.percentile(s.values[:, j], 95), rel=1e-12)
        assert sp.p5 <= sp.p50 <= sp.p95
        assert sp.dominant in {i.name for i in s.inputs} and 0 < sp.dominant_share <= 1
    # the model speed's spread is the LEGO tyre's (u_s ~ sqrt(c1), 9.3): the correlation ratio names it
    assert spreads[3].dominant == "LEGO tyre coefficient" and spreads[3].dominant_share > 0.5
    # and an estimated device mass leads the Pi groups of the 6x4: the EV3 brick (225 g) or the
    # tandem's motor (70 g), whose shares the 8-strata estimate puts within its noise of each other
    # (measured 0.354 and 0.380 with the seeded samples over the build's 27 inputs; with 28 inputs,
    # before the tandem lost its 12-stud shaft 3708, the same samples gave 0.395 and 0.277)
    assert spreads[0].dominant in {"mass of part 95646c01", "mass of part 95658"}
    assert spreads[0].dominant_share > 0.3


def test_a_wider_tyre_range_widens_the_spread(monkeypatch):
    import pibrick.core.uncertainty as unc
    from pibrick.core.estimation import tyres

    config = preset_configuration("6x2-tag")
    layout = lego_build_layout(config)
    full, _ = full_size_vehicle(config)
    speeds = manoeuvre_speeds(config)
    base = sample_families(config, layout, full, speeds).values
    wide = dataclasses.replace(tyres.LEGO_TYRE, c1_range=(0.3, 1.7))
    monkeypatch.setattr(unc, "LEGO_TYRE", wide)
    wider = sample_families(config, layout, full, speeds).values
    # a uniform scale of the LEGO stiffnesses is absorbed by the speed match: the radius family does
    # not move, the model speed does, by the square root of the scale (u_s ~ sqrt(C), 9.3)
    np.testing.assert_allclose(wider[:, 1], base[:, 1], rtol=1e-9)
    assert np.percentile(wider[:, 3], 95) > np.percentile(base[:, 3], 95)
    assert np.max(wider[:, 3]) <= np.sqrt(1.7) * 1.3 - 1.0  # bounded by the tyre range and the mass spread
    assert G == 9.81


def test_the_mass_breakdown_splits_every_element_into_catalogue_parts():
    # every element of every preset is its parts (no remainder but a ballast tray's configured grams)
    from pibrick.core.config.presets import preset_ids

    for pid in preset_ids():
        mb = mass_breakdown(lego_build_layout(preset_configuration(pid)))
        np.testing.assert_allclose(mb.parts_kg.sum(axis=1) + mb.fixed_kg, mb.table[:, 0], rtol=1e-12)
        assert np.all(mb.fixed_kg == 0.0), pid
