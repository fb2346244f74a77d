"""Tessellation primitives, numpy only: chords around a circle to a tolerance,
and surfaces of revolution of a 2-D profile about the object's +y axis.

The analytic shapes (one module each in this package) build their meshes
from these; the tessellation rule that chooses the tolerance is
``geometry.scene``'s. A mesh is a ``Mesh``: (vertices (v, 3) float64,
faces (f, 3) int64), outward winding.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from contextvars import ContextVar
from typing import NamedTuple

import numpy as np

#: Fewest segments around any curve (keeps far-away shapes recognisable).
MIN_SEGMENTS = 8
#: Most segments around any curve (a camera grazing a surface would ask for
#: millions of triangles; 1024 keeps a sphere near 1M triangles).
MAX_SEGMENTS = 1024


def segments_for(radius: float, tolerance: float, forced: int | None = None) -> int:
    """Chords around a circle of ``radius`` keeping the sagitta <= ``tolerance``
    (or ``forced`` chords, for studies of the rule itself). Any positive radius
    and tolerance give a count in [MIN_SEGMENTS, MAX_SEGMENTS]."""
    if forced is not None:
        return int(forced)
    ratio = tolerance / radius if radius > 0 else math.inf
    if not ratio < 1.0:  # also inf and nan: the coarsest polygon is within tolerance
        return MIN_SEGMENTS
    half_angle = math.acos(1.0 - ratio)
    if half_angle <= 0.0:  # ratio below float64's resolution of 1 - ratio: as fine as allowed
        return MAX_SEGMENTS
    n = math.ceil(math.pi / half_angle)
    return int(min(max(n, MIN_SEGMENTS), MAX_SEGMENTS))


class Mesh(NamedTuple):
    """A triangle mesh in object space: vertices (v, 3) float64, faces (f, 3) int64."""

    vertices: np.ndarray
    faces: np.ndarray


#: Revolved about +z, the object's axis is +y: (x, y, z) -> (x, z, -y).
Y_AXIS_FROM_Z_AXIS = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]])


_TALLY: ContextVar[list | None] = ContextVar("projrender_triangle_tally", default=None)
#: What revolve returns while counting: no vertex, no face.
EMPTY = Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64))


@contextmanager
def counting():
    """Within the block, ``revolve`` builds nothing: it adds the triangles it
    would make to the yielded tally (a one-item list) and returns EMPTY, so
    that a shape's tessellation is counted before it is built (limits.triangles)."""
    tally = [0]
    token = _TALLY.set(tally)
    try:
        yield tally
    finally:
        _TALLY.reset(token)


def revolve(profile: np.ndarray, sections: int) -> Mesh:
    """Revolve an (r, h) polyline (m, 2) about the object's +y axis into
    ``sections`` slices, outward normals.

    Points with r == 0 lie on the axis and become one vertex; a profile whose
    last point repeats the first is closed (a torus). No tolerance is involved,
    so the mesh is the same at every size (trimesh's revolve drops triangles
    below an absolute area, which loses whole millimetre-sized spheres).
    Inside ``counting()`` it only counts them.
    """
    profile = np.asarray(profile, dtype=np.float64)
    closed = len(profile) > 2 and np.array_equal(profile[0], profile[-1])
    if closed:
        profile = profile[:-1]
    tally = _TALLY.get()
    if tally is not None:
        tally[0] += revolved_triangles(profile[:, 0] == 0.0, closed, sections)
        return EMPTY
    theta = np.linspace(0.0, 2.0 * math.pi, sections + 1)[:-1]
    ring = np.column_stack([np.cos(theta), np.sin(theta)])  # (sections, 2)
    index = np.empty((len(profile), sections), np.int64)  # vertex of profile point i at angle k
    vertices = []
    for i, (r, h) in enumerate(profile):
        start = sum(len(v) for v in vertices)
        if r == 0.0:
            vertices.append(np.array([[0.0, 0.0, h]]))
            index[i] = start
        else:
            vertices.append(np.column_stack([ring * r, np.full(sections, h)]))
            index[i] = start + np.arange(sections)
    pairs = [(i, i + 1) for i in range(len(profile) - 1)] + ([(len(profile) - 1, 0)] if closed else [])
    k0, k1 = np.arange(sections), (np.arange(sections) + 1) % sections
    faces = []
    for a, b in pairs:  # the quad (a, k0) (a, k1) (b, k1) (b, k0), cut along (a, k1)-(b, k0)
        faces.append(np.column_stack([index[a, k0], index[b, k0], index[a, k1]]))
        faces.append(np.column_stack([index[a, k1], index[b, k0], index[b, k1]]))
    faces = np.concatenate(faces)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
    vertices = np.concatenate(vertices)
    size = np.abs(vertices).max()
    tri = vertices[faces] / (size if size > 0 else 1.0)  # unit size: no overflow at 1e300
    if np.einsum("ij,ij->", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) < 0:  # 6 x signed volume
        faces = faces[:, ::-1]
    # revolved about +z; the object's axis is +y: (x, y, z) -> (x, z, -y), as a
    # homogeneous product (the float64 operations trimesh's apply_transform uses)
    stack = np.column_stack((vertices, np.ones(len(vertices))))
    turned = np.ascontiguousarray(np.dot(Y_AXIS_FROM_Z_AXIS, stack.T).T[:, :3])
    return Mesh(turned, faces.astype(np.int64))


def revolved_triangles(on_axis: np.ndarray, closed: bool, sections: int) -> int:
    """Triangles ``revolve`` makes of a profile whose points are on the axis
    where ``on_axis`` (m,) holds: a quad strip between two points off the
    axis is 2 per section, a fan to a point on it 1, two on it none."""
    ends = np.column_stack([on_axis, np.roll(on_axis, -1)])[: len(on_axis) - (0 if closed else 1)]
    per_section = np.where(ends.all(axis=1), 0, np.where(ends.any(axis=1), 1, 2))
    return int(per_section.sum()) * int(sections)


def arc(cx: float, cy: float, radius: float, a0: float, a1: float, n: int) -> np.ndarray:
    """n chords of the circle (cx, cy, radius) from angle a0 to a1 (radians): (n + 1, 2) points."""
    a = np.linspace(a0, a1, n + 1)
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])
