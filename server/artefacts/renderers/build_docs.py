"""Build documents of a configuration: LEGO instructions (HTML, PDF), the LDraw model, the handbook.

* ``instructions``     -> ``text/html; charset=utf-8`` (template ``instructions/instructions.html.j2``; CLI ``pibrick instructions``)
* ``instructions.pdf`` -> ``application/pdf``, the same document through
  :func:`pibrick.server.rendering.pdf.render_pdf`, with the LDraw model and the configuration
  attached (CLI ``pibrick instructions-pdf``)
* ``model.mpd``        -> ``application/x-ldraw``, ``<config>.mpd`` (:mod:`pibrick.core.artefacts.ldraw`; CLI ``pibrick ldraw``)
* ``handbook``         -> ``text/html; charset=utf-8`` (template ``handbook/handbook.html.j2``; CLI ``pibrick handbook``)
* ``handbook.pdf``     -> ``application/pdf`` (CLI ``pibrick handbook-pdf``)

PDF dates: a renderer sees only the configuration (``render(configuration) -> bytes``; the
artefact cache is keyed by content hash, so two revisions with the same content share one PDF).
The one date that is a function of the content alone is a constant: :data:`DOCUMENT_DATE`
(2000-01-01) is written as the creation and modification date of every build document, so the
same configuration gives the same bytes. The revision date is not available to the renderer.

The handbook quotes the ``steeringAlgorithm`` function of the generated RobotC program
(:mod:`.ev3`); when the program cannot be generated it names the function and says why.
"""

from __future__ import annotations

import base64
import concurrent.futures as cf
import datetime as _dt
import math
import re
import threading
from typing import Any

from markupsafe import Markup
from pibrick.core.artefacts.instructions import Instructions, ballast_design, build_instructions
from pibrick.core.artefacts.ldraw import document_name, mpd_for_build
from pibrick.core.config.configuration import Configuration, ModuleKind
from pibrick.core.config.serialization import canonical_json, configuration_to_dict
from pibrick.core.errors import PibrickError
from pibrick.core.lego.build import (
    EV3_LARGE_MOTOR_MAX_RPM,
    EV3_LARGE_MOTOR_RUNNING_RPM,
    LegoBuild,
    lego_build,
)
from pibrick.core.lego.catalogue import LEGO_WHEEL_DIAMETER_MM, part
from pibrick.core.lego.geometry import Design, frame_design, module_design, rgb_of
from pibrick.core.lego.portmap import allocate_ports
from pibrick.core.lego.semitrailer import TRAILER_FRAME_LIFT_MM, lego_semitrailer, trailer_designs
from pibrick.core.models.steering_axle import DEFAULT_LEGO_GEOMETRY, reachable_range
from pibrick.core.signoff import lego_build_at_one_ratio
from pibrick.server.analysis import analyse_configuration
from pibrick.server.rendering.ldraw_library import LdrawLibrary, configured_library
from pibrick.server.rendering.ldraw_pictures import PictureItem, render_design_png, render_parts_png
from pibrick.server.rendering.pdf import collector_paused, render_pdf
from pibrick.server.rendering.templates import render

from . import ev3

__all__ = [
    "DOCUMENT_DATE",
    "LDRAW_MEDIA_TYPE",
    "handbook_context",
    "handbook_pdf_filename",
    "instructions_context",
    "instructions_pdf",
    "instructions_pdf_filename",
    "ldraw_filename",
    "real_pictures",
    "render_handbook_html",
    "render_handbook_pdf",
    "render_instructions_html",
    "render_instructions_pdf",
    "render_ldraw",
    "steering_function_excerpt",
]

#: Creation/modification date of every build-document PDF (module docstring).
DOCUMENT_DATE = _dt.date(2000, 1, 1)
#: Media type of the LDraw model (used by LDraw tools; text, ASCII, LF line endings).
LDRAW_MEDIA_TYPE = "application/x-ldraw"


# ------------------------------------------------------------------------------------------------
# formatting helpers (passed to the templates)
# ------------------------------------------------------------------------------------------------
def _fmt_mm(mm: float) -> str:
    return f"{mm:.0f}" if float(mm).is_integer() else f"{mm:.1f}"


