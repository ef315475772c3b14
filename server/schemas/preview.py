"""The answers of the configurator's own routes (docs/api.md, section 7): the analysis of an
unsaved configuration and the cheap revision poll.

Response models only: they document the shape and are declared in the OpenAPI document; the
routes answer the services' dicts as they are.
"""

from __future__ import annotations

from pydantic import Field

from .analysis import AnalysisResponse
from .base import OutModel

__all__ = [
    "FeasibilityOut",
    "ModuleStationOut",
    "PreviewAnalysisOut",
    "PreviewCurveOut",
    "PreviewFrequencyResponseOut",
    "RadiusVsSpeedOut",
    "RevisionStateOut",
]


class FeasibilityOut(OutModel):
    level: str = Field(description="'ok', 'warning' or 'error'")
    code: str = Field(description="e.g. drive_speed, steer_angle, ports, ev3_brick, cog_placement")
    message: str
    value: float | None
    limit: float | None


class ModuleStationOut(OutModel):
    id: str
    kind: str
    station_mm: float = Field(description="The snapped LEGO station")
    full_station_m: float


class PreviewCurveOut(OutModel):
    magnitude: list[float | None]
    phase_deg: list[float | None]


class PreviewFrequencyResponseOut(OutModel):
    frequencies_rad_s: list[float | None] = Field(description="Full-size frequencies (80 points, 0.05 to 20 rad/s)")
    full_size: PreviewCurveOut
    scale_model: PreviewCurveOut = Field(description="At omega_f / k_f, written back in full-size terms")


class RadiusVsSpeedOut(OutModel):
    speeds_mps: list[float | None]
    steer_deg: float
    test_speed_mps: float
    full_size_m: list[float | None] = Field(description="Steady-state radius; null where the linear model is unstable")
    predicted_from_scale_model_m: list[float | None] = Field(description="k_l R_s(u_f / k_v)")
    yaw_gain_full_size_per_s: list[float | None] = Field(
        description="Steady-state yaw-rate gain r_ss / delta_1 of the full-size truck, 1/s; null where unstable")
    yaw_gain_predicted_from_scale_model_per_s: list[float | None] = Field(
        description="k_r r_ss,s(u_f / k_v) / delta_1: the scale model's gain in full-size terms, 1/s")


class PreviewAnalysisOut(AnalysisResponse):
    """The ``analysis`` artefact's answer plus the build details and curves the page draws."""

    length_scale: float
    length_scale_source: str = Field(description="'configuration' or 'default'")
    feasibility: list[FeasibilityOut]
    modules: list[ModuleStationOut]
    frequency_response: PreviewFrequencyResponseOut
    radius_vs_speed: RadiusVsSpeedOut


class RevisionStateOut(OutModel):
    """The current revision number and content hash of a stored configuration."""

    id: str
    revision: int
    content_hash: str
    updated_at: str
