"""Safe, deterministic PDFs with WeasyPrint.

WeasyPrint fetches every URL a document names, including ``file://`` and ``http://`` ones
(its default fetcher). :class:`SafeURLFetcher` serves only ``data:`` URIs and files inside the
packaged asset folder ``pibrick.templates/assets``; every other reference is refused without any
network or file access. :func:`render_pdf` always uses it.

Determinism: the PDF metadata dates are set from the ``document_date`` passed in (never the clock),
WeasyPrint writes no random identifiers when ``identifier`` is fixed, and the embedded font subsets
carry a fixed timestamp (``SOURCE_DATE_EPOCH``, below), so the same HTML gives the same bytes at any
time.

Pictures: WeasyPrint decodes every PNG it embeds and encodes it again only to take the encoded
pixel data (the ``IDAT`` chunks) for the PDF image stream; :func:`_png_pass_through` hands it the
``IDAT`` of the original file instead when that file is already in the form the PDF stream
declares (8-bit RGB, not interlaced), which the instructions' real-part pictures are.

Garbage collection: a render allocates some hundred thousand objects that live until it ends
(boxes, styles, text layouts); with the collector on, they set off its full passes, each over the
whole heap of the process (the modules, an LDraw library's caches): about a third of the CPU time
of an ``instructions.pdf``. :func:`render_pdf` pauses the cyclic collector while WeasyPrint runs
(:func:`collector_paused`); the objects are freed by reference counting as usual, and the cycles
among them by the collector's next pass after the render.
"""

from __future__ import annotations

import base64
import contextlib
import datetime as _dt
import gc
import io
import mimetypes
import os
import struct
import threading
import urllib.parse
from collections.abc import Callable, Iterator, Mapping, Sequence
from importlib import resources
from pathlib import Path

import weasyprint
import weasyprint.images
from PIL import PngImagePlugin
from weasyprint.urls import URLFetcherResponse

from ..settings import Settings

__all__ = ["ASSET_URL_PREFIX", "RefusedURL", "SafeURLFetcher", "asset_dir", "collector_paused", "png_idat", "render_pdf"]

#: Templates refer to packaged assets as ``pibrick-asset:NAME``.
ASSET_URL_PREFIX = "pibrick-asset:"



def _pin_font_timestamps(settings: Settings | None = None) -> None:
    """Give fontTools a fixed font timestamp: ``settings.source_date_epoch`` (default ``Settings()``).

    WeasyPrint subsets the embedded fonts with fontTools when HarfBuzz's subsetter is not
    installed, and fontTools stamps every subset's 'head' table with the clock: the same HTML gave
    different bytes a second later. fontTools takes the stamp from the environment variable
    ``SOURCE_DATE_EPOCH`` when it is set (the reproducible-builds convention); any fixed value
    makes the fonts, and so the PDFs, reproducible. The value comes from the settings (which keep
    a ``SOURCE_DATE_EPOCH`` already set, default 0) and is written once, at import, for the
    process (never changed afterwards, so concurrent renders cannot race on it).
    """
    settings = settings if settings is not None else Settings()
    os.environ["SOURCE_DATE_EPOCH"] = str(settings.source_date_epoch)


_pin_font_timestamps()

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_idat(png: bytes) -> bytes | None:
    """The concatenated ``IDAT`` data of an 8-bit RGB, non-interlaced PNG without transparency
    (what a PDF image stream with ``/FlateDecode``, PNG predictors, 3 colours and 8 bits per
    component holds), or None for any other PNG or a damaged one."""
    if not png.startswith(_PNG_SIGNATURE) or len(png) < 33 or png[12:16] != b"IHDR":
        return None
    depth, colour_type, _, _, interlace = png[24:29]
    if (depth, colour_type, interlace) != (8, 2, 0):
        return None
    out, pos = [], 8
    while pos + 12 <= len(png):
        (n,) = struct.unpack(">I", png[pos : pos + 4])
        kind = png[pos + 4 : pos + 8]
        if pos + 12 + n > len(png) or kind == b"tRNS":
            return None
        if kind == b"IDAT":
            out.append(png[pos + 8 : pos + 8 + n])
        elif kind == b"IEND":
            return b"".join(out) if out else None
        pos += 12 + n
    return None


def _png_pass_through() -> None:
    """Let WeasyPrint embed the ``IDAT`` of a PNG as it is (module docstring).

    WeasyPrint (``weasyprint.images.RasterImage._get_png_data``; checked with WeasyPrint 70) gets
    the image opened from the file's bytes, saves it as PNG again and keeps the ``IDAT`` chunks:
    about 10 ms per instruction picture, 0.3 s per ``instructions.pdf``. When the image it gets
    is a PNG file read from bytes and :func:`png_idat` accepts those bytes, they already are what
    that re-encoding would give (the same pixels, another compression); anything else goes the
    original way. Installed once at import, for the process; a WeasyPrint without that method is
    left alone.
    """
    images = weasyprint.images
    original = getattr(images.RasterImage, "_get_png_data", None)
    if original is None or getattr(original, "_pibrick_pass_through", False):
        return

    def get_png_data(pillow_image: object) -> bytes:
        fp = getattr(pillow_image, "fp", None)
        if isinstance(pillow_image, PngImagePlugin.PngImageFile) and isinstance(fp, io.BytesIO):
            data = png_idat(fp.getvalue())
            if data is not None:
                return data
        return original(pillow_image)

    get_png_data._pibrick_pass_through = True  # type: ignore[attr-defined]
    images.RasterImage._get_png_data = staticmethod(get_png_data)


