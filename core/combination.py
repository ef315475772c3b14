"""Similarity analysis of a tractor-semitrailer configuration and its LEGO model (docs/physics.md
sections 6 and 9).

:func:`analyse_combination` is the articulated counterpart of :func:`pibrick.core.similarity.analysis.analyse`
for a configuration with a ``trailer``: the full-size combination
(:func:`pibrick.core.config.full_size.combination_from_configuration`) against the LEGO combination
(the tractor of :func:`pibrick.core.lego.build.lego_build` plus the LEGO semitrailer of
:func:`pibrick.core.lego.semitrailer.lego_semitrailer`, coupled by
:func:`pibrick.core.lego.semitrailer.lego_combination`), with

* every combination Pi group (trailer mass, inertia, hitch placement and offset, trailer CoG and
  axle placement, trailer stiffness groups) for both, with deviations;
* the scale-model speed over **all** stiffness groups of both units
  (:func:`~pibrick.core.similarity.combination.combination_scale_model_speed`);
* low-speed kinematic off-tracking on both scales (full size in m, LEGO in mm and scaled up by
  ``k_l``), stability (eigenvalues, critical speed), the steady state at the test manoeuvre and
  the dimensionless frequency responses of the tractor yaw rate ``r_1 l_1/u``, the trailer yaw
  rate ``r_2 l_1/u`` and the articulation angle ``theta`` (per rad of steer) over
  ``omega l_1/u`` = 0.01 to 10, with the largest gaps between the scales.

Choices written down here (docs/physics.md leaves them open)
------------------------------------------------------------
**The mass ratio is not matched.** The LEGO semitrailer has no body (module docstring of
:mod:`pibrick.core.lego.semitrailer`), so it is far lighter relative to its tractor than the
full-size one; the analysis reports ``Pi_m,2`` with its deviation and the ballast that would match
it (placed at the trailer CoG, so ``d`` is unchanged), and does not add that ballast by itself.

**Manoeuvres.** Both combinations are steered with the configuration's first-axle angle
``steer_deg``: the off-tracking is the kinematic (low-speed) one at that angle; the steady state
and the modal results are at the test speed ``u_f`` and the scale-model speed ``u_s``. A
combination that is unstable at its speed has no steady state (``steady_state`` None, the
reason in ``assumptions``); a steer angle too large for a steady trailer circle leaves that
scale's ``off_tracking`` None likewise. The critical-speed search runs to 60 m/s full size and
to the same dimensionless range ``60 u_s/u_f`` for the LEGO model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pibrick.core.config.configuration import Configuration
from pibrick.core.config.full_size import combination_from_configuration
from pibrick.core.errors import InvalidParameter, PibrickError
from pibrick.core.estimation.tyres import (
    DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD,
)
from pibrick.core.lego.build import (
    LegoBuild,
    lego_build,
)
from pibrick.core.lego.semitrailer import LegoSemitrailer, lego_combination, lego_semitrailer
from pibrick.core.models.articulated import (
    Combination,
    CombinationSteadyState,
    CriticalSpeed,
    OffTracking,
    continuous_phase_deg,
    critical_speed,
    frequency_response,
    kinematic_geometry,
    kinematic_off_tracking,
    modal,
    steady_state,
)
from pibrick.core.models.articulated_lagged import lagged_combination_response
from pibrick.core.similarity.checks import pi_group_checks, radius_check_name
from pibrick.core.similarity.combination import (
    combination_scale_model_speed,
    compare_combination_pi_groups,
)
from pibrick.core.similarity.groups import PiComparison
from pibrick.core.similarity.responses import BAND_HIGH, band_grid, band_limit, response_gaps_arrays
from pibrick.core.similarity.verdict import Check

__all__ = [
    "FULL_SIZE_MAX_CRITICAL_SPEED_MPS",
    "CombinationAnalysis",
    "CombinationResult",
    "DimensionlessResponse",
    "ResponseGap",
    "analyse_combination",
    "combination_checks",
]

#: Upper end of the full-size critical-speed search, m/s (module docstring).
FULL_SIZE_MAX_CRITICAL_SPEED_MPS = 60.0
_BAND = (0.01, 10.0)
_N_FREQ = 200


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class DimensionlessResponse:
    """Dimensionless frequency responses of one combination over ``omega l_1/u`` (docs/physics.md
    sections 6 and 9): tractor yaw rate ``r_1 l_1/u`` and trailer yaw rate ``r_2 l_1/u`` per rad of steer,
    articulation angle ``theta`` per rad of steer; phases in degrees (unwrapped). Read-only
    arrays."""

    dimensionless_frequency: np.ndarray = field(repr=False)
    tractor_yaw_rate_magnitude: np.ndarray = field(repr=False)
    tractor_yaw_rate_phase_deg: np.ndarray = field(repr=False)
    trailer_yaw_rate_magnitude: np.ndarray = field(repr=False)
    trailer_yaw_rate_phase_deg: np.ndarray = field(repr=False)
    articulation_magnitude: np.ndarray = field(repr=False)
    articulation_phase_deg: np.ndarray = field(repr=False)


@dataclass(frozen=True, slots=True)
class ResponseGap:
    """Largest gap between the scales' dimensionless responses of one output: relative magnitude
    gap ``|M_s - M_f| / M_f`` and wrapped phase gap in degrees, with the dimensionless frequency
    where each occurs."""

    output: str
    magnitude: float
    phase_deg: float
    magnitude_at: float
    phase_at: float


@dataclass(frozen=True, slots=True)
class CombinationResult:
    """Results of one combination (full size or LEGO) at its speed (module docstring).

    Attributes
    ----------
    combination : Combination
    speed_mps : float
    tractor_reference_length_m : float
        ``l_1``, tractor first to last axle.
    tractor_wheelbase_m, hitch_offset_m, trailer_wheelbase_m : float
        ``L_1``, ``c``, ``L_2`` of :func:`~pibrick.core.models.articulated.kinematic_geometry`.
    off_tracking : OffTracking or None
        Kinematic low-speed off-tracking at the steer angle; None when the angle is too large for
        a steady trailer circle.
    eigenvalues : tuple of complex
    stable : bool
    critical_speed : CriticalSpeed or None
        None: stable over the searched range (``critical_speed_search_mps``).
    critical_speed_search_mps : float
    steady_state : CombinationSteadyState or None
        At the speed; None when unstable there.
    response : DimensionlessResponse
    """

    combination: Combination
    speed_mps: float
    tractor_reference_length_m: float
    tractor_wheelbase_m: float
    hitch_offset_m: float
    trailer_wheelbase_m: float
    off_tracking: OffTracking | None
    eigenvalues: tuple[complex, ...]
    stable: bool
    critical_speed: CriticalSpeed | None
    critical_speed_search_mps: float
    steady_state: CombinationSteadyState | None
    response: DimensionlessResponse


@dataclass(frozen=True, slots=True)
class CombinationAnalysis:
    """Result of :func:`analyse_combination`.

    Attributes
    ----------
    full_speed_mps, scale_model_speed_mps : float
        ``u_f`` (the configuration's test speed) and ``u_s`` over all stiffness groups.
    steer_rad : float
    length_scale : float
        ``k_l``.
    speed_scale : float
        ``k_v = u_f / u_s``.
    pi_groups : tuple of PiComparison
        Every combination Pi group, full size vs LEGO.
    lego_trailer : LegoSemitrailer
    full_size, scale_model : CombinationResult
    off_tracking_scaled_up_m : float or None
        ``k_l`` times the LEGO kinematic off-tracking (None if that is None).
    lego_critical_speed_scaled_up_mps : float or None
        ``k_v`` times the LEGO critical speed.
    response_gaps : tuple of ResponseGap
        For ``tractor_yaw_rate``, ``trailer_yaw_rate`` and ``articulation``, over the band where
        both models hold (``omega l_1/u`` up to ``band_high``).
    ballast_to_match_mass_ratio_g : float
        Mass to add to the LEGO trailer at its CoG so that ``Pi_m,2`` matches (0 if it is
        already heavy enough).
    notes : tuple of str
        The full-size combination's estimates (kingpin load, stiffnesses).
    assumptions : tuple of str
    """

    full_speed_mps: float
    scale_model_speed_mps: float
    steer_rad: float
    length_scale: float
    speed_scale: float
    pi_groups: tuple[PiComparison, ...]
    lego_trailer: LegoSemitrailer
    full_size: CombinationResult
    scale_model: CombinationResult
    off_tracking_scaled_up_m: float | None
    lego_critical_speed_scaled_up_mps: float | None
    response_gaps: tuple[ResponseGap, ...]
    ballast_to_match_mass_ratio_g: float
    notes: tuple[str, ...]
    assumptions: tuple[str, ...]
    band_high: float = BAND_HIGH


# --------------------------------------------------------------------------------------------
# the analysis
# --------------------------------------------------------------------------------------------
_COMBINATION_RESPONSES = (
    ("tractor yaw-rate response", "tractor_yaw_rate"),
    ("trailer yaw-rate response", "trailer_yaw_rate"),
    ("articulation response", "articulation"),
)


def _lagged(comb: Combination) -> bool:
    """Whether every axle of both units has a relaxation length (the lagged model applies)."""
    return comb.trailer.relaxation_length_m > 0.0 and all(a.relaxation_length_m > 0.0 for a in comb.tractor.axles)


def _complex_response(comb: Combination, u: float, grid: np.ndarray) -> dict[str, np.ndarray]:
    """Tractor yaw rate ``r_1 l_1/u``, trailer yaw rate ``r_2 l_1/u`` and articulation per rad of
    steer at ``omega = Omega u / l_1``: with tyre lag on both units where every axle has a
    relaxation length (:mod:`pibrick.core.models.articulated_lagged`), else without."""
    l1 = comb.tractor.reference_length_m
    if _lagged(comb):
        lr = lagged_combination_response(comb, u, grid * u / l1)
        return {"tractor_yaw_rate": lr.tractor_yaw_rate * (l1 / u), "trailer_yaw_rate": lr.trailer_yaw_rate * (l1 / u),
                "articulation": lr.articulation}
    fr = frequency_response(comb, u, grid * u / l1)
    out = {}
    for _, key in _COMBINATION_RESPONSES:
        mag = np.asarray(getattr(fr, f"{key}_magnitude"))
        if key != "articulation":
            mag = mag * (l1 / u)
        out[key] = mag * np.exp(1j * np.radians(np.asarray(getattr(fr, f"{key}_phase_deg"))))
    return out


def _response(comb: Combination, u: float) -> DimensionlessResponse:
    """The dimensionless responses over the full band ``_BAND`` (the report's figure and the
    gaps), with tyre lag where every axle has a relaxation length, as the verdict's checks."""
    grid = np.logspace(math.log10(_BAND[0]), math.log10(_BAND[1]), _N_FREQ)
    g = _complex_response(comb, u, grid)
    arrays = [grid]
    for key in ("tractor_yaw_rate", "trailer_yaw_rate", "articulation"):
        arrays += [np.abs(g[key]), continuous_phase_deg(g[key])]
    for a in arrays:
        a.flags.writeable = False
    return DimensionlessResponse(*arrays)


def _gap(name: str, grid: np.ndarray, mf: np.ndarray, pf: np.ndarray, ms: np.ndarray, ps: np.ndarray) -> ResponseGap:
    floor = max(1e-12 * float(mf.max()), 1e-300)
    rel = np.abs(ms - mf) / np.maximum(mf, floor)
    dphi = np.abs((ps - pf + 180.0) % 360.0 - 180.0)
    i, j = int(rel.argmax()), int(dphi.argmax())
    return ResponseGap(name, float(rel[i]), float(dphi[j]), float(grid[i]), float(grid[j]))


def _result(comb: Combination, u: float, steer: float, u_max: float, notes: list[str], label: str) -> CombinationResult:
    geo = kinematic_geometry(comb)
    try:
        off = kinematic_off_tracking(geo, steer)
    except PibrickError as err:
        off = None
        notes.append(f"{label}: no kinematic off-tracking at this steer angle ({err.message})")
    md = modal(comb, u)
    cs = critical_speed(comb, u_max)
    try:
        ss = steady_state(comb, u, steer)
    except PibrickError as err:
        ss = None
        notes.append(f"{label}: no steady state at {u:.4g} m/s ({err.message})")
    return CombinationResult(
        combination=comb,
        speed_mps=u,
        tractor_reference_length_m=comb.tractor.reference_length_m,
        tractor_wheelbase_m=geo.tractor_wheelbase_m,
        hitch_offset_m=geo.hitch_offset_m,
        trailer_wheelbase_m=geo.trailer_wheelbase_m,
        off_tracking=off,
        eigenvalues=tuple(complex(e) for e in md.eigenvalues),
        stable=md.stable,
        critical_speed=cs,
        critical_speed_search_mps=u_max,
        steady_state=ss,
        response=_response(comb, u),
    )


def analyse_combination(config: Configuration, build: LegoBuild | None = None) -> CombinationAnalysis:
    """Similarity analysis of a tractor-semitrailer configuration (module docstring; docs/physics.md sections 6 and 9).

    Parameters
    ----------
    config : Configuration
        With a ``trailer`` and one ``fifth_wheel`` module.
    build : LegoBuild, optional
        ``lego_build(config)`` if the caller has it already.

    Returns
    -------
    CombinationAnalysis

    Raises
    ------
    InvalidParameter
        No trailer, no or several fifth wheels, a trailer CoG behind its axles (see
        :func:`~pibrick.core.config.full_size.combination_from_configuration`).
    InfeasibleBuild
        The LEGO trailer cannot be built or cannot stand (:func:`lego_semitrailer`).
    """
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    if config.trailer is None:
        raise InvalidParameter("trailer: this configuration has no semitrailer", "trailer")
    full, full_notes = combination_from_configuration(config)
    if build is None:
        build = lego_build(config)
    lt = lego_semitrailer(config, build)
    lego = lego_combination(build, lt)
    u_f = float(config.test_speed_mps)
    u_s = combination_scale_model_speed(full, lego, u_f)
    steer = math.radians(config.steer_deg)
    k_l = float(build.length_scale)
    k_v = u_f / u_s
    groups = compare_combination_pi_groups(full, lego, u_f, u_s)
    notes: list[str] = []
    res_f = _result(full, u_f, steer, FULL_SIZE_MAX_CRITICAL_SPEED_MPS, notes, "full size")
    res_s = _result(lego, u_s, steer, FULL_SIZE_MAX_CRITICAL_SPEED_MPS / k_v, notes, "LEGO model")
    rf, rs = res_f.response, res_s.response
    hi = _band_limit(full, lego)
    band = rf.dimensionless_frequency <= hi * (1.0 + 1e-12)  # the gaps over the band where both models hold
    grid = rf.dimensionless_frequency[band]
    gaps = tuple(
        _gap(name, grid, getattr(rf, f"{name}_magnitude")[band], getattr(rf, f"{name}_phase_deg")[band],
             getattr(rs, f"{name}_magnitude")[band], getattr(rs, f"{name}_phase_deg")[band])
        for name in ("tractor_yaw_rate", "trailer_yaw_rate", "articulation")
    )
    ratio_f = full.trailer.mass_kg / full.tractor.mass_kg
    ballast_g = max(0.0, ratio_f * lego.tractor.mass_kg - lego.trailer.mass_kg) * 1000.0
    off_up = None if res_s.off_tracking is None else k_l * res_s.off_tracking.off_tracking_m
    cs_up = None if res_s.critical_speed is None else k_v * res_s.critical_speed.speed_mps
    stiff_dev = max(abs(g.deviation) for g in groups if g.name.startswith("Pi_C"))
    pm = next(g for g in groups if g.name == "Pi_m,2")
    assumptions = [
        "Linear single-track model of the tractor-semitrailer: states beta_1, r_1, theta, "
        "theta'; rigid trailer axles; constant speed, small angles.",
        f"Scale-model speed {u_s:.4g} m/s for {u_f:.4g} m/s full size minimises the squared log deviations of all "
        f"{sum(1 for g in groups if g.name.startswith('Pi_C'))} stiffness groups of tractor and trailer (geometric "
        f"mean); largest remaining Pi_C deviation {stiff_dev:.2%}.",
        f"LEGO semitrailer built from catalogue parts: {len(lt.axle_offsets_mm)} rigid axle modules at "
        + ", ".join(f"{v:g}" for v in lt.axle_offsets_mm)
        + f" mm behind the kingpin, frame of {lt.frame_holes} holes per rail; {lt.mass_kg * 1000.0:.0f} g from "
        "estimated part masses, CoG and yaw inertia from the parts as solid boxes (parallel-axis theorem); no trailer body.",
        f"Trailer mass ratio m_2/m_1 deviates by {pm.deviation:+.1%}: about {ballast_g:.0f} g of ballast at the LEGO "
        "trailer's CoG would match it (not added).",
        f"LEGO axle stiffnesses C = {DEFAULT_LEGO_CORNERING_COEFFICIENT_PER_RAD:g} /rad x static load, the tractor's "
        f"including the LEGO kingpin load {lt.kingpin_load_n:.2f} N.",
        "Off-tracking: kinematic low-speed model at the first-axle steer angle (R_h^2 = R_1^2 + c^2, "
        "R_2^2 = R_h^2 - L_2^2); LEGO values scaled up by k_l.",
        f"Dimensionless responses r l_1/u and theta per rad over omega l_1/u = {_BAND[0]:g} to {_BAND[1]:g}, "
        + (f"with tyre lag (relaxation lengths {full.trailer.relaxation_length_m:g} m full size, "
           f"{lego.trailer.relaxation_length_m * 1000:g} mm LEGO)." if _lagged(full) and _lagged(lego)
           else "without tyre lag."),
    ]
    return CombinationAnalysis(
        full_speed_mps=u_f,
        scale_model_speed_mps=u_s,
        steer_rad=steer,
        length_scale=k_l,
        speed_scale=k_v,
        pi_groups=groups,
        lego_trailer=lt,
        full_size=res_f,
        scale_model=res_s,
        off_tracking_scaled_up_m=off_up,
        lego_critical_speed_scaled_up_mps=cs_up,
        response_gaps=gaps,
        ballast_to_match_mass_ratio_g=ballast_g,
        notes=tuple(full_notes),
        assumptions=tuple(assumptions + notes),
        band_high=hi,
    )


# --------------------------------------------------------------------------------------------
# the checks of the verdict (docs/physics.md section 9.8)
# --------------------------------------------------------------------------------------------
def _band_limit(full: Combination, lego: Combination) -> float:
    """The band rule on both units: the tractors' ``l_1 / sigma`` and the trailers' tyres'
    ``l_1 / sigma_2`` (docs/physics.md section 9.9; the band is in ``omega l_1 / u``)."""
    hi = band_limit(full.tractor, lego.tractor)
    for comb in (full, lego):
        if comb.trailer.relaxation_length_m > 0.0:
            hi = min(hi, comb.tractor.reference_length_m / comb.trailer.relaxation_length_m)
    return hi


def combination_checks(
    config: Configuration, ca: CombinationAnalysis
) -> tuple[list[Check], float]:
    """The verdict's checks of a tractor-semitrailer (docs/physics.md section 9.8): every
    combination Pi group, the tractor's steady-state radius at each test speed (full size against
    ``k_l`` times the LEGO combination's at the one speed ratio) and the tractor yaw-rate, trailer
    yaw-rate and articulation responses over the band where both models hold (the band rule of
    :mod:`pibrick.core.similarity.responses` on both units' relaxation lengths; with tyre lag on
    both units, :mod:`pibrick.core.models.articulated_lagged`). Also the band's upper end.

    Raises
    ------
    InvalidParameter
        A combination without a steady state at a test speed (field ``test_speeds``).
    """
    full, lego = ca.full_size.combination, ca.scale_model.combination
    ratio = ca.scale_model_speed_mps / ca.full_speed_mps
    checks = pi_group_checks(ca.pi_groups)
    speeds = list(dict.fromkeys([config.test_speed_mps] + [tc.speed_mps for tc in config.test_cases]))
    steer = ca.steer_rad if ca.steer_rad != 0.0 else math.radians(1.0)
    for u_f in speeds:
        u_s = u_f * ratio
        try:
            r_f = steady_state(full, u_f, steer).tractor_radius_m
            r_s = steady_state(lego, u_s, steer).tractor_radius_m
        except PibrickError:
            raise InvalidParameter(
                f"test_speeds: the tractor-semitrailer has no steady state at {u_f:.2f} m/s full size ({u_s:.3f} m/s "
                "model): it lies above a critical speed; lower that test speed",
                "test_speeds",
            ) from None
        if r_f is None or r_s is None:
            continue
        pred = ca.length_scale * r_s
        dev = pred / r_f - 1.0
        checks.append(Check(
            radius_check_name(u_f), "steady_state", 100.0 * abs(dev), False,
            f"tractor radius full size {abs(r_f):.4g} m, LEGO {abs(r_s):.4g} m at {u_s:.3f} m/s, scaled up {abs(pred):.4g} m "
            f"({dev:+.1%})",
        ))
    hi = ca.band_high
    grid = band_grid(hi)
    lag = "with tyre lag" if _lagged(full) and _lagged(lego) else "without tyre lag"
    worst: dict[str, tuple[float, float, float]] = {}
    for u_f in speeds:
        gf = _complex_response(full, u_f, grid)
        gs = _complex_response(lego, u_f * ratio, grid)
        for name, key in _COMBINATION_RESPONSES:
            e = response_gaps_arrays(gf[key], gs[key])
            j = int(np.argmax(e))
            if name not in worst or e[j] > worst[name][0]:
                worst[name] = (float(e[j]), float(grid[j]), u_f)
    for name, _ in _COMBINATION_RESPONSES:
        gap, at, u_f = worst[name]
        checks.append(Check(
            name, "response", 100.0 * gap, False,
            f"largest gap {gap:.1%} at omega l_1/u = {at:.3g} ({u_f:.2f} m/s full size), {lag}, over "
            f"omega l_1/u = 0.01 to {hi:.3g}",
        ))
    return checks, hi
