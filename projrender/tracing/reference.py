"""The reference tracer: float64 ray-triangle intersection over a BVH, in numba.

Slow next to Embree and exact to float64: what the accuracy claims of the
bench and the stability suite are measured against, and a second backend of
the Tracer protocol (``trace: {backend: reference}``) that renders any
config at test sizes.

Method. Triangles (rebased like Embree's, but kept in float64) go into a
bounding volume hierarchy built by median splits of their centroids along the
widest axis (leaves of at most LEAF_TRIANGLES). A ray visits the boxes it
crosses (slab test, float64), nearest child first, and each triangle in a
leaf is tested with the Moeller-Trumbore algorithm in float64, edges
inclusive, so a ray through a shared edge or vertex of a closed mesh always
hits one of its triangles. Among equal distances the lowest triangle index
wins, so the result does not depend on the traversal order or the thread
count.
"""

from __future__ import annotations

from typing import Sequence

import numba
import numpy as np

from ..maths.tolerances import BOX_TOLERANCE, EDGE_TOLERANCE
from .base import MISS, Hits, RebasedTracer

#: Triangles per BVH leaf: few enough that a leaf costs little more than a
#: box test, enough to keep the tree shallow.
LEAF_TRIANGLES = 4
#: Depth of the traversal stack: a median-split tree over m triangles is
#: ceil(log2(m / LEAF_TRIANGLES)) deep; 64 covers any array that fits in memory.
STACK_DEPTH = 64


@numba.njit(cache=True)
def _build(centroids, lo_tri, hi_tri, leaf):
    """Median-split BVH over m triangles. Returns (node_lo (k, 3), node_hi
    (k, 3), left (k,), right (k,), start (k,), count (k,), order (m,)):
    inner nodes have count 0, leaves cover order[start:start + count]."""
    m = centroids.shape[0]
    cap = max(1, 2 * m)
    node_lo = np.empty((cap, 3))
    node_hi = np.empty((cap, 3))
    left = np.full(cap, -1, np.int64)
    right = np.full(cap, -1, np.int64)
    start = np.zeros(cap, np.int64)
    count = np.zeros(cap, np.int64)
    order = np.arange(m)
    stack = np.empty((cap, 3), np.int64)  # (node, first, end)
    top = 0
    stack[0, 0], stack[0, 1], stack[0, 2] = 0, 0, m
    nodes = 1
    while top >= 0:
        node, first, end = stack[top, 0], stack[top, 1], stack[top, 2]
        top -= 1
        for a in range(3):
            node_lo[node, a] = np.inf
            node_hi[node, a] = -np.inf
        c_lo = np.full(3, np.inf)
        c_hi = np.full(3, -np.inf)
        for i in range(first, end):
            t = order[i]
            for a in range(3):
                node_lo[node, a] = min(node_lo[node, a], lo_tri[t, a])
                node_hi[node, a] = max(node_hi[node, a], hi_tri[t, a])
                c_lo[a] = min(c_lo[a], centroids[t, a])
                c_hi[a] = max(c_hi[a], centroids[t, a])
        axis = 0
        for a in range(1, 3):
            if c_hi[a] - c_lo[a] > c_hi[axis] - c_lo[axis]:
                axis = a
        if end - first <= leaf or not c_hi[axis] > c_lo[axis]:
            start[node], count[node] = first, end - first
            continue
        keys = np.empty(end - first)
        for i in range(first, end):
            keys[i - first] = centroids[order[i], axis]
        part = order[first:end][np.argsort(keys, kind="mergesort")]  # stable: the same tree every time
        order[first:end] = part
        mid = (first + end) // 2
        left[node], right[node] = nodes, nodes + 1
        top += 1
        stack[top, 0], stack[top, 1], stack[top, 2] = nodes, first, mid
        top += 1
        stack[top, 0], stack[top, 1], stack[top, 2] = nodes + 1, mid, end
        nodes += 2
    return node_lo[:nodes], node_hi[:nodes], left[:nodes], right[:nodes], start[:nodes], count[:nodes], order


@numba.njit(cache=True, inline="always")
def _box_entry(o, inv_d, d, lo, hi, t_max):
    """Distance at which the ray enters box [lo, hi] within [0, t_max], or inf."""
    t0, t1 = 0.0, t_max
    for a in range(3):
        if d[a] == 0.0:
            if o[a] < lo[a] or o[a] > hi[a]:
                return np.inf
            continue
        near = (lo[a] - o[a]) * inv_d[a]
        far = (hi[a] - o[a]) * inv_d[a]
        if near > far:
            near, far = far, near
        t0 = max(t0, near)
        t1 = min(t1, far)
        if t0 > t1:
            return np.inf
    return t0


