"""``POST /api/v1/sweeps``: the route (validated from the body's bytes, small sweeps answered inline, large ones in a worker thread) and its upload limit."""

from __future__ import annotations

import re
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from fastapi.routing import APIRoute
from pibrick.server.api import errors
from pibrick.server.schemas import ErrorResponse
from pibrick.server.schemas.sweeps import SweepRequest, SweepResponse
from pibrick.server.services.sweeps import (
    MAX_POINTS,
    MSGPACK_MEDIA_TYPE,
    TooManyPoints,
    encode_sweep,
    encode_sweep_msgpack,
    sweep_request,
    wants_msgpack,
)
from pibrick.server.settings import Settings
from pydantic import ValidationError

__all__ = [
    "INLINE_POINTS",
    "SWEEPS_PATH",
    "router",
    "upload_patterns",
]


SWEEPS_PATH = "/api/v1/sweeps"


def upload_patterns(settings: Settings) -> list[tuple[re.Pattern[str], tuple[int, frozenset[str], str]]]:
    """The JSON body guard's exception for ``POST /sweeps``: JSON under the larger of the body and
    the upload limit (a 1000-vehicle body can pass the 1 MiB body limit)."""
    if settings.max_upload_bytes >= settings.max_body_bytes:
        limit, name = int(settings.max_upload_bytes), "PIBRICK_MAX_UPLOAD_BYTES"
    else:
        limit, name = int(settings.max_body_bytes), "PIBRICK_MAX_BODY_BYTES"
    return [(re.compile(re.escape(SWEEPS_PATH)), (limit, frozenset({"application/json"}), name))]


#: Sweeps up to this many points are computed on the event loop (a few milliseconds, as the
#: physics endpoints compute inline); larger ones in the thread pool, so that the loop stays free.
INLINE_POINTS = 20_000


def _answer_now(req: SweepRequest, binary: bool) -> Response:
    try:
        sw = sweep_request(req)
    except TooManyPoints as exc:
        raise HTTPException(413, str(exc)) from None
    if binary:
        return Response(encode_sweep_msgpack(sw), media_type=MSGPACK_MEDIA_TYPE, headers={"Vary": "Accept"})
    return Response(encode_sweep(sw), media_type="application/json", headers={"Vary": "Accept"})


async def _answer(req: SweepRequest, request: Request) -> Response:
    binary = wants_msgpack(request.headers.get("accept"))
    if len(req.vehicles) * len(req.speeds_mps) <= INLINE_POINTS:
        return _answer_now(req, binary)
    return await run_in_threadpool(_answer_now, req, binary)


class _SweepRoute(APIRoute):
    """The sweep route: a body is validated from its bytes in one pass
    (``SweepRequest.model_validate_json``, as :class:`~pibrick.server.fastlane.JsonFastLane` does
    for the physics endpoints) instead of ``json.loads`` and a second pass over the Python
    objects; a body that does not validate goes to FastAPI's own handling of the route, so every
    error answer (the 422 ``detail``) is the API's."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        default = super().get_route_handler()

        async def handler(request: Request) -> Response:
            body = await request.body()  # kept by the request: the default handler reads it again
            try:
                req = SweepRequest.model_validate_json(body)
            except ValidationError:
                return await default(request)
            return await _answer(req, request)

        return handler


router = APIRouter(
    prefix="/api/v1",
    tags=["physics"],
    route_class=_SweepRoute,
    responses={
        413: {
            "model": ErrorResponse,
            "description": f"More than {MAX_POINTS} points (vehicles x speeds), or a body over the sweep body "
            "limit (PIBRICK_MAX_UPLOAD_BYTES, default 10485760 bytes)",
        },
        **errors(401, 403, 415, 422),
    },
)


_BINARY_DESCRIPTION = (
    "JSON by default; with `Accept: application/msgpack`: one MessagePack map whose arrays are raw "
    "little-endian float64 bytes (`format` \"pibrick-sweep/1\", `n_vehicles`, `n_speeds`, `dtype` \"<f8\", "
    "`speeds_mps`, and `yaw_rate_rad_s`, `sideslip_rad`, `lateral_acceleration_mps2`, `turning_radius_m` "
    "row-major [vehicle, speed]; NaN where the JSON answer has null)"
)


@router.post(
    "/sweeps",
    response_model=SweepResponse,
    summary="Steady states of many vehicles at many speeds",
    responses={200: {"content": {MSGPACK_MEDIA_TYPE: {"schema": {"type": "string", "format": "binary"}}},
                     "description": _BINARY_DESCRIPTION}},
)
async def sweeps(body: SweepRequest, request: Request) -> Response:
    """The linear single-track steady state (``full_size.steady_state`` of ``/analysis``) of every
    vehicle at every speed, at one first-axle steer angle; null where a point has none. The
    answer is JSON, or binary arrays with ``Accept: application/msgpack``."""
    return await _answer(body, request)


