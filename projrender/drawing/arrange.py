"""Where panels go: a frame's panel grid and the figure sheet of several frames.

A frame's panels (equal size) are laid out as a row, a column or a grid
(``grid_shape``, ``panel_grid``); a figure sheet places whole frames with a
caption under each, fitted to an aspect ratio and, optionally, a width
(``figure_plan``, ``sheet_layout``, ``figure_sheet``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .labelboxes import Colours
from .text import FONT, MIN_TEXT_PX, draw_text, text_size_px


def grid_shape(n: int, mode: str = "row") -> tuple[int, int]:
    """(rows, columns) of ``n`` panels laid out as a row, a column or a grid
    (ceil(sqrt(n)) columns)."""
    cols = n if mode == "row" else 1 if mode == "column" else math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def panel_origins(n: int, mode: str, size: tuple[int, int]) -> tuple[list[tuple[int, int]], tuple[int, int]]:
    """Where ``n`` panels of ``size`` (height, width) go in a frame laid out
    by ``mode``: each panel's top-left (x, y), row-major, and the frame's
    (height, width). The one rule the PNG, the SVG/PDF and the explorer share."""
    h, w = size
    rows, cols = grid_shape(n, mode)
    return [((i % cols) * w, (i // cols) * h) for i in range(n)], (rows * h, cols * w)


def panel_grid(panels: list[np.ndarray], mode: str = "row") -> np.ndarray:
    """Place equally sized panels (H, W, 3) by ``panel_origins``, empty cells black."""
    if len(panels) == 1:
        return panels[0]
    h, w = panels[0].shape[:2]
    origins, frame = panel_origins(len(panels), mode, (h, w))
    out = np.zeros(frame + (3,), np.float32)
    for (x, y), p in zip(origins, panels):
        out[y:y + h, x:x + w] = p
    return out


# ------------------------------------------------------------ figure sheets


#: Figure sheets: gap between cells, margin around them and caption strip
#: height, in caption text sizes.
FIGURE_GAP = 0.75
FIGURE_MARGIN = 0.75
CAPTION_HEIGHT = 2.2
#: The smallest text on a figure sheet, as a share of the sheet's height. A
#: sheet fills the screen, and the back row of a lecture hall sits about six
#: screen heights away: 1/40 of the height is then 14 arcminutes, about three
#: times the detail 20/20 vision resolves (5 arcminutes a letter).
MIN_TEXT_SHARE = 1 / 40
#: Panel text in a figure's frames is at most 1/FIGURE_TEXT_LINES of the
#: panel height and 1/FIGURE_TEXT_COLUMNS of its width, so that the matrix
#: box (7.4 text sizes high with its heading, 19.6 wide for 4-decimal entries)
#: and a title still fit in a panel.
FIGURE_TEXT_LINES = 11
FIGURE_TEXT_COLUMNS = 21
#: Rounds of settling the caption size: it changes the columns chosen and,
#: by whole pixels of gaps and strips, the sheet's height (2-3 suffice).
MIN_TEXT_ROUNDS = 8


def readable_text_px(sheet_height: int) -> int:
    """The smallest text size (px) that reads on a sheet ``sheet_height`` px
    high, seen from the back of a lecture hall (MIN_TEXT_SHARE)."""
    return max(MIN_TEXT_PX, math.ceil(sheet_height * MIN_TEXT_SHARE))


@dataclass(frozen=True)
class SheetLayout:
    """Where everything of a figure sheet goes (pixels): the sheet's size,
    the grid (rows, columns) of cells of (h, w), each cell's top-left, the
    caption text size and the caption strip's height under each cell."""

    width: int
    height: int
    rows: int
    columns: int
    cell: tuple[int, int]
    origins: tuple[tuple[int, int], ...]
    caption_px: int
    strip: int

    @property
    def aspect(self) -> float:
        return self.width / self.height


def _grid_extent(n: int, columns: int, cell: tuple[float, float], caption_px: int) -> tuple[float, float]:
    """(width, height) of n cells in ``columns`` with gaps, strips and margins."""
    h, w = cell
    rows = math.ceil(n / columns)
    gap, margin, strip = FIGURE_GAP * caption_px, FIGURE_MARGIN * caption_px, CAPTION_HEIGHT * caption_px
    return columns * w + (columns - 1) * gap + 2 * margin, rows * (h + strip) + (rows - 1) * gap + 2 * margin


