"""The tractor-semitrailer's linear model with first-order tyre lag (docs/physics.md sections 4.10
and 6).

The combination of :mod:`pibrick.core.models.articulated` (states ``[beta_1, r_1, theta,
theta']``, ``M x' = K x + E delta_1``) with each axle's side force lagging its slip by the
tyres' relaxation length, as the rigid truck's lagged model (:mod:`pibrick.core.models.lagged`):

    ``(sigma / u) dF/dt + F = C alpha``

for every tractor axle (``sigma_i``: its ``relaxation_length_m``) and every trailer axle
(``sigma_2``: the trailer's ``relaxation_length_m``). The forces become states:
``z = [beta_1, r_1, theta, theta', F_1,1 .. F_1,n1, F_2,1 .. F_2,n2]``. With ``M`` and the
force-free part of ``K`` of the model without lag,

    ``M x' = K_0 x + sum_i g_i F_1,i + sum_j q_j F_2,j``

where a tractor axle's force enters the total lateral force and the tractor's yaw moment
(``g_i = [1, x_i, 0, 0]``) and a trailer axle's the total lateral force, the tractor's yaw moment
through the hitch and the trailer's yaw moment about the hitch (``q_j = [1, -h, -e_j, 0]``); the
slips are those of the model without lag (module docstring of ``articulated``): ``alpha_1,i =
k_i delta_1 - beta_1 - x_i r_1 / u`` and, as the force ``F_2,j = C_2,j s_2,j`` of the model
without lag, ``s_2,j = -(beta_1 - (h + e_j) r_1 / u + theta + e_j theta' / u)``.

With every ``sigma = 0`` the forces follow the slips at once and the model is the one without
lag (the tests take that limit); the lag needs ``sigma > 0`` on every axle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pibrick.core.errors import InvalidParameter, require_positive
from pibrick.core.models.articulated import (
    BETA_1,
    R_1,
    THETA,
    THETA_DOT,
    Combination,
    mass_matrix_form,
)

__all__ = ["LaggedCombinationResponse", "lagged_combination_response", "lagged_combination_state_space"]


def lagged_combination_state_space(
    combination: Combination, speed_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C, D`` of the lagged combination (module docstring): states ``z`` as above, input
    ``delta_1``, outputs ``[beta_1, r_1, r_2, theta]`` (``r_2 = r_1 - theta'``).

    Raises
    ------
    InvalidParameter
        A speed <= 0, or an axle without relaxation length (field
        ``tractor.axles[i].relaxation_length_m`` or ``trailer.relaxation_length_m``).
    """
    u = require_positive(speed_mps, "speed_mps", "m/s")
    tr, tl = combination.tractor, combination.trailer
    sigma1 = np.array([a.relaxation_length_m for a in tr.axles])
    zero = np.flatnonzero(sigma1 <= 0.0)
    if zero.size:
        i = int(zero[0])
        raise InvalidParameter(
            f"tractor.axles[{i}].relaxation_length_m must be greater than 0 m for the lagged model",
            f"tractor.axles[{i}].relaxation_length_m", 0.0)
    if not tl.relaxation_length_m > 0.0:
        raise InvalidParameter("trailer.relaxation_length_m must be greater than 0 m for the lagged model",
                               "trailer.relaxation_length_m", 0.0)
    m_mat, _, _ = mass_matrix_form(combination, u)
    m2, h, d = tl.mass_kg, combination.hitch_behind_cog_m, tl.cog_offset_m
    x, c1, k = tr.x_m, tr.cornering_stiffness, tr.steer_ratios
    e = np.asarray(tl.axle_offsets_m)
    c2 = np.asarray(tl.cornering_stiffness_n_per_rad)
    n1, n2 = c1.size, c2.size
    # the force-free part of K: the u r_1 terms of the two accelerations, and theta' = theta_dot
    acc_x = np.array([0.0, u, 0.0, 0.0])
    k0 = np.zeros((4, 4))
    k0[0] = -(tr.mass_kg + m2) * acc_x
    k0[1] = h * m2 * acc_x
    k0[2] = d * m2 * acc_x
    k0[3, THETA_DOT] = 1.0
    # where each force enters the equations (columns): tractor axles, then trailer axles
    g = np.zeros((4, n1 + n2))
    g[0, :] = 1.0
    g[1, :n1] = x
    g[1, n1:] = -h
    g[2, n1:] = -e
    # slips over [beta_1, r_1, theta, theta'] (rows) and the input
    slip = np.zeros((n1 + n2, 4))
    slip[:n1, BETA_1] = -1.0
    slip[:n1, R_1] = -x / u
    slip[n1:, BETA_1] = -1.0
    slip[n1:, R_1] = (h + e) / u
    slip[n1:, THETA] = -1.0
    slip[n1:, THETA_DOT] = -e / u
    slip_in = np.concatenate((k, np.zeros(n2)))
    stiff = np.concatenate((c1, c2))
    rate = u / np.concatenate((sigma1, np.full(n2, tl.relaxation_length_m)))
    n = 4 + n1 + n2
    a = np.zeros((n, n))
    a[:4, :4] = np.linalg.solve(m_mat, k0)
    a[:4, 4:] = np.linalg.solve(m_mat, g)
    a[4:, :4] = (rate * stiff)[:, None] * slip
    a[4:, 4:] = -np.diag(rate)
    b = np.zeros((n, 1))
    b[4:, 0] = rate * stiff * slip_in
    out = np.zeros((4, n))
    out[0, BETA_1] = 1.0
    out[1, R_1] = 1.0
    out[2, R_1] = 1.0
    out[2, THETA_DOT] = -1.0
    out[3, THETA] = 1.0
    return a, b, out, np.zeros((4, 1))


