"""Software rasterisation of overlays: segments, discs, polygons, one textured quad (docs/design.md).

raster takes matrices and arrays only. A ``Target`` is a panel's linear-light
image (drawn into in place) with the depth buffer its camera traced and that
camera's ``clip_from_eye`` and ``eye_from_world``.

Every primitive goes the same way:

1. world -> clip (homogeneous, before any divide);
2. clip against the near plane z_c >= -w_c (and the far plane z_c <= w_c),
   so a segment crossing the eye plane cannot wrap round to the other side;
   points with a non-finite coordinate are rejected;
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

The depth test compares eye depths (linear, scene units) with a bias of
DEPTH_BIAS_PX pixels' worth of depth at that pixel, scaled up where the
traced surface is steep in depth (its slope, from the buffer's own
neighbours): a ray's end point stays visible on the surface it hits, and what
lies behind that surface stays hidden.
"""

from __future__ import annotations

import contextvars
import functools
import math
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field

import numba
import numpy as np

from . import projection, spaces
from .tolerances import MIN_SEGMENT_PX, MIN_TRIANGLE_AREA_PX2

#: Depth-test bias in pixels of the surface's footprint at that depth: the
#: half-width of a 2-px line plus the half-pixel reach of its antialiasing.
DEPTH_BIAS_PX = 1.5
#: Largest surface slope (depth change per pixel, in footprints) the bias
#: follows; beyond it (silhouettes, grazing planes) the bias stops growing,
#: so lines just behind an object's rim are still hidden.
MAX_SLOPE = 8.0


#: numba's default threading layer (workqueue) must not be entered by two
#: threads of one process at once; drawing is serialised per process.
_KERNEL_LOCK = threading.RLock()


def use_threads(n: int) -> None:
    """Threads the kernels may use in this (calling) thread: at most ``n``."""
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))


