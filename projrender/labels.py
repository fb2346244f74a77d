"""Where a panel's text goes, and how dark its backdrop must be.

The solver and the contrast rule are pure geometry and arithmetic; the
label builders at the end (title blocks, the matrix, the legend) and
``draw_labels`` draw through compose's primitives (``draw_text``,
``fill_rect``) and raster's, which record for vector output.

One solver places every text box of a panel (titles, the matrix, the legend,
the virtual-eye label, screen and ray labels). Each label has candidate
positions (top-left corners, in preference order, moved inside the panel
where they stick out); ``by_cost`` labels rank theirs by how much of the
overlay they would hide. A position is free when the box overlaps no placed
box, no obstacle (the virtual-eye marker or arrow), not what the label
names, and (for ray and screen labels) no other label's marker, and its
leader line (if any) crosses none of them. The main labels are placed
together by a bounded depth-first search; ray and screen labels then
greedily. What finds no place is returned with the reason. Every choice is
a pure function of the inputs, ties broken by candidate order.

Contrast follows WCAG 2: relative luminance Y = 0.2126 R + 0.7152 G + 0.0722 B
of linear (decoded sRGB) channels, ratio (Y1 + 0.05) / (Y2 + 0.05). A
backdrop blended in linear light changes Y linearly, so the least opacity
that brings every pixel under a box to the required ratio is found in closed
form (``backdrop_opacity``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import compose  # its text and fill primitives, used at call time only (compose imports this module)
from . import raster, spaces
from .config import ThemeConfig
from .tolerances import MATRIX_CHANGE_TOLERANCE

Box = tuple[int, int, int, int]  # (x0, y0, x1, y1), raster pixels, x1 and y1 exclusive

#: WCAG 2 (success criterion 1.4.3): normal text needs 4.5 : 1, large text 3 : 1.
CONTRAST_NORMAL = 4.5
CONTRAST_LARGE = 3.0
#: "Large" in WCAG is 18 pt regular or 14 pt bold; a panel pixel counts as a
#: CSS pixel (1/96 in), so 18 pt = 24 px and 14 pt = 18.67 px.
LARGE_TEXT_PX = 24.0
LARGE_BOLD_TEXT_PX = 14 * 96 / 72
#: Backdrops aim this much above the required ratio: 8-bit sRGB rounding of
#: the final image moves a dark luminance by up to ~2%, and a text whose
#: strokes differ in width (the thin stem of "1" beside a "5") has a median
#: stroke a few percent lighter than its peak (measured: 4.48 : 1 with 1.08).
CONTRAST_MARGIN = 1.15
#: Luminance weights of linear R, G, B (WCAG 2, from ITU-R BT.709).
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def luminance(rgb) -> np.ndarray:
    """Relative luminance of linear RGB (..., 3) -> (...)."""
    return np.asarray(rgb, np.float64)[..., :3] @ LUMINANCE


def contrast(y1, y2) -> np.ndarray:
    """WCAG contrast ratio of two relative luminances (>= 1)."""
    y1, y2 = np.asarray(y1, np.float64), np.asarray(y2, np.float64)
    return (np.maximum(y1, y2) + 0.05) / (np.minimum(y1, y2) + 0.05)


def required_contrast(size_px: float, bold: bool) -> float:
    """The WCAG ratio text of ``size_px`` (font size in pixels) needs."""
    large = size_px >= (LARGE_BOLD_TEXT_PX if bold else LARGE_TEXT_PX)
    return CONTRAST_LARGE if large else CONTRAST_NORMAL


def backdrop_opacity(under: np.ndarray, text_y: float, backdrop_y: float, ratio: float) -> float:
    """Least opacity of a backdrop of luminance ``backdrop_y`` over pixels of
    luminance ``under`` (n,) that gives text of luminance ``text_y`` the
    contrast ``ratio`` against every one of them; inf when even an opaque
    backdrop does not."""
    if contrast(text_y, backdrop_y) < ratio:
        return math.inf
    under = np.asarray(under, np.float64)
    if under.size == 0:
        return 0.0
    if text_y > backdrop_y:  # light text: darken every pixel to at most y_max
        y_max = (text_y + 0.05) / ratio - 0.05
        need = (under - y_max) / np.maximum(under - backdrop_y, 1e-12)
    else:  # dark text: lighten every pixel to at least y_min
        y_min = ratio * (text_y + 0.05) - 0.05
        need = (y_min - under) / np.maximum(backdrop_y - under, 1e-12)
    return float(np.clip(need, 0.0, 1.0).max())


# ------------------------------------------------------------------ solver


@dataclass
class Text:
    """One line of text in a label: baseline origin (x, y) relative to the
    label box's top-left, and the index of the backdrop it sits on."""

    x: float
    y: float
    text: str
    size: int
    font: str
    color: np.ndarray  # (3,) linear RGB
    backdrop: int = 0
    bold: bool = False


