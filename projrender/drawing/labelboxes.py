"""What goes in a panel's text boxes, and drawing them once the solver has placed them.

The builders (``block``: stacked lines on one backdrop; ``matrix_box``: the
live P(O) with changed entries highlighted; ``legend_box``: a colour bar
with round ticks and its unit) make ``labels.Label``s; ``draw_labels``
draws what ``labels.solve`` placed, each backdrop just opaque enough for
its texts' WCAG ratio against the pixels under it (``labels.backdrop_opacity``).
Colours are a theme's, linear (``Colours``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..maths.tolerances import MATRIX_CHANGE_TOLERANCE
from . import raster
from .text import FONT, FONT_BOLD, MONO, draw_text, fill_rect, measure, text_extent, text_mask
from .labels import (CONTRAST_MARGIN, Label, PanelLayout, TextLine, backdrop_opacity, luminance,
                     nice_ticks, required_contrast, tick_format)
from .marks import Image, drawing
from .target import Target

@dataclass(frozen=True)
class Colours:
    """A theme's colours, linear RGB (3,), and its backdrop opacities."""

    text: np.ndarray
    dim: np.ndarray
    highlight: np.ndarray
    backdrop: np.ndarray
    backdrop_opacity: float
    matrix_opacity: float
    screen: np.ndarray
    figure_background: np.ndarray


#: Colours for boxes built only to be measured.
SIZING_COLOURS = Colours(*([np.zeros(3)] * 4), 0.0, 0.0, np.zeros(3), np.zeros(3))