def _serialised(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with _KERNEL_LOCK:
            return fn(*args, **kwargs)
    return wrapper


# ------------------------------------------------------------------ recording


@dataclass
class Line:
    """A straight stroke in raster coordinates, butt ends; dash (on, off) px
    with ``phase`` px of the pattern already used at (x0, y0)."""

    x0: float
    y0: float
    x1: float
    y1: float
    rgba: np.ndarray  # (4,) linear
    width: float
    dash: tuple = (0.0, 0.0)
    phase: float = 0.0


@dataclass
class Disc:
    x: float
    y: float
    radius: float
    rgba: np.ndarray  # (4,) linear


@dataclass
class Polygon:
    points: np.ndarray  # (k, 2) raster
    rgba: np.ndarray  # (4,) linear


@dataclass
class Image:
    """Pixels written as they are (a colour bar): (h, w, 3) linear, top-left at (x, y)."""

    x: int
    y: int
    pixels: np.ndarray


@dataclass
class Text:
    """Text with its baseline starting at (x, y), ``size`` px em, one of the
    bundled fonts (compose.FONT, FONT_BOLD, MONO)."""

    x: float
    y: float
    text: str
    size: int
    font: str
    rgba: np.ndarray  # (4,) linear


@dataclass
class Patch:
    """What translucent marks did to the panel, composited in linear light by
    the rasteriser: ``pixels`` (h, w, 3) linear with top-left at (x, y), and
    ``mask`` (h, w) bool of the pixels they changed. Vector output draws it as
    an image (opaque where ``mask``), in the place of ``marks``, the vector
    form of the same marks (kept for comparison)."""

    x: int
    y: int
    pixels: np.ndarray
    mask: np.ndarray
    marks: list


@dataclass
class Recorder:
    """What one panel draws, for vector output: the raster layer (``base``,
    everything drawn before the overlays: the traced scene, translucent faces,
    the image plane) and then ``marks``, one list in drawing order (Line,
    Disc, Polygon, Image, Text, Patch). Opaque marks are kept as vectors;
    translucent ones (and depth-tested polygons) as Patches of the
    rasteriser's own pixels, since a browser or PDF viewer would blend them
    in sRGB, not in linear light."""

    base: np.ndarray | None = None
    marks: list = field(default_factory=list)
    _held: list = field(default_factory=list, repr=False)  # marks of the translucent block being drawn

    def add(self, mark) -> None:
        (self._held[-1] if self._held else self.marks).append(mark)

    def set_base(self, image: np.ndarray) -> None:
        """The raster layer is ``image`` as it is now; marks so far are in it."""
        self.base = image.copy()
        self.marks.clear()

    def finish(self, image: np.ndarray) -> None:
        """After the panel is drawn: a panel that never set its base (the
        depth chart) is all raster, ``image``."""
        if self.base is None:
            self.set_base(image)

    def _patch(self, image: np.ndarray, before: np.ndarray, held: list, ox: int = 0, oy: int = 0) -> None:
        """Record ``held`` as a Patch of what changed from ``before``, the
        pixels of ``image`` at (ox, oy) and on before the marks were drawn."""
        changed = (image[oy:oy + before.shape[0], ox:ox + before.shape[1]] != before).any(axis=-1)
        if not changed.any():
            return
        ys, xs = np.nonzero(changed)
        y0, y1, x0, x1 = int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1
        changed = changed[y0:y1, x0:x1]
        y0, y1, x0, x1 = y0 + oy, y1 + oy, x0 + ox, x1 + ox  # panel coordinates
        last = self.marks[-1] if self.marks else None
        if isinstance(last, Patch):  # nothing opaque in between: one patch for both
            ly1, lx1 = last.y + last.mask.shape[0], last.x + last.mask.shape[1]
            uy0, uy1, ux0, ux1 = min(y0, last.y), max(y1, ly1), min(x0, last.x), max(x1, lx1)
            mask = np.zeros((uy1 - uy0, ux1 - ux0), bool)
            mask[y0 - uy0:y1 - uy0, x0 - ux0:x1 - ux0] = changed
            mask[last.y - uy0:ly1 - uy0, last.x - ux0:lx1 - ux0] |= last.mask
            self.marks[-1] = Patch(ux0, uy0, image[uy0:uy1, ux0:ux1].copy(), mask, last.marks + held)
            return
        self.marks.append(Patch(x0, y0, image[y0:y1, x0:x1].copy(), changed.copy(), held))


_RECORDER: contextvars.ContextVar = contextvars.ContextVar("projrender_recorder", default=None)


@contextmanager
def recording(recorder: Recorder):
    """Record what is drawn inside the block (in this thread) into ``recorder``."""
    token = _RECORDER.set(recorder)
    try:
        yield recorder
    finally:
        _RECORDER.reset(token)


def recorder() -> Recorder | None:
    return _RECORDER.get()


@contextmanager
def drawing(image: np.ndarray, translucent: bool, region: tuple | None = None):
    """Wrap drawing into ``image`` (a panel, (H, W, 3) linear); yields the
    recorder (or None) to ``add`` the block's marks to. When ``translucent``,
    the block's marks are recorded as one Patch of the pixels it changed,
    looked for in ``region`` (x0, y0, x1, y1) if given, else everywhere."""
    rec = _RECORDER.get()
    if rec is None or not translucent or rec._held:
        yield rec
        return
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (0, 0, w, h) if region is None else region
    x0, y0, x1, y1 = max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))
    before = image[y0:y1, x0:x1].copy()
    held: list = []
    rec._held.append(held)
    try:
        yield rec
    finally:
        rec._held.pop()
    if x0 < x1 and y0 < y1:
        rec._patch(image, before, held, x0, y0)


#: Pixels beyond a mark's geometry its antialiased edge can reach.
REGION_PAD_PX = 2.0


