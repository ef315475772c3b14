"""Python client of the pibrick REST API v1 (httpx), for test scripts at the truck maker.

::

    from pibrick.client import Client, PibrickAPIError

    with Client("http://127.0.0.1:8000") as api:
        cfg = api.create_configuration(preset="6x2-tag")
        cfg["modules"][1]["station_m"] += 0.1
        cfg = api.update_configuration(cfg["id"], cfg)          # If-Match from cfg["revision"]
        print(api.configuration_analysis(cfg["id"])["predicted_full_size_turning_radius_m"])

Every method returns the decoded JSON of the answer (plain dicts and lists, field names as in
docs/api.md); a 4xx/5xx answer raises :class:`PibrickAPIError` carrying ``status_code`` and the
server's ``detail``; :meth:`Client.sweep` returns numpy arrays (:class:`SweepResult`). This module
imports only httpx, msgspec and numpy (no FastAPI, nothing else of pibrick).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Self

import httpx
import msgspec
import numpy as np

__all__ = ["Client", "PibrickAPIError", "SweepResult"]

JSON = dict[str, Any]


@dataclass(frozen=True, slots=True)
class SweepResult:
    """The answer of ``POST /api/v1/sweeps`` as numpy arrays (:meth:`Client.sweep`).

    Attributes
    ----------
    speeds_mps : ndarray, shape (n_speeds,)
    yaw_rate_rad_s, sideslip_rad, lateral_acceleration_mps2, turning_radius_m : ndarray, shape (n_vehicles, n_speeds)
        ``[vehicle, speed]``; NaN where the answer is null (no steady state: at or above the
        critical speed; for the radius also straight ahead).
    """

    speeds_mps: np.ndarray
    yaw_rate_rad_s: np.ndarray
    sideslip_rad: np.ndarray
    lateral_acceleration_mps2: np.ndarray
    turning_radius_m: np.ndarray
    #: With ``scale_models``: ``[pair, speed]`` arrays (the model's speeds, the full-size radius it
    #: predicts, the radius deviation in percent) and each pair's Pi groups (dicts as the server
    #: sends them); None otherwise.
    scale_model_speeds_mps: np.ndarray | None = None
    predicted_turning_radius_m: np.ndarray | None = None
    radius_deviation_percent: np.ndarray | None = None
    pi_groups: list[list[dict[str, Any]]] | None = None


_RESULT_FIELDS = ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m")
_PAIR_FIELDS = ("scale_model_speeds_mps", "predicted_turning_radius_m", "radius_deviation_percent")


class _PiGroup(msgspec.Struct):
    name: str
    expression: str
    full_size: float
    scale_model: float
    deviation: float | None


class _SweepRow(msgspec.Struct):
    yaw_rate_rad_s: list[float | None]
    sideslip_rad: list[float | None]
    lateral_acceleration_mps2: list[float | None]
    turning_radius_m: list[float | None]
    scale_model_speeds_mps: list[float | None] | None = None
    predicted_turning_radius_m: list[float | None] | None = None
    radius_deviation_percent: list[float | None] | None = None
    pi_groups: list[_PiGroup] | None = None


class _SweepAnswer(msgspec.Struct):
    speeds_mps: list[float]
    results: list[_SweepRow]


_decode_sweep = msgspec.json.Decoder(_SweepAnswer).decode


class _BinarySweepAnswer(msgspec.Struct):
    format: str
    n_vehicles: int
    n_speeds: int
    dtype: str
    speeds_mps: bytes
    yaw_rate_rad_s: bytes
    sideslip_rad: bytes
    lateral_acceleration_mps2: bytes
    turning_radius_m: bytes
    scale_model_speeds_mps: bytes | None = None
    predicted_turning_radius_m: bytes | None = None
    radius_deviation_percent: bytes | None = None
    pi_groups: list[list[_PiGroup]] | None = None


def _pi_dicts(groups: list[list[_PiGroup]] | None) -> list[list[dict[str, Any]]] | None:
    return None if groups is None else [[msgspec.structs.asdict(g) for g in pair] for pair in groups]


_decode_binary_sweep = msgspec.msgpack.Decoder(_BinarySweepAnswer).decode

#: What :meth:`Client.sweep` asks for: the binary answer (raw float64 arrays).
MSGPACK_MEDIA_TYPE = "application/msgpack"


def _enc_hook(obj: Any) -> Any:
    if isinstance(obj, (np.generic, np.ndarray)):
        return obj.tolist()
    raise TypeError(f"cannot send a {type(obj).__name__} as JSON")


_encode = msgspec.json.Encoder(enc_hook=_enc_hook).encode


def decode_sweep_msgpack(content: bytes) -> SweepResult:
    """A :class:`SweepResult` from the binary (``application/msgpack``) answer of ``POST
    /api/v1/sweeps``: msgspec reads the map, each array is a read-only ``np.frombuffer`` view of
    its bytes (no copy, no per-number work)."""
    ans = _decode_binary_sweep(content)
    if ans.format != "pibrick-sweep/1" or ans.dtype != "<f8":
        raise ValueError(f"unknown sweep answer format {ans.format!r} with dtype {ans.dtype!r}")
    shape = (ans.n_vehicles, ans.n_speeds)

    def grid(raw: bytes | None) -> np.ndarray | None:
        return None if raw is None else np.frombuffer(raw, dtype="<f8").reshape(shape)

    return SweepResult(
        np.frombuffer(ans.speeds_mps, dtype="<f8"),
        *(grid(getattr(ans, f)) for f in (*_RESULT_FIELDS, *_PAIR_FIELDS)),  # type: ignore[arg-type]
        pi_groups=_pi_dicts(ans.pi_groups),
    )


def decode_sweep(content: bytes) -> SweepResult:
    """A :class:`SweepResult` from the JSON bytes of a ``POST /api/v1/sweeps`` answer (msgspec;
    a null becomes NaN)."""
    ans = _decode_sweep(content)
    n = len(ans.speeds_mps)
    pairs = bool(ans.results) and ans.results[0].pi_groups is not None

    def grid(name: str) -> np.ndarray:
        a = np.array([getattr(r, name) for r in ans.results], dtype=float)
        return a.reshape(len(ans.results), n)

    return SweepResult(
        np.array(ans.speeds_mps, dtype=float),
        *(grid(f) for f in _RESULT_FIELDS),
        *((grid(f) for f in _PAIR_FIELDS) if pairs else (None,) * len(_PAIR_FIELDS)),
        pi_groups=_pi_dicts([r.pi_groups or [] for r in ans.results]) if pairs else None,
    )


class PibrickAPIError(Exception):
    """An error answer of the API.

    Attributes
    ----------
    status_code : int
    detail : str, list or dict
        The answer's ``detail`` as the server sent it (a 422 lists ``{loc, msg, type}``).
    """

    def __init__(self, status_code: int, detail: Any, method: str = "", url: str = ""):
        self.status_code = status_code
        self.detail = detail
        self.method = method
        self.url = url
        super().__init__(f"{method} {url} -> {status_code}: {'; '.join(self.messages)}".strip())

    @property
    def messages(self) -> list[str]:
        """One ``field: message`` line per error in ``detail``."""
        d = self.detail
        if isinstance(d, list):
            out = []
            for item in d:
                if isinstance(item, Mapping):
                    loc = [str(p) for p in item.get("loc", [])]
                    if loc and loc[0] in ("body", "query", "path", "header", "configuration"):
                        loc = loc[1:]
                    where = ".".join(loc)
                    out.append(f"{where}: {item.get('msg', '')}" if where else str(item.get("msg", "")))
                else:
                    out.append(str(item))
            return out
        if isinstance(d, Mapping):
            return [str(d.get("msg", d))]
        return [str(d)]

    @property
    def current_revision(self) -> int | None:
        """The stored revision reported by a 412 answer."""
        if isinstance(self.detail, Mapping):
            return self.detail.get("current_revision")
        return None


class Client:
    """Typed access to every api-v1 endpoint.

    Parameters
    ----------
    base_url : str
        E.g. ``"http://127.0.0.1:8000"``.
    timeout : float
        Seconds per request.
    transport : httpx.BaseTransport, optional
        Default a real connection.
    http : httpx.Client, optional
        A ready client to send through instead (e.g. FastAPI's ``TestClient`` in tests);
        ``base_url`` is then only used for messages.
    token : str, optional
        Bearer token (``pibrick users add NAME`` prints one) for a server with authentication on;
        sent as ``Authorization: Bearer <token>`` on every request.
    """

    #: Header every upload (a CSV or PDF body) carries: the server refuses uploads without it or a
    #: token, so that a plain cross-origin HTML form cannot upload.
    UPLOAD_HEADERS: ClassVar[dict[str, str]] = {"X-Pibrick-Upload": "1"}

    def __init__(
        self,
        base_url: str,
        timeout: float = 30.0,
        transport: httpx.BaseTransport | None = None,
        http: httpx.Client | None = None,
        token: str | None = None,
    ):
        self.base_url = base_url.rstrip("/")
        self._owns = http is None
        self._http = http if http is not None else httpx.Client(base_url=self.base_url, timeout=timeout, transport=transport)
        self._auth = {"Authorization": f"Bearer {token}"} if token else {}

    # -- plumbing ---------------------------------------------------------------------------
    def close(self) -> None:
        if self._owns:
            self._http.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _request(self, method: str, path: str, **kw: Any) -> httpx.Response:
        if self._auth:
            kw["headers"] = {**self._auth, **(kw.get("headers") or {})}
        r = self._http.request(method, path, **kw)
        if r.status_code >= 400:
            try:
                detail = r.json().get("detail", r.text)
            except ValueError:
                detail = r.text
            raise PibrickAPIError(r.status_code, detail, method, path)
        return r

    def _json(self, method: str, path: str, **kw: Any) -> Any:
        return self._request(method, path, **kw).json()

    # -- service and physics ----------------------------------------------------------------
    def health(self) -> JSON:
        """``GET /api/v1/health`` -> ``{"status": "ok", "version": ...}``."""
        return self._json("GET", "/api/v1/health")

    def analysis(
        self,
        full_size: Mapping[str, Any],
        *,
        speed_mps: float,
        steer_deg: float,
        scale_model: Mapping[str, Any] | None = None,
        length_scale: float | None = None,
    ) -> JSON:
        """``POST /api/v1/analysis``; ``scale_model=None`` analyses the LEGO build of the layout."""
        body = {
            "full_size": dict(full_size),
            "scale_model": None if scale_model is None else dict(scale_model),
            "length_scale": length_scale,
            "speed_mps": speed_mps,
            "steer_deg": steer_deg,
        }
        return self._json("POST", "/api/v1/analysis", json=body)

    def frequency_response(
        self, vehicle: Mapping[str, Any], *, speed_mps: float, frequencies_rad_s: Sequence[float]
    ) -> JSON:
        """``POST /api/v1/frequency-response`` -> ``{"yaw_rate": {...}, "sideslip": {...}}``."""
        body = {"vehicle": dict(vehicle), "speed_mps": speed_mps, "frequencies_rad_s": list(frequencies_rad_s)}
        return self._json("POST", "/api/v1/frequency-response", json=body)

    def pi_groups(self, quantities: Sequence[Mapping[str, Any]], repeating: Sequence[str] | None = None) -> JSON:
        """``POST /api/v1/pi-groups`` -> ``{"rank", "groups": [{"name", "exponents"}]}``."""
        body = {"quantities": [dict(q) for q in quantities], "repeating": None if repeating is None else list(repeating)}
        return self._json("POST", "/api/v1/pi-groups", json=body)

    def similarity_scales(self, length: float, time: float, density: float) -> JSON:
        """``POST /api/v1/similarity-scales``."""
        return self._json("POST", "/api/v1/similarity-scales", json={"length": length, "time": time, "density": density})

    def steering_angle(self, geometry: Mapping[str, Any], actuator_length_mm: float) -> JSON:
        """``POST /api/v1/steering-axle/angle`` -> ``{"right_deg", "left_deg", "ackermann_deg"}``."""
        body = {"geometry": dict(geometry), "actuator_length_mm": actuator_length_mm}
        return self._json("POST", "/api/v1/steering-axle/angle", json=body)

    def actuator_length(self, geometry: Mapping[str, Any], ackermann_deg: float) -> JSON:
        """``POST /api/v1/steering-axle/actuator-length`` -> ``{"actuator_length_mm", ...}``."""
        body = {"geometry": dict(geometry), "ackermann_deg": ackermann_deg}
        return self._json("POST", "/api/v1/steering-axle/actuator-length", json=body)

    def sweep(
        self,
        vehicles: Sequence[Mapping[str, Any]],
        speeds_mps: Sequence[float] | np.ndarray,
        steer_deg: float,
        *,
        scale_models: Sequence[Mapping[str, Any]] | None = None,
        binary: bool = True,
    ) -> SweepResult:
        """``POST /api/v1/sweeps``: the steady state of every vehicle at every speed.

        ``vehicles`` are Vehicle bodies (1 to 1000), ``speeds_mps`` 1 to 1000 speeds (at most
        250,000 points in all). Returns a :class:`SweepResult` with 2-D arrays
        ``[vehicle, speed]``, NaN where the server answers null (no steady state). The answer
        travels as raw float64 arrays (``Accept: application/msgpack``; ``binary=False`` asks for
        the JSON answer, the same numbers). ``scale_models`` (one per vehicle) sweeps pairs: the
        result then also holds each pair's model speeds, predicted full-size radii, radius
        deviations and Pi groups.
        """
        doc: dict[str, Any] = {
            "vehicles": [dict(v) for v in vehicles],
            "speeds_mps": np.asarray(speeds_mps, dtype=float).tolist(),
            "steer_deg": float(steer_deg),
        }
        if scale_models is not None:
            doc["scale_models"] = [dict(v) for v in scale_models]
        body = _encode(doc)
        headers = {"Content-Type": "application/json",
                   "Accept": MSGPACK_MEDIA_TYPE if binary else "application/json"}
        r = self._request("POST", "/api/v1/sweeps", content=body, headers=headers)
        if r.headers.get("content-type", "").split(";")[0].strip() == MSGPACK_MEDIA_TYPE:
            return decode_sweep_msgpack(r.content)
        return decode_sweep(r.content)

    # -- presets and configurations ------------------------------------------------------------
    def presets(self) -> list[JSON]:
        """``GET /api/v1/presets``."""
        return self._json("GET", "/api/v1/presets")

    def create_configuration(
        self, preset: str | None = None, configuration: Mapping[str, Any] | None = None, name: str | None = None
    ) -> JSON:
        """``POST /api/v1/configurations`` from a preset id or a full configuration (201)."""
        if (preset is None) == (configuration is None):
            raise ValueError("give exactly one of preset or configuration")
        if preset is not None:
            body: dict[str, Any] = {"preset": preset}
            if name is not None:
                body["name"] = name
        else:
            body = dict(configuration)  # type: ignore[arg-type]
            if name is not None:
                body["name"] = name
        return self._json("POST", "/api/v1/configurations", json=body)

    def list_configurations(self, search: str | None = None, limit: int = 100, offset: int = 0) -> list[JSON]:
        """``GET /api/v1/configurations`` -> ``[{"id", "name", "revision", "updated_at"}]``."""
        params: dict[str, Any] = {"limit": limit, "offset": offset}
        if search:
            params["search"] = search
        return self._json("GET", "/api/v1/configurations", params=params)

    def get_configuration(self, config_id: str, revision: int | None = None) -> JSON:
        """``GET /api/v1/configurations/{id}`` (``revision`` for a past one)."""
        params = {} if revision is None else {"revision": revision}
        return self._json("GET", f"/api/v1/configurations/{config_id}", params=params)

    def update_configuration(self, config_id: str, configuration: Mapping[str, Any], revision: int | None = None) -> JSON:
        """``PUT /api/v1/configurations/{id}`` with ``If-Match: revision`` (default: the
        ``revision`` field of ``configuration``, i.e. what ``get_configuration`` returned)."""
        rev = revision if revision is not None else configuration.get("revision")
        if rev is None:
            raise ValueError("revision unknown: pass revision= or a configuration with a 'revision' field")
        return self._json(
            "PUT", f"/api/v1/configurations/{config_id}", json=dict(configuration), headers={"If-Match": str(rev)}
        )

    def delete_configuration(self, config_id: str, revision: int | None = None) -> None:
        """``DELETE /api/v1/configurations/{id}`` (``If-Match`` when ``revision`` is given)."""
        headers = {} if revision is None else {"If-Match": str(revision)}
        self._request("DELETE", f"/api/v1/configurations/{config_id}", headers=headers)

    def restore_configuration(self, config_id: str) -> JSON:
        """``POST /api/v1/configurations/{id}/restore``: a deleted configuration back, as a new revision."""
        return self._json("POST", f"/api/v1/configurations/{config_id}/restore")

    def deleted_configurations(self, limit: int = 100, offset: int = 0) -> list[JSON]:
        """``GET /api/v1/configurations?deleted=1``: the deleted configurations (restorable)."""
        return self._json("GET", "/api/v1/configurations", params={"deleted": 1, "limit": limit, "offset": offset})

    def import_report(self, pdf: bytes) -> JSON:
        """``POST /api/v1/configurations/import``: a new configuration from a pibrick report PDF (201)."""
        return self._json("POST", "/api/v1/configurations/import", content=pdf,
                          headers={"Content-Type": "application/pdf", **self.UPLOAD_HEADERS})

    def configuration_revisions(self, config_id: str) -> list[JSON]:
        """``GET /api/v1/configurations/{id}/revisions``, oldest first."""
        return self._json("GET", f"/api/v1/configurations/{config_id}/revisions")

    def configuration_analysis(self, config_id: str, revision: int | None = None) -> JSON:
        """``GET /api/v1/configurations/{id}/analysis``."""
        params = {} if revision is None else {"revision": revision}
        return self._json("GET", f"/api/v1/configurations/{config_id}/analysis", params=params)

    def artefact(self, config_id: str, name: str, revision: int | None = None) -> bytes:
        """Any artefact of a configuration as bytes (``"report.pdf"``, ``"model.mpd"``, ... once the
        server has them; a 404 :class:`PibrickAPIError` otherwise)."""
        params = {} if revision is None else {"revision": revision}
        return self._request("GET", f"/api/v1/configurations/{config_id}/{name}", params=params).content

    # -- measured runs and validation ----------------------------------------------------------
    def import_runs(
        self,
        config_id: str,
        runs: str | bytes | Sequence[Mapping[str, Any]] | Mapping[str, Any],
        *,
        revision: int | None = None,
    ) -> JSON:
        """``POST /api/v1/configurations/{id}/runs``: a new revision with the runs appended (201).

        ``runs`` is CSV text/bytes (sent as ``text/csv``) or the JSON form (a list of runs or
        ``{"runs": [...]}``); formats in :mod:`pibrick.core.measured`. ``revision`` sends
        ``If-Match`` (412 :class:`PibrickAPIError` when stale). Returns ``id``, ``revision``,
        ``content_hash``, ``added`` and the ``runs`` summaries.
        """
        headers = {} if revision is None else {"If-Match": str(revision)}
        path = f"/api/v1/configurations/{config_id}/runs"
        if isinstance(runs, (str, bytes)):
            body = runs.encode("utf-8") if isinstance(runs, str) else runs
            return self._json("POST", path, content=body,
                              headers={**headers, "Content-Type": "text/csv", **self.UPLOAD_HEADERS})
        payload: Any = dict(runs) if isinstance(runs, Mapping) else [dict(r) for r in runs]
        return self._json("POST", path, json=payload, headers=headers)

    def list_runs(self, config_id: str, revision: int | None = None) -> JSON:
        """``GET /api/v1/configurations/{id}/runs`` -> ``{"revision", "runs": [summary, ...]}``."""
        params = {} if revision is None else {"revision": revision}
        return self._json("GET", f"/api/v1/configurations/{config_id}/runs", params=params)

    def get_run(self, config_id: str, name: str, revision: int | None = None) -> JSON:
        """``GET /api/v1/configurations/{id}/runs/{name}`` -> ``{"run": ..., "summary": ...}``."""
        params = {} if revision is None else {"revision": revision}
        return self._json("GET", f"/api/v1/configurations/{config_id}/runs/{name}", params=params)

    def delete_run(self, config_id: str, name: str, revision: int | None = None) -> JSON:
        """``DELETE /api/v1/configurations/{id}/runs/{name}``: a new revision without the run."""
        headers = {} if revision is None else {"If-Match": str(revision)}
        return self._json("DELETE", f"/api/v1/configurations/{config_id}/runs/{name}", headers=headers)

    def validation(self, config_id: str, revision: int | None = None) -> JSON:
        """``GET /api/v1/configurations/{id}/validation``: per-run circle fit, model radius and
        accuracy, the mean accuracy, the LEGO cornering-coefficient fit and the paired runs."""
        params = {} if revision is None else {"revision": revision}
        return self._json("GET", f"/api/v1/configurations/{config_id}/validation", params=params)

    # -- optimisation jobs ---------------------------------------------------------------------
    def optimise(self, config_id: str, options: Mapping[str, Any] | None = None, *, wait: bool = False) -> JSON:
        """``POST /api/v1/configurations/{id}/optimise`` -> the job (``status`` queued or, with
        ``wait=True``, the finished job). ``options``: ``variables``, ``max_ballast_blocks``,
        ``weights``, ``scales``, ``max_total_mass_g``, ``seed``."""
        params = {"wait": "1"} if wait else {}
        return self._json("POST", f"/api/v1/configurations/{config_id}/optimise", json=dict(options or {}), params=params)

    def job(self, job_id: str) -> JSON:
        """``GET /api/v1/jobs/{id}``: ``status``, ``progress``, ``message``, ``result``, ``error``."""
        return self._json("GET", f"/api/v1/jobs/{job_id}")

    def cancel_job(self, job_id: str) -> JSON:
        """``DELETE /api/v1/jobs/{id}`` (409 :class:`PibrickAPIError` when it has finished)."""
        return self._json("DELETE", f"/api/v1/jobs/{job_id}")

    def apply_job(self, job_id: str) -> JSON:
        """``POST /api/v1/jobs/{id}/apply`` -> the new revision of the configuration (412 when
        the configuration moved on since the job started)."""
        return self._json("POST", f"/api/v1/jobs/{job_id}/apply")

    def wait_for_job(
        self,
        job_id: str,
        *,
        poll_s: float = 0.25,
        timeout_s: float = 600.0,
        on_progress: Callable[[JSON], None] | None = None,
    ) -> JSON:
        """Poll a job until it is done, failed or cancelled (``on_progress(job)`` at each poll);
        raises ``TimeoutError`` after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while True:
            job = self.job(job_id)
            if on_progress is not None:
                on_progress(job)
            if job["status"] in ("done", "failed", "cancelled"):
                return job
            if time.monotonic() > deadline:
                raise TimeoutError(f"job {job_id} still {job['status']} after {timeout_s:g} s")
            time.sleep(poll_s)
