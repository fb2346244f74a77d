"""Hits -> colour and coverage (linear light, deterministic).

Flat object colour times (ambient + (1 - ambient) * Lambert) with a headlight:
the light travels along each ray, so the Lambert term is cos(theta) =
-n . d / |d| for the unit normal n turned to face the ray (so inverted meshes
still shade).
"""

from __future__ import annotations

import numpy as np

from .trace import Hits

#: Default share of the object colour that does not depend on the light.
DEFAULT_AMBIENT = 0.2


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (n, 3) arrays, by columns (faster than einsum here)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def facing_normals(normal: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Unit normals turned to face the incoming ray (n . d <= 0).

    normal : (n, 3) geometric normals, unnormalised, following the winding
    (Embree's Ng; zero for misses); directions : (n, 3). An inverted mesh
    would shade black without the turn. Returns (n, 3) float32, zero where
    the normal is zero.
    """
    length = np.sqrt(_dot(normal, normal))
    flip = np.where(_dot(normal, directions) > 0, np.float32(-1.0), np.float32(1.0))
    scale = np.where(length > 0, flip / np.where(length > 0, length, 1), np.float32(0.0))
    return (normal * scale[:, None]).astype(np.float32, copy=False)


def lambert(normal: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Headlight cosine -n . d / |d| for the facing unit normal; (n,) float32, 0 for n = 0."""
    facing = facing_normals(normal, directions)
    dd = _dot(directions, directions)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = -_dot(facing, directions) / np.sqrt(dd)
    return np.where(dd > 0, cos, np.float32(0.0)).astype(np.float32, copy=False)


def shade(hits: Hits, directions: np.ndarray, colors: np.ndarray,
          ambient: float = DEFAULT_AMBIENT) -> tuple[np.ndarray, np.ndarray]:
    """Premultiplied linear colour and coverage of each ray.

    directions : (n, 3) float32 rays; colors : (k, 3) float32 linear RGB per
    geometry id. Returns (rgb (n, 3) float32, zero where missed; coverage (n,)
    float32 in {0, 1}).
    """
    mask = hits.mask
    if not len(colors):
        return np.zeros((len(mask), 3), np.float32), mask.astype(np.float32)
    light = np.float32(ambient) + np.float32(1.0 - ambient) * lambert(hits.normal, directions)
    light *= mask  # misses: no colour (their geometry id -1 would pick the last colour)
    return np.asarray(colors, np.float32)[hits.geom_id] * light[:, None], mask.astype(np.float32)
