"""The benchmarks' baseline: a minimal render loop a user could write with embreex alone.

Imports numpy and embreex only (``bench_process`` runs it as a process of
its own, whose start-up is part of what it measures); ``bench_spine`` runs
it beside projrender in one process, over the same rays.
"""

from __future__ import annotations

import numpy as np
from embreex import mesh_construction, rtcore_scene

#: Rays per embreex call, split over the threads.
CHUNK = 1 << 16
#: The baseline's background (linear), about the main job's.
BACKGROUND = np.array([0.005, 0.006, 0.008], np.float32)


def embree_scene(meshes) -> rtcore_scene.EmbreeScene:
    """A robust Embree scene of (vertices (v, 3) float32, faces (f, 3) int32) meshes."""
    scene = rtcore_scene.EmbreeScene(robust=True)
    for vertices, faces in meshes:
        mesh_construction.TriangleMesh(scene, vertices, faces)
    return scene


def shade(scene, pool, o: np.ndarray, d: np.ndarray, colors: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Trace rays o, d ((n, 3) float32) in CHUNK-ray calls on ``pool``'s
    threads; Lambert with a headlight, ambient 0.2, over BACKGROUND; a plain
    8-bit quantisation (no transfer curve: minimal). Returns (h, w, 3) uint8
    for ``size`` (w, h)."""
    n = len(o)
    geom = np.empty(n, np.int32)
    ng = np.empty((n, 3), np.float32)

    def run(s):
        r = scene.run(o[s:s + CHUNK], d[s:s + CHUNK], dists=1.0, output=1)
        geom[s:s + CHUNK] = r["geomID"]
        ng[s:s + CHUNK] = r["Ng"]

    list(pool.map(run, range(0, n, CHUNK)))
    hit = geom >= 0
    nn = ng[hit] / np.linalg.norm(ng[hit], axis=1)[:, None]
    dd = d[hit] / np.linalg.norm(d[hit], axis=1)[:, None]
    lam = np.abs(np.einsum("ij,ij->i", nn, dd))
    rgb = np.tile(BACKGROUND, (n, 1))
    rgb[hit] = colors[geom[hit]] * (0.2 + 0.8 * lam)[:, None]
    w, h = size
    return (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8).reshape(h, w, 3)
