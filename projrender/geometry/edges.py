"""The scene's feature edges and its dominant edge directions.

Crease edges are the mesh edges whose two faces meet at more than the crease
angle, plus boundary edges (one face): a box's twelve edges, a cylinder's
rims, never the tessellation edges of a smooth surface. Silhouette edges
depend on the view: the edges between a face turned towards the camera and
one turned away. ``dominant_directions`` clusters crease-edge directions,
weighted by length and sign-free, into the scene's few families of parallel
edges (a box gives its three axes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..maths.tolerances import VANISHING_FAMILY_DEG

#: A family weighing less than this share of the heaviest is not dominant.
MIN_FAMILY_SHARE = 0.02
#: Faces meeting at more than this (degrees) make a crease edge: a box's 90,
#: not a tessellated cylinder's 360 / segments.
CREASE_ANGLE_DEG = 30.0
#: dominant_directions looks at the longest this many edges (its pairwise
#: comparison is quadratic).
MAX_DIRECTION_EDGES = 2000


@dataclass
class EdgeSet:
    """One object's edges: ``vertices`` (v, 3) world; ``edges`` (e, 2) vertex
    indices; ``faces`` (e, 2) the faces on each side (-1: none, a boundary);
    ``crease`` (e,) bool; ``normals`` (f, 3) unit face normals, for silhouettes."""

    vertices: np.ndarray
    edges: np.ndarray
    faces: np.ndarray
    crease: np.ndarray
    normals: np.ndarray


def edge_set(vertices: np.ndarray, faces: np.ndarray, crease_angle: float) -> EdgeSet:
    """The edges of a triangle mesh (vertices (v, 3), faces (f, 3)), each
    with its faces (the second -1 for a boundary, or an edge of more than
    two faces) and whether it is a crease at ``crease_angle`` degrees."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    half = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    owner = np.tile(np.arange(len(f)), 3)
    key = np.sort(half, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, owner = key[order], owner[order]
    first = np.concatenate([[True], np.any(key[1:] != key[:-1], axis=1)])
    starts = np.flatnonzero(first)
    counts = np.diff(np.append(starts, len(key)))
    edges = key[starts]
    side = np.full((len(edges), 2), -1, np.int64)
    side[:, 0] = owner[starts]
    pair = counts == 2  # an edge of more than two faces counts as a boundary, as one of a single face does
    side[pair, 1] = owner[starts[pair] + 1]
    out = EdgeSet(v, edges, side, np.zeros(len(edges), bool), n)
    out.crease = creases(out, crease_angle)
    return out


def creases(edges: EdgeSet, crease_angle: float) -> np.ndarray:
    """(e,) bool: the crease edges at ``crease_angle`` degrees (boundaries included)."""
    out = edges.faces[:, 1] < 0
    two = ~out
    cos_crease = math.cos(math.radians(crease_angle))
    out[two] = np.einsum("ij,ij->i", edges.normals[edges.faces[two, 0]], edges.normals[edges.faces[two, 1]]) < cos_crease
    return out


def silhouette(edges: EdgeSet, eye: np.ndarray | None, back: np.ndarray | None = None) -> np.ndarray:
    """(e,) bool: the edges between a face turned towards the camera and one
    turned away, for a camera at world point ``eye`` (or, parallel, looking
    along ``back``: the direction towards the camera)."""
    two = edges.faces[:, 1] >= 0
    out = np.zeros(len(edges.edges), bool)
    if not two.any():
        return out
    f0, f1 = edges.faces[two, 0], edges.faces[two, 1]
    mid = edges.vertices[edges.edges[two, 0]]
    to_eye = (eye[None, :] - mid) if eye is not None else np.broadcast_to(back, mid.shape)
    s0 = np.einsum("ij,ij->i", edges.normals[f0], to_eye) > 0
    s1 = np.einsum("ij,ij->i", edges.normals[f1], to_eye) > 0
    out[two] = s0 != s1
    return out


def dominant_directions(edge_sets: list[EdgeSet], most: int = 3, axes=()) -> list[np.ndarray]:
    """Up to ``most`` unit directions of the scene's crease edges, heaviest
    first: the length-weighted direction clusters (sign-free, within
    VANISHING_FAMILY_DEG), each at least MIN_FAMILY_SHARE of the first.
    ``axes``: (direction (3,), weight) of lines that are no crease edges (a
    cylinder's or cone's axis, weighted by its two outlines' length)."""
    dirs, weights = [], []
    for axis, weight in axes:
        a = np.asarray(axis, np.float64)
        dirs.append((a / np.linalg.norm(a))[None])
        weights.append(np.array([float(weight)]))
    for es in edge_sets:
        e = es.edges[es.crease]
        d = es.vertices[e[:, 1]] - es.vertices[e[:, 0]]
        length = np.linalg.norm(d, axis=1)
        ok = length > 0
        dirs.append(d[ok] / length[ok, None])
        weights.append(length[ok])
    if not dirs or not sum(len(d) for d in dirs):
        return []
    d, w = np.vstack(dirs), np.concatenate(weights)
    if len(w) > MAX_DIRECTION_EDGES:
        keep = np.argsort(-w, kind="stable")[:MAX_DIRECTION_EDGES]
        d, w = d[keep], w[keep]
    cos_family = math.cos(math.radians(VANISHING_FAMILY_DEG))
    out, first = [], None
    free = np.ones(len(d), bool)
    while len(out) < most and free.any():
        near = np.abs(d[free] @ d[free].T) >= cos_family  # each free direction's neighbours
        score = near @ w[free]
        i = int(np.argmax(score))
        if first is not None and score[i] < MIN_FAMILY_SHARE * first:
            break
        first = first if first is not None else score[i]
        members = np.flatnonzero(free)[near[i]]
        ref = d[np.flatnonzero(free)[i]]
        signed = d[members] * np.sign(d[members] @ ref)[:, None]
        mean = (signed * w[members, None]).sum(axis=0)
        out.append(mean / np.linalg.norm(mean))
        free[members] = False
    return out
