"""``POST /api/v1/sweeps`` through HTTP against the in-process vectorised steady state.

The 100 three-axle trucks of ``bench_sweep`` x 100 speeds (3 to 30 m/s) at 1 deg of steer =
10,000 points, measured in the same run:

1. **HTTP**: one request to a real ``pibrick serve`` process on 127.0.0.1 (a random free port,
   a temporary data folder) over a kept-alive connection of the standard library's
   ``http.client``: from the request being sent (the body encoded beforehand) to the answer's
   last byte received; median of ``repeats``. Twice: the binary answer (``Accept:
   application/msgpack``: raw float64 arrays; the headline figure) and the JSON answer beside it.
   The same exchanges through httpx (the client's HTTP library) are timed beside them.
2. **In process**: :func:`pibrick.core.models.sweep.steady_state_sweep` of the same core
   vehicles at the same speeds (packing the vehicles included); median of ``repeats``.
3. **The service in process**: the server's own work on the request body's bytes (validation,
   ``services.physics.vehicle_to_core`` of each body, the vectorised pass, the msgspec answer) without
   HTTP, timed beside: what of the HTTP time is JSON work and what is transport.
4. **Client decode**: :func:`pibrick.client.client.decode_sweep` of the answer's bytes into
   numpy arrays (msgspec, nulls to NaN), timed beside, and the whole ``Client.sweep`` call
   (encode the body, httpx, decode).

Evaluations per second of 1 and 2 and their ratio (target: HTTP >= 0.1 of in process); both
answers must equal the in-process values to 1e-12 relative (NaN exactly where they are NaN).
The machine's two cores are shared by the server, the benchmark and whatever else runs: on a
loaded machine the medians move by a factor of two between runs.
"""

from __future__ import annotations

import http.client
import math
import statistics
import tempfile
import time
from pathlib import Path

import httpx
import msgspec
import numpy as np
from pibrick.client import Client
from pibrick.client.client import decode_sweep, decode_sweep_msgpack
from pibrick.core.models.sweep import steady_state_sweep
from pibrick.server.devserver import ServerProcess
from pibrick.server.schemas.sweeps import SweepRequest
from pibrick.server.services.sweeps import encode_sweep, encode_sweep_msgpack, sweep_request

from .bench_sweep import _configurations

__all__ = ["TARGET_RATIO", "main"]

TARGET_RATIO = 0.1
N_SPEED = 100
STEER_DEG = 1.0
_FIELDS = ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m")


def _body(v) -> dict:
    return {
        "name": v.name,
        "mass_kg": v.mass_kg,
        "yaw_inertia_kgm2": v.yaw_inertia_kgm2,
        "cog_station_m": v.cog_station_m,
        "axles": [
            {"station_m": a.station_m, "cornering_stiffness_n_per_rad": a.cornering_stiffness_n_per_rad,
             "steer_ratio": a.steer_ratio}
            for a in v.axles
        ],
    }


def _median_s(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _max_rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    if not np.array_equal(np.isnan(a), np.isnan(b)):
        return math.inf
    ok = ~np.isnan(a)
    scale = np.maximum(np.abs(a[ok]), np.abs(b[ok]))
    diff = np.abs(a[ok] - b[ok])
    return float(np.max(np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), 0.0), initial=0.0))


