"""Vanishing points and vanishing lines under P(O), exactly.

Parallel world lines of direction d meet, in the picture, at the image of
their common point at infinity (d, 0): v = clip_from_world @ (d, 0), the
homogeneous ndc point (v_x, v_y, v_w) (clip rows x, y, w; z is depth). It
is at infinity when v_w = 0: every direction at O = 1 (P_o's w row is
(0, 0, 0, 1)), and at any O the directions parallel to the image plane.
Between, its distance from the principal point grows like 1 / (1 - O): the
w row of P(O) = (1 - O) P_p + O P_o, applied to (d, 0), is (1 - O) times
P_p's (report, eq. 3, the blend).

The vanishing line (horizon) of the planes with normal n is the line
through the vanishing points of any two directions in them:
l = (A d1) x (A d2) = cof(A) n, where A is the 3x3 block of clip_from_world
(rows x, y, w; columns x, y, z) and cof(A) = det(A) A^-T. The cofactor form
needs no inverse, so it holds where A is singular too: at O = 1 it is
(0, 0, c), the line at infinity. Lines here act on (x, y, w) ndc points
(l . v = 0); ``line_in_pixels`` turns one into a*px + b*py + c = 0.
"""

from __future__ import annotations

import numpy as np

from .spaces import raster_from_ndc
from .tolerances import VANISHING_INFINITY_RTOL

#: Rows x, y, w of clip space: the projective plane of the picture.
PICTURE_ROWS = (0, 1, 3)


def picture_block(clip_from_world: np.ndarray) -> np.ndarray:
    """A: rows x, y, w and columns x, y, z of clip_from_world, (3, 3)."""
    return np.asarray(clip_from_world, np.float64)[np.ix_(PICTURE_ROWS, (0, 1, 2))]


def vanishing_point_h(clip_from_world: np.ndarray, direction) -> np.ndarray:
    """The homogeneous ndc point (x, y, w) of world direction ``direction``
    (3,): A @ d, the image of the point at infinity (d, 0). (3,) float64."""
    return picture_block(clip_from_world) @ np.asarray(direction, np.float64)


def at_infinity(point_h: np.ndarray) -> bool:
    """Whether the homogeneous point (x, y, w) is at infinity: |w| within
    VANISHING_INFINITY_RTOL of its size (float rounding of an exact zero)."""
    p = np.asarray(point_h, np.float64)
    return bool(abs(p[2]) <= VANISHING_INFINITY_RTOL * np.linalg.norm(p))


def point_pixel(point_h: np.ndarray, width: int, height: int) -> np.ndarray | None:
    """The raster position (column, row) of a homogeneous ndc point, or None
    at infinity. (2,) float64."""
    if at_infinity(point_h):
        return None
    p = np.asarray(point_h, np.float64)
    return raster_from_ndc(p[:2] / p[2], width, height)


def image_direction(point_h: np.ndarray, width: int, height: int) -> np.ndarray:
    """The raster direction (unit (2,)) of a point at infinity (x, y, 0):
    ndc steps scaled by (W, -H) / 2 (rows grow downwards)."""
    p = np.asarray(point_h, np.float64)
    d = np.array([p[0] * width / 2.0, -p[1] * height / 2.0])
    n = np.hypot(*d)
    return d / n if n > 0 else np.array([1.0, 0.0])


def horizon_h(clip_from_world: np.ndarray, normal) -> np.ndarray:
    """The vanishing line (a, b, c) on (x, y, w) ndc points of the planes with
    ``normal`` (3,): cof(A) n, scaled to unit length. (3,) float64."""
    a = picture_block(clip_from_world)
    cof = np.column_stack([np.cross(a[:, 1], a[:, 2]), np.cross(a[:, 2], a[:, 0]), np.cross(a[:, 0], a[:, 1])])
    # cof @ n = (A e2 x A e3, ...) combined: for n = d1 x d2, cof @ n = (A d1) x (A d2)
    line = cof @ np.asarray(normal, np.float64)
    size = np.linalg.norm(line)
    return line / size if size > 0 else line


def line_at_infinity(line_h: np.ndarray) -> bool:
    """Whether a line (a, b, c) on ndc points is the line at infinity (a = b = 0)."""
    ln = np.asarray(line_h, np.float64)
    return bool(np.hypot(ln[0], ln[1]) <= VANISHING_INFINITY_RTOL * np.linalg.norm(ln))


def line_in_pixels(line_h: np.ndarray, width: int, height: int) -> np.ndarray:
    """The line (a, b, c) with a*px + b*py + c = 0 in raster pixels, from a
    line on ndc points: x_n = 2 px / W - 1, y_n = 1 - 2 py / H. (3,), unit (a, b)."""
    ln = np.asarray(line_h, np.float64)
    ndc_from_pixel = np.array([[2.0 / width, 0.0, -1.0], [0.0, -2.0 / height, 1.0], [0.0, 0.0, 1.0]])
    out = ndc_from_pixel.T @ ln
    size = np.hypot(out[0], out[1])
    return out / size if size > 0 else out


def along_the_view(point_h: np.ndarray, clip_from_world: np.ndarray) -> bool:
    """Whether a direction's point is (0, 0, 0): a parallel camera looking
    along it, whose lines of that direction are points (no vanishing point)."""
    return bool(np.linalg.norm(point_h) <= VANISHING_INFINITY_RTOL * np.linalg.norm(picture_block(clip_from_world)))
