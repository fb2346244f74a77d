"""What an observer sees of the primary camera, in world space (docs/design.md).

Everything comes from the primary camera's matrices, so it holds for every O,
every frustum and (later) every shear:

* the view volume: the eight ndc corners (+-1, +-1, +-1) unprojected; at O = 1
  it is a box;
* the near plane, textured with the primary image;
* projection rays for a grid of samples: each visible hit joined to the
  point where its ray leaves the near plane, optionally continued (dashed)
  back to the centre of projection, which every ray passes through;
* the virtual eye: the centre of projection d O / (1 - O) behind the camera.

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

from . import projection, spaces
from .camera import Camera
from .trace import Tracer
from .tolerances import RANGE_MIN_SPREAD, RANGE_MIN_SPREAD_ABS

#: corner order of ``view_volume``: near (x-, y-), (x+, y-), (x+, y+), (x-, y+), then far
VOLUME_CORNERS_NDC = np.array([[x, y, z] for z in (-1.0, 1.0) for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1))],
                              dtype=np.float64)
VOLUME_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                         [0, 4], [1, 5], [2, 6], [3, 7]])
VOLUME_FACES = np.array([[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]])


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


# ------------------------------------------------------------- view volume


def volume_points(camera: Camera, x_n, y_n, depth: float) -> np.ndarray:
    """World points of the rays through ndc (x_n, y_n) at eye depth ``depth``:
    the near point plus t = (depth - n) / (f - n) times the ray (depth is
    affine in t). (n,) arrays -> (n, 3) float64."""
    o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, np.float64))
    n = camera.frustum.near
    return o + ((depth - n) / (camera.ray_far - n)) * d


def view_volume(camera: Camera, far_depth: float | None = None) -> np.ndarray:
    """The eight corners of the view volume in world space, (8, 3) float64, in
    VOLUME_CORNERS_NDC order: world_from_clip of the ndc cube's corners. For
    far = inf the far face is drawn at eye depth ``far_depth``."""
    if not camera.frustum.infinite:
        return projection.unproject(camera.world_from_clip, VOLUME_CORNERS_NDC)
    near = volume_points(camera, VOLUME_CORNERS_NDC[:4, 0], VOLUME_CORNERS_NDC[:4, 1], camera.frustum.near)
    far = volume_points(camera, VOLUME_CORNERS_NDC[:4, 0], VOLUME_CORNERS_NDC[:4, 1], far_depth)
    return np.vstack([near, far])


def near_plane_quad(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The near-plane rectangle (4, 3) world, top-left first going clockwise on
    the image, and its texture coordinates (4, 2) (u right, v down)."""
    corners = volume_points(camera, np.array([-1.0, 1.0, 1.0, -1.0]), np.array([1.0, 1.0, -1.0, -1.0]),
                            camera.frustum.near)
    return corners, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def virtual_eye(camera: Camera) -> tuple[np.ndarray | None, np.ndarray]:
    """(centre of projection in world or None at O = 1, the direction it lies in
    from the camera: +z_eye, unit). The centre is d O / (1 - O) behind the eye."""
    return camera.center_of_projection(), camera.world_from_eye[:3, 2].copy()


def scene_far(primary: Camera, bounds) -> float:
    """Eye depth where an infinite view volume is cut for drawing: just past the scene."""
    if not primary.frustum.infinite:
        return primary.frustum.far
    centre, radius = bounds
    depth = -spaces.transform_points(primary.eye_from_world, centre[None])[0, 2]
    return max(2.0 * primary.frustum.near, depth + radius)


def far_depth(camera: Camera, view_volume_far: float | None, bounds) -> float:
    """Eye depth of the far face the overlays draw: ``overlay.view_volume.far``
    when set, else ``scene_far`` (the frustum's far, or just past the scene)."""
    return view_volume_far or scene_far(camera, bounds)


def virtual_eye_direction(clip_from_world: np.ndarray, cop, back: np.ndarray) -> np.ndarray:
    """Clip coordinates of the centre of projection (or, at O = 1, of the point
    at infinity along the camera's back axis) seen by an observer. (4,)"""
    h = np.append(cop, 1.0) if cop is not None else np.append(back, 0.0)
    return clip_from_world @ h


# ------------------------------------------------------------------ colours


def ray_values(samples: RaySamples, color_by: str, camera: Camera) -> np.ndarray:
    """The quantity rays are coloured by: distance |hit - eye|, eye depth, or
    ndc depth z_n under the camera's P(O). (n,)"""
    if color_by == "distance":
        return samples.distance
    if color_by == "ndc-depth":
        return projection.ndc_depth(camera.clip_from_eye, samples.depth)
    return samples.depth


def value_range(camera: Camera, centre: np.ndarray, radius: float, color_by: str) -> tuple[float, float]:
    """The distance (or depth) range of the scene's bounding sphere from this
    camera; [-1, 1] for ndc depth. The fallback of ``sampled_range`` when no
    ray hits anything."""
    if color_by == "ndc-depth":
        return -1.0, 1.0
    if color_by == "distance":
        d = float(np.linalg.norm(centre - camera.eye))
    else:
        d = float(-spaces.transform_points(camera.eye_from_world, centre[None])[0, 2])
    lo = max(camera.frustum.near, d - radius)
    return lo, max(d + radius, lo * (1 + RANGE_MIN_SPREAD) + RANGE_MIN_SPREAD_ABS)


#: Percentiles of the sampled values that span a colour scale by default:
#: the scale follows what the rays show, and a few outlying hits (a far
#: floor, a grazing ray) do not squeeze everything else into one colour.
RANGE_PERCENTILES = (2.0, 98.0)


def sampled_range(values: np.ndarray, fallback: tuple[float, float]) -> tuple[float, float]:
    """(lo, hi) of a colour scale: the RANGE_PERCENTILES of the finite
    ``values`` (any shape), or ``fallback`` when there are none."""
    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return float(fallback[0]), float(fallback[1])
    lo, hi = (float(x) for x in np.percentile(v, RANGE_PERCENTILES))
    if not hi > lo:
        spread = max(abs(lo) * RANGE_MIN_SPREAD, RANGE_MIN_SPREAD_ABS)
        lo, hi = lo - spread, hi + spread
    return lo, hi


def colormap_rgba(name: str, values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """matplotlib colormap ``name`` at (values - lo) / (hi - lo), as linear RGBA (n, 4).
    Colormaps are defined in sRGB, so the RGB is decoded to linear light."""
    from matplotlib import colormaps

    u = np.clip((np.asarray(values, np.float64) - lo) / (hi - lo), 0.0, 1.0)
    rgba = np.asarray(colormaps[name](np.nan_to_num(u)), np.float64)
    rgba[:, :3] = spaces.srgb_to_linear(rgba[:, :3])
    return rgba
