"""One router per resource (FastAPI's full-stack template layout) and the shared dependencies.

``SettingsDep`` and ``StoreDep`` are the ``Annotated`` dependency aliases every router uses; the
store is opened once per app, lazily on first use, and closed in the app's lifespan.
"""

from __future__ import annotations

import threading
from typing import Annotated

from fastapi import Depends, Request

from ..settings import Settings
from ..storage import ConfigurationStore, open_store

__all__ = ["ERROR_RESPONSES", "SettingsDep", "StoreDep", "get_app_settings", "get_store", "is_json_media_type"]

_open_lock = threading.Lock()


def get_app_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_store(request: Request) -> ConfigurationStore:
    """The app's store (opened on first use; thread-safe)."""
    state = request.app.state
    store = getattr(state, "store", None)
    if store is None:
        with _open_lock:
            store = getattr(state, "store", None)
            if store is None:
                settings: Settings = state.settings
                settings.data_dir.mkdir(parents=True, exist_ok=True)
                store = open_store(settings.database_url, settings.data_dir)
                state.store = store
    return store


SettingsDep = Annotated[Settings, Depends(get_app_settings)]
StoreDep = Annotated[ConfigurationStore, Depends(get_store)]


def _err(description: str) -> dict:
    from ..schemas import ErrorResponse

    return {"model": ErrorResponse, "description": description}


#: Error answers shared by the routes (documented in the OpenAPI document).
ERROR_RESPONSES = {
    400: _err("Malformed request (e.g. an If-Match header that is not a revision number)"),
    404: _err("Unknown id or preset"),
    412: _err("Stale revision: detail.current_revision is the stored one"),
    413: _err("Request body larger than the limit (PIBRICK_MAX_BODY_BYTES, default 1048576 bytes)"),
    415: _err("Request body is not application/json"),
    428: _err("If-Match header required"),
}


def is_json_media_type(content_type: str | None) -> bool:
    """``application/json`` or ``application/*+json`` (what FastAPI parses as JSON), parameters and
    case ignored."""
    if not content_type:
        return False
    ctype = content_type.split(";", 1)[0].strip().lower()
    return ctype == "application/json" or (ctype.startswith("application/") and ctype.endswith("+json"))


def errors(*codes: int) -> dict:
    """The :data:`ERROR_RESPONSES` entries for ``codes``."""
    return {c: ERROR_RESPONSES[c] for c in codes}
