"""Safe PDF rendering (WeasyPrint reads local files and URLs by default) and its settings."""

import datetime
import io
import os

import pypdf
import pytest
from pibrick.server.rendering.pdf import SafeURLFetcher, render_pdf
from pibrick.server.rendering.templates import c_comment, c_identifier, c_string, render

DATE = datetime.date(2026, 12, 13)


def test_foreign_urls_and_files_are_refused_and_never_fetched(listener):
    fetcher = SafeURLFetcher()
    html = f"""<html><head><link rel="stylesheet" href="http://127.0.0.1:{listener.port}/x.css"></head><body>
      <img src="file:///etc/passwd"><a rel="attachment" href="file:///etc/passwd">a</a>
      <img src="http://127.0.0.1:{listener.port}/pixel.png">
      <div style="background: url('../../../../etc/hostname')">x</div>
      <img src="pibrick-asset:../../../../etc/passwd"></body></html>"""
    pdf = render_pdf(html, title="t", document_date=DATE, fetcher=fetcher)
    assert listener.connections == 0
    assert any("etc/passwd" in u for u in fetcher.refused)
    assert any(f"127.0.0.1:{listener.port}" in u for u in fetcher.refused)
    reader = pypdf.PdfReader(io.BytesIO(pdf))
    assert dict(reader.attachments) == {}  # /etc/passwd was not embedded
    assert b"root:" not in pdf


def test_data_uris_are_served():
    fetcher = SafeURLFetcher()
    svg = "data:image/svg+xml;utf8,%3Csvg xmlns='http://www.w3.org/2000/svg' width='10' height='10'/%3E"
    render_pdf(f'<img src="{svg}">', title="t", document_date=DATE, fetcher=fetcher)
    assert fetcher.refused == []


def test_same_input_gives_same_bytes_and_pdfa_attachment_round_trips():
    body = b'{"name": "x"}'
    a = render_pdf("<h1>x</h1>", title="x", document_date=DATE, attachments=[("configuration.json", body, "Source")])
    b = render_pdf("<h1>x</h1>", title="x", document_date=DATE, attachments=[("configuration.json", body, "Source")])
    assert a == b
    reader = pypdf.PdfReader(io.BytesIO(a))
    assert reader.attachments["configuration.json"] == [body]
    assert reader.metadata["/CreationDate"].startswith("D:20261213")


def test_c_filters_cannot_break_out_of_literals_or_comments():
    evil = 'a"; system("rm -rf /"); //\n*/ ??= é'
    lit = c_string(evil)
    assert lit.startswith('"') and lit.endswith('"')
    inner = lit[1:-1]
    assert '\\"' in inner and "\n" not in inner and "??" not in inner
    assert "\n" not in c_comment(evil) and "*/" not in c_comment(evil)
    assert c_identifier("3 rear-axle") == "_3_rear_axle"


def test_html_templates_autoescape():
    from pibrick.server.rendering.templates import environment

    tpl = environment().from_string("{{ x }}")  # from_string: no name -> no autoescape
    assert tpl.render(x="<b>") == "<b>"
    assert environment().autoescape("page.html.j2") is True  # type: ignore[operator]
    assert environment().autoescape("program.c.j2") is False  # type: ignore[operator]
    assert render  # the module-level helper exists for renderers


def test_c_comment_cannot_continue_onto_the_next_line():
    # a trailing backslash, or the trigraph ??/ (a backslash under -std=c99), would splice lines
    for evil in ("name \\", "name ??/", "a ???/ b"):
        out = c_comment(evil)
        assert "\\" not in out and "??" not in out


def test_the_font_timestamp_comes_from_the_settings(monkeypatch):
    from pibrick.server.rendering import pdf
    from pibrick.server.settings import Settings

    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")  # restored after the test
    pdf._pin_font_timestamps(Settings(source_date_epoch=86400))
    assert os.environ["SOURCE_DATE_EPOCH"] == "86400"
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert Settings().source_date_epoch == 1700000000  # an epoch already set is kept
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    assert Settings().source_date_epoch == 0


def test_the_figure_worker_count_comes_from_the_settings(monkeypatch):
    from pibrick.server.artefacts.report import figure_pool
    from pibrick.server.settings import Settings

    assert figure_pool._workers(Settings(report_figure_workers=0)) == 0
    assert figure_pool._workers(Settings(report_figure_workers=-2)) == 0  # negative: no pool, as 0
    assert figure_pool._workers(Settings(report_figure_workers=3)) == 3
    for blank in ("", "  "):  # set but empty: the default
        monkeypatch.setenv("PIBRICK_REPORT_FIGURE_WORKERS", blank)
        assert Settings().report_figure_workers is None
    monkeypatch.setenv("PIBRICK_REPORT_FIGURE_WORKERS", " 2 ")
    assert figure_pool._workers() == 2  # read from the environment through Settings()


