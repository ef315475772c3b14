"""Tractor-semitrailer combination: kinematic and linear single-track models (docs/physics.md section 6).

A tractor (unit 1, a :class:`~pibrick.core.models.vehicle.Vehicle`) and a semitrailer (unit 2,
:class:`Semitrailer`) joined at a hitch (fifth wheel / kingpin) at station ``s_h`` on the tractor.
The trailer's CoG sits ``d`` behind the hitch, its axle j ``e_j`` behind the hitch, with
cornering stiffness ``C_2,j`` per axle and steer ratio 0 (rigid trailer axles).

Conventions (docs/physics.md section 1, ISO 8855): x forward, y left, yaw rate > 0 turns left, a
positive road-wheel angle steers left. **Articulation angle** ``theta = psi_1 - psi_2`` (tractor
heading minus trailer heading): in a steady left turn the trailer lags, so ``theta > 0`` for left
steer (for the usual geometry ``L_2 > c``). Signed radii are > 0 for a left turn.

Choices written down here (docs/physics.md section 6 leaves them open)
----------------------------------------------------------------------
**Effective trailer axle.** A tandem or tridem trailer has no single point without lateral
slip. In the ``u -> 0`` limit of the linear model the inertia terms vanish and the trailer's
moment balance about the hitch, ``sum_j e_j C_2,j alpha_j = 0`` with
``alpha_j = A - e_j r / u``, makes the axle group act as one axle at

    L_2 = sum_j C_2,j e_j^2 / sum_j C_2,j e_j

behind the hitch. This is the equivalent-wheelbase result of Winkler (1998), Vehicle System
Dynamics 29(3), with the hitch as a front "axle" that cannot slip
(``C_f -> infinity``): for two axles of spread ``s`` about the stiffness-weighted centroid at ``L``,
``L_2 = L + [C_1 C_2 / (C_1 + C_2)^2] s^2 / L`` (``L + s^2 / (4 L)`` for equal axles). One axle:
``L_2 = e_1``.

**Effective tractor.** In the same ``u -> 0`` limit a multi-axle trailer does *not* leave the
hitch force-free: its axles scrub, and the group pushes on the hitch with
``F_h = sum_j F_2,j = -Q kappa`` (``kappa = r/u = 1/R``), ``Q = (T0 T2 - T1^2) / T1`` with
``T_n = sum_j C_2,j e_j^n`` (``Q = 0`` for one axle). The tractor's low-speed force and moment
balance (docs/physics.md section 4 at ``u -> 0`` plus that hitch force at ``h = s_h - s_cg`` behind its CoG) is

    S0 beta + (S1 + Q) kappa = K0 delta_1,    S1 beta + (S2 - h Q) kappa = K1 delta_1

(moments ``S0, S1, S2, K0, K1`` as in :mod:`pibrick.core.models.single_track`), which gives the
tractor's effective wheelbase ``L_1 = delta_1 / kappa = (S0 (S2 - h Q) - S1 (S1 + Q)) / D`` and its
point without lateral velocity (the "effective rear axle") at station
``s_ref = s_cg + beta / kappa = s_cg + (K0 (S2 - h Q) - (S1 + Q) K1) / D``, ``D = S0 K1 - S1 K0``.
With ``Q = 0`` these are the single-track model's ``L_eq`` and, for two axles with ``k_2 = 0``, the wheelbase
and the rear axle. The kinematic model treats the tractor as the equivalent front-steered bicycle
``psi_1' = v tan(delta_1) / L_1`` about that point (Ackermann, docs/physics.md section 3): exact for a
two-axle tractor with a single-axle trailer, and equal to the linear model's low-speed limit to
first order in ``delta_1`` otherwise.

**Hitch offset sign.** ``c = s_ref - s_h`` is the hitch's distance **ahead** of the effective
rear axle: ``c > 0`` for a fifth wheel ahead of the rear axle, ``c < 0`` behind it (then
``R_h^2 = R_1^2 + c^2`` still holds, as the formula depends on ``c^2``; the articulation angle
depends on the sign, see :func:`kinematic_off_tracking`).

Thesis section 2.1.3 (eq. 2-17 to 2-19) writes the kinematic model of an articulated-frame
vehicle (steered by its articulation, after Altafini, Speranzon & Wahlberg 2001). The
tractor-semitrailer model here is the same construction (bicycle model per unit, no lateral slip
at each unit's effective rear axle) with the articulation left free: the trailer axle's no-slip
constraint sets it (:func:`kinematic_rhs`).

Linear single-track model of the combination
--------------------------------------------
States ``x = [beta_1, r_1, theta, theta']`` at constant forward speed ``u`` (small angles; as in
Fancher & Winkler and Luijten 2010, TU/e report). Tractor CoG lateral velocity ``v_1 = u beta_1``,
hitch ``h = s_h - s_cg`` behind the tractor CoG, trailer yaw rate ``r_2 = r_1 - theta'``.
Lateral velocity of the hitch in the trailer frame ``v_1 - h r_1 + u theta``, so the slip angle
of trailer axle j and the axle forces are

    alpha_2,j = beta_1 - (h + e_j) r_1 / u + theta + e_j theta' / u,    F_2,j = -C_2,j alpha_2,j
    F_1,i = C_i (k_i delta_1 - beta_1 - x_i r_1 / u).

Lateral accelerations of the two CoGs: ``a_1 = u (beta_1' + r_1)``,
``a_2 = a_1 - (h + d) r_1' + d theta''``. With the hitch force ``F_h`` (on the tractor, lateral)

    m_1 a_1 = sum F_1,i + F_h,      I_1 r_1' = sum x_i F_1,i - h F_h,
    m_2 a_2 = sum F_2,j - F_h,      I_2 r_2' = sum (d - e_j) F_2,j - d F_h.

Eliminating ``F_h`` leaves (1) total lateral force, (2) tractor yaw with
``F_h = sum F_2,j - m_2 a_2``, (3) trailer yaw about the hitch, (4) ``theta' = theta'``:

    m_1 a_1 + m_2 a_2                 = sum F_1,i + sum F_2,j
    I_1 r_1' - h m_2 a_2              = sum x_i F_1,i - h sum F_2,j
    I_2 (r_1' - theta'') - d m_2 a_2  = -sum e_j F_2,j

which is ``M x' = K x + E delta_1``; ``A = M^-1 K`` and ``B = M^-1 E`` are computed numerically.

The combination of a configuration (static loads with the kingpin load, estimated stiffnesses) is
:func:`pibrick.core.config.full_size.combination_from_configuration`; its Pi groups and
scale-model speed are :mod:`pibrick.core.similarity.combination`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from pibrick.core.errors import (
    GeometryError,
    InvalidParameter,
    require_finite,
    require_positive,
)
from pibrick.core.models.single_track import MAX_TIME_SAMPLES, YawInstability, effective_wheelbase_m
from pibrick.core.models.vehicle import Vehicle
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = [
    "BETA_1",
    "KIN_PSI_1",
    "KIN_THETA",
    "KIN_X",
    "KIN_Y",
    "R_1",
    "THETA",
    "THETA_DOT",
    "Combination",
    "CombinationFrequencyResponse",
    "CombinationModal",
    "CombinationSteadyState",
    "CombinationTimeResponse",
    "CriticalSpeed",
    "KinematicGeometry",
    "KinematicResponse",
    "OffTracking",
    "Semitrailer",
    "continuous_phase_deg",
    "critical_speed",
    "frequency_response",
    "kinematic_geometry",
    "kinematic_off_tracking",
    "kinematic_rhs",
    "mass_matrix_form",
    "modal",
    "simulate_kinematic",
    "state_space",
    "steady_state",
    "step_steer",
]

#: State indices of the linear model ``x = [beta_1, r_1, theta, theta']``.
BETA_1, R_1, THETA, THETA_DOT = 0, 1, 2, 3
#: State indices of the kinematic model ``(x, y, psi_1, theta)``.
KIN_X, KIN_Y, KIN_PSI_1, KIN_THETA = 0, 1, 2, 3

_HALF_PI = 0.5 * math.pi
_MAX_TRAILER_AXLES = 6
#: Points of the log-spaced speed grid of the critical-speed search (from 0.05 m/s).
_CRIT_POINTS = 80
_CRIT_MIN_MPS = 0.05


# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Semitrailer:
    """Semitrailer (unit 2) parameters (docs/physics.md section 6).

    Parameters
    ----------
    name : str
    mass_kg : float
        ``m_2``, kg, > 0.
    yaw_inertia_kgm2 : float
        ``I_2`` about the trailer CoG, kg m^2, > 0.
    cog_offset_m : float
        ``d``: CoG distance behind the hitch (kingpin), m, > 0.
    axle_offsets_m : sequence of float
        ``e_j``: axle distances behind the hitch, m, > 0, strictly increasing, 1 to 6 axles.
    cornering_stiffness_n_per_rad : sequence of float
        ``C_2,j`` per axle (both wheels), N/rad, > 0; one per axle. Trailer axles are rigid
        (steer ratio 0).
    relaxation_length_m : float
        ``sigma_2``: lateral relaxation length of the trailer's tyres, m, 0 to 100 (0: the side
        forces follow the slip at once). Only the lagged model uses it
        (:mod:`pibrick.core.models.articulated_lagged`).
    """

    name: str
    mass_kg: float
    yaw_inertia_kgm2: float
    cog_offset_m: float
    axle_offsets_m: tuple[float, ...]
    cornering_stiffness_n_per_rad: tuple[float, ...]
    relaxation_length_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "mass_kg", require_positive(self.mass_kg, "mass_kg", "kg"))
        object.__setattr__(
            self,
            "yaw_inertia_kgm2",
            require_positive(self.yaw_inertia_kgm2, "yaw_inertia_kgm2", "kg m^2"),
        )
        object.__setattr__(
            self, "cog_offset_m", require_positive(self.cog_offset_m, "cog_offset_m", "m")
        )
        offsets = tuple(
            require_positive(v, f"axle_offsets_m[{i}]", "m")
            for i, v in enumerate(self.axle_offsets_m)
        )
        if not 1 <= len(offsets) <= _MAX_TRAILER_AXLES:
            raise InvalidParameter(
                f"axle_offsets_m must hold 1 to {_MAX_TRAILER_AXLES} axles, got {len(offsets)}",
                "axle_offsets_m",
                _MAX_TRAILER_AXLES,
            )
        for i in range(1, len(offsets)):
            if not offsets[i] > offsets[i - 1]:
                raise InvalidParameter(
                    f"axle_offsets_m[{i}] {offsets[i]:g} m must lie behind axle_offsets_m[{i - 1}] "
                    f"{offsets[i - 1]:g} m (axles are listed front to rear)",
                    f"axle_offsets_m[{i}]",
                    offsets[i - 1],
                )
        cs = tuple(
            require_positive(v, f"cornering_stiffness_n_per_rad[{i}]", "N/rad")
            for i, v in enumerate(self.cornering_stiffness_n_per_rad)
        )
        if len(cs) != len(offsets):
            raise InvalidParameter(
                f"cornering_stiffness_n_per_rad has {len(cs)} values for {len(offsets)} axles",
                "cornering_stiffness_n_per_rad",
                len(offsets),
            )
        object.__setattr__(self, "axle_offsets_m", offsets)
        object.__setattr__(self, "cornering_stiffness_n_per_rad", cs)
        sigma = require_finite(self.relaxation_length_m, "relaxation_length_m")
        if not 0.0 <= sigma <= 100.0:
            raise InvalidParameter(
                f"relaxation_length_m must lie within 0 to 100 m, got {sigma:g} m", "relaxation_length_m", 100.0
            )
        object.__setattr__(self, "relaxation_length_m", sigma)

    @property
    def n_axles(self) -> int:
        return len(self.axle_offsets_m)

    @property
    def effective_wheelbase_m(self) -> float:
        """``L_2 = sum C_j e_j^2 / sum C_j e_j``: hitch to the effective axle (module docstring)."""
        e = np.asarray(self.axle_offsets_m)
        c = np.asarray(self.cornering_stiffness_n_per_rad)
        return float((c * e * e).sum() / (c * e).sum())

    @property
    def scrub_stiffness_nm_per_rad(self) -> float:
        """``Q = (T0 T2 - T1^2) / T1`` with ``T_n = sum C_j e_j^n``: the low-speed lateral force the
        axle group pushes on the hitch per unit path curvature, ``F_h = -Q / R`` (module
        docstring); 0 for one axle, > 0 for a tandem or tridem (Cauchy-Schwarz)."""
        e = np.asarray(self.axle_offsets_m)
        c = np.asarray(self.cornering_stiffness_n_per_rad)
        t0, t1, t2 = c.sum(), (c * e).sum(), (c * e * e).sum()
        return float(max(t0 * t2 - t1 * t1, 0.0) / t1)


@dataclass(frozen=True, slots=True)
class Combination:
    """Tractor-semitrailer combination (docs/physics.md section 6).

    Parameters
    ----------
    tractor : Vehicle
        Unit 1 (its own mass, inertia, CoG and axles; docs/physics.md section 4).
    hitch_station_m : float
        ``s_h``: hitch (fifth wheel) station on the tractor, m rearward from its first axle;
        behind the first axle (> 0), within the axles' range or behind the last axle.
    trailer : Semitrailer
    """

    tractor: Vehicle
    hitch_station_m: float
    trailer: Semitrailer

    def __post_init__(self) -> None:
        if not isinstance(self.tractor, Vehicle):
            raise InvalidParameter("tractor must be a Vehicle", "tractor")
        if not isinstance(self.trailer, Semitrailer):
            raise InvalidParameter("trailer must be a Semitrailer", "trailer")
        s_h = require_finite(self.hitch_station_m, "hitch_station_m")
        if not s_h > 0.0:
            raise InvalidParameter(
                f"hitch_station_m must lie behind the tractor's first axle (greater than 0 m), got {s_h:g} m",
                "hitch_station_m",
                0.0,
            )
        object.__setattr__(self, "hitch_station_m", s_h)

    @property
    def hitch_behind_cog_m(self) -> float:
        """``h = s_h - s_cg``: hitch distance behind the tractor CoG, m (may be negative)."""
        return self.hitch_station_m - self.tractor.cog_station_m


# --------------------------------------------------------------------------------------------
# kinematic model
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class KinematicGeometry:
    """Geometry of the kinematic tractor-semitrailer model (docs/physics.md section 6).

    Attributes
    ----------
    tractor_wheelbase_m : float
        ``L_1`` > 0: effective tractor wheelbase (front axle to the effective rear axle).
    hitch_offset_m : float
        ``c``: hitch distance ahead of the tractor's effective rear axle (< 0 behind it).
    trailer_wheelbase_m : float
        ``L_2`` > 0: hitch to the trailer's effective axle.
    reference_station_m : float
        Station of the tractor's effective rear axle (``s_ref``); informative.
    """

    tractor_wheelbase_m: float
    hitch_offset_m: float
    trailer_wheelbase_m: float
    reference_station_m: float = float("nan")

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "tractor_wheelbase_m",
            require_positive(self.tractor_wheelbase_m, "tractor_wheelbase_m", "m"),
        )
        object.__setattr__(
            self, "hitch_offset_m", require_finite(self.hitch_offset_m, "hitch_offset_m")
        )
        object.__setattr__(
            self,
            "trailer_wheelbase_m",
            require_positive(self.trailer_wheelbase_m, "trailer_wheelbase_m", "m"),
        )


def _low_speed_tractor(comb: Combination) -> tuple[float, float]:
    """``(L_1, s_ref)`` of the tractor in the combination's ``u -> 0`` equilibrium (module docstring)."""
    tractor = comb.tractor
    x = tractor.x_m
    c = tractor.cornering_stiffness
    k = tractor.steer_ratios
    s0, s1, s2 = c.sum(), (x * c).sum(), (x * x * c).sum()
    k0, k1 = (k * c).sum(), (k * x * c).sum()
    dd = s0 * k1 - s1 * k0
    if dd == 0.0:
        effective_wheelbase_m(tractor)  # raises: pure crab steering
    q = comb.trailer.scrub_stiffness_nm_per_rad
    h = comb.hitch_behind_cog_m
    l1 = (s0 * (s2 - h * q) - s1 * (s1 + q)) / dd
    s_ref = tractor.cog_station_m + (k0 * (s2 - h * q) - (s1 + q) * k1) / dd
    return float(l1), float(s_ref)