def _fmt_studs(studs: float) -> str:
    return f"{studs:.0f}" if float(studs).is_integer() else f"{studs:.1f}"


def _fmt_station(mm: float) -> str:
    return f"{_fmt_studs(mm / 8.0)} studs ({_fmt_mm(mm)} mm)"


def _swatch(code: int) -> str:
    r, g, b = rgb_of(code)
    return f"#{r:02x}{g:02x}{b:02x}"


def _port_rows(config: Configuration, build: LegoBuild) -> dict[str, Any]:
    try:
        pm = allocate_ports(config, build)
    except PibrickError as e:
        return {"ok": False, "error": e.message, "rows": [], "devices": list(build.devices)}
    return {"ok": True, "error": None, "rows": list(pm.entries), "devices": list(build.devices)}


def _bom_rows(build: LegoBuild) -> list[dict[str, Any]]:
    rows = []
    for line in build.bom:
        lego = part(line.part).lego if line.part != "ballast" else True
        rows.append(
            {
                "part": line.part,
                "name": line.name,
                "quantity": line.quantity,
                "unit_mass_g": line.unit_mass_g,
                "mass_g": line.mass_g,
                "mass_source": line.mass_source,
                "lego": lego,
            }
        )
    return rows


# ------------------------------------------------------------------------------------------------
# instructions
# ------------------------------------------------------------------------------------------------
def _inline_picture(svg: str) -> Markup:
    # the SVG documents come from pibrick.core.artefacts.instructions, which escapes all text it writes
    return Markup(svg)


def _image_picture(svg: str) -> Markup:
    # in the PDF each picture is an <img> of a data: URI (served by SafeURLFetcher): WeasyPrint then
    # parses it as a standalone SVG instead of running the HTML parser and stylesheet over every polygon
    data = base64.b64encode(svg.encode("utf-8")).decode("ascii")
    return Markup('<img class="svg" alt="" src="data:image/svg+xml;base64,') + data + Markup('">')


def _designs(config: Configuration, build: LegoBuild) -> list[Design]:
    """The buildable units in the order of the instructions' modules (frame, modules, trailer)."""
    out = [frame_design(build)]
    for pm in build.modules:
        d = module_design(build, pm)
        if pm.kind == ModuleKind.BALLAST:
            d = ballast_design(d, config.modules[pm.index].ballast_g)
        out.append(d)
    if config.trailer is not None:
        out += list(trailer_designs(lego_semitrailer(config, build)))
    return out


def _png_uri(png: bytes) -> Markup:
    data = base64.b64encode(png).decode("ascii")
    return Markup('<img class="real" alt="" src="data:image/png;base64,') + data + Markup('">')


#: Threads drawing an instruction document's pictures at once. The renderer's numpy work runs
#: without the GIL for the most part: on 2 cores 2 threads drew the ``tractor-semitrailer``
#: preset's 29 step pictures in 0.50 s instead of 0.80 s (8 % more CPU time).
PICTURE_THREADS = 2
_PICTURE_POOL: cf.ThreadPoolExecutor | None = None
_PICTURE_POOL_LOCK = threading.Lock()


def _picture_pool() -> cf.ThreadPoolExecutor:
    global _PICTURE_POOL
    with _PICTURE_POOL_LOCK:
        if _PICTURE_POOL is None:
            _PICTURE_POOL = cf.ThreadPoolExecutor(max_workers=PICTURE_THREADS, thread_name_prefix="pibrick-pictures")
        return _PICTURE_POOL


