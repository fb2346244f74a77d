"""The primary camera's sampled projection rays: each visible hit joined to the
point where its ray leaves the near plane, optionally continued (dashed)
back to the centre of projection, which every ray passes through.

Two ways to sample the rays:

``image``      a grid over the image plane; each sample is the exact camera
               ray through a pixel centre (``trace_pixels``);
``far-plane``  the report's method: parallel probes from a grid on the far
               plane travel along +z_eye back towards the camera; where a
               probe hits a surface (from behind), a second ray, the camera
               ray through that point's projection, finds the visible point
               (``trace_far_plane``). It finds every object whatever O is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..maths import spaces
from ..maths.camera import Camera
from ..tracing.base import Tracer
from .volume import volume_points

#: Where the far end of an unbounded ray (far = inf) is drawn: this many times
#: its length to the stand-in far plane (``camera.INFINITE_FAR_STAND_IN`` near
#: distances), well past any scene a near plane of that size looks at.
UNBOUNDED_RAY_EXTENT = 1e3


@dataclass
class RaySamples:
    """Sampled projection rays of one camera (arrays aligned, n rays).

    pixel : (n, 2) raster position where the ray crosses the image (pixel
    centres for image sampling); ndc : (n, 2); near : (n, 3) world point on
    the near plane; far : (n, 3) the ray's far end; hit : (n, 3) world visible
    point, NaN where the ray hits nothing; object : (n,) geometry id or -1;
    distance : (n,) |hit - eye|; depth : (n,) eye depth -z_e of the hit;
    probe_start, probe_hit : (n, 3) for far-plane sampling, the probe's start
    on the far plane and its hit from behind (None for image sampling).
    """

    pixel: np.ndarray
    ndc: np.ndarray
    near: np.ndarray
    far: np.ndarray
    hit: np.ndarray
    object: np.ndarray
    distance: np.ndarray
    depth: np.ndarray
    probe_start: np.ndarray | None = None
    probe_hit: np.ndarray | None = None

    @property
    def mask(self) -> np.ndarray:
        return self.object >= 0

    def __len__(self) -> int:
        return len(self.object)

    def records(self, names: list[str]) -> list[dict]:
        """One JSON-ready dict per ray, for the sidecar."""
        out = []
        for i in range(len(self)):
            hit = bool(self.mask[i])
            rec = {
                "pixel": self.pixel[i].tolist(),
                "ndc": self.ndc[i].tolist(),
                "near": self.near[i].tolist(),
                "hit": self.hit[i].tolist() if hit else None,
                "distance": float(self.distance[i]) if hit else None,
                "depth": float(self.depth[i]) if hit else None,
                "object": names[self.object[i]] if hit else None,
            }
            if self.probe_start is not None:
                rec["probe_start"] = self.probe_start[i].tolist()
                rec["probe_hit"] = self.probe_hit[i].tolist() if np.isfinite(self.probe_hit[i]).all() else None
            out.append(rec)
        return out


def grid_pixels(width: int, height: int, grid: tuple[int, int]) -> np.ndarray:
    """Pixel centres nearest to the centres of an nx x ny grid of cells over the
    image, row-major from the top-left. Returns (nx * ny, 2) raster positions."""
    nx, ny = grid
    cols = np.floor((np.arange(nx) + 0.5) * width / nx) + 0.5
    rows = np.floor((np.arange(ny) + 0.5) * height / ny) + 0.5
    c, r = np.meshgrid(cols, rows)
    return np.column_stack([c.ravel(), r.ravel()])


def trace_pixels(tracer: Tracer, camera: Camera, pixels: np.ndarray) -> RaySamples:
    """The exact camera rays through raster positions ``pixels`` (n, 2), with
    float64 hits (Embree's triangle, refined in float64 against its plane)."""
    pixels = np.asarray(pixels, np.float64).reshape(-1, 2)
    ndc = camera.pixel_ndc(pixels)
    o64, d64 = camera.rays_ndc(ndc[:, 0], ndc[:, 1], tracer.origin)  # rebased, float64
    t_max = np.inf if camera.frustum.infinite else 1.0
    hits = tracer.cast(o64.astype(np.float32), d64.astype(np.float32), t_max)
    idx = np.flatnonzero(hits.mask)
    hit = np.full((len(pixels), 3), np.nan)
    if len(idx):
        t = tracer.refine(o64[idx], d64[idx], hits, idx)
        hit[idx] = tracer.origin + o64[idx] + t[:, None] * d64[idx]
    near = tracer.origin + o64
    far = near + (d64 if not camera.frustum.infinite else d64 * UNBOUNDED_RAY_EXTENT)
    eye_z = spaces.transform_points(camera.eye_from_world, np.where(np.isfinite(hit), hit, 0.0))[:, 2]
    mask = hits.mask
    return RaySamples(
        pixel=pixels, ndc=ndc, near=near, far=far, hit=hit, object=np.where(mask, hits.geom_id, -1),
        distance=np.where(mask, np.linalg.norm(hit - camera.eye, axis=1), np.nan),
        depth=np.where(mask, -eye_z, np.nan))


def trace_far_plane(tracer: Tracer, camera: Camera, grid: tuple[int, int], far_depth: float | None = None) -> RaySamples:
    """The report's sampling: probes from an nx x ny grid on the far plane
    (cell centres in ndc) travel along +z_eye towards the camera; each probe
    that hits a surface gets a second ray, the camera ray through the hit's
    projection, whose first hit is the visible point.

    far_depth : eye depth of the far plane to start from (default: the
    camera's far; needed when far = inf). Misses keep the probe's far-plane
    point as ``pixel``/``ndc`` (projected) and no hit.
    """
    nx, ny = grid
    xs = (np.arange(nx) + 0.5) / nx * 2.0 - 1.0
    ys = 1.0 - (np.arange(ny) + 0.5) / ny * 2.0
    gx, gy = np.meshgrid(xs, ys)
    start = volume_points(camera, gx.ravel(), gy.ravel(), far_depth or camera.frustum.far)
    back = camera.world_from_eye[:3, 2]  # +z_eye in world: towards the camera
    depth_span = (far_depth or camera.frustum.far) - camera.frustum.near
    o = (start - tracer.origin).astype(np.float32)
    d = np.broadcast_to(back * depth_span, o.shape).astype(np.float32)
    probes = tracer.cast(o, d, 1.0)
    probe_hit = np.full(o.shape, np.nan)
    idx = np.flatnonzero(probes.mask)
    if len(idx):
        t = tracer.refine((start - tracer.origin)[idx], np.broadcast_to(back * depth_span, (len(idx), 3)), probes, idx)
        probe_hit[idx] = start[idx] + t[:, None] * back * depth_span
    target = np.where(probes.mask[:, None], probe_hit, start)
    pixels = camera.project(target)
    samples = trace_pixels(tracer, camera, pixels)
    lost = ~probes.mask  # a probe that found nothing gives no visible point
    samples.hit[lost] = np.nan
    samples.object[lost] = -1
    samples.distance[lost] = np.nan
    samples.depth[lost] = np.nan
    samples.probe_start, samples.probe_hit = start, probe_hit
    return samples


#: The dashed extensions to the centre of projection are drawn for at most
#: this lattice of the sampled grid (columns, rows), ends included: enough
#: to show the rays converge, few enough to tell them apart.
EXTENSION_LATTICE = (5, 3)


def extension_rays(grid: tuple[int, int]) -> np.ndarray:
    """Which of the sampled rays (an nx x ny grid, row-major, as both
    samplings give them) get a dashed extension: an evenly spread lattice of
    at most EXTENSION_LATTICE, corners included. (nx ny,) bool."""
    nx, ny = grid
    pick = np.zeros((ny, nx), bool)
    cols = np.unique(np.round(np.linspace(0, nx - 1, min(nx, EXTENSION_LATTICE[0])))).astype(int)
    rows = np.unique(np.round(np.linspace(0, ny - 1, min(ny, EXTENSION_LATTICE[1])))).astype(int)
    pick[np.ix_(rows, cols)] = True
    return pick.ravel()
