"""A panel to draw into: its image, the depth its camera traced, and the depth test.

The depth test compares eye depths (linear, scene units) with a bias of
DEPTH_BIAS_PX pixels' worth of depth at that pixel, scaled up where the
traced surface is steep in depth (its slope, from the buffer's own
neighbours): a ray's end point stays visible on the surface it hits, and what
lies behind that surface stays hidden (docs/design.md, S10).

The drawing kernels (here and in ``raster``) are numba's; ``serialised``
keeps two threads of one process out of them at once.
"""

from __future__ import annotations

import functools
import math
import os
import threading
from dataclasses import dataclass

import numba
import numpy as np

from ..maths import projection, spaces
from ..maths.tolerances import MIN_SEGMENT_PX
from .clip import perspective_parameter

#: Depth-test bias in pixels of the surface's footprint at that depth: the
#: half-width of a 2-px line plus the half-pixel reach of its antialiasing.
DEPTH_BIAS_PX = 1.5
#: Largest surface slope (depth change per pixel, in footprints) the bias
#: follows; beyond it (silhouettes, grazing planes) the bias stops growing,
#: so lines just behind an object's rim are still hidden.
MAX_SLOPE = 8.0


#: Drawing is serialised per process: one panel's kernels at a time, each
#: spread over the band threads (``over_bands``).
_KERNEL_LOCK = threading.RLock()
#: How many band threads this (calling) thread's draws use.
_BANDS = threading.local()


def use_threads(n: int) -> None:
    """Threads the kernels may use in this (calling) thread: at most ``n``."""
    _BANDS.threads = max(1, int(n))
    numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))  # the reference tracer's prange


def over_bands(kernel, count: int, *args) -> None:
    """``kernel(*args, first, stop)`` over [0, count) (row bands, rows) cut
    into one contiguous run per thread of ``use_threads``, the last run on the
    calling thread. The kernels are numba's with ``nogil``: threads of a
    Python pool, not numba's ``parallel`` (which costs about two seconds of
    compilation per kernel on the first run, issue 24). Each run writes its
    own rows, so the result is the same whatever the thread count."""
    threads = min(getattr(_BANDS, "threads", numba.config.NUMBA_NUM_THREADS), count)  # numba's default: every core
    if threads <= 1:
        kernel(*args, 0, count)
        return
    cuts = [count * i // threads for i in range(threads + 1)]
    runs = [(a, b) for a, b in zip(cuts, cuts[1:]) if b > a]
    futures = [_band_pool().submit(kernel, *args, a, b) for a, b in runs[:-1]]
    kernel(*args, *runs[-1])
    for future in futures:
        future.result()


@functools.lru_cache(maxsize=1)
def _band_pool():
    """The band threads, one pool per process (the calling thread is the last band's)."""
    from concurrent.futures import ThreadPoolExecutor

    return ThreadPoolExecutor(max_workers=max(1, (os.cpu_count() or 2) - 1), thread_name_prefix="projrender-bands")


# A process forked after drawing has the pool but none of its threads: it would
# wait forever on its first band. It makes a pool of its own instead.
os.register_at_fork(after_in_child=_band_pool.cache_clear)


def serialised(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with _KERNEL_LOCK:
            return fn(*args, **kwargs)
    return wrapper


#: Visible runs of depth-tested lines are found by testing points this far
#: apart (pixels) along each line.
RUN_STEP_PX = 0.5


def visible_runs(target, screen, inv_w, t, eye_z, test):
    """For each clipped segment, the sub-segments that pass the depth test, as
    (index, s0, s1) screen parameters; a segment visible all along gives
    (k, 0, 1) exactly."""
    runs = []
    for k in range(len(screen)):
        ax, ay, bx, by = screen[k]
        length = math.hypot(bx - ax, by - ay)
        if length < MIN_SEGMENT_PX:
            continue
        if test == 0:
            runs.append((k, 0.0, 1.0))
            continue
        s = np.linspace(0.0, 1.0, max(2, int(math.ceil(length / RUN_STEP_PX)) + 1))
        tw = t[k, 0] + (t[k, 1] - t[k, 0]) * perspective_parameter(s, inv_w[k, 0], inv_w[k, 1])
        z = eye_z[k, 0] + (eye_z[k, 1] - eye_z[k, 0]) * tw
        px = np.clip(np.floor(ax + s * (bx - ax)).astype(int), 0, target.width - 1)
        py = np.clip(np.floor(ay + s * (by - ay)).astype(int), 0, target.height - 1)
        vis = (z <= target.visible_to[py, px]) == (test == 1)  # test 2: the hidden runs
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


@serialised
def depth_bias(depth: np.ndarray, clip_from_eye: np.ndarray, width: int, height: int) -> np.ndarray:
    """Per-pixel depth bias, (H, W) float32: DEPTH_BIAS_PX footprints times
    (1 + local slope in footprints per pixel, at most MAX_SLOPE); the slope is
    the largest depth step to a 4-neighbour that is also a surface."""
    p = clip_from_eye
    per_w = 1.0 / projection.pixels_per_unit_w(p, width, height)  # footprint = per_w * w_c
    depth = np.ascontiguousarray(depth, np.float32)
    out = np.zeros(depth.shape, np.float32)
    over_bands(_bias_kernel, depth.shape[0], depth, float(p[3, 2]), float(p[3, 3]), per_w, DEPTH_BIAS_PX, MAX_SLOPE,
               out)
    return out


@numba.njit(cache=True, error_model="numpy", nogil=True)
def _bias_kernel(depth, w_z, w_1, per_w, bias_px, max_slope, out, row0, row1):
    """Rows [row0, row1) of the bias into ``out`` (H, W) float32."""
    h, w = depth.shape
    for y in range(row0, row1):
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