@dataclass
class Label:
    """A box to place. ``candidates``: top-left corners (x, y) in preference
    order; those from ``leader_from`` on are far from the anchor and get a
    leader line to it. ``keep_out``: the marker (or arrow) it names, which no
    label may cover. ``backdrops``: boxes relative to the top-left, each
    darkened (or lightened) behind the texts on it, at least ``floor`` opaque.
    ``marks``: draws what is not text (a colour bar) at the placed box."""

    kind: str
    text: str
    width: int
    height: int
    texts: list[Text]
    backdrops: list[Box]
    candidates: list[tuple[int, int]]
    anchor: tuple[float, float] | None = None
    keep_out: list[Box] = field(default_factory=list)
    by_cost: bool = False
    leader_from: int | None = None
    floor: float = 0.0
    avoid_markers: bool = False  # also keep off other labels' markers (ray and screen labels)
    marks: Callable[[Box], None] | None = None


@dataclass
class Placed:
    label: Label
    box: Box
    leader: tuple[tuple[float, float], tuple[float, float]] | None = None


@dataclass
class PanelLayout:
    """What the solver decided for one panel: placed labels (in drawing
    order), the fixed obstacles, and what was dropped ({text, kind, reason})."""

    placed: list[Placed] = field(default_factory=list)
    obstacles: list[Box] = field(default_factory=list)
    dropped: list[dict] = field(default_factory=list)
    records: list[dict] = field(default_factory=list)  # filled when drawn: boxes, texts, backdrops

    def boxes(self) -> list[Box]:
        return [p.box for p in self.placed]


def overlaps(a, b) -> bool:
    """Do boxes a and b (x0, y0, x1, y1) share any area?"""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def segment_crosses(p, q, box) -> bool:
    """Does the segment p -> q pass through the interior of ``box``?"""
    (x0, y0), (dx, dy) = p, (q[0] - p[0], q[1] - p[1])
    lo, hi = 0.0, 1.0
    for d, start, a, b in ((dx, x0, box[0], box[2]), (dy, y0, box[1], box[3])):
        if abs(d) < 1e-12:
            if not a < start < b:
                return False
            continue
        t0, t1 = sorted(((a - start) / d, (b - start) / d))
        lo, hi = max(lo, t0), min(hi, t1)
        if lo >= hi:
            return False
    return True


def nearest_on_box(p, box) -> tuple[float, float]:
    """The point of ``box`` nearest to p (where a leader line ends)."""
    return (min(max(p[0], box[0]), box[2]), min(max(p[1], box[1]), box[3]))


def around(anchor: Box, width: int, height: int, gaps: tuple[float, ...]) -> list[tuple[int, int]]:
    """Top-left corners of a (width, height) box set beside ``anchor`` on
    eight sides (right, left, above, below, then the diagonals), at each gap
    in turn."""
    ax0, ay0, ax1, ay1 = anchor
    cx, cy = (ax0 + ax1) / 2, (ay0 + ay1) / 2
    out = []
    for g in gaps:
        for x, y in ((ax1 + g, cy - height / 2), (ax0 - g - width, cy - height / 2),
                     (cx - width / 2, ay0 - g - height), (cx - width / 2, ay1 + g),
                     (ax1 + g, ay0 - g - height), (ax1 + g, ay1 + g),
                     (ax0 - g - width, ay0 - g - height), (ax0 - g - width, ay1 + g)):
            out.append((int(round(x)), int(round(y))))
    return out


def corners(panel_w: int, panel_h: int, width: int, height: int, margin: int, order: str = "lt rt lb rb"):
    """Top-left corners of a box in the panel's corners, ``order`` a list of
    l/r + t/b pairs."""
    xs = {"l": margin, "r": panel_w - margin - width}
    ys = {"t": margin, "b": panel_h - margin - height}
    return [(xs[c[0]], ys[c[1]]) for c in order.split()]


