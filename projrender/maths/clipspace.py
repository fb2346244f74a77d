"""The scene as P(O) maps it: the canonical view volume (report eq. 2).

Method: every triangle of the scene is mapped to clip space by
clip_from_world, clipped there against the six planes -w <= x, y, z <= w of
the view volume (so nothing behind the eye is ever divided), and its three
vertices are divided by w. A projective map sends straight lines to straight
lines, so the divided triangle is exactly the image of the world triangle:
tracing the warped mesh is exact (as exact as the tessellation of the world
mesh). The warped mesh is traced by its own observer camera.

Display space: ndc is left-handed (z_n grows away from the camera), so the
panel shows (x_n, y_n, -z_n), right-handed like eye space: the primary camera
looks down -z, the near face is z = +1, the far face z = -1.

``divide`` t in [0, 1] shows xyz_c / w_c^t: clip coordinates (t = 0, before
the divide, where the view volume is still a frustum in x_c, y_c), ndc (t = 1),
or the divide in between, which a sweep can animate. For 0 < t < 1 the map is
not projective, so vertices are mapped exactly and the triangles between them
are straight: an approximation that is exact at both ends.
"""

from __future__ import annotations

import numpy as np

#: The six planes of the view volume in clip space, as (a, b, c, d): a point
#: (x, y, z, w) is inside when a x + b y + c z + d w >= 0.
CLIP_PLANES = np.array([[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]],
                       dtype=np.float64)


def clip_triangles(tri: np.ndarray) -> np.ndarray:
    """Clip homogeneous triangles against the view volume, keeping their winding.

    tri : (n, 3, 4) clip coordinates. Returns (m, 3, 4): triangles with one
    vertex outside a plane become one triangle, with two outside become two.
    """
    for plane in CLIP_PLANES:
        if not len(tri):
            break
        d = tri @ plane  # (n, 3)
        inside = d >= 0
        count = inside.sum(axis=1)
        keep = tri[count == 3]
        parts = [keep]
        for k, pick in ((1, inside), (2, ~inside)):
            sel = count == k
            if not sel.any():
                continue
            t, dd = tri[sel], d[sel]
            first = np.argmax(pick[sel], axis=1)  # the lone vertex (inside for k = 1, outside for 2)
            order = (first[:, None] + np.arange(3)) % 3
            t = np.take_along_axis(t, order[..., None], axis=1)
            dd = np.take_along_axis(dd, order, axis=1)
            v0, v1, v2 = t[:, 0], t[:, 1], t[:, 2]

            def cut(a, b, da, db):
                return a + (da / (da - db))[:, None] * (b - a)

            if k == 1:  # v0 inside: one smaller triangle
                parts.append(np.stack([v0, cut(v0, v1, dd[:, 0], dd[:, 1]), cut(v0, v2, dd[:, 0], dd[:, 2])], 1))
            else:  # v0 outside: the quad v1 v2 a b, as two triangles
                a = cut(v2, v0, dd[:, 2], dd[:, 0])
                b = cut(v0, v1, dd[:, 0], dd[:, 1])
                parts.append(np.stack([v1, v2, a], 1))
                parts.append(np.stack([v1, a, b], 1))
        tri = np.concatenate(parts) if parts else tri[:0]
    return tri


def display_from_clip(clip: np.ndarray, divide: float = 1.0) -> np.ndarray:
    """Clip coordinates (..., 4) to display space (..., 3): (x, y, -z) / w^divide."""
    clip = np.asarray(clip, np.float64)
    w = clip[..., 3:4]
    scale = 1.0 / w if divide == 1.0 else (1.0 if divide == 0.0 else np.abs(w) ** -divide)
    out = clip[..., :3] * scale
    out[..., 2] = -out[..., 2]
    return out


def display_from_world(points: np.ndarray, clip_from_world: np.ndarray, divide: float = 1.0) -> np.ndarray:
    """World points (n, 3) to display space (n, 3); NaN where w <= 0 (behind the eye)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    clip = p @ clip_from_world[:, :3].T + clip_from_world[:, 3]
    out = display_from_clip(clip, divide)
    out[~(clip[:, 3] > 0)] = np.nan
    return out


def warp_meshes(meshes, clip_from_world: np.ndarray, divide: float = 1.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each mesh (vertices (v, 3) world, faces (f, 3)) clipped to the view
    volume and mapped to display space, as a triangle soup (vertices (3m, 3),
    faces (m, 3)); a mesh entirely outside comes back empty (so geometry ids
    still match)."""
    out = []
    for vertices, faces in meshes:
        v = np.asarray(vertices, np.float64)
        clip = v @ clip_from_world[:, :3].T + clip_from_world[:, 3]
        tri = clip_triangles(clip[np.asarray(faces)])
        soup = display_from_clip(tri.reshape(-1, 4), divide)
        out.append((soup, np.arange(len(soup)).reshape(-1, 3)))
    return out
