"""Vehicle and axle: the immutable parameter sets every vehicle model takes.

Field names follow docs/api.md (``station_m``, ``cornering_stiffness_n_per_rad``, ...).
Conventions (docs/physics.md section 1): stations in metres rearward from the first axle (which sits at
station 0); the models use the signed distance of axle i ahead of the CoG,
``x_i = s_cg - s_i``. Cornering stiffness is per axle (both wheels), N/rad. Steer ratio ``k_i`` is
the road-wheel angle of axle i per unit angle of axle 1 (``k_1 = 1``).

Objects are validated once, on construction; they are frozen afterwards.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pibrick.core.errors import InvalidParameter, require_finite, require_positive

__all__ = ["MIN_AXLE_SPACING_M", "Axle", "G", "RollParameters", "Vehicle"]

#: Standard gravity, m/s^2 (docs/physics.md section 5 uses g = 9.81 m/s^2).
G = 9.81

#: Smallest spacing accepted between two axles of one vehicle, m. Below this the single-track
#: model's axle placement Pi groups are degenerate; module-width checks for the LEGO build are
#: stricter and live in the configuration.
MIN_AXLE_SPACING_M = 1e-3


@dataclass(frozen=True, slots=True)
class Axle:
    """One axle (both wheels together) of the single-track model.

    Parameters
    ----------
    station_m : float
        Station, m rearward from the first axle.
    cornering_stiffness_n_per_rad : float
        Axle cornering stiffness ``C_i`` (both wheels), N/rad, > 0.
    steer_ratio : float
        ``k_i``: road-wheel angle per unit first-axle angle; 0 for a rigid axle.
    relaxation_length_m : float
        Lateral relaxation length ``sigma_i`` of the axle's tyres, m, 0 to 100 (0: the side force
        follows the slip angle at once). Only the lagged frequency responses use it
        (docs/physics.md section 4.10); the steady state does not depend on it.
    """

    station_m: float
    cornering_stiffness_n_per_rad: float
    steer_ratio: float = 0.0
    relaxation_length_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "station_m", require_finite(self.station_m, "station_m"))
        object.__setattr__(
            self,
            "cornering_stiffness_n_per_rad",
            require_positive(self.cornering_stiffness_n_per_rad, "cornering_stiffness_n_per_rad", "N/rad"),
        )
        k = require_finite(self.steer_ratio, "steer_ratio")
        if abs(k) > 10.0:
            raise InvalidParameter(f"steer_ratio must lie within -10 to 10, got {k:g}", "steer_ratio", 10.0)
        object.__setattr__(self, "steer_ratio", k)
        sigma = require_finite(self.relaxation_length_m, "relaxation_length_m")
        if not 0.0 <= sigma <= 100.0:
            raise InvalidParameter(
                f"relaxation_length_m must lie within 0 to 100 m, got {sigma:g} m", "relaxation_length_m", 100.0
            )
        object.__setattr__(self, "relaxation_length_m", sigma)


@dataclass(frozen=True, slots=True)
class RollParameters:
    """Roll parameters of the roll-yaw-lateral model (docs/physics.md section 5).

    Parameters
    ----------
    sprung_mass_kg : float
        ``m_s``, sprung mass, kg (0 < m_s <= m).
    sprung_height_m : float
        ``h_s``, height of the sprung-mass CoG above the roll axis, m (>= 0).
    roll_stiffness_nm_per_rad : float
        ``K_phi``, total roll stiffness, N m/rad (> 0).
    roll_damping_nms_per_rad : float
        ``C_phi``, total roll damping, N m s/rad (>= 0).
    roll_inertia_kgm2 : float
        ``I_xx``, sprung mass about the roll axis, kg m^2 (> 0).
    roll_yaw_product_kgm2 : float
        ``I_xz``, product of inertia, kg m^2.
    """

    sprung_mass_kg: float
    sprung_height_m: float
    roll_stiffness_nm_per_rad: float
    roll_damping_nms_per_rad: float
    roll_inertia_kgm2: float
    roll_yaw_product_kgm2: float = 0.0

    def __post_init__(self) -> None:
        p = "roll."
        object.__setattr__(self, "sprung_mass_kg", require_positive(self.sprung_mass_kg, p + "sprung_mass_kg", "kg"))
        h = require_finite(self.sprung_height_m, p + "sprung_height_m")
        if h < 0:
            raise InvalidParameter(f"{p}sprung_height_m must be at least 0 m, got {h:g} m", p + "sprung_height_m", 0.0)
        object.__setattr__(self, "sprung_height_m", h)
        object.__setattr__(
            self,
            "roll_stiffness_nm_per_rad",
            require_positive(self.roll_stiffness_nm_per_rad, p + "roll_stiffness_nm_per_rad", "N m/rad"),
        )
        c = require_finite(self.roll_damping_nms_per_rad, p + "roll_damping_nms_per_rad")
        if c < 0:
            raise InvalidParameter(
                f"{p}roll_damping_nms_per_rad must be at least 0, got {c:g}", p + "roll_damping_nms_per_rad", 0.0
            )
        object.__setattr__(self, "roll_damping_nms_per_rad", c)
        object.__setattr__(
            self, "roll_inertia_kgm2", require_positive(self.roll_inertia_kgm2, p + "roll_inertia_kgm2", "kg m^2")
        )
        object.__setattr__(
            self, "roll_yaw_product_kgm2", require_finite(self.roll_yaw_product_kgm2, p + "roll_yaw_product_kgm2")
        )


@dataclass(frozen=True, slots=True)
class Vehicle:
    """A rigid single unit for the single-track models (docs/physics.md sections 4 and 5).

    Parameters
    ----------
    name : str
    mass_kg : float
        Total mass ``m``, kg.
    yaw_inertia_kgm2 : float
        ``I_z`` about the CoG, kg m^2.
    cog_station_m : float
        CoG station ``s_cg``, m rearward from the first axle; between the first and last axle.
    axles : sequence of Axle
        At least two, front to rear; the first at station 0 with steer ratio 1.
    roll : RollParameters or None
        Needed only by the roll-yaw-lateral model.
    """

    name: str
    mass_kg: float
    yaw_inertia_kgm2: float
    cog_station_m: float
    axles: tuple[Axle, ...]
    roll: RollParameters | None = None
    _x: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "mass_kg", require_positive(self.mass_kg, "mass_kg", "kg"))
        object.__setattr__(
            self, "yaw_inertia_kgm2", require_positive(self.yaw_inertia_kgm2, "yaw_inertia_kgm2", "kg m^2")
        )
        s_cg = require_finite(self.cog_station_m, "cog_station_m")
        object.__setattr__(self, "cog_station_m", s_cg)
        axles = tuple(self.axles)
        if len(axles) < 2:
            raise InvalidParameter(f"axles: at least 2 axles are needed, got {len(axles)}", "axles", 2)
        for i, a in enumerate(axles):
            if not isinstance(a, Axle):
                raise InvalidParameter(f"axles[{i}] must be an Axle", f"axles[{i}]")
        if axles[0].station_m != 0.0:
            raise InvalidParameter(
                f"axles[0].station_m must be 0 m (stations are measured from the first axle), "
                f"got {axles[0].station_m:g} m",
                "axles[0].station_m",
                0.0,
            )
        if axles[0].steer_ratio != 1.0:
            raise InvalidParameter(
                f"axles[0].steer_ratio must be 1 (steer ratios are relative to the first axle), "
                f"got {axles[0].steer_ratio:g}",
                "axles[0].steer_ratio",
                1.0,
            )
        for i in range(1, len(axles)):
            gap = axles[i].station_m - axles[i - 1].station_m
            if gap < MIN_AXLE_SPACING_M:
                raise InvalidParameter(
                    f"axles[{i}].station_m {axles[i].station_m:g} m must lie at least "
                    f"{MIN_AXLE_SPACING_M * 1000:g} mm behind axles[{i - 1}] at {axles[i - 1].station_m:g} m "
                    f"(axles are listed front to rear)",
                    f"axles[{i}].station_m",
                    axles[i - 1].station_m + MIN_AXLE_SPACING_M,
                )
        last = axles[-1].station_m
        if not (0.0 <= s_cg <= last):
            raise InvalidParameter(
                f"cog_station_m {s_cg:g} m must lie between the first axle (0 m) and the last axle "
                f"({last:g} m)",
                "cog_station_m",
                (0.0, last),
            )
        if self.roll is not None and self.roll.sprung_mass_kg > self.mass_kg:
            raise InvalidParameter(
                f"roll.sprung_mass_kg {self.roll.sprung_mass_kg:g} kg must not exceed mass_kg {self.mass_kg:g} kg",
                "roll.sprung_mass_kg",
                self.mass_kg,
            )
        object.__setattr__(self, "axles", axles)
        x = np.array([s_cg - a.station_m for a in axles], dtype=float)
        x.flags.writeable = False
        object.__setattr__(self, "_x", x)

    # -- derived, read-only -------------------------------------------------------------------
    @property
    def n_axles(self) -> int:
        return len(self.axles)

    @property
    def x_m(self) -> np.ndarray:
        """Signed distances ``x_i = s_cg - s_i`` of each axle ahead of the CoG, m (read-only)."""
        return self._x

    @property
    def stations_m(self) -> np.ndarray:
        return np.array([a.station_m for a in self.axles])

    @property
    def cornering_stiffness(self) -> np.ndarray:
        """``C_i`` per axle, N/rad."""
        return np.array([a.cornering_stiffness_n_per_rad for a in self.axles])

    @property
    def steer_ratios(self) -> np.ndarray:
        """``k_i`` per axle."""
        return np.array([a.steer_ratio for a in self.axles])

    @property
    def reference_length_m(self) -> float:
        """Similarity reference length ``l``: first to last axle (docs/physics.md section 1)."""
        return self.axles[-1].station_m - self.axles[0].station_m

    @classmethod
    def from_arrays(
        cls,
        name: str,
        mass_kg: float,
        yaw_inertia_kgm2: float,
        cog_station_m: float,
        stations_m: Sequence[float],
        cornering_stiffness_n_per_rad: Sequence[float],
        steer_ratios: Sequence[float],
        roll: RollParameters | None = None,
        relaxation_lengths_m: Sequence[float] | None = None,
    ) -> Vehicle:
        """Build a vehicle from parallel per-axle sequences (relaxation lengths 0 when None)."""
        if not (len(stations_m) == len(cornering_stiffness_n_per_rad) == len(steer_ratios)):
            raise InvalidParameter("axles: stations, stiffnesses and steer ratios differ in length", "axles")
        sig = [0.0] * len(stations_m) if relaxation_lengths_m is None else list(relaxation_lengths_m)
        if len(sig) != len(stations_m):
            raise InvalidParameter("axles: stations and relaxation lengths differ in length", "axles")
        axles = tuple(
            Axle(s, c, k, g) for s, c, k, g in zip(stations_m, cornering_stiffness_n_per_rad, steer_ratios, sig)
        )
        return cls(name, mass_kg, yaw_inertia_kgm2, cog_station_m, axles, roll)
