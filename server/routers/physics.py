"""Physics endpoints: analysis, frequency response, Pi groups, similarity scales, steering axle.

Throughput choices (bench/): the analysis, frequency-response, similarity-scale and steering
handlers are ``async def`` and compute inline: each is well under a millisecond of numpy work
on bounded inputs, and on the GIL the thread-pool hop of a ``def`` handler costs more than it
buys. Their answers are built as plain dicts (finite numbers checked by :mod:`..translate`) and
sent as JSON bytes (``msgspec.json``, about twice as fast as ``pydantic_core.to_json`` on the
analysis answer) without a second validation against the response model, which still
documents the shape (the schemathesis test checks it). The Pi-group engine
(exact fractions, up to 100 quantities) stays a ``def`` handler in the thread pool.

These five answers are also what :class:`pibrick.server.fastlane.JsonFastLane` sends for a valid
JSON body without going through the router (:func:`fast_lane_routes`, wired in
``create_app``); the routes here answer everything else (errors, chunked bodies) and define the
OpenAPI operations.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import msgspec
from fastapi import APIRouter
from fastapi.responses import Response
from pydantic import BaseModel

from .. import schemas as s
from .. import translate as t
from . import errors

__all__ = ["fast_lane_routes", "router"]

router = APIRouter(prefix="/api/v1", tags=["physics"], responses=errors(413, 415))


def _json(data: dict) -> Response:
    return Response(msgspec.json.encode(data), media_type="application/json")


async def analysis(body: s.AnalysisRequest) -> Response:
    """``scale_model: null`` analyses the LEGO build of the full-size layout at ``length_scale``."""
    return _json(t.analyse_request(body))


router.add_api_route(
    "/analysis", analysis, methods=["POST"], response_model=s.AnalysisResponse,
    summary="Full-size vs. scale-model similarity analysis",
)


@router.post(
    "/frequency-response", response_model=s.FrequencyResponseOut, summary="Yaw-rate and sideslip frequency response"
)
async def frequency_response(body: s.FrequencyResponseRequest) -> Response:
    """Responses to the first axle's steer angle (physics.md section 2)."""
    return _json(t.frequency_response_request(body))


@router.post("/pi-groups", response_model=s.PiGroupsResponse, summary="Buckingham Pi groups (exact exponents)")
def pi_groups(body: s.PiGroupsRequest) -> dict:
    return t.pi_groups_request(body)


@router.post("/similarity-scales", response_model=s.SimilarityScalesResponse, summary="Similarity scale coefficients")
async def similarity_scales(body: s.SimilarityScalesRequest) -> Response:
    return _json(t.similarity_scales_request(body))


@router.post(
    "/steering-axle/angle", response_model=s.SteeringAngleResponse, summary="Wheel angles for an actuator length"
)
async def steering_angle(body: s.SteeringAngleRequest) -> Response:
    return _json(t.steering_angle_request(body))


@router.post(
    "/steering-axle/actuator-length",
    response_model=s.ActuatorLengthResponse,
    summary="Actuator length for an Ackermann angle",
)
async def actuator_length(body: s.ActuatorLengthRequest) -> Response:
    return _json(t.actuator_length_request(body))


def fast_lane_routes() -> dict[str, tuple[type[BaseModel], Callable[[Any], dict]]]:
    """``path -> (body model, translation function)`` of the endpoints above that answer
    ``_json(function(body))``, for :class:`pibrick.server.fastlane.JsonFastLane`."""
    p = router.prefix
    return {
        f"{p}/analysis": (s.AnalysisRequest, t.analyse_request),
        f"{p}/frequency-response": (s.FrequencyResponseRequest, t.frequency_response_request),
        f"{p}/similarity-scales": (s.SimilarityScalesRequest, t.similarity_scales_request),
        f"{p}/steering-axle/angle": (s.SteeringAngleRequest, t.steering_angle_request),
        f"{p}/steering-axle/actuator-length": (s.ActuatorLengthRequest, t.actuator_length_request),
    }
