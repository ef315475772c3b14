"""The FastAPI app factory: ``create_app(settings=None)``, a composition root.

Wiring only: settings, the app's resources (:class:`AppResources`: the store, opened lazily and
closed on shutdown, and the optimisation job runner, made on first use), the 3D scene (given the
store and the runner), the error handlers of :mod:`.errors`, one router per resource
(:mod:`.api`), the artefact routes of the renderer registry, and the request-body guard
:class:`JsonBodyGuard` (size limit and JSON content type) with the physics endpoints'
:class:`~.fastlane.JsonFastLane` inside it; outermost, the browser-facing guards of
:mod:`.middleware` (allowed hosts, security headers, cross-origin refusal, and the token check
when authentication is on), so they cover every route and the fast lane.
"""

from __future__ import annotations

import json
import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles
from pibrick.core import __version__

from .api import (
    artefacts,
    configurations,
    document_security,
    health,
    operation_id,
    optimise,
    pages,
    physics,
    presets,
    preview,
    report,
    runs,
    session,
    sweeps,
)
from .connections import RequestBodyTimeout
from .errors import install_error_handlers
from .fastlane import JsonFastLane, is_json_media_type, replay_body
from .middleware import install_guards, json_reply
from .services.jobs import JobRunner
from .services.queue import make_job_runner, uses_queue
from .services.renders import RenderLimit
from .settings import Settings, get_settings
from .storage import ConfigurationStore, open_store

__all__ = ["AppResources", "JsonBodyGuard", "create_app"]

#: The OpenAPI description of the app.
API_DESCRIPTION = "REST API v1. Errors: 4xx with a JSON `detail` naming the field."

_BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})
#: The header a non-JSON upload must carry (or a bearer token): a plain HTML form cannot send it.
UPLOAD_HEADER = b"x-pibrick-upload"