def _region(points: np.ndarray, pad=0.0) -> tuple:
    """The box (x0, y0, x1, y1) a translucent block can change: around raster
    points (m, 2), each widened by ``pad`` (scalar or (m,)) and REGION_PAD_PX."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    if len(points) == 0:
        return (0, 0, 0, 0)
    reach = np.broadcast_to(np.asarray(pad, np.float64), (len(points),))[:, None] + REGION_PAD_PX
    lo, hi = np.floor((points - reach).min(0)), np.ceil((points + reach).max(0)) + 1
    return (lo[0], lo[1], hi[0], hi[1])


def record_base(image: np.ndarray) -> None:
    """The raster layer the recorded marks go on top of: a copy of ``image`` now."""
    rec = _RECORDER.get()
    if rec is not None:
        rec.set_base(image)


#: Visible runs of depth-tested lines are found by testing points this far
#: apart (pixels) along each line.
RUN_STEP_PX = 0.5


@numba.njit(cache=True, error_model="numpy")
def perspective_parameter(s, inv_w0, inv_w1):
    """The parameter along a segment in world (clip) space of the point at
    screen parameter ``s`` (scalar or array), given 1/w_c at its ends: screen
    positions interpolate linearly in 1/w, so u = s/w1 / ((1 - s)/w0 + s/w1)."""
    return s * inv_w1 / ((1.0 - s) * inv_w0 + s * inv_w1)


def _visible_runs(target, screen, inv_w, t, eye_z, test):
    """For each clipped segment, the sub-segments that pass the depth test, as
    (index, s0, s1) screen parameters; a segment visible all along gives
    (k, 0, 1) exactly."""
    runs = []
    for k in range(len(screen)):
        ax, ay, bx, by = screen[k]
        length = math.hypot(bx - ax, by - ay)
        if length < MIN_SEGMENT_PX:
            continue
        if not test:
            runs.append((k, 0.0, 1.0))
            continue
        s = np.linspace(0.0, 1.0, max(2, int(math.ceil(length / RUN_STEP_PX)) + 1))
        tw = t[k, 0] + (t[k, 1] - t[k, 0]) * perspective_parameter(s, inv_w[k, 0], inv_w[k, 1])
        z = eye_z[k, 0] + (eye_z[k, 1] - eye_z[k, 0]) * tw
        px = np.clip(np.floor(ax + s * (bx - ax)).astype(int), 0, target.width - 1)
        py = np.clip(np.floor(ay + s * (by - ay)).astype(int), 0, target.height - 1)
        vis = z <= target.visible_to[py, px]
        edges = np.flatnonzero(np.diff(np.concatenate([[False], vis, [False]]).astype(int)))
        for a, b in zip(edges[::2], edges[1::2] - 1):
            if b > a:
                runs.append((k, float(s[a]), float(s[b])))
    return runs


@dataclass
class Target:
    """A panel to draw into.

    image : (H, W, 3) float32 linear RGB, composited over in place;
    depth : (H, W) float32 eye depth (-z_e) of the traced surface, inf where none;
    clip_from_eye, eye_from_world : (4, 4) float64 of the panel's camera.
    """

    image: np.ndarray
    depth: np.ndarray
    clip_from_eye: np.ndarray
    eye_from_world: np.ndarray

    def __post_init__(self):
        self.clip_from_world = self.clip_from_eye @ self.eye_from_world
        self.height, self.width = self.depth.shape
        if np.isfinite(self.depth).any():
            self.bias = depth_bias(self.depth, self.clip_from_eye, self.width, self.height)
            #: a fragment at eye depth z is visible where z <= visible_to (one read per pixel)
            self.visible_to = np.add(self.depth, self.bias, dtype=np.float32)
        else:  # nothing traced (a blank target): no surface, no bias; every test passes (read only)
            self.bias = np.zeros(self.depth.shape, np.float32)  # calloc: untouched pages cost nothing
            self.visible_to = self.depth

    def centre_test(self, xy: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(inside the panel, visible) of points at raster ``xy`` (n, 2) and eye
        depth ``z`` (n,), by the depth test at their centre pixel (the test a
        marker takes as a whole); points off the panel count as visible."""
        xy = np.nan_to_num(np.asarray(xy, np.float64), nan=-1.0)
        inside = (xy[:, 0] >= 0) & (xy[:, 0] < self.width) & (xy[:, 1] >= 0) & (xy[:, 1] < self.height)
        ix = np.clip(np.floor(xy[:, 0]).astype(int), 0, self.width - 1)
        iy = np.clip(np.floor(xy[:, 1]).astype(int), 0, self.height - 1)
        return inside, ~inside | (np.asarray(z) <= self.visible_to[iy, ix])

    @classmethod
    def blank(cls, image, clip_from_eye, eye_from_world) -> "Target":
        """A target with nothing traced (every depth test passes)."""
        h, w = image.shape[:2]
        return cls(image, np.full((h, w), np.inf, np.float32), clip_from_eye, eye_from_world)

    def eye_depth(self, points: np.ndarray) -> np.ndarray:
        """-z_e of world points, (n, 3) -> (n,) float64."""
        return -(points @ self.eye_from_world[2, :3] + self.eye_from_world[2, 3])

    def to_clip(self, points: np.ndarray) -> np.ndarray:
        return points @ self.clip_from_world[:, :3].T + self.clip_from_world[:, 3]

    def to_raster(self, clip: np.ndarray) -> np.ndarray:
        """Divide and map to raster coordinates (column, row), (n, 4) -> (n, 2)."""
        return spaces.raster_from_ndc(clip[:, :2] / clip[:, 3:4], self.width, self.height)


