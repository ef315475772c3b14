"""The one settings object of the server (pydantic-settings, environment variables): no other
module of the server reads the environment.

=========================  ==========================================  ======================
variable                   meaning                                     default
=========================  ==========================================  ======================
``PIBRICK_DATA_DIR``       data folder (SQLite file, caches)           ``./data``
``PIBRICK_DATABASE_URL``   ``sqlite:///path`` or ``postgresql://...``  SQLite in the data dir
``PIBRICK_HOST``           address ``pibrick serve`` binds             ``127.0.0.1``
``PIBRICK_PORT``           HTTP port of the API                        ``8000``
``VISER_PORT``             port of the 3D scene                        ``8080``
``PIBRICK_SCENE``          start the viser 3D scene with the app       false; ``pibrick serve``: true
``PIBRICK_MAX_BODY_BYTES`` largest JSON request body, bytes            1 MiB (1048576)
``PIBRICK_MAX_UPLOAD_BYTES`` largest upload (PDF import, later), bytes 10 MiB
``PIBRICK_AUTH``           ``on``, ``off`` or ``auto`` (on when the    ``auto``
                           server binds beyond loopback)
``PIBRICK_ALLOWED_HOSTS``  Host header names answered, comma-separated loopback names + the bind
                           (``*`` = any)                               host
``PIBRICK_SESSION_HOURS``  lifetime of a browser sign-in, hours        24
``PIBRICK_TOKEN``          bearer token the CLI sends (``--server``)   none
``PIBRICK_TRUSTED_USER_HEADER`` header a trusted proxy sets to the user none (off)
``LDRAWDIR``               LDraw parts library folder (parts/, p/)     none: simplified shapes
``PIBRICK_JOBS``           optimisation jobs: auto, memory or queue    auto (queue on PostgreSQL)
``PIBRICK_QUEUE_HEARTBEAT_S`` seconds between worker heartbeats        5
``PIBRICK_QUEUE_STALLED_S`` heartbeat silence that makes a job stalled 30
``PIBRICK_RENDER_LIMIT``   concurrent PDF renders per process          2 (then 503)
``PIBRICK_RENDER_PROCESSES`` render PDFs in worker processes           true
``PIBRICK_CACHE_MAX_MB``   artefact cache size, MB (0: no eviction)    256
``PIBRICK_TIMEOUT_KEEP_ALIVE_S`` idle keep-alive connection timeout    5
``PIBRICK_TIMEOUT_REQUEST_S`` longest wait for a request's headers/body 15 (then closed / 408)
``PIBRICK_LIMIT_CONCURRENCY`` connections + tasks before 503           500
``PIBRICK_THREADS``        threads of the synchronous routes (DB conns) 40
=========================  ==========================================  ======================
"""

from __future__ import annotations

import ipaddress
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Literal

from pydantic import AliasChoices, BeforeValidator, Field
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["DEFAULT_MAX_BODY_BYTES", "LOOPBACK_NAMES", "Settings", "get_settings", "is_loopback"]

#: The host names of the loopback interface (the default allowed hosts).
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")


def is_loopback(host: str) -> bool:
    """Whether a bind address or host name is the loopback interface only."""
    host = host.strip().strip("[]").lower()
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False

#: Default request-body limit: 1 MiB. A 24-module configuration is about 5 KiB of JSON.
DEFAULT_MAX_BODY_BYTES = 1024 * 1024


