"""Hits -> colour and coverage (linear light, deterministic).

Flat object colour times (ambient + (1 - ambient) * Lambert) with a headlight:
the light travels along each ray, so the Lambert term is cos(theta) =
-n . d / |d| for the unit normal n turned to face the ray (so inverted meshes
still shade).
"""

from __future__ import annotations

import numba
import numpy as np

from ..tracing.base import Hits


@numba.njit(inline="always")
def _facing(n0, n1, n2, d0, d1, d2):
    """The unit normal turned to face the ray (n . d <= 0), zero for a zero
    normal: an inverted mesh would shade black without the turn."""
    length = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    flip = np.float32(-1.0) if n0 * d0 + n1 * d1 + n2 * d2 > 0 else np.float32(1.0)
    scale = flip / length if length > 0 else np.float32(0.0)
    return n0 * scale, n1 * scale, n2 * scale


@numba.njit(nogil=True, cache=True)
def _facing_normals(normal, directions, out):
    for i in range(normal.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _facing(normal[i, 0], normal[i, 1], normal[i, 2],
                                                  directions[i, 0], directions[i, 1], directions[i, 2])


def facing_normals(normal: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Unit normals turned to face the incoming ray (``_facing``).

    normal : (n, 3) geometric normals, unnormalised, following the winding
    (Embree's Ng; zero for misses); directions : (n, 3). Returns (n, 3)
    float32, zero where the normal is zero.
    """
    out = np.empty((len(normal), 3), np.float32)
    _facing_normals(np.ascontiguousarray(normal, np.float32), np.ascontiguousarray(directions, np.float32), out)
    return out


def shade(hits: Hits, directions: np.ndarray, colors: np.ndarray, ambient: float,
          rgb: np.ndarray, alpha: np.ndarray) -> None:
    """Premultiplied linear colour and coverage of each ray, added into
    ``rgb`` (n, 3) and ``alpha`` (n,) float32 (views of the frame's buffers),
    in one pass: coverage 1 where hit, colour (ambient + (1 - ambient) cos)
    times the object's, with cos = -f . d / |d| for the facing normal f
    (``_facing``).
    directions : (n, 3) float32 rays; colors : (k, 3) float32 linear RGB per
    geometry id."""
    colors = np.ascontiguousarray(colors, np.float32).reshape(-1, 3)
    _shade(hits.geom_id, np.ascontiguousarray(hits.normal, np.float32), np.ascontiguousarray(directions, np.float32),
           colors, np.float32(ambient), np.float32(1.0 - ambient), rgb, alpha)


@numba.njit(nogil=True, cache=True)
def _shade(geom, normal, directions, colors, ambient, diffuse, rgb, alpha):
    """``shade``'s loop: misses are skipped (their geometry id -1 has no colour)."""
    coloured = colors.shape[0] > 0
    for i in range(geom.shape[0]):
        g = geom[i]
        if g < 0:
            continue
        alpha[i] += np.float32(1.0)
        if not coloured:
            continue
        d0, d1, d2 = directions[i, 0], directions[i, 1], directions[i, 2]
        f0, f1, f2 = _facing(normal[i, 0], normal[i, 1], normal[i, 2], d0, d1, d2)
        dd = d0 * d0 + d1 * d1 + d2 * d2
        cos = -(f0 * d0 + f1 * d1 + f2 * d2) / np.sqrt(dd) if dd > 0 else np.float32(0.0)
        light = ambient + diffuse * cos
        rgb[i, 0] += colors[g, 0] * light
        rgb[i, 1] += colors[g, 1] * light
        rgb[i, 2] += colors[g, 2] * light