def fit_cells(n: int, frame: tuple[int, int], aspect: float, caption_px: int, width: int | None = None,
              columns: int | None = None) -> tuple[int, float]:
    """(columns, scale) of n frames of (h, w) on a sheet of ``aspect``.

    Without ``width`` the frames keep their size (scale 1) and the columns
    that leave the least empty sheet win; with a ``width`` (px) the sheet is
    width x width / aspect and the columns that give the largest frames win
    (scale: frame size on the sheet over the frame's own). ``columns`` fixes
    the count. Ties go to fewer columns."""
    choices = [min(columns, n)] if columns else range(1, n + 1)
    best = None
    for c in choices:
        gw, gh = _grid_extent(n, c, (0.0, 0.0), caption_px)  # everything but the frames
        rows = math.ceil(n / c)
        if width is None:
            fw, fh = _grid_extent(n, c, frame, caption_px)
            area = max(fw, fh * aspect) * max(fh, fw / aspect)
            key, scale = -area, 1.0
        else:
            height = width / aspect
            scale = max(1e-9, min((width - gw) / (c * frame[1]), (height - gh) / (rows * frame[0])))
            key = scale
        if best is None or key > best[0] + 1e-12:
            best = (key, c, scale)
    return best[1], best[2]


def sheet_layout(n: int, cell: tuple[int, int], columns: int, caption_px: int, aspect: float,
                 width: int | None = None) -> SheetLayout:
    """The sheet of n cells of (h, w) in ``columns``: at least as large as the
    grid, padded to exactly ``aspect`` (to the pixel), the grid centred;
    ``width`` fixes the sheet's width (px)."""
    columns = max(1, min(columns, n))
    rows = math.ceil(n / columns)
    gw, gh = _grid_extent(n, columns, cell, caption_px)
    if width is None:
        width = math.ceil(max(gw, gh * aspect))
    height = max(1, int(round(width / aspect)))
    if height < gh - 0.5:  # rounding made it a pixel short: widen
        height = math.ceil(gh)
        width = int(round(height * aspect))
    h, w = cell
    gap, strip = int(round(FIGURE_GAP * caption_px)), int(round(CAPTION_HEIGHT * caption_px))
    used_w = columns * w + (columns - 1) * gap
    used_h = rows * (h + strip) + (rows - 1) * gap
    x0, y0 = max(0, (width - used_w) // 2), max(0, (height - used_h) // 2)
    origins = []
    for i in range(n):
        r, c = divmod(i, columns)
        left = n - r * columns if r == rows - 1 else columns  # a short last row is centred too
        shift = (columns - left) * (w + gap) // 2 if left < columns else 0
        origins.append((x0 + shift + c * (w + gap), y0 + r * (h + strip + gap)))
    return SheetLayout(width, height, rows, columns, cell, tuple(origins), caption_px, strip)


def figure_cell_origin(i: int, layout: SheetLayout) -> tuple[int, int]:
    """Top-left (x, y) of cell i of a figure sheet."""
    return layout.origins[i]


def figure_sheet(cells: list[np.ndarray], captions: list[str], layout: SheetLayout,
                 colours: Colours) -> np.ndarray:
    """Equally sized frames (H, W, 3) placed by ``layout``, each with its
    caption centred in a strip below it, on the theme's figure background
    in its text colour (``colours``). Returns the sheet, linear,
    (layout.height, layout.width, 3)."""
    h, w = layout.cell
    sheet = np.empty((layout.height, layout.width, 3), np.float32)
    sheet[:] = colours.figure_background
    size = layout.caption_px
    for i, (cell, caption) in enumerate(zip(cells, captions)):
        x, y = figure_cell_origin(i, layout)
        sheet[y:y + h, x:x + w] = cell[:h, :w]
        draw_text(sheet, x + w / 2, y + h + 0.5 * layout.strip + 0.35 * size, caption, colours.text, size, FONT,
                  align="centre", shadow=False)
    return sheet


#: Panels of a figure's frames smaller than this (px) show nothing.
MIN_FIGURE_PANEL_PX = 16


class FigureTooSmall(ValueError):
    """figure.width leaves no room for the frames (a config error)."""


@dataclass(frozen=True)
class FigurePlan:
    """How a figure sheet is made: its layout, the panel size (w, h) each
    frame is rendered at, and the panel text size (px) in the frames."""

    layout: SheetLayout
    panel: tuple[int, int]
    text_px: int
    readable_px: int  # the smallest text that reads on this sheet (readable_text_px)
    #: False when no caption size is the readable minimum of the sheet it makes
    #: (gaps, strips and margins alone outgrow 1/MIN_TEXT_SHARE captions)
    reachable: bool = True


def _readable_caption(n: int, frame: tuple[int, int], aspect: float, columns: int | None) -> tuple[int, int, bool]:
    """(caption size px, columns, whether it is the minimum) for frames at their own size, the caption
    the readable minimum of the sheet it makes: for c columns the sheet's
    height is max(a_h + b_h x, a_w + b_w x) in the caption size x (frames,
    plus gaps, strips and margins in caption sizes; by rows, and by columns
    through the aspect), so x = MIN_TEXT_SHARE x height has a closed form.
    When the strips alone outgrow 1/MIN_TEXT_SHARE captions (14 rows or more
    in a column) there is none: the sheet at the smallest captions decides.
    Of all column counts (or the one given), the smallest sheet wins."""
    k = MIN_TEXT_SHARE
    best = None
    for c in ([min(columns, n)] if columns else range(1, n + 1)):
        rows = math.ceil(n / c)
        b_h = rows * CAPTION_HEIGHT + (rows - 1) * FIGURE_GAP + 2 * FIGURE_MARGIN
        b_w = ((c - 1) * FIGURE_GAP + 2 * FIGURE_MARGIN) / aspect
        a_h, a_w = rows * frame[0], c * frame[1] / aspect
        reachable = max(b_h, b_w) * k < 1.0
        if not reachable:
            caption = readable_text_px(math.ceil(max(a_h + b_h * MIN_TEXT_PX, a_w + b_w * MIN_TEXT_PX)))
        else:
            caption = max(MIN_TEXT_PX, math.ceil(max(a_h * k / (1 - b_h * k), a_w * k / (1 - b_w * k))))
        height = max(a_h + b_h * caption, a_w + b_w * caption)
        if best is None or (reachable, -height) > (best[3], -best[0] + 1e-9):
            best = (height, caption, c, reachable)
    return best[1], best[2], best[3]


def figure_plan(cfg) -> FigurePlan:
    """Fit the figure's frames to ``figure.aspect`` (and ``figure.width`` at
    ``figure.dpi``): the columns that fill the sheet best, frames rendered at
    the size they take on it, captions and panel text in px from points
    (points x dpi / 72), by default the readable minimum of the sheet."""
    fig = cfg.figure
    n = len(fig.O)
    rows, cols = grid_shape(len(cfg.panels), cfg.layout)
    pw, ph = cfg.image.width, cfg.image.height
    frame = (rows * ph, cols * pw)
    aspect, width = fig.aspect_ratio, fig.width_px
    asked_caption, asked_text = fig.size_px("caption_size"), fig.size_px("text_size")
    chosen, reachable = fig.columns, True
    if asked_caption:
        caption = asked_caption
    elif width is not None:
        caption = readable_text_px(max(1, int(round(width / aspect))))
    else:
        caption, chosen, reachable = _readable_caption(n, frame, aspect, fig.columns)
    for _ in range(MIN_TEXT_ROUNDS):
        columns, scale = fit_cells(n, frame, aspect, caption, width, chosen if width is None else fig.columns)
        panel = (pw, ph)
        if width is not None:  # render each frame at the size it has on the sheet
            w = max(1, int(pw * scale))
            panel = (w, max(1, min(int(round(ph * w / pw)), int(ph * scale))))
        layout = sheet_layout(n, (rows * panel[1], cols * panel[0]), columns, caption, aspect, width)
        readable = readable_text_px(layout.height)
        if asked_caption or readable <= caption or not reachable:
            break
        caption = readable  # gaps and strips are whole pixels: settle the last one
    fits = max(MIN_TEXT_PX, min(panel[1] // FIGURE_TEXT_LINES, panel[0] // FIGURE_TEXT_COLUMNS))
    text = asked_text or min(max(readable, text_size_px(panel[1], cfg.overlay.labels.size)), fits)
    if width is not None and min(panel[1], panel[0]) < MIN_FIGURE_PANEL_PX:
        raise FigureTooSmall(f"figure.width: {fig.width} ({width} px) leaves {panel[0]}x{panel[1]} px panels for "
                             f"{n} frames; give a larger width or dpi, a smaller caption_size, or fewer O values")
    return FigurePlan(layout, panel, text, readable, reachable)
