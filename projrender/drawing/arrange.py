"""Where panels go: a frame's panel grid and the figure sheet of several frames.

A frame's panels (equal size) are laid out as a row, a column or a grid
(``grid_shape``, ``panel_origins``; ``pixelops.compose`` lays them out); a figure sheet places whole frames with a
caption under each, fitted to an aspect ratio and, optionally, a width
(``figure_plan``, ``sheet_layout``, ``figure_sheet``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .labelboxes import Colours, matrix_box_size, pad_for
from .text import FONT, MIN_TEXT_PX, TEXT_PX_SLACK, draw_text, text_size_px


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
#: panel height and 1/FIGURE_TEXT_COLUMNS of its width, so that a title (a
#: line and its padding, "observer" about 5 text sizes wide) and a label
#: beside the virtual eye fit in a panel: the matrix and the legend are in
#: the label strip under the frame.
FIGURE_TEXT_LINES = 6
FIGURE_TEXT_COLUMNS = 10
#: The sheet's legend strip (a horizontal colour bar, its ticks and its
#: unit) is this many text sizes high.
LEGEND_STRIP_LINES = 3.2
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
    label_strip: int = 0  # px between a frame and its caption strip: its matrix
    legend: tuple[int, int, int, int] | None = None  # the box (x0, y0, x1, y1) of the sheet's legend strip

    @property
    def aspect(self) -> float:
        return self.width / self.height


def _grid_extent(n: int, columns: int, cell: tuple[float, float], caption_px: int,
                 label_strip: int = 0, legend_strip: int = 0) -> tuple[float, float]:
    """(width, height) of n cells in ``columns`` with gaps, label and caption
    strips, the sheet's legend strip under them and margins."""
    h, w = cell
    rows = math.ceil(n / columns)
    gap, margin, strip = FIGURE_GAP * caption_px, FIGURE_MARGIN * caption_px, CAPTION_HEIGHT * caption_px
    return (columns * w + (columns - 1) * gap + 2 * margin,
            rows * (h + label_strip + strip) + (rows - 1) * gap + legend_strip + 2 * margin)


def fit_cells(n: int, frame: tuple[int, int], aspect: float, caption_px: int, width: int | None = None,
              columns: int | None = None, label_strip: int = 0, least_width: int = 0,
              legend_strip: int = 0) -> tuple[int, float]:
    """(columns, scale) of n frames of (h, w) on a sheet of ``aspect``.

    Without ``width`` the frames keep their size (scale 1) and the columns
    that leave the least empty sheet win; with a ``width`` (px) the sheet is
    width x width / aspect and the columns that give the largest frames win
    (scale: frame size on the sheet over the frame's own). ``columns`` fixes
    the count. Ties go to fewer columns. ``label_strip``: px under each
    frame for its matrix, ``least_width`` the px it needs across (column
    counts that leave frames narrower come last); ``legend_strip``: px
    under the grid for the sheet's legend."""
    choices = [min(columns, n)] if columns else range(1, n + 1)
    best = None
    for c in choices:
        gw, gh = _grid_extent(n, c, (0.0, 0.0), caption_px, label_strip, legend_strip)  # all but the frames
        rows = math.ceil(n / c)
        if width is None:
            fw, fh = _grid_extent(n, c, frame, caption_px, label_strip, legend_strip)
            area = max(fw, fh * aspect) * max(fh, fw / aspect)
            key, scale = -area, 1.0
        else:
            height = width / aspect
            scale = max(1e-9, min((width - gw) / (c * frame[1]), (height - gh) / (rows * frame[0])))
            key = scale
        key = (frame[1] * scale >= least_width, key)
        if best is None or key[0] > best[0][0] or (key[0] == best[0][0] and key[1] > best[0][1] + 1e-12):
            best = (key, c, scale)
    return best[1], best[2]


