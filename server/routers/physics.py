"""Physics endpoints: analysis, frequency response, Pi groups, similarity scales, steering axle.

Throughput choices (bench/): the analysis, frequency-response, similarity-scale and steering
handlers are ``async def`` and compute inline: each is well under a millisecond of numpy work
on bounded inputs, and on the GIL the thread-pool hop of a ``def`` handler costs more than it
buys. Their answers are built as plain dicts (finite numbers checked by :mod:`..translate`) and
sent as JSON bytes (``msgspec.json``, about twice as fast as ``pydantic_core.to_json`` on the
analysis answer) without a second validation against the response model, which still
documents the shape (the schemathesis test checks it). The Pi-group engine
(exact fractions, up to 100 quantities) stays a ``def`` handler in the thread pool.

``POST /analysis`` is served by :class:`JsonBodyRoute`: a valid JSON body is parsed straight
from the bytes by pydantic-core (``model_validate_json``) and handed to the endpoint, without
FastAPI's ``json.loads`` + dependency solving (about a sixth of the request's server time under
wrk). Anything that does not validate goes through FastAPI's own handler, so errors (422
details, 400s) are exactly FastAPI's; the route's OpenAPI entry is FastAPI's too.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Coroutine
from typing import Any

import msgspec
from fastapi import APIRouter, Request
from fastapi.responses import Response
from fastapi.routing import APIRoute
from pydantic import BaseModel, ValidationError

from .. import schemas as s
from .. import translate as t
from . import errors, is_json_media_type

__all__ = ["JsonBodyRoute", "router"]

router = APIRouter(prefix="/api/v1", tags=["physics"], responses=errors(413, 415))


def _json(data: dict) -> Response:
    return Response(msgspec.json.encode(data), media_type="application/json")


class JsonBodyRoute(APIRoute):
    """An :class:`~fastapi.routing.APIRoute` whose valid JSON body skips FastAPI's body handling.

    For an ``async def`` endpoint whose only parameter is one pydantic-model body (no
    dependencies, path, query, header or cookie parameters): a non-empty body sent as JSON is
    validated from its bytes with the model's ``model_validate_json`` (the same model; the
    fields here are numbers, strings, lists and nested models, for which JSON-mode and
    Python-mode validation agree; tests/server/test_analysis_fast_path.py compares them) and the
    endpoint is awaited with it. A body that does not validate, an empty body or another content
    type is handed to FastAPI's own handler (the body is read once, Starlette keeps it on the
    request), so every error answer is FastAPI's. A route that does not fit is FastAPI's handler
    unchanged.
    """

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        fastapi_handler = super().get_route_handler()
        d = self.dependant
        fits = (
            len(d.body_params) == 1
            and not (d.dependencies or d.path_params or d.query_params or d.header_params or d.cookie_params)
            and d.request_param_name is None
            and d.response_param_name is None
            and d.background_tasks_param_name is None
            and self.dependency_overrides_provider is None
            and isinstance(d.body_params[0].field_info.annotation, type)
            and issubclass(d.body_params[0].field_info.annotation, BaseModel)
            and inspect.iscoroutinefunction(self.endpoint)
        )
        if not fits:
            return fastapi_handler
        model = d.body_params[0].field_info.annotation
        name = d.body_params[0].name
        endpoint = self.endpoint

        async def handler(request: Request) -> Response:
            body = await request.body()
            if body and is_json_media_type(request.headers.get("content-type")):
                try:
                    value = model.model_validate_json(body)
                except ValidationError:
                    return await fastapi_handler(request)
                return await endpoint(**{name: value})
            return await fastapi_handler(request)

        return handler


async def analysis(body: s.AnalysisRequest) -> Response:
    """``scale_model: null`` analyses the LEGO build of the full-size layout at ``length_scale``."""
    return _json(t.analyse_request(body))


router.add_api_route(
    "/analysis", analysis, methods=["POST"], response_model=s.AnalysisResponse,
    summary="Full-size vs. scale-model similarity analysis", route_class_override=JsonBodyRoute,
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
