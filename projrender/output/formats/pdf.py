"""``pdf``: a frame or figure sheet as a one-page PDF (fpdf2), the same layers
as the SVG, fonts embedded as TrueType subsets, the config digest in its
Keywords, a fixed creation date (the same frame gives the same bytes)."""

from __future__ import annotations

import datetime
import logging
import math
import re
from pathlib import Path

import numpy as np

from ...drawing.marks import Disc, Line, Polygon, Text
from ..atomic import write_bytes
from ..document import FAMILIES, Document, font_file, layers, srgb8, texts_by_font

#: The PDF's Keywords entry carries the config digest after this prefix.
PDF_DIGEST_PREFIX = "projrender:digest="
#: A fixed creation date, so the same frame gives the same PDF bytes.
PDF_DATE = datetime.datetime(2000, 1, 1, tzinfo=datetime.timezone.utc)
_STARTXREF = re.compile(rb"startxref\s+(\d+)\s+%%EOF\s*$")


#: Decimals of the page size in the PDF (fpdf2 writes the MediaBox to 0.01 pt).
PAGE_DECIMALS = 2
#: What takes an exact page size below itself (PAGE_DECIMALS' last digit).
PAGE_ROUNDING = 1e-6


def page_px(px: int, pt_per_px: float) -> float:
    """The page's side, in pixels, for a side of ``px`` pixels. pdftoppm takes
    the ceiling of the side in points (as it parses them) times dpi / 72, so
    a side like 35.52 pt (148 px at 300 dpi) comes out a pixel long; a side
    in whole quarter points parses exactly (every side at 96, 72 or 144 dpi)
    and is written as it is, any other is written PAGE_DECIMALS' last digit
    short (0.01 pt, 0.04 px at 300 dpi)."""
    exact = px * pt_per_px
    if math.isclose(exact * 4, round(exact * 4), rel_tol=0.0, abs_tol=PAGE_ROUNDING):
        return float(px)
    written = math.floor(exact * 10 ** PAGE_DECIMALS - PAGE_ROUNDING) / 10 ** PAGE_DECIMALS
    return written / pt_per_px


#: fpdf2 writes an image's placement to 0.01 pt; images are drawn this
#: much (pt) inside their pixels' edges at least (see ``image_box``).
IMAGE_INSET_PT = 0.001
PLACEMENT_STEP_PT = 0.01


def image_box(x: int, y: int, w: int, h: int, pt_per_px: float, page_h: float) -> tuple[float, float, float, float]:
    """Where to place (fpdf2's x, y, w, h in pixel units) a ``w`` x ``h``
    image whose top-left pixel is (x, y), on a page ``page_h`` pixels high
    (``page_px``'s), so that a viewer at the document's dpi draws it on the
    PNG's pixel grid. poppler's Splash covers device pixels floor(left) to
    floor(right) + 1: an image whose edges fall exactly on pixel boundaries
    comes out a pixel wider and tall and is resampled (blurred: 2.5-3.2 %
    of the grid's pixels off). Its edges are written just inside (at least
    IMAGE_INSET_PT, at most 0.011 pt: 0.015 px at 96 dpi, 0.046 px at 300),
    on the 0.01 pt steps fpdf2 writes, so it covers exactly its pixels."""
    step = PLACEMENT_STEP_PT
    left = math.ceil((x * pt_per_px + IMAGE_INSET_PT) / step) * step
    right = math.floor(((x + w) * pt_per_px - IMAGE_INSET_PT) / step) * step
    page = round(page_h * pt_per_px, PAGE_DECIMALS)  # the MediaBox's height, as written
    top = math.floor((page - y * pt_per_px - IMAGE_INSET_PT) / step) * step  # PDF's y runs up from the bottom
    bottom = math.ceil((page - (y + h) * pt_per_px + IMAGE_INSET_PT) / step) * step
    return left / pt_per_px, (page - top) / pt_per_px, (right - left) / pt_per_px, (top - bottom) / pt_per_px


def render(doc: Document) -> bytes:
    """The document as a one-page PDF (fpdf2): the same layers as the SVG,
    fonts embedded as TrueType subsets, the digest in its Keywords. The
    user unit is one pixel, ``doc.pt_per_px`` points: the page has the
    document's physical size, and ``pdftoppm -r DPI`` (the document's dpi)
    draws it on the pixel grid of the PNG."""
    from fpdf import FPDF
    from PIL import Image

    logging.getLogger("fontTools.subset").setLevel(logging.ERROR)
    page_h = page_px(doc.height, doc.pt_per_px)
    pdf = FPDF(unit=doc.pt_per_px, format=(page_px(doc.width, doc.pt_per_px), page_h))
    pdf.set_auto_page_break(False)
    pdf.set_margin(0)
    pdf.set_creation_date(PDF_DATE)
    pdf.set_creator("projrender")
    pdf.set_keywords(PDF_DIGEST_PREFIX + doc.digest)
    for font in texts_by_font(doc):
        pdf.add_font(FAMILIES[font], "", str(font_file(font)))
    pdf.add_page()
    if doc.background is not None:
        pdf.set_fill_color(*(int(v) for v in srgb8(doc.background)))
        pdf.rect(0, 0, doc.width, doc.height, style="F")
    for p in doc.panels:
        # local_context keeps fpdf2's idea of the current font and colours true after the clip's "Q"
        with pdf.local_context(), pdf.rect_clip(p.x, p.y, p.width, p.height):
            for m in layers(p.rec, "raster"):
                if isinstance(m, tuple):
                    _, x, y, px = m
                    pdf.image(Image.fromarray(px), *image_box(p.x + x, p.y + y, px.shape[1], px.shape[0],
                                                              doc.pt_per_px, page_h))
                    continue
                colour = [int(v) for v in srgb8(np.asarray(m.rgba)[:3])]
                if isinstance(m, Line):
                    pdf.set_draw_color(*colour)
                    pdf.set_line_width(m.width)
                    on, off = m.dash
                    pdf.set_dash_pattern(on, off, m.phase) if on > 0 and off > 0 else pdf.set_dash_pattern()
                    pdf.line(p.x + m.x0, p.y + m.y0, p.x + m.x1, p.y + m.y1)
                elif isinstance(m, Disc):
                    pdf.set_fill_color(*colour)
                    pdf.circle(p.x + m.x, p.y + m.y, m.radius, style="F")
                elif isinstance(m, Polygon):
                    pdf.set_fill_color(*colour)
                    pdf.polygon([(p.x + x, p.y + y) for x, y in m.points], style="F")
                elif isinstance(m, Text):
                    pdf.set_text_color(*colour)
                    pdf.set_font(FAMILIES[m.font], size=m.size * doc.pt_per_px)
                    pdf.text(p.x + m.x, p.y + m.y, m.text)
    return bytes(pdf.output())


def digest(path: Path) -> str | None:
    """The config digest a PDF written by ``render`` carries, or None when the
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


class PDF:
    """The PDF vector format (see ``formats``)."""

    suffix = ".pdf"
    record_key = "vector_pdf"

    def write(self, path: Path, document: Document) -> None:
        write_bytes(path, render(document))

    def digest(self, path: Path) -> str | None:
        return digest(path)


FORMAT = PDF()
