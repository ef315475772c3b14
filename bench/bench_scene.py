"""Drag-release latency of the 3D scene, and the page -> scene direction, against ``pibrick serve``.

One real server process (``python -m pibrick.server.cli serve``: API and viser scene, SQLite in a
temporary data folder, both on 127.0.0.1) and one configuration from the 6x2-tag preset. A
websocket client (:class:`pibrick.web.scene.wsclient.SceneWsClient`, the messages a browser sends)
drags the drive axle back and forth between 88 and 104 mm, ``PIBRICK_BENCH_DRAGS`` times (default
50), and measures from sending ``TransformControlsDragEndMessage``:

* **scene**: until the client receives the updated results panel (the GUI markdown handle
  showing the new revision: snapped, checked by the core, saved, analysed, redrawn);
* **drawn**: until the last scene message of the release arrived (the results, the moved node,
  the frame pins that changed; the client then received nothing for 0.15 s);
* **page**: until ``GET /api/v1/configurations/{id}`` (what the page polls) answers the new
  revision, polled every 5 ms by a second client in a thread (the page's own polling interval
  comes on top).

Then the other direction, ``PIBRICK_BENCH_PUTS`` times (default 20): from a ``PUT`` with
``If-Match`` through the API (an edit in the page) until the scene client receives the module's
new position (the scene polls the store every 0.1 s, :class:`~pibrick.web.scene.service.SceneService`; each edit
at a random moment of the poll cycle).
Prints p50/p95/max in ms; target p95 <= 100 ms for the drag release.

With an LDraw library (``LDRAWDIR``, or ``PIBRICK_BENCH_LDRAWDIR``) the same measurements run
side by side for the scene's two ways of drawing the parts: ``shapes`` (the server started
without ``LDRAWDIR``) and ``meshes`` (with it: the parts' real LDraw meshes), alternating
``PIBRICK_BENCH_ROUNDS`` times (default 2; each round a fresh server per mode), the samples of a
mode pooled. Each round also times **open -> drawn**: from the websocket connection until the
last message of the first drawing arrived (the client then received nothing for 0.5 s).
Without a library only ``shapes`` runs.
"""

from __future__ import annotations

import os
import random
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx

__all__ = ["TARGET_P95_MS", "main"]

TARGET_P95_MS = 100.0
_SCENE_LINE = re.compile(r"3D scene on http://[^:]+:(\d+)/")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _pct(values: list[float], q: float) -> float:
    v = sorted(values)
    return v[min(len(v) - 1, max(0, round(q / 100 * (len(v) - 1))))]


def _line(label: str, ms: list[float]) -> str:
    return f"{label:<46} p50 {_pct(ms, 50):7.1f} ms   p95 {_pct(ms, 95):7.1f} ms   max {max(ms):7.1f} ms   (n={len(ms)})"


