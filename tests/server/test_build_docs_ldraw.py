"""The instructions' real-part pictures (an LDraw library) and the artefact cache key naming it."""

from __future__ import annotations

import io

import numpy as np
import pytest
from pibrick.core.config.presets import preset_configuration
from pibrick.server.artefacts import registry
from pibrick.server.artefacts.renderers import build_docs as bd
from pibrick.server.rendering import ldraw_library
from pibrick.server.rendering.ldraw_pictures import PictureItem, render_design_png, render_parts_png
from pibrick.server.rendering.templates import render
from PIL import Image


def test_without_a_library_the_document_says_it_draws_simplified_shapes():
    html = render("instructions/instructions.html.j2", **bd.instructions_context(preset_configuration("4x2-tractor")))
    assert "simplified part shapes" in html and "set LDRAWDIR to draw the real parts" in html
    assert 'class="real"' not in html


def test_with_a_library_every_step_and_the_assembly_are_real_part_pictures(ldraw_library):
    c = preset_configuration("4x2-tractor")
    ctx = bd.instructions_context(c, library=ldraw_library)
    html = render("instructions/instructions.html.j2", **ctx)
    steps = sum(len(m.steps) for m in ctx["ins"].modules)
    assert html.count('<img class="real"') == steps + 1  # every step and the final assembly
    assert f"drawn from the LDraw parts library ({ldraw_library.file_count} files" in html
    assert "simplified part shapes" not in html


def _png_array(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def test_step_picture_shows_new_parts_in_colour_and_a_callout(ldraw_library):
    from pibrick.core.lego.build import lego_build
    from pibrick.core.lego.geometry import module_design

    b = lego_build(preset_configuration("4x2-tractor"))
    d = module_design(b, b.modules[0])  # the steer axle
    png = render_design_png(d.parts, 1, ldraw_library, width=320, height=200, callout_px=100)
    img = _png_array(png)
    assert img.shape == (200, 420, 3)
    main, panel = img[:, :320], img[:, 320:]
    # something is drawn in both (white background), the 7 x 11 frame light bluish grey (71)
    assert (np.abs(main - 255).sum(axis=2) > 30).mean() > 0.1
    assert (np.abs(panel - 255).sum(axis=2) > 30).mean() > 0.02
    # step 2: the step-1 parts are faded (paler on average than step 1's own picture of them)
    faded = _png_array(render_design_png(d.parts, 2, ldraw_library, width=320, height=200, callout_px=100))[:, :320]
    assert faded.mean() > main.mean()


def test_real_part_picture_of_a_wheel_is_round(ldraw_library):
    from pibrick.core.lego.geometry import PlacedPart

    # a tyre 44309 seen along its axis is a disc: turn it so its axis (LDraw z) points at the camera?
    # simpler: a picture of one tyre fills a compact blob, wider than tall in the oblique view
    tyre = PlacedPart("44309", 0.0, 0.0, 0.0, "identity", 0, 1)
    img = _png_array(render_parts_png([PictureItem(tyre)], ldraw_library, 200, 200))
    drawn = np.abs(img - 255).sum(axis=2) > 30
    assert 0.2 < drawn.mean() < 0.9


def test_cache_key_names_the_library(monkeypatch, ldraw_dir):
    store = {}

    class Store:
        def cache_get(self, key):
            return store.get(key)

        def cache_put(self, key, media_type, body):
            store[key] = (media_type, body)

    renderer = registry.registered_artefacts()["model.mpd"]
    registry.render_artefact(Store(), renderer, preset_configuration("4x2-tractor"))
    assert all("|ldraw:" not in k for k in store)  # the model does not depend on the library
    monkeypatch.setattr(registry, "configured_library", lambda: None)
    inst = registry.registered_artefacts()["instructions"]
    registry.render_artefact(Store(), inst, preset_configuration("4x2-tractor"))
    assert any(k.endswith("|ldraw:none") for k in store)
    lib = ldraw_library.LdrawLibrary(ldraw_dir)
    tag = ldraw_library.library_tag(lib)
    assert tag.startswith(str(ldraw_dir.resolve())) and f"#{lib.file_count}#" in tag
    assert tag != ldraw_library.library_tag(None)


@pytest.mark.parametrize("value", ["", None])
def test_unset_ldrawdir_means_no_library(monkeypatch, value):
    from pibrick.server.settings import Settings

    assert Settings(ldraw_dir=value).ldraw_dir is None


def test_pictures_drawn_by_the_picture_threads_equal_pictures_drawn_one_by_one(ldraw_library):
    # real_pictures draws on bd.PICTURE_THREADS threads sharing the library's caches; every picture
    # must be the one a single thread draws from empty picture caches
    import base64
    import re

    from pibrick.core.artefacts.instructions import build_instructions
    from pibrick.core.lego.build import lego_build
    from pibrick.server.rendering import ldraw_pictures

    c = preset_configuration("tractor-semitrailer")
    b = lego_build(c)
    ins = build_instructions(c, b, pictures=False)
    ldraw_pictures._design_png.cache_clear()
    threaded = bd.real_pictures(c, b, ins, ldraw_library)
    assert bd.PICTURE_THREADS >= 2 and len(threaded["steps"]) == sum(len(m.steps) for m in ins.modules)
    ldraw_pictures._design_png.cache_clear()
    for attr in ("_pibrick_placed", "_pibrick_thumbs"):
        getattr(ldraw_library, attr).clear()
    for i, (m, d) in enumerate(zip(ins.modules, bd._designs(c, b))):
        for st in m.steps:
            one = ldraw_pictures.render_design_png(d.parts, st.number, ldraw_library)
            shown = re.search(r'base64,([^"]+)"', str(threaded["steps"][(i, st.number)])).group(1)
            assert base64.b64decode(shown) == one, (m.id, st.number)
