"""What every tracer backend shares: Hits, the Tracer protocol, the rebased
frame and the float64 refinement (docs/design.md, "Precision" and "Tracing").

Every backend takes the same rays in the same rebased frame and returns the
same Hits. Embree works in float32; far from the origin float32 puts rays on
the wrong triangle (at 1e5 units about a third of them), so the scene is
rebased: the vertices are moved, in float64, to a local origin before the
cast to float32, and rays are built in that frame by the camera
(``Camera.pixel_rays(origin=tracer.origin)``). The caller passes the origin
``geometry.frame32`` chooses, at what the cameras see; by default it is the
centre of the scene's bounding box. trimesh's own ``intersects_first`` casts
to float32 first and is therefore not used.

The backends whose calls release the GIL trace the renderer's bands of rows
on a thread pool; each ray's result is independent of the banding, so the
output does not depend on the thread count.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Protocol, Sequence

import numba
import numpy as np

from ..maths.tolerances import GRAZING_TOLERANCE
from ..options import env_threads

class BackendUnavailable(RuntimeError):
    """A backend cannot run on this machine (its library is missing or the
    wrong version); raised by its constructor, with the reason."""


#: Rays per Embree call: small enough to spread over the threads and stay in
#: cache, large enough to amortise the Python call (measured: 64 K is best).
CHUNK_RAYS = 1 << 16
#: Embree's "no hit" id (RTC_INVALID_GEOMETRY_ID as int32).
MISS = -1
#: t passed to Embree for an unbounded ray (float32 max is 3.4e38).
UNBOUNDED_T = 1e38


def default_threads() -> int:
    """Threads for tracing: PROJRENDER_THREADS, else every core."""
    return env_threads() or max(1, os.cpu_count() or 1)


@dataclass
class Hits:
    """Results for n rays (arrays aligned with the rays).

    t : (n,) float32 ray parameter of the nearest hit (inf where missed);
    geom_id : (n,) int32 object index, MISS (-1) where missed;
    prim_id : (n,) int32 triangle index within the object;
    normal : (n, 3) float32 geometric normal, unnormalised, following the winding.
    """

    t: np.ndarray
    geom_id: np.ndarray
    prim_id: np.ndarray
    normal: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        return self.geom_id != MISS


Meshes = Sequence[tuple[np.ndarray, np.ndarray]]


class Tracer(Protocol):
    """What the renderer needs of a ray tracer; every backend provides it.

    A tracer is built once from meshes, a sequence of (vertices (v, 3)
    float64 world, faces (f, 3) int) whose index is the hit's geometry id,
    and works in a rebased frame: rays are given relative to ``origin``.
    """

    origin: np.ndarray  # (3,) float64: world position of the frame's origin
    threads: int  # the thread budget it was given

    @property
    def empty(self) -> bool:
        """No triangle at all (every ray misses)."""

    def cast(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """Nearest hit of each of n rays ((n, 3) each, rebased frame) in [0, t_max], on this thread."""

    def intersect(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """``cast`` for any number of rays, on every thread of the budget."""

    def trace_pixels(self, camera, rows: tuple[int, int], offsets, t_max: float = 1.0) -> tuple[Hits, np.ndarray]:
        """The rays of camera pixels of rows [r0, r1) (Camera.pixel_rays's, bit
        for bit) and their hits, on this thread: (Hits, directions (n, 3) float32)."""

    def map(self, fn, items) -> list:
        """[fn(item) for item in items] on the tracer's threads, in item order."""

    def plane_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(planes (total, 4) float64 of every triangle, first triangle of each mesh (k,) int64)."""

    def refine(self, origins: np.ndarray, directions: np.ndarray, hits: Hits, index: np.ndarray) -> np.ndarray:
        """float64 t of the rays ``index`` against the triangles they hit, (m,)."""

    def close(self) -> None:
        """Release threads and native memory."""


def scene_origin(meshes: Meshes) -> np.ndarray:
    """Centre of the bounding box of every vertex of ``meshes``, (3,) float64 (zeros if none)."""
    verts = [np.asarray(v, dtype=np.float64).reshape(-1, 3) for v, _ in meshes]
    if not sum(len(v) for v in verts):
        return np.zeros(3)
    allv = np.concatenate(verts)
    with np.errstate(over="ignore", invalid="ignore"):
        return 0.5 * (allv.min(axis=0) + allv.max(axis=0))


def triangle_planes(local_meshes: Meshes) -> np.ndarray:
    """Per triangle (n_x, n_y, n_z, n . v0) with n = (v1 - v0) x (v2 - v0),
    unnormalised, for meshes already in the rebased frame; (total, 4) float64."""
    planes = []
    for v, f in local_meshes:
        with np.errstate(over="ignore", invalid="ignore"):  # vertices beyond float range: see EmbreeTracer
            tri = np.asarray(v, np.float64)[np.asarray(f, np.int64)]
            normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            planes.append(np.column_stack([normal, np.einsum("ij,ij->i", normal, tri[:, 0])]))
    return np.concatenate(planes) if planes else np.zeros((0, 4))


def refine_pixels(tracer: Tracer, camera, rows: tuple[int, int], offsets, hits: Hits,
                  index: np.ndarray) -> np.ndarray:
    """float64 t of the hit pixels ``index`` (flat positions within rows
    [r0, r1)) against the triangles they hit: what ``tracer.refine`` gives
    for ``camera.pixel_rays(tracer.origin, offsets, rows, np.float64,
    index)``, with each float64 ray built in the same pass (``affine_ray``)
    instead of by numpy first. Returns (m,) float64."""
    x_n, y_n = camera.sample_grid(rows, offsets, np.float64)
    planes, first_face = tracer.plane_table()
    return _refine_rays(camera.ray_bases(tracer.origin, np.float64), x_n, y_n, planes, first_face,
                        hits.geom_id, hits.prim_id, hits.t, np.asarray(index, np.int64), GRAZING_TOLERANCE)


@numba.njit(inline="always")
def affine_ray(bases, x, y):
    """The ray through ndc (x, y): o = (c0 + x a_x) + y a_y, d = (dc + x da_x)
    + y da_y, in the dtype of ``bases`` ((6, 3), Camera.ray_bases) and the
    order numpy evaluates Camera.rays_ndc. Returns (o0, o1, o2, d0, d1, d2).
    Inlined into packets.py's cached kernels: numba checks only a kernel's
    own file, so after editing this clear projrender/__pycache__."""
    return (bases[0, 0] + x * bases[1, 0] + y * bases[2, 0],
            bases[0, 1] + x * bases[1, 1] + y * bases[2, 1],
            bases[0, 2] + x * bases[1, 2] + y * bases[2, 2],
            bases[3, 0] + x * bases[4, 0] + y * bases[5, 0],
            bases[3, 1] + x * bases[4, 1] + y * bases[5, 1],
            bases[3, 2] + x * bases[4, 2] + y * bases[5, 2])


@numba.njit(inline="always")
def _plane_t(planes, f, o0, o1, o2, d0, d1, d2, t, grazing):
    """The float64 refinement of one ray: t = (n . v0 - n . o) / (n . d)
    against triangle f's plane (planes (total, 4), triangle_planes); where
    the ray grazes it (|cos| below ``grazing``) the tracer's t is kept."""
    p0, p1, p2 = planes[f, 0], planes[f, 1], planes[f, 2]
    nd = p0 * d0 + p1 * d1 + p2 * d2
    no = p0 * o0 + p1 * o1 + p2 * o2
    scale = np.sqrt((p0 * p0 + p1 * p1 + p2 * p2) * (d0 * d0 + d1 * d1 + d2 * d2))
    return (planes[f, 3] - no) / nd if abs(nd) > grazing * scale else np.float64(t)


