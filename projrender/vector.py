"""SVG and PDF output that draws what the PNG shows (README "Vector output").

A document is a set of placed panels, each a ``raster.Recorder``: its
raster layer (the traced scene, translucent faces, the image plane) as an
embedded image, then its marks in the order the rasteriser drew them, clipped
to the panel. Opaque lines, markers, polygons and text are vectors; what the
rasteriser composited translucently (label backdrops, text shadows, translucent
lines) is a ``raster.Patch``: the rasteriser's own linear-light result,
embedded as an image that is opaque where those marks changed a pixel, so a
browser or PDF viewer, which would blend opacity in sRGB, has nothing to blend.
Text uses the TTF the raster uses (OpenImageIO's Droid fonts), embedded as a
subset, and stays selectable. Coordinates are raster pixels (y down); the PDF
maps a pixel to PT_PER_PX points.
"""

from __future__ import annotations

import base64
import datetime
import html
import io as _io
import logging
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from . import compose, io, raster
from . import layout as panel_layout

#: One pixel is a CSS pixel, 1/96 inch: the PDF's user unit, in points, so
#: that a PDF page rendered at 96 dpi has the frame's size in pixels.
PT_PER_PX = 0.75
PDF_DPI = 96
#: The PDF's Keywords entry carries the config digest after this prefix.
PDF_DIGEST_PREFIX = "projrender:digest="
#: A fixed creation date, so the same frame gives the same PDF bytes.
PDF_DATE = datetime.datetime(2000, 1, 1, tzinfo=datetime.timezone.utc)
#: Font family names in the documents: not a system font's name, so the
#: embedded face is the one used.
FAMILIES = {compose.FONT: "projrender-DroidSans", compose.FONT_BOLD: "projrender-DroidSans-Bold",
            compose.MONO: "projrender-DroidSansMono"}
TRANSLUCENCY = ("raster", "vector")


@dataclass
class Placed:
    """A panel's recorder at (x, y) in the document, ``width`` x ``height`` px."""

    x: int
    y: int
    width: int
    height: int
    rec: raster.Recorder


@dataclass
class Document:
    width: int
    height: int
    panels: list[Placed]
    digest: str
    background: np.ndarray | None = None  # (3,) linear, under everything (a figure sheet)


def frame_document(recorders: list[raster.Recorder], size: tuple[int, int], mode: str, digest: str) -> Document:
    """A frame's panels laid out as ``panel_layout.layout`` lays them out; ``size``
    is a panel's (height, width)."""
    h, w = size
    origins, (height, width) = panel_layout.panel_origins(len(recorders), mode, size)
    panels = [Placed(x, y, w, h, rec) for (x, y), rec in zip(origins, recorders)]
    return Document(width, height, panels, digest)


def figure_document(cells: list[list[raster.Recorder]], origins: list[tuple[int, int]], size: tuple[int, int],
                    mode: str, captions: raster.Recorder, sheet: tuple[int, int], digest: str,
                    background) -> Document:
    """A figure sheet: each cell's frame at its origin (x, y), then the
    captions (a recorder without a raster layer). ``sheet``: (height, width);
    ``background``: linear RGB (the theme's figure background)."""
    panels = []
    for recorders, (x, y) in zip(cells, origins):
        frame = frame_document(recorders, size, mode, digest)
        panels += [Placed(p.x + x, p.y + y, p.width, p.height, p.rec) for p in frame.panels]
    panels.append(Placed(0, 0, sheet[1], sheet[0], captions))
    return Document(sheet[1], sheet[0], panels, digest, np.asarray(background, np.float64))


# ------------------------------------------------------------------ shared


def _srgb8(linear) -> np.ndarray:
    """8-bit sRGB of linear colours, the PNG encoder's own rounding."""
    return io.encode_srgb8(np.asarray(linear, np.float32))


def _hex(rgba) -> str:
    r, g, b = (int(v) for v in _srgb8(np.asarray(rgba)[:3]))
    return f"#{r:02x}{g:02x}{b:02x}"