def kinematic_geometry(combination: Combination) -> KinematicGeometry:
    """``L_1``, ``c`` and ``L_2`` of a combination (module docstring: effective axles).

    Raises
    ------
    InvalidParameter
        The tractor's steer ratios give a non-positive effective wheelbase (field ``tractor.axles``).
    """
    l1, s_ref = _low_speed_tractor(combination)
    if not l1 > 0.0:
        raise InvalidParameter(
            f"tractor.axles: the effective wheelbase {l1:g} m is not positive (the tractor turns against the "
            "first-axle steer at low speed); the kinematic model needs a positive one",
            "tractor.axles",
            0.0,
        )
    return KinematicGeometry(
        l1, s_ref - combination.hitch_station_m, combination.trailer.effective_wheelbase_m, s_ref
    )


def _geometry_params(params: object) -> tuple[float, float, float]:
    if isinstance(params, KinematicGeometry):
        return params.tractor_wheelbase_m, params.hitch_offset_m, params.trailer_wheelbase_m
    if isinstance(params, Mapping):
        g = params.get("geometry")
        if isinstance(g, KinematicGeometry):
            return _geometry_params(g)
        return (
            float(params["tractor_wheelbase_m"]),
            float(params["hitch_offset_m"]),
            float(params["trailer_wheelbase_m"]),
        )
    raise InvalidParameter(
        "params must be a KinematicGeometry or a mapping of its fields", "params"
    )


