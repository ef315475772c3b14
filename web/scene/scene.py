"""The 3D scene of one browser client: the LEGO build, the full-size ghost, drag handles and a GUI.

Scene frame
-----------
Scene units are **metres of the LEGO model** (1 unit = 1000 LEGO mm). ``x`` is the LEGO station
(rearward from the first axle, docs/physics.md section 1), ``y`` to the right, ``z`` up: the geometry
frame of :mod:`pibrick.core.lego.geometry` (rear, left, up; left-handed) with ``y`` mirrored so that
(rear, right, up) is right-handed for the viewer. The model is symmetric about its centre line.

Scene tree
----------
``/chassis/<module id>``       transform controls of a module (x only), its parts as children
``/frame/...``                 frame beams, end beams and pins (:func:`~pibrick.core.lego.geometry.frame_primitives`)
``/trailer/...``               the LEGO semitrailer behind the fifth wheel (:mod:`.trailer`)
``/ghost/...``                 the full-size truck scaled down by ``k_l``: chassis outline and wheels
``/grid``, ``/axes``, ``/ticks`` stud grid (8 mm cells), axes and station ticks every 80 mm

Parts: real meshes or shapes
----------------------------
With an LDraw library (``LDRAWDIR``, the setting the instruction pictures use; the session's
``library``) every placed part is drawn as its real mesh (:mod:`.meshes`: the pictures' geometry,
in the part's colour), merged per scene node and colour: ``/chassis/<id>/parts/c<k>`` (and
``/chassis/<id>/motor/parts/c<k>`` for a drive axle's motor), ``/frame/beams/c<k>``, one node
per frame pin ``/frame/pin_<x>_<y>/c<k>``, ``/trailer/<group>/c<k>``. Without one the simplified
shapes of :mod:`pibrick.core.lego.geometry` are drawn (``/chassis/<id>/p<j>``, ``/frame/p<i>``).
Either way a module's parts move with its transform controls as one node, and the panel's
"Parts" line says which is drawn. With a library the panel's "Parts" choice switches to the
shapes and back (:meth:`SceneSession.set_parts`): in a browser without a GPU (software WebGL)
the real meshes, about 190,000 triangles for the ``6x2-tag`` preset, draw about one frame a
second where the shapes draw thirty (``bench/bench_scene_fps.py``). The camera's extent and the ground come from the parts'
envelopes (the catalogue's LDraw bounding boxes) in both cases.

Drag rules (the callbacks only call the core)
---------------------------------------------
A module's requested ``x`` (any pose a client sends: the server is not protected by the gizmo's
axis lock) is snapped to the 8 mm grid (:func:`~pibrick.core.lego.build.snap_mm`), turned into the
full-size station ``station_m = lego_mm / 1000 * k_l`` and checked with
:func:`~pibrick.core.lego.build.check_layout`. The module walks there in 8 mm steps from its last valid
position and stops before the first refused one (overlap or beyond the chassis end), the pose is
written back to the handle and the core's reason is shown. On release (``phase == "end"``) the
position is saved as a new revision through the store's compare-and-swap, with the same check
as the REST API (:func:`~pibrick.server.services.configurations.save_configuration`).
"""

from __future__ import annotations

import math
import sys
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from pibrick.core.config.configuration import Configuration, ModuleKind
from pibrick.core.config.presets import list_presets, preset_configuration
from pibrick.core.config.serialization import configuration_from_dict, configuration_to_dict
from pibrick.core.errors import PibrickError
from pibrick.core.lego.build import check_layout, drive_motor_offset_mm, lego_build, snap_mm
from pibrick.core.lego.catalogue import STUD_MM
from pibrick.core.lego.geometry import (
    Box,
    Cylinder,
    build_primitives,
    catalogue_to_geometry,
    frame_design,
    frame_primitives,
    module_design,
    part_primitive,
)
from pibrick.server.analysis import analyse_configuration
from pibrick.server.rendering.ldraw_library import LdrawLibrary
from pibrick.server.services.configurations import save_configuration, stored_configuration
from pibrick.server.services.jobs import JobRunner
from pibrick.server.storage import ConfigurationStore, NotFound, RevisionConflict

from .meshes import merged_meshes
from .preview import BallastPreview
from .trailer import draw_trailer

__all__ = [
    "ADDABLE_KINDS",
    "MM",
    "PARTS_CHOICES",
    "DragOutcome",
    "SceneSession",
    "cylinder_mesh",
    "limit_position_mm",
    "module_node_name",
    "moved_configuration",
    "parts_note",
    "results_markdown",
    "station_m_of",
    "yaw_rate_response",
]

#: Scene units per LEGO millimetre (the scene is in metres of the model).
MM = 1e-3
#: Module kinds the GUI can add, with the steer ratio a new one gets (a steer axle needs k != 0).
ADDABLE_KINDS: dict[str, float] = {
    ModuleKind.TAG_AXLE.value: 0.0,
    ModuleKind.PUSHER_AXLE.value: 0.0,
    ModuleKind.DRIVE_AXLE.value: 0.0,
    ModuleKind.STEER_AXLE.value: 0.8,
    ModuleKind.BATTERY.value: 0.0,
    ModuleKind.BALLAST.value: 0.0,
}
_GHOST_RGB = (70, 130, 220)
_MAX_WALK_STEPS = 400  # 3.2 m of LEGO model: more than any chassis
_DIMENSIONLESS_FREQ = np.logspace(-2, 2, 81)  # omega l / u