def _rgba8(pixels: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """(h, w, 3) linear -> (h, w, 3 or 4) uint8 sRGB, alpha 255 where ``mask``."""
    srgb = _srgb8(pixels)
    if mask is None:
        return srgb
    return np.dstack([srgb, np.where(mask, 255, 0).astype(np.uint8)])


def _png(pixels: np.ndarray) -> bytes:
    import imageio.v3 as iio

    return iio.imwrite("<bytes>", pixels, extension=".png")


def _layers(rec: raster.Recorder, translucency: str):
    """The panel's layers in drawing order: ("image", x, y, uint8 pixels) or a
    vector mark. ``translucency``: "raster" (Patches as images) or "vector"
    (their marks with opacity, as a browser blends it: for comparison)."""
    if rec.base is not None:
        yield ("image", 0, 0, _rgba8(rec.base))
    for mark in rec.marks:
        if isinstance(mark, raster.Patch):
            if translucency == "vector" and mark.marks:
                yield from mark.marks
            else:
                yield ("image", mark.x, mark.y, _rgba8(mark.pixels, mark.mask))
        elif isinstance(mark, raster.Image):
            yield ("image", mark.x, mark.y, _rgba8(mark.pixels))
        else:
            yield mark


def font_file(font: str) -> Path:
    """The TTF OpenImageIO renders ``font`` (compose.FONT, ...) with."""
    path = Path(oiio.__file__).parent / "share" / "fonts" / "OpenImageIO" / f"{font}.ttf"
    if not path.is_file():
        raise RuntimeError(f"font {font!r} not found at {path}: reinstall OpenImageIO")
    return path


@lru_cache(maxsize=64)
def font_subset(font: str, chars: str) -> bytes:
    """The TTF of ``font`` with only the glyphs of ``chars`` (hinting kept)."""
    from fontTools import subset
    from fontTools.ttLib import TTFont

    logging.getLogger("fontTools.subset").setLevel(logging.ERROR)  # "FFTM NOT subset": harmless, not news
    options = subset.Options()
    options.name_IDs = ["*"]
    options.notdef_outline = True
    tt = TTFont(font_file(font))
    sub = subset.Subsetter(options)
    sub.populate(text=chars)
    sub.subset(tt)
    out = _io.BytesIO()
    tt.save(out)
    return out.getvalue()


def _texts(doc: Document, translucency: str = "raster") -> dict[str, str]:
    """Font -> the characters the document sets in it (the Text marks drawn
    as vectors: those in a Patch are in its image unless ``translucency``
    is "vector")."""
    used: dict[str, set] = {}
    for p in doc.panels:
        for mark in p.rec.marks:
            inner = mark.marks if isinstance(mark, raster.Patch) and translucency == "vector" else [mark]
            for m in inner:
                if isinstance(m, raster.Text):
                    used.setdefault(m.font, set()).update(m.text)
    return {font: "".join(sorted(chars)) for font, chars in used.items()}


# ------------------------------------------------------------------ SVG


def _f(v: float) -> str:
    return f"{float(v):.3f}".rstrip("0").rstrip(".")


def _svg_mark(m) -> str:
    if isinstance(m, tuple):  # an image layer
        _, x, y, px = m
        data = base64.b64encode(_png(px)).decode()
        return (f'<image x="{x}" y="{y}" width="{px.shape[1]}" height="{px.shape[0]}" '
                f'href="data:image/png;base64,{data}"/>')
    if isinstance(m, raster.Line):
        on, off = m.dash
        dash = (f' stroke-dasharray="{_f(on)} {_f(off)}" stroke-dashoffset="{_f(m.phase)}"'
                if on > 0 and off > 0 else "")
        return (f'<line x1="{_f(m.x0)}" y1="{_f(m.y0)}" x2="{_f(m.x1)}" y2="{_f(m.y1)}" stroke="{_hex(m.rgba)}"'
                f'{_opacity("stroke", m.rgba)} stroke-width="{_f(m.width)}"{dash}/>')
    if isinstance(m, raster.Disc):
        return (f'<circle cx="{_f(m.x)}" cy="{_f(m.y)}" r="{_f(m.radius)}" fill="{_hex(m.rgba)}"'
                f'{_opacity("fill", m.rgba)}/>')
    if isinstance(m, raster.Polygon):
        pts = " ".join(f"{_f(x)},{_f(y)}" for x, y in m.points)
        return f'<polygon points="{pts}" fill="{_hex(m.rgba)}"{_opacity("fill", m.rgba)}/>'
    if isinstance(m, raster.Text):
        return (f'<text x="{_f(m.x)}" y="{_f(m.y)}" font-family="{FAMILIES[m.font]}" font-size="{m.size}" '
                f'fill="{_hex(m.rgba)}"{_opacity("fill", m.rgba)}>{html.escape(m.text, quote=False)}</text>')
    raise TypeError(f"no SVG form for {type(m).__name__}")


def _opacity(kind: str, rgba) -> str:
    a = float(np.asarray(rgba)[3])
    return "" if a >= 1.0 else f' {kind}-opacity="{_f(a)}"'


def svg(doc: Document, translucency: str = "raster") -> str:
    """The document as SVG 1.1/2 text: fonts as @font-face subsets (base64
    TTF, no external reference), one clipPath per panel, marks in drawing
    order. ``translucency="vector"`` draws translucent marks with SVG opacity
    instead of their raster patch (what a browser blends in sRGB: wrong, kept
    to measure against)."""
    if translucency not in TRANSLUCENCY:
        raise ValueError(f"translucency: one of {TRANSLUCENCY}, not {translucency!r}")
    faces = []
    for font, chars in sorted(_texts(doc, translucency).items()):
        data = base64.b64encode(font_subset(font, chars)).decode()
        faces.append(f'@font-face{{font-family:"{FAMILIES[font]}";src:url(data:font/ttf;base64,{data}) '
                     f'format("truetype")}}')
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{doc.width}" height="{doc.height}" '
           f'viewBox="0 0 {doc.width} {doc.height}" {SVG_DIGEST}="{doc.digest}">',
           "<defs>", "<style>", *faces,
           "text{white-space:pre;font-kerning:none}", "line{stroke-linecap:butt}", "</style>"]
    for i, p in enumerate(doc.panels):
        out.append(f'<clipPath id="panel-{i}"><rect x="0" y="0" width="{p.width}" height="{p.height}"/></clipPath>')
    out.append("</defs>")
    if doc.background is not None:
        out.append(f'<rect x="0" y="0" width="{doc.width}" height="{doc.height}" fill="{_hex(doc.background)}"/>')
    for i, p in enumerate(doc.panels):
        out.append(f'<g class="panel" transform="translate({p.x} {p.y})" clip-path="url(#panel-{i})">')
        out.extend(_svg_mark(m) for m in _layers(p.rec, translucency))
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ PDF


