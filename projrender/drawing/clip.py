"""Clipping overlay primitives before they reach pixels (docs/design.md, S09).

Segments and polygons are clipped in clip space against the near and far
planes before any divide, so nothing that crosses the eye plane wraps round
to the other side; then, divided, against the viewport in float
(Liang-Barsky), before any conversion to integer pixels. A ``target`` is
anything with ``to_clip``, ``to_raster``, ``width`` and ``height``
(``target.Target``).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def perspective_parameter(s, inv_w0, inv_w1):
    """The parameter along a segment in world (clip) space of the point at
    screen parameter ``s`` (scalar or array), given 1/w_c at its ends: screen
    positions interpolate linearly in 1/w, so u = s/w1 / ((1 - s)/w0 + s/w1)."""
    return s * inv_w1 / ((1.0 - s) * inv_w0 + s * inv_w1)


def clip_segments(target, p0: np.ndarray, p1: np.ndarray):
    """Clip world segments to the view volume's near/far planes (homogeneous)
    and to the viewport (float, with ``margin`` pixels to spare).

    Returns (keep (n,) bool, screen (m, 4) float64 x0 y0 x1 y1, inv_w (m, 2),
    t (m, 2) world parameters of the clipped ends) for the m kept segments.
    """
    p0 = np.asarray(p0, np.float64).reshape(-1, 3)
    p1 = np.asarray(p1, np.float64).reshape(-1, 3)
    keep = np.isfinite(p0).all(1) & np.isfinite(p1).all(1)
    c0 = target.to_clip(np.where(keep[:, None], p0, 0.0))
    c1 = target.to_clip(np.where(keep[:, None], p1, 0.0))
    t0 = np.zeros(len(p0))
    t1 = np.ones(len(p0))
    # homogeneous planes: near z + w >= 0, far w - z >= 0
    for sign in (1.0, -1.0):
        d0 = c0[:, 3] + sign * c0[:, 2]
        d1 = c1[:, 3] + sign * c1[:, 2]
        keep &= (d0 >= 0) | (d1 >= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_cross = d0 / (d0 - d1)
        enter = keep & (d0 < 0)  # the start is outside: move it to the plane
        leave = keep & (d1 < 0)
        t0 = np.where(enter, np.maximum(t0, t_cross), t0)
        t1 = np.where(leave, np.minimum(t1, t_cross), t1)
        keep &= t0 <= t1
    ca = c0 + t0[:, None] * (c1 - c0)
    cb = c0 + t1[:, None] * (c1 - c0)
    keep &= (ca[:, 3] > 0) & (cb[:, 3] > 0)
    idx = np.flatnonzero(keep)
    ca, cb, t0, t1 = ca[idx], cb[idx], t0[idx], t1[idx]
    a, b = target.to_raster(ca), target.to_raster(cb)
    inv_w = np.column_stack([1.0 / ca[:, 3], 1.0 / cb[:, 3]])
    # viewport, Liang-Barsky in screen space; s is the screen parameter
    s0, s1, ok = liang_barsky(a, b, -2.0, target.width + 2.0, -2.0, target.height + 2.0)
    a2 = a + s0[:, None] * (b - a)
    b2 = a + s1[:, None] * (b - a)
    # back to world parameters (perspective-correct) for the new ends
    tw = []
    for s in (s0, s1):
        tw.append(t0 + (t1 - t0) * perspective_parameter(s, inv_w[:, 0], inv_w[:, 1]))
    iw = np.column_stack([(1 - s0) * inv_w[:, 0] + s0 * inv_w[:, 1], (1 - s1) * inv_w[:, 0] + s1 * inv_w[:, 1]])
    keep[idx[~ok]] = False
    sel = ok
    return keep, np.column_stack([a2, b2])[sel], iw[sel], np.column_stack(tw)[sel]


def liang_barsky(a, b, xmin, xmax, ymin, ymax):
    """Parameters [s0, s1] of segments a->b (n, 2) inside the rectangle, and which intersect it."""
    s0 = np.zeros(len(a))
    s1 = np.ones(len(a))
    d = b - a
    ok = np.ones(len(a), bool)
    for p, q in ((-d[:, 0], a[:, 0] - xmin), (d[:, 0], xmax - a[:, 0]),
                 (-d[:, 1], a[:, 1] - ymin), (d[:, 1], ymax - a[:, 1])):
        parallel = p == 0
        ok &= ~(parallel & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = q / p
        s0 = np.where(~parallel & (p < 0), np.maximum(s0, r), s0)
        s1 = np.where(~parallel & (p > 0), np.minimum(s1, r), s1)
    ok &= s0 <= s1
    return s0, s1, ok


def clip_polygon(target, points: np.ndarray, attributes: np.ndarray | None = None):
    """Sutherland-Hodgman against the near and far planes in clip space; a
    polygon that keeps a vertex on the eye plane (w = 0) is dropped.

    points : (k, 3) world, a convex planar polygon; attributes : (k, a) values
    carried along (world positions and affine attributes are linear in the
    homogeneous clip coordinates, so interpolating them with the clip-space
    parameter is exact). Returns (clip (m, 4), world (m, 3), attributes (m, a));
    m = 0 when nothing remains.
    """
    pts = np.asarray(points, np.float64)
    attr = np.zeros((len(pts), 0)) if attributes is None else np.asarray(attributes, np.float64)
    if not np.isfinite(pts).all():
        return np.zeros((0, 4)), np.zeros((0, 3)), np.zeros((0, attr.shape[1]))
    poly = np.column_stack([target.to_clip(pts), pts, attr])  # one row per vertex: clip | world | attributes
    for sign in (1.0, -1.0):
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            da, db = a[3] + sign * a[2], b[3] + sign * b[2]
            if da >= 0:
                out.append(a)
            if (da >= 0) != (db >= 0):
                out.append(a + da / (da - db) * (b - a))
        if not out:
            return np.zeros((0, 4)), np.zeros((0, 3)), np.zeros((0, attr.shape[1]))
        poly = np.array(out)
    if not (poly[:, 3] > 0).all():  # a vertex on the eye plane (z = w = 0): no projection, as clip_segments
        return np.zeros((0, 4)), np.zeros((0, 3)), np.zeros((0, attr.shape[1]))
    return poly[:, :4], poly[:, 4:7], poly[:, 7:]