@numba.njit(nogil=True, cache=True)
def _refine_given(planes, faces, origins, directions, t, grazing):
    """``_plane_t`` for m given rays ((m, 3) float64 each) against the planes
    ``faces`` (m,), with the tracer's t (m,). Returns (m,) float64."""
    out = np.empty(faces.shape[0])
    for i in range(faces.shape[0]):
        out[i] = _plane_t(planes, faces[i], origins[i, 0], origins[i, 1], origins[i, 2],
                          directions[i, 0], directions[i, 1], directions[i, 2], t[i], grazing)
    return out


@numba.njit(nogil=True, cache=True)
def _refine_rays(bases, x_n, y_n, planes, first_face, geom, prim, t, index, grazing):
    """``_plane_t`` for the rays of pixels ``index`` of an (h, w) block,
    each built by ``affine_ray`` (bases (6, 3) float64, x_n, y_n (h, w)
    float64: Camera.pixel_rays's float64 rays, bit for bit) and intersected
    with plane planes[first_face[geom] + prim]. Returns (m,) float64."""
    w = x_n.shape[1]
    out = np.empty(index.shape[0])
    for i in range(index.shape[0]):
        k = index[i]
        o0, o1, o2, d0, d1, d2 = affine_ray(bases, x_n[k // w, k % w], y_n[k // w, k % w])
        out[i] = _plane_t(planes, first_face[geom[k]] + prim[k], o0, o1, o2, d0, d1, d2, t[k], grazing)
    return out


class RebasedTracer:
    """What every backend shares: the rebased frame, the float64 planes of
    every triangle (for refinement), the camera's rays, and a thread pool of
    the budget's size for the backends whose calls release the GIL
    (``pooled``; the reference parallelises inside its kernel instead).

    meshes : sequence of (vertices (v, 3) float64 world, faces (f, 3) int);
    ``local_meshes`` holds them rebased to ``origin`` (float64 vertices,
    int32 faces) for the subclass to hand to its library.
    """

    pooled = True

    def __init__(self, meshes: Meshes, threads: int | None = None, origin=None):
        self.threads = threads or default_threads()
        self.origin = scene_origin(meshes) if origin is None else np.asarray(origin, dtype=np.float64)
        self.local_meshes = []
        for v, f in meshes:
            # beyond float32's range (1e300 units away) vertices become inf and
            # Embree skips their triangles; geometry.frame32 warns if a camera sees them
            with np.errstate(over="ignore", invalid="ignore"):
                rebased = np.asarray(v, np.float64) - self.origin
            self.local_meshes.append((rebased, np.ascontiguousarray(f, dtype=np.int32)))
        self._planes = triangle_planes(self.local_meshes)  # float64 rebased, for refinement
        self._first_face = np.cumsum([0] + [len(f) for _, f in meshes])[:-1]
        self._pool = ThreadPoolExecutor(self.threads) if self.pooled and self.threads > 1 else None

    @property
    def empty(self) -> bool:
        return len(self._planes) == 0

    def close(self):
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    @staticmethod
    def misses(n: int) -> Hits:
        """Hits of n rays that hit nothing."""
        return Hits(np.full(n, np.inf, np.float32), np.full(n, MISS, np.int32),
                    np.full(n, MISS, np.int32), np.zeros((n, 3), np.float32))

    def trace_pixels(self, camera, rows: tuple[int, int], offsets, t_max: float = 1.0):
        """The rays of the pixels of rows [r0, r1) (Camera.pixel_rays, in the
        rebased frame) and their nearest hits; offsets : None for pixel centres
        or (H, W, 2) jitter. Returns (Hits, directions (n, 3) float32)."""
        origins, directions = camera.pixel_rays(self.origin, offsets, rows)
        return self.cast(origins, directions, t_max), directions

    def intersect(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """``cast`` for any number of rays, in CHUNK_RAYS chunks over the thread pool.

        origins, directions : (n, 3) float32 in the rebased frame. Returns Hits.
        """
        n = len(origins)
        parts = self.map(lambda s: self.cast(origins[s:s + CHUNK_RAYS], directions[s:s + CHUNK_RAYS], t_max),
                         range(0, max(n, 1), CHUNK_RAYS))
        return Hits(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("t", "geom_id", "prim_id", "normal")))

    def map(self, fn, items) -> list:
        """[fn(item) for item in items] on the tracer's threads, results in
        item order whatever the scheduling; errors are re-raised here."""
        items = list(items)
        if self._pool is None or len(items) <= 1:
            return [fn(item) for item in items]
        return list(self._pool.map(fn, items))

    def plane_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Every triangle's plane (n, n . v0) in the rebased frame, (total, 4)
        float64 with n = (v1 - v0) x (v2 - v0) unnormalised, and the index of
        each mesh's first triangle in it, (k,) int64."""
        return self._planes, self._first_face

    def refine(self, origins: np.ndarray, directions: np.ndarray, hits: Hits, index: np.ndarray) -> np.ndarray:
        """float64 t of rays ``index`` against the triangle the tracer reported.

        origins, directions : (m, 3) float64 rays (rebased frame) for the hits
        in ``index`` (int array into ``hits``). Embree has already found the
        triangle, so only its plane is needed (``_plane_t``), with the
        planes precomputed in float64 when the scene was built. Exact to
        float64 where Embree's float32 t is good to about 1e-7 relative.
        Returns (m,) float64.
        """
        index = np.asarray(index, np.int64)
        faces = self._first_face[hits.geom_id[index]] + hits.prim_id[index]
        return _refine_given(self._planes, faces.astype(np.int64), np.ascontiguousarray(origins, np.float64),
                             np.ascontiguousarray(directions, np.float64), hits.t[index], GRAZING_TOLERANCE)


# Offsetting a spawned ray's origin off the surface (Waechter and Binder, "A
# Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing Gems,
# ch. 6): move the float32 hit point along the normal by a number of ULPs
# (integer steps of the float's bit pattern), and by a fixed amount near 0
# where ULPs are tiny. Constants from the chapter.
_ORIGIN = 1.0 / 32.0
_FLOAT_SCALE = 1.0 / 65536.0
_INT_SCALE = 256.0


def spawn_origins(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Origins for rays leaving surfaces at ``points`` on the side of
    ``normals`` (both (n, 3), in the rebased frame): far enough that the new
    ray cannot hit its own triangle again, close enough to miss nothing.
    Returns (n, 3) float32."""
    p = np.ascontiguousarray(points, dtype=np.float32)
    n = np.asarray(normals, dtype=np.float32)
    of_i = (_INT_SCALE * n).astype(np.int32)
    bits = p.view(np.int32)
    p_i = np.where(p < 0, bits - of_i, bits + of_i).view(np.float32)  # ULP steps, away from the surface
    return np.where(np.abs(p) < _ORIGIN, p + np.float32(_FLOAT_SCALE) * n, p_i).astype(np.float32)
