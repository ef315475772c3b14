"""The N-axle single-track model with first-order tyre lag (docs/physics.md section 4.10).

Each axle's side force lags its slip angle by the tyres' relaxation length ``sigma_i``:

    ``(sigma_i / u) dF_i/dt + F_i = C_i alpha_i``,  ``alpha_i = k_i delta_1 - beta - x_i r / u``

with the equations of motion of section 4.1 (``m u (beta' + r) = sum F_i``,
``I_z r' = sum x_i F_i``). Two forms, used against each other in the tests:

* :func:`lagged_state_space`: the time-domain state space with states
  ``[beta, r, F_1 .. F_N]`` (an axle with ``sigma_i = 0`` needs no state: its force is
  algebraic, so every axle must have ``sigma_i > 0`` here);
* :func:`lagged_responses`: the frequency responses in closed form. In the frequency domain the
  lag turns each stiffness into ``C_i / (1 + j omega sigma_i / u)``, so the 2x2 responses of
  section 4.7 hold with complex stiffness moments; vectorised over frequencies and over any
  leading sample axes (the uncertainty spread evaluates many vehicles at once).

Outputs per rad of first-axle steer: sideslip ``beta``, yaw rate ``r`` and lateral acceleration
``a_y = u (beta' + r) = sum F_i / m`` at the CoG.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pibrick.core.errors import InvalidParameter, require_positive
from pibrick.core.models.vehicle import Vehicle

__all__ = [
    "LaggedResponses",
    "LaggedStep",
    "lagged_responses",
    "lagged_responses_arrays",
    "lagged_state_space",
    "lagged_step_steer",
]


@dataclass(frozen=True, slots=True)
class LaggedResponses:
    """Complex frequency responses per rad of first-axle steer (module docstring).

    Attributes
    ----------
    omega_rad_s : ndarray
    sideslip, yaw_rate, lateral_acceleration : ndarray of complex
        ``beta``, ``r`` (1/s) and ``a_y`` (m/s^2), each per rad of steer.
    """

    omega_rad_s: np.ndarray
    sideslip: np.ndarray
    yaw_rate: np.ndarray
    lateral_acceleration: np.ndarray


def _axle_arrays(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    ax = vehicle.axles
    c = np.array([a.cornering_stiffness_n_per_rad for a in ax])
    x = vehicle.cog_station_m - np.array([a.station_m for a in ax])
    k = np.array([a.steer_ratio for a in ax])
    sigma = np.array([a.relaxation_length_m for a in ax])
    return c, x, k, sigma


def lagged_state_space(vehicle: Vehicle, speed_mps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A, B, C, D`` of the lagged model, states ``[beta, r, F_1 .. F_N]``, input ``delta_1``,
    outputs ``[beta, r, a_y]`` (module docstring).

    Raises
    ------
    InvalidParameter
        A speed <= 0, or an axle without relaxation length (field ``axles[i].relaxation_length_m``).
    """
    u = require_positive(speed_mps, "speed_mps", "m/s")
    c, x, k, sigma = _axle_arrays(vehicle)
    zero = np.flatnonzero(sigma <= 0.0)
    if zero.size:
        i = int(zero[0])
        raise InvalidParameter(
            f"axles[{i}].relaxation_length_m must be greater than 0 m for the lagged state space", f"axles[{i}].relaxation_length_m", 0.0
        )
    n = c.size
    m, iz = vehicle.mass_kg, vehicle.yaw_inertia_kgm2
    a = np.zeros((2 + n, 2 + n))
    a[0, 1] = -1.0
    a[0, 2:] = 1.0 / (m * u)
    a[1, 2:] = x / iz
    rate = u / sigma
    a[2:, 0] = -rate * c
    a[2:, 1] = -rate * c * x / u
    a[2:, 2:] = -np.diag(rate)
    b = np.zeros((2 + n, 1))
    b[2:, 0] = rate * c * k
    out = np.zeros((3, 2 + n))
    out[0, 0] = 1.0
    out[1, 1] = 1.0
    out[2, 2:] = 1.0 / m
    return a, b, out, np.zeros((3, 1))