def box_sums(cost: np.ndarray) -> np.ndarray:
    """Summed-area table of a (H, W) cost map, (H + 1, W + 1)."""
    s = np.zeros((cost.shape[0] + 1, cost.shape[1] + 1))
    s[1:, 1:] = np.cumsum(np.cumsum(cost, 0), 1)
    return s


def _coster(cost):
    """What ``solve`` asks a box's cost of: a summed-area table of a cost
    map (ndarray), the given callable (box -> float), or None."""
    if cost is None or callable(cost):
        return cost
    return box_sums(cost)


def _box_cost(sums, box: Box) -> float:
    if callable(sums):
        return float(sums(box))
    h, w = sums.shape[0] - 1, sums.shape[1] - 1
    x0, y0, x1, y1 = max(0, box[0]), max(0, box[1]), min(w, box[2]), min(h, box[3])
    if x0 >= x1 or y0 >= y1:
        return 0.0
    return float(sums[y1, x1] - sums[y0, x1] - sums[y1, x0] + sums[y0, x0])


#: Most partial layouts the search over the panel's main labels (those that
#: do not avoid markers: titles, matrix, legend, virtual eye) looks at before
#: it keeps the best found; enough for every example at every size, and a
#: bound on the time a crowded panel can take.
SEARCH_BUDGET = 20000


#: ``by_cost`` positions hiding at most this share of their box more than the
#: best one count as ties, taken in preference order: a ray or two more under
#: the matrix is no reason for it to jump corners between frames.
COST_TIE_SHARE = 0.02


def solve(labels: list[Label], width: int, height: int, obstacles: list[Box] = (),
          cost: np.ndarray | None = None) -> PanelLayout:
    """Place ``labels`` (in priority order) in a (width, height) panel.

    The main labels (not ``avoid_markers``) are placed together: a
    depth-first search over their free positions (each label's in
    preference order, or by cost for ``by_cost``) takes the first layout
    that places them all, else the one that places the most important
    ones (lexicographically in priority order). The rest (ray and screen
    labels) follow greedily, each in its first free position.

    cost : (H, W) how much each pixel matters (e.g. 1 where the overlay is
    drawn), or a callable giving a box's (x0, y0, x1, y1) total, for
    ``by_cost`` labels. Returns the PanelLayout."""
    layout = PanelLayout(obstacles=[tuple(int(v) for v in b) for b in obstacles])
    sums = _coster(cost)
    markers = [(lab, tuple(int(v) for v in b)) for lab in labels for b in lab.keep_out]
    main = [lab for lab in labels if not lab.avoid_markers]
    best = {"score": None, "placed": []}
    budget = [SEARCH_BUDGET]

    def search(k: int, placed: list[Placed], score: tuple) -> bool:
        budget[0] -= 1
        if k == len(main):
            if best["score"] is None or score > best["score"]:
                best["score"], best["placed"] = score, list(placed)
            return all(score)
        for option in _free(main[k], placed, layout.obstacles, markers, width, height, sums):
            if search(k + 1, placed + [option], score + (1,)) or budget[0] <= 0:
                return True
        return search(k + 1, placed, score + (0,)) if budget[0] > 0 or best["score"] is None else True

    search(0, [], ())
    layout.placed = list(best["placed"])
    for label in labels:
        if any(p.label is label for p in layout.placed):
            continue
        if label.avoid_markers:
            option = next(iter(_free(label, layout.placed, layout.obstacles, markers, width, height, sums)), None)
            if option is not None:
                layout.placed.append(option)
                continue
        layout.dropped.append({"text": label.text, "kind": label.kind,
                               "reason": _why_not(label, layout.placed, markers, width, height)})
    order = {id(lab): i for i, lab in enumerate(labels)}
    layout.placed.sort(key=lambda p: order[id(p.label)])
    return layout


def _why_not(label: Label, placed: list[Placed], markers, width: int, height: int) -> str:
    for lab, b in markers:
        if lab is label:
            owner = next((p.label.kind for p in placed if overlaps(b, p.box)), None)
            if owner is not None:
                return f"what it names is under the {owner}"
    if label.width > width or label.height > height:
        return "larger than the panel"
    return "no free position"