class JsonBodyGuard:
    """Pure ASGI middleware in front of the app for every HTTP request with a body.

    * A body over ``max_body_bytes`` answers **413** with ``detail`` naming the limit in bytes,
      whether the client sent ``Content-Length`` (rejected before reading) or a chunked body
      (counted while reading, rejected as soon as it passes the limit).
    * A non-empty body on ``POST``/``PUT``/``PATCH`` whose ``Content-Type`` is not
      ``application/json`` (or ``application/*+json``) answers **415**.

    * ``upload_routes`` maps a path to ``(limit_bytes, content_types)``: a ``POST`` to that path
      (only) may send one of those content types (e.g. the PDF import) under its own limit.
    * ``upload_patterns``: ``(compiled regex, (limit_bytes, content_types, setting name))`` for
      paths with an id in them (e.g. ``text/csv`` on ``.../{id}/runs`` under the body limit).

    * A non-JSON body on an upload route (a PDF, a multipart form, a CSV) needs an
      ``X-Pibrick-Upload`` header (any value) or an ``Authorization`` header, else **403**: a
      cross-origin HTML form can send neither, so it cannot make the server import anything.

    A body with a ``Content-Length`` within the limit is passed on unread (HTTP framing makes
    the server read exactly that many bytes); a chunked body (at most the limit) is read once,
    counted and replayed to the app.
    """

    def __init__(
        self,
        app: Any,
        max_body_bytes: int,
        upload_routes: dict[str, tuple[int, frozenset[str]]] | None = None,
        upload_patterns: list[tuple[Any, tuple[int, frozenset[str], str]]] | None = None,
    ) -> None:
        self.app = app
        self.max_body_bytes = int(max_body_bytes)
        self.upload_routes = dict(upload_routes or {})
        self.upload_patterns = list(upload_patterns or ())

    async def _reply(self, send: Any, status: int, detail: str) -> None:
        body = json.dumps({"detail": detail}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")],
            }
        )
        await send({"type": "http.response.body", "body": body})

    @staticmethod
    def _content_type(headers: dict) -> str:
        return headers.get(b"content-type", b"").decode("latin-1").split(";", 1)[0].strip().lower()

    async def _upload_refused(self, send: Any, headers: dict, upload: tuple | None) -> bool:
        """403 for a non-JSON upload without the upload header or a token (see the class docstring)."""
        ctype = self._content_type(headers)
        if not upload or ctype not in upload[1] or is_json_media_type(ctype) or UPLOAD_HEADER in headers \
                or b"authorization" in headers:
            return False  # not an upload this route takes (the 415 below answers other types)
        await json_reply(send, 403, "an upload (a non-JSON body) needs the header X-Pibrick-Upload: 1 or an "
                         "Authorization header; a plain HTML form cannot send either")
        return True

    def _content_type_ok(self, headers: dict, upload: tuple | None) -> bool:
        ctype = self._content_type(headers)
        return bool(upload and ctype in upload[1]) or is_json_media_type(ctype)

    async def _reply_415(self, send: Any, headers: dict, upload: tuple | None) -> None:
        shown = self._content_type(headers) or "none"
        also = f" or {' or '.join(sorted(upload[1]))}" if upload else ""
        await self._reply(send, 415, f"Content-Type {shown!r} is not supported: send the body as application/json{also}")

    def _too_large(self, limit: int, setting: str = "PIBRICK_MAX_BODY_BYTES") -> str:
        return f"request body exceeds the limit of {limit} bytes ({setting})"

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {k.lower(): v for k, v in scope.get("headers", ())}
        method = scope.get("method", "GET")
        upload = self.upload_routes.get(scope.get("path", "")) if method == "POST" else None
        limit, setting = (upload[0], "PIBRICK_MAX_UPLOAD_BYTES") if upload else (self.max_body_bytes, "PIBRICK_MAX_BODY_BYTES")
        if upload is None and method == "POST":
            for pattern, (p_limit, p_types, p_setting) in self.upload_patterns:
                if pattern.fullmatch(scope.get("path", "")):
                    upload, limit, setting = (p_limit, p_types), p_limit, p_setting
                    break
        if await self._upload_refused(send, headers, upload):
            return
        length = headers.get(b"content-length")
        if length is not None:
            text = length.decode("latin-1").strip()
            if not text.isdigit():
                await self._reply(send, 400, "Content-Length must be a non-negative integer")
                return
            if int(text) > limit:
                await self._reply(send, 413, self._too_large(limit, setting))
                return
        if length is not None:
            # a declared length within the limit: the server reads exactly that many bytes as the
            # body (HTTP framing), so only its content type is checked and the body is not read here
            if int(text) and method in _BODY_METHODS and not self._content_type_ok(headers, upload):
                await self._reply_415(send, headers, upload)
                return
            await self.app(scope, receive, send)
            return
        if b"transfer-encoding" not in headers and method not in _BODY_METHODS:
            await self.app(scope, receive, send)
            return
        chunks: list[bytes] = []
        total = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            total += len(chunk)
            if total > limit:
                await self._reply(send, 413, self._too_large(limit, setting))
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        if body and method in _BODY_METHODS and not self._content_type_ok(headers, upload):
            await self._reply_415(send, headers, upload)
            return
        await self.app(scope, replay_body(body, receive), send)


class AppResources:
    """The store and the optimisation job runner of one app, kept on its ``state`` (``store``,
    ``jobs``): the store is opened on first use (thread-safe), the runner made on first use;
    :meth:`close` shuts both down (the lifespan's end)."""

    def __init__(self, state: Any, settings: Settings) -> None:
        self._state = state
        self._settings = settings
        self._lock = threading.Lock()

    def store(self) -> ConfigurationStore:
        """The app's store (opened on first use)."""
        store = self._state.store
        if store is None:
            with self._lock:
                store = self._state.store
                if store is None:
                    self._settings.data_dir.mkdir(parents=True, exist_ok=True)
                    store = open_store(self._settings.database_url, self._settings.data_dir,
                                       cache_max_bytes=int(self._settings.cache_max_mb * 1e6))
                    self._state.store = store
        return store

    def runner(self) -> JobRunner:
        """The app's optimisation job runner (made on first use, no threads until a job runs): the
        PostgreSQL task queue's or the in-process one (``PIBRICK_JOBS``, :mod:`.services.queue`)."""
        runner = self._state.jobs
        if runner is None:
            store = self.store()  # outside the lock (store() takes it too)
            with self._lock:
                runner = self._state.jobs
                if runner is None:
                    runner = make_job_runner(self._settings.jobs, store)
                    self._state.jobs = runner
        return runner

    def existing_runner(self) -> JobRunner | None:
        """The runner if one was made (without one, no job exists either); on the task queue
        always the runner (the job may have been made by another server process)."""
        jobs = self._state.jobs
        if jobs is None and self._settings.jobs != "memory" and uses_queue(self._settings.jobs, self.store()):
            return self.runner()
        return jobs

    def close(self) -> None:
        """Cancel and join the jobs, then close the store."""
        jobs = self._state.jobs
        if jobs is not None:
            jobs.shutdown(wait=True)
            self._state.jobs = None
        store = self._state.store
        if store is not None:
            store.close()
            self._state.store = None


