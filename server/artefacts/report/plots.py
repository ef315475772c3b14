"""The report's figures: matplotlib SVG, returned as ``data:`` URIs for ``<img>`` tags.

Determinism: every figure is drawn on its own :class:`matplotlib.figure.Figure` with the SVG
canvas (no pyplot, no global figure state), inside ``rc_context`` with a fixed ``svg.hashsalt``
(matplotlib otherwise draws random ids for clip paths) and saved with ``metadata={'Date': None}``;
text stays text (``svg.fonttype = 'none'``: smaller files, WeasyPrint draws it with the page
font). Matplotlib is not thread-safe, so figures are drawn under one lock. In the PDF,
:func:`figure_svg` runs in the report's figure worker process (:mod:`.figure_pool`) on
:func:`figure_inputs`; :func:`report_figures` gives the same SVGs as ``data:`` URIs.

Curves (docs/physics.md sections 4, 7 and 9):

* frequency responses of ``r l/u`` and ``beta`` per rad of first-axle steer over the
  dimensionless frequency ``Omega = omega l/u``, each vehicle at ``omega = Omega u/l``
  (:func:`pibrick.core.models.single_track.frequency_response`);
* steady-state turning radius against speed on full-size axes: the full-size model's ``R(u_f)``
  and the scale model's ``k_l R_s(u_f / k_v)``;
* step-steer responses in dimensionless time ``t u/l``, with tyre lag as the verdict's response
  checks (:func:`pibrick.core.models.lagged.lagged_step_steer`; a vehicle with an axle without
  relaxation length: :func:`pibrick.core.models.single_track.step_steer`, labelled so);
* actuator length against Ackermann angle of the LEGO steering axle
  (:func:`pibrick.core.models.steering_axle.wheel_angles`) over its reachable range.

The two top views (section 2) are drawings, not plots: small SVGs from the autoescaped template
``report/topview.svg.j2``.
"""

from __future__ import annotations

import base64
import io
import math
import threading
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_svg import FigureCanvasSVG
from matplotlib.figure import Figure

__all__ = [
    "FIGURE_LOCK",
    "FULL_STYLE",
    "LEGO_STYLE",
    "MATPLOTLIB_FIGURES",
    "RC",
    "WIDTH_IN",
    "few_ticks",
    "figure_inputs",
    "figure_svg",
    "log_x",
    "report_figures",
    "svg_bytes",
    "svg_data_uri",
    "top_views",
]

#: matplotlib settings of every report figure.
RC = {
    "svg.hashsalt": "pibrick-report",
    "svg.fonttype": "none",
    "font.family": "DejaVu Sans",
    "font.size": 8.0,
    "axes.titlesize": 8.5,
    "axes.labelsize": 8.0,
    "legend.fontsize": 7.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "lines.linewidth": 1.3,
    "axes.prop_cycle": matplotlib.cycler(color=["#1f4e79", "#c55a11", "#548235", "#7030a0"]),
}
#: Matplotlib is not thread-safe: every report figure is drawn holding this lock.
FIGURE_LOCK = threading.Lock()
#: Line styles of the full-size vehicle and of the LEGO model in every figure.
FULL_STYLE = {"color": "#1f4e79", "linestyle": "-"}
LEGO_STYLE = {"color": "#c55a11", "linestyle": "--"}
#: Width of a full-width figure, inches (the page's text width).
WIDTH_IN = 6.7


_SVG_NS = "http://www.w3.org/2000/svg"
_XLINK_NS = "http://www.w3.org/1999/xlink"


