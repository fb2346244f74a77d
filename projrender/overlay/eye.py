"""Where the virtual eye goes in an observer panel, and its label's places:
a marker on the centre of projection when it is on the panel, else an arrow
at the panel's edge pointing the way the rays run towards it. Geometry
(raster pixels of the panel) and the one way an edge arrow is drawn
(``draw_arrow``, which the vanishing points' arrows use too): ``overlay.draw``
draws the eye, and the sweep's label plan (``pipeline.sweepplan``) uses the
same boxes to pick the side of the marker or arrow that the label keeps for
the whole sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..drawing import labels, raster
from ..drawing.labels import Box
from ..drawing.target import Target
from ..maths.camera import Camera
from ..maths.tolerances import MIN_ARROW_DIRECTION_PX
from . import volume

#: The arrow is sized as a marker of this many radii (its length 2.2 times
#: that): a length of the overlay, so a larger text size never moves it.
ARROW_RADII = 2.0
#: The sides of the marker or arrow a label can take (labels.around's eight:
#: right, left, above, below, then the diagonals).
SIDES = 8


def arrow_tip(toward, width: int, height: int, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Where an edge arrow towards raster position ``toward`` goes: the point
    where the line from the panel centre to it leaves the rectangle inset by
    ``margin``, and the unit direction. Returns (tip (2,), direction (2,))."""
    centre = np.array([width / 2.0, height / 2.0])
    d = np.asarray(toward, np.float64) - centre
    if not np.all(np.isfinite(d)) or np.hypot(*d) < MIN_ARROW_DIRECTION_PX:
        d = np.array([0.0, -1.0])
    d = d / np.hypot(*d)
    sx = (width / 2.0 - margin) / abs(d[0]) if d[0] else math.inf
    sy = (height / 2.0 - margin) / abs(d[1]) if d[1] else math.inf
    return centre + min(sx, sy) * d, d


@dataclass
class Arrow:
    """An edge arrow: its shaft (tail, shaft end), head (3, 2), stroke width,
    unit direction (2,) and the box it covers, in raster pixels."""

    tail: np.ndarray
    shaft_end: np.ndarray
    head: np.ndarray
    width: float
    direction: np.ndarray
    box: Box


def arrow_shape(toward, width: int, height: int, size: float) -> Arrow:
    """The arrow of marker size ``size`` at the edge of a (width, height)
    panel, pointing at raster position ``toward``."""
    tip, d = arrow_tip(toward, width, height, 2.5 * size)
    length = 2.2 * size
    tail = tip - length * d
    normal = np.array([-d[1], d[0]])
    head = np.array([tip, tip - 0.45 * length * d + 0.3 * length * normal,
                     tip - 0.45 * length * d - 0.3 * length * normal])
    stroke = max(2.0, size / 6)
    pts = np.vstack([head, tail[None]])
    lo, hi = np.floor(pts.min(0) - stroke), np.ceil(pts.max(0) + stroke)
    return Arrow(tail, tip - 0.3 * length * d, head, stroke, d, (int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])))


def draw_arrow(target: Target, arrow: Arrow, color) -> tuple[Box, np.ndarray]:
    """Draw ``arrow`` (shaft and head) in ``color`` (4,) linear RGBA; returns
    the box it covers and its unit direction."""
    raster.draw_screen_segments(target, arrow.tail[None], arrow.shaft_end[None], color, width=arrow.width)
    raster.draw_screen_polygon(target, arrow.head, color)
    return arrow.box, arrow.direction


@dataclass
class EyePlace:
    """The virtual eye in one panel: ``kind`` "marker" (at raster ``xy``) or
    "arrow" (``arrow``); ``keep``, the box no label may cover; ``text``, its
    label; ``gaps``, the label's distances from ``keep``, nearest first."""

    kind: str
    keep: Box
    text: str
    gaps: tuple[float, ...]
    xy: np.ndarray | None = None
    arrow: Arrow | None = None


def eye_place(target: Target, primary: Camera, cop, radius: float, size: int) -> EyePlace:
    """Where the virtual eye of ``primary`` (its finite centre ``cop`` or
    None) goes in ``target``'s panel, for a marker of ``radius`` px and text
    of ``size`` px. The direction comes from the homogeneous centre, so an
    oblique camera's arrow follows its sheared rays."""
    clip = volume.virtual_eye_direction(target.clip_from_world, primary.center_of_projection_h())
    w, h = target.width, target.height
    if cop is not None and clip[3] > 0 and np.all(np.abs(clip[:3]) <= clip[3]):
        xy = target.to_raster(clip[None])[0]
        if 0 <= xy[0] < w and 0 <= xy[1] < h:
            r = radius + 1
            keep = (int(np.floor(xy[0] - r)), int(np.floor(xy[1] - r)), int(np.ceil(xy[0] + r)),
                    int(np.ceil(xy[1] + r)))
            return EyePlace("marker", keep, "virtual eye", (1, 1.5 * size, 3 * size), xy=xy)
    # off the panel: point from the centre towards it. (x_c, y_c) before the
    # divide keep their sign for points behind the observer too (w_c < 0),
    # so they say which way to turn; times (W, -H) / 2 they are raster steps.
    text = (f"virtual eye: {np.linalg.norm(cop - primary.eye):.3g} behind" if cop is not None
            else "virtual eye: at infinity")
    direction = np.array([clip[0] * w, -clip[1] * h])
    centre = np.array([w / 2.0, h / 2.0])
    toward = centre + direction * 1e6 / max(np.hypot(*direction), 1e-300)
    arrow = arrow_shape(toward, w, h, ARROW_RADII * radius)
    return EyePlace("arrow", arrow.box, text, (2, size, 3 * size), arrow=arrow)


def side_box(place: EyePlace, label_size: tuple[int, int], side: int, ring: int = 0) -> Box:
    """The (x0, y0, x1, y1) of a (width, height) label on ``side`` (0 to
    SIDES - 1) of the eye, at its ``ring``-th gap."""
    w, h = label_size
    x, y = labels.around(place.keep, w, h, (place.gaps[ring],))[side]
    return x, y, x + w, y + h


def planned_first(candidates: list, side: int, rings: int) -> list:
    """``candidates`` (labels.around's order: SIDES per ring) with ``side`` of
    the first ring first, the rest of that ring next, then ``side`` of the
    other rings, then everything else, in order."""
    first = [candidates[side]] + [c for i, c in enumerate(candidates[:SIDES]) if i != side]
    farther = [candidates[r * SIDES + side] for r in range(1, rings)]
    return first + farther + [c for i, c in enumerate(candidates[SIDES:], SIDES)
                              if not (i < rings * SIDES and i % SIDES == side)]
