"""Steady states of many vehicles at many speeds in one vectorised pass (docs/physics.md, section 4).

:func:`steady_state_sweep` evaluates :func:`pibrick.core.models.single_track.steady_state` at every
``(vehicle, speed)`` point of a grid at one first-axle steer angle, with numpy arrays of shape
``(n_vehicles, n_speeds)`` and no Python object per point:

* The vehicles are packed once (:func:`pack_vehicles`) into arrays of shape
  ``(n_vehicles, n_axles_max)``; a vehicle with fewer axles is padded with axles of zero
  stiffness, zero steer ratio and ``x_i = 0``, which add exactly ``+0`` to every stiffness
  moment, so any mix of axle counts shares one pass.
* The moments ``S0, S1, S2, K0, K1`` are summed axle by axle in the vehicle's axle order, the
  state-space coefficients and the closed-form ``x_ss = -A^-1 b delta_1`` are formed with the
  same floating-point operations in the same order as ``single_track.steady_state`` (numpy's
  element-wise float64 arithmetic is IEEE like Python's), so each point equals the scalar result
  to the last bit.
* A point has a steady state exactly where ``steady_state`` gives one: ``det A > 0`` (the
  model is stable; ``det A <= 0`` is oversteer at or above the critical speed, where
  ``steady_state`` raises :class:`~pibrick.core.models.single_track.YawInstability`). Elsewhere
  every value is NaN. ``turning_radius_m`` is NaN also where ``r_ss = 0`` (straight ahead: zero
  steer, or a pure crab-steer axle set), where ``steady_state`` gives ``None``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pibrick.core._checks import MAX_POINTS
from pibrick.core.errors import InvalidParameter
from pibrick.core.models.single_track import _steer
from pibrick.core.models.vehicle import MIN_AXLE_SPACING_M, Vehicle

__all__ = [
    "MAX_SWEEP_POINTS",
    "PackedVehicles",
    "SteadyStateSweep",
    "pack_parameters",
    "pack_vehicles",
    "parameter_faults",
    "steady_state_sweep",
    "steady_state_sweep_rows",
]

#: Most points (vehicles x speeds) of one sweep: each result array is then at most 2 MB.
MAX_SWEEP_POINTS = 250_000


@dataclass(frozen=True, slots=True)
class PackedVehicles:
    """Vehicles as arrays for :func:`steady_state_sweep` (read-only).

    Attributes
    ----------
    x_m, cornering_stiffness, steer_ratios : ndarray, shape (n_vehicles, n_axles_max)
        ``x_i = s_cg - s_i``, ``C_i`` and ``k_i`` per axle, front to rear; padded with zeros
        behind a vehicle's last axle.
    mass_kg, yaw_inertia_kgm2 : ndarray, shape (n_vehicles,)
    n_axles : ndarray of int, shape (n_vehicles,)
    """

    x_m: np.ndarray
    cornering_stiffness: np.ndarray
    steer_ratios: np.ndarray
    mass_kg: np.ndarray
    yaw_inertia_kgm2: np.ndarray
    n_axles: np.ndarray

    def __len__(self) -> int:
        return int(self.mass_kg.shape[0])


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def pack_vehicles(vehicles: Sequence[Vehicle]) -> PackedVehicles:
    """Pack validated :class:`Vehicle` objects into :class:`PackedVehicles` (one pass over the
    vehicles and their axles; the vehicles were checked when they were built).

    Raises
    ------
    InvalidParameter
        No vehicles, or an element that is not a :class:`Vehicle` (field ``vehicles[i]``).
    """
    vs = list(vehicles)
    if not vs:
        raise InvalidParameter("vehicles: at least 1 vehicle is needed, got 0", "vehicles", 1)
    for i, v in enumerate(vs):
        if not isinstance(v, Vehicle):
            raise InvalidParameter(f"vehicles[{i}] must be a Vehicle", f"vehicles[{i}]")
    n = len(vs)
    width = max(len(v.axles) for v in vs)
    x = np.zeros((n, width))
    c = np.zeros((n, width))
    k = np.zeros((n, width))
    counts = np.empty(n, dtype=np.int64)
    for i, v in enumerate(vs):
        na = len(v.axles)
        counts[i] = na
        x[i, :na] = v.x_m  # s_cg - s_i, as the vehicle computed it
        c[i, :na] = [a.cornering_stiffness_n_per_rad for a in v.axles]
        k[i, :na] = [a.steer_ratio for a in v.axles]
    m = np.array([v.mass_kg for v in vs], dtype=float)
    iz = np.array([v.yaw_inertia_kgm2 for v in vs], dtype=float)
    return PackedVehicles(*(_readonly(a) for a in (x, c, k, m, iz, counts)))


def _parameter_arrays(
    mass_kg: object, yaw_inertia_kgm2: object, cog_station_m: object, station_m: object,
    cornering_stiffness: object, steer_ratios: object, relaxation_length_m: object, n_axles: object,
) -> tuple[np.ndarray, ...]:
    m, iz, s_cg = (np.asarray(a, dtype=float) for a in (mass_kg, yaw_inertia_kgm2, cog_station_m))
    s, c, k, sigma = (np.asarray(a, dtype=float) for a in (station_m, cornering_stiffness, steer_ratios,
                                                          relaxation_length_m))
    na = np.asarray(n_axles, dtype=np.int64)
    n = m.shape[0] if m.ndim == 1 else -1
    if n < 1 or any(a.shape != (n,) for a in (iz, s_cg, na)) or s.ndim != 2 or s.shape[0] != n \
            or any(a.shape != s.shape for a in (c, k, sigma)):
        raise InvalidParameter(
            "vehicles: the parameter arrays must be (n,) per vehicle and (n, n_axles_max) per axle, n >= 1",
            "vehicles",
        )
    if s.shape[1] < 2 or bool(np.any((na < 2) | (na > s.shape[1]))):
        raise InvalidParameter("n_axles: every vehicle needs 2 to n_axles_max axles", "n_axles", 2)
    return m, iz, s_cg, s, c, k, sigma, na


def parameter_faults(
    mass_kg: object, yaw_inertia_kgm2: object, cog_station_m: object, station_m: object,
    cornering_stiffness: object, steer_ratios: object, relaxation_length_m: object, n_axles: object,
) -> np.ndarray:
    """Which rows of vehicle parameters :class:`Vehicle` would refuse, vectorised (bool, shape
    ``(n,)``; True = refused).

    Row ``i`` describes one vehicle: ``mass_kg[i]``, ``yaw_inertia_kgm2[i]``, ``cog_station_m[i]``,
    and its ``n_axles[i]`` axles in the first columns of the ``(n, n_axles_max)`` arrays
    ``station_m``, ``cornering_stiffness``, ``steer_ratios`` and ``relaxation_length_m`` (the
    columns behind are ignored). The rules are those of :class:`Vehicle` and :class:`Axle`: finite
    positive mass, inertia and stiffnesses, finite stations and ``|k_i| <= 10``, ``0 <= sigma_i
    <= 100``, the first axle at station 0 with steer ratio 1, each axle at least
    :data:`~pibrick.core.models.vehicle.MIN_AXLE_SPACING_M` behind the one before, and the CoG
    between the first and the last axle. A refused row carries no message: build it as a
    :class:`Vehicle` to get the field and the limit.
    """
    m, iz, s_cg, s, c, k, sigma, na = _parameter_arrays(
        mass_kg, yaw_inertia_kgm2, cog_station_m, station_m, cornering_stiffness, steer_ratios,
        relaxation_length_m, n_axles)
    used = np.arange(s.shape[1])[None, :] < na[:, None]
    with np.errstate(invalid="ignore"):
        axle_ok = (np.isfinite(s) & np.isfinite(c) & (c > 0.0) & np.isfinite(k) & (np.abs(k) <= 10.0)
                   & np.isfinite(sigma) & (sigma >= 0.0) & (sigma <= 100.0))
        gap_ok = np.ones_like(used)
        gap_ok[:, 1:] = (s[:, 1:] - s[:, :-1]) >= MIN_AXLE_SPACING_M
        last = s[np.arange(s.shape[0]), na - 1]
        row_ok = (np.isfinite(m) & (m > 0.0) & np.isfinite(iz) & (iz > 0.0) & np.isfinite(s_cg)
                  & (s[:, 0] == 0.0) & (k[:, 0] == 1.0) & (s_cg >= 0.0) & (s_cg <= last))
    return ~(row_ok & np.all(~used | (axle_ok & gap_ok), axis=1))


def pack_parameters(
    mass_kg: object, yaw_inertia_kgm2: object, cog_station_m: object, station_m: object,
    cornering_stiffness: object, steer_ratios: object, relaxation_length_m: object, n_axles: object,
) -> PackedVehicles:
    """:class:`PackedVehicles` straight from parameter arrays (laid out as for
    :func:`parameter_faults`), without a :class:`Vehicle` per row: the same arrays as
    :func:`pack_vehicles` of the Vehicles built from those rows (``x_i = s_cg - s_i`` is the same
    float subtraction), so a sweep of either is the same to the last bit.

    Raises
    ------
    InvalidParameter
        A row that :class:`Vehicle` would refuse (field ``vehicles[i]``, the first such row; build
        that row as a Vehicle for the field and the limit), or arrays of the wrong shapes.
    """
    m, iz, s_cg, s, c, k, _sigma, na = _parameter_arrays(
        mass_kg, yaw_inertia_kgm2, cog_station_m, station_m, cornering_stiffness, steer_ratios,
        relaxation_length_m, n_axles)
    bad = np.flatnonzero(parameter_faults(m, iz, s_cg, s, c, k, _sigma, na))
    if bad.size:
        i = int(bad[0])
        raise InvalidParameter(f"vehicles[{i}] is not a valid vehicle (build it as a Vehicle for the field at fault)",
                               f"vehicles[{i}]")
    used = np.arange(s.shape[1])[None, :] < na[:, None]
    x = np.where(used, s_cg[:, None] - s, 0.0)
    return PackedVehicles(*(_readonly(a) for a in (
        x, np.where(used, c, 0.0), np.where(used, k, 0.0), m.copy(), iz.copy(), na.copy())))


@dataclass(frozen=True, slots=True)
class SteadyStateSweep:
    """Steady states on a ``(vehicle, speed)`` grid (docs/physics.md, section 4); read-only arrays.

    Attributes
    ----------
    speeds_mps : ndarray, shape (n_speeds,)
        (shape ``(n_vehicles, n_speeds)`` from :func:`steady_state_sweep_rows`: one row per vehicle)
    steer_rad : float
        The first-axle road-wheel angle ``delta_1``.
    sideslip_rad, yaw_rate_rad_s, lateral_acceleration_mps2 : ndarray, shape (n_vehicles, n_speeds)
        ``beta_ss``, ``r_ss``, ``a_y = u r_ss``; NaN where the point has no steady state.
    turning_radius_m : ndarray, shape (n_vehicles, n_speeds)
        Signed ``u / r_ss``; NaN where there is no steady state or ``r_ss = 0``.
    stable : ndarray of bool, shape (n_vehicles, n_speeds)
        ``det A > 0``: the point has a steady state.
    """

    speeds_mps: np.ndarray
    steer_rad: float
    sideslip_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray
    lateral_acceleration_mps2: np.ndarray
    turning_radius_m: np.ndarray
    stable: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.yaw_rate_rad_s.shape  # type: ignore[return-value]


def _speeds(speeds_mps: object) -> np.ndarray:
    field = "speeds_mps"
    try:
        u = np.asarray(speeds_mps, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{field} must be a sequence of speeds in m/s", field) from None
    if u.ndim == 0:
        u = u.reshape(1)
    if u.ndim != 1 or not 1 <= u.shape[0] <= MAX_POINTS:
        raise InvalidParameter(f"{field} must be a 1-D array of 1 to {MAX_POINTS} speeds in m/s", field)
    bad = np.flatnonzero(~(np.isfinite(u) & (u > 0.0)))
    if bad.size:
        i = int(bad[0])
        raise InvalidParameter(
            f"{field}[{i}] must be a finite number greater than 0 m/s, got {u[i]:g}", f"{field}[{i}]", 0.0
        )
    return u


def steady_state_sweep(
    vehicles: Sequence[Vehicle] | PackedVehicles, speeds_mps: object, steer_rad: float
) -> SteadyStateSweep:
    """:func:`~pibrick.core.models.single_track.steady_state` of every vehicle at every speed.

    Parameters
    ----------
    vehicles : sequence of Vehicle, or PackedVehicles
        Any mix of axle counts.
    speeds_mps : array_like, shape (n_speeds,)
        Forward speeds ``u``, each finite and > 0 m/s.
    steer_rad : float
        First-axle road-wheel angle ``delta_1``, rad, ``|delta_1| < pi/2``.

    Returns
    -------
    SteadyStateSweep
        Arrays of shape ``(n_vehicles, n_speeds)``, each point equal to the scalar
        ``steady_state`` (NaN where it has none; see the module docstring).

    Raises
    ------
    InvalidParameter
        A bad speed (field ``speeds_mps[i]``), steer angle (``steer_rad``), no vehicles, or more
        than :data:`MAX_SWEEP_POINTS` points (field ``speeds_mps``).
    """
    packed = vehicles if isinstance(vehicles, PackedVehicles) else pack_vehicles(vehicles)
    u1 = _speeds(speeds_mps)
    d = _steer(steer_rad)
    n_points = len(packed) * u1.shape[0]
    if n_points > MAX_SWEEP_POINTS:
        raise InvalidParameter(
            f"speeds_mps: {len(packed)} vehicles x {u1.shape[0]} speeds = {n_points} points, more than the "
            f"{MAX_SWEEP_POINTS} of one sweep",
            "speeds_mps",
            MAX_SWEEP_POINTS,
        )
    return _grid(packed, u1, u1[None, :], d)


def steady_state_sweep_rows(
    vehicles: Sequence[Vehicle] | PackedVehicles, speeds_mps: object, steer_rad: float
) -> SteadyStateSweep:
    """:func:`steady_state_sweep` with one row of speeds per vehicle: ``speeds_mps`` of shape
    ``(n_vehicles, n_speeds)``, row ``i`` the speeds of vehicle ``i`` (a scale model's speeds
    ``u_s = (u_s/u_f) u_f`` of a pair sweep); the result's ``speeds_mps`` has that shape.

    Raises
    ------
    InvalidParameter
        Speeds of another shape, a bad speed (field ``speeds_mps[i][j]``), steer angle, or more
        than :data:`MAX_SWEEP_POINTS` points.
    """
    packed = vehicles if isinstance(vehicles, PackedVehicles) else pack_vehicles(vehicles)
    field = "speeds_mps"
    try:
        u = np.asarray(speeds_mps, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{field} must be an array of speeds in m/s, one row per vehicle", field) from None
    if u.ndim != 2 or u.shape[0] != len(packed) or u.shape[1] < 1:
        raise InvalidParameter(
            f"{field} must have one row of speeds per vehicle: shape ({len(packed)}, n_speeds), got {u.shape}", field)
    if u.size > MAX_SWEEP_POINTS:
        raise InvalidParameter(f"{field}: {u.size} points, more than the {MAX_SWEEP_POINTS} of one sweep", field,
                               MAX_SWEEP_POINTS)
    bad = np.argwhere(~(np.isfinite(u) & (u > 0.0)))
    if bad.size:
        i, j = (int(x) for x in bad[0])
        raise InvalidParameter(f"{field}[{i}][{j}] must be a finite number greater than 0 m/s, got {u[i, j]:g}",
                               f"{field}[{i}][{j}]", 0.0)
    return _grid(packed, u, u, _steer(steer_rad))


def _grid(packed: PackedVehicles, u1: np.ndarray, u: np.ndarray, d: float) -> SteadyStateSweep:
    """The sweep's arithmetic at speeds ``u`` (shape ``(1, n_speeds)`` for speeds common to every
    vehicle, ``(n_vehicles, n_speeds)`` for one row each); ``u1`` is what ``speeds_mps`` reports."""
    # stiffness moments, summed axle by axle in axle order as single_track._moments sums them
    x, c, k = packed.x_m, packed.cornering_stiffness, packed.steer_ratios
    n = len(packed)
    s0 = np.zeros(n)
    s1 = np.zeros(n)
    s2 = np.zeros(n)
    k0 = np.zeros(n)
    k1 = np.zeros(n)
    for j in range(x.shape[1]):
        xj, cj = x[:, j], c[:, j]
        kc = k[:, j] * cj
        s0 += cj
        s1 += xj * cj
        s2 += xj * xj * cj
        k0 += kc
        k1 += xj * kc
    m = packed.mass_kg[:, None]
    iz = packed.yaw_inertia_kgm2[:, None]
    s0, s1, s2, k0, k1 = (v[:, None] for v in (s0, s1, s2, k0, k1))
    # single_track._ab_from_moments and steady_state, operation for operation
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        mu = m * u
        a11 = -s0 / mu
        a12 = -s1 / (mu * u) - 1.0
        a21 = -s1 / iz  # (n, 1)
        a22 = -s2 / (iz * u)
        b1 = k0 / mu
        b2 = k1 / iz  # (n, 1)
        det = a11 * a22 - a12 * a21
        stable = det > 0.0
        beta = -(a22 * b1 - a12 * b2) / det * d
        r = -(-a21 * b1 + a11 * b2) / det * d
        r = np.where(stable, r, np.nan)
        beta = np.where(stable, beta, np.nan)
        ay = u * r
        moving = r != 0.0  # NaN (no steady state) compares unequal: its radius stays NaN
        radius = np.where(moving, u / np.where(moving, r, 1.0), np.nan)
    return SteadyStateSweep(
        speeds_mps=_readonly(u1.copy()),
        steer_rad=float(d),
        sideslip_rad=_readonly(beta),
        yaw_rate_rad_s=_readonly(r),
        lateral_acceleration_mps2=_readonly(ay),
        turning_radius_m=_readonly(radius),
        stable=_readonly(stable),
    )