def pdf(doc: Document) -> bytes:
    """The document as a one-page PDF (fpdf2): the same layers as the SVG,
    fonts embedded as TrueType subsets, the digest in its Keywords."""
    from fpdf import FPDF
    from PIL import Image

    logging.getLogger("fontTools.subset").setLevel(logging.ERROR)
    pdf = FPDF(unit=PT_PER_PX, format=(doc.width, doc.height))
    pdf.set_auto_page_break(False)
    pdf.set_margin(0)
    pdf.set_creation_date(PDF_DATE)
    pdf.set_creator("projrender")
    pdf.set_keywords(PDF_DIGEST_PREFIX + doc.digest)
    for font in _texts(doc):
        pdf.add_font(FAMILIES[font], "", str(font_file(font)))
    pdf.add_page()
    if doc.background is not None:
        pdf.set_fill_color(*(int(v) for v in _srgb8(doc.background)))
        pdf.rect(0, 0, doc.width, doc.height, style="F")
    for p in doc.panels:
        # local_context keeps fpdf2's idea of the current font and colours true after the clip's "Q"
        with pdf.local_context(), pdf.rect_clip(p.x, p.y, p.width, p.height):
            for m in _layers(p.rec, "raster"):
                if isinstance(m, tuple):
                    _, x, y, px = m
                    pdf.image(Image.fromarray(px), p.x + x, p.y + y, px.shape[1], px.shape[0])
                    continue
                colour = [int(v) for v in _srgb8(np.asarray(m.rgba)[:3])]
                if isinstance(m, raster.Line):
                    pdf.set_draw_color(*colour)
                    pdf.set_line_width(m.width)
                    on, off = m.dash
                    pdf.set_dash_pattern(on, off, m.phase) if on > 0 and off > 0 else pdf.set_dash_pattern()
                    pdf.line(p.x + m.x0, p.y + m.y0, p.x + m.x1, p.y + m.y1)
                elif isinstance(m, raster.Disc):
                    pdf.set_fill_color(*colour)
                    pdf.circle(p.x + m.x, p.y + m.y, m.radius, style="F")
                elif isinstance(m, raster.Polygon):
                    pdf.set_fill_color(*colour)
                    pdf.polygon([(p.x + x, p.y + y) for x, y in m.points], style="F")
                elif isinstance(m, raster.Text):
                    pdf.set_text_color(*colour)
                    pdf.set_font(FAMILIES[m.font], size=m.size * PT_PER_PX)
                    pdf.text(p.x + m.x, p.y + m.y, m.text)
    return bytes(pdf.output())


_STARTXREF = re.compile(rb"startxref\s+(\d+)\s+%%EOF\s*$")


#: The root attribute of an SVG that carries the config digest.
SVG_DIGEST = "data-projrender-digest"


def svg_digest(path: Path) -> str | None:
    """The config digest an SVG written by ``svg`` carries, or None (unreadable, not XML, none)."""
    from xml.etree import ElementTree

    try:
        return ElementTree.parse(path).getroot().get(SVG_DIGEST)
    except (OSError, ElementTree.ParseError):
        return None


def pdf_digest(path: Path) -> str | None:
    """The config digest a PDF written by ``pdf`` carries, or None when the
    file is not a complete PDF (header, cross-reference table where
    startxref says, end marker) or has none."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    end = _STARTXREF.search(data[-64:])
    if not data.startswith(b"%PDF-") or end is None:
        return None
    offset = int(end.group(1))
    if data[offset:offset + 4] != b"xref":
        return None
    found = re.search(rb"/Keywords \(" + re.escape(PDF_DIGEST_PREFIX.encode()) + rb"([0-9a-f]+)\)", data)
    return found.group(1).decode() if found else None