_png_pass_through()


_GC_LOCK = threading.Lock()
_GC_STATE = {"pauses": 0, "restore": False}


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """The cyclic garbage collector off inside the block (module docstring), thread-safe: it is
    turned off by the first of overlapping blocks and on again when the last one ends, and only
    if it was on (a collector someone else turned off stays off)."""
    with _GC_LOCK:
        if _GC_STATE["pauses"] == 0:
            _GC_STATE["restore"] = gc.isenabled()
            gc.disable()
        _GC_STATE["pauses"] += 1
    try:
        yield
    finally:
        with _GC_LOCK:
            _GC_STATE["pauses"] -= 1
            if _GC_STATE["pauses"] == 0 and _GC_STATE["restore"]:
                gc.enable()


class RefusedURL(ValueError):
    """A document referred to a URL or file that pibrick did not provide."""


def asset_dir() -> Path:
    return Path(str(resources.files("pibrick.templates").joinpath("assets"))).resolve()


class SafeURLFetcher(weasyprint.URLFetcher):
    """Serves ``data:`` URIs, ``pibrick-asset:`` names from the packaged asset folder, and the
    in-memory ``resources`` the caller made, nothing else.

    Parameters
    ----------
    resources : mapping of str to (mime type, callable), optional
        Documents made by pibrick itself, by their exact URL (e.g. ``pibrick-figure:frequency``):
        the callable returns the body when WeasyPrint first asks for it (the report's figures are
        drawn in a worker process meanwhile, :mod:`pibrick.server.artefacts.report.figure_pool`).

    ``refused`` lists every URL that was asked for and refused (tests assert on it).
    """

    def __init__(self, resources: Mapping[str, tuple[str, Callable[[], bytes]]] | None = None) -> None:
        super().__init__(allowed_protocols={"data"})
        self.refused: list[str] = []
        self._root = asset_dir()
        self._resources = dict(resources or {})

    def fetch(self, url: str, headers: object = None) -> URLFetcherResponse:
        if url in self._resources:
            mime, produce = self._resources[url]
            return URLFetcherResponse(url, body=produce(), headers={"Content-Type": mime})
        if url.startswith("data:"):
            header, _, payload = url[5:].partition(",")
            mime = header.split(";")[0] or "text/plain"
            body = base64.b64decode(payload) if header.endswith(";base64") else urllib.parse.unquote_to_bytes(payload)
            return URLFetcherResponse(url, body=body, headers={"Content-Type": mime})
        if url.startswith(ASSET_URL_PREFIX):
            name = url[len(ASSET_URL_PREFIX):]
            path = (self._root / name).resolve()
            if path.is_relative_to(self._root) and path.is_file():
                mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
                return URLFetcherResponse(url, body=path.read_bytes(), headers={"Content-Type": mime})
        self.refused.append(url)
        raise RefusedURL(f"refused to fetch {url[:200]!r}: pibrick documents load only their own assets")


def render_pdf(
    html: str,
    *,
    title: str,
    document_date: _dt.date | _dt.datetime,
    attachments: Sequence[tuple[str, bytes, str]] = (),
    pdf_variant: str | None = "pdf/a-3b",
    fetcher: SafeURLFetcher | None = None,
) -> bytes:
    """HTML -> PDF bytes through :class:`SafeURLFetcher`.

    Parameters
    ----------
    html : str
        The document; its assets referenced as ``pibrick-asset:NAME`` or ``data:`` URIs.
    title : str
        PDF title metadata.
    document_date : date or datetime
        Written as the creation and modification dates (pass the revision's date, not the clock).
    attachments : sequence of (name, body, relationship)
        Embedded files, e.g. ``("configuration.json", json_bytes, "Source")``.
    pdf_variant : str or None
        ``"pdf/a-3b"`` by default.
    fetcher : SafeURLFetcher, optional
        A fetcher with the caller's in-memory ``resources`` (default: a plain one).
    """
    fetcher = fetcher or SafeURLFetcher()
    if isinstance(document_date, _dt.datetime):
        stamp = document_date.astimezone(_dt.UTC) if document_date.tzinfo else document_date
    else:
        stamp = _dt.datetime(document_date.year, document_date.month, document_date.day)
    iso = stamp.strftime("%Y-%m-%dT%H:%M:%SZ")
    with collector_paused():
        doc = weasyprint.HTML(string=html, base_url=ASSET_URL_PREFIX, url_fetcher=fetcher).render()
        doc.metadata.title = title
        doc.metadata.created = iso
        doc.metadata.modified = iso
        doc.metadata.generator = "pibrick"
        # created/modified from document_date too: WeasyPrint stamps attachments with the clock otherwise
        atts = [
            weasyprint.Attachment(string=body, name=name, relationship=rel, created=stamp, modified=stamp)
            for name, body, rel in attachments
        ]
        kwargs: dict = {"attachments": atts, "uncompressed_pdf": False}
        if pdf_variant:
            kwargs["pdf_variant"] = pdf_variant
        # A fixed identifier keeps the bytes deterministic (WeasyPrint otherwise hashes in the time).
        kwargs["pdf_identifier"] = title.encode("utf-8")[:64] or b"pibrick"
        return doc.write_pdf(**kwargs)