def kinematic_rhs(t: float, x: Sequence[float], u: Sequence[float], params: object) -> np.ndarray:
    """Right-hand side of the kinematic model, python-control ``updfcn(t, x, u, params)`` style.

    State ``x = (X, Y, psi_1, theta)``: ground position of the tractor's effective rear axle,
    tractor heading, articulation angle ``theta = psi_1 - psi_2``. Input ``u = (v, delta_1)``:
    speed of that point (m/s) and first-axle road-wheel angle (rad). ``params``: a
    :class:`KinematicGeometry` or a mapping with its fields (or ``{"geometry": geometry}``).
    Physics.md section 4 (nonholonomic trailer axle as in thesis section 2.1.3 / Altafini 2001):

        X' = v cos psi_1,   Y' = v sin psi_1,   r_1 = psi_1' = v tan(delta_1) / L_1,
        r_2 = (v sin theta + c r_1 cos theta) / L_2,   theta' = r_1 - r_2.

    (The hitch, ``c`` ahead of the rear axle, moves with ``(v, c r_1)`` in the tractor frame; the
    trailer axle has no lateral velocity in the trailer frame.) Pure; no validation (hot path).
    """
    l1, c, l2 = _geometry_params(params)
    v, delta = float(u[0]), float(u[1])
    psi, theta = float(x[KIN_PSI_1]), float(x[KIN_THETA])
    r1 = v * math.tan(delta) / l1
    r2 = (v * math.sin(theta) + c * r1 * math.cos(theta)) / l2
    return np.array([v * math.cos(psi), v * math.sin(psi), r1, r1 - r2])