def main(repeats: int = 30) -> dict[str, float]:
    vehicles = _configurations()
    speeds = np.linspace(3.0, 30.0, N_SPEED)
    steer_rad = math.radians(STEER_DEG)  # as the server converts steer_deg
    n_eval = len(vehicles) * N_SPEED
    bodies = [_body(v) for v in vehicles]
    payload = msgspec.json.encode({"vehicles": bodies, "speeds_mps": speeds.tolist(), "steer_deg": STEER_DEG})

    steady_state_sweep(vehicles, speeds, steer_rad)  # warm-up
    t_local = _median_s(lambda: steady_state_sweep(vehicles, speeds, steer_rad), repeats)
    local = steady_state_sweep(vehicles, speeds, steer_rad)
    t_service = {
        "msgpack": _median_s(lambda: encode_sweep_msgpack(sweep_request(SweepRequest.model_validate_json(payload))),
                             repeats),
        "json": _median_s(lambda: encode_sweep(sweep_request(SweepRequest.model_validate_json(payload))), repeats),
    }
    accept = {"msgpack": "application/msgpack", "json": "application/json"}
    t_http: dict[str, float] = {}
    t_httpx: dict[str, float] = {}
    answers: dict[str, bytes] = {}

    with tempfile.TemporaryDirectory(prefix="pibrick-bench-sweeps-") as tmp:
        srv = ServerProcess(Path(tmp) / "data", env={"PIBRICK_SCENE": "0"},
                            args=("--no-access-log", "--log-level", "warning"), timeout_s=60).start()
        try:
            conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=60)
            for kind, media in accept.items():
                headers = {"Content-Type": "application/json", "Accept": media}

                def request(headers=headers, kind=kind, media=media) -> None:
                    conn.request("POST", "/api/v1/sweeps", body=payload, headers=headers)
                    r = conn.getresponse()
                    answers[kind] = r.read()  # in full
                    if r.status != 200 or r.getheader("content-type") != media:
                        raise RuntimeError(f"POST /api/v1/sweeps -> {r.status} {r.getheader('content-type')}: "
                                           f"{answers[kind][:300]!r}")

                for _ in range(3):  # warm-up (connection, first-call imports)
                    request()
                t_http[kind] = _median_s(request, repeats)
            conn.close()
            with httpx.Client(base_url=srv.url, timeout=60) as hx:
                for kind, media in accept.items():
                    headers = {"Content-Type": "application/json", "Accept": media}
                    hx.post("/api/v1/sweeps", content=payload, headers=headers).raise_for_status()
                    t_httpx[kind] = _median_s(
                        lambda h=headers: hx.post("/api/v1/sweeps", content=payload, headers=h).content, repeats)
            t_decode = {"msgpack": _median_s(lambda: decode_sweep_msgpack(answers["msgpack"]), repeats),
                        "json": _median_s(lambda: decode_sweep(answers["json"]), repeats)}
            with Client(srv.url, timeout=60) as api:
                api.sweep(bodies, speeds, STEER_DEG)
                t_client = _median_s(lambda: api.sweep(bodies, speeds, STEER_DEG), repeats)
                remote = {"msgpack": api.sweep(bodies, speeds, STEER_DEG),
                          "json": api.sweep(bodies, speeds, STEER_DEG, binary=False)}
        finally:
            srv.stop()

    agree = 0.0
    for res in remote.values():
        agree = max(agree, *(_max_rel_diff(getattr(res, f), getattr(local, f)) for f in _FIELDS),
                    _max_rel_diff(res.speeds_mps, local.speeds_mps))
    rate_local = n_eval / t_local
    rate_http = n_eval / t_http["msgpack"]
    ratio = rate_http / rate_local
    unstable = int((~local.stable).sum())
    print(f"sweep {len(vehicles)} vehicles x {N_SPEED} speeds = {n_eval} points ({unstable} without a steady state), "
          f"request {len(payload) / 1024:.0f} KiB, answer {len(answers['msgpack']) / 1024:.0f} KiB binary, "
          f"{len(answers['json']) / 1024:.0f} KiB JSON:")
    print(f"  in-process steady_state_sweep:  {t_local * 1e3:7.2f} ms (median of {repeats}) "
          f"-> {rate_local:12,.0f} evaluations/s")
    for kind, label in (("msgpack", "binary (msgpack)"), ("json", "JSON")):
        print(f"  HTTP POST /api/v1/sweeps, {label + ' answer:':24s} {t_http[kind] * 1e3:7.2f} ms (median of {repeats}, "
              f"sent to received in full, http.client) -> {n_eval / t_http[kind]:12,.0f} evaluations/s, "
              f"ratio to in process {t_local / t_http[kind]:.3f}")
        print(f"      the same through httpx: {t_httpx[kind] * 1e3:7.2f} ms; the service in process (body bytes -> "
              f"answer bytes, no HTTP): {t_service[kind] * 1e3:6.2f} ms; client decode: {t_decode[kind] * 1e3:6.3f} ms")
    print(f"  ratio HTTP (binary answer) / in process: {ratio:.3f} (target >= {TARGET_RATIO:g}: "
          f"{'met' if ratio >= TARGET_RATIO else 'MISSED'}); JSON answer {t_local / t_http['json']:.3f}")
    print(f"  whole Client.sweep call (encode, httpx, decode; binary): {t_client * 1e3:6.2f} ms")
    print(f"  largest relative difference HTTP (both answers) vs in process: {agree:.1e} "
          f"({'ok' if agree <= 1e-12 else 'OVER 1e-12'})")
    return {
        "t_http_s": t_http["msgpack"], "t_http_json_s": t_http["json"], "t_httpx_s": t_httpx["msgpack"],
        "t_httpx_json_s": t_httpx["json"], "t_local_s": t_local, "t_service_s": t_service["msgpack"],
        "t_service_json_s": t_service["json"], "t_decode_s": t_decode["msgpack"], "t_decode_json_s": t_decode["json"],
        "t_client_s": t_client, "rate_http": rate_http, "rate_local": rate_local, "ratio": ratio,
        "ratio_json": t_local / t_http["json"], "max_rel_diff": agree,
    }


if __name__ == "__main__":
    main()
