"""Bad geometry never crashes a render: what cannot be rendered is dropped and
counted, in a message per object (docs/design.md, S14)."""

from __future__ import annotations

import numpy as np

from ..maths.tolerances import DEGENERATE_AREA_TOLERANCE


def clean_triangles(vertices: np.ndarray, faces: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Drop what cannot be rendered, and say how much (docs/design.md, "Where methods fail").

    vertices : (v, 3) float64; faces : (f, 3) int. Drops faces with indices
    out of range, faces touching non-finite vertices and zero-area faces;
    reports non-manifold edges (kept: they render). Returns (vertices, faces,
    messages).
    """
    messages = []
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces).reshape(-1, 3)
    total = len(faces)
    if total == 0 or len(vertices) == 0:
        return vertices[:0], np.zeros((0, 3), np.int64), [f"{label}: empty mesh (no faces); nothing to render"]
    faces = faces.astype(np.int64)

    def drop(keep, why):
        nonlocal faces
        n = int((~keep).sum())
        if n:
            messages.append(f"{label}: dropped {n} of {total} faces ({why})")
            faces = faces[keep]

    drop(((faces >= 0) & (faces < len(vertices))).all(axis=1), "vertex index out of range")
    finite = np.isfinite(vertices).all(axis=1)
    drop(finite[faces].all(axis=1), "non-finite vertex")
    if len(faces):
        tri = vertices[faces]
        lo, hi = tri.reshape(-1, 3).min(0), tri.reshape(-1, 3).max(0)
        half = hi / 2.0 - lo / 2.0  # halves first: no overflow at 1e308
        unit = float(half.max()) or 1.0
        tri = (tri / 2.0 - lo / 2.0) / unit  # in [0, 2]: no under- or overflow at any size
        diag2 = float(np.sum((half / unit) ** 2))
        area2 = np.sum(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) ** 2, axis=1)
        drop(area2 > (2.0 * DEGENERATE_AREA_TOLERANCE * diag2) ** 2, "zero area")
    if not len(faces):
        messages.append(f"{label}: no renderable faces left; skipped")
        return vertices[:0], faces, messages
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges[:, 0] * len(vertices) + edges[:, 1], return_counts=True)  # one key per edge
    shared = int((counts > 2).sum())
    if shared:
        messages.append(f"{label}: non-manifold ({shared} edges shared by more than two faces); rendered as is")
    used, faces = np.unique(faces, return_inverse=True)  # drop unreferenced (maybe non-finite) vertices
    return vertices[used], faces.reshape(-1, 3), messages