@dataclass(frozen=True, slots=True)
class LaggedCombinationResponse:
    """Complex frequency responses of the lagged combination per rad of first-axle steer.

    Attributes
    ----------
    omega_rad_s : ndarray
    tractor_sideslip, tractor_yaw_rate, trailer_yaw_rate, articulation : ndarray of complex
        ``beta_1``, ``r_1`` and ``r_2`` (1/s) and ``theta`` per rad of steer.
    """

    omega_rad_s: np.ndarray
    tractor_sideslip: np.ndarray
    tractor_yaw_rate: np.ndarray
    trailer_yaw_rate: np.ndarray
    articulation: np.ndarray


def lagged_combination_response(
    combination: Combination, speed_mps: float, omega_rad_s: object
) -> LaggedCombinationResponse:
    """``C (j omega I - A)^-1 B`` of :func:`lagged_combination_state_space`, solved for all
    frequencies at once.

    Raises
    ------
    InvalidParameter
        What :func:`lagged_combination_state_space` refuses, frequencies that are not 1 to
        100,000 finite values >= 0, or a frequency on a pole (field ``omega_rad_s``).
    """
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if w.ndim != 1 or not 1 <= w.size <= 100_000 or not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise InvalidParameter("omega_rad_s must be 1 to 100000 finite frequencies of at least 0 rad/s", "omega_rad_s")
    a, b, c, _ = lagged_combination_state_space(combination, speed_mps)
    n = a.shape[0]
    lhs = 1j * w[:, None, None] * np.eye(n)[None] - a[None]
    try:
        x = np.linalg.solve(lhs, np.broadcast_to(b.astype(complex), (w.size, n, 1)))[..., 0]
    except np.linalg.LinAlgError:
        raise InvalidParameter("omega_rad_s hits a pole on the imaginary axis", "omega_rad_s") from None
    y = x @ c.T  # (n_freq, 4)
    return LaggedCombinationResponse(w.copy(), y[:, 0].copy(), y[:, 1].copy(), y[:, 2].copy(), y[:, 3].copy())