def _flatten_svg(data: bytes) -> bytes:
    """matplotlib's SVG without the wrapper groups that only carry an ``id`` and without the RDF
    metadata: the same drawing in about half the elements (WeasyPrint draws SVG node by node)."""
    from xml.etree import ElementTree as ET

    ET.register_namespace("", _SVG_NS)
    ET.register_namespace("xlink", _XLINK_NS)
    root = ET.fromstring(data)
    g_tag, meta_tag = f"{{{_SVG_NS}}}g", f"{{{_SVG_NS}}}metadata"

    def walk(node: ET.Element) -> None:
        out: list[ET.Element] = []
        for child in list(node):
            if child.tag == meta_tag:
                continue
            walk(child)
            if child.tag == g_tag and set(child.attrib) <= {"id"} and not (child.text or "").strip():
                out.extend(list(child))
            else:
                out.append(child)
        for child in list(node):
            node.remove(child)
        node.extend(out)

    walk(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def svg_bytes(fig: Figure) -> bytes:
    """The figure as flattened SVG (deterministic bytes; call inside ``rc_context(RC)``)."""
    buf = io.BytesIO()
    FigureCanvasSVG(fig)
    fig.savefig(buf, format="svg", metadata={"Date": None})
    return _flatten_svg(buf.getvalue())


def svg_data_uri(fig: Figure) -> str:
    """``data:image/svg+xml;base64,...`` of a figure (deterministic bytes)."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg_bytes(fig)).decode("ascii")


def _frequency(m: dict) -> Figure:
    from pibrick.core.models.lagged import lagged_responses

    full, lego, a = m["full"], m["lego"], m["analysis"]
    so = m.get("signoff")
    omega_hat = np.logspace(-2, 1, 160)
    fig = Figure(figsize=(WIDTH_IN, 3.3))
    fig.subplots_adjust(left=0.09, right=0.99, top=0.93, bottom=0.11, hspace=0.12, wspace=0.2)
    axs = fig.subplots(2, 2, sharex=True)
    for v, u, style, label in (
        (full, a.full_speed_mps, FULL_STYLE, f"full size, u = {a.full_speed_mps:.3g} m/s"),
        (lego, a.scale_model_speed_mps, LEGO_STYLE, f"LEGO model, u = {a.scale_model_speed_mps:.3g} m/s"),
    ):
        ell = v.reference_length_m
        fr = lagged_responses(v, u, omega_hat * u / ell)  # with tyre lag, as the verdict's response checks
        axs[0, 0].plot(omega_hat, np.abs(fr.yaw_rate) * ell / u, label=label, **style)
        axs[1, 0].plot(omega_hat, np.degrees(np.unwrap(np.angle(fr.yaw_rate))), **style)
        axs[0, 1].plot(omega_hat, np.abs(fr.sideslip), label=label, **style)
        axs[1, 1].plot(omega_hat, np.degrees(np.unwrap(np.angle(fr.sideslip))), **style)
    for ax in axs.flat:
        log_x(ax, (0.01, 0.1, 1.0, 10.0))
        if so is not None and so.band_high < 10.0:  # the end of the band where both models hold
            ax.axvline(so.band_high, color="0.45", lw=0.8, ls=":")
    axs[0, 0].set_title("yaw rate  r l/u per rad of steer")
    axs[0, 1].set_title("sideslip  \u03b2 per rad of steer")
    axs[0, 0].set_ylabel("magnitude")
    axs[1, 0].set_ylabel("phase [deg]")
    for ax in axs[1]:
        ax.set_xlabel("dimensionless frequency  \u03c9 l/u")
    axs[0, 0].legend(loc="lower left")
    few_ticks(*axs.flat, n=4)
    return fig


def _radius(m: dict) -> Figure:
    from pibrick.core.errors import PibrickError
    from pibrick.core.models.single_track import steady_state

    full, lego, a, config = m["full"], m["lego"], m["analysis"], m["config"]
    k_l, k_v = a.scale_factors.length, a.scale_factors.speed
    speeds = [config.test_speed_mps] + [tc.speed_mps for tc in config.test_cases]
    u_max = max(speeds) * 1.6
    u = np.linspace(u_max / 60.0, u_max, 60)
    d = math.radians(config.steer_deg)
    fig = Figure(figsize=(WIDTH_IN, 2.2))
    fig.subplots_adjust(left=0.08, right=0.99, top=0.9, bottom=0.17)
    ax = fig.subplots()
    for vehicle, conv, style, label in (
        (full, lambda uf: uf, FULL_STYLE, "full-size model  R(u)"),
        (lego, lambda uf: uf / k_v, LEGO_STYLE, "LEGO model scaled up  k_l R_s(u / k_v)"),
    ):
        xs, ys = [], []
        for uf in u:
            try:
                r = steady_state(vehicle, conv(uf), d).turning_radius_m
            except PibrickError:
                continue  # unstable above the critical speed: no steady state
            if r is not None:
                xs.append(uf * 3.6)
                ys.append(abs(r) * (1.0 if vehicle is full else k_l))
        ax.plot(xs, ys, label=label, **style)
    ax.axvline(config.test_speed_mps * 3.6, color="0.4", linewidth=0.8, linestyle=":")
    ax.set_xlabel("full-size speed [km/h]")
    ax.set_ylabel("turning radius [m]")
    ax.set_title(f"steady-state turning radius at first-axle steer {config.steer_deg:g} deg (full-size axes)")
    ax.set_xlim(0, u_max * 3.6)
    top = max((max(line.get_ydata()) for line in ax.get_lines() if len(line.get_ydata()) > 1), default=1.0)
    ax.set_ylim(0, 1.25 * float(top))
    ax.legend(loc="lower left")
    few_ticks(ax)
    return fig


def _step_response(v: Any, u: float, d: float, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Yaw rate and sideslip after a step of ``d``: with tyre lag where every axle has a
    relaxation length (as the verdict's response checks), else the model without lag; and
    whether the lag was modelled."""
    from pibrick.core.models.lagged import lagged_step_steer
    from pibrick.core.models.single_track import step_steer

    if all(a.relaxation_length_m > 0.0 for a in v.axles):
        resp = lagged_step_steer(v, u, d, t_s)
        return resp.yaw_rate_rad_s, resp.sideslip_rad, True
    resp = step_steer(v, u, d, t_s)
    return resp.yaw_rate_rad_s, resp.sideslip_rad, False


def _slowest_time_constant_s(v: Any, u: float) -> float:
    """``1 / min |Re lambda|`` over the modes the step figure draws (the lagged model's when every
    axle has a relaxation length)."""
    from pibrick.core.models.lagged import lagged_state_space
    from pibrick.core.models.single_track import state_space

    a = lagged_state_space(v, u)[0] if all(x.relaxation_length_m > 0.0 for x in v.axles) else state_space(v, u)[0]
    return 1.0 / max(float(np.min(np.abs(np.linalg.eigvals(a).real))), 1e-9)


def _step(m: dict) -> Figure:
    full, lego, a = m["full"], m["lego"], m["analysis"]
    d = a.steer_rad
    # six time constants of the slowest mode in dimensionless time (the tyre lag's modes
    # included: at low speed sigma/u is the slowest), the slower of the two vehicles
    t_end_hat = float(np.clip(max(6.0 * _slowest_time_constant_s(v, u) * u / v.reference_length_m
                                  for v, u in ((full, a.full_speed_mps), (lego, a.scale_model_speed_mps))),
                              0.2, 60.0))
    t_hat = np.linspace(0.0, t_end_hat, 240)
    fig = Figure(figsize=(WIDTH_IN, 2.1))
    fig.subplots_adjust(left=0.07, right=0.99, top=0.89, bottom=0.18, wspace=0.18)
    ax1, ax2 = fig.subplots(1, 2, sharex=True)
    lagged = []
    for v, u, style, label in (
        (full, a.full_speed_mps, FULL_STYLE, "full size"),
        (lego, a.scale_model_speed_mps, LEGO_STYLE, "LEGO model"),
    ):
        ell = v.reference_length_m
        yaw, beta, lag = _step_response(v, u, d, t_hat * ell / u)
        lagged.append(lag)
        ax1.plot(t_hat, yaw * ell / (u * d), label=label if lag else f"{label} (no tyre lag)", **style)
        ax2.plot(t_hat, beta / d, label=label, **style)
    ax1.set_title(f"yaw rate  r l/(u \u03b4)  after a {math.degrees(d):g} deg step"
                  + (", with tyre lag" if all(lagged) else ""))
    ax2.set_title("sideslip  \u03b2/\u03b4")
    for ax in (ax1, ax2):
        ax.set_xlabel("dimensionless time  t u/l")
        ax.set_xlim(0, t_end_hat)
    ax1.legend(loc="lower right")
    few_ticks(ax1, ax2)
    return fig


def _steering(m: dict, data: dict) -> Figure:
    from pibrick.core.models.steering_axle import DEFAULT_LEGO_GEOMETRY, wheel_angles

    rng = m["steering_range"]
    lengths = np.linspace(rng.length_at_min_m, rng.length_at_max_m, 120)
    ack = np.array([wheel_angles(DEFAULT_LEGO_GEOMETRY, float(x)).ackermann_deg for x in lengths])
    fig = Figure(figsize=(WIDTH_IN, 2.4))
    fig.subplots_adjust(left=0.08, right=0.99, top=0.9, bottom=0.17)
    ax = fig.subplots()
    ax.plot(ack, lengths * 1000.0, color="#1f4e79", label="LEGO steering axle (Actuonix L12-EV3-50)")
    ax.axhline(rng.straight_ahead_length_m * 1000.0, color="0.5", linewidth=0.6, linestyle=":")
    ax.axvspan(rng.min_ackermann_deg, rng.max_ackermann_deg, color="#1f4e79", alpha=0.06, label="reachable range")
    marks = [
        (n["module_deg"], n["length_mm"])
        for axle in data["steering"]["axles"]
        for n in axle["needs"]
        if n.get("ok")
    ]
    if marks:
        xs, ys = zip(*sorted({(round(x, 6), round(y, 6)) for x, y in marks}))
        ax.plot(xs, ys, "o", color="#c55a11", markersize=4, label="test cases (steer ratio applied)")
    ax.set_xlabel("Ackermann angle [deg]  (positive = right)")
    ax.set_ylabel("actuator length [mm]")
    ax.set_title("actuator length against Ackermann angle")
    ax.legend(loc="upper left")
    few_ticks(ax)
    return fig


def log_x(ax: Any, decades: tuple[float, ...]) -> None:
    """Log x axis with plain decade labels (matplotlib's default log labels are mathtext, which
    costs most of a figure's drawing time) and no minor ticks."""
    from matplotlib.ticker import FixedFormatter, FixedLocator, NullLocator

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(FixedLocator(list(decades)))
    ax.xaxis.set_major_formatter(FixedFormatter([f"{d:g}" for d in decades]))
    ax.xaxis.set_minor_locator(NullLocator())  # every tick is a handful of SVG nodes to draw
    ax.set_xlim(decades[0], decades[-1])


def few_ticks(*axes: Any, n: int = 5) -> None:
    """At most ``n`` major ticks on the linear axes (fewer SVG nodes for WeasyPrint to draw)."""
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        if ax.get_xscale() == "linear":
            ax.xaxis.set_major_locator(MaxNLocator(n))
        if ax.get_yscale() == "linear":
            ax.yaxis.set_major_locator(MaxNLocator(n))


def _topview(title: str, xlabel: str, lo: float, hi: float, half: float, rects: list, lines: list, cog_x: float,
             ticks: list, labels: list) -> str:
    """A top view as a small hand-written SVG (templates/report/topview.svg.j2): a few dozen nodes
    instead of matplotlib's few hundred, which WeasyPrint draws node by node.

    Model coordinates: x along the vehicle (station, forward to the left), y lateral; ``rects`` are
    ``(x0, y0, x1, y1, fill, stroke)``, ``lines`` ``(x0, y0, x1, y1, stroke, width)``, ``ticks``
    ``(x, [label lines])`` under the drawing, ``labels`` ``(x, y, text)`` inside it.
    """
    from pibrick.server.rendering.templates import render

    width, height, top, bottom = 330.0, 185.0, 20.0, 46.0
    scale = min((width - 16.0) / (hi - lo), (height - top - bottom) / (2.0 * half))
    x_off = (width - (hi - lo) * scale) / 2.0
    y_mid = top + (height - top - bottom) / 2.0

    def X(x: float) -> float:
        return x_off + (x - lo) * scale

    def Y(y: float) -> float:
        return y_mid + y * scale

    def rect(x0, y0, x1, y1, fill, stroke):
        return {"x": X(min(x0, x1)), "y": Y(min(y0, y1)), "w": abs(x1 - x0) * scale, "h": abs(y1 - y0) * scale,
                "fill": fill, "stroke": stroke}

    ctx_lines = [{"x1": X(x0), "y1": Y(y0), "x2": X(x1), "y2": Y(y1), "stroke": c, "width": w, "dash": ""}
                 for x0, y0, x1, y1, c, w in lines]
    base = Y(half) + 4.0
    texts = []
    for x, rows in ticks:
        ctx_lines.append({"x1": X(x), "y1": base, "x2": X(x), "y2": base + 3.0, "stroke": "#333", "width": 0.6, "dash": ""})
        for k, row in enumerate(rows):
            texts.append({"x": X(x), "y": base + 12.0 + 9.5 * k, "anchor": "middle", "size": 9 if k == 0 else 8,
                          "text": row, "fill": "" if k == 0 else "#555"})
    texts += [{"x": X(x), "y": Y(y) + 2.5, "anchor": "middle", "size": 8, "text": t, "fill": "#7a3a0c"} for x, y, t in labels]
    svg = render(
        "report/topview.svg.j2",
        width=width,
        height=height,
        title=title,
        xlabel=xlabel,
        rects=[rect(*r) for r in rects],
        lines=ctx_lines,
        cog={"x": X(cog_x), "y": Y(0.0)},
        texts=texts,
    )
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")


def _top_full(m: dict) -> str:
    config, full = m["config"], m["full"]
    t = config.truck
    front, rear = -t.front_overhang_m, t.chassis_length_m - t.front_overhang_m
    half = t.track_width_m / 2
    d, w = t.wheel_diameter_m, 0.32
    rects = [(front, -0.45, rear, 0.45, "#dde6f0", "#1f4e79"), (front, -half * 1.05, front + 2.0, half * 1.05, "#b4c7dc", "#1f4e79")]
    lines = []
    for ax in full.axles:
        lines.append((ax.station_m, -half, ax.station_m, half, "#444", 0.9))
        rects += [(ax.station_m - d / 2, y - w / 2, ax.station_m + d / 2, y + w / 2, "#333", "#333") for y in (-half, half)]
    ticks = [(ax.station_m, [f"{ax.station_m:.2f}"]) for ax in full.axles]
    return _topview("full size, top view (front left)", "station from the first axle [m]", front - 0.2, rear + 0.2,
                    half + w, rects, lines, full.cog_station_m, ticks, [])


def _top_lego(m: dict) -> str:
    from pibrick.core.lego.build import FRAME_RAIL_OFFSET_MM
    from pibrick.core.lego.catalogue import LEGO_WHEEL_DIAMETER_MM, STUD_MM

    build, lego = m["build"], m["lego"]
    fr = build.frame
    half, d, w = 64.0, LEGO_WHEEL_DIAMETER_MM, 18.0
    rects = [(fr.front_mm, y - 8, fr.rear_mm, y + 8, "#dde6f0", "#1f4e79") for y in (-FRAME_RAIL_OFFSET_MM, FRAME_RAIL_OFFSET_MM)]
    lines, labels = [], []
    for p in build.modules:
        if p.axle_stations_mm:
            for s_mm in p.axle_stations_mm:
                lines.append((s_mm, -half, s_mm, half, "#444", 0.9))
                rects += [(s_mm - d / 2, y - w / 2, s_mm + d / 2, y + w / 2, "#333", "#333") for y in (-half, half)]
        else:
            lo, hi = p.extent_mm
            bw = min(p.spec.width_mm, 2 * half - 24)
            rects.append((lo, -bw / 2, hi, bw / 2, "#f4d9c6", "#c55a11"))
            labels.append(((lo + hi) / 2, bw / 2 - 8, p.id))
    ticks = [(a.station_m * 1000.0, [f"{a.station_m * 1000.0:.0f}", f"{a.station_m * 1000.0 / STUD_MM:.0f} st"]) for a in lego.axles]
    return _topview(f"LEGO model 1:{build.length_scale:g}, top view (front left)", "station [mm / studs]",
                    fr.front_mm - 8, fr.rear_mm + 8, half + w, rects, lines, lego.cog_station_m * 1000.0, ticks, labels)


#: The matplotlib figures of the report, in document order (the top views are template SVGs).
MATPLOTLIB_FIGURES = ("frequency", "radius", "step", "steering")
_MAKERS = {
    "frequency": lambda d: _frequency(d["_model"]),
    "radius": lambda d: _radius(d["_model"]),
    "step": lambda d: _step(d["_model"]),
    "steering": lambda d: _steering(d["_model"], d),
}


def figure_inputs(data: dict) -> dict:
    """The part of :func:`~pibrick.server.artefacts.report.data.report_data`'s dict that the matplotlib figures
    read (picklable: :mod:`.figure_pool` sends it to a worker process)."""
    return {"_model": data["_model"], "steering": data["steering"]}


def figure_svg(data: dict, name: str) -> bytes:
    """One matplotlib figure of :data:`MATPLOTLIB_FIGURES` as SVG bytes (``data`` as
    :func:`figure_inputs` or the whole report data)."""
    with FIGURE_LOCK, matplotlib.rc_context(RC):
        return svg_bytes(_MAKERS[name](data))


def top_views(data: dict) -> dict[str, str]:
    """The two top views (small template SVGs) as ``data:`` URIs."""
    m = data["_model"]
    return {"top_full": _top_full(m), "top_lego": _top_lego(m)}


def report_figures(data: dict) -> dict[str, str]:
    """Every figure of the report as a ``data:`` URI, keyed by name."""
    out = top_views(data)
    for name in MATPLOTLIB_FIGURES:
        out[name] = "data:image/svg+xml;base64," + base64.b64encode(figure_svg(data, name)).decode("ascii")
    return out
