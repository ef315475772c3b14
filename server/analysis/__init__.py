"""The ``/analysis`` answer of the API from the core's analyses: plain JSON data, finite numbers
checked, for a Vehicle-body request (:func:`analysis_to_api` of a core Analysis) and for a
configuration (:func:`analyse_configuration`: its full-size truck against its LEGO build, with
the tractor-semitrailer combination of :mod:`.combination` when it has a trailer).

Below the services and the artefacts: the physics use cases (``POST /api/v1/analysis``, the
preview, the 3D scene) and the renderers (the analysis artefact, the EV3 programs, the build
documents) read the same answer from here. The models and formulas are those of docs/physics.md
(section 9.7, the analysis).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from functools import lru_cache
from typing import Any

from pibrick.core.config.configuration import Configuration
from pibrick.core.errors import InvalidParameter
from pibrick.core.models.vehicle import Vehicle
from pibrick.core.similarity.analysis import Analysis
from pibrick.core.similarity.checks import pi_group_checks, radius_checks, response_checks
from pibrick.core.similarity.verdict import Check, Verdict, verdict_from_checks

__all__ = [
    "analyse_configuration",
    "analysis_to_api",
    "build_notes",
    "lego_scale_model",
    "pair_verdict",
    "signoff_to_api",
    "verdict_to_api",
]


def _vehicle_result(r: Any) -> dict[str, Any]:
    ss = r.steady_state
    radius = ss.turning_radius_m
    e1, e2 = r.eigenvalues
    return {
        "speed_mps": float(r.speed_mps),
        "reference_length_m": float(r.reference_length_m),
        "state_matrix": r.state_matrix.tolist(),
        "input_vector": r.input_vector.tolist(),
        "steady_state": {
            "sideslip_rad": float(ss.sideslip_rad),
            "yaw_rate_rad_s": float(ss.yaw_rate_rad_s),
            "turning_radius_m": None if radius is None else float(radius),
            "lateral_acceleration_mps2": float(ss.lateral_acceleration_mps2),
        },
        "eigenvalues": [{"re": e1.real, "im": e1.imag}, {"re": e2.real, "im": e2.imag}],
    }


def _vehicle_numbers(v: dict[str, Any]) -> list[float]:
    ss = v["steady_state"]
    (a11, a12), (a21, a22) = v["state_matrix"]
    e1, e2 = v["eigenvalues"]
    out = [v["speed_mps"], v["reference_length_m"], a11, a12, a21, a22, *v["input_vector"], ss["sideslip_rad"],
           ss["yaw_rate_rad_s"], ss["lateral_acceleration_mps2"], e1["re"], e1["im"], e2["re"], e2["im"]]
    if ss["turning_radius_m"] is not None:
        out.append(ss["turning_radius_m"])
    return out


def verdict_to_api(v: Verdict) -> dict[str, Any]:
    """The ``verdict`` object of an analysis answer (docs/api.md "The verdict")."""
    return {
        "tolerance_percent": float(v.tolerance_percent),
        "similar": bool(v.similar),
        "achieved_percent": None if v.achieved_percent is None else float(v.achieved_percent),
        "worst": {"check": v.worst.check, "value_percent": float(v.worst.value_percent)},
        "checks": [
            {"check": c.check, "kind": c.kind, "value_percent": float(c.value_percent), "within": bool(c.within),
             "detail": c.detail}
            for c in v.checks
        ],
        "text": v.text,
    }


def pair_verdict(a: Analysis, full: Vehicle, scale: Vehicle, tolerance_percent: float, spread: Iterable[Check] = ()) -> Verdict:
    """The verdict of a Vehicle-body analysis: its Pi groups, the radius at its speed, the
    responses over the valid band and, when given, the spread checks of the estimated inputs."""
    spread = list(spread)
    u_f = a.full_speed_mps
    ratio = a.scale_model_speed_mps / u_f
    speed_checks, hi = _speed_checks(full, scale, u_f, ratio, a.scale_factors.length)
    checks = [*pi_group_checks(a.pi_groups), *speed_checks]
    return verdict_from_checks([*checks, *spread], tolerance_percent, uncertainty_computed=bool(spread),
                               band_note=f" up to omega l/u = {hi:.2g}")


@lru_cache(maxsize=1024)
def _speed_checks(full: Vehicle, scale: Vehicle, u_f: float, ratio: float, k_l: float) -> tuple[tuple[Check, ...], float]:
    """The radius and response checks of a pair at one full-size speed, memoised by their inputs
    (frozen, hashable vehicles): they do not depend on the steer angle, so a sweep over steer
    angles at one speed computes them once."""
    checks = radius_checks(full, scale, [u_f], ratio, k_l)
    resp, hi = response_checks(full, scale, [u_f], ratio)
    return tuple(checks + resp), hi


def analysis_to_api(a: Analysis, extra_assumptions: Iterable[str], verdict: Verdict) -> dict[str, Any]:
    """The ``/analysis`` response body (a plain dict, finite numbers checked) of a core Analysis
    with its verdict."""
    sf = a.scale_factors
    r = a.predicted_full_size_turning_radius_m
    factors = {
        "length": float(sf.length), "speed": float(sf.speed), "time": float(sf.time), "frequency": float(sf.frequency),
        "yaw_rate": float(sf.yaw_rate), "lateral_acceleration": float(sf.lateral_acceleration),
        "mass": float(sf.mass), "force": float(sf.force),
    }
    groups = []
    numbers = [float(a.scale_model_speed_mps), *factors.values()]
    for g in a.pi_groups:
        f, sc, dv = float(g.full_size), float(g.scale_model), float(g.deviation)
        groups.append({"name": g.name, "expression": g.expression, "full_size": f, "scale_model": sc, "deviation": dv})
        numbers += (f, sc, dv)
    full, scale = _vehicle_result(a.full_size), _vehicle_result(a.scale_model)
    err = {"magnitude": float(a.similarity_error.magnitude), "phase_deg": float(a.similarity_error.phase_deg)}
    numbers += (err["magnitude"], err["phase_deg"], *_vehicle_numbers(full), *_vehicle_numbers(scale))
    if r is not None:
        numbers.append(float(r))
    if not all(map(math.isfinite, numbers)):
        raise InvalidParameter("the analysis is not finite for these inputs (values too extreme for the linear model)")
    return {
        "scale_model_speed_mps": numbers[0],
        "scale_factors": factors,
        "pi_groups": groups,
        "full_size": full,
        "scale_model": scale,
        "predicted_full_size_turning_radius_m": None if r is None else float(r),
        "similarity_error": err,
        "assumptions": [*a.assumptions, *extra_assumptions],
        "combination": None,  # a configuration with a trailer: analyse_configuration fills it
        "verdict": verdict_to_api(verdict),
    }


def build_notes(assumptions: Iterable[str], feasibility: Iterable[Any]) -> list[str]:
    """The assumptions and the feasibility findings (not "ok") of a LEGO build, as analysis notes."""
    notes = [f"LEGO build: {x}" for x in assumptions]
    notes += [f"LEGO build feasibility {f.level} ({f.code}): {f.message}" for f in feasibility if f.level != "ok"]
    return notes


def lego_scale_model(config: Configuration) -> tuple[Vehicle, list[str]]:
    """The scale-model vehicle of the configuration's LEGO build and the build's notes."""
    from pibrick.core.lego.build import lego_build

    build = lego_build(config)
    return build.vehicle, build_notes(build.assumptions, build.feasibility)


def analyse_configuration(config: Configuration) -> dict[str, Any]:
    """The ``/analysis`` response for a configuration: its full-size truck vs. its LEGO build at
    the configuration's headline manoeuvre (``test_speed_mps``, ``steer_deg``) and one speed
    ratio (with a trailer, the combination's), with the verdict over every check
    (:func:`pibrick.core.signoff.configuration_signoff`)."""
    from pibrick.core.signoff import configuration_signoff

    return signoff_to_api(configuration_signoff(config))


def signoff_to_api(so: Any) -> dict[str, Any]:
    """The ``/analysis`` response of a configuration's sign-off
    (:class:`pibrick.core.signoff.Signoff`), as :func:`analyse_configuration` answers it."""
    notes = build_notes(so.build.assumptions, so.build.feasibility)
    out = analysis_to_api(so.analysis, [*so.full_notes, *notes], so.verdict)
    out["pi_groups"] = [
        {"name": g.name, "expression": g.expression, "full_size": float(g.full_size), "scale_model": float(g.scale_model),
         "deviation": float(g.deviation)}
        for g in so.pi_groups
    ]
    if not all(math.isfinite(g["deviation"]) for g in out["pi_groups"]):
        raise InvalidParameter("the analysis is not finite for these inputs (values too extreme for the linear model)")
    if so.combination is not None:  # the tractor-semitrailer (.combination)
        from .combination import combination_to_api

        out["combination"] = combination_to_api(so.combination)
        # the prediction the verdict checks: k_l times the LEGO combination's tractor radius
        ss = so.combination.scale_model.steady_state
        r_s = None if ss is None else ss.tractor_radius_m
        out["predicted_full_size_turning_radius_m"] = None if r_s is None else float(so.analysis.scale_factors.length * r_s)
    return out