# ------------------------------------------------------------------------------------------------
# pure helpers
# ------------------------------------------------------------------------------------------------
def module_node_name(module_id: str) -> str:
    """Scene-tree name of a module's transform controls: ``/chassis/<module id>``."""
    return f"/chassis/{module_id}"


def station_m_of(lego_mm: float, length_scale: float) -> float:
    """Full-size station of a LEGO position: ``lego_mm / 1000 * k_l`` (m)."""
    return lego_mm / 1000.0 * length_scale


def moved_configuration(config: Configuration, module_id: str, lego_mm: float, length_scale: float) -> Configuration:
    """``config`` with module ``module_id`` at the full-size station of ``lego_mm``.

    Raises ``KeyError`` for an unknown module id and the core's domain errors for a configuration
    the core refuses (the layout is *not* checked here: :func:`limit_position_mm`).
    """
    doc = configuration_to_dict(config)
    for m in doc["modules"]:
        if m["id"] == module_id:
            m["station_m"] = station_m_of(lego_mm, length_scale)
            break
    else:
        raise KeyError(module_id)
    return configuration_from_dict(doc)


def _layout_error(config: Configuration, module_id: str, lego_mm: float, k: float) -> str | None:
    try:
        check_layout(moved_configuration(config, module_id, lego_mm, k))
    except PibrickError as exc:
        return str(exc)
    return None


def limit_position_mm(
    config: Configuration, module_id: str, from_mm: float, requested_mm: float, length_scale: float
) -> tuple[float, str | None]:
    """Where a drag from ``from_mm`` towards ``requested_mm`` ends (LEGO mm) and why it stopped.

    The request is snapped to the 8 mm grid; the module walks in 8 mm steps from ``from_mm`` (a
    valid position) and stops before the first position :func:`~pibrick.core.lego.build.check_layout`
    refuses. Returns ``(position_mm, reason)``; ``reason`` is None when the snapped request was
    reached, else the core's message for the first refused position.
    """
    target = snap_mm(requested_mm)
    x = snap_mm(from_mm)
    if target == x:
        return x, None
    step = STUD_MM if target > x else -STUD_MM
    for _ in range(_MAX_WALK_STEPS):
        nxt = x + step
        reason = _layout_error(config, module_id, nxt, length_scale)
        if reason is not None:
            return x, reason
        x = nxt
        if x == target:
            return x, None
    return x, f"the drag is limited to {_MAX_WALK_STEPS * STUD_MM:.0f} mm per update"


def yaw_rate_response(analysis: dict[str, Any], which: str) -> np.ndarray:
    """Dimensionless yaw-rate gain ``|r/delta| l/u`` of one vehicle of an analysis at
    :data:`_DIMENSIONLESS_FREQ` (``omega l / u``).

    The single-track state is ``(beta, r)`` with ``dx/dt = A x + b delta`` (docs/physics.md, section 4.2);
    ``r/delta (j omega) = [0 1] (j omega I - A)^-1 b``. Scaling the frequency and the gain by
    ``l/u`` makes the two vehicles comparable (similar vehicles give the same curve).
    """
    v = analysis[which]
    a = np.asarray(v["state_matrix"], dtype=float)
    b = np.asarray(v["input_vector"], dtype=float)
    u = float(v["speed_mps"])
    ell = float(v["reference_length_m"])
    omega = _DIMENSIONLESS_FREQ * u / ell
    m = 1j * omega[:, None, None] * np.eye(2)[None] - a[None]
    x = np.linalg.solve(m, np.broadcast_to(b.astype(complex), (omega.size, 2))[..., None])[..., 0]
    return np.abs(x[:, 1]) * ell / u


def results_markdown(analysis: dict[str, Any], revision: int | None, length_scale: float) -> str:
    """The results panel: scale-model speed, scale factors, Pi groups with their deviations."""
    sf = analysis["scale_factors"]
    lines = [
        f"**Revision {revision}** · model 1:{length_scale:g}" if revision is not None else f"model 1:{length_scale:g}",
        "",
        f"**Verdict:** {analysis['verdict']['text']}." if analysis.get("verdict") else "",
        "",
        (f"Scale-model speed **{analysis['scale_model_speed_mps']:.3f} m/s** "
        f"(full size {analysis['full_size']['speed_mps']:.2f} m/s)"),
        "",
        "| scale factor | value |",
        "|---|---|",
    ]
    for key in ("length", "speed", "time", "yaw_rate", "lateral_acceleration", "mass"):
        if key in sf:
            lines.append(f"| {key.replace('_', ' ')} | {sf[key]:.4g} |")
    lines += ["", "| Pi group | full | model | deviation |", "|---|---|---|---|"]
    for g in analysis["pi_groups"]:
        dev = g["deviation"]
        flag = " ⚠" if abs(dev) > 0.05 else ""
        lines.append(f"| {g['name']} | {g['full_size']:.4g} | {g['scale_model']:.4g} | {dev * 100:+.1f} %{flag} |")
    err = analysis.get("similarity_error") or {}
    if err:
        lines += ["", f"Yaw-rate similarity error: gain {err['magnitude'] * 100:.1f} %, phase {err['phase_deg']:.2f}°"]
    return "\n".join(lines)


