"""core.models.sweep: the vectorised steady state over vehicles x speeds equals the scalar
single_track.steady_state at every point, and has no steady state exactly where it has none."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pibrick.core.errors import InvalidParameter
from pibrick.core.models.single_track import YawInstability, critical_speed_mps, steady_state
from pibrick.core.models.sweep import (
    MAX_SWEEP_POINTS,
    pack_parameters,
    pack_vehicles,
    parameter_faults,
    steady_state_sweep,
)
from pibrick.core.models.vehicle import Axle, Vehicle

RTOL = 1e-12


def _random_vehicle(rng: np.random.Generator, i: int) -> Vehicle:
    """2 to 5 axles; about half with the CoG far back over stiff front axles (oversteer, with a
    critical speed inside the swept range), steered rear axles now and then."""
    n = int(rng.integers(2, 6))
    gaps = rng.uniform(0.9, 4.5, n - 1)
    stations = np.concatenate(([0.0], np.cumsum(gaps)))
    last = stations[-1]
    oversteer = rng.random() < 0.5
    cog = rng.uniform(0.7, 0.95) * last if oversteer else rng.uniform(0.2, 0.6) * last
    c = rng.uniform(1e5, 8e5, n)
    if oversteer:
        c[0] *= 3.0
    k = np.where(rng.random(n) < 0.3, rng.uniform(-0.5, 0.5, n), 0.0)
    k[0] = 1.0
    mass = rng.uniform(4e3, 40e3)
    iz = rng.uniform(0.1, 0.4) * mass * last**2
    axles = tuple(Axle(float(s), float(ci), float(ki)) for s, ci, ki in zip(stations, c, k))
    return Vehicle(f"v{i}", float(mass), float(iz), float(cog), axles)


def _close(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= RTOL * max(abs(a), abs(b))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_equals_steady_state_at_every_point(seed):
    rng = np.random.default_rng(seed)
    vehicles = [_random_vehicle(rng, i) for i in range(40)]
    speeds = np.concatenate((rng.uniform(0.5, 80.0, 30), [1e-3, 200.0]))
    steer = float(rng.uniform(-0.3, 0.3))
    sw = steady_state_sweep(vehicles, speeds, steer)
    assert sw.shape == (40, 32)
    unstable_points = 0
    for i, v in enumerate(vehicles):
        for j, u in enumerate(speeds):
            try:
                ss = steady_state(v, float(u), steer)
            except YawInstability:
                unstable_points += 1
                assert not sw.stable[i, j]
                for arr in (sw.yaw_rate_rad_s, sw.sideslip_rad, sw.lateral_acceleration_mps2, sw.turning_radius_m):
                    assert math.isnan(arr[i, j]), (i, j)
                continue
            assert sw.stable[i, j]
            assert _close(sw.yaw_rate_rad_s[i, j], ss.yaw_rate_rad_s), (i, j)
            assert _close(sw.sideslip_rad[i, j], ss.sideslip_rad), (i, j)
            assert _close(sw.lateral_acceleration_mps2[i, j], ss.lateral_acceleration_mps2), (i, j)
            assert ss.turning_radius_m is not None
            assert _close(sw.turning_radius_m[i, j], ss.turning_radius_m), (i, j)
    # the random set does reach above critical speeds, and not everywhere
    assert 0 < unstable_points < sw.yaw_rate_rad_s.size


def test_no_steady_state_exactly_from_the_critical_speed_on():
    rng = np.random.default_rng(7)
    v = next(x for x in (_random_vehicle(rng, i) for i in range(100)) if critical_speed_mps(x) is not None)
    uc = critical_speed_mps(v)
    speeds = np.array([0.5 * uc, 0.999 * uc, 1.001 * uc, 2 * uc])
    sw = steady_state_sweep([v], speeds, 0.01)
    assert sw.stable[0].tolist() == [True, True, False, False]
    assert np.isnan(sw.yaw_rate_rad_s[0, 2:]).all() and np.isfinite(sw.yaw_rate_rad_s[0, :2]).all()


def test_two_axle_yaw_rate_gain_is_the_textbook_closed_form():
    """r_ss / delta = u / (L + K u^2), K = m (l_r C_r - l_f C_f) / (L C_f C_r) (Gillespie)."""
    L, lf, m, iz = 4.0, 1.6, 15_000.0, 60_000.0
    lr = L - lf
    speeds = np.linspace(1.0, 60.0, 119)
    delta = 0.02
    for cf, cr in ((4e5, 6e5), (9e5, 2e5)):  # understeer, oversteer
        v = Vehicle("2-axle", m, iz, lf, (Axle(0.0, cf, 1.0), Axle(L, cr, 0.0)))
        sw = steady_state_sweep([v], speeds, delta)
        K = m * (lr * cr - lf * cf) / (L * cf * cr)
        gain = speeds / (L + K * speeds**2)
        ok = L + K * speeds**2 > 0.0
        np.testing.assert_allclose(sw.yaw_rate_rad_s[0, ok], gain[ok] * delta, rtol=1e-12)
        np.testing.assert_allclose(sw.turning_radius_m[0, ok], (L + K * speeds[ok] ** 2) / delta, rtol=1e-12)
        np.testing.assert_allclose(sw.lateral_acceleration_mps2[0, ok], speeds[ok] * gain[ok] * delta, rtol=1e-12)
        assert np.isnan(sw.yaw_rate_rad_s[0, ~ok]).all()
        if K < 0:
            assert (~ok).any() and math.isclose(critical_speed_mps(v), math.sqrt(-L / K), rel_tol=1e-12)


def test_mixed_axle_counts_equal_one_vehicle_at_a_time():
    rng = np.random.default_rng(11)
    vehicles = [_random_vehicle(rng, i) for i in range(12)]
    assert len({v.n_axles for v in vehicles}) > 1
    speeds = np.linspace(2.0, 30.0, 15)
    together = steady_state_sweep(pack_vehicles(vehicles), speeds, -0.05)
    for i, v in enumerate(vehicles):
        alone = steady_state_sweep([v], speeds, -0.05)
        for name in ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m"):
            np.testing.assert_array_equal(getattr(together, name)[i], getattr(alone, name)[0])


def test_zero_steer_has_no_radius():
    v = Vehicle("v", 10_000.0, 40_000.0, 1.5, (Axle(0.0, 3e5, 1.0), Axle(4.0, 4e5, 0.0)))
    sw = steady_state_sweep([v], [5.0, 10.0], 0.0)
    assert (sw.yaw_rate_rad_s == 0.0).all() and np.isnan(sw.turning_radius_m).all()
    assert steady_state(v, 5.0, 0.0).turning_radius_m is None


def test_results_are_read_only():
    v = Vehicle("v", 10_000.0, 40_000.0, 1.5, (Axle(0.0, 3e5, 1.0), Axle(4.0, 4e5, 0.0)))
    sw = steady_state_sweep([v], [5.0], 0.01)
    with pytest.raises(ValueError):
        sw.yaw_rate_rad_s[0, 0] = 1.0


@pytest.mark.parametrize(
    ("speeds", "field"),
    [([5.0, 0.0], "speeds_mps[1]"), ([-1.0], "speeds_mps[0]"), ([1.0, 2.0, math.nan], "speeds_mps[2]"),
     ([math.inf], "speeds_mps[0]"), ([], "speeds_mps")],
)
def test_bad_speeds_name_the_element(speeds, field):
    v = Vehicle("v", 10_000.0, 40_000.0, 1.5, (Axle(0.0, 3e5, 1.0), Axle(4.0, 4e5, 0.0)))
    with pytest.raises(InvalidParameter) as info:
        steady_state_sweep([v], speeds, 0.01)
    assert info.value.field == field


def test_bad_steer_no_vehicles_and_too_many_points():
    v = Vehicle("v", 10_000.0, 40_000.0, 1.5, (Axle(0.0, 3e5, 1.0), Axle(4.0, 4e5, 0.0)))
    with pytest.raises(InvalidParameter) as info:
        steady_state_sweep([v], [1.0], math.pi / 2)
    assert info.value.field == "steer_rad"
    with pytest.raises(InvalidParameter) as info:
        steady_state_sweep([], [1.0], 0.01)
    assert info.value.field == "vehicles"
    with pytest.raises(InvalidParameter) as info:
        steady_state_sweep([v] * 3, np.linspace(1.0, 30.0, MAX_SWEEP_POINTS // 3 + 1), 0.01)
    assert info.value.field == "speeds_mps"


# -- packing from parameter arrays -----------------------------------------------------------

_FIELDS = ("x_m", "cornering_stiffness", "steer_ratios", "mass_kg", "yaw_inertia_kgm2", "n_axles")


def _rows(vehicles, width):
    """The parameter arrays of ``vehicles`` (padded with junk behind each vehicle's last axle:
    the packer must ignore it)."""
    n = len(vehicles)
    s, c, k, sig = (np.full((n, width), 7.0) for _ in range(4))
    for i, v in enumerate(vehicles):
        na = len(v.axles)
        s[i, :na] = [a.station_m for a in v.axles]
        c[i, :na] = [a.cornering_stiffness_n_per_rad for a in v.axles]
        k[i, :na] = [a.steer_ratio for a in v.axles]
        sig[i, :na] = [a.relaxation_length_m for a in v.axles]
    return (np.array([v.mass_kg for v in vehicles]), np.array([v.yaw_inertia_kgm2 for v in vehicles]),
            np.array([v.cog_station_m for v in vehicles]), s, c, k, sig,
            np.array([len(v.axles) for v in vehicles]))


def test_pack_parameters_equals_pack_vehicles_bit_for_bit():
    rng = np.random.default_rng(11)
    vehicles = [_random_vehicle(rng, i) for i in range(60)]
    width = max(len(v.axles) for v in vehicles)
    rows = _rows(vehicles, width)
    assert not parameter_faults(*rows).any()
    a, b = pack_parameters(*rows), pack_vehicles(vehicles)
    for f in _FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    # a wider padding (zero stiffness, zero x) adds exactly +0: the same sweep
    speeds = np.linspace(1.0, 40.0, 77)
    sb = steady_state_sweep(b, speeds, 0.03)
    for packed in (a, pack_parameters(*_rows(vehicles, width + 2))):
        sa = steady_state_sweep(packed, speeds, 0.03)
        for f in ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m"):
            np.testing.assert_array_equal(getattr(sa, f), getattr(sb, f), err_msg=f)


_edge = st.sampled_from([0.0, -0.0, 1e-300, -1e-9, 1e-3, 0.999e-3, 1.0, 0.9999999, 10.0, 10.0000001, -10.0,
                         100.0, 100.0001, math.nan, math.inf, -math.inf])


@st.composite
def _parameter_row(draw):
    """One vehicle's parameters: a valid row, then up to two values moved onto or past a limit of
    Vehicle and Axle (station 0, a 1 mm gap, the CoG on the last axle, |k| = 10, sigma = 100,
    NaN and infinities), so that refused and accepted rows both occur near every limit."""
    n = draw(st.integers(2, 4))
    gaps = [draw(st.sampled_from([1e-3, 0.5, 2.5, 4.0])) for _ in range(n - 1)]
    stations = [0.0]
    for g in gaps:
        stations.append(stations[-1] + g)
    cog = draw(st.sampled_from([0.0, stations[-1], 0.5 * stations[-1]]))
    row = [draw(st.floats(1.0, 5e4)), draw(st.floats(1.0, 5e5)), cog, stations,
           [draw(st.floats(1e3, 1e6)) for _ in range(n)],
           [1.0] + [draw(st.floats(-10.0, 10.0)) for _ in range(n - 1)],
           [draw(st.floats(0.0, 100.0)) for _ in range(n)]]
    for _ in range(draw(st.integers(0, 2))):
        field = draw(st.integers(0, 6))
        if field < 3:
            row[field] = draw(st.one_of(_edge, st.just(stations[-1] + 1e-9), st.just(-1e-9)))
        else:
            j = draw(st.integers(0, n - 1))
            base = row[field][j - 1] if field == 3 and j > 0 else 0.0
            row[field][j] = draw(st.one_of(_edge, st.just(base + 1e-3), st.just(base + 0.999e-3), st.just(base)))
    return tuple(row)


@settings(max_examples=400, deadline=None)
@given(st.lists(_parameter_row(), min_size=1, max_size=5))
def test_parameter_faults_are_exactly_the_rows_vehicle_refuses(rows):
    """The vectorised check against the constructor it stands for: a row is refused exactly when
    building its Vehicle raises InvalidParameter."""
    width = max(len(r[3]) for r in rows)
    arrays = [np.array([r[i] for r in rows], dtype=float) for i in range(3)]
    padded = []
    for i in range(3, 7):
        a = np.full((len(rows), width), -99.0)  # junk behind the last axle
        for j, r in enumerate(rows):
            a[j, :len(r[i])] = r[i]
        padded.append(a)
    n_axles = np.array([len(r[3]) for r in rows])
    faults = parameter_faults(*arrays, *padded, n_axles)
    for j, (m, iz, cog, s, c, k, sig) in enumerate(rows):
        try:
            Vehicle("v", m, iz, cog, tuple(Axle(*a) for a in zip(s, c, k, sig)))
            refused = False
        except InvalidParameter:
            refused = True
        assert bool(faults[j]) == refused, rows[j]
    if faults.any():
        with pytest.raises(InvalidParameter) as info:
            pack_parameters(*arrays, *padded, n_axles)
        assert info.value.field == f"vehicles[{int(np.flatnonzero(faults)[0])}]"


def test_pack_parameters_refuses_arrays_of_the_wrong_shape():
    with pytest.raises(InvalidParameter, match="parameter arrays"):
        pack_parameters([1.0], [1.0], [0.5], np.zeros((2, 2)), np.ones((2, 2)), np.ones((2, 2)), np.zeros((2, 2)), [2])
    with pytest.raises(InvalidParameter, match="2 to n_axles_max"):
        pack_parameters([1.0], [1.0], [0.5], np.zeros((1, 2)), np.ones((1, 2)), np.ones((1, 2)), np.zeros((1, 2)), [3])


def test_rows_of_speeds_equal_one_vehicle_at_a_time():
    """steady_state_sweep_rows (one row of speeds per vehicle) against steady_state_sweep of each
    vehicle alone at its own row: the same numbers to the last bit."""
    from pibrick.core.models.sweep import steady_state_sweep_rows

    rng = np.random.default_rng(5)
    vehicles = [_random_vehicle(rng, i) for i in range(12)]
    speeds = rng.uniform(0.5, 40.0, (12, 9))
    rows = steady_state_sweep_rows(vehicles, speeds, 0.02)
    assert rows.speeds_mps.shape == (12, 9)
    for i, v in enumerate(vehicles):
        one = steady_state_sweep([v], speeds[i], 0.02)
        for f in ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m", "stable"):
            np.testing.assert_array_equal(getattr(rows, f)[i], getattr(one, f)[0], err_msg=f)
    with pytest.raises(InvalidParameter, match=r"shape \(12, n_speeds\)"):
        steady_state_sweep_rows(vehicles, speeds[:3], 0.02)
    bad = speeds.copy()
    bad[4, 2] = -1.0
    with pytest.raises(InvalidParameter) as info:
        steady_state_sweep_rows(vehicles, bad, 0.02)
    assert info.value.field == "speeds_mps[4][2]"


def test_pair_sweep_refuses_unpaired_lists_and_axle_counts():
    from pibrick.core.similarity.sweeps import pair_sweep

    rng = np.random.default_rng(8)
    a, b = _random_vehicle(rng, 0), _random_vehicle(rng, 1)
    with pytest.raises(InvalidParameter) as info:
        pair_sweep([a, b], [a], [5.0], 0.02)
    assert info.value.field == "scale_models"
    two = Vehicle("two", 1.0, 0.01, 0.1, (Axle(0.0, 10.0, 1.0), Axle(0.2, 10.0)))
    three = Vehicle("three", 1.0, 0.01, 0.1, (Axle(0.0, 10.0, 1.0), Axle(0.2, 10.0), Axle(0.25, 10.0)))
    with pytest.raises(InvalidParameter) as info:
        pair_sweep([two, two], [two, three], [5.0], 0.02)
    assert info.value.field == "scale_models[1].axles"