def lagged_responses_arrays(
    mass_kg: np.ndarray | float,
    yaw_inertia_kgm2: np.ndarray | float,
    stiffness: np.ndarray,
    x_m: np.ndarray,
    steer_ratio: np.ndarray,
    relaxation_m: np.ndarray,
    speed_mps: np.ndarray | float,
    omega_rad_s: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(beta, r, a_y)`` per rad of steer, complex, shape ``(..., n_omega)``: the closed form of
    the module docstring on arrays (no checks; the callers pass checked vehicles).

    ``omega_rad_s`` has shape ``(n_omega,)`` or ``(..., n_omega)`` (a grid per sample).

    ``stiffness``, ``x_m``, ``steer_ratio``, ``relaxation_m`` have shape ``(..., n_axles)``;
    ``mass_kg``, ``yaw_inertia_kgm2`` and ``speed_mps`` broadcast against ``(...)``.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    u = np.asarray(speed_mps, dtype=float)[..., None]
    m = np.asarray(mass_kg, dtype=float)[..., None]
    iz = np.asarray(yaw_inertia_kgm2, dtype=float)[..., None]
    jw = 1j * w
    c_all, x_all = np.asarray(stiffness, dtype=float), np.asarray(x_m, dtype=float)
    k_all, s_all = np.asarray(steer_ratio, dtype=float), np.asarray(relaxation_m, dtype=float)
    # the complex stiffness moments, one axle at a time (a few axles: cheaper than (..., n, N) arrays)
    s0 = s1 = s2 = k0 = k1 = 0.0
    for i in range(c_all.shape[-1]):
        x_i = x_all[..., i, None]
        cc = c_all[..., i, None] / (1.0 + jw * (s_all[..., i, None] / u))
        cx = cc * x_i
        kc = k_all[..., i, None]
        s0 = s0 + cc
        s1 = s1 + cx
        s2 = s2 + cx * x_i
        k0 = k0 + cc * kc
        k1 = k1 + cx * kc
    a11 = -s0 / (m * u)
    a12 = -s1 / (m * u * u) - 1.0
    a21 = -s1 / iz
    a22 = -s2 / (iz * u)
    b1 = k0 / (m * u)
    b2 = k1 / iz
    det = (jw - a11) * (jw - a22) - a12 * a21
    beta = ((jw - a22) * b1 + a12 * b2) / det
    r = (a21 * b1 + (jw - a11) * b2) / det
    a_y = u * (jw * beta + r)
    return beta, r, a_y


def lagged_responses(vehicle: Vehicle, speed_mps: float, omega_rad_s: object) -> LaggedResponses:
    """The lagged frequency responses of one vehicle (module docstring).

    Raises
    ------
    InvalidParameter
        A speed <= 0, or frequencies that are not 1 to 100,000 finite values >= 0.
    """
    u = require_positive(speed_mps, "speed_mps", "m/s")
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if w.ndim != 1 or not 1 <= w.size <= 100_000 or not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise InvalidParameter("omega_rad_s must be 1 to 100000 finite frequencies of at least 0 rad/s", "omega_rad_s")
    c, x, k, sigma = _axle_arrays(vehicle)
    beta, r, a_y = lagged_responses_arrays(vehicle.mass_kg, vehicle.yaw_inertia_kgm2, c, x, k, sigma, u, w)
    return LaggedResponses(w, beta, r, a_y)


@dataclass(frozen=True, slots=True)
class LaggedStep:
    """A step-steer response of the lagged model (:func:`lagged_step_steer`).

    Attributes
    ----------
    t_s : ndarray
    sideslip_rad, yaw_rate_rad_s, lateral_acceleration_mps2 : ndarray
        ``beta``, ``r`` and ``a_y = sum F_i / m`` at the samples.
    """

    t_s: np.ndarray
    sideslip_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray
    lateral_acceleration_mps2: np.ndarray


def lagged_step_steer(vehicle: Vehicle, speed_mps: float, steer_rad: float, t_s: object) -> LaggedStep:
    """Step steer ``delta_1(t) = steer_rad`` for ``t >= 0`` from straight running, with tyre lag:
    :func:`lagged_state_space` integrated by ``scipy.signal.lsim`` (exact for a constant input on
    an evenly spaced grid: the matrix exponential of the augmented system), state zero at
    ``t = 0``, so every side force starts at zero and builds up over the relaxation length.

    Raises
    ------
    InvalidParameter
        A speed <= 0, an axle without relaxation length (field ``axles[i].relaxation_length_m``),
        a steer angle that is not finite with ``|delta_1| < pi/2`` (field ``steer_rad``), or a time
        grid that is not 2 to 100,000 finite, evenly spaced samples from 0 (field ``t_s``).
    """
    from scipy.signal import lsim

    a, b, c, d = lagged_state_space(vehicle, speed_mps)
    steer = float(steer_rad)
    if not (np.isfinite(steer) and abs(steer) < np.pi / 2):
        raise InvalidParameter(f"steer_rad must be finite with |steer_rad| < pi/2, got {steer:g}", "steer_rad")
    t = np.asarray(t_s, dtype=float)
    if (t.ndim != 1 or not 2 <= t.size <= 100_000 or not np.all(np.isfinite(t)) or t[0] != 0.0
            or not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9, atol=0.0) or t[1] <= 0.0):
        raise InvalidParameter("t_s must be 2 to 100000 finite, evenly spaced, increasing samples from 0 s", "t_s")
    _, y, _ = lsim((a, b, c, d), np.full(t.size, steer), t)
    y = np.atleast_2d(y)
    return LaggedStep(t.copy(), y[:, 0].copy(), y[:, 1].copy(), y[:, 2].copy())
