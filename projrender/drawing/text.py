"""Text in panels, with OpenImageIO's bundled fonts (``ImageBufAlgo.render_text``).

Text is rendered into a coverage mask, then composited in linear light like
every overlay, and recorded for vector output (``marks.Text``). Masks and
measures are cached by (text, size, font): titles and matrix entries repeat.
``text_size_px`` is the rule for a panel's text size.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import OpenImageIO as oiio

from .marks import Polygon, Text, drawing

FONT = "DroidSans"
FONT_BOLD = "DroidSans-Bold"
MONO = "DroidSansMono"
#: Label text height as a share of the panel height (with a floor in pixels).
TEXT_SCALE = 1 / 30
MIN_TEXT_PX = 11
#: A size within this of a whole pixel counts as that pixel: float error
#: only, so text is never below the size asked (7 pt at 300 dpi is 29.17 px:
#: 30 px, 7.2 pt).
TEXT_PX_SLACK = 1e-6
SHADOW = np.array([0.0, 0.0, 0.0])


def text_size_px(height: int, size: float | None = None, least: float = MIN_TEXT_PX) -> int:
    """Font size (px) for a panel of ``height`` pixels: the configured
    ``size`` or TEXT_SCALE of the height, and never below MIN_TEXT_PX nor
    ``least`` (the smallest readable text at the panel's physical size, px)."""
    floor = max(MIN_TEXT_PX, math.ceil(least - TEXT_PX_SLACK))
    return max(floor, int(round(size)) if size else int(round(height * TEXT_SCALE)))


@lru_cache(maxsize=4096)
def text_mask(text: str, size: int, font: str = FONT) -> tuple[np.ndarray, int, int]:
    """Coverage of ``text`` (h, w) float32 in [0, 1], and the offset (dx, dy)
    of the mask's top-left from the text origin (left end of the baseline)."""
    roi = oiio.ImageBufAlgo.text_size(text, size, font)
    if not roi.defined or roi.width <= 0 or roi.height <= 0:
        return np.zeros((0, 0), np.float32), 0, 0
    buf = oiio.ImageBuf(oiio.ImageSpec(roi.width, roi.height, 1, oiio.FLOAT))
    if not oiio.ImageBufAlgo.render_text(buf, -roi.xbegin, -roi.ybegin, text, size, font, (1.0,)):
        raise RuntimeError(f"OpenImageIO could not render text with font {font!r}: {oiio.geterror()}")
    return np.asarray(buf.get_pixels(oiio.FLOAT))[..., 0].copy(), roi.xbegin, roi.ybegin


@lru_cache(maxsize=4096)
def measure(text: str, size: int, font: str = FONT) -> tuple[int, int, int]:
    """(width, ascent, descent) in pixels."""
    roi = oiio.ImageBufAlgo.text_size(text, size, font)
    return roi.xend, -roi.ybegin, roi.yend


def draw_text(image: np.ndarray, x: float, y: float, text: str, color, size: int = 14, font: str = FONT,
              align: str = "left", shadow: bool = True, backdrop: float = 0.0,
              inside: bool = False) -> tuple[int, int, int, int]:
    """Composite ``text`` with its baseline starting at (x, y) (align: left,
    centre, right of x), over a darkened box when ``backdrop`` > 0 (its
    opacity), moved into the image when ``inside``. Returns the drawn box
    (x0, y0, x1, y1)."""
    mask, dx, dy = text_mask(text, size, font)
    if mask.size == 0:
        return (int(x), int(y), int(x), int(y))
    width = measure(text, size, font)[0]
    x0 = int(round(x - (width / 2 if align == "centre" else width if align == "right" else 0))) + dx
    y0 = int(round(y)) + dy
    if inside:
        margin = 3
        x0 = min(max(x0, margin), image.shape[1] - mask.shape[1] - margin)
        y0 = min(max(y0, margin), image.shape[0] - mask.shape[0] - margin)
    if backdrop > 0:
        pad = max(2, size // 5)
        fill_rect(image, x0 - pad, y0 - pad, x0 + mask.shape[1] + pad, y0 + mask.shape[0] + pad, (0, 0, 0), backdrop)
    if shadow:
        region = (x0 + 1, y0 + 1, x0 + 1 + mask.shape[1], y0 + 1 + mask.shape[0])
        with drawing(image, translucent=True, region=region) as rec:
            _blend(image, mask * 0.75, x0 + 1, y0 + 1, SHADOW)
            if rec is not None:
                rec.add(Text(x0 - dx + 1, y0 - dy + 1, text, size, font, np.append(SHADOW, 0.75)))
    with drawing(image, translucent=False) as rec:
        _blend(image, mask, x0, y0, np.asarray(color, np.float32))
        if rec is not None:  # the baseline origin where the text really went
            rec.add(Text(x0 - dx, y0 - dy, text, size, font, np.append(np.asarray(color, np.float64)[:3], 1.0)))
    return (x0, y0, x0 + mask.shape[1], y0 + mask.shape[0])


def _blend(image, mask, x0, y0, color):
    h, w = image.shape[:2]
    ys, xs = slice(max(0, y0), min(h, y0 + mask.shape[0])), slice(max(0, x0), min(w, x0 + mask.shape[1]))
    if ys.start >= ys.stop or xs.start >= xs.stop:
        return
    m = mask[ys.start - y0:ys.stop - y0, xs.start - x0:xs.stop - x0, None]
    image[ys, xs] = image[ys, xs] * (1.0 - m) + color * m


def fill_rect(image, x0, y0, x1, y1, color, alpha: float) -> None:
    """Darken or tint a rectangle (for legible label backgrounds)."""
    h, w = image.shape[:2]
    x0, x1, y0, y1 = max(0, int(x0)), min(w, int(x1)), max(0, int(y0)), min(h, int(y1))
    if x0 < x1 and y0 < y1:
        with drawing(image, translucent=alpha < 1, region=(x0, y0, x1, y1)) as rec:
            image[y0:y1, x0:x1] = image[y0:y1, x0:x1] * (1 - alpha) + np.asarray(color, np.float32) * alpha
            if rec is not None:
                rec.add(Polygon(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float),
                                       np.append(np.asarray(color, np.float64)[:3], alpha)))


def text_extent(text: str, size: int, font: str | None = None) -> tuple[int, int, int, int]:
    """The box (x0, y0, x1, y1) the glyphs of ``text`` cover, relative to its
    origin (left end of the baseline)."""
    mask, dx, dy = text_mask(text, size, font or FONT)
    return dx, dy, dx + mask.shape[1], dy + mask.shape[0]