def _steer(steer_rad: float, field_name: str = "steer_rad") -> float:
    d = require_finite(steer_rad, field_name)
    if not abs(d) < _HALF_PI:
        raise InvalidParameter(
            f"{field_name} must lie strictly between -90 deg and 90 deg, got {math.degrees(d):g} deg",
            field_name,
            _HALF_PI,
        )
    return d


@dataclass(frozen=True, slots=True)
class OffTracking:
    """Steady low-speed off-tracking (docs/physics.md section 6).

    Attributes
    ----------
    tractor_radius_m : float or None
        ``R_1``: path radius of the tractor's effective rear axle, signed (> 0 left); None straight.
    hitch_radius_m : float or None
        ``R_h``, signed likewise.
    trailer_radius_m : float or None
        ``R_2``: path radius of the trailer's effective axle, signed likewise.
    off_tracking_m : float
        ``|R_1| - |R_2|`` (> 0: the trailer axle runs inside the tractor's rear axle); 0 straight.
    articulation_rad : float
        Steady ``theta = psi_1 - psi_2`` (> 0 in a left turn when ``L_2 > c``).
    """

    tractor_radius_m: float | None
    hitch_radius_m: float | None
    trailer_radius_m: float | None
    off_tracking_m: float
    articulation_rad: float


