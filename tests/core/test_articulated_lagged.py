"""core.models.articulated_lagged: the tractor-semitrailer with tyre lag against independent
results: python-control on its state space, the model without lag as every relaxation length
goes to zero (articulated.frequency_response, a different construction: M x' = K x + E delta
solved per frequency), its zero-frequency gains against the closed-form steady state of the model
without lag (the lag does not change a steady state), and python-control's step response settling
there."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
from pibrick.core.config.full_size import combination_from_configuration
from pibrick.core.config.presets import preset_configuration
from pibrick.core.errors import InvalidParameter
from pibrick.core.models import articulated
from pibrick.core.models.articulated import Semitrailer
from pibrick.core.models.articulated_lagged import (
    lagged_combination_response,
    lagged_combination_state_space,
)


@pytest.fixture(scope="module")
def comb():
    """The tractor-semitrailer preset's full-size combination: 3 tractor axles and a tridem, the
    truck tyre's relaxation length 0.7 m on every axle."""
    c, _ = combination_from_configuration(preset_configuration("tractor-semitrailer"))
    assert c.trailer.relaxation_length_m == 0.7 and all(a.relaxation_length_m == 0.7 for a in c.tractor.axles)
    return c


def _with_sigma(c, sigma: float):
    tractor = dataclasses.replace(c.tractor, axles=tuple(dataclasses.replace(a, relaxation_length_m=sigma)
                                                         for a in c.tractor.axles))
    return dataclasses.replace(c, tractor=tractor, trailer=dataclasses.replace(c.trailer, relaxation_length_m=sigma))


@pytest.mark.parametrize("u", [6.0, 15.0, 24.0])
def test_equals_python_control_on_its_state_space(comb, u):
    w = np.logspace(-2, 1.3, 40)
    lr = lagged_combination_response(comb, u, w)
    h = control.frequency_response(control.ss(*lagged_combination_state_space(comb, u)), w).frdata
    for k, g in enumerate((lr.tractor_sideslip, lr.tractor_yaw_rate, lr.trailer_yaw_rate, lr.articulation)):
        np.testing.assert_allclose(g, h[k, 0], rtol=1e-9, atol=1e-14)


def test_tends_to_the_model_without_lag_as_sigma_goes_to_zero(comb):
    u, w = 15.0, np.logspace(-2, 1.3, 40)
    fr = articulated.frequency_response(comb, u, w)
    errs = []
    for sigma in (1e-3, 1e-6):
        lr = lagged_combination_response(_with_sigma(comb, sigma), u, w)
        errs.append(max(
            float(np.max(np.abs(np.abs(lr.tractor_yaw_rate) / fr.tractor_yaw_rate_magnitude - 1.0))),
            float(np.max(np.abs(np.abs(lr.trailer_yaw_rate) / fr.trailer_yaw_rate_magnitude - 1.0))),
            float(np.max(np.abs(np.abs(lr.articulation) / fr.articulation_magnitude - 1.0))),
            float(np.max(np.abs(articulated.continuous_phase_deg(lr.articulation) - fr.articulation_phase_deg))) / 180,
        ))
    assert errs[1] < 1e-5
    assert errs[1] < 2e-3 * errs[0]  # first order in sigma: 1000 x shorter, about 1000 x closer


@pytest.mark.parametrize("u", [5.0, 20.0])
def test_zero_frequency_and_step_settle_on_the_steady_state_without_lag(comb, u):
    d = math.radians(1.0)
    ss = articulated.steady_state(comb, u, d)
    lr = lagged_combination_response(comb, u, [0.0])
    assert lr.tractor_yaw_rate[0].real * d == pytest.approx(ss.yaw_rate_rad_s, rel=1e-9)
    assert lr.trailer_yaw_rate[0].real * d == pytest.approx(ss.yaw_rate_rad_s, rel=1e-9)  # r_2 = r_1 when steady
    assert lr.articulation[0].real * d == pytest.approx(ss.articulation_rad, rel=1e-9)
    assert lr.tractor_sideslip[0].real * d == pytest.approx(ss.sideslip_rad, rel=1e-9, abs=1e-15)
    t = np.linspace(0.0, 40.0, 4001)
    y = np.asarray(control.step_response(control.ss(*lagged_combination_state_space(comb, u)), t).outputs)
    y = y.reshape(4, t.size) * d
    assert y[1, -1] == pytest.approx(ss.yaw_rate_rad_s, rel=1e-4)
    assert y[3, -1] == pytest.approx(ss.articulation_rad, rel=1e-4)
    assert y[1, 0] == 0.0  # the forces start at zero


def test_needs_every_relaxation_length_and_bounds_the_trailer_one(comb):
    tractor = dataclasses.replace(comb.tractor, axles=(dataclasses.replace(comb.tractor.axles[0], relaxation_length_m=0.0),
                                                       *comb.tractor.axles[1:]))
    with pytest.raises(InvalidParameter) as e:
        lagged_combination_state_space(dataclasses.replace(comb, tractor=tractor), 10.0)
    assert e.value.field == "tractor.axles[0].relaxation_length_m"
    with pytest.raises(InvalidParameter) as e:
        lagged_combination_state_space(_with_sigma(comb, 0.0), 10.0)
    assert e.value.field == "tractor.axles[0].relaxation_length_m"
    no_trailer_lag = dataclasses.replace(comb, trailer=dataclasses.replace(comb.trailer, relaxation_length_m=0.0))
    with pytest.raises(InvalidParameter) as e:
        lagged_combination_response(no_trailer_lag, 10.0, [1.0])
    assert e.value.field == "trailer.relaxation_length_m"
    t = comb.trailer
    for bad in (-0.1, 100.5, math.nan):
        with pytest.raises(InvalidParameter) as e:
            Semitrailer(t.name, t.mass_kg, t.yaw_inertia_kgm2, t.cog_offset_m, t.axle_offsets_m,
                        t.cornering_stiffness_n_per_rad, bad)
        assert e.value.field == "relaxation_length_m"
