"""The ``embree`` backend: Embree's one-ray API through embreex, and the
fallback when the packets backend's library cannot be loaded.

The scene is created with the robust flag set explicitly, so rays through
shared edges and vertices of a closed mesh do not leak (docs/design.md, S05).
"""

from __future__ import annotations

import numpy as np
from embreex import mesh_construction, rtcore_scene

from .base import MISS, UNBOUNDED_T, Hits, Meshes, RebasedTracer


class EmbreeTracer(RebasedTracer):
    """The Tracer protocol on one Embree scene through embreex (Embree's
    one-ray API), built once per sweep.

    meshes : sequence of (vertices (v, 3) float64 world, faces (f, 3) int);
    the geometry id of a hit is the index in this sequence. origin : the
    rebased frame's origin (default the bounding-box centre; zeros gives raw
    world coordinates, to show why we rebase).
    """

    def __init__(self, meshes: Meshes, threads: int | None = None, robust: bool = True, origin=None):
        super().__init__(meshes, threads, origin)
        self.robust = robust
        self._scene = rtcore_scene.EmbreeScene(robust=robust)  # robust: no leaks at shared edges
        for rebased, faces in self.local_meshes:
            with np.errstate(over="ignore", invalid="ignore"):
                mesh_construction.TriangleMesh(self._scene, np.ascontiguousarray(rebased, dtype=np.float32), faces)

    def __getstate__(self):
        raise TypeError("an EmbreeTracer holds an Embree scene; build one per process")

    def cast(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """Nearest hit of each ray in (0, t_max], in one Embree call on this thread.

        origins, directions : (n, 3) float32 in the rebased frame, n of the
        order of CHUNK_RAYS. Returns Hits (normal zero where missed).
        """
        n = len(origins)
        if self.empty or n == 0:
            return self.misses(n)
        r = self._scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                            np.ascontiguousarray(directions, dtype=np.float32),
                            dists=float(min(t_max, UNBOUNDED_T)), output=1)
        geom = r["geomID"]
        hit = geom != MISS
        return Hits(np.where(hit, r["tfar"], np.float32(np.inf)), geom, np.where(hit, r["primID"], MISS),
                    np.where(hit[:, None], r["Ng"], np.float32(0.0)))