def pad_for(size: int) -> int:
    return max(2, size // 5)


def block(kind: str, name: str, lines: list[tuple], pad: int, floor: float, gap: float = 1.3) -> Label:
    """A label of stacked lines (text, size, font, colour) on one backdrop."""
    texts, baseline, ext = [], 0, []
    for k, (text, size, font, colour) in enumerate(lines):
        if k:
            baseline += int(round(gap * size))
        e = text_extent(text, size, font)
        ext.append((e[0], baseline + e[1], e[2], baseline + e[3]))
        texts.append(TextLine(0, baseline, text, size, font, np.asarray(colour, np.float64), 0,
                          font == FONT_BOLD))
    return _framed(kind, name, texts, ext, pad, pad, floor)


def _framed(kind, name, texts, ext, pad_x, pad_y, floor) -> Label:
    """Shift texts (origins in a local frame, glyph boxes ``ext``) into a
    box padded by (pad_x, pad_y), with one backdrop over all of it."""
    x0, y0 = int(min(e[0] for e in ext)), int(min(e[1] for e in ext))
    w = int(max(e[2] for e in ext)) - x0 + 2 * pad_x
    h = int(max(e[3] for e in ext)) - y0 + 2 * pad_y
    for t in texts:
        t.x, t.y = t.x + pad_x - x0, t.y + pad_y - y0
    return Label(kind, name, w, h, texts, [(0, 0, w, h)], [], floor=floor)


#: Significant digits of a matrix entry in a panel, and in a figure's label strip.
MATRIX_DIGITS = 4
STRIP_MATRIX_DIGITS = 3


def format_entry(x: float, digits: int = MATRIX_DIGITS) -> str:
    """A matrix entry in a fixed width: 0 shows as 0, others with ``digits`` significant digits."""
    if x == 0:
        return "0"
    return f"{x:.{digits}g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.{digits - 2}e}"


def changed_entries(m: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """(4, 4) bool: the entries of ``m`` that moved since ``previous`` by more
    than MATRIX_CHANGE_TOLERANCE of the largest entry (none without a previous)."""
    if previous is None:
        return np.zeros(np.shape(m), bool)
    return np.abs(m - previous) > MATRIX_CHANGE_TOLERANCE * max(1.0, float(np.abs(m).max()))


#: A label strip's matrix has columns this many text sizes apart (a panel's,
#: one) and rows this many text sizes high (a panel's, 1.35): a denser table
#: under the frame, where nothing else competes with it.
COMPACT_COLUMN_GAP = 0.6
COMPACT_LINE = 1.25


def matrix_box(m: np.ndarray, previous: np.ndarray | None, size: int, colours: Colours,
               heading: str = "P(O) = clip_from_eye", compact: bool = False) -> Label:
    """The 4x4 matrix as a table under its heading; entries that changed
    since ``previous`` in the highlight colour. ``compact`` (a figure's
    label strip): "P(O) =" left of the table, entries to STRIP_MATRIX_DIGITS.
    A Label to place."""
    digits = STRIP_MATRIX_DIGITS if compact else MATRIX_DIGITS
    cells = [[format_entry(v, digits) for v in row] for row in m]
    col_w = [max(measure(cells[r][c], size, MONO)[0] for r in range(4)) for c in range(4)]
    line = int(round(size * (COMPACT_LINE if compact else 1.35)))
    changed = changed_entries(m, previous)
    if compact:
        name = "P(O) ="
        left = measure(name, size, FONT)[0] + size // 2
        texts = [TextLine(0, int(round(1.5 * line + size / 2)), name, size, FONT, colours.dim)]
        top = 0
    else:
        left, top = 0, line
        texts = [TextLine(0, size, heading, size, FONT, colours.dim)]
    gap = int(round(size * (COMPACT_COLUMN_GAP if compact else 1.0)))  # between columns
    right = left + np.cumsum(col_w) + gap * np.arange(4)
    for r in range(4):
        for c in range(4):
            text = cells[r][c]
            texts.append(TextLine(int(right[c] - measure(text, size, MONO)[0]), top + r * line + size,
                                  text, size, MONO, colours.highlight if changed[r, c] else colours.text))
    ext = [tuple(np.add(text_extent(t.text, t.size, t.font), (t.x, t.y, t.x, t.y))) for t in texts]
    ext.append((0, 0, int(right[-1]), top + 4 * line))  # the table's cell grid, whatever the digits
    return _framed("matrix", "P(O) matrix", texts, ext, 6, 4, colours.matrix_opacity)


#: A wide matrix entry as format_entry writes it (a sign, 4 significant digits
#: after a zero): what a strip is sized for (a wider one narrows its text).
WIDEST_ENTRY = -0.01234


def matrix_box_size(size: int, compact: bool = True) -> tuple[int, int]:
    """(width, height) px of a matrix box at text ``size`` with wide entries
    (WIDEST_ENTRY); ``compact``: a label strip's."""
    box = matrix_box(np.full((4, 4), WIDEST_ENTRY), None, size, SIZING_COLOURS, compact=compact)
    return box.width, box.height


#: A colour bar shorter than this (pixels) says nothing: the legend is left out.
MIN_LEGEND_BAR_PX = 8
#: The legend's most ticks, and the unit each ``color_by`` is in.
LEGEND_MAX_TICKS = 5
LEGEND_UNITS = {"distance": "distance (scene units)", "depth": "depth -z_e (scene units)",
                "ndc-depth": "z_n (no unit)"}


def legend_box(target: Target, colors: np.ndarray, lo: float, hi: float, name: str, size: int,
               colours: Colours) -> Label | None:
    """A vertical colour bar (colors (k, 4) linear, bottom = lo) with ticks
    at round values and the unit under it; None when the panel is too small."""
    h = target.height
    pad = pad_for(size)
    digit = text_extent("0", size)
    text_h = digit[3] - digit[1]
    bar_w = max(8, size * 2 // 3)
    tick = max(3, size // 3)
    caption = LEGEND_UNITS.get(name, name)
    cap = text_extent(caption, size)
    bar_top = text_h // 2 + 2 * pad
    bar_h = min(max(40, h // 3), h - 2 * bar_top - (cap[3] - cap[1]) - 6 * pad)
    if bar_h < MIN_LEGEND_BAR_PX:
        return None
    room = 1 + (bar_h - 1) // (text_h + 2 * pad + 1)  # ticks whose labels do not touch
    ticks = nice_ticks(lo, hi, min(LEGEND_MAX_TICKS, room))
    if len(ticks) > room:
        ticks = [lo, hi] if room >= 2 else [hi]
    fmt = tick_format(ticks)
    values = [fmt.format(v) for v in ticks]
    label_w = max(measure(v, size)[0] for v in values)
    width = max(label_w + 3 * pad + tick + bar_w + 1, cap[2] - cap[0] + 2 * pad)
    bar_x0 = width - pad - bar_w
    right = bar_x0 - tick - 1 - pad
    ys = [bar_top + (hi - v) / (hi - lo) * (bar_h - 1) for v in ticks]
    texts, backdrops = [], []
    for v, y in zip(values, ys):
        base = int(round(y + text_h / 2))
        x = right - measure(v, size)[0]
        e = text_extent(v, size)
        backdrops.append((x + e[0] - pad, base + e[1] - pad, x + e[2] + pad, base + e[3] + pad))
        texts.append(TextLine(x, base, v, size, FONT, colours.text, len(backdrops) - 1))
    top = max(bar_top + bar_h, max(b[3] for b in backdrops)) + 1  # under the bar and the lowest tick's box
    base = top + pad - cap[1]
    x = width - pad - measure(caption, size)[0]
    backdrops.append((x + cap[0] - pad, base + cap[1] - pad, x + cap[2] + pad, base + cap[3] + pad))
    texts.append(TextLine(x, base, caption, size, FONT, colours.text, len(backdrops) - 1))
    height = base + cap[3] + pad
    k = len(colors)

    def marks(box):
        x0, y0 = box[0] + bar_x0, box[1] + bar_top
        rows = np.arange(bar_h)
        idx = np.minimum(k - 1, ((bar_h - 1 - rows) / max(bar_h - 1, 1) * (k - 1) + 0.5).astype(int))
        with drawing(target.image, translucent=False) as rec:
            target.image[y0:y0 + bar_h, x0:x0 + bar_w] = colors[idx, None, :3]
            if rec is not None:
                rec.add(Image(x0, y0, target.image[y0:y0 + bar_h, x0:x0 + bar_w].copy()))
        a = np.array([[x0 - tick, box[1] + y + 0.5] for y in ys])
        raster.draw_screen_segments(target, a, a + [tick, 0], np.append(colours.text, 1.0), width=1.0)

    label = Label("legend", caption, width, height, texts, backdrops, [], floor=colours.backdrop_opacity,
                      marks=marks)
    return label


def legend_bar(target: Target, colors: np.ndarray, lo: float, hi: float, name: str, size: int,
               colours: Colours, length: int) -> Label:
    """A horizontal colour bar ``length`` px long (colors (k, 4) linear, left
    = lo) with round ticks under it and the unit to its right: the legend of
    a figure sheet, whose frames share the sweep's one colour scale."""
    pad = pad_for(size)
    bar_h = max(6, int(round(size * 0.6)))
    tick = max(3, size // 3)
    ticks = nice_ticks(lo, hi, LEGEND_MAX_TICKS)
    fmt = tick_format(ticks)
    values = [fmt.format(v) for v in ticks]
    caption = LEGEND_UNITS.get(name, name)
    digit = text_extent("0", size)
    half = max(measure(v, size)[0] for v in values) // 2 + pad  # the end ticks' labels stay inside
    xs = [half + (v - lo) / (hi - lo) * (length - 1) for v in ticks]
    base = pad + bar_h + tick + pad - digit[1]
    texts = [TextLine(int(round(x - measure(v, size)[0] / 2)), base, v, size, FONT, colours.text)
             for v, x in zip(values, xs)]
    cap_x = half + length + 2 * pad
    texts.append(TextLine(cap_x, pad + bar_h // 2 + (digit[3] - digit[1]) // 2, caption, size, FONT,
                          colours.text, 1))
    width = cap_x + measure(caption, size)[0] + pad
    height = base + digit[3] + pad
    # backdrops under the texts only (the tick row, the caption), never over the bar
    backdrops = [(0, pad + bar_h + tick, cap_x - pad, int(height)), (cap_x - pad, 0, int(width), int(height))]
    k = len(colors)

    def marks(box):
        x0, y0 = box[0] + half, box[1] + pad
        idx = np.minimum(k - 1, (np.arange(length) / max(length - 1, 1) * (k - 1) + 0.5).astype(int))
        with drawing(target.image, translucent=False) as rec:
            target.image[y0:y0 + bar_h, x0:x0 + length] = colors[idx][None, :, :3]
            if rec is not None:
                rec.add(Image(x0, y0, target.image[y0:y0 + bar_h, x0:x0 + length].copy()))
        a = np.array([[box[0] + x + 0.5, y0 + bar_h] for x in xs])
        raster.draw_screen_segments(target, a, a + [0, tick], np.append(colours.text, 1.0), width=1.0)

    return Label("legend", caption, int(width), int(height), texts, backdrops, [],
                 floor=colours.backdrop_opacity, marks=marks)


def draw_labels(target: Target, layout: PanelLayout, colours: Colours) -> None:
    """Draw what the solver placed: leader lines and marks first, then each
    backdrop at the opacity its texts need against the pixels under it, then
    the texts; a label that carries its decisions (``Placed.decided``, from
    the layout it follows) keeps them. Fills ``layout.records`` and the
    decisions."""
    image = target.image
    for p in layout.placed:
        if p.leader is not None:
            raster.draw_screen_segments(target, np.array(p.leader[0])[None], np.array(p.leader[1])[None],
                                        np.append(p.label.texts[0].color, 0.9), width=1.0)
        if p.label.marks is not None:
            p.label.marks(p.box)
    for p in layout.placed:
        ox, oy = p.box[0], p.box[1]
        record = {"kind": p.label.kind, "text": p.label.text, "box": list(p.box), "leader": p.leader is not None,
                  "texts": []}
        decided = []
        for g, (bx0, by0, bx1, by1) in enumerate(p.label.backdrops):
            box = (ox + bx0, oy + by0, ox + bx1, oy + by1)
            group = [t for t in p.label.texts if t.backdrop == g]
            if p.decided is not None and g < len(p.decided):
                colour, alpha, inks = p.decided[g]
                for t, ink in zip(group, inks):
                    t.color = np.array(ink, np.float64)
            else:
                colour, alpha = _backdrop(image, box, group, colours, p.label.floor)
            decided.append((colour, alpha, [np.array(t.color, np.float64) for t in group]))
            if alpha > 0:
                fill_rect(image, *box, colour, alpha)
            for t in group:
                draw_text(image, ox + t.x, oy + t.y, t.text, t.color, t.size, t.font, shadow=False)
                record["texts"].append({"text": t.text, "origin": [ox + t.x, oy + t.y], "size": t.size,
                                        "font": t.font, "bold": t.bold, "color": [float(c) for c in t.color],
                                        "backdrop": list(box), "opacity": alpha})
        p.decided = decided
        layout.records.append(record)


def _backdrop(image: np.ndarray, box, texts: list[TextLine], colours: Colours,
              floor: float) -> tuple[np.ndarray, float]:
    """Colour and opacity (at least ``floor``) of the backdrop under
    ``texts``: the theme's backdrop (or, when a text cannot reach its ratio
    on it, black or white), just opaque enough that every text has its WCAG
    ratio against every pixel under ``box``. Texts no backdrop can carry
    (a mid-grey) take the theme's text colour, then black (in place)."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = max(0, box[0]), max(0, box[1]), min(w, box[2]), min(h, box[3])
    # each distinct luminance once: the opacities are per-pixel maxima, so the same (and the texts of a
    # label ask about the same pixels many times: a matrix's sixteen entries over a plain strip)
    under = np.unique(luminance(image[y0:y1, x0:x1].reshape(-1, 3)))
    for fallback in (None, colours.text, np.zeros(3)):
        if fallback is not None:
            for t in texts:
                t.color = np.asarray(fallback, np.float64)
        for colour in (colours.backdrop, np.zeros(3), np.ones(3)):
            y = float(luminance(colour))
            need = max((backdrop_opacity(under, _stroke_luminance(t, y, under), y,
                                             required_contrast(t.size, t.bold) * CONTRAST_MARGIN)
                        for t in texts), default=0.0)
            if need <= 1.0:
                return colour, max(floor, need)
    raise AssertionError("black text on an opaque white backdrop always reads")


def _stroke_luminance(t: TextLine, backdrop_y: float, under: np.ndarray) -> float:
    """The luminance a text's strokes can be counted on to have: small sizes
    never cover a pixel fully, so the strokes' best pixels are part text
    (their peak coverage m), part what is behind, taken at its worst: the
    darker of backdrop and pixels for light text, the lighter for dark."""
    mask = text_mask(t.text, t.size, t.font)[0]
    m = float(mask.max()) if mask.size else 1.0
    y = float(luminance(t.color))
    if y > backdrop_y:
        return m * y + (1 - m) * min(backdrop_y, float(under.min()) if under.size else backdrop_y)
    return m * y + (1 - m) * max(backdrop_y, float(under.max()) if under.size else backdrop_y)
