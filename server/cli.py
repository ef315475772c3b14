"""The ``pibrick`` command line (console script ``pibrick = pibrick.server.cli:main``).

::

    pibrick serve [--host 127.0.0.1] [--port 8000] [--scene-port 8080]
    pibrick worker [--concurrency 1] [--name NAME]
    pibrick analyse CONFIG.json [-o FILE]
    pibrick presets [--json]
    pibrick preset ID -o FILE
    pibrick optimise CONFIG.json [--vary ballast,scale] [--max-blocks N] [-o OUT.json]
    pibrick validate CONFIG.json [--runs RUNS.csv ...] [-o RESULT.json]
    pibrick sweep VEHICLES.json --speeds 1:30:0.5 [--steer-deg 2] [-o SWEEP.csv] [--server URL] [--scale-models M.json]
    pibrick users add NAME | list | revoke NAME

``serve`` runs the API under uvicorn, bound to 127.0.0.1 unless told otherwise (defaults from
``PIBRICK_HOST``, ``PIBRICK_PORT``, ``VISER_PORT``). ``--scene-port`` is the port asked for the viser
3D scene (:mod:`pibrick.web.scene`), started in the app's lifespan unless ``PIBRICK_SCENE=0``; a busy
port is replaced by the next free one, and the real one is printed.

``worker`` runs queued optimisation jobs from the PostgreSQL task queue
(:mod:`pibrick.server.services.queue`; ``PIBRICK_DATABASE_URL`` must name the PostgreSQL database
the servers use, the worker may run on another machine) until SIGINT/SIGTERM.

A configuration file is validated exactly like the API's request body (the same pydantic schema
and the same core checks, so the same messages); invalid input prints one ``field: message``
line per error to stderr and exits with status 2.

``users add NAME`` creates a user of the store named by ``PIBRICK_DATABASE_URL`` /
``PIBRICK_DATA_DIR`` and prints its new bearer token once (only its hash is stored); ``users revoke
NAME`` revokes the token and ends the user's sessions (``users add`` then gives a new one).

``optimise`` runs :func:`pibrick.core.optimiser.optimise` in-process with a progress bar on stderr,
prints the Pi table before/after, the changes and the constraint margins, and writes the optimised
configuration (with its ``optimisation`` record) to ``-o``. Ctrl-C cancels (exit status 130).

A composition root like :mod:`.app`: every command calls the server's services
(:mod:`pibrick.server.services`), never its routes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["ConfigFileError", "build_parser", "load_configuration", "main"]


class ConfigFileError(Exception):
    """A configuration file that cannot be read or does not validate; ``lines`` are the messages."""

    def __init__(self, lines: list[str]):
        super().__init__("\n".join(lines))
        self.lines = lines


def load_configuration(path: str | Path) -> Any:
    """Read and validate a configuration file (JSON, the API's configuration shape).

    Returns a core :class:`~pibrick.core.config.configuration.Configuration`; raises
    :class:`ConfigFileError` with the API's error messages.
    """
    from pibrick.core.errors import PibrickError
    from pydantic import ValidationError

    from . import schemas
    from .errors import domain_error_detail, format_detail, validation_error_detail
    from .services.configurations import configuration_from_api

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigFileError([f"{p}: cannot read the file ({exc.strerror or exc})"]) from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise ConfigFileError([f"{p}: not valid JSON ({exc})"]) from None
    try:
        doc = schemas.ConfigurationWrite.model_validate(data)
        return configuration_from_api(doc)
    except ValidationError as exc:
        raise ConfigFileError(format_detail(validation_error_detail(exc.errors()))) from None
    except PibrickError as exc:
        raise ConfigFileError(format_detail(domain_error_detail(exc, None))) from None


def _cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from .app import create_app
    from .settings import Settings, is_loopback

    overrides = {k: v for k, v in (("host", args.host), ("port", args.port), ("scene_port", args.scene_port)) if v is not None}
    settings = Settings.for_serve(**overrides)  # the 3D scene on unless PIBRICK_SCENE says otherwise
    app = create_app(settings)
    scene = (
        f"3D scene asked for port {settings.scene_port} (the real port is printed when it starts)"
        if settings.scene_enabled
        else "3D scene off (PIBRICK_SCENE)"
    )
    if settings.scene_enabled and settings.auth_enabled and not is_loopback(settings.host):
        scene += " on 127.0.0.1 only (authentication is on and the scene checks no token)"
    auth = "authentication on (pibrick users add NAME)" if settings.auth_enabled else "authentication off"
    print(
        f"pibrick: API on http://{settings.host}:{settings.port} (data: {settings.data_dir}); {scene}; {auth}",
        file=sys.stderr,
        flush=True,
    )
    # the modules and the app built so far live as long as the process: collect once, then keep
    # them out of the collector's full passes (each scanned ~145,000 objects, ~0.1 s, every few
    # thousand requests under load; bench/bench_server.py)
    import gc

    gc.collect()
    gc.freeze()
    uvicorn.run(app, host=settings.host, port=settings.port, log_level=args.log_level, access_log=args.access_log,
                **_uvicorn_limits(settings))
    return 0


def _uvicorn_limits(settings: Any) -> dict[str, Any]:
    """The connection settings ``serve`` gives uvicorn: the idle keep-alive timeout and the
    connection limit (past it a new request answers 503), and the protocol class that closes a
    silent new connection and times out slow headers (:mod:`.connections`; the body timeout is
    the app's :class:`~pibrick.server.connections.RequestBodyTimeout`)."""
    from .connections import connection_cap, timed_protocol

    return {
        "http": timed_protocol(settings.timeout_request_s, connection_cap(settings.limit_concurrency)),
        "timeout_keep_alive": settings.timeout_keep_alive_s,
        "limit_concurrency": settings.limit_concurrency,
    }


def _cmd_worker(args: argparse.Namespace) -> int:
    import logging

    from .services.queue import run_worker
    from .settings import Settings
    from .storage import open_store

    logging.basicConfig(level=getattr(logging, args.log_level.upper()), format="%(asctime)s %(name)s %(levelname)s %(message)s")
    settings = Settings()
    if not (settings.database_url or "").startswith(("postgres", "postgresql")):
        print("pibrick worker: PIBRICK_DATABASE_URL must name the PostgreSQL database of the servers", file=sys.stderr)
        return 2
    store = open_store(settings.database_url, settings.data_dir)
    print(f"pibrick: worker on the PostgreSQL task queue (concurrency {args.concurrency})", file=sys.stderr, flush=True)
    try:
        run_worker(store, concurrency=args.concurrency, heartbeat_s=settings.queue_heartbeat_s,
                   stalled_s=settings.queue_stalled_s, name=args.name)
    finally:
        store.close()
    return 0


def _write_json(data: Any, output: str | None) -> None:
    text = json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    if output in (None, "-"):
        sys.stdout.write(text)
    else:
        Path(output).write_text(text, encoding="utf-8")


def _cmd_analyse(args: argparse.Namespace) -> int:
    from .analysis import analyse_configuration

    config = load_configuration(args.config)
    out = analyse_configuration(config)
    _write_json(out, args.output)
    print(f"verdict: {out['verdict']['text']}", file=sys.stderr)  # the sentence the page and the report give
    return 0


def _cmd_presets(args: argparse.Namespace) -> int:
    from .services.configurations import presets as list_presets

    presets = list_presets()
    if args.json:
        _write_json(presets, None)
    else:
        width = max((len(p["id"]) for p in presets), default=2)
        for p in presets:
            print(f"{p['id']:<{width}}  {p['name']}")
    return 0


def _cmd_preset(args: argparse.Namespace) -> int:
    from .services.configurations import preset_document

    _write_json(preset_document(args.id), args.output)
    if args.output not in (None, "-"):
        print(f"pibrick: wrote preset {args.id} to {args.output}", file=sys.stderr)
    return 0


class _ProgressBar:
    """Progress on stderr (tqdm), in per mille of the whole run."""

    def __init__(self, stream: Any = None) -> None:
        from tqdm import tqdm

        self.stream = stream or sys.stderr
        self.shown = 0  # per mille
        self._tqdm = tqdm(total=1000, file=self.stream, desc="optimise", unit="\u2030", leave=True,
                          bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}")

    def update(self, fraction: float, message: str = "") -> None:
        try:
            n = round(1000 * min(1.0, max(0.0, float(fraction))))
        except (TypeError, ValueError):
            return
        step = max(0, n - self.shown)
        self.shown += step
        if message:
            self._tqdm.set_postfix_str(str(message)[:60], refresh=False)
        self._tqdm.update(step)

    def close(self) -> None:
        self._tqdm.close()


def _optimisation_text(result: Any) -> str:
    """The before/after Pi table, the changes and the constraint margins as plain text."""
    from .services.optimise import result_to_api

    api = result_to_api(result)

    def num(x: Any, spec: str = ".4g") -> str:
        return "-" if x is None else format(x, spec)

    def pct(x: Any) -> str:
        return "-" if x is None else f"{100 * x:+.2f} %"

    lines = ["Pi groups (deviation = model / full - 1)"]
    rows = [("group", "full size", "model before", "model after", "dev before", "dev after")]
    for r in api["pi_table"]:
        rows.append((r["name"], num(r["full_size"]), num(r["scale_model_before"]), num(r["scale_model_after"]),
                     pct(r["deviation_before"]), pct(r["deviation_after"])))
    widths = [max(len(row[i]) for row in rows) for i in range(6)]
    for row in rows:
        lines.append("  " + "  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(row)))
    lines.append(f"objective (weighted sum of squared log-deviations): {num(api['objective_before'])} -> "
                 f"{num(api['objective_after'])} ({api['evaluations']} evaluations)")
    lines.append("changes:" if api["changes"] else "changes: none")
    lines += [f"  {c}" for c in api["changes"]]
    if api["margins"]:
        lines.append("constraint margins (>= 0 holds):")
        for m in api["margins"]:
            flag = "  binding" if m["binding"] else ""
            lines.append(f"  {m['name']}: {num(m['value'])} {m['unit']} (limit {num(m['limit'])} {m['unit']}, "
                         f"margin {num(m['margin'])}){flag}")
    return "\n".join(lines) + "\n"


def _optimise_options(args: argparse.Namespace) -> Any:
    """The core options of ``pibrick optimise`` (checked as the API's body; messages name the flags)."""
    from pydantic import ValidationError

    from .errors import format_detail, validation_error_detail
    from .schemas import OptimiseOptionsIn
    from .services.optimise import options_to_core

    raw: dict[str, Any] = {"max_ballast_blocks": args.max_blocks, "seed": args.seed}
    if args.vary is not None:
        raw["variables"] = [v.strip() for v in args.vary.split(",") if v.strip()]
    if args.max_mass_g is not None:
        raw["max_total_mass_g"] = args.max_mass_g
    try:
        return options_to_core(OptimiseOptionsIn.model_validate(raw))
    except ValidationError as exc:
        names = {"variables": "--vary", "max_ballast_blocks": "--max-blocks", "max_total_mass_g": "--max-mass-g", "seed": "--seed"}
        lines = format_detail(validation_error_detail(exc.errors()))
        raise ConfigFileError([next((ln.replace(k, v, 1) for k, v in names.items() if ln.startswith(k)), ln) for ln in lines]) from None


def _optimise_until_done(config: Any, options: Any) -> tuple[dict[str, Any], bool]:
    """Run the optimiser on a worker thread with a progress bar; the first Ctrl-C asks it to stop
    and waits for it, a second one aborts. Returns ``{"result": ...}`` or ``{"error": ...}`` and
    whether Ctrl-C was pressed."""
    import threading

    from pibrick.core.optimiser import optimise

    bar = _ProgressBar()
    cancel = threading.Event()
    outcome: dict[str, Any] = {}

    def work() -> None:
        try:
            outcome["result"] = optimise(config, options, progress=bar.update, cancelled=cancel.is_set)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            outcome["error"] = exc

    worker = threading.Thread(target=work, name="pibrick-optimise", daemon=True)
    worker.start()
    interrupted = False
    while worker.is_alive():
        try:
            worker.join(0.1)
        except KeyboardInterrupt:  # Ctrl-C: ask the core to stop, wait for it
            if interrupted:
                raise
            interrupted = True
            cancel.set()
            print("\npibrick: cancelling (Ctrl-C again to abort at once)", file=sys.stderr, flush=True)
    bar.close()
    return outcome, interrupted


def _cmd_optimise(args: argparse.Namespace) -> int:
    """Run the core optimiser on a configuration file with a progress bar; Ctrl-C cancels."""
    from pibrick.core.config.serialization import configuration_to_dict
    from pibrick.core.optimiser import OptimisationCancelled

    config = load_configuration(args.config)
    options = _optimise_options(args)
    outcome, interrupted = _optimise_until_done(config, options)
    err = outcome.get("error")
    if isinstance(err, OptimisationCancelled) or (interrupted and "result" not in outcome):
        print("pibrick: optimisation cancelled; nothing written", file=sys.stderr)
        return 130
    if err is not None:
        raise err
    result = outcome["result"]
    text = _optimisation_text(result)
    (sys.stderr if args.output == "-" else sys.stdout).write(text)
    if args.output is not None:
        _write_json(configuration_to_dict(result.configuration), args.output)
        if args.output != "-":
            print(f"pibrick: wrote the optimised configuration to {args.output}", file=sys.stderr)
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    """Validation against measured runs: the configuration's runs plus those of ``--runs`` files
    (CSV, or JSON for ``.json``; formats in :mod:`pibrick.core.measured`). A bad file prints its
    line-numbered error and exits 2."""
    import dataclasses

    from pibrick.core.measured import validate

    from .services.runs import read_runs_file, validation_text, validation_to_api

    config = load_configuration(args.config)
    for path in args.runs or ():
        config = dataclasses.replace(config, runs=config.runs + read_runs_file(path, config.runs))
    result = validate(config)
    (sys.stderr if args.output == "-" else sys.stdout).write(validation_text(result))
    if args.output is not None:
        _write_json(validation_to_api(result), args.output)
        if args.output != "-":
            print(f"pibrick: wrote the validation result to {args.output}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pibrick", description="LEGO scale models of heavy trucks: API server and tools")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("serve", help="run the REST API (uvicorn)")
    p.add_argument("--host", default=None, help="bind address (default PIBRICK_HOST or 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="API port (default PIBRICK_PORT or 8000)")
    p.add_argument(
        "--scene-port",
        type=int,
        default=None,
        help="port of the viser 3D scene (default VISER_PORT or 8080; PIBRICK_SCENE=0 turns the scene off)",
    )
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.add_argument("--no-access-log", dest="access_log", action="store_false", help="do not log each request")
    p.set_defaults(func=_cmd_serve)

    p = sub.add_parser("worker", help="run queued optimisation jobs (PostgreSQL task queue)")
    p.add_argument("--concurrency", type=int, default=1, help="jobs run at once by this process (default 1)")
    p.add_argument("--name", default=None, help="worker name in the logs and the job rows (default host:pid)")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.set_defaults(func=_cmd_worker)

    p = sub.add_parser("analyse", aliases=["analyze"], help="print the analysis of a configuration file as JSON")
    p.add_argument("config", metavar="CONFIG.json")
    p.add_argument("-o", "--output", default=None, help="write to FILE instead of stdout")
    p.set_defaults(func=_cmd_analyse)

    p = sub.add_parser("presets", help="list the built-in presets")
    p.add_argument("--json", action="store_true", help="print the list as JSON")
    p.set_defaults(func=_cmd_presets)

    p = sub.add_parser("preset", help="write a preset's configuration file")
    p.add_argument("id", metavar="ID")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="configuration file to write ('-' = stdout)")
    p.set_defaults(func=_cmd_preset)

    p = sub.add_parser("optimise", aliases=["optimize"], help="make the LEGO model more similar (ballast, scale, ...)")
    p.add_argument("config", metavar="CONFIG.json")
    p.add_argument("--vary", default=None, metavar="VARS",
                   help="comma-separated variables the optimiser may change: ballast,scale,gearing (default ballast,scale)")
    p.add_argument("--max-blocks", type=int, default=6, metavar="N", help="most ballast blocks to add, 0 to 12 (default 6)")
    p.add_argument("--max-mass-g", type=float, default=None, metavar="G", help="extra limit on the model's total mass, g")
    p.add_argument("--seed", type=int, default=0, help="seed (the result is deterministic for a seed)")
    p.add_argument("-o", "--output", default=None, metavar="OUT.json",
                   help="write the optimised configuration ('-' = stdout; the table then goes to stderr)")
    p.set_defaults(func=_cmd_optimise)

    p = sub.add_parser("validate", help="compare measured turning runs with the models (circle fit, accuracy)")
    p.add_argument("config", metavar="CONFIG.json")
    p.add_argument("--runs", action="append", default=None, metavar="RUNS.csv",
                   help="runs file to add (CSV, or JSON when it ends in .json); may be repeated")
    p.add_argument("-o", "--output", default=None, metavar="RESULT.json",
                   help="write the result as JSON ('-' = stdout; the table then goes to stderr)")
    p.set_defaults(func=_cmd_validate)

    _add_sweep_command(sub)
    _add_users_command(sub)

    # One subcommand per artefact renderer that asks for one (report, robotc, portmap, ...).
    for renderer in _cli_renderers():
        cmd = renderer.extra["cli"]
        p = sub.add_parser(cmd, help=renderer.extra.get("cli_help", renderer.summary))
        p.add_argument("config", metavar="CONFIG.json")
        p.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write ('-' = stdout)")
        p.set_defaults(func=_cmd_artefact, renderer=renderer)
    return parser


def _cli_renderers() -> list[Any]:
    from .services.artefacts import served_artefacts

    return sorted((r for r in served_artefacts().values() if r.extra.get("cli")), key=lambda r: r.extra["cli"])


def _cmd_artefact(args: argparse.Namespace) -> int:
    config = load_configuration(args.config)
    body = args.renderer.render(config)
    if args.output == "-":
        sys.stdout.buffer.write(body)
    else:
        Path(args.output).write_bytes(body)
        print(f"pibrick: wrote {args.renderer.name} to {args.output}", file=sys.stderr)
    return 0


# -- pibrick sweep -----------------------------------------------------------


def _add_sweep_command(sub: Any) -> None:
    p = sub.add_parser("sweep", help="steady states of many vehicles at many speeds, as CSV (POST /api/v1/sweeps)")
    p.add_argument("vehicles", metavar="VEHICLES.json", help='a list of Vehicle bodies, or {"vehicles": [...]}')
    p.add_argument("--speeds", required=True, metavar="SPEEDS",
                   help="START:STOP:STEP in m/s (STOP included, e.g. 1:30:0.5) or a comma list (5,10,20)")
    p.add_argument("--steer-deg", type=float, default=2.0, metavar="DEG",
                   help="first-axle steer angle, deg, positive left (default 2)")
    p.add_argument("-o", "--output", default="-", metavar="SWEEP.csv", help="CSV file to write (default '-' = stdout)")
    p.add_argument("--server", default=None, metavar="URL",
                   help="ask the pibrick server at URL (e.g. http://127.0.0.1:8000) instead of computing in process")
    p.add_argument("--token", default=None, metavar="TOKEN",
                   help="bearer token for a --server with authentication on (default PIBRICK_TOKEN)")
    p.add_argument("--chunk", type=int, default=None, metavar="N",
                   help="vehicles per step (default: 100 in process, as many as one request takes with --server)")
    p.add_argument("--no-progress", dest="progress", action="store_const", const=False, default=None,
                   help="no progress bar (default: a bar on stderr from 10,000 points on)")
    p.add_argument("--scale-models", default=None, metavar="MODELS.json",
                   help="one scale-model Vehicle body per vehicle (a list, or {\"vehicles\": [...]}): each pair is "
                   "swept together; the CSV adds the model's speed, the predicted full-size radius and its deviation")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    """The sweep of a vehicles file written as CSV (columns in ``sweeps.CSV_COLUMNS``; empty cells
    where there is no steady state). Invalid input prints the API's messages and exits 2."""
    from .services.sweeps import SweepFileError, load_vehicle_bodies, parse_speeds, run_sweep

    try:
        bodies = load_vehicle_bodies(args.vehicles)
        speeds = parse_speeds(args.speeds)
        if args.chunk is not None and args.chunk < 1:
            raise SweepFileError([f"--chunk must be at least 1, got {args.chunk}"])
        from .settings import Settings

        kw = {"server": args.server, "chunk": args.chunk, "progress": args.progress,
              "token": args.token or Settings().token,
              "scale_models": None if args.scale_models is None else load_vehicle_bodies(args.scale_models)}
        if args.output in (None, "-"):
            rows = run_sweep(bodies, speeds, args.steer_deg, sys.stdout, **kw)
        else:  # written next to the target and renamed at the end: a failed sweep leaves no partial file
            target = Path(args.output)
            part = target.with_name(target.name + ".part")
            try:
                with open(part, "w", encoding="utf-8", newline="") as out:
                    rows = run_sweep(bodies, speeds, args.steer_deg, out, **kw)
                os.replace(part, target)
            finally:
                part.unlink(missing_ok=True)
    except SweepFileError as exc:
        raise ConfigFileError(exc.lines) from None
    if args.output not in (None, "-"):
        where = f"the server at {args.server}" if args.server else "in process"
        print(f"pibrick: wrote {rows} rows ({len(bodies)} vehicles x {len(speeds)} speeds, computed {where}) "
              f"to {args.output}", file=sys.stderr)
    return 0


# -- pibrick users ------------------------------------------------------------


def _add_users_command(sub: Any) -> None:
    p = sub.add_parser("users", help="users and their bearer tokens (PIBRICK_AUTH)")
    users = p.add_subparsers(dest="users_command", required=True, metavar="ACTION")
    q = users.add_parser("add", help="add a user (or renew a revoked one) and print its new token")
    q.add_argument("name", metavar="NAME")
    q.set_defaults(func=_cmd_users_add)
    q = users.add_parser("list", help="list the users (never their tokens)")
    q.set_defaults(func=_cmd_users_list)
    q = users.add_parser("revoke", help="revoke a user's token and end its sessions")
    q.add_argument("name", metavar="NAME")
    q.set_defaults(func=_cmd_users_revoke)


def _open_settings_store() -> Any:
    from .settings import Settings
    from .storage import open_store

    settings = Settings()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    return open_store(settings.database_url, settings.data_dir)


def _cmd_users_add(args: argparse.Namespace) -> int:
    from .services.auth import add_user
    from .storage import UserExists

    with _open_settings_store() as store:
        try:
            user, token = add_user(store, args.name)
        except (ValueError, UserExists) as exc:
            raise ConfigFileError([str(exc)]) from None
    print(token)
    print(f"pibrick: added user {user.name}; send the token above as 'Authorization: Bearer <token>' "
          "or sign in with it on the page (it is shown only this once)", file=sys.stderr)
    return 0


def _cmd_users_list(args: argparse.Namespace) -> int:
    with _open_settings_store() as store:
        for u in store.users():
            state = f"revoked {u.revoked_at}" if u.revoked_at else "active"
            print(f"{u.name}\t{state}\tsince {u.created_at}")
    return 0


def _cmd_users_revoke(args: argparse.Namespace) -> int:
    from .services.auth import revoke_user
    from .storage import NotFound

    with _open_settings_store() as store:
        try:
            revoke_user(store, args.name)
        except NotFound as exc:
            raise ConfigFileError([str(exc.args[0])]) from None
    print(f"pibrick: revoked the token of {args.name} (and ended its sessions)", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns (and as a script exits with) the status: 0 ok, 2 invalid input."""
    from pibrick.core.errors import PibrickError

    from .errors import domain_error_detail, format_detail

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigFileError as exc:
        for line in exc.lines:
            print(f"error: {line}", file=sys.stderr)
        return 2
    except PibrickError as exc:
        for line in format_detail(domain_error_detail(exc, None)):
            print(f"error: {line}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