def real_pictures(config: Configuration, build: LegoBuild, ins: Instructions, lib: LdrawLibrary) -> dict[str, Any]:
    """The instructions' pictures drawn from the parts' real triangles
    (:mod:`pibrick.server.rendering.ldraw_pictures`): ``steps[(unit index, step number)]`` and
    ``assembly``, as ``<img>`` PNG data URIs. The pictures are drawn by :data:`PICTURE_THREADS`
    threads (each picture's bytes do not depend on the order)."""
    designs = _designs(config, build)
    items = [PictureItem(p) for p in designs[0].parts]
    for pm, d in zip(build.modules, designs[1:]):
        items += [PictureItem(p, (pm.station_mm, 0.0, 0.0)) for p in d.parts]
    for d in designs[1 + len(build.modules) :]:
        items += [PictureItem(p, (d.station_mm, 0.0, 0.0)) for p in d.parts]
    pool = _picture_pool()
    assembly = pool.submit(render_parts_png, items, lib, 720, 440)  # the largest first
    jobs = {
        (i, st.number): pool.submit(render_design_png, d.parts, st.number, lib)
        for i, (m, d) in enumerate(zip(ins.modules, designs))
        for st in m.steps
    }
    steps = {key: _png_uri(job.result()) for key, job in jobs.items()}
    return {"steps": steps, "assembly": _png_uri(assembly.result())}


def instructions_context(config: Configuration, *, pdf: bool = False, library: LdrawLibrary | None = None) -> dict[str, Any]:
    """Template context of the instructions (plain data, numbers formatted here).

    ``pdf``: pictures as ``<img>`` data URIs (faster in WeasyPrint) instead of inline SVG.
    ``library``: an LDraw library to draw the pictures from the parts' real triangles
    (:func:`real_pictures`); None: the simplified shapes of :mod:`pibrick.core.artefacts.instructions`.
    """
    build = lego_build(config)
    ins: Instructions = build_instructions(config, build, pictures=library is None)  # real pictures drawn here
    bom = _bom_rows(build)
    real = None if library is None else real_pictures(config, build, ins, library)
    return {
        "real": real,
        "library_files": None if library is None else library.file_count,
        "doc_kind": "LEGO build instructions",
        "ins": ins,
        "scale": f"{build.length_scale:g}",
        "station_of": {r.id: r for r in ins.stations},
        "bom": bom,
        "total_parts": sum(r["quantity"] for r in bom if r["part"] != "ballast"),
        "mass_g": f"{build.bom_mass_g:.0f}",
        "mpd_name": document_name(config),
        "ports": _port_rows(config, build),
        "warnings": [f for f in build.feasibility if f.level != "ok"],
        "pdf": pdf,
        "picture": _image_picture if pdf else _inline_picture,
        "fmt_mm": _fmt_mm,
        "fmt_studs": _fmt_studs,
        "fmt_station": _fmt_station,
        "swatches": sorted({(sp.colour, _swatch(sp.colour)) for m in ins.modules for st in m.steps for sp in st.parts}),
        "trailer_lift_mm": TRAILER_FRAME_LIFT_MM,
    }


def render_instructions_html(config: Configuration) -> bytes:
    with collector_paused():  # as instructions_pdf
        ctx = instructions_context(config, library=configured_library())
        return render("instructions/instructions.html.j2", **ctx).encode("utf-8")


def _attachments(config: Configuration, build: LegoBuild) -> list[tuple[str, bytes, str]]:
    # the LDraw model (ASCII) and the configuration (canonical JSON) travel inside the PDF/A-3
    return [
        (document_name(config), mpd_for_build(config, build).encode("ascii"), "Supplement"),
        ("configuration.json", canonical_json(configuration_to_dict(config)).encode("utf-8"), "Source"),
    ]


def instructions_pdf(config: Configuration, library: LdrawLibrary | None) -> bytes:
    """The instructions as PDF/A-3b with the LDraw model and the configuration attached, the
    pictures drawn from ``library`` (None: the simplified shapes).

    The cyclic garbage collector is paused for the whole render
    (:func:`~pibrick.server.rendering.pdf.collector_paused`): the pictures and the document
    allocate many objects that live until the end, and a full collection pass over the process's
    heap (an LDraw library's caches among it) cost about 0.2 s of a warm render.
    """
    with collector_paused():
        ctx = instructions_context(config, pdf=True, library=library)
        html = render("instructions/instructions.html.j2", **ctx)
        return render_pdf(
            html,
            title=f"{config.name} - LEGO build instructions",
            document_date=DOCUMENT_DATE,
            attachments=_attachments(config, ctx["ins"].build),
        )


def render_instructions_pdf(config: Configuration) -> bytes:
    """The instructions as PDF/A-3b (:func:`instructions_pdf`) with the library of ``LDRAWDIR``."""
    return instructions_pdf(config, configured_library())


