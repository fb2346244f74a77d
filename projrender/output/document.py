"""Vector documents: a frame's (or a figure sheet's) panels as recorded marks, for SVG and PDF (README "Vector output").

A document is a set of placed panels, each a ``marks.Recorder``: its raster
layer (the traced scene, translucent faces, the image plane) as an embedded
image, then its marks in the order the rasteriser drew them, clipped to the
panel. Opaque lines, markers, polygons and text are vectors; what the
rasteriser composited translucently (label backdrops, text shadows,
translucent lines) is a ``marks.Patch``: the rasteriser's own linear-light
result, embedded as an image that is opaque where those marks changed a
pixel, so a browser or PDF viewer, which would blend opacity in sRGB, has
nothing to blend. Text uses the TTF the raster uses (OpenImageIO's Droid
fonts), embedded as a subset, and stays selectable. Coordinates are raster
pixels (y down). The formats that write a document are ``formats/svg.py``
and ``formats/pdf.py``.
"""

from __future__ import annotations

import io
import logging
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from ..drawing import arrange
from ..drawing.marks import Image, Patch, Recorder, Text
from ..drawing.text import FONT, FONT_BOLD, MONO
from ..maths.spaces import POINTS_PER_INCH
from .images import encode_srgb8

#: Font family names in the documents: not a system font's name, so the
#: embedded face is the one used.
FAMILIES = {FONT: "projrender-DroidSans", FONT_BOLD: "projrender-DroidSans-Bold", MONO: "projrender-DroidSansMono"}
#: Per font, the families a viewer that does not read the embedded face
#: (librsvg, Inkscape: no @font-face) falls back to, closest widths first,
#: ending with a generic family, and the weight it asks for.
_SANS = '"Droid Sans", "Open Sans", "Noto Sans", Arial, "Liberation Sans", sans-serif'
FALLBACKS = {FONT: (_SANS, "normal"), FONT_BOLD: (_SANS, "bold"),
             MONO: ('"Droid Sans Mono", "DejaVu Sans Mono", "Liberation Mono", monospace', "normal")}
#: How translucent marks are written: "raster" (the rasteriser's pixels, as
#: images: right) or "vector" (their marks with opacity, blended by the
#: viewer in sRGB: kept to measure against).
TRANSLUCENCY = ("raster", "vector")


@dataclass
class Placed:
    """A panel's recorder at (x, y) in the document, ``width`` x ``height`` px."""

    x: int
    y: int
    width: int
    height: int
    rec: Recorder


#: Pixels per inch of a document unless its config says otherwise (a CSS pixel).
DEFAULT_DPI = 96


@dataclass
class Document:
    """What a vector file shows: ``width`` x ``height`` pixels of placed
    panels, at ``dpi`` pixels per inch (its physical size: a page of
    width x 72 / dpi points)."""

    width: int
    height: int
    panels: list[Placed]
    digest: str
    background: np.ndarray | None = None  # (3,) linear, under everything (a figure sheet)
    dpi: float = DEFAULT_DPI

    @property
    def pt_per_px(self) -> float:
        """Points per pixel: the page's scale."""
        return POINTS_PER_INCH / self.dpi


def frame_document(recorders: list[Recorder], size: tuple[int, int], mode: str, digest: str,
                   dpi: float = DEFAULT_DPI, strip: tuple | None = None) -> Document:
    """A frame's panels laid out as ``arrange.panel_grid`` lays them out; ``size``
    is a panel's (height, width); ``dpi`` the frame's (``image.dpi``);
    ``strip``: the label strip under the panels, (its Recorder, height)."""
    h, w = size
    origins, (height, width) = arrange.panel_origins(len(recorders), mode, size)
    panels = [Placed(x, y, w, h, rec) for (x, y), rec in zip(origins, recorders)]
    if strip is not None and strip[0] is not None:
        panels.append(Placed(0, height, width, strip[1], strip[0]))
        height += strip[1]
    return Document(width, height, panels, digest, dpi=dpi)


