"""The LEGO semitrailer in the 3D scene, behind the fifth wheel, under ``/trailer/...``.

:func:`trailer_primitives` lays out the parts of :func:`pibrick.core.lego.semitrailer.lego_semitrailer`
as :mod:`pibrick.core.lego.geometry` primitives in chassis geometry coordinates (x = LEGO station from
the tractor's first axle, rear; y left; z up; mm), straight behind the tractor (articulation 0):

* ``/trailer/axle<j>/p<i>``  each trailer axle: the catalogue's rigid axle module (its own part
  primitives) at ``kingpin + e_j``, and its two upright hanger beams (``hanger_l``, ``hanger_r``);
* ``/trailer/frame/p<i>``   the two rails' beams (both layers) and the end beams, at the trailer
  frame height (:data:`~pibrick.core.lego.semitrailer.TRAILER_FRAME_LIFT_MM` above the
  tractor's rails);

the primitives of the designs the LDraw model and the instructions build
(:func:`~pibrick.core.lego.semitrailer.trailer_designs`, :func:`~pibrick.core.lego.geometry.design_primitives`);
* ``/trailer/kingpin/p<i>`` the kingpin plate and the kingpin (an axle pin, a vertical cylinder)
  at the fifth wheel's station.

Frame pins are not drawn (hundreds of tiny boxes for no visible gain). :func:`draw_trailer` adds
the primitives to a viser scene with the scene's own drawing helper and returns the handles.

With an LDraw library the scene draws the same parts as their real meshes instead
(:func:`trailer_part_groups`: ``/trailer/frame``, ``/trailer/kingpin`` and ``/trailer/axle<j>``,
one node per group, the parts of each merged per colour by the scene, :mod:`.meshes`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pibrick.core.errors import PibrickError
from pibrick.core.lego.geometry import Box, Cylinder, PlacedPart, Primitive, design_primitives
from pibrick.core.lego.semitrailer import LegoSemitrailer, lego_semitrailer, trailer_designs

__all__ = ["draw_trailer", "trailer_part_groups", "trailer_primitives"]

_PIN = "2780"
_KINGPIN_PLATE = "64179"
_KINGPIN = "43093"
_HANGER_PART = "32524"


def _shift(prim: Primitive, dx: float) -> Primitive:
    c = prim.centre_mm
    centre = (c[0] + dx, c[1], c[2])
    if isinstance(prim, Box):
        return Box(prim.part, centre, prim.size_mm, prim.colour_rgb, prim.ldraw_colour, prim.step)
    return Cylinder(prim.part, centre, prim.radius_mm, prim.length_mm, prim.axis, prim.colour_rgb, prim.ldraw_colour, prim.step)


def trailer_primitives(lt: LegoSemitrailer) -> tuple[tuple[str, Primitive], ...]:
    """``(scene name, primitive)`` of every drawn part of the LEGO semitrailer (module docstring):
    the primitives of :func:`~pibrick.core.lego.semitrailer.trailer_designs`, the designs the LDraw
    model and the instructions build, shifted to the kingpin's station."""
    designs = trailer_designs(lt)
    out: list[tuple[str, Primitive]] = []
    frame = designs[0]
    n = 0
    for p, prim in zip(frame.parts, design_primitives(frame)):
        if p.part == _PIN:
            continue  # frame pins are not drawn
        if p.part in (_KINGPIN_PLATE, _KINGPIN):
            out.append((f"/trailer/kingpin/p{0 if p.part == _KINGPIN_PLATE else 1}", _shift(prim, frame.station_mm)))
            continue
        out.append((f"/trailer/frame/p{n}", _shift(prim, frame.station_mm)))
        n += 1
    for j, d in enumerate(designs[1:], start=1):
        for i, (p, prim) in enumerate(zip(d.parts, design_primitives(d))):
            name = f"/trailer/axle{j}/p{i}"
            if p.part == _HANGER_PART and p.step == d.steps[-1].number:
                name = f"/trailer/axle{j}/hanger_{'l' if p.z_mm < 0 else 'r'}"
            out.append((name, _shift(prim, d.station_mm)))
    return tuple(out)


def trailer_part_groups(lt: LegoSemitrailer) -> tuple[tuple[str, tuple[tuple[PlacedPart, tuple[float, float, float]], ...]], ...]:
    """``(scene node name, ((part, offset_mm), ...))`` of the parts :func:`trailer_primitives`
    draws, grouped by node (``/trailer/frame``, ``/trailer/kingpin``, ``/trailer/axle<j>``);
    ``offset_mm`` shifts a design's parts (catalogue frame) to its station on the chassis."""
    designs = trailer_designs(lt)
    frame = designs[0]
    shift = (frame.station_mm, 0.0, 0.0)
    rails = tuple((p, shift) for p in frame.parts if p.part not in (_PIN, _KINGPIN_PLATE, _KINGPIN))
    kingpin = tuple((p, shift) for p in frame.parts if p.part in (_KINGPIN_PLATE, _KINGPIN))
    out = [("/trailer/frame", rails), ("/trailer/kingpin", kingpin)]
    for j, d in enumerate(designs[1:], start=1):
        out.append((f"/trailer/axle{j}", tuple((p, (d.station_mm, 0.0, 0.0)) for p in d.parts)))
    return tuple(out)


def draw_trailer(
    scene: Any, config: Any, build: Any, add_primitive: Callable[..., Any],
    add_parts: Callable[..., Any] | None = None,
) -> list[Any]:
    """Draw the configuration's LEGO semitrailer (nothing without a trailer); returns the handles.

    ``add_primitive(scene, name, primitive)`` is the scene's drawing helper
    (:func:`pibrick.web.scene.scene._add_primitive`); with ``add_parts(scene, name, parts)`` (the
    scene's real-mesh helper) the groups of :func:`trailer_part_groups` are drawn with it instead.
    A trailer the core cannot build
    (:class:`~pibrick.core.errors.PibrickError`, e.g. axles too close on the LEGO grid) is not
    drawn; the analysis reports the reason.
    """
    if config.trailer is None:
        return []
    try:
        lt = lego_semitrailer(config, build)
    except PibrickError:
        return []
    if add_parts is not None:
        return [add_parts(scene, name, parts) for name, parts in trailer_part_groups(lt)]
    return [add_primitive(scene, name, prim) for name, prim in trailer_primitives(lt)]
