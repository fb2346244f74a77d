"""Where a sweep's corner labels go: chosen once for the whole sweep, so that
the title, the matrix and the legend keep still in an animation, and put
where they hide the least of the lesson.

The lesson of a panel is what is not its background: the scene's geometry
and the overlays' ink. It is measured on a few frames of the sweep rendered
small without their text (``pipeline.renderer.label_plan`` makes them); each
corner label (in priority order: the matrix, the legend, the title) gets the
corner whose box hides the least lesson in the worst of those frames, no two
labels sharing a corner or overlapping. Ties (within PLAN_TIE_SHARE of the
panel) go by each label's preference order. A matrix or legend that would
hide more than MAX_HIDDEN_SHARE of the panel in every corner goes in a strip
under the frame's panels for the whole sweep. ``plan_side`` does the same
for a label beside a moving anchor (the virtual eye's): one side for the
sweep. Pure arithmetic on the masks.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

#: The four corners, and each kind's preference among them (the order the
#: labels took before the plan: titles top-left first, the matrix bottom-left,
#: the legend on the right).
CORNERS = ("lt", "rt", "lb", "rb")
PREFERENCE = {"matrix": ("lb", "rb", "rt", "lt"), "legend": ("rb", "rt", "lb", "lt"), "title": ("lt", "rt", "lb", "rb"),
              "key": ("rt", "rb", "lt", "lb")}
#: The order the plan serves the kinds in: what hides the most first (the
#: key, which names the real camera and the virtual eye, is small).
PRIORITY = ("matrix", "legend", "key", "title")
#: Corners whose worst hidden share differs by less than this count as ties;
#: for the sides of a small label (the virtual eye's), a finer tie.
PLAN_TIE_SHARE = 0.02
SIDE_TIE_SHARE = 0.002
#: A label may hide at most this share of the panel's pixels of lesson (the
#: title excepted: it names the panel); one that would hide more goes in the
#: frame's label strip, under the panels.
MAX_HIDDEN_SHARE = 0.05


@dataclass
class PanelPlan:
    """The corner of each corner label of one panel, the share of the
    panel's pixels of lesson each hides in the worst sampled frame, and the
    labels that hide more than MAX_HIDDEN_SHARE anywhere: those go in the
    frame's label strip instead (``strip``); ``eye_side``, the side of the
    virtual eye (``overlay.eye.SIDES``) its label keeps in every frame."""

    corners: dict[str, str] = field(default_factory=dict)
    hidden: dict[str, float] = field(default_factory=dict)
    strip: tuple[str, ...] = ()
    eye_side: int | None = None  # the side of the virtual eye its label keeps (plan_side)


def corner_box(corner: str, size: tuple[int, int], panel: tuple[int, int], margin: int) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of a (width, height) box in ``corner`` of a (width, height) panel."""
    w, h = size
    pw, ph = panel
    x = margin if corner[0] == "l" else pw - margin - w
    y = margin if corner[1] == "t" else ph - margin - h
    return x, y, x + w, y + h


