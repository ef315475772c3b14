"""Steady-state sweeps: many vehicles x many speeds at one steer angle, the use case behind
``POST /api/v1/sweeps`` (route in :mod:`pibrick.server.api.sweeps`, bodies in
:mod:`pibrick.server.schemas.sweeps`) and ``pibrick sweep``.

* Each Vehicle body is resolved by :func:`pibrick.server.services.physics.vehicle_to_core` with
  the path ``vehicles[i]`` (null stiffnesses and inertia estimated as for ``/analysis``; its
  errors name ``vehicles[i].axles[j]...``), then all points are computed in one vectorised pass
  by :func:`pibrick.core.models.sweep.steady_state_sweep`: the same numbers as ``POST
  /analysis``'s ``full_size.steady_state`` for that vehicle, speed and steer, to the last bit.
* A point without a steady state (``det A <= 0``: at or above the critical speed of an
  oversteering vehicle, where ``/analysis`` answers 422) is ``null`` in every result array; a
  radius is ``null`` also straight ahead (``r_ss = 0``), as in ``/analysis``. The answer is
  encoded by ``msgspec``, which writes every non-finite float as ``null``: never ``NaN``.
* Bounds: 1 to ``MAX_VEHICLES`` vehicles, 1 to ``MAX_SPEEDS`` speeds (each > 0 up to 100 m/s),
  at most :data:`MAX_POINTS` points (vehicles x speeds; more is a 413 naming the count).
* The CLI helpers: speed lists (``A:B:STEP`` or a comma list), the vehicles file, the CSV, and
  the sweep of a whole file in chunks of vehicles, in process or through a server.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

import msgspec
import numpy as np
from pibrick.core.models.sweep import (
    MAX_SWEEP_POINTS,
    PackedVehicles,
    SteadyStateSweep,
    pack_parameters,
    parameter_faults,
    steady_state_sweep,
)
from pibrick.core.similarity.sweeps import PairSweep, pair_sweep
from pibrick.server.schemas.physics import VehicleIn
from pibrick.server.schemas.sweeps import MAX_SPEEDS, MAX_VEHICLES, SweepRequest
from pibrick.server.services.physics import vehicle_to_core
from pydantic import ValidationError

__all__ = [
    "CSV_COLUMNS",
    "MAX_POINTS",
    "MSGPACK_MEDIA_TYPE",
    "PAIR_CSV_COLUMNS",
    "PAIR_FIELDS",
    "RESULT_FIELDS",
    "SweepFileError",
    "TooManyPoints",
    "check_points",
    "encode_sweep",
    "encode_sweep_msgpack",
    "load_vehicle_bodies",
    "parse_speeds",
    "resolve_vehicles",
    "run_sweep",
    "sweep_request",
    "wants_msgpack",
    "write_csv",
    "write_csv_header",
]

#: Most points (vehicles x speeds) of one request.
MAX_POINTS = MAX_SWEEP_POINTS


# -- service ---------------------------------------------------------------------------------


class TooManyPoints(ValueError):
    """More than :data:`MAX_POINTS` points in one request (answered 413)."""


def check_points(n_vehicles: int, n_speeds: int) -> None:
    """:class:`TooManyPoints` naming the count when ``n_vehicles x n_speeds > MAX_POINTS``."""
    n = n_vehicles * n_speeds
    if n > MAX_POINTS:
        raise TooManyPoints(
            f"{n_vehicles} vehicles x {n_speeds} speeds_mps = {n} points: one sweep computes at most "
            f"{MAX_POINTS} points; split the vehicles over several requests"
        )


def sweep_request(req: SweepRequest) -> SteadyStateSweep | PairSweep:
    """The steady states of a validated request (arrays ``[vehicle, speed]``, NaN where null); with
    ``scale_models``, the pair sweep (:func:`pibrick.core.similarity.sweeps.pair_sweep`).

    Raises
    ------
    TooManyPoints
        More than :data:`MAX_POINTS` points.
    PibrickError
        A vehicle the core refuses, field ``vehicles[i]....`` (answered 422).
    """
    check_points(len(req.vehicles), len(req.speeds_mps))
    speeds, steer = np.asarray(req.speeds_mps, dtype=float), math.radians(req.steer_deg)
    if req.scale_models is None:
        return steady_state_sweep(resolve_vehicles(req.vehicles), speeds, steer)
    full = [vehicle_to_core(v, f"vehicles[{i}]")[0] for i, v in enumerate(req.vehicles)]
    scale = [vehicle_to_core(v, f"scale_models[{i}]", lego=True)[0] for i, v in enumerate(req.scale_models)]
    return pair_sweep(full, scale, speeds, steer)


def _complete(v: VehicleIn) -> bool:
    """A body that needs no estimate (inertia and every stiffness given, no named tyre type)."""
    return (v.yaw_inertia_kgm2 is not None and (v.tyre is None or v.tyre == "linear")
            and all(a.cornering_stiffness_n_per_rad is not None for a in v.axles))


def resolve_vehicles(bodies: Sequence[VehicleIn]) -> PackedVehicles:
    """The packed core vehicles of Vehicle bodies, as ``vehicle_to_core`` of each (path
    ``vehicles[i]``) and :func:`~pibrick.core.models.sweep.pack_vehicles` would give them, without
    building a :class:`~pibrick.core.models.vehicle.Vehicle` per complete body.

    A body whose values are all given (:func:`_complete`) goes into the parameter arrays as it is;
    :func:`~pibrick.core.models.sweep.parameter_faults` checks those rows with the Vehicle rules in
    one vectorised pass. Every other body (one with a value to estimate), and every row the check
    refuses, goes through ``vehicle_to_core``, in the order of the request: the first body at fault
    raises its error naming ``vehicles[i]...``, exactly as resolving the bodies one by one would.

    Raises
    ------
    PibrickError
        The first vehicle the core refuses or cannot estimate (field ``vehicles[i]....``).
    """
    n = len(bodies)
    width = max(len(v.axles) for v in bodies)
    mass, inertia, cog = np.zeros(n), np.ones(n), np.zeros(n)
    n_axles = np.full(n, 2, dtype=np.int64)
    stations, stiff, steer, sigma = (np.zeros((n, width)) for _ in range(4))
    steer[:, 0] = 1.0
    stations[:, 1:] = np.arange(1, width)  # rows filled below; slow rows keep a valid filler
    slow = []
    for i, v in enumerate(bodies):
        if not _complete(v):
            slow.append(i)
            continue
        mass[i], inertia[i], cog[i], n_axles[i] = v.mass_kg, v.yaw_inertia_kgm2, v.cog_station_m, len(v.axles)
        for j, a in enumerate(v.axles):
            stations[i, j], stiff[i, j], steer[i, j] = a.station_m, a.cornering_stiffness_n_per_rad, a.steer_ratio
            sigma[i, j] = 0.0 if a.relaxation_length_m is None else a.relaxation_length_m
        stiff[i, len(v.axles):] = 1.0
    if slow:  # filler rows of the slow bodies pass the check; their values come from vehicle_to_core
        stiff[slow, :] = 1.0
        cog[slow] = 0.5
    faults = parameter_faults(mass, inertia, cog, stations, stiff, steer, sigma, n_axles)
    for i in sorted(set(slow) | {int(i) for i in np.flatnonzero(faults)}):
        vehicle = vehicle_to_core(bodies[i], f"vehicles[{i}]")[0]  # raises for a body at fault
        na = vehicle.n_axles
        mass[i], inertia[i], cog[i], n_axles[i] = vehicle.mass_kg, vehicle.yaw_inertia_kgm2, vehicle.cog_station_m, na
        stations[i, :na] = [a.station_m for a in vehicle.axles]
        stiff[i, :na] = [a.cornering_stiffness_n_per_rad for a in vehicle.axles]
        steer[i, :na] = [a.steer_ratio for a in vehicle.axles]
        sigma[i, :na] = [a.relaxation_length_m for a in vehicle.axles]
    return pack_parameters(mass, inertia, cog, stations, stiff, steer, sigma, n_axles)


_encode = msgspec.json.Encoder().encode
_encode_msgpack = msgspec.msgpack.Encoder().encode

#: The binary answer's media type (``Accept: application/msgpack``; docs/api.md, Sweeps).
MSGPACK_MEDIA_TYPE = "application/msgpack"

#: Accept values taken as the binary answer (the names msgpack goes by).
_MSGPACK_TYPES = frozenset({"application/msgpack", "application/x-msgpack", "application/vnd.msgpack"})

#: The result arrays of an answer, in order.
RESULT_FIELDS = ("yaw_rate_rad_s", "sideslip_rad", "lateral_acceleration_mps2", "turning_radius_m")


#: The arrays a pair sweep adds to each result, in order.
PAIR_FIELDS = ("scale_model_speeds_mps", "predicted_turning_radius_m", "radius_deviation_percent")


def _grids(sw: SteadyStateSweep | PairSweep) -> tuple[SteadyStateSweep, dict[str, np.ndarray]]:
    """The full-size sweep and every ``[vehicle, speed]`` array of the answer, by name."""
    full = sw.full_size if isinstance(sw, PairSweep) else sw
    grids = {f: getattr(full, f) for f in RESULT_FIELDS}
    if isinstance(sw, PairSweep):
        grids.update(zip(PAIR_FIELDS, (sw.scale_model.speeds_mps, sw.predicted_turning_radius_m,
                                       sw.radius_deviation_percent)))
    return full, grids


def _pi_groups(sw: SteadyStateSweep | PairSweep) -> list[list[dict[str, object]]] | None:
    if not isinstance(sw, PairSweep):
        return None
    return [[{"name": g.name, "expression": g.expression, "full_size": g.full_size, "scale_model": g.scale_model,
              "deviation": g.deviation} for g in groups] for groups in sw.pi_groups]


def encode_sweep(sw: SteadyStateSweep | PairSweep) -> bytes:
    """The ``POST /sweeps`` answer as JSON bytes (msgspec writes NaN, and any non-finite value, as
    ``null``)."""
    full, grids = _grids(sw)
    names = tuple(grids)
    results = [dict(zip(names, row)) for row in zip(*(a.tolist() for a in grids.values()))]
    groups = _pi_groups(sw)
    if groups is not None:
        for res, g in zip(results, groups):
            res["pi_groups"] = g
    return _encode({"speeds_mps": full.speeds_mps.tolist(), "results": results})


def encode_sweep_msgpack(sw: SteadyStateSweep | PairSweep) -> bytes:
    """The binary ``POST /sweeps`` answer: one MessagePack map whose arrays are raw little-endian
    float64 bytes (``bin``), no number encoded one by one.

    Keys: ``format`` (``"pibrick-sweep/1"``), ``n_vehicles``, ``n_speeds``, ``dtype`` (``"<f8"``),
    ``speeds_mps`` (``n_speeds`` values) and the four result arrays of ``RESULT_FIELDS``
    (``n_vehicles x n_speeds`` values each, row-major: vehicle by vehicle, speeds in the order of
    ``speeds_mps``); a pair sweep adds the arrays of ``PAIR_FIELDS`` the same way and
    ``pi_groups`` (per pair, a list of maps as in the JSON answer). NaN stands where the JSON
    answer has ``null``. In numpy:
    ``np.frombuffer(m["yaw_rate_rad_s"], "<f8").reshape(m["n_vehicles"], m["n_speeds"])``.
    """
    full, grids = _grids(sw)
    n_v, n_s = full.shape
    out: dict[str, object] = {
        "format": "pibrick-sweep/1", "n_vehicles": int(n_v), "n_speeds": int(n_s), "dtype": "<f8",
        "speeds_mps": np.ascontiguousarray(full.speeds_mps, dtype="<f8").tobytes(),
    }
    for name, a in grids.items():
        out[name] = np.ascontiguousarray(a, dtype="<f8").tobytes()
    groups = _pi_groups(sw)
    if groups is not None:
        out["pi_groups"] = groups
    return _encode_msgpack(out)


def wants_msgpack(accept: str | None) -> bool:
    """Whether an ``Accept`` header prefers the binary answer: a msgpack media type with a higher
    ``q`` than any JSON one (``application/json``, ``application/*``, ``*/*``); ties and a
    missing header keep JSON."""
    if not accept:
        return False
    best_msgpack = best_json = 0.0
    for item in accept.split(","):
        media, *params = (p.strip() for p in item.split(";"))
        q = 1.0
        for p in params:
            name, _, value = p.partition("=")
            if name.strip().lower() == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
                q = q if math.isfinite(q) and 0.0 <= q <= 1.0 else 0.0
        media = media.lower()
        if media in _MSGPACK_TYPES:
            best_msgpack = max(best_msgpack, q)
        elif media in ("application/json", "application/*", "*/*"):
            best_json = max(best_json, q)
    return best_msgpack > best_json


# -- CLI helpers (pibrick sweep) -------------------------------------------------------------

#: Columns of the CSV that ``pibrick sweep`` writes (empty cells where the API answers null).
CSV_COLUMNS = (
    "vehicle",
    "name",
    "speed_mps",
    "yaw_rate_rad_s",
    "sideslip_rad",
    "lateral_acceleration_mps2",
    "turning_radius_m",
)
#: The columns a pair sweep (``--scale-models``) adds: the model's speed, the full-size radius it
#: predicts and the radius deviation (the pair's Pi groups are in the API's answer, not the CSV).
PAIR_CSV_COLUMNS = ("scale_model", "scale_model_speed_mps", "predicted_turning_radius_m", "radius_deviation_percent")


class SweepFileError(ValueError):
    """A vehicles file or a speed list that cannot be used; ``lines`` are the messages."""

    def __init__(self, lines: list[str]):
        super().__init__("\n".join(lines))
        self.lines = lines


def parse_speeds(text: str) -> list[float]:
    """Speeds from ``START:STOP:STEP`` (STOP included when the grid reaches it) or a comma list.

    >>> parse_speeds("1:3:0.5")
    [1.0, 1.5, 2.0, 2.5, 3.0]
    >>> parse_speeds("5, 10,20")
    [5.0, 10.0, 20.0]
    """
    text = text.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise SweepFileError([f"--speeds {text!r}: give START:STOP:STEP (e.g. 1:30:0.5) or a comma list"])
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise SweepFileError([f"--speeds {text!r}: START, STOP and STEP must be numbers"]) from None
        if not all(map(math.isfinite, (start, stop, step))) or step <= 0.0 or stop < start:
            raise SweepFileError([f"--speeds {text!r}: need finite START <= STOP and STEP > 0"])
        n = math.floor((stop - start) / step * (1.0 + 1e-12) + 1e-9) + 1
        if n > MAX_SPEEDS:
            raise SweepFileError([f"--speeds {text!r}: {n} speeds, at most {MAX_SPEEDS}"])
        # rounded to 12 decimals so that 0.1 steps give 0.3, not 0.30000000000000004
        return [round(start + k * step, 12) for k in range(n)]
    try:
        return [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise SweepFileError([f"--speeds {text!r}: give START:STOP:STEP or numbers separated by commas"]) from None


def load_vehicle_bodies(path: str | Path) -> list[Any]:
    """The Vehicle bodies of a JSON file: a list of them, or ``{"vehicles": [...]}`` (not yet
    validated: :func:`run_sweep` validates them as the API does)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SweepFileError([f"{p}: cannot read the file ({exc.strerror or exc})"]) from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as exc:
        raise SweepFileError([f"{p}: not valid JSON ({exc})"]) from None
    if isinstance(data, dict) and set(data) == {"vehicles"}:
        data = data["vehicles"]
    if not isinstance(data, list) or not data:
        raise SweepFileError([f"{p}: expected a non-empty list of Vehicle bodies or {{\"vehicles\": [...]}}"])
    return data


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def chunk_size(n_vehicles: int, n_speeds: int) -> int:
    """Vehicles per request of a chunked sweep: as many as one request takes."""
    return max(1, min(MAX_VEHICLES, n_vehicles, MAX_POINTS // max(1, n_speeds)))


def _fmt(x: float) -> str:
    return repr(x) if math.isfinite(x) else ""


def write_csv_header(out: TextIO, pairs: bool = False) -> Any:
    """A ``csv.writer`` on ``out`` with the header row written (with the pair columns when
    ``pairs``)."""
    w = csv.writer(out, lineterminator="\n")
    w.writerow(CSV_COLUMNS + (PAIR_CSV_COLUMNS if pairs else ()))
    return w


def write_csv(
    writer: Any,
    first_index: int,
    names: Sequence[str],
    speeds_mps: Sequence[float],
    yaw_rate_rad_s: Any,
    sideslip_rad: Any,
    lateral_acceleration_mps2: Any,
    turning_radius_m: Any,
    pairs: tuple[Sequence[str], Any, Any, Any] | None = None,
) -> None:
    """Rows of one chunk of vehicles (2-D arrays ``[vehicle, speed]``; NaN cells stay empty);
    ``pairs``: the scale models' names and the pair arrays of ``PAIR_CSV_COLUMNS``."""
    speeds = [_fmt(float(u)) for u in speeds_mps]
    cols = [np.asarray(a, dtype=float).tolist() for a in (yaw_rate_rad_s, sideslip_rad, lateral_acceleration_mps2,
                                                          turning_radius_m)]
    extra = None if pairs is None else (pairs[0], *(np.asarray(a, dtype=float).tolist() for a in pairs[1:]))
    for i, name in enumerate(names):
        r, b, a, rad = (c[i] for c in cols)
        idx = str(first_index + i)
        if extra is None:
            writer.writerows([idx, name, speeds[j], _fmt(r[j]), _fmt(b[j]), _fmt(a[j]), _fmt(rad[j])]
                             for j in range(len(speeds)))
        else:
            model, us, pred, dev = extra[0][i], extra[1][i], extra[2][i], extra[3][i]
            writer.writerows([idx, name, speeds[j], _fmt(r[j]), _fmt(b[j]), _fmt(a[j]), _fmt(rad[j]), model,
                              _fmt(us[j]), _fmt(pred[j]), _fmt(dev[j])] for j in range(len(speeds)))


def _as_result(sw: SteadyStateSweep | PairSweep) -> Any:
    """The in-process answer with the attribute names of the client's ``SweepResult``."""
    if not isinstance(sw, PairSweep):
        return sw
    from types import SimpleNamespace

    full = sw.full_size
    return SimpleNamespace(
        speeds_mps=full.speeds_mps, **{f: getattr(full, f) for f in RESULT_FIELDS},
        scale_model_speeds_mps=sw.scale_model.speeds_mps, predicted_turning_radius_m=sw.predicted_turning_radius_m,
        radius_deviation_percent=sw.radius_deviation_percent)


def _shift_detail(detail: Any, offset: int) -> Any:
    """A 422 ``detail`` of one chunk with its ``vehicles`` indices made file-wide."""
    if not isinstance(detail, list) or not offset:
        return detail
    out = []
    for item in detail:
        if isinstance(item, dict):
            loc = list(item.get("loc", []))
            for k in range(len(loc) - 1):
                if loc[k] == "vehicles" and isinstance(loc[k + 1], int):
                    loc[k + 1] += offset
                    break
            msg = str(item.get("msg", ""))
            msg = re.sub(r"\bvehicles\[(\d+)\]", lambda m: f"vehicles[{int(m.group(1)) + offset}]", msg)
            item = {**item, "loc": loc, "msg": msg}
        out.append(item)
    return out


def run_sweep(
    bodies: Sequence[Any],
    speeds_mps: Sequence[float],
    steer_deg: float,
    out: TextIO,
    *,
    server: str | None = None,
    chunk: int | None = None,
    progress: bool | None = None,
    timeout_s: float = 120.0,
    token: str | None = None,
    scale_models: Sequence[Any] | None = None,
) -> int:
    """``pibrick sweep``: the sweep of ``bodies`` (any number, sent ``chunk`` vehicles at a time)
    at ``speeds_mps`` written to ``out`` as CSV; computed in process, or by the server at
    ``server`` through :class:`pibrick.client.Client` (with the bearer ``token`` when given).
    With ``scale_models`` (one Vehicle body per vehicle) each pair is swept together and the CSV
    has the columns of ``PAIR_CSV_COLUMNS`` too. Returns the number of rows.

    Every chunk is validated as a request body before anything is written (the API's messages,
    with file-wide ``vehicles[i]`` indices; the core's checks of a vehicle come with its chunk);
    the header is written with the first chunk's rows. A tqdm bar on stderr counts the vehicles
    of a large sweep (``progress=None``: from 10,000 points on).

    Raises
    ------
    SweepFileError
        Invalid input (the lines name the fields, as the API does) or a server error.
    """
    from pibrick.core.errors import PibrickError
    from pibrick.server.errors import domain_error_detail, format_detail, validation_error_detail
    from tqdm import tqdm

    n_v, n_s = len(bodies), len(speeds_mps)
    if scale_models is not None and len(scale_models) != n_v:
        raise SweepFileError([f"scale models: {len(scale_models)} for {n_v} vehicles; give one per vehicle, in the "
                              "same order"])
    # in process: 100 vehicles a step (the bar moves; the numbers do not depend on the chunks);
    # through a server: as many as one request takes
    size = chunk or (chunk_size(n_v, n_s) if server is not None else min(100, chunk_size(n_v, n_s)))
    try:
        check_points(min(size, n_v), n_s)
    except TooManyPoints as exc:
        raise SweepFileError([str(exc)]) from None
    # every chunk validated as a request body before anything is written
    chunks = []
    for start in range(0, n_v, size):
        part = list(bodies[start:start + size])
        doc: dict[str, Any] = {"vehicles": part, "speeds_mps": list(speeds_mps), "steer_deg": steer_deg}
        models = None if scale_models is None else list(scale_models[start:start + size])
        if models is not None:
            doc["scale_models"] = models
        try:
            req = SweepRequest.model_validate(doc)
        except ValidationError as exc:
            raise SweepFileError(format_detail(_shift_detail(validation_error_detail(exc.errors()), start))) from None
        chunks.append((start, part, models, req))
    show = progress if progress is not None else n_v * n_s >= 10_000
    api = None
    remote_errors: tuple[type[Exception], ...] = ()
    if server is not None:  # httpx (the client's) only when a server is asked
        import httpx
        from pibrick.client import Client, PibrickAPIError

        api = Client(server, timeout=timeout_s, token=token)
        remote_errors = (PibrickAPIError, httpx.HTTPError)
    writer = None
    bar = tqdm(total=n_v, unit="vehicle", desc="sweep", disable=not show, leave=True)
    rows = 0
    try:
        for start, part, models, req in chunks:
            try:
                if api is None:
                    res: Any = _as_result(sweep_request(req))
                else:
                    res = api.sweep(part, speeds_mps, steer_deg, scale_models=models)
            except PibrickError as exc:
                raise SweepFileError(format_detail(_shift_detail(domain_error_detail(exc), start))) from None
            except remote_errors as exc:
                status = getattr(exc, "status_code", None)
                if status is None:  # no answer (connection refused, timeout)
                    raise SweepFileError([f"{server}: {exc}"]) from None
                lines = format_detail(_shift_detail(getattr(exc, "detail", None), start))
                raise SweepFileError([f"{server}: {status}: {line}" for line in lines]) from None
            if writer is None:  # the header once the first chunk has its numbers
                writer = write_csv_header(out, pairs=models is not None)
            pairs = None if req.scale_models is None else (
                [m.name for m in req.scale_models], res.scale_model_speeds_mps, res.predicted_turning_radius_m,
                res.radius_deviation_percent)
            write_csv(writer, start, [v.name for v in req.vehicles], res.speeds_mps, res.yaw_rate_rad_s,
                      res.sideslip_rad, res.lateral_acceleration_mps2, res.turning_radius_m, pairs)
            rows += len(part) * n_s
            bar.update(len(part))
    finally:
        bar.close()
        if api is not None:
            api.close()
    return rows