def kinematic_off_tracking(geometry: KinematicGeometry, steer_rad: float) -> OffTracking:
    """Closed-form steady low-speed off-tracking (docs/physics.md section 6).

    ``R_1 = L_1 / tan|delta_1|``, ``R_h^2 = R_1^2 + c^2``, ``R_2^2 = R_h^2 - L_2^2``,
    off-tracking ``R_1 - R_2``; steady articulation
    ``theta = asin(L_2 / R_h) - atan(c / R_1)`` (the hitch velocity leads the tractor heading by
    ``atan(c/R_1)``, the trailer lags the hitch velocity by ``asin(L_2/R_h)``); it is the steady
    state of :func:`kinematic_rhs` (``L_2/R_1 = sin theta + (c/R_1) cos theta``). Linear in
    ``delta_1``: ``theta ~ (L_2 - c) delta_1 / L_1``. Signs follow ``delta_1``.

    Raises
    ------
    GeometryError
        ``R_h < L_2``: the steer angle is too large for a steady trailer circle (field
        ``steer_rad``, limit the largest angle ``atan(L_1 / sqrt(L_2^2 - c^2))``).
    """
    if not isinstance(geometry, KinematicGeometry):
        raise InvalidParameter("geometry must be a KinematicGeometry", "geometry")
    d = _steer(steer_rad)
    if d == 0.0:
        return OffTracking(None, None, None, 0.0, 0.0)
    l1, c, l2 = geometry.tractor_wheelbase_m, geometry.hitch_offset_m, geometry.trailer_wheelbase_m
    sgn = 1.0 if d > 0 else -1.0
    r1 = l1 / math.tan(abs(d))
    rh2 = r1 * r1 + c * c
    r22 = rh2 - l2 * l2
    if r22 < 0.0:
        lim = math.atan(l1 / math.sqrt(l2 * l2 - c * c))
        raise GeometryError(
            f"steer_rad {d:g} rad ({math.degrees(d):g} deg) is too large: the hitch circle R_h = {math.sqrt(rh2):.3g} m "
            f"is smaller than the trailer wheelbase L_2 = {l2:.3g} m; at most {math.degrees(lim):.4g} deg",
            "steer_rad",
            lim,
        )
    rh = math.sqrt(rh2)
    r2 = math.sqrt(r22)
    theta = math.asin(l2 / rh) - math.atan(c / r1)
    return OffTracking(sgn * r1, sgn * rh, sgn * r2, r1 - r2, sgn * theta)


@dataclass(frozen=True, slots=True)
class KinematicResponse:
    """Time response of the kinematic model; positions in the ground frame (X along the initial
    tractor heading, Y to its left).

    Attributes
    ----------
    t_s, x_m, y_m, heading_rad, articulation_rad : ndarray
        States at the samples (``x_m``, ``y_m``: tractor effective rear axle; ``heading_rad``:
        ``psi_1``; ``articulation_rad``: ``theta``).
    hitch_x_m, hitch_y_m, trailer_x_m, trailer_y_m : ndarray
        Hitch and trailer effective-axle positions.
    """

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    articulation_rad: np.ndarray
    hitch_x_m: np.ndarray
    hitch_y_m: np.ndarray
    trailer_x_m: np.ndarray
    trailer_y_m: np.ndarray


def _time_grid(t_s: object) -> np.ndarray:
    try:
        t = np.asarray(t_s, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter("t_s must be a 1-D array of times in s", "t_s") from None
    if t.ndim != 1 or not 2 <= t.size <= MAX_TIME_SAMPLES:
        raise InvalidParameter(
            f"t_s must be a 1-D array of 2 to {MAX_TIME_SAMPLES} times in s",
            "t_s",
            MAX_TIME_SAMPLES,
        )
    if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0.0):
        raise InvalidParameter("t_s must be finite and strictly increasing", "t_s")
    return t