class Settings(BaseSettings):
    """Server settings; every field reads the environment variable named in its alias."""

    model_config = SettingsConfigDict(env_prefix="PIBRICK_", extra="ignore", populate_by_name=True, frozen=True)

    data_dir: Path = Field(Path("./data"), description="Data folder (PIBRICK_DATA_DIR)")
    database_url: str | None = Field(
        None, description="Database URL (PIBRICK_DATABASE_URL); None -> SQLite at data_dir/pibrick.sqlite3"
    )
    host: str = Field("127.0.0.1", description="Bind address (PIBRICK_HOST)")
    port: int = Field(8000, ge=0, le=65535, description="API port (PIBRICK_PORT)")
    scene_port: int = Field(
        8080,
        ge=0,
        le=65535,
        validation_alias=AliasChoices("VISER_PORT", "scene_port"),
        description="3D scene port (VISER_PORT)",
    )
    scene_enabled: bool = Field(
        False,
        validation_alias=AliasChoices("PIBRICK_SCENE", "scene_enabled"),
        description=(
            "Start the viser 3D scene in the app's lifespan (PIBRICK_SCENE). Default false, so apps built by "
            "create_app(Settings(...)) in tests start no scene server; `pibrick serve` turns it on unless "
            "PIBRICK_SCENE is set"
        ),
    )
    max_body_bytes: int = Field(DEFAULT_MAX_BODY_BYTES, ge=1024, description="Request body limit (PIBRICK_MAX_BODY_BYTES)")
    max_upload_bytes: int = Field(10 * 1024 * 1024, ge=1024, description="Upload limit (PIBRICK_MAX_UPLOAD_BYTES)")
    report_figure_workers: Annotated[
        int | None, BeforeValidator(lambda v: None if isinstance(v, str) and not v.strip() else v)
    ] = Field(
        None,
        description=(
            "Worker processes that draw the report's figures (PIBRICK_REPORT_FIGURE_WORKERS); 0: none, draw "
            "in-process; unset or empty: 1 when a spawned worker can import the main module safely, else 0"
        ),
    )
    ldraw_dir: Annotated[Path | None, BeforeValidator(lambda v: None if isinstance(v, str) and not v.strip() else v)] = Field(
        None,
        validation_alias=AliasChoices("LDRAWDIR", "ldraw_dir"),
        description=(
            "The LDraw parts library (LDRAWDIR, the variable LDraw tools use): a folder with parts/ and p/; unset "
            "or empty: none, the instruction pictures and the 3D scene use simplified shapes"
        ),
    )
    source_date_epoch: int = Field(
        0,
        validation_alias=AliasChoices("SOURCE_DATE_EPOCH", "source_date_epoch"),
        description=(
            "Timestamp written into the font subsets of every PDF (SOURCE_DATE_EPOCH, the reproducible-builds "
            "convention); fixed so the same document gives the same bytes"
        ),
    )
    auth: Literal["on", "off", "auto"] = Field(
        "auto",
        description=(
            "Bearer-token authentication of the API (PIBRICK_AUTH): on, off, or auto = on when the server binds "
            "beyond loopback (PIBRICK_HOST not 127.0.0.1, ::1 or localhost)"
        ),
    )
    allowed_hosts: str = Field(
        "",
        description=(
            "Host header names the server answers (PIBRICK_ALLOWED_HOSTS, comma-separated, '*.example.com' "
            "wildcards; '*' = any); empty: the loopback names and the bind host"
        ),
    )
    trusted_user_header: str | None = Field(
        None,
        description=(
            "With authentication on: a request header (e.g. X-Remote-User) whose value a trusted reverse proxy "
            "sets to the user it authenticated (PIBRICK_TRUSTED_USER_HEADER); off by default. Only for a server "
            "that nothing but the proxy can reach, and a proxy that removes the header from client requests"
        ),
    )
    token: str | None = Field(
        None, description="Bearer token the CLI sends to a --server with authentication on (PIBRICK_TOKEN)"
    )
    session_hours: float = Field(24.0, gt=0.0, le=24 * 366, description="Lifetime of a browser sign-in (PIBRICK_SESSION_HOURS)")

    @property
    def auth_enabled(self) -> bool:
        """Whether API requests need a token (``auth``; ``auto``: the bind host is not loopback)."""
        return self.auth == "on" or (self.auth == "auto" and not is_loopback(self.host))

    def allowed_host_names(self) -> list[str]:
        """The names TrustedHostMiddleware accepts: the setting, or the loopback names and the bind
        host; IPv6 literals in brackets, as a Host header writes them (``[::1]``)."""
        names = [n.strip() for n in self.allowed_hosts.split(",") if n.strip()]
        if not names:
            names = list(LOOPBACK_NAMES)
            if self.host not in names and self.host not in ("0.0.0.0", "::"):
                names.append(self.host)
        return [f"[{n}]" if ":" in n and not n.startswith("[") else n for n in names]
    jobs: Literal["auto", "memory", "queue"] = Field(
        "auto",
        description=(
            "Where optimisation jobs run (PIBRICK_JOBS): 'queue' on the PostgreSQL task queue (run by `pibrick "
            "worker` processes; any server process answers), 'memory' in the server process that took them, "
            "'auto' the queue with the PostgreSQL store, memory otherwise"
        ),
    )
    queue_heartbeat_s: float = Field(5.0, gt=0, le=300, description="Seconds between worker heartbeats (PIBRICK_QUEUE_HEARTBEAT_S)")
    queue_stalled_s: float = Field(
        30.0, gt=0, le=3600,
        description="A running job whose worker sent no heartbeat for this long is retried or failed (PIBRICK_QUEUE_STALLED_S)",
    )
    render_limit: int = Field(2, ge=1, le=64, description="Concurrent PDF renders per process; more answer 503 (PIBRICK_RENDER_LIMIT)")
    render_processes: bool = Field(
        True, description="Render PDFs in a pool of PIBRICK_RENDER_LIMIT worker processes, not threads (PIBRICK_RENDER_PROCESSES)"
    )
    cache_max_mb: float = Field(
        256.0, ge=0, description="Artefact cache size limit, MB; least recently used evicted first; 0: none (PIBRICK_CACHE_MAX_MB)"
    )
    timeout_keep_alive_s: float = Field(
        5.0, gt=0, le=3600, description="An idle keep-alive connection is closed after this (PIBRICK_TIMEOUT_KEEP_ALIVE_S)"
    )
    timeout_request_s: float = Field(
        15.0, gt=0, le=3600,
        description="Longest wait for a request's headers or the rest of its body; then closed or 408 (PIBRICK_TIMEOUT_REQUEST_S)",
    )
    threads: int = Field(
        40, ge=1, le=1000,
        description=(
            "Worker threads of the synchronous routes per process (PIBRICK_THREADS; anyio's default 40); each "
            "holds one database connection, so servers x threads must fit PostgreSQL's max_connections"
        ),
    )
    limit_concurrency: int = Field(
        500, ge=1, description="Open connections plus running tasks before new ones answer 503 (PIBRICK_LIMIT_CONCURRENCY)"
    )

    @classmethod
    def for_serve(cls, **overrides: object) -> Settings:
        """The settings of ``pibrick serve``: as :class:`Settings`, with the 3D scene on unless
        ``PIBRICK_SCENE`` (or an override) says otherwise."""
        settings = cls(**overrides)
        if "scene_enabled" not in settings.model_fields_set:
            settings = cls(**{**overrides, "scene_enabled": True})
        return settings


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """Settings from the environment, read once per process."""
    return Settings()