def _start(data: Path, ldraw_dir: str | None = None) -> tuple[subprocess.Popen, str, int]:
    port = _free_port()
    env = {**os.environ, "PIBRICK_DATA_DIR": str(data), "VISER_PORT": str(_free_port())}
    env.pop("PIBRICK_DATABASE_URL", None)
    env.pop("LDRAWDIR", None)
    if ldraw_dir is not None:
        env["LDRAWDIR"] = ldraw_dir
    env.pop("PIBRICK_SCENE", None)  # `pibrick serve` starts the scene
    log_path = data / "server.log"
    log = open(log_path, "wb")  # noqa: SIM115  (kept open for the process's lifetime)
    proc = subprocess.Popen(
        [sys.executable, "-m", "pibrick.server.cli", "serve", "--port", str(port), "--no-access-log"],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        text = log_path.read_text(errors="replace")
        m = _SCENE_LINE.search(text)
        try:
            if m and httpx.get(url + "/api/v1/health", timeout=1).status_code == 200:
                return proc, url, int(m.group(1))
        except httpx.HTTPError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError("pibrick serve did not start:\n" + text)
        time.sleep(0.1)


class _PagePoller(threading.Thread):
    """The page's view: ``GET`` the configuration every ``interval_s`` on its own connection and
    note when the expected revision first shows."""

    def __init__(self, url: str, cid: str, interval_s: float = 0.005) -> None:
        super().__init__(daemon=True)
        self.url, self.cid, self.interval_s = url, cid, interval_s
        self.expected: int | None = None
        self.seen_at: float | None = None
        self.stop = threading.Event()
        self.seen = threading.Event()

    def expect(self, revision: int) -> None:
        self.seen.clear()
        self.seen_at = None
        self.expected = revision

    def wait(self, timeout: float) -> float:
        if not self.seen.wait(timeout):
            raise TimeoutError(f"the API did not serve revision {self.expected}")
        return self.seen_at  # type: ignore[return-value]

    def run(self) -> None:
        with httpx.Client(base_url=self.url, timeout=10) as http:
            while not self.stop.wait(self.interval_s):
                want = self.expected
                if want is None or self.seen.is_set():
                    continue
                if http.get(f"/api/v1/configurations/{self.cid}").json()["revision"] >= want:
                    self.seen_at = time.perf_counter()
                    self.seen.set()


def _results_of(revision: int):
    return lambda m: f"**Revision {revision}**" in str(m.get("updates", {}).get("_markdown", ""))


def _drawn(ws, quiet_s: float = 0.5, timeout: float = 60.0) -> float:
    """``perf_counter`` time of the last message before the client received nothing for ``quiet_s``."""
    deadline = time.monotonic() + timeout
    n, since = ws.count(), time.monotonic()
    while time.monotonic() - since < quiet_s and time.monotonic() < deadline:
        time.sleep(0.01)
        if ws.count() != n:
            n, since = ws.count(), time.monotonic()
    return ws.messages[-1][0]


def _round(drags: int, puts: int, ldraw_dir: str | None) -> dict[str, list[float]]:
    """One server, one configuration: the open, drag and PUT latencies (ms)."""
    from pibrick.web.scene.wsclient import SceneWsClient

    with tempfile.TemporaryDirectory(prefix="pibrick-bench-scene-") as tmp:
        proc, url, scene_port = _start(Path(tmp), ldraw_dir)
        try:
            with httpx.Client(base_url=url, timeout=10) as http:
                created = http.post("/api/v1/configurations", json={"preset": "6x2-tag"}).json()
                cid, rev = created["id"], created["revision"]
                t_open = time.perf_counter()
                with SceneWsClient(scene_port, cid) as ws:
                    ws.wait_for(_results_of(rev), timeout=60)
                    open_ms = [(_drawn(ws) - t_open) * 1000]
                    owner = ws.owner_of("/chassis/drive")
                    page = _PagePoller(url, cid)
                    page.start()
                    scene_ms: list[float] = []
                    page_ms: list[float] = []
                    drawn_ms: list[float] = []
                    for i in range(drags + 3):  # 3 warm-up drags
                        x = 0.088 if i % 2 == 0 else 0.104
                        n = ws.count()
                        page.expect(rev + 1)
                        t_end = ws.drag("/chassis/drive", [x], owner)
                        t_scene, _ = ws.wait_for(_results_of(rev + 1), start=n, timeout=10)
                        t_page = page.wait(timeout=10)
                        t_drawn = _drawn(ws, quiet_s=0.15)
                        rev += 1
                        if i >= 3:
                            scene_ms.append((t_scene - t_end) * 1000)
                            page_ms.append((t_page - t_end) * 1000)
                            drawn_ms.append((t_drawn - t_end) * 1000)
                    page.stop.set()
                    put_ms: list[float] = []
                    rng = random.Random(6)
                    for i in range(puts):
                        doc = http.get(f"/api/v1/configurations/{cid}").json()
                        mm = 96.0 if i % 2 == 0 else 112.0
                        for m in doc["modules"]:
                            if m["id"] == "drive":
                                m["station_m"] = mm / 1000 * 25.0
                        time.sleep(rng.uniform(0.0, 0.3))  # an edit at a random moment of the scene's poll cycle
                        n = ws.count()
                        t0 = time.perf_counter()
                        r = http.put(f"/api/v1/configurations/{cid}", json=doc, headers={"If-Match": str(doc["revision"])})
                        r.raise_for_status()
                        t_pos, _ = ws.wait_for(
                            lambda m, mm=mm: m.get("type") == "SetPositionMessage"
                            and m.get("name") == "/chassis/drive"
                            and abs(m["position"][0] - mm / 1000) < 1e-9,
                            start=n,
                            timeout=10,
                        )
                        put_ms.append((t_pos - t0) * 1000)
                        rev = r.json()["revision"]
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
    return {"open": open_ms, "scene": scene_ms, "drawn": drawn_ms, "page": page_ms, "put": put_ms}


def main(drags: int | None = None, puts: int | None = None, ldraw_dir: str | None = None) -> dict[str, float]:
    drags = drags or int(os.environ.get("PIBRICK_BENCH_DRAGS", "50"))
    puts = puts or int(os.environ.get("PIBRICK_BENCH_PUTS", "20"))
    rounds = int(os.environ.get("PIBRICK_BENCH_ROUNDS", "2"))
    ldraw_dir = ldraw_dir or os.environ.get("PIBRICK_BENCH_LDRAWDIR") or os.environ.get("LDRAWDIR") or None
    if ldraw_dir is not None and not (Path(ldraw_dir) / "parts").is_dir():
        raise SystemExit(f"LDRAWDIR {ldraw_dir} has no parts folder")
    modes = {"shapes": None} if ldraw_dir is None else {"shapes": None, "meshes": ldraw_dir}
    pooled: dict[str, dict[str, list[float]]] = {m: {"open": [], "scene": [], "drawn": [], "page": [], "put": []} for m in modes}
    for _ in range(rounds if ldraw_dir is not None else 1):  # alternating: shapes, meshes, shapes, ...
        for mode, lib in modes.items():
            for key, ms in _round(drags, puts, lib).items():
                pooled[mode][key] += ms
    out: dict[str, float] = {}
    for mode, ms in pooled.items():
        print(f"-- {mode}" + ("" if modes[mode] is None else f" (LDRAWDIR={modes[mode]})"))
        print(_line("open -> scene drawn", ms["open"]))
        print(_line("drag release -> scene results updated", ms["scene"]))
        print(_line("drag release -> scene redrawn (last message)", ms["drawn"]))
        print(_line("drag release -> API serves new revision", ms["page"]))
        print(_line("API PUT (page edit) -> module moved in scene", ms["put"]))
        p95 = max(_pct(ms["scene"], 95), _pct(ms["page"], 95))
        verdict = "meets" if p95 <= TARGET_P95_MS else "misses"
        print(f"{mode}: drag release p95 {p95:.1f} ms {verdict} the target of {TARGET_P95_MS:.0f} ms")
        prefix = "" if mode == "shapes" else "meshes_"
        for key in ("scene", "drawn", "page", "put"):
            out[f"{prefix}{key}_p50_ms"] = _pct(ms[key], 50)
            out[f"{prefix}{key}_p95_ms"] = _pct(ms[key], 95)
        out[f"{prefix}open_ms"] = _pct(ms["open"], 50)
    if "meshes" in pooled:
        ratio = _pct(pooled["meshes"]["scene"], 95) / _pct(pooled["shapes"]["scene"], 95)
        print(f"drag release -> scene results p95, meshes / shapes: {ratio:.2f}")
    return out


if __name__ == "__main__":
    main()
