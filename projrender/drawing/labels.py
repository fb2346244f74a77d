"""Where a panel's text goes, and how dark its backdrop must be: pure geometry and arithmetic.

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

What goes in the boxes (title blocks, the matrix, the legend) and drawing
them is ``labelboxes``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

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
class TextLine:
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
    texts: list[TextLine]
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
    """A placed label: its box, its leader line, and once drawn what its
    backdrops were decided to be (per backdrop: colour (3,), opacity, and
    the colour of each of its texts), which a layout that follows it keeps."""

    label: Label
    box: Box
    leader: tuple[tuple[float, float], tuple[float, float]] | None = None
    decided: list | None = None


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


def follow(given: PanelLayout, labels: list[Label], width: int, height: int, obstacles: list[Box] = (),
           cost: np.ndarray | None = None) -> PanelLayout:
    """The layout of ``labels`` that keeps ``given`` (the same panel's, laid
    out with every layer drawn: ``OverlayConfig.for_layout``): a label found
    there (same kind and text, the n-th of them) takes its box, leader and
    backdrop decisions, or stays dropped; any other is placed by ``solve``
    around them. So no label moves when a layer is switched off."""

    def keyed(items):
        seen: dict = {}
        for kind, text, item in items:
            n = seen[kind, text] = seen.get((kind, text), -1) + 1
            yield (kind, text, n), item

    placed = dict(keyed((p.label.kind, p.label.text, p) for p in given.placed))
    dropped = dict(keyed((d["kind"], d["text"], d) for d in given.dropped))
    layout = PanelLayout(obstacles=[tuple(int(v) for v in b) for b in obstacles])
    rest = []
    for key, label in keyed((lab.kind, lab.text, lab) for lab in labels):
        if key in placed:
            p = placed[key]
            layout.placed.append(Placed(label, p.box, p.leader, p.decided))
        elif key in dropped:
            layout.dropped.append(dict(dropped[key]))
        else:
            rest.append(label)
    if rest:
        kept = [p.box for p in layout.placed] + [b for p in layout.placed for b in p.label.keep_out]
        more = solve(rest, width, height, list(layout.obstacles) + kept, cost)
        layout.placed += more.placed
        layout.dropped += more.dropped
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
        out.append((c, i, Placed(label, box, leader)))
        if not label.by_cost and label.avoid_markers:
            break  # greedy labels need only the first
    if not label.by_cost or not out:
        return [p for _, _, p in out]
    far = label.leader_from if label.leader_from is not None else len(label.candidates)
    near = [t for t in out if t[1] < far]  # ranked by cost; those with a leader line stay after, in order
    rest = [t for t in out if t[1] >= far]
    if not near:
        return [p for _, _, p in rest]
    tie = min(c for c, _, _ in near) + COST_TIE_SHARE * label.width * label.height
    ranked = sorted(near, key=lambda t: (t[0] > tie, t[0] if t[0] > tie else 0.0, t[1]))
    return [p for _, _, p in ranked + rest]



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