def _free(label: Label, placed: list[Placed], obstacles, markers, width: int, height: int, sums):
    """The label's free positions given what is placed: Placed, in
    preference order (``by_cost``: those within the tie of the least cost
    in preference order, then the rest by cost)."""
    if any(lab is label and any(overlaps(b, p.box) for p in placed) for lab, b in markers):
        return []  # what it names is covered already
    blocked = list(obstacles)
    if label.avoid_markers:
        blocked += [b for lab, b in markers if lab is not label]
    out, seen = [], set()
    for i, (x, y) in enumerate(label.candidates):
        x = min(max(int(x), 0), width - label.width)  # a place past the edge slides in
        y = min(max(int(y), 0), height - label.height)
        box = (x, y, x + label.width, y + label.height)
        if box in seen or box[0] < 0 or box[1] < 0:
            continue
        seen.add(box)
        if any(overlaps(box, p.box) for p in placed) or any(overlaps(box, b) for b in blocked):
            continue
        if any(overlaps(box, b) for b in label.keep_out):  # slid onto what it names
            continue
        leader = None
        if label.anchor is not None and label.leader_from is not None and i >= label.leader_from:
            end = nearest_on_box(label.anchor, box)
            leader = (tuple(label.anchor), end)
            others = [b for b in [p.box for p in placed] + blocked  # not what it starts in
                      if not (b[0] <= label.anchor[0] <= b[2] and b[1] <= label.anchor[1] <= b[3])]
            if any(segment_crosses(label.anchor, end, b) for b in others):
                continue
        c = _box_cost(sums, box) if (label.by_cost and sums is not None) else 0.0
        out.append((c, len(out), Placed(label, box, leader)))
        if not label.by_cost and label.avoid_markers:
            break  # greedy labels need only the first
    if not label.by_cost or not out:
        return [p for _, _, p in out]
    tie = min(c for c, _, _ in out) + COST_TIE_SHARE * label.width * label.height
    return [p for _, _, p in sorted(out, key=lambda t: (t[0] > tie, t[0] if t[0] > tie else 0.0, t[1]))]


def spread_order(points: np.ndarray) -> list[int]:
    """An order of the finite points (n, 2) that spreads them evenly: the one
    nearest their centroid first, then each time the one farthest from all
    taken so far (ties: lowest index). Non-finite points are left out."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    idx = np.flatnonzero(np.isfinite(points).all(1))
    if len(idx) == 0:
        return []
    p = points[idx]
    first = int(np.argmin(np.hypot(*(p - p.mean(0)).T)))
    order = [first]
    dist = np.hypot(*(p - p[first]).T)
    dist[first] = -1.0
    for _ in range(len(p) - 1):
        k = int(np.argmax(dist))
        order.append(k)
        dist = np.minimum(dist, np.hypot(*(p - p[k]).T))
        dist[order] = -1.0
    return [int(idx[k]) for k in order]


# ------------------------------------------------------------------ ticks

#: Mantissas of "nice" tick steps.
NICE_STEPS = (1.0, 2.0, 2.5, 5.0)


def nice_ticks(lo: float, hi: float, most: int = 5, least: int = 3) -> list[float]:
    """Between ``least`` and ``most`` round values (multiples of 1, 2, 2.5 or
    5 times a power of ten) inside [lo, hi], the finest step that gives at
    most ``most``; the two ends when no step gives ``least``."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo or most < 2:
        return [lo, hi]
    span = hi - lo
    base = 10.0 ** math.floor(math.log10(span / most))
    for scale in (base / 10, base, base * 10, base * 100):
        for m in NICE_STEPS:
            step = m * scale
            first = math.ceil(lo / step - 1e-9)
            last = math.floor(hi / step + 1e-9)
            count = last - first + 1
            if count <= most:
                if count >= min(least, most):
                    return [round(k * step, 12) for k in range(first, last + 1)]
                return [lo, hi]
    return [lo, hi]


def tick_format(ticks: list[float]) -> str:
    """A format that shows every tick value in ``ticks`` exactly and alike."""
    if len(ticks) < 2:
        return "{:.3g}"
    step = min(abs(b - a) for a, b in zip(ticks, ticks[1:])) or abs(ticks[0]) or 1.0
    big = max(abs(t) for t in ticks)
    if big >= 1e5 or big < 1e-3 and big > 0:
        return "{:.2e}"
    decimals = max(0, -math.floor(math.log10(step) + 1e-9))
    if any(abs(round(t, decimals) - t) > 1e-9 * max(1.0, abs(t)) for t in ticks):
        decimals += 1
    return "{:.%df}" % decimals