def render_ldraw(config: Configuration) -> bytes:
    return mpd_for_build(config, lego_build(config)).encode("ascii")


# ------------------------------------------------------------------------------------------------
# handbook
# ------------------------------------------------------------------------------------------------
_SIG = re.compile(r"^[ \t]*[A-Za-z_][\w \t\*]*?\bsteeringAlgorithm[ \t]*\([^;{]*\)[ \t]*\{?[ \t]*$", re.MULTILINE)


def steering_function_excerpt(program: str) -> str | None:
    """The definition of ``steeringAlgorithm`` in a RobotC program with the comment block above it.

    Returns the text from the first line of the comment right above the definition to the
    function's closing brace (braces counted), or None when the program has no such definition.
    """
    m = _SIG.search(program)
    if m is None:
        return None
    lines = program[: m.start()].split("\n")[:-1]
    start = len(lines)
    in_block = False
    while start > 0:
        ln = lines[start - 1].strip()
        if in_block:
            start -= 1
            if ln.startswith("/*"):
                in_block = False
            continue
        if ln.startswith("//"):
            start -= 1
        elif ln.endswith("*/"):
            start -= 1
            in_block = not ln.startswith("/*")
        else:
            break
    head = "\n".join(lines[start:])
    rest = program[m.start() :]
    depth, end, seen = 0, None, False
    for i, ch in enumerate(rest):
        if ch == "{":
            depth += 1
            seen = True
        elif ch == "}":
            depth -= 1
            if seen and depth == 0:
                end = i + 1
                break
    if end is None:
        return None
    body = rest[:end]
    return (head + "\n" + body).strip("\n") if head else body


def _robotc_program(config: Configuration) -> tuple[str | None, str | None]:
    """(program text, reason it is missing)."""
    try:
        return ev3.render_robotc(config).decode("utf-8"), None
    except PibrickError as e:
        return None, e.message
    except Exception as e:  # noqa: BLE001 - e.g. a missing program template: say so in the handbook
        return None, f"the RobotC program could not be generated ({type(e).__name__})"


def _g(v: float, digits: int = 4) -> str:
    if not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}"