def simulate_kinematic(
    geometry: KinematicGeometry,
    speed_mps: float,
    steer_rad: float | Callable[[float], float],
    t_s: object,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    *,
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> KinematicResponse:
    """Integrate :func:`kinematic_rhs` with ``scipy.integrate.solve_ivp`` (DOP853).

    Parameters
    ----------
    geometry : KinematicGeometry
    speed_mps : float
        Speed of the tractor's effective rear axle, finite (negative reverses).
    steer_rad : float or callable
        Constant ``delta_1`` or a function ``delta_1(t)``; |delta_1| < 90 deg.
    t_s : array_like
        Output times (the integration starts at ``t_s[0]``).
    initial_state : (X, Y, psi_1, theta)
    """
    if not isinstance(geometry, KinematicGeometry):
        raise InvalidParameter("geometry must be a KinematicGeometry", "geometry")
    v = require_finite(speed_mps, "speed_mps")
    t = _time_grid(t_s)
    x0 = np.asarray(initial_state, dtype=float)
    if x0.shape != (4,) or not np.all(np.isfinite(x0)):
        raise InvalidParameter(
            "initial_state must be 4 finite numbers (X, Y, psi_1, theta)", "initial_state"
        )
    if callable(steer_rad):
        steer_fn = steer_rad
    else:
        d0 = _steer(steer_rad)

        def steer_fn(_t: float) -> float:
            return d0

    def f(tt: float, x: np.ndarray) -> np.ndarray:
        return kinematic_rhs(tt, x, (v, steer_fn(tt)), geometry)

    sol = solve_ivp(f, (t[0], t[-1]), x0, t_eval=t, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:  # pragma: no cover - smooth right-hand side
        raise InvalidParameter(f"t_s: the integration failed ({sol.message})", "t_s")
    xs, ys, psi, th = sol.y
    c, l2 = geometry.hitch_offset_m, geometry.trailer_wheelbase_m
    hx = xs + c * np.cos(psi)
    hy = ys + c * np.sin(psi)
    psi2 = psi - th
    out = [t, xs, ys, psi, th, hx, hy, hx - l2 * np.cos(psi2), hy - l2 * np.sin(psi2)]
    for a in out:
        a.flags.writeable = False
    return KinematicResponse(*out)


# --------------------------------------------------------------------------------------------
# linear single-track model of the combination
# --------------------------------------------------------------------------------------------
def _speed(speed_mps: float) -> float:
    return require_positive(speed_mps, "speed_mps", "m/s")


def _mke(comb: Combination, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    tr, tl = comb.tractor, comb.trailer
    m1, i1 = tr.mass_kg, tr.yaw_inertia_kgm2
    m2, i2 = tl.mass_kg, tl.yaw_inertia_kgm2
    h = comb.hitch_behind_cog_m
    d = tl.cog_offset_m
    x = tr.x_m
    c1 = tr.cornering_stiffness
    k = tr.steer_ratios
    e = np.asarray(tl.axle_offsets_m)
    c2 = np.asarray(tl.cornering_stiffness_n_per_rad)
    # axle forces as rows over the state [beta_1, r_1, theta, theta'] and the input delta_1
    f1 = np.stack([-c1, -c1 * x / u, np.zeros_like(c1), np.zeros_like(c1)], axis=1)  # (n1, 4)
    f1_in = c1 * k
    f2 = -np.stack([c2, -c2 * (h + e) / u, c2, c2 * e / u], axis=1)  # (n2, 4)
    # a_1 = u (beta' + r), a_2 = a_1 - (h + d) r' + d theta'' : rows over x' plus a part in x
    a1_dot = np.array([u, 0.0, 0.0, 0.0])
    a2_dot = np.array([u, -(h + d), 0.0, d])
    acc_x = np.array([0.0, u, 0.0, 0.0])  # the u r_1 term of both accelerations
    r2_dot = np.array([0.0, 1.0, 0.0, -1.0])
    m = np.zeros((4, 4))
    kk = np.zeros((4, 4))
    e_in = np.zeros(4)
    # (1) m1 a1 + m2 a2 = sum F1 + sum F2
    m[0] = m1 * a1_dot + m2 * a2_dot
    kk[0] = f1.sum(axis=0) + f2.sum(axis=0) - (m1 + m2) * acc_x
    e_in[0] = f1_in.sum()
    # (2) I1 r1' - h m2 a2 = sum x_i F1 - h sum F2
    m[1] = i1 * np.array([0.0, 1.0, 0.0, 0.0]) - h * m2 * a2_dot
    kk[1] = x @ f1 - h * f2.sum(axis=0) + h * m2 * acc_x
    e_in[1] = x @ f1_in
    # (3) I2 r2' - d m2 a2 = -sum e_j F2
    m[2] = i2 * r2_dot - d * m2 * a2_dot
    kk[2] = -(e @ f2) + d * m2 * acc_x
    # (4) theta' = theta_dot
    m[3, THETA] = 1.0
    kk[3, THETA_DOT] = 1.0
    return m, kk, e_in


def mass_matrix_form(
    combination: Combination, speed_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M``, ``K`` (4x4) and ``E`` (4,) of ``M x' = K x + E delta_1`` (module docstring).

    States ``x = [beta_1, r_1, theta, theta']``; docs/physics.md section 6.
    """
    return _mke(combination, _speed(speed_mps))


def state_space(combination: Combination, speed_mps: float) -> tuple[np.ndarray, np.ndarray]:
    """``A = M^-1 K`` (4x4) and ``B = M^-1 E`` (4,), computed numerically (docs/physics.md section 6)."""
    m, kk, e = mass_matrix_form(combination, speed_mps)
    sol = np.linalg.solve(m, np.column_stack((kk, e)))
    return sol[:, :4], sol[:, 4]


@dataclass(frozen=True, slots=True)
class CombinationModal:
    """Eigenvalues of ``A`` (docs/physics.md section 6), sorted by real part, largest first.

    ``stable`` is True when every real part is negative (below ``-1e-12`` times the largest
    magnitude); ``damping_ratios`` and ``natural_frequencies_rad_s`` are per eigenvalue
    (``-Re/|lambda|`` and ``|lambda|``).
    """

    eigenvalues: np.ndarray
    natural_frequencies_rad_s: np.ndarray
    damping_ratios: np.ndarray
    stable: bool


def _eig(a: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(a)
    return ev[np.lexsort((-ev.imag, -ev.real))]


def modal(combination: Combination, speed_mps: float) -> CombinationModal:
    """Eigen-analysis of the combination's linear model at speed ``u`` (docs/physics.md section 6)."""
    a, _ = state_space(combination, speed_mps)
    ev = _eig(a)
    mag = np.abs(ev)
    zeta = np.where(mag > 0, -ev.real / np.where(mag > 0, mag, 1.0), 1.0)
    stable = bool(np.all(ev.real < -1e-12 * mag.max()))
    for arr in (ev, mag, zeta):
        arr.flags.writeable = False
    return CombinationModal(ev, mag, zeta, stable)


@dataclass(frozen=True, slots=True)
class CriticalSpeed:
    """Lowest speed at which the combination becomes unstable (docs/physics.md section 6).

    Attributes
    ----------
    speed_mps : float
    mode : str
        ``"divergent"`` (a real eigenvalue crosses zero: static yaw divergence, the jackknife
        tendency of an oversteering tractor) or ``"oscillatory"`` (a complex pair crosses the
        imaginary axis: trailer swing / snaking).
    frequency_rad_s : float
        Imaginary part of the crossing eigenvalue (0 for ``"divergent"``).
    """

    speed_mps: float
    mode: str
    frequency_rad_s: float


def _max_real(comb: Combination, u: float) -> float:
    m, kk, _ = _mke(comb, u)
    return float(np.linalg.eigvals(np.linalg.solve(m, kk)).real.max())


def critical_speed(combination: Combination, max_speed_mps: float = 60.0) -> CriticalSpeed | None:
    """Lowest speed up to ``max_speed_mps`` where the largest eigenvalue real part turns positive.

    Bracketed on a log-spaced grid from 0.05 m/s to ``max_speed_mps`` and refined with
    ``scipy.optimize.brentq`` (docs/physics.md section 6). Returns None when stable over that range.
    """
    umax = require_positive(max_speed_mps, "max_speed_mps", "m/s")
    grid = (
        np.geomspace(_CRIT_MIN_MPS, umax, _CRIT_POINTS)
        if umax > _CRIT_MIN_MPS
        else np.array([umax])
    )
    prev_u = None
    for u in grid:
        val = _max_real(combination, float(u))
        if val > 0.0:
            if prev_u is None:
                uc = float(u)
            else:
                uc = brentq(
                    lambda s: _max_real(combination, s), prev_u, float(u), xtol=1e-10, rtol=1e-12
                )
            a, _ = state_space(combination, uc * (1 + 1e-9))
            ev = _eig(a)
            lead = ev[0]
            mode = "oscillatory" if abs(lead.imag) > 1e-9 * max(1.0, abs(lead)) else "divergent"
            return CriticalSpeed(uc, mode, abs(float(lead.imag)) if mode == "oscillatory" else 0.0)
        prev_u = float(u)
    return None


@dataclass(frozen=True, slots=True)
class CombinationSteadyState:
    """Steady cornering of the combination's linear model (docs/physics.md section 6).

    Attributes
    ----------
    sideslip_rad : float
        ``beta_1`` (tractor CoG).
    yaw_rate_rad_s : float
        ``r_1 = r_2`` (> 0 left).
    articulation_rad : float
        ``theta``.
    tractor_radius_m, hitch_radius_m, trailer_radius_m : float or None
        Path radii (signed, > 0 left; None straight) of the tractor's effective rear axle
        (station ``s_ref``), the hitch and the trailer's effective axle (``L_2`` behind the hitch),
        each ``|V_P| / r`` — exact for a rigid body in steady rotation — with the point's velocity
        from the linear states and the planar geometry at angle ``theta``.
    off_tracking_m : float
        ``|R_1| - |R_2|``.
    """

    sideslip_rad: float
    yaw_rate_rad_s: float
    articulation_rad: float
    tractor_radius_m: float | None
    hitch_radius_m: float | None
    trailer_radius_m: float | None
    off_tracking_m: float


def steady_state(
    combination: Combination, speed_mps: float, steer_rad: float
) -> CombinationSteadyState:
    """``x_ss = -A^-1 B delta_1`` of the combination (docs/physics.md section 6).

    Raises
    ------
    YawInstability
        The combination is unstable at this speed (field ``speed_mps``, limit the critical speed).
    """
    u = _speed(speed_mps)
    d = _steer(steer_rad)
    m, kk, e = _mke(combination, u)
    a = np.linalg.solve(m, kk)
    ev = np.linalg.eigvals(a)
    if not np.all(ev.real < 0.0):
        cs = critical_speed(combination, max(u, 1.0))
        lim = cs.speed_mps if cs else None
        crit = f" {lim:.4g} m/s ({cs.mode})" if cs else ""
        raise YawInstability(
            f"speed_mps {u:g} m/s is at or above the critical speed{crit} of this combination: the linear model is "
            "unstable there and has no steady state",
            "speed_mps",
            lim,
        )
    xs = -np.linalg.solve(kk, e) * d  # K x + E delta = 0
    beta, r, theta = float(xs[BETA_1]), float(xs[R_1]), float(xs[THETA])
    if r == 0.0:
        return CombinationSteadyState(beta, 0.0, theta, None, None, None, 0.0)
    _, geo_ref = _low_speed_tractor(combination)
    tr = combination.tractor
    v1 = u * beta
    x_ref = tr.cog_station_m - geo_ref
    h = combination.hitch_behind_cog_m
    l2 = combination.trailer.effective_wheelbase_m
    v_ref = np.array([u, v1 + x_ref * r])
    v_h = np.array([u, v1 - h * r])
    v_q = v_h + np.array([-r * l2 * math.sin(theta), -r * l2 * math.cos(theta)])
    rad = [float(np.hypot(*vv)) / r for vv in (v_ref, v_h, v_q)]
    return CombinationSteadyState(beta, r, theta, rad[0], rad[1], rad[2], abs(rad[0]) - abs(rad[2]))


@dataclass(frozen=True, slots=True)
class CombinationFrequencyResponse:
    """Frequency responses to ``delta_1`` (docs/physics.md section 6): magnitude per rad and phase in
    degrees (unwrapped along omega, first value in (-180, 180]) of the tractor sideslip
    ``beta_1``, the tractor yaw rate ``r_1``, the trailer yaw rate ``r_2 = r_1 - theta'`` and the
    articulation angle ``theta``."""

    omega_rad_s: np.ndarray
    sideslip_magnitude: np.ndarray
    sideslip_phase_deg: np.ndarray
    tractor_yaw_rate_magnitude: np.ndarray
    tractor_yaw_rate_phase_deg: np.ndarray
    trailer_yaw_rate_magnitude: np.ndarray
    trailer_yaw_rate_phase_deg: np.ndarray
    articulation_magnitude: np.ndarray
    articulation_phase_deg: np.ndarray


def continuous_phase_deg(g: np.ndarray) -> np.ndarray:
    """The phase of complex responses along frequency in degrees: unwrapped, the first value in
    (-180, 180]."""
    ph = np.unwrap(np.angle(g))
    shift = 2.0 * np.pi * np.ceil((ph[0] - np.pi) / (2.0 * np.pi))
    return np.degrees(ph - shift)


def frequency_response(
    combination: Combination, speed_mps: float, omega_rad_s: object
) -> CombinationFrequencyResponse:
    """``(j omega M - K)^-1 E`` on a grid (docs/physics.md section 6), solved per frequency.

    Parameters
    ----------
    omega_rad_s : array_like
        1 to 100,000 strictly increasing finite frequencies >= 0, rad/s.
    """
    u = _speed(speed_mps)
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    if (
        w.ndim != 1
        or not 1 <= w.size <= MAX_TIME_SAMPLES
        or not np.all(np.isfinite(w))
        or w[0] < 0.0
    ):
        raise InvalidParameter(
            f"omega_rad_s must be 1 to {MAX_TIME_SAMPLES} finite frequencies of at least 0 rad/s",
            "omega_rad_s",
        )
    if w.size > 1 and not np.all(np.diff(w) > 0.0):
        raise InvalidParameter("omega_rad_s must be strictly increasing", "omega_rad_s")
    m, kk, e = _mke(combination, u)
    lhs = 1j * w[:, None, None] * m[None] - kk[None]
    try:
        x = np.linalg.solve(lhs, np.broadcast_to(e.astype(complex), (w.size, 4))[..., None])[..., 0]
    except np.linalg.LinAlgError:
        raise InvalidParameter(
            "omega_rad_s hits a pole on the imaginary axis", "omega_rad_s"
        ) from None
    g_beta, g_r1, g_th = x[:, BETA_1], x[:, R_1], x[:, THETA]
    g_r2 = g_r1 - x[:, THETA_DOT]
    out = [w.copy()]
    for g in (g_beta, g_r1, g_r2, g_th):
        out += [np.abs(g), continuous_phase_deg(g)]
    for a in out:
        a.flags.writeable = False
    return CombinationFrequencyResponse(*out)


@dataclass(frozen=True, slots=True)
class CombinationTimeResponse:
    """Step-steer response of the combination (docs/physics.md section 6); states at the samples."""

    t_s: np.ndarray
    steer_rad: np.ndarray
    sideslip_rad: np.ndarray
    tractor_yaw_rate_rad_s: np.ndarray
    articulation_rad: np.ndarray
    articulation_rate_rad_s: np.ndarray
    trailer_yaw_rate_rad_s: np.ndarray


def step_steer(
    combination: Combination, speed_mps: float, steer_rad: float, t_s: object
) -> CombinationTimeResponse:
    """Step steer ``delta_1(t) = steer_rad`` for ``t >= 0`` from straight running.

    Exact discretisation of ``x' = A x + B delta_1`` with the constant input as an extra state
    (``scipy.linalg.expm`` of the augmented 5x5 matrix per distinct step); zero state at ``t = 0``;
    ``t_s`` must start at or after 0 (docs/physics.md section 6).
    """
    u = _speed(speed_mps)
    d = _steer(steer_rad)
    t = _time_grid(t_s)
    if t[0] < 0.0:
        raise InvalidParameter(
            f"t_s must start at or after the steer onset at 0 s, got {t[0]:g} s", "t_s", 0.0
        )
    a, b = state_space(combination, u)
    f = np.zeros((5, 5))
    f[:4, :4] = a
    f[:4, 4] = b
    grid = np.concatenate(([0.0], t)) if t[0] > 0.0 else t
    z = np.zeros((grid.size, 5))
    z[0, 4] = d
    steps = np.diff(grid)
    # one expm per distinct step length (uniform grids cost one)
    key = np.round(steps / steps.mean() * 1e10).astype(np.int64)
    cache: dict[int, np.ndarray] = {}
    with np.errstate(over="ignore", invalid="ignore"):
        for i, (hk, kk) in enumerate(zip(steps, key)):
            phi = cache.get(int(kk))
            if phi is None:
                phi = cache[int(kk)] = scipy.linalg.expm(f * hk)
            z[i + 1] = phi @ z[i]
    if not np.all(np.isfinite(z)):
        raise InvalidParameter(
            "t_s: the response overflows (the combination is unstable at this speed_mps)", "t_s"
        )
    z = z[1:] if t[0] > 0.0 else z
    out = [
        t.copy(),
        np.full(t.size, d),
        z[:, BETA_1],
        z[:, R_1],
        z[:, THETA],
        z[:, THETA_DOT],
        z[:, R_1] - z[:, THETA_DOT],
    ]
    out = [np.ascontiguousarray(v) for v in out]
    for v in out:
        v.flags.writeable = False
    return CombinationTimeResponse(*out)


