"""The configurator's live results: the analysis of an **unsaved** configuration with the
extensions the page draws (``POST /api/v1/configurations/analysis``, docs/api.md section 7).

The answer is the dict of ``GET /api/v1/configurations/{id}/analysis``
(:func:`pibrick.server.analysis.analyse_configuration`) plus:

- ``length_scale``, ``length_scale_source``: the ``k_l`` of the LEGO build and where it came from;
- ``feasibility``: every check of :func:`pibrick.core.lego.build.lego_build`
  (``{"level": "ok"|"warning"|"error", "code", "message", "value", "limit"}``);
- ``modules``: the snapped LEGO station of every module (``{"id", "kind", "station_mm",
  "full_station_m"}``);
- ``frequency_response``: yaw-rate gain ``|r/delta_1|`` (1/s) and phase (deg) of the full-size
  truck on a log grid of full-size frequencies, and of the scale model evaluated at
  ``omega_s = omega_f / k_f`` and written back in full-size terms (gain times ``k_yaw_rate``),
  so that perfect similarity draws the two curves on top of each other (docs/physics.md,
  sections 4.7, 4.10 and 9.4; with tyre lag, as the verdict compares them);
- ``radius_vs_speed``: steady-state turning radius of the full-size truck at full-size speeds
  ``u_f`` and the prediction ``k_l R_s(u_f / k_v)`` from the scale model at the same steer angle,
  and the steady-state yaw-rate gains ``r_f / delta_1`` and ``k_r r_s(u_f / k_v) / delta_1``
  (1/s, the model's in full-size terms), all from the vectorised sweep
  (:func:`pibrick.core.models.sweep.steady_state_sweep`; ``null`` where the linear model is
  unstable).

Errors are those of ``PUT``: 422 with ``detail[].loc`` naming the field (``["body", "modules",
2, "station_m"]``).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from pibrick.core.config.configuration import Configuration
from pibrick.core.lego.build import LegoBuild
from pibrick.core.models.lagged import lagged_responses
from pibrick.core.models.sweep import steady_state_sweep
from pibrick.core.signoff import configuration_signoff

from .. import schemas as s
from ..analysis import signoff_to_api
from .configurations import configuration_from_api, validate_for_storage
from .finite import check_finite

__all__ = ["FREQUENCY_POINTS", "SPEED_POINTS", "analyse_unsaved", "preview_analysis"]

#: Points of the frequency-response curves (log grid, 0.05 to 20 rad/s full-size).
FREQUENCY_POINTS = 80
#: Points of the radius-vs-speed curves (full-size speed 1 m/s to max(2 x test speed, 10 m/s), plus
#: the test speed itself).
SPEED_POINTS = 40


def _finite_or_none(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float).tolist()]


def _finite_value(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _build_fields(build: LegoBuild) -> dict[str, Any]:
    """The LEGO build's length scale, feasibility findings and module stations."""
    return {
        "length_scale": float(build.length_scale),
        "length_scale_source": build.length_scale_source,
        "feasibility": [
            {"level": f.level, "code": f.code, "message": f.message, "value": _finite_value(f.value),
             "limit": _finite_value(f.limit)}
            for f in build.feasibility
        ],
        "modules": [
            {"id": p.id, "kind": p.kind.value, "station_mm": float(p.station_mm),
             "full_station_m": float(p.full_station_m)}
            for p in build.modules
        ],
    }


class _Curve(NamedTuple):
    yaw_rate_magnitude: np.ndarray
    yaw_rate_phase_deg: np.ndarray


def _curves(config: Configuration, full: Any, scale: Any, out: dict[str, Any]) -> dict[str, Any]:
    """The frequency-response and the radius-vs-speed curves of both vehicles."""
    sf = out["scale_factors"]
    u_f = float(config.test_speed_mps)
    u_s = float(out["scale_model_speed_mps"])
    steer = math.radians(config.steer_deg)
    w_f = np.geomspace(0.05, 20.0, FREQUENCY_POINTS)
    # with tyre lag, as the verdict's response checks (docs/physics.md sections 4.10, 9.9)
    lf = lagged_responses(full, u_f, w_f)
    ls = lagged_responses(scale, u_s, w_f / sf["frequency"])
    fr_f = _Curve(np.abs(lf.yaw_rate), np.degrees(np.unwrap(np.angle(lf.yaw_rate))))
    fr_s = _Curve(np.abs(ls.yaw_rate), np.degrees(np.unwrap(np.angle(ls.yaw_rate))))
    speeds = np.union1d(np.linspace(1.0, max(2.0 * u_f, 10.0), SPEED_POINTS), [u_f])  # includes the test speed
    k_v, k_l = sf["speed"], sf["length"]
    # one vectorised pass per vehicle (the same numbers as single_track.steady_state point by point)
    ss_f = steady_state_sweep([full], speeds, steer)
    ss_s = steady_state_sweep([scale], speeds / k_v, steer)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain_f = ss_f.yaw_rate_rad_s[0] / steer
        gain_s = ss_s.yaw_rate_rad_s[0] / steer * sf["yaw_rate"]
    return {
        "frequency_response": {
            "frequencies_rad_s": _finite_or_none(w_f),
            "full_size": {"magnitude": _finite_or_none(fr_f.yaw_rate_magnitude),
                          "phase_deg": _finite_or_none(fr_f.yaw_rate_phase_deg)},
            "scale_model": {"magnitude": _finite_or_none(fr_s.yaw_rate_magnitude * sf["yaw_rate"]),
                            "phase_deg": _finite_or_none(fr_s.yaw_rate_phase_deg)},
        },
        "radius_vs_speed": {
            "speeds_mps": _finite_or_none(speeds),
            "steer_deg": float(config.steer_deg),
            "test_speed_mps": u_f,
            "full_size_m": _finite_or_none(ss_f.turning_radius_m[0]),
            "predicted_from_scale_model_m": _finite_or_none(ss_s.turning_radius_m[0] * k_l),
            "yaw_gain_full_size_per_s": _finite_or_none(gain_f),
            "yaw_gain_predicted_from_scale_model_per_s": _finite_or_none(gain_s),
        },
    }


def preview_analysis(config: Configuration) -> dict[str, Any]:
    """The preview answer for a core configuration (module docstring)."""
    so = configuration_signoff(config)  # one build at the one speed ratio, for the answer and the curves
    out = signoff_to_api(so)
    curves = _curves(config, so.full, so.build.vehicle, out)
    out.update(_build_fields(so.build))
    out.update(curves)
    return check_finite(out, "preview analysis")


def analyse_unsaved(body: s.ConfigurationWrite) -> dict[str, Any]:
    """``POST /api/v1/configurations/analysis``: checked as a save is (off-chassis or overlapping
    modules are errors), then :func:`preview_analysis`."""
    config = configuration_from_api(body)
    validate_for_storage(config)
    return preview_analysis(config)
