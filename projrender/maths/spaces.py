"""Coordinate and colour conventions, stated once (docs/design.md, "Spaces").

=======  ==================================================================
space    meaning
=======  ==================================================================
world    right-handed, +y up
eye      camera at the origin looking down -z, +x right, +y up (OpenGL)
clip     homogeneous (x_c, y_c, z_c, w_c) = P @ eye            (report eq. 1)
ndc      clip / w_c, the cube [-1, 1]^3; z_n = -1 on the near plane,
         +1 on the far plane                                    (report eq. 2)
raster   continuous pixel coordinates: pixel (i, j) covers [i, i+1) x [j, j+1)
         and has its centre at (i + 0.5, j + 0.5); x right, row 0 at the TOP,
         so row = (1 - y_n) * H / 2   (report eq. 3 has y up; we flip it)
=======  ==================================================================

Matrices are 4x4 float64 and named ``b_from_a``: ``b = b_from_a @ a`` for
column vectors, so ``clip_from_world = clip_from_eye @ eye_from_world``.

Colours: the YAML gives sRGB-encoded values (what a colour picker shows);
everything inside projrender (shading, compositing, averaging samples, EXR)
is linear light; PNG frames are sRGB-encoded again on the way out.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from .tolerances import PARALLEL_TOLERANCE

#: Points per inch (PostScript's, PDF's and CSS's point): physical lengths
#: and pixels at a dpi meet here.
POINTS_PER_INCH = 72.0


# --------------------------------------------------------------------------
# raster <-> ndc (report eq. 3, row 0 at the top)


def ndc_from_raster(px: np.ndarray, width: int, height: int) -> np.ndarray:
    """Continuous raster coordinates to ndc x, y.

    px : (..., 2) float64, (column, row) in pixels. Returns (..., 2) float64.
    x_n = 2 x / W - 1,  y_n = 1 - 2 y / H.
    """
    px = np.asarray(px, dtype=np.float64)
    out = np.empty_like(px)
    out[..., 0] = 2.0 * px[..., 0] / width - 1.0
    out[..., 1] = 1.0 - 2.0 * px[..., 1] / height
    return out


def raster_from_ndc(ndc: np.ndarray, width: int, height: int) -> np.ndarray:
    """ndc x, y to continuous raster coordinates (inverse of ``ndc_from_raster``).

    ndc : (..., >=2) float64. Returns (..., 2) float64 (column, row).
    """
    ndc = np.asarray(ndc, dtype=np.float64)
    out = np.empty(ndc.shape[:-1] + (2,), dtype=np.float64)
    out[..., 0] = (ndc[..., 0] + 1.0) * (width / 2.0)
    out[..., 1] = (1.0 - ndc[..., 1]) * (height / 2.0)
    return out


@lru_cache(maxsize=16)
def pixel_centres_ndc(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """ndc of the pixel centres along each axis.

    Returns x_n : (W,) float64 for columns 0..W-1 and y_n : (H,) float64 for
    rows 0..H-1 (row 0 at the top, so y_n decreases down the image), both
    read-only: they are computed once per size (every band of every frame
    asks for them; 55 us a call at 1920x1080).
    """
    xs = ndc_from_raster(np.column_stack([np.arange(width) + 0.5, np.zeros(width)]), width, height)[:, 0]
    ys = ndc_from_raster(np.column_stack([np.zeros(height), np.arange(height) + 0.5]), width, height)[:, 1]
    xs.flags.writeable = ys.flags.writeable = False
    return xs, ys


# --------------------------------------------------------------------------
# homogeneous helpers


def transform_points(b_from_a: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 matrix to points with w = 1 and divide by the result's w.

    b_from_a : (4, 4) float64; points : (n, 3). Returns (n, 3) float64.
    """
    h = homogeneous(b_from_a, points)
    return h[:, :3] / h[:, 3:4]


def homogeneous(b_from_a: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 matrix to points with w = 1, no divide (report eq. 1).

    points : (n, 3). Returns (n, 4) float64.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return points @ b_from_a[:, :3].T + b_from_a[:, 3]


# --------------------------------------------------------------------------
# poses


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) float64 vectors: numpy's ``cross`` (the same products
    and differences, so the same bits) without its general-shape cost (60 us a
    call; a sweep's cameras make thousands)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def look_at(eye, target, up) -> np.ndarray:
    """eye_from_world for a camera at ``eye`` looking at ``target``.

    eye, target, up : (3,) float64. Returns (4, 4) float64, a rigid motion:
    the eye maps to the origin, the target onto the -z axis, and ``up`` into
    the upper half of the x = 0 plane.
    Raises ValueError when eye == target or up is parallel to the view.
    """
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    distance = np.linalg.norm(forward)
    if not distance > 0.0:
        raise ValueError("target must differ from eye")
    forward = forward / distance
    up = np.asarray(up, dtype=np.float64)
    up_len = np.linalg.norm(up)
    if not up_len > 0.0:
        raise ValueError("up must be a non-zero vector")
    right = cross3(forward, up / up_len)
    right_len = np.linalg.norm(right)
    if right_len < PARALLEL_TOLERANCE:
        raise ValueError("up is parallel to the view direction (singular pose)")
    right = right / right_len
    true_up = cross3(right, forward)
    world_from_eye_rot = np.column_stack([right, true_up, -forward])
    eye_from_world = np.eye(4)
    eye_from_world[:3, :3] = world_from_eye_rot.T
    eye_from_world[:3, 3] = -world_from_eye_rot.T @ eye
    return eye_from_world


def rigid_inverse(b_from_a: np.ndarray) -> np.ndarray:
    """Inverse of a rigid motion (rotation + translation), exactly. (4,4) -> (4,4)."""
    rot = b_from_a[:3, :3]
    out = np.eye(4)
    out[:3, :3] = rot.T
    out[:3, 3] = -rot.T @ b_from_a[:3, 3]
    return out


# --------------------------------------------------------------------------
# colour (IEC 61966-2-1 sRGB transfer function)


def srgb_to_linear(c) -> np.ndarray:
    """sRGB-encoded values in [0, 1] to linear light. Any shape, float64."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c) -> np.ndarray:
    """Linear light in [0, 1] to sRGB-encoded values. Any shape, float64."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055)
