"""Bodies of ``POST /api/v1/sweeps`` (docs/api.md, Sweeps): many vehicles at many speeds."""

from __future__ import annotations

from typing import Annotated

from pibrick.server.schemas.analysis import PiComparisonOut
from pibrick.server.schemas.base import ApiModel, OutModel
from pibrick.server.schemas.physics import VehicleIn
from pydantic import Field, ValidationInfo, field_validator

__all__ = [
    "MAX_SPEEDS",
    "MAX_SPEED_MPS",
    "MAX_VEHICLES",
    "SweepRequest",
    "SweepResponse",
    "SweepResultOut",
]


#: Most vehicles of one request.
MAX_VEHICLES = 1000


#: Most speeds of one request.
MAX_SPEEDS = 1000


#: Highest speed of a sweep, m/s (as ``/frequency-response``).
MAX_SPEED_MPS = 100.0


_Speed = Annotated[float, Field(gt=0.0, le=MAX_SPEED_MPS)]


class SweepRequest(ApiModel):
    vehicles: list[VehicleIn] = Field(
        min_length=1, max_length=MAX_VEHICLES, description="Vehicle bodies, as the full_size body of /analysis"
    )
    speeds_mps: list[_Speed] = Field(
        min_length=1, max_length=MAX_SPEEDS, description="Forward speeds, m/s, each > 0 up to 100"
    )
    steer_deg: float = Field(ge=-45.0, le=45.0, description="First-axle steer angle, deg (positive = left)")
    scale_models: list[VehicleIn] | None = Field(
        None, min_length=1, max_length=MAX_VEHICLES,
        description="Extension: one scale model per vehicle, in the same order (axle j pairs with axle j; null "
        "stiffnesses and inertia estimated with the LEGO tyre, as scale_model of /analysis): each pair is swept "
        "together, the model at u_s = (u_s/u_f) u_f",
    )

    @field_validator("scale_models")
    @classmethod
    def _one_per_vehicle(cls, v: list[VehicleIn] | None, info: ValidationInfo) -> list[VehicleIn] | None:
        vehicles = info.data.get("vehicles")
        if v is not None and vehicles is not None and len(v) != len(vehicles):
            raise ValueError(f"give one scale model per vehicle: {len(v)} scale models for {len(vehicles)} vehicles")
        return v


class SweepResultOut(OutModel):
    """One vehicle: one value per speed, in the order of ``speeds_mps``; null where the point has no
    steady state (at or above the critical speed)."""

    yaw_rate_rad_s: list[float | None]
    sideslip_rad: list[float | None]
    lateral_acceleration_mps2: list[float | None]
    turning_radius_m: list[float | None] = Field(description="Signed u / r_ss (> 0 left turn); null also when r_ss = 0")
    scale_model_speeds_mps: list[float] | None = Field(
        None, description="With scale_models: the model's speed u_s = (u_s/u_f) u_f at each full-size speed")
    predicted_turning_radius_m: list[float | None] | None = Field(
        None, description="With scale_models: k_l R_s(u_s), the full-size radius the model predicts; null where the "
        "model has no steady state")
    radius_deviation_percent: list[float | None] | None = Field(
        None, description="With scale_models: 100 (k_l R_s / R_f - 1); null where either vehicle has no steady state")
    pi_groups: list[PiComparisonOut] | None = Field(
        None, description="With scale_models: the pair's Pi groups and deviations (one speed ratio per pair: the same "
        "at every speed)")


class SweepResponse(OutModel):
    speeds_mps: list[float]
    results: list[SweepResultOut] = Field(description="One per vehicle, in the order of the request")


