"""Pair sweeps: full-size vehicles and their scale models swept together over full-size speeds
(docs/physics.md, sections 4.3 and 9).

For pair ``i`` (full-size vehicle ``i`` and scale model ``i``, axle ``j`` paired with axle ``j``)
and full-size speed ``u_f``:

* the scale model runs at ``u_s = (u_s/u_f) u_f``, the pair's one speed ratio of
  :func:`~pibrick.core.similarity.groups.scale_model_speed` (the Pi_C match; the same ``u_s`` as
  ``POST /analysis`` uses for that pair at ``u_f``);
* both steady states at the same first-axle angle ``delta_1`` come from the vectorised sweep
  (:mod:`pibrick.core.models.sweep`), each point equal to ``single_track.steady_state``;
* the full-size radius predicted from the model is ``k_l R_s(u_s)`` with ``k_l = l_f / l_s``
  (the analysis' ``predicted_full_size_turning_radius_m``), and its deviation from the full-size
  radius ``100 (k_l R_s / R_f - 1)`` percent (the verdict's radius check, signed);
* the Pi groups of the pair (``compare_pi_groups`` at the first speed). With one speed ratio per
  pair every ``Pi_C,i`` scales as ``1/u^2`` on both sides, so their deviations, like those of the
  speed-independent groups, are the same at every speed (to rounding): one list per pair. What
  changes with speed is how the deviations act on the response, which the radius deviation per
  speed shows.

A point is NaN where the full-size vehicle or the model has no steady state (at or above a
critical speed; ``POST /analysis`` answers 422 there) or, for the radii, straight ahead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pibrick.core.errors import InvalidParameter
from pibrick.core.models.sweep import (
    SteadyStateSweep,
    pack_vehicles,
    steady_state_sweep,
    steady_state_sweep_rows,
)
from pibrick.core.models.vehicle import Vehicle
from pibrick.core.similarity.groups import PiComparison, compare_pi_groups, scale_model_speed

__all__ = ["PairSweep", "pair_sweep"]


@dataclass(frozen=True, slots=True)
class PairSweep:
    """A pair sweep (module docstring); arrays ``[pair, speed]`` unless stated, read-only.

    Attributes
    ----------
    full_size : SteadyStateSweep
        The full-size vehicles at the full-size speeds.
    scale_model : SteadyStateSweep
        The scale models at their own speeds (``speeds_mps`` of shape ``(n_pairs, n_speeds)``).
    speed_ratio : ndarray, shape (n_pairs,)
        ``u_s / u_f`` of each pair.
    length_scale : ndarray, shape (n_pairs,)
        ``k_l = l_f / l_s`` of each pair.
    predicted_turning_radius_m : ndarray
        ``k_l R_s(u_s)``: the full-size radius the model predicts.
    radius_deviation_percent : ndarray
        ``100 (k_l R_s / R_f - 1)``.
    pi_groups : tuple of tuple of PiComparison
        Per pair, every Pi group with its deviation (at the first speed; the same at every speed).
    """

    full_size: SteadyStateSweep
    scale_model: SteadyStateSweep
    speed_ratio: np.ndarray
    length_scale: np.ndarray
    predicted_turning_radius_m: np.ndarray
    radius_deviation_percent: np.ndarray
    pi_groups: tuple[tuple[PiComparison, ...], ...]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def pair_sweep(
    full_size: Sequence[Vehicle], scale_models: Sequence[Vehicle], speeds_mps: object, steer_rad: float
) -> PairSweep:
    """Sweep pairs of full-size vehicles and scale models over full-size speeds (module docstring).

    Raises
    ------
    InvalidParameter
        Lists of different lengths (field ``scale_models``), a pair whose axle counts differ
        (``scale_models[i].axles``), or what :func:`~pibrick.core.models.sweep.steady_state_sweep`
        refuses (speeds, steer, too many points).
    """
    full, scale = list(full_size), list(scale_models)
    if len(full) != len(scale):
        raise InvalidParameter(
            f"scale_models: {len(scale)} scale models for {len(full)} vehicles; give one per vehicle, in the same order",
            "scale_models", len(full))
    for i, (f, s) in enumerate(zip(full, scale)):
        if isinstance(f, Vehicle) and isinstance(s, Vehicle) and f.n_axles != s.n_axles:
            raise InvalidParameter(
                f"scale_models[{i}].axles: the scale model has {s.n_axles} axles but vehicles[{i}] has {f.n_axles}; "
                "axle j pairs with axle j, so the counts must match",
                f"scale_models[{i}].axles", f.n_axles)
    sw_f = steady_state_sweep(full, speeds_mps, steer_rad)  # checks the vehicles, speeds and steer
    u_f = sw_f.speeds_mps
    # the pair's ratio u_s/u_f (scale_model_speed at u_f = 1 is the ratio itself, 1.0 * ratio);
    # u_s = u_f * ratio as analyse_pair multiplies
    ratio = np.array([scale_model_speed(f, s, 1.0) for f, s in zip(full, scale)])
    u_s = u_f[None, :] * ratio[:, None]
    sw_s = steady_state_sweep_rows(pack_vehicles(scale), u_s, steer_rad)
    k_l = np.array([f.reference_length_m / s.reference_length_m for f, s in zip(full, scale)])  # as scale_factors
    predicted = sw_s.turning_radius_m * k_l[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        deviation = 100.0 * (predicted / sw_f.turning_radius_m - 1.0)
    u0 = float(u_f[0])
    groups = tuple(compare_pi_groups(f, s, u0, u0 * float(r)) for f, s, r in zip(full, scale, ratio))
    return PairSweep(
        full_size=sw_f,
        scale_model=sw_s,
        speed_ratio=_readonly(ratio),
        length_scale=_readonly(k_l),
        predicted_turning_radius_m=_readonly(predicted),
        radius_deviation_percent=_readonly(deviation),
        pi_groups=groups,
    )