def _png(img, **kw) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG", **kw)
    return buf.getvalue()


def _pdf_image_pixels(pdf: bytes):
    import numpy as np

    (page,) = pypdf.PdfReader(io.BytesIO(pdf)).pages
    (image,) = page.images
    return np.asarray(image.image.convert("RGB"))


def test_pngs_are_embedded_with_their_own_pixel_data_and_the_same_pixels():
    # pdf._png_pass_through: an 8-bit RGB PNG's IDAT goes into the PDF as it is (no re-encoding);
    # the PDF viewer's decode of that stream must give back exactly the PNG's pixels
    import base64

    import numpy as np
    from pibrick.server.rendering.pdf import png_idat
    from PIL import Image

    rng = np.random.default_rng(7)
    pixels = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)  # noise: every PNG filter type used
    pixels[:10] = 255
    png = _png(Image.fromarray(pixels, "RGB"), compress_level=1)
    idat = png_idat(png)
    assert idat is not None and len(idat) > 1000
    assert png_idat(_png(Image.fromarray(pixels, "RGB"))) != idat  # what WeasyPrint's re-encoding gives
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    pdf = render_pdf(f'<img src="{uri}">', title="t", document_date=DATE)
    assert idat in pdf  # the stream is the file's own compressed data
    assert np.array_equal(_pdf_image_pixels(pdf), pixels)


def test_pngs_in_other_forms_are_still_reencoded_by_weasyprint():
    import base64

    import numpy as np
    from pibrick.server.rendering.pdf import png_idat
    from PIL import Image

    rng = np.random.default_rng(8)
    pixels = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    rgb = Image.fromarray(pixels, "RGB")
    palette = rgb.convert("P", palette=Image.Palette.ADAPTIVE, colors=16)
    others = {
        "palette": (_png(palette), np.asarray(palette.convert("RGB"))),
        "grey": (_png(rgb.convert("L")), np.asarray(rgb.convert("L").convert("RGB"))),
    }
    for name, (png, expected) in others.items():
        assert png_idat(png) is None, name
        uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        pdf = render_pdf(f'<img src="{uri}">', title="t", document_date=DATE)
        assert np.array_equal(_pdf_image_pixels(pdf), expected), name
    # Pillow writes no interlaced PNG: an interlaced header, 16 bits, transparency and broken files
    # are refused by png_idat's checks
    png = _png(rgb)
    assert png_idat(png[:28] + b"\x01" + png[29:]) is None  # interlace byte set (CRC not checked)
    assert png_idat(png[:24] + b"\x10" + png[25:]) is None  # 16 bits per sample
    assert png_idat(_png(rgb, transparency=(0, 0, 0))) is None
    assert png_idat(b"not a png") is None and png_idat(png[:40]) is None


def test_the_collector_is_paused_during_a_render_and_restored_after():
    import gc
    import threading

    from pibrick.server.rendering import pdf

    seen = []

    class Fetcher(SafeURLFetcher):
        def fetch(self, url, headers=None):
            seen.append(gc.isenabled())  # WeasyPrint fetches the image in the middle of its render
            return super().fetch(url, headers)

    svg = "data:image/svg+xml;utf8,%3Csvg xmlns='http://www.w3.org/2000/svg' width='10' height='10'/%3E"
    assert gc.isenabled()
    render_pdf(f'<img src="{svg}">', title="t", document_date=DATE, fetcher=Fetcher())
    assert seen == [False] and gc.isenabled()
    # overlapping pauses (two render threads): on again only when the last one ends
    first_in, second_done = threading.Event(), threading.Event()

    def first():
        with pdf.collector_paused():
            first_in.set()
            second_done.wait(5)
            seen.append(gc.isenabled())

    t = threading.Thread(target=first)
    t.start()
    first_in.wait(5)
    with pdf.collector_paused():
        pass
    seen.append(gc.isenabled())  # the first block still runs: still off
    second_done.set()
    t.join(5)
    assert seen[1:] == [False, False] and gc.isenabled()
    # a collector turned off by someone else stays off; an error inside still ends the pause
    gc.disable()
    try:
        with pdf.collector_paused():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()
    with pytest.raises(RuntimeError), pdf.collector_paused():
        raise RuntimeError("render failed")
    assert gc.isenabled()
