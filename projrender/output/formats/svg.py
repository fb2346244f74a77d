"""``svg``: a frame or figure sheet as SVG 1.1 text (README "Vector output"):
fonts embedded as @font-face subsets, one clip path per panel, marks in
drawing order; the config digest on the root element."""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np

from ...drawing.marks import Disc, Line, Polygon, Text
from ..atomic import write_text
from ..document import (FALLBACKS, FAMILIES, TRANSLUCENCY, Document, advance_width, font_subset, hex_colour, layers,
                        png_bytes, texts_by_font)

#: The namespace of SVG 1.1's ``xlink:href`` (an image's data).
XLINK = "http://www.w3.org/1999/xlink"
#: The root attribute of an SVG that carries the config digest.
SVG_DIGEST = "data-projrender-digest"


def digest(path: Path) -> str | None:
    """The config digest an SVG written by ``render`` carries, or None (unreadable, not XML, none)."""
    from xml.etree import ElementTree

    try:
        return ElementTree.parse(path).getroot().get(SVG_DIGEST)
    except (OSError, ElementTree.ParseError):
        return None


def _f(v: float) -> str:
    return f"{float(v):.3f}".rstrip("0").rstrip(".")


def _svg_mark(m) -> str:
    if isinstance(m, tuple):  # an image layer
        _, x, y, px = m
        data = base64.b64encode(png_bytes(px)).decode()
        return (f'<image x="{x}" y="{y}" width="{px.shape[1]}" height="{px.shape[0]}" '
                f'xlink:href="data:image/png;base64,{data}"/>')  # SVG 1.1's attribute: Inkscape 1.2 reads no other
    if isinstance(m, Line):
        on, off = m.dash
        dash = (f' stroke-dasharray="{_f(on)} {_f(off)}" stroke-dashoffset="{_f(m.phase)}"'
                if on > 0 and off > 0 else "")
        return (f'<line x1="{_f(m.x0)}" y1="{_f(m.y0)}" x2="{_f(m.x1)}" y2="{_f(m.y1)}" stroke="{hex_colour(m.rgba)}"'
                f'{_opacity("stroke", m.rgba)} stroke-width="{_f(m.width)}"{dash}/>')
    if isinstance(m, Disc):
        return (f'<circle cx="{_f(m.x)}" cy="{_f(m.y)}" r="{_f(m.radius)}" fill="{hex_colour(m.rgba)}"'
                f'{_opacity("fill", m.rgba)}/>')
    if isinstance(m, Polygon):
        pts = " ".join(f"{_f(x)},{_f(y)}" for x, y in m.points)
        return f'<polygon points="{pts}" fill="{hex_colour(m.rgba)}"{_opacity("fill", m.rgba)}/>'
    if isinstance(m, Text):
        fallback, weight = FALLBACKS[m.font]
        family = html.escape(f'"{FAMILIES[m.font]}", {fallback}')
        length = advance_width(m.text, m.size, m.font)
        return (f'<text x="{_f(m.x)}" y="{_f(m.y)}" font-family="{family}" font-weight="{weight}" '
                f'font-size="{m.size}" textLength="{_f(length)}" lengthAdjust="spacingAndGlyphs" '
                f'fill="{hex_colour(m.rgba)}"{_opacity("fill", m.rgba)}>{html.escape(m.text, quote=False)}</text>')
    raise TypeError(f"no SVG form for {type(m).__name__}")


def _opacity(kind: str, rgba) -> str:
    a = float(np.asarray(rgba)[3])
    return "" if a >= 1.0 else f' {kind}-opacity="{_f(a)}"'


def render(doc: Document, translucency: str = "raster") -> str:
    """The document as SVG 1.1/2 text: its physical size in pt (the viewBox
    in pixels), fonts as @font-face subsets (base64 TTF, no external
    reference), one clipPath per panel, marks in drawing order. ``translucency="vector"`` draws translucent marks with SVG opacity
    instead of their raster patch (what a browser blends in sRGB: wrong, kept
    to measure against)."""
    if translucency not in TRANSLUCENCY:
        raise ValueError(f"translucency: one of {TRANSLUCENCY}, not {translucency!r}")
    faces = []
    for font, chars in sorted(texts_by_font(doc, translucency).items()):
        data = base64.b64encode(font_subset(font, chars)).decode()
        faces.append(f'@font-face{{font-family:"{FAMILIES[font]}";font-weight:{FALLBACKS[font][1]};'
                     f'src:url(data:font/ttf;base64,{data}) format("truetype")}}')
    page = f'width="{_f(doc.width * doc.pt_per_px)}pt" height="{_f(doc.height * doc.pt_per_px)}pt"'  # its physical size
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="{XLINK}" version="1.1" {page} '
           f'viewBox="0 0 {doc.width} {doc.height}" {SVG_DIGEST}="{doc.digest}">',
           "<defs>", "<style>", *faces,
           "text{white-space:pre;font-kerning:none}", "line{stroke-linecap:butt}", "</style>"]
    for i, p in enumerate(doc.panels):
        out.append(f'<clipPath id="panel-{i}"><rect x="0" y="0" width="{p.width}" height="{p.height}"/></clipPath>')
    out.append("</defs>")
    if doc.background is not None:
        out.append(f'<rect x="0" y="0" width="{doc.width}" height="{doc.height}" fill="{hex_colour(doc.background)}"/>')
    for i, p in enumerate(doc.panels):
        out.append(f'<g class="panel" transform="translate({p.x} {p.y})" clip-path="url(#panel-{i})">')
        out.extend(_svg_mark(m) for m in layers(p.rec, translucency))
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


class SVG:
    """The SVG vector format (see ``formats``)."""

    suffix = ".svg"
    record_key = "vector"  # the frame record's key (the SVG was the first vector file)

    def write(self, path: Path, document: Document) -> None:
        write_text(path, render(document))

    def digest(self, path: Path) -> str | None:
        return digest(path)


FORMAT = SVG()