def sheet_layout(n: int, cell: tuple[int, int], columns: int, caption_px: int, aspect: float,
                 width: int | None = None, label_strip: int = 0, legend_strip: int = 0) -> SheetLayout:
    """The sheet of n cells of (h, w) in ``columns``: at least as large as the
    grid, padded to exactly ``aspect`` (to the pixel), the grid centred;
    ``width`` fixes the sheet's width (px); ``label_strip`` px under each
    frame hold its matrix, above its caption; ``legend_strip`` px under the
    grid the sheet's one colour legend (the sweep has one colour scale)."""
    columns = max(1, min(columns, n))
    rows = math.ceil(n / columns)
    gw, gh = _grid_extent(n, columns, cell, caption_px, label_strip, legend_strip)
    if width is None:
        width = math.ceil(max(gw, gh * aspect))
    height = max(1, int(round(width / aspect)))
    if height < gh - 0.5:  # rounding made it a pixel short: widen
        height = math.ceil(gh)
        width = int(round(height * aspect))
    h, w = cell
    gap, strip = int(round(FIGURE_GAP * caption_px)), int(round(CAPTION_HEIGHT * caption_px))
    used_w = columns * w + (columns - 1) * gap
    used_h = rows * (h + label_strip + strip) + (rows - 1) * gap + legend_strip
    x0, y0 = max(0, (width - used_w) // 2), max(0, (height - used_h) // 2)
    origins = []
    for i in range(n):
        r, c = divmod(i, columns)
        left = n - r * columns if r == rows - 1 else columns  # a short last row is centred too
        shift = (columns - left) * (w + gap) // 2 if left < columns else 0
        origins.append((x0 + shift + c * (w + gap), y0 + r * (h + label_strip + strip + gap)))
    legend = (x0, y0 + used_h - legend_strip, x0 + used_w, y0 + used_h) if legend_strip else None
    return SheetLayout(width, height, rows, columns, cell, tuple(origins), caption_px, strip, label_strip, legend)


def figure_cell_origin(i: int, layout: SheetLayout) -> tuple[int, int]:
    """Top-left (x, y) of cell i of a figure sheet."""
    return layout.origins[i]


def figure_sheet(cells: list[np.ndarray], captions: list[str], layout: SheetLayout,
                 colours: Colours, strip_labels=None) -> np.ndarray:
    """Equally sized frames (H, W, 3) placed by ``layout``, each with its
    caption centred in a strip below it, on the theme's figure background
    in its text colour (``colours``). ``strip_labels(i, sheet, box)``, if
    given, draws cell i's matrix into its label strip ``box`` (x0, y0, x1,
    y1) of the sheet, and with i None the sheet's legend into its strip.
    Returns the sheet, linear,
    (layout.height, layout.width, 3)."""
    h, w = layout.cell
    sheet = np.empty((layout.height, layout.width, 3), np.float32)
    sheet[:] = colours.figure_background
    size = layout.caption_px
    for i, (cell, caption) in enumerate(zip(cells, captions)):
        x, y = figure_cell_origin(i, layout)
        sheet[y:y + h, x:x + w] = cell[:h, :w]
        if strip_labels is not None and layout.label_strip:
            strip_labels(i, sheet, (x, y + h, x + w, y + h + layout.label_strip))
        top = y + h + layout.label_strip
        draw_text(sheet, x + w / 2, top + 0.5 * layout.strip + 0.35 * size, caption, colours.text, size, FONT,
                  align="centre", shadow=False)
    if strip_labels is not None and layout.legend is not None:
        strip_labels(None, sheet, layout.legend)
    return sheet


#: Panels of a figure's frames smaller than this (px) show nothing.
MIN_FIGURE_PANEL_PX = 16


class FigureTooSmall(ValueError):
    """figure.width leaves no room for the frames (a config error)."""


@dataclass(frozen=True)
class FigurePlan:
    """How a figure sheet is made: its layout, the panel size (w, h) each
    frame is rendered at, the panel text size (px) in the frames, the text
    size of the label strips (each frame's matrix and legend, under it;
    0 when there is none) and the smallest readable text (px)."""

    layout: SheetLayout
    panel: tuple[int, int]
    text_px: int
    readable_px: int  # the smallest text that reads on this sheet (readable_text_px)
    #: False when no caption size is the readable minimum of the sheet it makes
    #: (gaps, strips and margins alone outgrow 1/MIN_TEXT_SHARE captions)
    reachable: bool = True
    strip_px: int = 0  # text size of the label strips
    least_px: int = MIN_TEXT_PX  # min_text at the sheet's dpi
    dropped: tuple[str, ...] = ()  # "matrix", "legend": what a sheet too small for their strips leaves out

    def small_text(self) -> list[tuple[str, int]]:
        """(what, px) of the texts the sheet cannot hold at ``least_px``."""
        out = [(what, px) for what, px in (("captions", self.layout.caption_px), ("panel text", self.text_px),
                                           ("matrix and legend", self.strip_px)) if px and px < self.least_px]
        return out


def _readable_caption(n: int, frame: tuple[int, int], aspect: float, columns: int | None,
                      least: int = MIN_TEXT_PX, extra: int = 0) -> tuple[int, int, bool]:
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
        a_h, a_w = rows * frame[0] + extra, c * frame[1] / aspect
        reachable = max(b_h, b_w) * k < 1.0
        if not reachable:
            caption = max(least, readable_text_px(math.ceil(max(a_h + b_h * least, a_w + b_w * least))))
        else:
            caption = max(least, math.ceil(max(a_h * k / (1 - b_h * k), a_w * k / (1 - b_w * k))))
        height = max(a_h + b_h * caption, a_w + b_w * caption)
        if best is None or (reachable, -height) > (best[3], -best[0] + 1e-9):
            best = (height, caption, c, reachable)
    return best[1], best[2], best[3]


def figure_plan(cfg) -> FigurePlan:
    """Fit the figure's frames to ``figure.aspect`` (and ``figure.width`` at
    ``figure.dpi``): the columns that fill the sheet best, frames rendered at
    the size they take on it, captions and panel text in px from points
    (points x dpi / 72), by default the readable minimum of the sheet: at
    least ``overlay.labels.min_text`` at the sheet's physical size and, for a
    sheet of frames at their own size (shown full screen), 1/40 of its
    height. Each frame's matrix goes in a strip under it and the sweep's
    legend under the grid, never over a panel, at the panel text size
    (narrowed to the cell if need be); a sheet too small for them has
    neither (``FigurePlan.dropped``). FigureTooSmall when it has no room
    for its frames even so."""
    labels, rays = cfg.overlay.labels, cfg.overlay.rays
    matrix = bool(labels.show and labels.matrix)
    legend = bool(rays.show and rays.legend and rays.color_by != "none")
    plan = _fit(cfg, matrix, legend)
    if (matrix or legend) and min(plan.panel) < MIN_FIGURE_PANEL_PX:  # the strips leave the frames no room
        dropped = ("matrix",) * matrix + ("legend",) * legend
        plan = replace(_fit(cfg, False, False), dropped=dropped)
    if cfg.figure.width_px is not None and min(plan.panel) < MIN_FIGURE_PANEL_PX:
        fig = cfg.figure
        raise FigureTooSmall(f"figure.width: {fig.width} ({fig.width_px} px) leaves {plan.panel[0]}x{plan.panel[1]} "
                             f"px panels for {fig.count} frames; give a larger width or dpi, a smaller caption_size, "
                             f"or fewer frames")
    return plan


def _fit(cfg, strip_matrix: bool, strip_legend: bool) -> FigurePlan:
    """figure_plan's sheet, with a label strip for the matrix and a legend strip or not."""
    fig = cfg.figure
    n = fig.count
    rows, cols = grid_shape(len(cfg.panels), cfg.layout)
    pw, ph = cfg.image.width, cfg.image.height
    frame = (rows * ph, cols * pw)
    aspect, width = fig.aspect_ratio, fig.width_px
    labels = cfg.overlay.in_px(fig.dpi, cfg.image.dpi).labels  # lengths at the sheet's dpi
    least = max(MIN_TEXT_PX, math.ceil(labels.min_text - TEXT_PX_SLACK))
    share = width is None  # a sheet of frames at their own size fills the screen; one of a stated width does not
    asked_caption, asked_text = fig.size_px("caption_size"), fig.size_px("text_size")
    strip_px = (asked_text or least) if (strip_matrix or strip_legend) else 0
    chosen, reachable = fig.columns, True
    while True:  # the largest strip text (from the asked size down) whose strip fits the cells it leaves
        label_strip, least_width = strip_size(strip_px, strip_matrix)
        legend_strip = int(round(LEGEND_STRIP_LINES * strip_px)) if strip_legend else 0
        if asked_caption:
            caption = asked_caption
        elif width is not None:
            caption = least
        else:
            caption, chosen, reachable = _readable_caption(n, (frame[0] + label_strip, frame[1]), aspect,
                                                           fig.columns, least, legend_strip)
        for _ in range(MIN_TEXT_ROUNDS):
            columns, scale = fit_cells(n, frame, aspect, caption, width, chosen if width is None else fig.columns,
                                       label_strip, least_width, legend_strip)
            panel = (pw, ph)
            if width is not None:  # render each frame at the size it has on the sheet
                w = max(1, int(pw * scale))
                panel = (w, max(1, min(int(round(ph * w / pw)), int(ph * scale))))
            layout = sheet_layout(n, (rows * panel[1], cols * panel[0]), columns, caption, aspect, width,
                                  label_strip, legend_strip)
            readable = max(least, readable_text_px(layout.height) if share else 0)
            if asked_caption or readable <= caption or not reachable:
                break
            caption = readable  # gaps and strips are whole pixels: settle the last one
        if not strip_px or least_width <= cols * panel[0] or strip_px <= MIN_TEXT_PX:
            break
        strip_px -= 1
    fits = max(MIN_TEXT_PX, min(panel[1] // FIGURE_TEXT_LINES, panel[0] // FIGURE_TEXT_COLUMNS))
    text = asked_text or min(max(readable, text_size_px(panel[1], labels.size, least)), fits)
    return FigurePlan(layout, panel, text, readable, reachable, strip_px, least)


def strip_size(size: int, matrix: bool) -> tuple[int, int]:
    """(height, width) px of a label strip holding a frame's matrix at text
    ``size`` (0, 0 for none)."""
    if not size or not matrix:
        return 0, 0
    mw, mh = matrix_box_size(size)
    return mh + 2 * pad_for(size), mw