def cylinder_mesh(radius: float, length: float, axis: str = "y", segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a closed cylinder centred at the origin along ``axis``."""
    t = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    c, s = radius * np.cos(t), radius * np.sin(t)
    h = length / 2
    ring = np.stack([c, s], axis=1)
    verts = np.concatenate(
        [np.column_stack([ring, np.full(segments, -h)]), np.column_stack([ring, np.full(segments, h)]), [[0, 0, -h], [0, 0, h]]]
    )
    i = np.arange(segments)
    j = (i + 1) % segments
    bottom, top = 2 * segments, 2 * segments + 1
    faces = np.concatenate(
        [
            np.column_stack([i, j, segments + j]),
            np.column_stack([i, segments + j, segments + i]),
            np.column_stack([np.full(segments, bottom), j, i]),
            np.column_stack([np.full(segments, top), segments + i, segments + j]),
        ]
    )
    order = {"x": [2, 0, 1], "y": [1, 2, 0], "z": [0, 1, 2]}[axis]
    return verts[:, order].astype(np.float32), faces.astype(np.uint32)


_FRAME_PIN = "2780"


def _moved(prim: Any, centre: tuple[float, float, float]) -> Any:
    if isinstance(prim, Box):
        return Box(prim.part, centre, prim.size_mm, prim.colour_rgb, prim.ldraw_colour, prim.step)
    return Cylinder(prim.part, centre, prim.radius_mm, prim.length_mm, prim.axis, prim.colour_rgb, prim.ldraw_colour, prim.step)


def _shifted(p: Any, offset_mm: tuple[float, float, float]) -> tuple[float, float, float]:
    """Geometry-frame centre of a placed part shifted by ``offset_mm`` (catalogue frame)."""
    return catalogue_to_geometry(p.x_mm + offset_mm[0], p.y_mm + offset_mm[1], p.z_mm + offset_mm[2])


def _rail_holes(build: Any) -> tuple[int, int]:
    """First and last rail hole of the build's frame (station / 8 mm)."""
    return (round((build.frame.front_mm + 4.0) / 8.0), round((build.frame.rear_mm - 4.0) / 8.0))


def _to_scene(p_mm: tuple[float, float, float]) -> tuple[float, float, float]:
    """Geometry frame (rear, left, up) mm -> scene (rear, right, up) units."""
    return (p_mm[0] * MM, -p_mm[1] * MM + 0.0, p_mm[2] * MM)


def _scene_axis(axis: str) -> str:
    return axis  # mirroring y keeps each axis' direction line


def _add_primitive(scene: Any, name: str, prim: Any, **kw: Any) -> Any:
    kw.setdefault("cast_shadow", False)  # no shadow maps: a few hundred parts stay fluid in software WebGL
    kw.setdefault("receive_shadow", False)
    if isinstance(prim, Box):
        return scene.add_box(name, color=prim.colour_rgb, dimensions=tuple(s * MM for s in prim.size_mm), position=_to_scene(prim.centre_mm), **kw)
    if isinstance(prim, Cylinder):
        v, f = cylinder_mesh(prim.radius_mm * MM, prim.length_mm * MM, _scene_axis(prim.axis))
        return scene.add_mesh_simple(name, v, f, color=prim.colour_rgb, flat_shading=True, position=_to_scene(prim.centre_mm), **kw)
    raise TypeError(f"unknown primitive {type(prim).__name__}")


def _add_part_meshes(
    scene: Any, lib: LdrawLibrary, name: str, parts: Any, position: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> Any:
    """Draw ``(part, offset_mm)`` pairs as their real meshes under a node ``name`` (one mesh per
    colour, ``name/c<k>``); returns the node (removing it removes the meshes)."""
    node = scene.add_frame(name, show_axes=False, position=position)
    for k, nm in enumerate(merged_meshes(lib, parts)):
        scene.add_mesh_simple(
            f"{name}/c{k}", nm.vertices, nm.faces, color=nm.rgb, flat_shading=True, side="double",
            cast_shadow=False, receive_shadow=False,
        )
    return node


#: The panel's "Parts" choices (with an LDraw library).
PARTS_CHOICES = ("real parts", "simplified shapes")


def parts_note(library: LdrawLibrary | None, meshes: bool = True) -> str:
    """The panel's line saying which parts the scene draws."""
    if library is None:
        return "Parts: simplified shapes (no LDraw library; set `LDRAWDIR` for the real parts)."
    if not meshes:
        return "Parts: simplified shapes (chosen above; the `LDRAWDIR` library has the real parts)."
    # the folder itself is not shown (the server's log names it): the scene is not the place for host paths
    return f"Parts: real LDraw meshes (the `LDRAWDIR` library, {library.file_count} files)."


def _corners(prim: Any) -> list[tuple[float, float, float]]:
    """Two opposite corners (scene units) of a primitive's axis-aligned box."""
    half = tuple(s * 0.5 for s in prim.size_mm) if isinstance(prim, Box) else (prim.radius_mm,) * 3
    if isinstance(prim, Cylinder):
        half = tuple(0.5 * prim.length_mm if a == prim.axis else prim.radius_mm for a in "xyz")
    c = prim.centre_mm
    return [_to_scene((c[0] - half[0], c[1] - half[1], c[2] - half[2])), _to_scene((c[0] + half[0], c[1] + half[1], c[2] + half[2]))]


@dataclass(frozen=True)
class DragOutcome:
    """What one drag event did: where the module is (LEGO mm), why it stopped, what was saved."""

    module_id: str
    phase: str
    position_mm: float
    reason: str | None
    saved_revision: int | None = None


# ------------------------------------------------------------------------------------------------
# the per-client session
# ------------------------------------------------------------------------------------------------
class SceneSession:
    """The scene and GUI of one client (``client.scene`` / ``client.gui``) on one configuration.

    Parameters
    ----------
    client : viser.ClientHandle
    store : callable returning the :class:`~pibrick.server.storage.ConfigurationStore`
    config_id : str or None
        Configuration to open; None opens the most recently updated one (if any).
    on_change : callable, optional
        Called with ``(session, event)`` after every handled drag (tests and the benchmark).
    jobs : callable, optional
        Returns the app's optimisation job runner; the session then previews proposed ballast
        (:class:`pibrick.web.scene.preview.BallastPreview`, refreshed by the service's poll).
    embed : bool
        The page's iframe (``embed=1`` in the websocket URL): the control panel starts minimised.
        On every :meth:`open` the client's camera frames the whole vehicle (:meth:`frame_camera`).
    library : LdrawLibrary or None
        The LDraw library to draw the parts' real meshes from (module docstring); None: shapes.
    """

    def __init__(
        self,
        client: Any,
        store: Callable[[], ConfigurationStore],
        config_id: str | None = None,
        on_change: Callable[[SceneSession, DragOutcome], None] | None = None,
        jobs: Callable[[], JobRunner] | None = None,
        embed: bool = False,
        library: LdrawLibrary | None = None,
    ) -> None:
        self.client = client
        self.embed = embed
        self.library = library
        self.use_meshes = library is not None  # the panel's "Parts" choice (with a library)
        self.extent: tuple[np.ndarray, np.ndarray] | None = None  # scene-unit box of what is drawn
        self._store = store
        self._on_change = on_change
        self.lock = threading.RLock()
        self.config_id: str | None = None
        self.revision: int | None = None
        self.config: Configuration | None = None
        self.length_scale = 1.0
        self.analysis: dict[str, Any] | None = None
        self.handles: dict[str, Any] = {}
        self.position_mm: dict[str, float] = {}  # last valid (shown) position per module
        self.stored_mm: dict[str, float] = {}  # position per module in the loaded revision
        self._stop_reason: dict[str, str | None] = {}
        self.dragging: set[str] = set()
        self.message = ""
        self._nodes: list[Any] = []
        self._frame_nodes: list[Any] = []
        self._pin_nodes: dict[str, Any] = {}
        self._motor_nodes: dict[str, Any] = {}
        self._motors: dict[str, float] = {}
        self._frame_pins: tuple[float, ...] | None = None
        self._layout_key: Any = None
        self._config_labels: dict[str, str] = {}
        self._updating_gui = False
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"scene-drag-{client.client_id}")
        # proposed ballast of a finished, unapplied optimisation job (web/scene/preview.py)
        self.preview: BallastPreview | None = None if jobs is None else BallastPreview(self, jobs)
        self._build_gui()
        if embed:  # the page's iframe: the scene gets the room, the panel a bar to open it
            self.client.gui.main_panel.minimize()
        if config_id is None:
            listed = self._store().list(limit=1)
            config_id = listed[0].id if listed else None
        if config_id is not None:
            self.open(config_id)
        else:
            self._status("No configuration stored yet: choose a preset and press **New from preset**.")

    # -- GUI ---------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.client.gui
        with gui.add_folder("Configuration"):
            self.gui_config = gui.add_dropdown("Configuration", ("(none)",), hint="Stored configurations")
            presets = tuple(p.id for p in list_presets())
            self.gui_preset = gui.add_dropdown("Preset", presets, initial_value=presets[0])
            self.gui_new = gui.add_button("New from preset", hint="Store a new configuration from the preset and open it")
        with gui.add_folder("Modules"):
            kinds = tuple(ADDABLE_KINDS)
            self.gui_kind = gui.add_dropdown("Kind", kinds, initial_value=kinds[0])
            self.gui_add = gui.add_button("Add module", hint="Place a module of this kind at the first free position")
            self.gui_module = gui.add_dropdown("Module", ("(none)",))
            self.gui_remove = gui.add_button("Remove module")
        self.gui_status = gui.add_markdown("")
        self.gui_parts_mode = None
        if self.library is not None:
            self.gui_parts_mode = gui.add_dropdown(
                "Parts", PARTS_CHOICES, initial_value=PARTS_CHOICES[0],
                hint="Real parts: the LDraw meshes; shapes: boxes and cylinders, far lighter in a browser without a GPU",
            )
            self.gui_parts_mode.on_update(self._gui_parts)
        self.gui_parts = gui.add_markdown(parts_note(self.library))
        with gui.add_folder("Results"):
            self.gui_results = gui.add_markdown("")
            x = _DIMENSIONLESS_FREQ
            self.gui_plot = gui.add_uplot(
                (x, np.ones_like(x), np.ones_like(x)),
                (
                    {"label": "ω l/u"},
                    {"label": "full size", "stroke": "#1e5aa8", "width": 2},
                    {"label": "LEGO model", "stroke": "#b40000", "width": 2, "dash": [6, 4]},
                ),
                title="Yaw-rate response |r/δ| l/u",
                scales={"x": {"time": False, "distr": 3}, "y": {"auto": True}},
                aspect=1.6,
            )
        self.gui_config.on_update(self._gui_open)
        self.gui_new.on_click(self._gui_new)
        self.gui_add.on_click(self._gui_add)
        self.gui_remove.on_click(self._gui_remove)
        self.refresh_config_list()

    @property
    def parts_library(self) -> LdrawLibrary | None:
        """The library the parts are drawn from: None when there is none or the panel chose shapes."""
        return self.library if self.use_meshes else None

    def _gui_parts(self, _event: Any) -> None:
        if self.gui_parts_mode is not None:
            self.set_parts(self.gui_parts_mode.value == PARTS_CHOICES[0])

    def set_parts(self, meshes: bool) -> None:
        """Draw the real meshes (``meshes``, with a library) or the simplified shapes, and redraw."""
        with self.lock:
            meshes = bool(meshes) and self.library is not None
            if meshes == self.use_meshes:
                return
            self.use_meshes = meshes
            self.gui_parts.content = parts_note(self.library, meshes)
            if self.config is not None:
                self._layout_key = None  # every part drawn anew
                self._draw(self.config, lego_build(self.config))

    def _status(self, text: str) -> None:
        self.message = text
        self.gui_status.content = text

    def refresh_config_list(self) -> None:
        """Reload the configuration dropdown from the store (names and ids)."""
        listed = self._store().list(limit=100)
        labels = {f"{c.name} · {c.id}": c.id for c in listed}
        if self.config_id is not None and self.config_id not in labels.values():
            labels[f"(open) · {self.config_id}"] = self.config_id
        if labels == self._config_labels:
            return
        with self.lock:
            self._config_labels = labels
            self._updating_gui = True
            try:
                self.gui_config.options = tuple(labels) or ("(none)",)
                self._select_current()
            finally:
                self._updating_gui = False

    def _select_current(self) -> None:
        for label, cid in self._config_labels.items():
            if cid == self.config_id:
                self.gui_config.value = label
                return

    def _gui_open(self, _event: Any) -> None:
        if self._updating_gui:
            return
        cid = self._config_labels.get(self.gui_config.value)
        if cid is not None and cid != self.config_id:
            self.open(cid)

    def _gui_new(self, _event: Any) -> None:
        preset = self.gui_preset.value
        cfg = preset_configuration(preset)
        stored = self._store().create(cfg.name, configuration_to_dict(cfg))
        self.open(stored.id)
        self.refresh_config_list()
        self._status(f"Created **{stored.name}** ({stored.id}) from preset {preset}.")

    def _gui_add(self, _event: Any) -> None:
        self.add_module(self.gui_kind.value)

    def _gui_remove(self, _event: Any) -> None:
        self.remove_module(self.gui_module.value)

    def add_module(self, kind: str) -> int | None:
        """Add a module of ``kind`` (:data:`ADDABLE_KINDS`) at the rear-most free position the
        core accepts and save it; returns the new revision (None if nothing was saved)."""
        with self.lock:
            if self.config is None:
                return None
            doc = configuration_to_dict(self.config)
            ids = {m["id"] for m in doc["modules"]}
            n = 1
            while f"{kind.split('_')[0]}{n}" in ids:
                n += 1
            mid = f"{kind.split('_')[0]}{n}"
            k = self.length_scale
            front = self.config.truck.chassis_front_station_m * 1000.0 / k
            rear = self.config.truck.chassis_rear_station_m * 1000.0 / k
            entry: dict[str, Any] = {"id": mid, "kind": kind, "station_m": 0.0, "steer_ratio": ADDABLE_KINDS[kind]}
            doc["modules"].append(entry)
            x = snap_mm(rear)
            while x >= front:  # from the rear forward: the first position the core accepts
                entry["station_m"] = station_m_of(x, k)
                try:
                    cfg = configuration_from_dict(doc)
                    check_layout(cfg)
                except PibrickError:
                    x -= STUD_MM
                    continue
                return self._save(cfg, f"added {mid} ({kind}) at {x:.0f} mm")
            self._status(f"No free position on the chassis for a {kind} module.")
            return None

    def remove_module(self, mid: str) -> int | None:
        """Remove module ``mid`` and save (if the core accepts the rest); returns the new revision."""
        with self.lock:
            if self.config is None:
                return None
            doc = configuration_to_dict(self.config)
            doc["modules"] = [m for m in doc["modules"] if m["id"] != mid]
            try:
                cfg = configuration_from_dict(doc)
                check_layout(cfg)
            except PibrickError as exc:
                self._status(f"Cannot remove {mid}: {exc}")
                return None
            return self._save(cfg, f"removed {mid}")

    # -- loading and drawing ------------------------------------------------------------------
    def open(self, config_id: str) -> None:
        """Open a stored configuration (its current revision) and draw it."""
        try:
            stored = self._store().get(config_id)
        except NotFound:
            self._status(f"Configuration {config_id} not found.")
            return
        with self.lock:
            self.config_id = config_id
            self._load(stored)
            self._select_current()
            self.frame_camera()

    def frame_camera(self) -> None:
        """Point this client's camera at the whole vehicle (tractor and trailer): a three-quarter
        view from the right rear, far enough that the bounding sphere of what is drawn fits the
        narrower of the vertical and horizontal fields of view."""
        if self.extent is None:
            return
        cam = self.client.camera
        lo, hi = self.extent
        centre = 0.5 * (lo + hi)
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
        fov = float(cam.fov) if cam.fov else math.radians(75.0)
        aspect = cam.image_width / cam.image_height if cam.image_height else 1.6
        half = min(0.5 * fov, math.atan(math.tan(0.5 * fov) * aspect))
        direction = np.array([0.45, 0.8, 0.4])
        direction /= np.linalg.norm(direction)
        distance = 1.05 * radius / math.sin(half)
        cam.position = tuple(centre + distance * direction)
        cam.look_at = tuple(centre)

    def _load(self, stored: Any) -> None:
        config = stored_configuration(stored)
        self.config = config
        build = lego_build(config)
        self.length_scale = build.length_scale
        self.stored_mm = {pm.id: pm.station_mm for pm in build.modules}
        self._update_results(config, stored.revision)  # results first: what the user waits for after a release
        self._draw(config, build)
        self.revision = stored.revision  # last: a reader seeing the revision sees it drawn

    def poll(self) -> bool:
        """Reload when the store holds a newer revision (not during a drag); True if it did."""
        if self.config_id is None or self.dragging:
            return False
        try:
            stored = self._store().get(self.config_id)
        except NotFound:
            return False
        with self.lock:
            if self.dragging or self.revision is None or stored.revision <= self.revision:
                return False
            self._load(stored)
            self._status(f"Revision {stored.revision} loaded (changed elsewhere).")
            return True

    def _draw(self, config: Configuration, build: Any) -> None:
        key = (
            config.truck,
            config.length_scale,
            tuple((m.id, m.kind, m.steer_ratio != 0.0, m.tandem_spread_m) for m in config.modules),
            tuple(tuple(a - pm.station_mm for a in pm.axle_stations_mm) for pm in build.modules),  # tandem spread
            tuple(d for d in build.devices),
            (config.trailer, tuple(pm.station_mm for pm in build.modules if pm.kind == ModuleKind.FIFTH_WHEEL)),
            (build.frame.front_mm, build.frame.rear_mm, build.frame.beams),
        )
        if key == self._layout_key:  # same parts everywhere: move the handles only
            motors = self._motor_offsets(build)
            for pm in build.modules:
                self.position_mm[pm.id] = pm.station_mm
                self.handles[pm.id].position = (pm.station_mm * MM, 0.0, 0.0)
                if motors[pm.id] != self._motors.get(pm.id) and pm.id in self._motor_nodes:
                    # a drive axle's motor moved along the rails: move its node
                    self._motor_nodes[pm.id].position = (motors[pm.id] * MM, 0.0, 0.0)
                    self._motors[pm.id] = motors[pm.id]
            if build.frame.pin_stations_mm != self._frame_pins:  # the frame's pins leave the holes modules pin into
                self._draw_frame(build)
            return
        prims = build_primitives(build)
        scene = self.client.scene
        for node in self._nodes:
            node.remove()
        self._nodes = []
        self.handles = {}
        self.position_mm = {}
        self._motor_nodes = {}
        add = self._nodes.append
        bounds: list[tuple[float, float, float]] = []

        def drawn(scene_: Any, name: str, prim: Any, **kw: Any) -> Any:  # _add_primitive, noting the extent
            bounds.extend(_corners(prim))
            return _add_primitive(scene_, name, prim, **kw)

        self._frame_pins = None  # a new layout: every frame part drawn anew
        self._draw_frame(build)
        for prim in frame_primitives(build):  # the frame's extent, for the camera
            bounds.extend(_corners(prim))
        add_parts = None
        if self.parts_library is not None:
            lib = self.parts_library

            def add_parts(scene_: Any, name: str, parts: Any) -> Any:  # real meshes, the envelopes noting the extent
                bounds.extend(c for p, off in parts for c in _corners(_moved(part_primitive(p), _shifted(p, off))))
                return _add_part_meshes(scene_, lib, name, parts)

        self._nodes += draw_trailer(scene, config, build, drawn, add_parts)  # /trailer/... (web/scene/trailer.py)
        zmin = 0.0
        for mid, offset, primitives in prims:
            handle = scene.add_transform_controls(
                module_node_name(mid),
                scale=0.06,
                active_axes=(True, False, False),
                disable_rotations=True,
                disable_sliders=True,
                position=(offset[0] * MM, 0.0, 0.0),
            )
            # viser re-broadcasts every client pose to the other clients of the scope ("sync_cb");
            # on a per-client scene there are none, but the queued message shares the node's
            # redundancy key and can replace the corrected pose written back below: turn it off.
            if getattr(handle, "_impl_aux", None) is not None:
                handle._impl_aux.sync_cb = None
            handle.on_update(self._drag_callback(mid))
            self.handles[mid] = handle
            self.position_mm[mid] = offset[0]
            add(handle)
            pm = next(p for p in build.modules if p.id == mid)
            motor = self._motor_offsets(build)[mid]
            groups = [pl.group for pl in pm.spec.placements]
            motor_node = None
            if self.parts_library is not None:  # the real meshes, one node for the module's parts and one for a motor
                design = module_design(build, pm)  # its parts are the primitives' parts, in order
                in_motor = [j < len(groups) and groups[j] == "motor" for j in range(len(design.parts))]
                _add_part_meshes(scene, self.parts_library, f"{module_node_name(mid)}/parts",
                                 [(p, (0.0, 0.0, 0.0)) for p, m in zip(design.parts, in_motor) if not m])
                if any(in_motor):
                    motor_node = scene.add_frame(f"{module_node_name(mid)}/motor", show_axes=False, position=(motor * MM, 0.0, 0.0))
                    self._motor_nodes[mid] = motor_node
                    _add_part_meshes(scene, self.parts_library, f"{module_node_name(mid)}/motor/parts",
                                     [(p, (-motor, 0.0, 0.0)) for p, m in zip(design.parts, in_motor) if m])
            for j, prim in enumerate(primitives):
                name = f"{module_node_name(mid)}/p{j}"
                bounds.extend((c[0] + offset[0] * MM, c[1], c[2]) for c in _corners(prim))
                if j < len(groups) and groups[j] == "motor":  # drawn under a node that moves with the motor
                    if motor_node is None:
                        motor_node = scene.add_frame(f"{module_node_name(mid)}/motor", show_axes=False, position=(motor * MM, 0.0, 0.0))
                        self._motor_nodes[mid] = motor_node
                    c = prim.centre_mm
                    prim = _moved(prim, (c[0] - motor, c[1], c[2]))
                    name = f"{module_node_name(mid)}/motor/p{j}"
                if self.parts_library is None:
                    _add_primitive(scene, name, prim)
                lo = prim.centre_mm[2] - (prim.size_mm[2] / 2 if isinstance(prim, Box) else prim.radius_mm)
                zmin = min(zmin, lo)
            scene.add_label(f"{module_node_name(mid)}/label", mid, position=(0.0, 0.0, 0.07), font_screen_scale=0.8)
        self._draw_marks(config, build, zmin * MM)
        self._motors = self._motor_offsets(build)
        if bounds:
            pts = np.asarray(bounds)
            self.extent = (pts.min(axis=0), pts.max(axis=0))
        self._layout_key = key
        self._updating_gui = True
        try:
            self.gui_module.options = tuple(m.id for m in config.modules) or ("(none)",)
        finally:
            self._updating_gui = False

    @staticmethod
    def _motor_offsets(build: Any) -> dict[str, float]:
        # a drive axle's motor moves along the rails with the deck modules (build.drive_motor_offset_mm)
        return {pm.id: drive_motor_offset_mm(build.modules, pm, _rail_holes(build)) for pm in build.modules}

    def _draw_frame(self, build: Any) -> None:
        """Draw the frame's parts under ``/frame``: the beams once per layout, the pins (which
        leave the holes modules pin into, so they change with the modules' stations) by name,
        adding and removing only the pins that changed."""
        scene = self.client.scene
        if self._frame_pins is None:
            for node in [*self._frame_nodes, *self._pin_nodes.values()]:
                node.remove()
            self._frame_nodes = []
            self._pin_nodes = {}
        want: dict[str, Any] = {}
        beams = []
        for i, prim in enumerate(frame_primitives(build)):
            if prim.part == _FRAME_PIN and prim.step == 2:  # the pins joining the layers
                want[f"/frame/pin_{prim.centre_mm[0]:g}_{prim.centre_mm[1]:g}"] = (i, prim)
            else:
                beams.append((i, prim))
        lib = self.parts_library
        parts = frame_design(build).parts if lib is not None else ()  # the primitives' parts, in order
        if self._frame_pins is None:
            if lib is not None:
                self._frame_nodes = [_add_part_meshes(scene, lib, "/frame/beams", [(parts[i], (0.0, 0.0, 0.0)) for i, _ in beams])]
            else:
                self._frame_nodes = [_add_primitive(scene, f"/frame/p{i}", prim) for i, prim in beams]
        for name in [n for n in self._pin_nodes if n not in want]:
            self._pin_nodes.pop(name).remove()
        for name, (i, prim) in want.items():
            if name not in self._pin_nodes:
                if lib is not None:
                    self._pin_nodes[name] = _add_part_meshes(scene, lib, name, [(parts[i], (0.0, 0.0, 0.0))])
                else:
                    self._pin_nodes[name] = _add_primitive(scene, name, prim)
        self._frame_pins = build.frame.pin_stations_mm
    def _draw_marks(self, config: Configuration, build: Any, ground: float) -> None:
        scene, add = self.client.scene, self._nodes.append
        k = build.length_scale
        t = config.truck
        front, rear = t.chassis_front_station_m * 1000.0 / k, t.chassis_rear_station_m * 1000.0 / k
        length = (rear - front) * MM + 0.064
        add(
            scene.add_grid(
                "/grid",
                width=length,
                height=0.128,
                plane="xy",
                cell_size=STUD_MM * MM,
                section_size=10 * STUD_MM * MM,
                position=(0.5 * (front + rear) * MM, 0.0, ground - 0.0005),
            )
        )
        add(scene.add_frame("/axes", axes_length=0.04, axes_radius=0.0012, position=(0.0, 0.0, ground)))
        for x in np.arange(math.ceil(front / 80.0) * 80.0, rear + 1e-9, 80.0):
            add(scene.add_label(f"/ticks/x{int(x)}", f"{x:.0f} mm", position=(x * MM, -0.07, ground), font_screen_scale=0.6))
        # the full-size truck, scaled down by k_l (exact, unsnapped stations)
        s = 1.0 / k
        wheel_r = 0.5 * t.wheel_diameter_m * s
        axle_z = ground + wheel_r
        chassis = scene.add_box(
            "/ghost/chassis",
            color=_GHOST_RGB,
            dimensions=(t.chassis_length_m * s, t.track_width_m * s, wheel_r),
            position=(0.5 * (t.chassis_front_station_m + t.chassis_rear_station_m) * s, 0.0, axle_z + 0.5 * wheel_r),
            wireframe=True,
            opacity=0.5,
            cast_shadow=False,
            receive_shadow=False,
        )
        add(chassis)
        v, f = cylinder_mesh(wheel_r, 0.3 * s, "y")
        for i, m in enumerate(config.axle_modules()):
            for j, st in enumerate(m.axle_stations_m()):
                for side, y in (("l", -0.5 * t.track_width_m * s), ("r", 0.5 * t.track_width_m * s)):
                    add(
                        scene.add_mesh_simple(
                            f"/ghost/wheel_{m.id}_{j}{side}",
                            v,
                            f,
                            color=_GHOST_RGB,
                            wireframe=True,
                            opacity=0.5,
                            position=(st * s, y, axle_z),
                            cast_shadow=False,
                            receive_shadow=False,
                        )
                    )

    def _update_results(self, config: Configuration, revision: int | None = None) -> None:
        try:
            analysis = analyse_configuration(config)
        except PibrickError as exc:
            self.gui_results.content = f"Analysis not available: {exc}"
            return
        self.analysis = analysis
        x = _DIMENSIONLESS_FREQ
        self.gui_plot.data = (x, yaw_rate_response(analysis, "full_size"), yaw_rate_response(analysis, "scale_model"))
        self.gui_results.content = results_markdown(analysis, self.revision if revision is None else revision, self.length_scale)

    # -- drags --------------------------------------------------------------------------------
    def _drag_callback(self, module_id: str) -> Callable[[Any], Any]:
        """The handle's ``on_update``: an ``async def`` so viser runs it in message order; it only
        records the phase and the pose of this event and queues :meth:`on_drag` on the session's
        one worker thread (events stay in order, the core and the store run off the event loop)."""

        async def callback(event: Any) -> None:
            requested = float(event.target.position[0]) / MM
            self._worker.submit(self._run_drag, module_id, event.phase, requested)

        return callback

    def _run_drag(self, module_id: str, phase: str, requested_mm: float) -> None:
        try:
            self.on_drag(module_id, phase, requested_mm)
        except Exception:  # noqa: BLE001 - report and keep the session's worker alive
            traceback.print_exc(file=sys.stderr)

    def close(self) -> None:
        """Stop the session's worker (the client disconnected)."""
        self._worker.shutdown(wait=False, cancel_futures=True)

    def on_drag(self, module_id: str, phase: str, requested_mm: float) -> DragOutcome | None:
        """Handle one drag event of module ``module_id``: ``phase`` start / update / end,
        ``requested_mm`` the LEGO position the client asked for (any pose: x is used)."""
        with self.lock:
            handle = self.handles.get(module_id)
            if handle is None or self.config is None:
                return None
            here = self.position_mm[module_id]
            if phase == "start":
                self.dragging.add(module_id)
                self._stop_reason[module_id] = None
                outcome = DragOutcome(module_id, phase, here, None)
            else:
                pos, reason = limit_position_mm(self.config, module_id, here, requested_mm, self.length_scale)
                if reason is not None:
                    self._stop_reason[module_id] = reason
                handle.position = (pos * MM, 0.0, 0.0)  # the server accepts any pose: write the corrected one back
                handle.wxyz = (1.0, 0.0, 0.0, 0.0)
                self.position_mm[module_id] = pos
                saved = None
                if phase == "end":
                    self.dragging.discard(module_id)
                    reason = reason or self._stop_reason.pop(module_id, None)
                    saved = self._save_position(module_id, pos, reason)
                elif reason is not None:
                    self._status(f"**{module_id} stopped at {pos:.0f} mm:** {reason}")
                else:
                    self._status(f"{module_id} at {pos:.0f} mm ({station_m_of(pos, self.length_scale):.2f} m full size)")
                outcome = DragOutcome(module_id, phase, pos, reason, saved)
        if self._on_change is not None:
            self._on_change(self, outcome)
        return outcome

    def _save_position(self, module_id: str, pos: float, reason: str | None) -> int | None:
        assert self.config is not None
        if pos == self.stored_mm.get(module_id):  # back where the stored revision has it: nothing to save
            if reason is not None:
                self._status(f"**{module_id} stopped at {pos:.0f} mm, not saved:** {reason}")
            else:
                self._status(f"{module_id} unchanged at {pos:.0f} mm.")
            return None
        cfg = moved_configuration(self.config, module_id, pos, self.length_scale)
        note = f"{module_id} moved to {pos:.0f} mm ({station_m_of(pos, self.length_scale):.2f} m full size)"
        if reason is not None:
            note += f"; stopped there: {reason}"
        return self._save(cfg, note, module_id=module_id, pos=pos)

    def _save(self, cfg: Configuration, note: str, module_id: str | None = None, pos: float | None = None) -> int | None:
        """Save ``cfg`` as the next revision (the REST API's validation); on a conflict reapply
        the moved module onto the newer revision once, else show the conflict."""
        assert self.config_id is not None and self.revision is not None
        store = self._store()
        try:
            stored = save_configuration(store, self.config_id, self.revision, cfg)
        except PibrickError as exc:
            self._status(f"Not saved: {exc}")
            self._load(store.get(self.config_id))
            return None
        except RevisionConflict as exc:
            latest = store.get(self.config_id)
            retry = None
            if module_id is not None and pos is not None:
                try:
                    base = stored_configuration(latest)
                    retry = moved_configuration(base, module_id, pos, self.length_scale)
                    stored = save_configuration(store, self.config_id, latest.revision, retry)
                except (KeyError, PibrickError, RevisionConflict):
                    retry = None
            if retry is None:
                self._load(store.get(self.config_id))
                self._status(
                    f"**Not saved:** revision {exc.current_revision} was saved elsewhere first; it is loaded now. ({note})"
                )
                return None
            note += f" (reapplied on revision {latest.revision}, saved elsewhere first)"
        self._load(stored)
        self._status(f"Saved revision {stored.revision}: {note}.")
        return stored.revision