def figure_document(cells: list[list[Recorder]], origins: list[tuple[int, int]], size: tuple[int, int],
                    mode: str, captions: Recorder, sheet: tuple[int, int], digest: str,
                    background, dpi: float = DEFAULT_DPI) -> Document:
    """A figure sheet: each cell's frame at its origin (x, y), then the
    captions (a recorder without a raster layer). ``sheet``: (height, width);
    ``background``: linear RGB (the theme's figure background); ``dpi``: the
    sheet's (``figure.dpi``)."""
    panels = []
    for recorders, (x, y) in zip(cells, origins):
        frame = frame_document(recorders, size, mode, digest)
        panels += [Placed(p.x + x, p.y + y, p.width, p.height, p.rec) for p in frame.panels]
    panels.append(Placed(0, 0, sheet[1], sheet[0], captions))
    return Document(sheet[1], sheet[0], panels, digest, np.asarray(background, np.float64), dpi)


def srgb8(linear) -> np.ndarray:
    """8-bit sRGB of linear colours, the PNG encoder's own rounding."""
    return encode_srgb8(np.asarray(linear, np.float32))


def hex_colour(rgba) -> str:
    r, g, b = (int(v) for v in srgb8(np.asarray(rgba)[:3]))
    return f"#{r:02x}{g:02x}{b:02x}"


def rgba8(pixels: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """(h, w, 3) linear -> (h, w, 3 or 4) uint8 sRGB, alpha 255 where ``mask``."""
    srgb = srgb8(pixels)
    if mask is None:
        return srgb
    return np.dstack([srgb, np.where(mask, 255, 0).astype(np.uint8)])


def png_bytes(pixels: np.ndarray) -> bytes:
    import imageio.v3 as iio

    return iio.imwrite("<bytes>", pixels, extension=".png")


def layers(rec: Recorder, translucency: str):
    """The panel's layers in drawing order: ("image", x, y, uint8 pixels) or a
    vector mark. ``translucency``: "raster" (Patches as images) or "vector"
    (their marks with opacity, as a browser blends it: for comparison)."""
    if rec.base is not None:
        yield ("image", 0, 0, rgba8(rec.base))
    for mark in rec.marks:
        if isinstance(mark, Patch):
            if translucency == "vector" and mark.marks:
                yield from mark.marks
            else:
                yield ("image", mark.x, mark.y, rgba8(mark.pixels, mark.mask))
        elif isinstance(mark, Image):
            yield ("image", mark.x, mark.y, rgba8(mark.pixels))
        else:
            yield mark


def font_file(font: str) -> Path:
    """The TTF OpenImageIO renders ``font`` (drawing.text.FONT, ...) with."""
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
    tt = TTFont(font_file(font), recalcTimestamp=False)  # the font file's own date: the same bytes every run
    sub = subset.Subsetter(options)
    sub.populate(text=chars)
    sub.subset(tt)
    out = io.BytesIO()
    tt.save(out)
    return out.getvalue()


@lru_cache(maxsize=8)
def _advances(font: str) -> tuple[dict, dict, int]:
    """``font``'s (character -> glyph name, glyph name -> advance, units per em)."""
    from fontTools.ttLib import TTFont

    tt = TTFont(font_file(font), lazy=True)
    return tt.getBestCmap(), {name: adv for name, (adv, _) in tt["hmtx"].metrics.items()}, tt["head"].unitsPerEm


@lru_cache(maxsize=4096)
def advance_width(text: str, size: int, font: str) -> float:
    """The width (px) ``text`` takes set in ``font`` at ``size`` px without
    kerning: the sum of its glyphs' advances (what a viewer with the
    embedded face lays out; a viewer with another face is held to it)."""
    cmap, advance, em = _advances(font)
    notdef = advance.get(".notdef", 0)
    return sum(advance.get(cmap.get(ord(c), ".notdef"), notdef) for c in text) * size / em


def texts_by_font(doc: Document, translucency: str = "raster") -> dict[str, str]:
    """Font -> the characters the document sets in it (the Text marks drawn
    as vectors: those in a Patch are in its image unless ``translucency``
    is "vector")."""
    used: dict[str, set] = {}
    for p in doc.panels:
        for mark in p.rec.marks:
            inner = mark.marks if isinstance(mark, Patch) and translucency == "vector" else [mark]
            for m in inner:
                if isinstance(m, Text):
                    used.setdefault(m.font, set()).update(m.text)
    return {font: "".join(sorted(chars)) for font, chars in used.items()}
