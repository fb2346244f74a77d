"""Software rasterisation of overlays: segments, discs, polygons, one textured quad (docs/design.md).

raster takes matrices and arrays only. A ``Target`` (``target.py``) is a
panel's linear-light image (drawn into in place) with the depth buffer its
camera traced and that camera's ``clip_from_eye`` and ``eye_from_world``.

Every primitive goes the same way:

1. world -> clip (homogeneous, before any divide);
2. clip against the near plane z_c >= -w_c (and the far plane z_c <= w_c),
   so a segment crossing the eye plane cannot wrap round to the other side;
   points with a non-finite coordinate are rejected (``clip.py``);
3. divide, then clip to the viewport in float (Liang-Barsky), before any
   conversion to integer pixels;
4. a compiled per-pixel kernel (numba) computes coverage, interpolates
   perspective-correctly (1/w and attribute/w are linear on the screen),
   depth-tests against the traced depth buffer and composites "over" in
   linear light.

Coverage of a segment of width w and length L is the product of two exact
1-D box-filter overlaps, across ([-w/2, w/2]) and along ([0, L], cut into
dashes): it integrates to exactly w * L over the plane, so lines keep their
weight at any angle and do not alias like Bresenham's.

Each primitive records its marks for vector output (``marks.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..maths.tolerances import MIN_SEGMENT_PX, MIN_TRIANGLE_AREA_PX2
from .clip import clip_polygon, clip_segments, liang_barsky, perspective_parameter
from .marks import Disc, Line, Polygon, changed_box, drawing
from .target import Target, over_bands, serialised, visible_runs

# ------------------------------------------------------------------- kernels


@numba.njit(cache=True, error_model="numpy", inline="always")
def _overlap(lo, hi, a, b):
    """Length of [lo, hi] intersected with [a, b]."""
    return max(0.0, min(hi, b) - max(lo, a))


@numba.njit(cache=True, error_model="numpy")
def _dash_cover(lo, hi, length, on, period):
    """Length of [lo, hi] that lies on dashes [k P, k P + on] within [0, length]."""
    lo = max(lo, 0.0)
    hi = min(hi, length)
    if hi <= lo:
        return 0.0
    if on <= 0.0 or on >= period:
        return hi - lo
    total = 0.0
    k = math.floor(lo / period)
    while k * period < hi:
        total += _overlap(lo, hi, k * period, k * period + on)
        k += 1
    return total


@numba.njit(cache=True, error_model="numpy")
def _composite(image, y, x, r, g, b, a):
    image[y, x, 0] = image[y, x, 0] * (1.0 - a) + r * a
    image[y, x, 1] = image[y, x, 1] * (1.0 - a) + g * a
    image[y, x, 2] = image[y, x, 2] * (1.0 - a) + b * a


#: Row bands the segment kernel splits the image into; each thread takes whole
#: bands and draws every segment clipped to them, so each pixel still sees the
#: segments in their order (deterministic "over") whatever the thread count.
ROW_BANDS = 8


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _segments_kernel(image, visible_to, screen, inv_w, t, eye_z, c0, c1, width, dash, test, min_length,
                     first, stop):
    """Every segment, in order, into row bands [first, stop) of ROW_BANDS (``over_bands``)."""
    h, w = visible_to.shape
    band_rows = (h + ROW_BANDS - 1) // ROW_BANDS
    for band in range(first, stop):
        row0, row1 = band * band_rows, min(h, (band + 1) * band_rows)
        for k in range(screen.shape[0]):
            _segment(image, visible_to, screen, inv_w, t, eye_z, c0, c1, width, dash, test, k, row0, row1, w,
                     min_length)


@numba.njit(cache=True, error_model="numpy")
def _segment(image, visible_to, screen, inv_w, t, eye_z, c0, c1, width, dash, test, k, row0, row1, w, min_length):
    """Segment k, restricted to image rows [row0, row1); none shorter than
    ``min_length`` px (MIN_SEGMENT_PX, passed in: a cached kernel would keep
    an imported constant's old value)."""
    ax, ay, bx, by = screen[k, 0], screen[k, 1], screen[k, 2], screen[k, 3]
    hw = 0.5 * width[k]
    reach = hw + 0.5  # pixel centres farther than this from the line get no coverage
    if min(ay, by) - reach >= row1 or max(ay, by) + reach < row0:
        return
    dx, dy = bx - ax, by - ay
    length = math.sqrt(dx * dx + dy * dy)
    if length < min_length:
        return
    ux, uy = dx / length, dy / length
    on, period = dash[k, 0], dash[k, 0] + dash[k, 1]
    solid = on <= 0.0 or on >= period
    iw0, iw1 = inv_w[k, 0], inv_w[k, 1]
    t0, dt = t[k, 0], t[k, 1] - t[k, 0]
    horizontal = abs(dx) >= abs(dy)
    # walk the major axis; across it only the band's few pixels
    if horizontal:
        i0 = max(0, int(math.floor(min(ax, bx) - reach)))
        i1 = min(w - 1, int(math.floor(max(ax, bx) + reach)))
        half_span = reach / abs(ux)
    else:
        i0 = max(row0, int(math.floor(min(ay, by) - reach)))
        i1 = min(row1 - 1, int(math.floor(max(ay, by) + reach)))
        half_span = reach / abs(uy)
    for i in range(i0, i1 + 1):
        c = i + 0.5
        # the line's crossing of this column (or row), extended past the ends
        centre = ay + (c - ax) * dy / dx if horizontal else ax + (c - ay) * dx / dy
        j0 = int(math.floor(centre - half_span))
        j1 = int(math.floor(centre + half_span))
        if horizontal:
            j0, j1 = max(row0, j0), min(row1 - 1, j1)
        else:
            j0, j1 = max(0, j0), min(w - 1, j1)
        for j in range(j0, j1 + 1):
            px, py = (i, j) if horizontal else (j, i)
            rx, ry = px + 0.5 - ax, py + 0.5 - ay
            along = rx * ux + ry * uy
            across = abs(ry * ux - rx * uy)
            cover = _overlap(across - 0.5, across + 0.5, -hw, hw)
            if cover <= 0.0:
                continue
            if solid:
                cover *= _overlap(along - 0.5, along + 0.5, 0.0, length)
            else:
                cover *= _dash_cover(along - 0.5, along + 0.5, length, on, period)
            if cover <= 0.0:
                continue
            sc = min(max(along / length, 0.0), 1.0)
            tw = t0 + dt * perspective_parameter(sc, iw0, iw1)  # world parameter
            if test != 0:  # 1: only where seen, 2: only where hidden (an edge's hidden part, dashed)
                behind = eye_z[k, 0] + (eye_z[k, 1] - eye_z[k, 0]) * tw > visible_to[py, px]
                if behind == (test == 1):
                    continue
            a = (c0[k, 3] + (c1[k, 3] - c0[k, 3]) * tw) * cover
            _composite(image, py, px, c0[k, 0] + (c1[k, 0] - c0[k, 0]) * tw,
                       c0[k, 1] + (c1[k, 1] - c0[k, 1]) * tw, c0[k, 2] + (c1[k, 2] - c0[k, 2]) * tw, a)


@numba.njit(cache=True, error_model="numpy")
def _discs_kernel(image, visible_to, centre, z, colour, radius, test):
    h, w = visible_to.shape
    for k in range(centre.shape[0]):
        cx, cy, r = centre[k, 0], centre[k, 1], radius[k]
        if test:  # a marker is visible or hidden as a whole, by its centre pixel
            ix, iy = int(math.floor(cx)), int(math.floor(cy))
            if 0 <= ix < w and 0 <= iy < h and z[k] > visible_to[iy, ix]:
                continue
        for py in range(max(0, int(math.floor(cy - r - 1))), min(h - 1, int(math.floor(cy + r + 1))) + 1):
            for px in range(max(0, int(math.floor(cx - r - 1))), min(w - 1, int(math.floor(cx + r + 1))) + 1):
                d = math.sqrt((px + 0.5 - cx) ** 2 + (py + 0.5 - cy) ** 2)
                cover = min(max(r + 0.5 - d, 0.0), 1.0)
                if cover > 0.0:
                    _composite(image, py, px, colour[k, 0], colour[k, 1], colour[k, 2], colour[k, 3] * cover)


@numba.njit(cache=True, error_model="numpy")
def _edge(ax, ay, bx, by, px, py):
    """Edge function of a->b at p, evaluated from the same endpoint whichever
    way the edge runs, so that the two triangles sharing an edge get exactly
    opposite values (no pixel inside both, or neither, by rounding)."""
    if ax > bx or (ax == bx and ay > by):
        return -((ax - bx) * (py - by) - (ay - by) * (px - bx))
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _triangles_kernel(image, visible_to, xy, inv_w, z_w, uv_w, colour, texture, textured, test, min_area,
                      first, stop):
    """Triangles with perspective-correct depth (z_w = eye depth / w) and, when
    ``textured``, texture coordinates (uv_w = uv / w) sampled bilinearly.
    Row bands [first, stop) on threads, as for segments: each pixel sees the triangles in order."""
    h = visible_to.shape[0]
    band_rows = (h + ROW_BANDS - 1) // ROW_BANDS
    for band in range(first, stop):
        _triangles_band(image, visible_to, xy, inv_w, z_w, uv_w, colour, texture, textured, test,
                        band * band_rows, min(h, (band + 1) * band_rows), min_area)


@numba.njit(cache=True, error_model="numpy")
def _triangles_band(image, visible_to, xy, inv_w, z_w, uv_w, colour, texture, textured, test, row0, row1,
                    min_area):
    h, w = visible_to.shape
    th, tw = texture.shape[0], texture.shape[1]
    for k in range(xy.shape[0]):
        x0, y0, x1, y1, x2, y2 = xy[k, 0, 0], xy[k, 0, 1], xy[k, 1, 0], xy[k, 1, 1], xy[k, 2, 0], xy[k, 2, 1]
        area = _edge(x0, y0, x1, y1, x2, y2)
        if abs(area) < min_area:  # MIN_TRIANGLE_AREA_PX2
            continue
        if area < 0:  # make the winding counter-clockwise in raster terms
            x1, y1, x2, y2 = x2, y2, x1, y1
            v1, v2 = 2, 1
            area = -area
        else:
            v1, v2 = 1, 2
        xmin = max(0, int(math.floor(min(x0, x1, x2))))
        xmax = min(w - 1, int(math.floor(max(x0, x1, x2))))
        ymin = max(row0, int(math.floor(min(y0, y1, y2))))
        ymax = min(row1 - 1, int(math.floor(max(y0, y1, y2))))
        for py in range(ymin, ymax + 1):
            for px in range(xmin, xmax + 1):
                cx, cy = px + 0.5, py + 0.5
                e0 = _edge(x1, y1, x2, y2, cx, cy)
                e1 = _edge(x2, y2, x0, y0, cx, cy)
                e2 = _edge(x0, y0, x1, y1, cx, cy)
                # top-left rule: a pixel centre on a shared edge belongs to one triangle only
                if e0 < 0 or e1 < 0 or e2 < 0:
                    continue
                if (e0 == 0 and not _top_left(x1, y1, x2, y2)) or (e1 == 0 and not _top_left(x2, y2, x0, y0)) \
                        or (e2 == 0 and not _top_left(x0, y0, x1, y1)):
                    continue
                l0, l1, l2 = e0 / area, e1 / area, e2 / area
                iw = l0 * inv_w[k, 0] + l1 * inv_w[k, v1] + l2 * inv_w[k, v2]  # > 0: clip_polygon keeps w > 0
                if test:
                    z = (l0 * z_w[k, 0] + l1 * z_w[k, v1] + l2 * z_w[k, v2]) / iw
                    if z > visible_to[py, px]:
                        continue
                r, g, b, a = colour[k, 0], colour[k, 1], colour[k, 2], colour[k, 3]
                if textured:
                    u = (l0 * uv_w[k, 0, 0] + l1 * uv_w[k, v1, 0] + l2 * uv_w[k, v2, 0]) / iw * tw - 0.5
                    v = (l0 * uv_w[k, 0, 1] + l1 * uv_w[k, v1, 1] + l2 * uv_w[k, v2, 1]) / iw * th - 0.5
                    if not (math.isfinite(u) and math.isfinite(v)):
                        continue  # int() of a NaN is undefined: never index the texture with it
                    u = min(max(u, 0.0), tw - 1.0)
                    v = min(max(v, 0.0), th - 1.0)
                    iu, iv = min(int(u), tw - 2) if tw > 1 else 0, min(int(v), th - 2) if th > 1 else 0
                    fu, fv = u - iu, v - iv
                    iu1, iv1 = min(iu + 1, tw - 1), min(iv + 1, th - 1)
                    r = _bilinear(texture, iv, iu, iv1, iu1, fu, fv, 0)
                    g = _bilinear(texture, iv, iu, iv1, iu1, fu, fv, 1)
                    b = _bilinear(texture, iv, iu, iv1, iu1, fu, fv, 2)
                _composite(image, py, px, r, g, b, a)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _bilinear(texture, iv, iu, iv1, iu1, fu, fv, c):
    """Channel c of a (h, w, 3) texture between texels (iv, iu) and (iv1, iu1), weights fu, fv in [0, 1]."""
    return ((texture[iv, iu, c] * (1 - fu) + texture[iv, iu1, c] * fu) * (1 - fv)
            + (texture[iv1, iu, c] * (1 - fu) + texture[iv1, iu1, c] * fu) * fv)


@numba.njit(cache=True, error_model="numpy")
def _top_left(ax, ay, bx, by):
    """Edge a->b is a top or left edge (raster y down, counter-clockwise winding)."""
    return (ay == by and bx < ax) or (by > ay)


# ------------------------------------------------------------------ drawing


_NO_TEXTURE = np.zeros((1, 1, 3), np.float32)


def _rgba(colour, n) -> np.ndarray:
    c = np.asarray(colour, np.float64)
    if c.ndim == 1:
        c = np.broadcast_to(c, (n, c.shape[0]))
    if c.shape[1] == 3:
        c = np.column_stack([c, np.ones(len(c))])
    return np.array(c, np.float64, order="C")  # a writable copy: a read-only broadcast is another kernel type


#: draw_segments' depth tests, as the kernel takes them.
DEPTH_TESTS = {False: 0, True: 1, "hidden": 2}


@serialised
def draw_segments(target: Target, p0, p1, color0, color1=None, width=2.0, dash=(0.0, 0.0),
                  depth_test: bool | str = True) -> int:
    """Antialiased world-space segments, composited over the target.

    p0, p1 : (n, 3) world; color0, color1 : (n, 4) or (4,) linear RGBA at each end
    (color1 defaults to color0); width : px, scalar or (n,); dash : (on, off) px,
    (2,) or (n, 2), (0, 0) for solid; depth_test : True (where seen), False,
    or "hidden" (only where a surface is in front). Returns the number drawn.
    """
    depth_test = DEPTH_TESTS[depth_test]
    p0 = np.asarray(p0, np.float64).reshape(-1, 3)
    p1 = np.asarray(p1, np.float64).reshape(-1, 3)
    n = len(p0)
    if n == 0:
        return 0
    c0 = _rgba(color0, n)
    c1 = c0 if color1 is None else _rgba(color1, n)
    width = np.broadcast_to(np.asarray(width, np.float64), (n,))
    dash = np.broadcast_to(np.asarray(dash, np.float64), (n, 2))
    keep, screen, inv_w, t = clip_segments(target, p0, p1)
    idx = np.flatnonzero(keep)
    eye_z = np.column_stack([target.eye_depth(p0[idx]), target.eye_depth(p1[idx])])
    c0, c1 = c0[idx], c1[idx]
    region = changed_box(np.vstack([screen[:, :2], screen[:, 2:]]), np.tile(width[idx], 2))
    with drawing(target.image, bool((c0[:, 3] < 1).any() or (c1[:, 3] < 1).any()), region) as rec:
        if rec is not None:
            for k, s0, s1 in visible_runs(target, screen, inv_w, t, eye_z, depth_test):
                a, b = screen[k, :2], screen[k, 2:]
                mid = 0.5 * (s0 + s1)  # vector lines are one colour: the run's middle
                tw = t[k, 0] + (t[k, 1] - t[k, 0]) * perspective_parameter(mid, inv_w[k, 0], inv_w[k, 1])
                rgba = c0[k] + (c1[k] - c0[k]) * tw
                rec.add(Line(*(a + s0 * (b - a)), *(a + s1 * (b - a)), rgba, float(width[idx[k]]),
                             tuple(float(v) for v in dash[idx[k]]), s0 * float(np.hypot(*(b - a)))))
        over_bands(_segments_kernel, ROW_BANDS, target.image, target.visible_to, screen, inv_w, t, eye_z, c0, c1,
                   np.ascontiguousarray(width[idx]), np.ascontiguousarray(dash[idx]), depth_test, MIN_SEGMENT_PX)
    return len(idx)


@serialised
def draw_screen_segments(target: Target, a, b, color, width=2.0, dash=(0.0, 0.0)) -> None:
    """Antialiased segments given in raster coordinates (no depth test): arrows, frames.

    a, b : (n, 2) raster (column, row); color : (4,) or (n, 4) linear RGBA;
    dash : (on, off) px, (0, 0) for solid (the pattern starts at ``a``).
    """
    a = np.asarray(a, np.float64).reshape(-1, 2)
    b = np.asarray(b, np.float64).reshape(-1, 2)
    n = len(a)
    s0, s1, ok = liang_barsky(a, b, -2.0, target.width + 2.0, -2.0, target.height + 2.0)
    a2, b2 = (a + s0[:, None] * (b - a))[ok], (a + s1[:, None] * (b - a))[ok]
    m = len(a2)
    c = _rgba(color, n)[ok]
    widths = np.broadcast_to(np.asarray(width, np.float64), (n,))[ok]
    region = changed_box(np.vstack([a2, b2]), np.tile(widths, 2))
    with drawing(target.image, bool((c[:, 3] < 1).any()), region) as rec:
        if rec is not None:
            for k in range(m):
                rec.add(Line(*a2[k], *b2[k], c[k], float(widths[k]), tuple(float(v) for v in dash)))
        dashes = np.tile(np.asarray(dash, np.float64), (m, 1))
        over_bands(_segments_kernel, ROW_BANDS, target.image, target.visible_to, np.column_stack([a2, b2]),
                   np.ones((m, 2)), np.tile([0.0, 1.0], (m, 1)), np.zeros((m, 2)), c, c, widths.copy(), dashes,
                   0, MIN_SEGMENT_PX)


def project_points(target: Target, points):
    """World points to raster (n, 2) and eye depth (n,), with a mask of the
    points in front of the near plane and finite. Returns (mask, xy, z)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    ok = np.isfinite(p).all(1)
    c = target.to_clip(np.where(ok[:, None], p, 0.0))
    ok &= (c[:, 3] > 0) & (c[:, 2] >= -c[:, 3]) & (c[:, 2] <= c[:, 3])
    xy = np.full((len(p), 2), np.nan)
    xy[ok] = target.to_raster(c[ok])
    return ok, xy, target.eye_depth(np.where(ok[:, None], p, 0.0))


@serialised
def draw_discs(target: Target, points, color, radius=3.0, depth_test: bool = True) -> np.ndarray:
    """Antialiased discs (markers) at world points, each visible or hidden as a
    whole by the depth test at its centre pixel. Returns the mask of drawn points."""
    ok, xy, z = project_points(target, points)
    n = len(ok)
    c = _rgba(color, n)
    r = np.broadcast_to(np.asarray(radius, np.float64), (n,))
    with drawing(target.image, bool((c[ok, 3] < 1).any()), changed_box(xy[ok], r[ok])) as rec:
        if rec is not None:
            shown = ok & (target.centre_test(xy, z)[1] if depth_test else True)
            for k in np.flatnonzero(shown):
                rec.add(Disc(float(xy[k, 0]), float(xy[k, 1]), float(r[k]), c[k]))
        _discs_kernel(target.image, target.visible_to, xy[ok], z[ok], c[ok], np.ascontiguousarray(r[ok]),
                      depth_test)
    return ok


@serialised
def draw_screen_discs(target: Target, xy, color, radius=3.0) -> None:
    """Discs at raster positions (n, 2), no depth test."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    n = len(xy)
    c = _rgba(color, n)
    r = np.broadcast_to(np.asarray(radius, np.float64), (n,)).copy()
    with drawing(target.image, bool((c[:, 3] < 1).any()), changed_box(xy, r)) as rec:
        if rec is not None:
            for (x, y), rk, ck in zip(xy, r, c):
                rec.add(Disc(float(x), float(y), float(rk), ck))
        _discs_kernel(target.image, target.visible_to, xy, np.zeros(n), c, r, False)


@serialised
def draw_polygon(target: Target, points, color, texture=None, uv=None, depth_test: bool = True) -> None:
    """A convex planar polygon in world space, flat colour (linear RGBA) or
    textured (texture (h, w, 3) linear, uv (k, 2) in [0, 1], v down; color's
    alpha is the opacity), clipped in clip space, perspective-correct,
    depth-tested."""
    clip, world, uv = clip_polygon(target, points, uv)
    if len(clip) < 3:
        return
    xy = target.to_raster(clip)
    inv_w = 1.0 / clip[:, 3]
    z_w = target.eye_depth(world) * inv_w
    fan = np.array([[0, i, i + 1] for i in range(1, len(clip) - 1)])
    n = len(fan)
    colour = np.repeat(_rgba(color, 1), n, axis=0)
    uv_w = (uv * inv_w[:, None])[fan] if texture is not None else np.zeros((n, 3, 2))
    if texture is None:
        tex = _NO_TEXTURE
    else:
        extent = np.hypot(np.ptp(np.clip(xy[:, 0], 0, target.width)), np.ptp(np.clip(xy[:, 1], 0, target.height)))
        tex = prefilter(np.ascontiguousarray(texture, np.float32), extent)
    with drawing(target.image, True, changed_box(xy)):  # textured or depth-tested: no vector form, a Patch
        over_bands(_triangles_kernel, ROW_BANDS, target.image, target.visible_to, np.ascontiguousarray(xy[fan]),
                   np.ascontiguousarray(inv_w[fan]), np.ascontiguousarray(z_w[fan]),
                   np.ascontiguousarray(uv_w), colour, tex, texture is not None, depth_test, MIN_TRIANGLE_AREA_PX2)


@serialised
def draw_screen_polygon(target: Target, xy, color) -> None:
    """A convex polygon given in raster coordinates (k, 2), flat colour, no depth test."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    rgba = _rgba(color, 1)[0]
    fan = np.array([[0, i, i + 1] for i in range(1, len(xy) - 1)])
    n = len(fan)
    with drawing(target.image, bool(rgba[3] < 1), changed_box(xy)) as rec:
        if rec is not None:
            rec.add(Polygon(xy.copy(), rgba))
        over_bands(_triangles_kernel, ROW_BANDS, target.image, target.visible_to, np.ascontiguousarray(xy[fan]),
                   np.ones((n, 3)), np.zeros((n, 3)), np.zeros((n, 3, 2)), np.repeat(rgba[None], n, axis=0),
                   _NO_TEXTURE, False, False, MIN_TRIANGLE_AREA_PX2)


def prefilter(texture: np.ndarray, screen_extent: float) -> np.ndarray:
    """Box-downsample a texture by the integer factor by which it exceeds its
    on-screen size (a one-level mipmap), so a large image drawn small does
    not alias. texture : (h, w, 3); screen_extent : the diagonal of its
    on-screen bounding box in pixels."""
    k = int(np.hypot(*texture.shape[:2]) // max(screen_extent, 1.0))
    k = min(k, texture.shape[0], texture.shape[1])  # a wide, short image keeps at least one row
    if k < 2:
        return texture
    texture = np.ascontiguousarray(texture, np.float32)
    out = np.zeros((texture.shape[0] // k, texture.shape[1] // k, texture.shape[2]), np.float32)
    over_bands(_box_down, out.shape[0], texture, k, out)
    return out


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _box_down(texture, k, out, row0, row1):
    """Rows [row0, row1) of ``texture`` box-filtered by k x k into ``out``."""
    h, w = out.shape[0], out.shape[1]
    scale = 1.0 / (k * k)
    for y in range(row0, row1):
        for x in range(w):
            for c in range(texture.shape[2]):
                total = 0.0
                for dy in range(k):
                    for dx in range(k):
                        total += texture[y * k + dy, x * k + dx, c]
                out[y, x, c] = total * scale