def _start_scene(app: FastAPI, settings: Settings, resources: AppResources) -> None:
    """The viser 3D scene on its own thread and loop, given the app's store and job runner."""
    from pibrick.web.scene.service import start_app_scene

    app.state.scene = start_app_scene(
        resources.store, resources.runner, host=scene_host(settings), port=settings.scene_port,
        ldraw_dir=settings.ldraw_dir,
    )
    app.state.scene_port = app.state.scene.port  # the real port (a busy one is replaced)


def scene_host(settings: Settings) -> str:
    """Where the 3D scene listens: the API's host, but loopback only (127.0.0.1) when
    authentication is on, because viser checks no token: a scene that saves revisions must not be
    reachable from where the API needs one."""
    return "127.0.0.1" if settings.auth_enabled else settings.host


def _scene_origins(scope: Any) -> str:
    """CSP ``frame-src`` of a request: the origin of the scene iframe the page embeds, if a scene runs."""
    from starlette.requests import Request

    request = Request(scope)
    info = pages.scene_info(request)
    if not info["running"]:
        return "'none'"
    return info["url"].rstrip("/")


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the pibrick API app.

    Parameters
    ----------
    settings : Settings, optional
        Default: :func:`pibrick.server.settings.get_settings` (environment variables).
    """
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        import anyio.to_thread

        # the synchronous routes' threads, each with its own database connection (PIBRICK_THREADS)
        anyio.to_thread.current_default_thread_limiter().total_tokens = settings.threads
        if settings.scene_enabled:
            _start_scene(app, settings, resources)
        yield
        scene = getattr(app.state, "scene", None)
        if scene is not None:
            scene.stop()
            app.state.scene = None
        resources.close()  # after the scene (it starts jobs and saves revisions)
        app.state.render_limit.close()

    app = FastAPI(
        title="pibrick",
        version=__version__,
        summary="Configurator and report server for LEGO scale models of heavy trucks",
        description=API_DESCRIPTION,
        docs_url=None,
        redoc_url=None,
        openapi_url="/openapi.json",
        generate_unique_id_function=operation_id,  # operationId = the endpoint's name
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.store = None
    app.state.scene = None
    app.state.scene_port = None
    app.state.jobs = None  # the optimisation job runner, made on first use
    # concurrent PDF renders (503 past it), in worker processes unless PIBRICK_RENDER_PROCESSES=0
    app.state.render_limit = RenderLimit(settings.render_limit, processes=settings.render_processes)
    resources = app.state.resources = AppResources(app.state, settings)
    install_error_handlers(app)
    app.include_router(health.router)
    app.include_router(session.router)  # sign-in of the page: GET|POST|DELETE /api/v1/session
    app.include_router(physics.router)
    app.include_router(presets.router)
    app.include_router(report.router)  # before configurations and artefacts: report.pdf, import
    app.include_router(configurations.router)
    app.include_router(runs.router)  # measured runs and validation
    app.include_router(preview.router)
    app.include_router(optimise.router)
    app.include_router(optimise.jobs_router)
    app.include_router(artefacts.build_router())
    app.include_router(sweeps.router)  # POST /api/v1/sweeps
    app.include_router(pages.router)
    app.openapi = document_security(app)  # type: ignore[method-assign]  # bearer token or session cookie
    app.mount("/static", StaticFiles(packages=[("pibrick.web", "static")]), name="static")
    # the fast lane inside the guard (add_middleware wraps: the last added is outermost)
    app.add_middleware(JsonFastLane, routes=physics.fast_lane_routes())
    app.add_middleware(JsonBodyGuard, max_body_bytes=settings.max_body_bytes, upload_routes=report.upload_routes(settings),
                       upload_patterns=runs.upload_patterns(settings) + sweeps.upload_patterns(settings))
    # the guards: allowed hosts, security headers, cross-origin refusal, tokens (server/middleware.py)
    install_guards(app, settings, resources.store, _scene_origins)
    # outermost: a request body not complete within PIBRICK_TIMEOUT_REQUEST_S answers 408
    app.add_middleware(RequestBodyTimeout, timeout_s=settings.timeout_request_s)
    return app