# ------------------------------------------------------------------ label content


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


def theme_colours(theme=None) -> Colours:
    """The Colours of a ``ThemeConfig`` (None: the dark theme's)."""
    t = theme if theme is not None else ThemeConfig()
    lin = {k: spaces.srgb_to_linear(np.asarray(getattr(t, k), np.float64))
           for k in ("text", "dim", "highlight", "backdrop", "screen", "figure_background")}
    return Colours(backdrop_opacity=t.backdrop_opacity, matrix_opacity=t.matrix_opacity, **lin)


def text_extent(text: str, size: int, font: str | None = None) -> tuple[int, int, int, int]:
    """The box (x0, y0, x1, y1) the glyphs of ``text`` cover, relative to its
    origin (left end of the baseline)."""
    mask, dx, dy = compose.text_mask(text, size, font or compose.FONT)
    return dx, dy, dx + mask.shape[1], dy + mask.shape[0]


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
        texts.append(Text(0, baseline, text, size, font, np.asarray(colour, np.float64), 0,
                          font == compose.FONT_BOLD))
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


def format_entry(x: float) -> str:
    """A matrix entry in a fixed width: 0 shows as 0, others with 4 significant digits."""
    if x == 0:
        return "0"
    return f"{x:.4g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.2e}"


def changed_entries(m: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """(4, 4) bool: the entries of ``m`` that moved since ``previous`` by more
    than MATRIX_CHANGE_TOLERANCE of the largest entry (none without a previous)."""
    if previous is None:
        return np.zeros(np.shape(m), bool)
    return np.abs(m - previous) > MATRIX_CHANGE_TOLERANCE * max(1.0, float(np.abs(m).max()))


def matrix_box(m: np.ndarray, previous: np.ndarray | None, size: int, colours: Colours | None = None,
               heading: str = "P(O) = clip_from_eye") -> Label:
    """The 4x4 matrix as a table under its heading; entries that changed
    since ``previous`` in the highlight colour. A Label to place."""
    colours = colours or theme_colours()
    cells = [[format_entry(v) for v in row] for row in m]
    col_w = [max(compose.measure(cells[r][c], size, compose.MONO)[0] for r in range(4)) for c in range(4)]
    line = int(round(size * 1.35))
    changed = changed_entries(m, previous)
    texts = [Text(0, size, heading, size, compose.FONT, colours.dim)]
    right = np.cumsum(col_w) + size * np.arange(4)
    for r in range(4):
        for c in range(4):
            text = cells[r][c]
            texts.append(Text(int(right[c] - compose.measure(text, size, compose.MONO)[0]), (r + 1) * line + size,
                              text, size, compose.MONO, colours.highlight if changed[r, c] else colours.text))
    ext = [tuple(np.add(text_extent(t.text, t.size, t.font), (t.x, t.y, t.x, t.y))) for t in texts]
    ext.append((0, 0, int(right[-1]), 5 * line))  # the table's cell grid, whatever the digits
    return _framed("matrix", "P(O) matrix", texts, ext, 6, 4, colours.matrix_opacity)


#: A colour bar shorter than this (pixels) says nothing: the legend is left out.
MIN_LEGEND_BAR_PX = 8
#: The legend's most ticks, and the unit each ``color_by`` is in.
LEGEND_MAX_TICKS = 5
LEGEND_UNITS = {"distance": "distance (scene units)", "depth": "depth -z_e (scene units)",
                "ndc-depth": "z_n (no unit)"}


def legend_box(target: raster.Target, colors: np.ndarray, lo: float, hi: float, name: str, size: int,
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
    label_w = max(compose.measure(v, size)[0] for v in values)
    width = max(label_w + 3 * pad + tick + bar_w + 1, cap[2] - cap[0] + 2 * pad)
    bar_x0 = width - pad - bar_w
    right = bar_x0 - tick - 1 - pad
    ys = [bar_top + (hi - v) / (hi - lo) * (bar_h - 1) for v in ticks]
    texts, backdrops = [], []
    for v, y in zip(values, ys):
        base = int(round(y + text_h / 2))
        x = right - compose.measure(v, size)[0]
        e = text_extent(v, size)
        backdrops.append((x + e[0] - pad, base + e[1] - pad, x + e[2] + pad, base + e[3] + pad))
        texts.append(Text(x, base, v, size, compose.FONT, colours.text, len(backdrops) - 1))
    top = max(bar_top + bar_h, max(b[3] for b in backdrops)) + 1  # under the bar and the lowest tick's box
    base = top + pad - cap[1]
    x = width - pad - compose.measure(caption, size)[0]
    backdrops.append((x + cap[0] - pad, base + cap[1] - pad, x + cap[2] + pad, base + cap[3] + pad))
    texts.append(Text(x, base, caption, size, compose.FONT, colours.text, len(backdrops) - 1))
    height = base + cap[3] + pad
    k = len(colors)

    def marks(box):
        x0, y0 = box[0] + bar_x0, box[1] + bar_top
        rows = np.arange(bar_h)
        idx = np.minimum(k - 1, ((bar_h - 1 - rows) / max(bar_h - 1, 1) * (k - 1) + 0.5).astype(int))
        with raster.drawing(target.image, translucent=False) as rec:
            target.image[y0:y0 + bar_h, x0:x0 + bar_w] = colors[idx, None, :3]
            if rec is not None:
                rec.add(raster.Image(x0, y0, target.image[y0:y0 + bar_h, x0:x0 + bar_w].copy()))
        a = np.array([[x0 - tick, box[1] + y + 0.5] for y in ys])
        raster.draw_screen_segments(target, a, a + [tick, 0], np.append(colours.text, 1.0), width=1.0)

    label = Label("legend", caption, width, height, texts, backdrops, [], floor=colours.backdrop_opacity,
                      marks=marks)
    return label


def draw_labels(target: raster.Target, layout: PanelLayout, colours: Colours) -> None:
    """Draw what the solver placed: leader lines and marks first, then each
    backdrop at the opacity its texts need against the pixels under it, then
    the texts. Fills ``layout.records``."""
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
        for g, (bx0, by0, bx1, by1) in enumerate(p.label.backdrops):
            box = (ox + bx0, oy + by0, ox + bx1, oy + by1)
            group = [t for t in p.label.texts if t.backdrop == g]
            colour, alpha = _backdrop(image, box, group, colours, p.label.floor)
            if alpha > 0:
                compose.fill_rect(image, *box, colour, alpha)
            for t in group:
                compose.draw_text(image, ox + t.x, oy + t.y, t.text, t.color, t.size, t.font, shadow=False)
                record["texts"].append({"text": t.text, "origin": [ox + t.x, oy + t.y], "size": t.size,
                                        "font": t.font, "bold": t.bold, "color": [float(c) for c in t.color],
                                        "backdrop": list(box), "opacity": alpha})
        layout.records.append(record)


def _backdrop(image: np.ndarray, box, texts: list[Text], colours: Colours,
              floor: float) -> tuple[np.ndarray, float]:
    """Colour and opacity (at least ``floor``) of the backdrop under
    ``texts``: the theme's backdrop (or, when a text cannot reach its ratio
    on it, black or white), just opaque enough that every text has its WCAG
    ratio against every pixel under ``box``. Texts no backdrop can carry
    (a mid-grey) take the theme's text colour, then black (in place)."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = max(0, box[0]), max(0, box[1]), min(w, box[2]), min(h, box[3])
    under = luminance(image[y0:y1, x0:x1].reshape(-1, 3))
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


def _stroke_luminance(t: Text, backdrop_y: float, under: np.ndarray) -> float:
    """The luminance a text's strokes can be counted on to have: small sizes
    never cover a pixel fully, so the strokes' best pixels are part text
    (their peak coverage m), part what is behind, taken at its worst: the
    darker of backdrop and pixels for light text, the lighter for dark."""
    mask = compose.text_mask(t.text, t.size, t.font)[0]
    m = float(mask.max()) if mask.size else 1.0
    y = float(luminance(t.color))
    if y > backdrop_y:
        return m * y + (1 - m) * min(backdrop_y, float(under.min()) if under.size else backdrop_y)
    return m * y + (1 - m) * max(backdrop_y, float(under.max()) if under.size else backdrop_y)
