"""What one camera sees: every pixel traced, shaded and its AOVs measured.

``render_view`` cuts the image into bands of rows, and each band goes
through rays -> tracer -> shading -> AOVs on one of the tracer's threads;
bands write disjoint rows, so the result does not depend on the thread count.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..drawing import pixelops
from ..maths.camera import Camera, stratified_offsets
from ..tracing.base import CHUNK_RAYS, Tracer, refine_pixels
from .shade import facing_normals, shade


@dataclass
class View:
    """What one camera sees. rgb : (H, W, 3) float32 linear, premultiplied by
    alpha (background excluded); alpha : (H, W) coverage; depth : (H, W) eye
    depth -z_e of the nearest hit, inf where nothing was hit (0 in the EXR);
    normal : (H, W, 3) unit world normals facing the camera (mean over
    samples), 0 where empty;
    object_id : (H, W) the YAML index of the nearest hit's object, -1 where
    empty. Each AOV is None unless asked for."""

    rgb: np.ndarray
    alpha: np.ndarray
    depth: np.ndarray | None = None
    normal: np.ndarray | None = None
    object_id: np.ndarray | None = None

    def over(self, background) -> np.ndarray:
        """The image over a linear background colour, (H, W, 3) float32."""
        return pixelops.over(self.rgb, self.alpha, background)


def render_view(tracer: Tracer, camera: Camera, palette: np.ndarray, *, samples: int = 1,
                seed: int = 0, ambient: float, aovs=(), refine: bool = True,
                object_index: np.ndarray | None = None, timings: dict | None = None) -> View:
    """Trace and shade every pixel of ``camera``; ``samples`` stratified jittered
    samples per pixel are averaged in linear light. AOVs ('depth', 'normal',
    'object_id') are computed only when asked for; depth is refined in float64
    when ``refine``. object_index : (k,) YAML index per geometry id.

    The image is cut into bands of rows of about CHUNK_RAYS pixels; each band
    goes through rays and Embree (``tracer.trace_pixels``) -> shading -> AOVs
    on one of the tracer's threads, with its arrays in cache. Bands write disjoint rows, so the
    result does not depend on the thread count.
    """
    w, h = camera.width, camera.height
    n = w * h
    want_depth = "depth" in aovs or "object_id" in aovs  # the id is the nearest sample's
    rgb = np.zeros((n, 3), np.float32)
    alpha = np.zeros(n, np.float32)
    nearest = np.full(n, np.inf) if want_depth else None
    ids = np.full(n, -1, np.int32) if "object_id" in aovs else None
    normals = np.zeros((n, 3), np.float32) if "normal" in aovs else None
    t_max = np.inf if camera.frustum.infinite else 1.0
    clock = Clock(timings)
    bands = row_bands(camera)

    def band(rows, offsets):
        first = rows[0] * w
        sl = slice(first, rows[1] * w)
        with clock("trace"):  # rays and trace: the packets backend builds each ray in its lane
            hits, directions = tracer.trace_pixels(camera, rows, offsets, t_max)
        with clock("shade"):
            shade(hits, directions, palette, ambient, rgb[sl], alpha[sl])
        if nearest is None and normals is None:
            return
        with clock("aov"):
            idx = np.flatnonzero(hits.mask)
            if normals is not None:
                normals[sl] += facing_normals(hits.normal, directions)
            if nearest is not None and len(idx):
                if refine:
                    t = refine_pixels(tracer, camera, rows, offsets, hits, idx)
                else:
                    t = hits.t[idx].astype(np.float64)
                z = camera.depth_at(t)
                closer = z < nearest[idx + first]
                nearest[idx[closer] + first] = z[closer]
                if ids is not None:
                    ids[idx[closer] + first] = object_index[hits.geom_id[idx[closer]]]

    for k in range(samples):
        offsets = None if samples == 1 else stratified_offsets(k, samples, seed, w, h)
        tracer.map(lambda rows: band(rows, offsets), bands)
    if samples > 1:
        rgb /= samples
        alpha /= samples
    view = View(rgb.reshape(h, w, 3), alpha.reshape(h, w))
    if "depth" in aovs:
        view.depth = nearest.astype(np.float32).reshape(h, w)  # inf where nothing was hit
    if ids is not None:
        view.object_id = ids.reshape(h, w)
    if normals is not None:
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        view.normal = np.where(length > 0, normals / np.where(length > 0, length, 1), 0).reshape(h, w, 3)
    return view


def row_bands(camera: Camera, rows: tuple[int, int] | None = None) -> list[tuple[int, int]]:
    """Rows [r0, r1) (default all) cut into bands of about CHUNK_RAYS pixels,
    [(b0, b1), ...]: how render_view shares an image among threads."""
    r0, r1 = rows or (0, camera.height)
    step = max(1, CHUNK_RAYS // camera.width)
    return [(r, min(r + step, r1)) for r in range(r0, r1, step)]


class Clock:
    """Accumulates time per stage into a dict, summed over threads (or does nothing)."""

    def __init__(self, timings: dict | None):
        self.timings = timings
        self.lock = threading.Lock()

    @contextmanager
    def __call__(self, stage: str):
        t0 = time.perf_counter()
        yield
        if self.timings is not None:
            with self.lock:
                self.timings[stage] = self.timings.get(stage, 0.0) + time.perf_counter() - t0