def footprint(depth: np.ndarray, clip_from_eye: np.ndarray, width: int, height: int) -> np.ndarray:
    """World size of one pixel at eye depth ``depth`` (any shape), for P(O) or any
    matrix whose w_c depends on z_e alone: 2 w_c / (H P11) (the finer of x, y)."""
    p = clip_from_eye
    w = p[3, 2] * (-np.asarray(depth, np.float64)) + p[3, 3]
    return w / projection.pixels_per_unit_w(p, width, height)


@_serialised
def depth_bias(depth: np.ndarray, clip_from_eye: np.ndarray, width: int, height: int) -> np.ndarray:
    """Per-pixel depth bias, (H, W) float32: DEPTH_BIAS_PX footprints times
    (1 + local slope in footprints per pixel, at most MAX_SLOPE); the slope is
    the largest depth step to a 4-neighbour that is also a surface."""
    p = clip_from_eye
    per_w = 1.0 / projection.pixels_per_unit_w(p, width, height)  # footprint = per_w * w_c
    return _bias_kernel(np.ascontiguousarray(depth, np.float32), float(p[3, 2]), float(p[3, 3]), per_w,
                        DEPTH_BIAS_PX, MAX_SLOPE)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _bias_kernel(depth, w_z, w_1, per_w, bias_px, max_slope):
    h, w = depth.shape
    out = np.zeros((h, w), np.float32)
    for y in numba.prange(h):
        for x in range(w):
            z = depth[y, x]
            if not np.isfinite(z):
                continue
            step = 0.0
            if x > 0 and np.isfinite(depth[y, x - 1]):
                step = max(step, abs(z - depth[y, x - 1]))
            if x < w - 1 and np.isfinite(depth[y, x + 1]):
                step = max(step, abs(z - depth[y, x + 1]))
            if y > 0 and np.isfinite(depth[y - 1, x]):
                step = max(step, abs(z - depth[y - 1, x]))
            if y < h - 1 and np.isfinite(depth[y + 1, x]):
                step = max(step, abs(z - depth[y + 1, x]))
            fp = per_w * (w_z * (-z) + w_1)  # world size of a pixel at this depth
            slope = step / fp if fp > 0 else 0.0
            out[y, x] = bias_px * fp * (1.0 + min(slope, max_slope))
    return out


# ----------------------------------------------------------------- clipping


def clip_segments(target: Target, p0: np.ndarray, p1: np.ndarray):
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
    s0, s1, ok = _liang_barsky(a, b, -2.0, target.width + 2.0, -2.0, target.height + 2.0)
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