def hidden_share(masks: list[np.ndarray], box, panel: tuple[int, int]) -> float:
    """The largest share of the panel's pixels, over ``masks`` (lesson, (h, w)
    bool at any resolution), that ``box`` (in full-panel pixels) covers."""
    worst = 0.0
    for m in masks:
        sy, sx = m.shape[0] / panel[1], m.shape[1] / panel[0]
        x0, y0 = max(0, int(box[0] * sx)), max(0, int(box[1] * sy))
        x1, y1 = min(m.shape[1], int(np.ceil(box[2] * sx))), min(m.shape[0], int(np.ceil(box[3] * sy)))
        if x0 < x1 and y0 < y1:
            worst = max(worst, float(m[y0:y1, x0:x1].sum()) / m.size)
    return worst


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def plan_panel(masks: list[np.ndarray], panel: tuple[int, int], sizes: dict[str, tuple[int, int]],
               margin: int) -> PanelPlan:
    """The corners of the labels ``sizes`` ({kind: (width, height)}) in a
    (width, height) panel whose lesson in the sampled frames is ``masks``:
    of every assignment of distinct corners whose boxes do not overlap, the
    one that hides least, kind by kind in PRIORITY, ties by preference. A
    label (not the title) that hides more than MAX_HIDDEN_SHARE even so, or
    that leaves no assignment without overlaps (a panel too small for all of
    them), goes to the strip, and the others are planned again without it."""
    strip: list[str] = []
    measured: dict[str, float] = {}
    while True:
        rest = {k: v for k, v in sizes.items() if k not in strip}
        plan = _assign(masks, panel, rest, margin)
        movable = [k for k in PRIORITY if k in rest and k != "title"]
        if plan is None:  # no room side by side: the first movable label to the strip
            if not movable:
                return PanelPlan({k: PREFERENCE[k][0] for k in rest}, measured, tuple(strip))
            strip.append(movable[0])
            continue
        over = [k for k in movable if plan.hidden[k] > MAX_HIDDEN_SHARE]
        measured.update({k: plan.hidden[k] for k in over})
        if not over:
            return PanelPlan(plan.corners, {**plan.hidden, **measured}, tuple(k for k in PRIORITY if k in strip))
        strip.extend(over)


def _assign(masks: list[np.ndarray], panel: tuple[int, int], sizes: dict[str, tuple[int, int]],
            margin: int) -> PanelPlan | None:
    """The least-hiding assignment of distinct, non-overlapping corners, or
    None when there is none."""
    kinds = [k for k in PRIORITY if k in sizes]
    best = None
    for chosen in itertools.permutations(CORNERS, len(kinds)):
        boxes = [corner_box(c, sizes[k], panel, margin) for k, c in zip(kinds, chosen)]
        if any(_overlap(a, b) for a, b in itertools.combinations(boxes, 2)):
            continue
        shares = [hidden_share(masks, b, panel) for b in boxes]
        key = tuple(x for k, c, s in zip(kinds, chosen, shares)
                    for x in (round(s / PLAN_TIE_SHARE), PREFERENCE[k].index(c)))
        if best is None or key < best[0]:
            best = (key, dict(zip(kinds, chosen)), dict(zip(kinds, shares)))
    return None if best is None else PanelPlan(best[1], best[2])


def corner_order(kind: str, plan: PanelPlan | None) -> str:
    """The corners a label of ``kind`` tries, its planned one first, as
    ``labels.corners`` takes them ("lb rb rt lt")."""
    order = list(PREFERENCE[kind])
    if plan is not None and kind in plan.corners:
        order.remove(plan.corners[kind])
        order.insert(0, plan.corners[kind])
    return " ".join(order)


def plan_side(masks: list[np.ndarray], panel: tuple[int, int], boxes: list[list[tuple[int, int, int, int]]],
              blocked: list[tuple[int, int, int, int]] = ()) -> tuple[int, float]:
    """(side, worst share) for a label that goes beside a moving anchor:
    ``boxes[f][s]`` is its box on side s in sampled frame f (lesson
    ``masks[f]``). A side whose box leaves the panel or overlaps a ``blocked``
    box (the planned corner labels) in a frame counts as hiding everything
    there; of the rest, the side that hides least in its worst frame, ties
    (within SIDE_TIE_SHARE) by side order."""
    pw, ph = panel
    best = None
    for s in range(len(boxes[0])):
        worst = 0.0
        for m, frame in zip(masks, boxes):
            b = frame[s]
            if b[0] < 0 or b[1] < 0 or b[2] > pw or b[3] > ph or any(_overlap(b, o) for o in blocked):
                worst = 1.0
                break
            worst = max(worst, hidden_share([m], b, panel))
        key = (round(worst / SIDE_TIE_SHARE), s)
        if best is None or key < best[0]:
            best = (key, s, worst)
    return best[1], best[2]
