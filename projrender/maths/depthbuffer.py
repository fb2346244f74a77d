"""Depth under P(O) and in depth buffers: z_n of an eye depth, what a buffer
of each format stores, and the smallest depth step it can tell apart (the
depth panel's chart; docs/design.md, "The projection family").

z_c and w_c of every matrix of the family depend on z_e alone (rows 2 and 3),
so z_n is a ratio of two affine functions of the depth.
"""

from __future__ import annotations

import numpy as np

from .tolerances import STORED_END_TOLERANCE

DEPTH_FORMATS = ("unorm16", "unorm24", "float32", "float32-reversed", "float32-reversed-gl")

#: What each depth format models: how the stored value is made from z_n.
DEPTH_CONVENTIONS = {
    "unorm16": "window depth (z_n + 1)/2 in [0, 1] as 16-bit fixed point",
    "unorm24": "window depth (z_n + 1)/2 in [0, 1] as 24-bit fixed point",
    "float32": "window depth (z_n + 1)/2 in [0, 1] computed directly and stored as float32",
    "float32-reversed": "reversed [0, 1] depth 1 - (z_n + 1)/2 (near 1, far 0) computed directly and stored as "
                        "float32: D3D, or OpenGL with glClipControl(GL_ZERO_TO_ONE)",
    "float32-reversed-gl": "reversed depth in OpenGL's [-1, 1] convention without clip control: z_n "
                           "(near +1, far -1) rounded to float32 first, then mapped to (z_n + 1)/2",
}

#: The smallest positive float32 a depth buffer keeps: depth writes flush
#: subnormals to zero (D3D's float rules), so 0 is followed by FLT_MIN.
FLOAT32_SMALLEST_STORED = float(np.finfo(np.float32).tiny)


def ndc_depth(clip_from_eye: np.ndarray, depth) -> np.ndarray:
    """z_n of eye depth -z_e = ``depth`` (any shape): (A z_e + B) / (C z_e + D)
    from rows 2 and 3 of the matrix (they involve z_e alone)."""
    p = np.asarray(clip_from_eye, np.float64)
    z = -np.asarray(depth, np.float64)
    return (p[2, 2] * z + p[2, 3]) / (p[3, 2] * z + p[3, 3])


def ndc_depth_slope(clip_from_eye: np.ndarray, depth) -> np.ndarray:
    """|d z_n / d depth| at eye depth ``depth``: |A D - B C| / (C z_e + D)^2."""
    p = np.asarray(clip_from_eye, np.float64)
    z = -np.asarray(depth, np.float64)
    return np.abs(p[2, 2] * p[3, 3] - p[2, 3] * p[3, 2]) / (p[3, 2] * z + p[3, 3]) ** 2


def _check_format(fmt: str) -> None:
    if fmt not in DEPTH_FORMATS:
        raise ValueError(f"depth format must be one of {', '.join(DEPTH_FORMATS)}, got {fmt!r}")


def stored_depth(z_n, fmt: str) -> np.ndarray:
    """The value a depth buffer of format ``fmt`` stores for z_n (window depth
    (z_n + 1) / 2 in [0, 1]; reversed: 1 minus that), before quantising.
    Values within STORED_END_TOLERANCE of 0 or 1 are snapped to the end."""
    _check_format(fmt)
    w = (np.asarray(z_n, np.float64) + 1.0) / 2.0
    w = 1.0 - w if fmt.startswith("float32-reversed") else w
    w = np.where(np.abs(w) <= STORED_END_TOLERANCE, 0.0, w)
    return np.where(np.abs(w - 1.0) <= STORED_END_TOLERANCE, 1.0, w)


def float32_spacing(x) -> np.ndarray:
    """The float32 spacing at x in [0, 1] on the side where stored values lie:
    below 1 at 1 (nothing above 1 is stored: no 2x jump at the end), FLT_MIN
    at 0 (subnormals are flushed), above x elsewhere. float64, same shape."""
    x32 = np.asarray(x, np.float64).astype(np.float32)
    up = np.nextafter(x32, np.float32(np.inf)).astype(np.float64) - x32
    down = x32.astype(np.float64) - np.nextafter(x32, np.float32(-np.inf))
    out = np.where(x32 >= 1.0, down, up)
    return np.where(x32 <= 0.0, FLOAT32_SMALLEST_STORED, out)


def depth_step(stored, fmt: str) -> np.ndarray:
    """Quantisation step of the stored depth value: 1 / (2^bits - 1) for unorm,
    the float32 spacing at the value (``float32_spacing``) for float formats;
    for float32-reversed-gl also half the float32 spacing of z_n = 2 stored - 1,
    which is rounded before it is mapped (the larger of the two)."""
    _check_format(fmt)
    stored = np.asarray(stored, np.float64)
    if fmt == "unorm16":
        return np.full_like(stored, 1.0 / 65535.0)
    if fmt == "unorm24":
        return np.full_like(stored, 1.0 / 16777215.0)
    step = float32_spacing(stored)
    if fmt == "float32-reversed-gl":
        z_n = 2.0 * stored - 1.0  # the reversed z_n: +1 at the near plane, -1 at the far plane
        step = np.maximum(step, 0.5 * float32_spacing(np.abs(z_n)))
    return step


def depth_resolution(clip_from_eye: np.ndarray, depth, fmt: str) -> np.ndarray:
    """The smallest distinguishable change of eye depth at ``depth`` (scene
    units) in a buffer of format ``fmt``: step(stored) / |d stored / d depth|,
    with d stored / d depth = |d z_n / d depth| / 2. Same shape as depth."""
    z_n = ndc_depth(clip_from_eye, depth)
    return depth_step(stored_depth(z_n, fmt), fmt) / (0.5 * ndc_depth_slope(clip_from_eye, depth))
