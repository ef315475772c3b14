"""Lifecycle of the 3D scene: a viser server on its own thread, one session per client, store polling.

* :class:`SceneService` starts a :class:`viser.ViserServer` (its own thread and event loop),
  opens a :class:`~pibrick.web.scene.scene.SceneSession` for every client in
  ``on_client_connect`` and drops it on disconnect, and polls the store every
  ``poll_interval_s`` (default 0.1 s: one indexed read per open client, ten per second) so that an edit made through the REST API (the page) or by
  another browser moves the modules in the scene.
* :func:`start_app_scene` is what the FastAPI lifespan calls: the app gives it its store and its
  optimisation job runner (the same lazily made ones the routes use), the settings' host and
  scene port and their LDraw library folder (``LDRAWDIR``, the one the instruction pictures use:
  the scene then draws the parts' real meshes, :mod:`.meshes`); it reports the **real** port (viser silently replaces a busy port by the next free
  one). The scene works through the server's services (:mod:`pibrick.server.services`), never
  through its routes.
* :func:`scene_url` is the address to embed: ``http://HOST:PORT/?websocket=ws://HOST:PORT/?config=ID``.
  The viser client connects to the ``websocket`` parameter; its query ``config=ID`` names the
  configuration the session opens (without it: the most recently updated one).
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any
from urllib.parse import parse_qs, quote, urlsplit

import viser
from pibrick.server.rendering.ldraw_library import LdrawLibrary, library_at
from pibrick.server.services.jobs import JobRunner
from pibrick.server.storage import ConfigurationStore

from .scene import DragOutcome, SceneSession

__all__ = ["SceneService", "scene_url", "start_app_scene"]


def scene_url(host: str, port: int, config_id: str | None = None, revision: int | None = None,
              embed: bool = False) -> str:
    """URL of the scene page, opening ``config_id`` when given (``host`` as the browser reaches it);
    ``revision`` is the one the page shows (the scene opens the newest, never an older one) and
    ``embed`` starts the control panel minimised (the page's iframe). The page builds the same
    URL in ``web/static/scene.js``."""
    if config_id is None:
        return f"http://{host}:{port}/"
    ws = f"ws://{host}:{port}/?config={quote(config_id, safe='')}"
    if revision is not None:
        ws += f"&revision={int(revision)}"
    if embed:
        ws += "&embed=1"
    return f"http://{host}:{port}/?websocket={quote(ws, safe='')}"


class SceneService:
    """The viser scene server of pibrick.

    Parameters
    ----------
    store : callable returning the ConfigurationStore (called on every use; cheap)
    host, port : where to listen (``port=0``: any free port); read :attr:`port` for the real one
    poll_interval_s : how often every session checks the store for a newer revision
    on_change : optional ``(session, DragOutcome)`` callback after every handled drag
    jobs : optional callable returning the app's optimisation job runner
        (:class:`pibrick.server.services.jobs.JobRunner`): sessions then preview the proposed
        ballast of finished jobs (:mod:`.preview`)
    library : optional :class:`~pibrick.server.rendering.ldraw_library.LdrawLibrary`: every
        session draws the parts' real meshes from it (None: the simplified shapes)
    """

    def __init__(
        self,
        store: Callable[[], ConfigurationStore],
        host: str = "127.0.0.1",
        port: int = 8080,
        poll_interval_s: float = 0.1,
        on_change: Callable[[SceneSession, DragOutcome], None] | None = None,
        jobs: Callable[[], JobRunner] | None = None,
        library: LdrawLibrary | None = None,
    ) -> None:
        self._store = store
        self._jobs = jobs
        self.library = library
        self.host = host
        self.requested_port = port
        self.poll_interval_s = poll_interval_s
        self.on_change = on_change
        self.server: viser.ViserServer | None = None
        self.sessions: dict[int, SceneSession] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._poller: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The port the scene really listens on."""
        if self.server is None:
            raise RuntimeError("the scene is not running")
        return self.server.get_port()

    def start(self) -> SceneService:
        server = viser.ViserServer(host=self.host, port=self.requested_port, label="pibrick scene", verbose=False)
        server.scene.set_up_direction("+z")
        server.initial_camera.position = (0.3, 0.26, 0.17)  # three-quarter view from behind the right side
        server.initial_camera.look_at = (0.09, 0.0, 0.0)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self.server = server
        self._stop.clear()
        self._poller = threading.Thread(target=self._poll_loop, name="pibrick-scene-poll", daemon=True)
        self._poller.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._poller is not None:
            self._poller.join(timeout=5)
            self._poller = None
        if self.server is not None:
            self.server.stop()
            self.server = None
        for session in list(self.sessions.values()):
            session.close()
        self.sessions.clear()

    def url(self, config_id: str | None = None, host: str | None = None, revision: int | None = None,
            embed: bool = False) -> str:
        return scene_url(host or self.host, self.port, config_id, revision, embed)

    def wait_for_sessions(self, count: int = 1, timeout: float = 10.0) -> list[SceneSession]:
        """Block until at least ``count`` clients have a session (drawn); return them."""
        deadline = time.monotonic() + timeout
        while len(self.sessions) < count:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{len(self.sessions)} of {count} scene sessions after {timeout:g} s")
            time.sleep(0.01)
        return list(self.sessions.values())

    def session_for(self, config_id: str) -> list[SceneSession]:
        """The open sessions showing ``config_id``."""
        return [s for s in list(self.sessions.values()) if s.config_id == config_id]

    # -- clients ------------------------------------------------------------------------------
    def _requested(self, client: Any) -> dict[str, str]:
        """The query of the client's websocket URL (``config``, ``revision``, ``embed``: see
        :func:`scene_url`), first value of each."""
        try:  # viser keeps the websockets connection per client id; its request has the path
            conn = self.server._websock_server._live_connections[client.client_id]  # type: ignore[union-attr]
            query = urlsplit(conn.request.path).query
        except (AttributeError, KeyError):
            return {}
        return {k: v[0] for k, v in parse_qs(query).items() if v}

    def _connect(self, client: Any) -> None:
        query = self._requested(client)
        try:
            session = SceneSession(
                client, self._store, query.get("config"), on_change=self.on_change, jobs=self._jobs,
                embed=query.get("embed") == "1", library=self.library,
            )
        except Exception:
            traceback.print_exc(file=sys.stderr)
            raise
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: Any) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def _poll_loop(self) -> None:
        ticks = 0
        while not self._stop.wait(self.poll_interval_s):
            ticks += 1
            for session in list(self.sessions.values()):
                try:
                    session.poll()
                    if session.preview is not None:  # proposed ballast of an optimisation job
                        session.preview.refresh()
                    if ticks % 20 == 0:  # the configuration list every 2 s
                        session.refresh_config_list()
                except Exception as exc:  # noqa: BLE001 - a closed client or store must not end the loop
                    print(f"pibrick scene: poll failed: {exc!r}", file=sys.stderr)


def start_app_scene(
    store: Callable[[], ConfigurationStore],
    jobs: Callable[[], JobRunner],
    *,
    host: str,
    port: int,
    ldraw_dir: Any = None,
) -> SceneService:
    """Start the scene of a server: ``store`` and ``jobs`` return the app's store and its
    optimisation job runner (both made on first use); ``ldraw_dir`` the LDraw library folder
    (None, or a folder without ``parts``: the simplified shapes). Print the real port and which
    parts the scene draws."""
    library = None if ldraw_dir is None else library_at(str(ldraw_dir))
    service = SceneService(store, host=host, port=port, jobs=jobs, library=library).start()
    note = f" (port {port} was busy)" if service.port != port else ""
    parts = "simplified part shapes" if library is None else f"real part meshes from {library.root}"
    print(f"pibrick: 3D scene on http://{host}:{service.port}/{note} ({parts})", file=sys.stderr, flush=True)
    return service
