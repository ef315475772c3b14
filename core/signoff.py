"""The verdict of a configuration, the one a test engineer signs (docs/physics.md section 9.8).

:func:`configuration_signoff` analyses a configuration's full-size truck against its LEGO build
at **one speed ratio** and draws one verdict over everything compared:

* the speed ratio ``u_s / u_f``: the tractor's Pi_C match without a trailer; with a trailer the
  combination's least-squares match over every stiffness group of both units
  (:func:`pibrick.core.similarity.combination.combination_scale_model_speed`). Every test speed
  maps by it, and the LEGO build (drive-speed feasibility, the EV3 programs' constants) is made
  at the model speed it gives;
* the checks: every Pi group (with a trailer, the combination's: the tractor's and the
  trailer's), the steady-state turning radius at each test speed, the dynamic responses over the
  band where both models hold (:mod:`pibrick.core.similarity.checks`,
  :func:`pibrick.core.combination.combination_checks`) and, when asked, the spread from the
  estimated inputs (:mod:`pibrick.core.uncertainty`);
* :func:`pibrick.core.similarity.verdict.verdict_from_checks` at the configuration's tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pibrick.core.combination import CombinationAnalysis, analyse_combination, combination_checks
from pibrick.core.config.configuration import Configuration
from pibrick.core.config.full_size import full_size_vehicle
from pibrick.core.errors import InvalidParameter
from pibrick.core.lego.build import LegoBuild, lego_build, lego_build_layout
from pibrick.core.models.vehicle import Vehicle
from pibrick.core.similarity.analysis import Analysis, analyse_pair, prepare_pair
from pibrick.core.similarity.checks import pi_group_checks, radius_checks, response_checks
from pibrick.core.similarity.groups import PiComparison
from pibrick.core.similarity.verdict import Verdict, verdict_from_checks
from pibrick.core.uncertainty import Spread, spread_checks

__all__ = ["Signoff", "configuration_signoff", "lego_build_at_one_ratio", "manoeuvre_speeds"]


@dataclass(frozen=True, slots=True)
class Signoff:
    """Result of :func:`configuration_signoff`.

    Attributes
    ----------
    analysis : Analysis
        The tractor (the whole truck without a trailer) at the headline manoeuvre and the one
        speed ratio.
    combination : CombinationAnalysis or None
        With a trailer.
    build : LegoBuild
        The LEGO build at the model speed of the one ratio.
    full : Vehicle
        The full-size vehicle (the tractor with a trailer).
    full_notes : tuple of str
    speed_ratio : float
        ``u_s / u_f``.
    pi_groups : tuple of PiComparison
        Every compared group at the headline speed (with a trailer, the combination's).
    verdict : Verdict
    band_high : float
        Upper end ``omega l / u`` of the response checks' band.
    spreads : tuple of Spread
        The spread of each family of checks (empty when not computed).
    """

    analysis: Analysis
    combination: CombinationAnalysis | None
    build: LegoBuild
    full: Vehicle
    full_notes: tuple[str, ...]
    speed_ratio: float
    pi_groups: tuple[PiComparison, ...]
    verdict: Verdict
    band_high: float
    spreads: tuple[Spread, ...] = ()


def manoeuvre_speeds(config: Configuration) -> list[float]:
    """The configuration's distinct full-size test speeds: the headline's, then the test cases'."""
    return list(dict.fromkeys([float(config.test_speed_mps)] + [float(tc.speed_mps) for tc in config.test_cases]))


def lego_build_at_one_ratio(config: Configuration) -> tuple[LegoBuild, CombinationAnalysis | None]:
    """The LEGO build at the model speed of the one speed ratio (module docstring) and, with a
    trailer, the combination analysis that gave it."""
    b0 = lego_build(config)
    if config.trailer is None:
        return b0, None
    ca = analyse_combination(config, b0)
    return lego_build(config, ca.scale_model_speed_mps), ca


def configuration_signoff(
    config: Configuration,
    tolerance_percent: float | None = None,
    uncertainty: bool = True,
) -> Signoff:
    """The analysis and verdict of a configuration (module docstring).

    Parameters
    ----------
    config : Configuration
    tolerance_percent : float or None
        None: the configuration's ``tolerance_percent``.
    uncertainty : bool
        Compute the spread from estimated inputs (:func:`pibrick.core.uncertainty.spread_checks`;
        rigid trucks; with a trailer the verdict's text says it was not computed).

    Raises
    ------
    InvalidParameter, InfeasibleBuild, YawInstability
        As the analyses raise them; a test speed above a critical speed (field ``test_speeds``).
    """
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    tol = config.tolerance_percent if tolerance_percent is None else tolerance_percent
    full, full_notes = full_size_vehicle(config)
    build, ca = lego_build_at_one_ratio(config)
    pair = prepare_pair(full, build.vehicle)
    u_f = float(config.test_speed_mps)
    steer = math.radians(config.steer_deg)
    spreads: tuple[Spread, ...] = ()
    if ca is None:
        ratio = pair.speed_ratio
        a = analyse_pair(pair, u_f, steer)
        speeds = manoeuvre_speeds(config)
        checks = pi_group_checks(a.pi_groups)
        checks += radius_checks(full, build.vehicle, speeds, ratio, a.scale_factors.length)
        resp, hi = response_checks(full, build.vehicle, speeds, ratio)
        checks += resp
        groups = a.pi_groups
        if uncertainty:
            spread, sp = spread_checks(config, lego_build_layout(config), full, speeds)
            checks += spread
            spreads = tuple(sp)
    else:
        ratio = ca.scale_model_speed_mps / ca.full_speed_mps
        a = analyse_pair(pair, u_f, steer, speed_ratio=ratio)
        checks, hi = combination_checks(config, ca)
        groups = ca.pi_groups
    verdict = verdict_from_checks(checks, tol, uncertainty_computed=bool(spreads), band_note=f" up to omega l/u = {hi:.2g}")
    return Signoff(a, ca, build, full, tuple(str(n) for n in full_notes), ratio, tuple(groups), verdict, hi, spreads)