def handbook_context(config: Configuration) -> dict[str, Any]:
    """Template context of the handbook (plain data, numbers formatted here)."""
    build, _ = lego_build_at_one_ratio(config)  # the model speed of the one speed ratio (trailer included)
    a = analyse_configuration(config)
    sf = a["scale_factors"]
    k_l, k_t, k_v = float(sf["length"]), float(sf["time"]), float(sf["speed"])
    k_r, k_a = float(sf["yaw_rate"]), float(sf["lateral_acceleration"])
    ss_m = a["scale_model"]["steady_state"]
    ss_f = a["full_size"]["steady_state"]
    conversions = [
        ("Time", "s", "s", "k_t", k_t, "t_full = k_t * t_model"),
        ("Speed", "m/s", "m/s", "k_v", k_v, "u_full = k_v * u_model"),
        ("Yaw rate", "rad/s (or deg/s)", "rad/s (or deg/s)", "1/k_t", k_r, "r_full = r_model / k_t"),
        ("Turning radius, lengths", "m", "m", "k_l", k_l, "R_full = k_l * R_model"),
        ("Lateral acceleration", "m/s^2", "m/s^2", "k_v^2 / k_l", k_a, "a_full = (k_v^2 / k_l) * a_model"),
        ("Steer angles, sideslip", "deg", "deg", "1", 1.0, "angles are dimensionless: not scaled"),
    ]
    example = {
        "yaw_model": _g(float(ss_m["yaw_rate_rad_s"])),
        "yaw_scaled": _g(float(ss_m["yaw_rate_rad_s"]) * k_r),
        "yaw_full": _g(float(ss_f["yaw_rate_rad_s"])),
        "radius_model": _g(float(ss_m["turning_radius_m"])),
        "radius_scaled": _g(float(ss_m["turning_radius_m"]) * k_l),
        "radius_full": _g(float(ss_f["turning_radius_m"])),
        "speed_model": _g(float(a["scale_model_speed_mps"])),
        "speed_full": _g(float(a["full_size"]["speed_mps"])),
    }
    # limits: actuator stroke and steer angles
    g = DEFAULT_LEGO_GEOMETRY
    rr = reachable_range(g)
    stroke = g.actuator_stroke_m
    steer_checks = [f for f in build.feasibility if f.code == "steer_angle"]
    steered = [
        {"id": pm.id, "name": pm.spec.name, "ratio": f"{config.modules[pm.index].steer_ratio:g}"}
        for pm in build.modules
        if pm.spec.steered
    ]
    speed_check = build.check("drive_speed")
    wheel_circ_m = math.pi * LEGO_WHEEL_DIAMETER_MM / 1000.0
    motor_limit_mps = EV3_LARGE_MOTOR_RUNNING_RPM / config.drive_gear_ratio / 60.0 * wheel_circ_m
    program, missing = _robotc_program(config)
    excerpt = steering_function_excerpt(program) if program else None
    if program is not None and excerpt is None:
        missing = "the generated RobotC program has no steeringAlgorithm definition"
    return {
        "doc_kind": "steering-algorithm handbook",
        "name": config.name,
        "scale": f"{build.length_scale:g}",
        "k": {"l": _g(k_l), "t": _g(k_t), "v": _g(k_v), "r": _g(k_r), "a": _g(k_a)},
        "conversions": [
            {"quantity": q, "model_unit": mu, "full_unit": fu, "symbol": s, "factor": _g(v), "rule": r}
            for q, mu, fu, s, v, r in conversions
        ],
        "example": example,
        "test_speed_full": _g(config.test_speed_mps),
        "steer_deg": _g(config.steer_deg),
        "excerpt": excerpt,
        "program_missing": missing,
        "ports": _port_rows(config, build),
        "steered": steered,
        "steer_checks": steer_checks,
        "range": {
            "min_deg": f"{rr.min_ackermann_deg:.1f}",
            "max_deg": f"{rr.max_ackermann_deg:.1f}",
            "min_limit": rr.min_limit,
            "max_limit": rr.max_limit,
            "stroke_mm": None if stroke is None else (f"{stroke[0] * 1000:.1f}", f"{stroke[1] * 1000:.1f}"),
            "straight_mm": f"{rr.straight_ahead_length_m * 1000:.1f}",
        },
        "speed": {
            "check": speed_check,
            "running_rpm": f"{EV3_LARGE_MOTOR_RUNNING_RPM:g}",
            "max_rpm": f"{EV3_LARGE_MOTOR_MAX_RPM:g}",
            "gear": f"{config.drive_gear_ratio:g}",
            "wheel_mm": f"{LEGO_WHEEL_DIAMETER_MM:g}",
            "limit_mps": f"{motor_limit_mps:.3f}",
            "limit_full_mps": f"{motor_limit_mps * k_v:.2f}",
            "limit_full_kmh": f"{motor_limit_mps * k_v * 3.6:.1f}",
            "model_speed_mps": f"{build.scale_model_speed_mps:.3f}",
        },
        "warnings": [f for f in build.feasibility if f.level != "ok"],
    }


def render_handbook_html(config: Configuration) -> bytes:
    return render("handbook/handbook.html.j2", **handbook_context(config)).encode("utf-8")


def render_handbook_pdf(config: Configuration) -> bytes:
    html = render("handbook/handbook.html.j2", **handbook_context(config))
    return render_pdf(html, title=f"{config.name} - steering-algorithm handbook", document_date=DOCUMENT_DATE)


def ldraw_filename(config: Configuration) -> str:
    """File name of the LDraw model: ``<config>.mpd``."""
    return document_name(config)


def instructions_pdf_filename(config: Configuration) -> str:
    """File name of the instructions PDF: ``<config>-instructions.pdf``."""
    return _pdf_name(config, "-instructions.pdf")


def handbook_pdf_filename(config: Configuration) -> str:
    """File name of the handbook PDF: ``<config>-handbook.pdf``."""
    return _pdf_name(config, "-handbook.pdf")


def _pdf_name(config: Configuration, suffix: str) -> str:
    return document_name(config)[: -len(".mpd")] + suffix
