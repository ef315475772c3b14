"""Report section "Semitrailer": data and figure for ``templates/report/_trailer.html.j2``.

:func:`trailer_data` returns None for a configuration without a trailer (nothing is computed
then) and otherwise the plain values of :func:`pibrick.core.combination.analyse_combination`
formatted with the report's digits (:data:`.format.DIGITS`): the trailer data of
both scales side by side (given / estimated), the combination Pi groups, the scale-model speed over
all stiffness groups, the off-tracking table (full size m, LEGO mm, LEGO scaled up by ``k_l``),
stability and the steady state at the test manoeuvre, and one figure: the dimensionless frequency
responses of the articulation angle and the trailer yaw rate of both combinations (docs/physics.md
sections 6.4 and 6.6), drawn with the helpers of :mod:`.plots` (same rc, lock, styles, SVG data URI).
Raw floats are kept under ``values`` keys for tests.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib
from matplotlib.figure import Figure

from .format import fmt, pct, tag
from .plots import FIGURE_LOCK, FULL_STYLE, LEGO_STYLE, RC, WIDTH_IN, few_ticks, log_x, svg_data_uri

__all__ = ["trailer_data", "trailer_figure"]


def _dev(full: float, scale: float) -> str:
    if full is None or scale is None:
        return "-"
    if abs(full) < 1e-12:
        return fmt(scale - full, 3) + " (abs.)"
    return pct((scale - full) / full)


def trailer_figure(ca: Any) -> Figure:
    """Articulation angle ``theta`` and trailer yaw rate ``r_2 l_1/u`` per rad of first-axle steer
    against ``omega l_1/u``, both combinations at their own speeds (magnitude and phase)."""
    fig = Figure(figsize=(WIDTH_IN, 3.3))
    fig.subplots_adjust(left=0.09, right=0.99, top=0.93, bottom=0.11, hspace=0.12, wspace=0.2)
    axs = fig.subplots(2, 2, sharex=True)
    for r, style, label in (
        (ca.full_size, FULL_STYLE, f"full size, u = {ca.full_speed_mps:.3g} m/s"),
        (ca.scale_model, LEGO_STYLE, f"LEGO model, u = {ca.scale_model_speed_mps:.3g} m/s"),
    ):
        resp = r.response
        w = resp.dimensionless_frequency
        axs[0, 0].plot(w, resp.articulation_magnitude, label=label, **style)
        axs[1, 0].plot(w, resp.articulation_phase_deg, **style)
        axs[0, 1].plot(w, resp.trailer_yaw_rate_magnitude, label=label, **style)
        axs[1, 1].plot(w, resp.trailer_yaw_rate_phase_deg, **style)
    for ax in axs.flat:
        log_x(ax, (0.01, 0.1, 1.0, 10.0))
        ax.axvline(ca.band_high, color="#555555", linewidth=0.8, linestyle=":")  # the band's end (the verdict's)
    axs[0, 0].set_title("articulation  \u03b8 per rad of steer")
    axs[0, 1].set_title("trailer yaw rate  r\u2082 l\u2081/u per rad of steer")
    axs[0, 0].set_ylabel("magnitude")
    axs[1, 0].set_ylabel("phase [deg]")
    for ax in axs[1]:
        ax.set_xlabel("dimensionless frequency  \u03c9 l\u2081/u")
    axs[0, 0].legend(loc="lower left")
    few_ticks(*axs.flat, n=4)
    return fig


def _off_rows(ca: Any) -> list[dict[str, Any]]:
    k_l = ca.length_scale
    of, os_ = ca.full_size.off_tracking, ca.scale_model.off_tracking
    rows = []
    for label, attr in (
        ("Tractor effective rear axle radius R_1", "tractor_radius_m"),
        ("Hitch radius R_h", "hitch_radius_m"),
        ("Trailer effective axle radius R_2", "trailer_radius_m"),
        ("Off-tracking R_1 \u2212 R_2", "off_tracking_m"),
    ):
        f = None if of is None else getattr(of, attr)
        s = None if os_ is None else getattr(os_, attr)
        up = None if s is None else k_l * s
        rows.append(
            {
                "quantity": label,
                "full": fmt(f, unit="m"),
                "lego": fmt(None if s is None else s * 1000.0, unit="mm"),
                "scaled": fmt(up, unit="m"),
                "dev": _dev(f, up),
                "values": {"full": f, "lego_m": s, "scaled_up": up},
            }
        )
    th_f = None if of is None else math.degrees(of.articulation_rad)
    th_s = None if os_ is None else math.degrees(os_.articulation_rad)
    rows.append(
        {
            "quantity": "Articulation angle \u03b8",
            "full": fmt(th_f, unit="deg"),
            "lego": fmt(th_s, unit="deg"),
            "scaled": fmt(th_s, unit="deg"),
            "dev": _dev(th_f, th_s),
            "values": {"full": th_f, "lego_m": th_s, "scaled_up": th_s},
        }
    )
    return rows


def _unit_rows(config: Any, ca: Any) -> list[dict[str, Any]]:
    tr = config.trailer
    lt = ca.lego_trailer
    full = ca.full_size.combination.trailer
    lego = ca.scale_model.combination.trailer
    given_c = tr.cornering_stiffness_n_per_rad is not None
    rows = [
        {"quantity": "Mass m_2", "full": fmt(full.mass_kg, unit="kg"), "full_tag": "given",
         "lego": fmt(lego.mass_kg * 1000.0, unit="g"), "lego_tag": "estimated"},
        {"quantity": "Yaw inertia I_2", "full": fmt(full.yaw_inertia_kgm2, unit="kg m\u00b2"), "full_tag": "given",
         "lego": fmt(lego.yaw_inertia_kgm2 * 1e4, unit="kg cm\u00b2"), "lego_tag": "estimated"},
        {"quantity": "CoG behind the kingpin d", "full": fmt(full.cog_offset_m, unit="m"), "full_tag": "given",
         "lego": fmt(lego.cog_offset_m * 1000.0, unit="mm"), "lego_tag": "estimated"},
    ]
    for j, (ef, es, ex) in enumerate(zip(full.axle_offsets_m, lt.axle_offsets_mm, lt.axle_offsets_exact_mm), start=1):
        rows.append(
            {"quantity": f"Axle {j} behind the kingpin e_{j} (LEGO unsnapped {fmt(ex, 4)} mm)", "full": fmt(ef, unit="m"),
             "full_tag": "given", "lego": fmt(es, unit="mm"), "lego_tag": "built"}
        )
    for j, (cf, cs) in enumerate(zip(full.cornering_stiffness_n_per_rad, lego.cornering_stiffness_n_per_rad), start=1):
        rows.append(
            {"quantity": f"Axle {j} cornering stiffness C_2.{j}", "full": fmt(cf / 1000.0, unit="kN/rad"),
             "full_tag": tag(given_c), "lego": fmt(cs, unit="N/rad"), "lego_tag": "estimated"}
        )
    f_res, s_res = ca.full_size, ca.scale_model
    rows += [
        {"quantity": "Kingpin load F_k", "full": fmt(_kingpin_n(full) / 1000.0, unit="kN"), "full_tag": "estimated",
         "lego": fmt(lt.kingpin_load_n, unit="N"), "lego_tag": "estimated"},
        {"quantity": "Effective trailer wheelbase L_2", "full": fmt(f_res.trailer_wheelbase_m, unit="m"),
         "full_tag": "estimated", "lego": fmt(s_res.trailer_wheelbase_m * 1000.0, unit="mm"), "lego_tag": "estimated"},
        {"quantity": "Hitch ahead of the tractor's effective rear axle c", "full": fmt(f_res.hitch_offset_m, unit="m"),
         "full_tag": "estimated", "lego": fmt(s_res.hitch_offset_m * 1000.0, unit="mm"), "lego_tag": "estimated"},
        {"quantity": "Effective tractor wheelbase L_1", "full": fmt(f_res.tractor_wheelbase_m, unit="m"),
         "full_tag": "estimated", "lego": fmt(s_res.tractor_wheelbase_m * 1000.0, unit="mm"), "lego_tag": "estimated"},
    ]
    return rows


def _kingpin_n(trailer: Any) -> float:
    """``F_k = m_2 g (e_bar - d) / e_bar`` (the lever rule of :mod:`pibrick.core.models.articulated`)."""
    from pibrick.core.models.vehicle import G

    e_bar = sum(trailer.axle_offsets_m) / len(trailer.axle_offsets_m)
    return trailer.mass_kg * G * (e_bar - trailer.cog_offset_m) / e_bar


def _stability(ca: Any) -> list[dict[str, Any]]:
    rows = []
    for label, r, k_v in (("Full size", ca.full_size, 1.0), ("LEGO model", ca.scale_model, ca.speed_scale)):
        ss, cs = r.steady_state, r.critical_speed
        rows.append(
            {
                "vehicle": label,
                "speed": fmt(r.speed_mps, unit="m/s"),
                "stable": "stable" if r.stable else "unstable",
                "critical": "none up to " + fmt(r.critical_speed_search_mps, 3, "m/s") if cs is None
                else f"{fmt(cs.speed_mps, unit='m/s')} ({cs.mode})",
                "critical_full": "-" if cs is None else fmt(cs.speed_mps * k_v, unit="m/s"),
                "yaw_rate": "-" if ss is None else fmt(ss.yaw_rate_rad_s, unit="rad/s"),
                "yaw_rate_dimless": "-" if ss is None else fmt(ss.yaw_rate_rad_s * r.tractor_reference_length_m / r.speed_mps),
                "articulation": "-" if ss is None else fmt(math.degrees(ss.articulation_rad), unit="deg"),
                "off_tracking": "-" if ss is None else fmt(ss.off_tracking_m / r.tractor_reference_length_m),
                "values": {
                    "yaw_rate_rad_s": None if ss is None else ss.yaw_rate_rad_s,
                    "articulation_rad": None if ss is None else ss.articulation_rad,
                },
            }
        )
    return rows


def trailer_data(config: Any, build: Any) -> dict[str, Any] | None:
    """The "Semitrailer" section of the report of ``config`` (None without a trailer).

    Parameters
    ----------
    config : pibrick.core.config.configuration.Configuration
    build : pibrick.core.lego.build.LegoBuild
        ``lego_build(config)`` (the report has it already).

    Raises
    ------
    PibrickError
        Whatever :func:`pibrick.core.combination.analyse_combination` raises.
    """
    if config.trailer is None:
        return None
    from pibrick.core.combination import analyse_combination

    ca = analyse_combination(config, build)
    pi_rows = [
        {
            "name": g.name,
            "expression": g.expression,
            "full": fmt(g.full_size),
            "scale": fmt(g.scale_model),
            "deviation": _dev(g.full_size, g.scale_model),
            "bad": abs(g.deviation) > 0.05,
        }
        for g in ca.pi_groups
    ]
    n_c = sum(1 for g in ca.pi_groups if g.name.startswith("Pi_C"))
    worst = max((g for g in ca.pi_groups if g.name.startswith("Pi_C")), key=lambda g: abs(g.deviation))
    gaps = [
        {
            "output": {"tractor_yaw_rate": "tractor yaw rate r_1 l_1/u", "trailer_yaw_rate": "trailer yaw rate r_2 l_1/u",
                       "articulation": "articulation angle \u03b8"}[g.output],
            "magnitude": pct(g.magnitude),
            "magnitude_at": fmt(g.magnitude_at, 3),
            "phase": fmt(g.phase_deg, 3, "deg"),
            "phase_at": fmt(g.phase_at, 3),
        }
        for g in ca.response_gaps
    ]
    with FIGURE_LOCK, matplotlib.rc_context(RC):
        figure = svg_data_uri(trailer_figure(ca))
    return {
        "name": config.trailer.name,
        "axles": len(config.trailer.axle_offsets_m),
        "speed": {
            "full": fmt(ca.full_speed_mps, unit="m/s"),
            "scale": fmt(ca.scale_model_speed_mps, unit="m/s"),
            "k_v": fmt(ca.speed_scale),
            "k_l": fmt(ca.length_scale),
            "groups": n_c,
            "worst_name": worst.name,
            "worst": pct(worst.deviation),
            "steer": fmt(math.degrees(ca.steer_rad), 3, "deg"),
            "ballast": fmt(ca.ballast_to_match_mass_ratio_g, 3, "g"),
        },
        "units": _unit_rows(config, ca),
        "pi_groups": pi_rows,
        "off_tracking": _off_rows(ca),
        "stability": _stability(ca),
        "gaps": gaps,
        "figure": figure,
        "parts": [{"part": n, "quantity": q} for n, q in ca.lego_trailer.parts],
        "assumptions": list(ca.notes) + list(ca.assumptions),
        "values": {
            "scale_model_speed_mps": ca.scale_model_speed_mps,
            "speed_scale": ca.speed_scale,
            "lego_trailer_mass_kg": ca.lego_trailer.mass_kg,
            "ballast_g": ca.ballast_to_match_mass_ratio_g,
        },
    }