def _liang_barsky(a, b, xmin, xmax, ymin, ymax):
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


def clip_polygon(target: Target, points: np.ndarray, attributes: np.ndarray | None = None):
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


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _segments_kernel(image, visible_to, screen, inv_w, t, eye_z, c0, c1, width, dash, test, min_length):
    h, w = visible_to.shape
    band_rows = (h + ROW_BANDS - 1) // ROW_BANDS
    for band in numba.prange(ROW_BANDS):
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
            if test and eye_z[k, 0] + (eye_z[k, 1] - eye_z[k, 0]) * tw > visible_to[py, px]:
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


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _triangles_kernel(image, visible_to, xy, inv_w, z_w, uv_w, colour, texture, textured, test, min_area):
    """Triangles with perspective-correct depth (z_w = eye depth / w) and, when
    ``textured``, texture coordinates (uv_w = uv / w) sampled bilinearly.
    Row bands on threads, as for segments: each pixel sees the triangles in order."""
    h = visible_to.shape[0]
    band_rows = (h + ROW_BANDS - 1) // ROW_BANDS
    for band in numba.prange(ROW_BANDS):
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
    return np.ascontiguousarray(c, np.float64)


@_serialised
def draw_segments(target: Target, p0, p1, color0, color1=None, width=2.0, dash=(0.0, 0.0),
                  depth_test: bool = True) -> int:
    """Antialiased world-space segments, composited over the target.

    p0, p1 : (n, 3) world; color0, color1 : (n, 4) or (4,) linear RGBA at each end
    (color1 defaults to color0); width : px, scalar or (n,); dash : (on, off) px,
    (2,) or (n, 2), (0, 0) for solid. Returns the number of segments drawn.
    """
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
    region = _region(np.vstack([screen[:, :2], screen[:, 2:]]), np.tile(width[idx], 2))
    with drawing(target.image, bool((c0[:, 3] < 1).any() or (c1[:, 3] < 1).any()), region) as rec:
        if rec is not None:
            for k, s0, s1 in _visible_runs(target, screen, inv_w, t, eye_z, depth_test):
                a, b = screen[k, :2], screen[k, 2:]
                mid = 0.5 * (s0 + s1)  # vector lines are one colour: the run's middle
                tw = t[k, 0] + (t[k, 1] - t[k, 0]) * perspective_parameter(mid, inv_w[k, 0], inv_w[k, 1])
                rgba = c0[k] + (c1[k] - c0[k]) * tw
                rec.add(Line(*(a + s0 * (b - a)), *(a + s1 * (b - a)), rgba, float(width[idx[k]]),
                             tuple(float(v) for v in dash[idx[k]]), s0 * float(np.hypot(*(b - a)))))
        _segments_kernel(target.image, target.visible_to, screen, inv_w, t, eye_z, c0, c1,
                         np.ascontiguousarray(width[idx]), np.ascontiguousarray(dash[idx]), depth_test, MIN_SEGMENT_PX)
    return len(idx)


@_serialised
def draw_screen_segments(target: Target, a, b, color, width=2.0) -> None:
    """Antialiased segments given in raster coordinates (no depth test): arrows, frames.

    a, b : (n, 2) raster (column, row); color : (4,) or (n, 4) linear RGBA.
    """
    a = np.asarray(a, np.float64).reshape(-1, 2)
    b = np.asarray(b, np.float64).reshape(-1, 2)
    n = len(a)
    s0, s1, ok = _liang_barsky(a, b, -2.0, target.width + 2.0, -2.0, target.height + 2.0)
    a2, b2 = (a + s0[:, None] * (b - a))[ok], (a + s1[:, None] * (b - a))[ok]
    m = len(a2)
    c = _rgba(color, n)[ok]
    widths = np.broadcast_to(np.asarray(width, np.float64), (n,))[ok]
    region = _region(np.vstack([a2, b2]), np.tile(widths, 2))
    with drawing(target.image, bool((c[:, 3] < 1).any()), region) as rec:
        if rec is not None:
            for k in range(m):
                rec.add(Line(*a2[k], *b2[k], c[k], float(widths[k])))
        _segments_kernel(target.image, target.visible_to, np.column_stack([a2, b2]), np.ones((m, 2)),
                         np.tile([0.0, 1.0], (m, 1)), np.zeros((m, 2)), c, c, widths.copy(), np.zeros((m, 2)),
                         False, MIN_SEGMENT_PX)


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