@numba.njit(cache=True, parallel=True)
def _trace(origins, directions, t_max, edge, tri, node_lo, node_hi, left, right, start, count, order):
    """Nearest hit of every ray: (t (n,) float64, inf where missed; triangle (n,) int64, -1).
    edge : the barycentric slack (EDGE_TOLERANCE, passed in: a cached kernel
    would keep an imported constant's old value)."""
    n = origins.shape[0]
    t_out = np.full(n, np.inf)
    tri_out = np.full(n, -1, np.int64)
    for i in numba.prange(n):
        o = origins[i]
        d = directions[i]
        inv_d = np.empty(3)
        for a in range(3):
            inv_d[a] = 1.0 / d[a] if d[a] != 0.0 else 0.0
        best_t, best = t_max, -1
        stack = np.empty(STACK_DEPTH, np.int64)
        entry = np.empty(STACK_DEPTH)  # where the ray enters each stacked box (finite: it does)
        top = 0
        stack[0], entry[0] = 0, _box_entry(o, inv_d, d, node_lo[0], node_hi[0], best_t)
        if entry[0] == np.inf:
            top = -1
        while top >= 0:
            node, enters = stack[top], entry[top]
            top -= 1
            if enters > best_t:  # a nearer hit was found since it was stacked
                continue
            if count[node] == 0:
                a_t = _box_entry(o, inv_d, d, node_lo[left[node]], node_hi[left[node]], best_t)
                b_t = _box_entry(o, inv_d, d, node_lo[right[node]], node_hi[right[node]], best_t)
                if a_t <= b_t:
                    first, second, t_first, t_second = left[node], right[node], a_t, b_t
                else:
                    first, second, t_first, t_second = right[node], left[node], b_t, a_t
                if t_second != np.inf:  # boxes the ray misses are not stacked
                    top += 1
                    stack[top], entry[top] = second, t_second  # the nearer child is popped first
                if t_first != np.inf:
                    top += 1
                    stack[top], entry[top] = first, t_first
                continue
            for j in range(start[node], start[node] + count[node]):
                k = order[j]
                v0, v1, v2 = tri[k, 0], tri[k, 1], tri[k, 2]
                e1x, e1y, e1z = v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]
                e2x, e2y, e2z = v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]
                px, py, pz = d[1] * e2z - d[2] * e2y, d[2] * e2x - d[0] * e2z, d[0] * e2y - d[1] * e2x
                det = e1x * px + e1y * py + e1z * pz
                if det == 0.0:
                    continue  # the ray lies in the triangle's plane
                inv = 1.0 / det
                sx, sy, sz = o[0] - v0[0], o[1] - v0[1], o[2] - v0[2]
                u = (sx * px + sy * py + sz * pz) * inv
                if u < -edge or u > 1.0 + edge:
                    continue
                qx, qy, qz = sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x
                v = (d[0] * qx + d[1] * qy + d[2] * qz) * inv
                if v < -edge or u + v > 1.0 + edge:
                    continue
                t = (e2x * qx + e2y * qy + e2z * qz) * inv
                if t >= 0.0 and (t < best_t or (t == best_t and (best < 0 or k < best))):
                    best_t, best = t, k
        if best >= 0:
            t_out[i], tri_out[i] = best_t, best
    return t_out, tri_out


class ReferenceTracer(RebasedTracer):
    """The Tracer protocol in float64 (see the module docstring).

    meshes : sequence of (vertices (v, 3) float64 world, faces (f, 3) int);
    the geometry id of a hit is the index in this sequence. origin : the
    frame the rays are given in (like Embree's rebased frame, so the
    backends take the same rays); default the bounding-box centre. No thread
    pool: the kernel spreads each cast over numba's threads.
    """

    pooled = False

    def __init__(self, meshes: Sequence[tuple[np.ndarray, np.ndarray]], threads: int | None = None,
                 origin=None):
        super().__init__(meshes, threads, origin)
        tris = [rebased[faces] for rebased, faces in self.local_meshes if len(faces)]
        self._tri = np.ascontiguousarray(np.concatenate(tris)) if tris else np.zeros((0, 3, 3))
        if len(self._tri):
            pad = BOX_TOLERANCE * (float(np.abs(self._tri).max()) + 1.0)
            self._bvh = _build(self._tri.mean(axis=1), self._tri.min(axis=1) - pad, self._tri.max(axis=1) + pad,
                               LEAF_TRIANGLES)

    def cast(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """Nearest hit of each ray in [0, t_max]. origins, directions : (n, 3)
        in the rebased frame (any float type; computed in float64). Returns
        Hits with t in float64 (exact for the rays as given)."""
        n = len(origins)
        if self.empty or n == 0:
            return Hits(np.full(n, np.inf), np.full(n, MISS, np.int32), np.full(n, MISS, np.int32),
                        np.zeros((n, 3), np.float32))
        t, k = _trace(np.ascontiguousarray(origins, np.float64), np.ascontiguousarray(directions, np.float64),
                      float(t_max), EDGE_TOLERANCE, self._tri, *self._bvh)
        hit = k >= 0
        geom = np.where(hit, np.searchsorted(self._first_face, k, side="right") - 1, MISS).astype(np.int32)
        prim = np.where(hit, k - self._first_face[np.maximum(geom, 0)], MISS).astype(np.int32)
        normal = np.zeros((n, 3), np.float32)
        normal[hit] = self._planes[k[hit], :3]
        return Hits(t, geom, prim, normal)