@_serialised
def draw_discs(target: Target, points, color, radius=3.0, depth_test: bool = True) -> np.ndarray:
    """Antialiased discs (markers) at world points, each visible or hidden as a
    whole by the depth test at its centre pixel. Returns the mask of drawn points."""
    ok, xy, z = project_points(target, points)
    n = len(ok)
    c = _rgba(color, n)
    r = np.broadcast_to(np.asarray(radius, np.float64), (n,))
    with drawing(target.image, bool((c[ok, 3] < 1).any()), _region(xy[ok], r[ok])) as rec:
        if rec is not None:
            shown = ok & (target.centre_test(xy, z)[1] if depth_test else True)
            for k in np.flatnonzero(shown):
                rec.add(Disc(float(xy[k, 0]), float(xy[k, 1]), float(r[k]), c[k]))
        _discs_kernel(target.image, target.visible_to, xy[ok], z[ok], c[ok], np.ascontiguousarray(r[ok]),
                      depth_test)
    return ok


@_serialised
def draw_screen_discs(target: Target, xy, color, radius=3.0) -> None:
    """Discs at raster positions (n, 2), no depth test."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    n = len(xy)
    c = _rgba(color, n)
    r = np.broadcast_to(np.asarray(radius, np.float64), (n,)).copy()
    with drawing(target.image, bool((c[:, 3] < 1).any()), _region(xy, r)) as rec:
        if rec is not None:
            for (x, y), rk, ck in zip(xy, r, c):
                rec.add(Disc(float(x), float(y), float(rk), ck))
        _discs_kernel(target.image, target.visible_to, xy, np.zeros(n), c, r, False)


@_serialised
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
    with drawing(target.image, True, _region(xy)):  # textured or depth-tested: no vector form, a Patch
        _triangles_kernel(target.image, target.visible_to, np.ascontiguousarray(xy[fan]),
                          np.ascontiguousarray(inv_w[fan]), np.ascontiguousarray(z_w[fan]),
                          np.ascontiguousarray(uv_w), colour, tex, texture is not None, depth_test, MIN_TRIANGLE_AREA_PX2)


@_serialised
def draw_screen_polygon(target: Target, xy, color) -> None:
    """A convex polygon given in raster coordinates (k, 2), flat colour, no depth test."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    rgba = _rgba(color, 1)[0]
    fan = np.array([[0, i, i + 1] for i in range(1, len(xy) - 1)])
    n = len(fan)
    with drawing(target.image, bool(rgba[3] < 1), _region(xy)) as rec:
        if rec is not None:
            rec.add(Polygon(xy.copy(), rgba))
        _triangles_kernel(target.image, target.visible_to, np.ascontiguousarray(xy[fan]), np.ones((n, 3)),
                          np.zeros((n, 3)), np.zeros((n, 3, 2)), np.repeat(rgba[None], n, axis=0),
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
    return _box_down(np.ascontiguousarray(texture, np.float32), k)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _box_down(texture, k):
    h, w = texture.shape[0] // k, texture.shape[1] // k
    out = np.zeros((h, w, texture.shape[2]), np.float32)
    scale = 1.0 / (k * k)
    for y in numba.prange(h):
        for x in range(w):
            for c in range(texture.shape[2]):
                total = 0.0
                for dy in range(k):
                    for dx in range(k):
                        total += texture[y * k + dy, x * k + dx, c]
                out[y, x, c] = total * scale
    return out
