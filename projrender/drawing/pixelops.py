"""Whole-image passes in one sweep each (numba): compositing over the
background, the non-finite check, 8-bit sRGB encoding, and a frame's last
pass, which lays a part (a panel, the label strip) into the encoded frame,
encodes it and checks it for non-finite values at once (``encode_into``).

At 1920x1080 numpy spends more on its temporaries than on the arithmetic in
these (the composite made four full-size arrays); one loop per pass keeps
them at memory speed. The float32 operations are numpy's, in numpy's order,
so the results are the same bit for bit. The kernels are serial and release
the GIL: the frame writer runs them beside the tracing threads (numba's
parallel kernels must not be launched from two threads at once).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def _over(rgb, alpha, background, out):
    for i in range(alpha.shape[0]):
        keep = np.float32(1.0) - alpha[i]
        for c in range(3):
            out[i, c] = keep * background[c] + rgb[i, c]


def over(rgb: np.ndarray, alpha: np.ndarray, background) -> np.ndarray:
    """(1 - alpha) background + rgb, premultiplied rgb (..., 3) and alpha (...)
    float32 over a linear colour (3,). Returns (..., 3) float32."""
    shape = rgb.shape
    out = np.empty(shape, np.float32)
    _over(np.ascontiguousarray(rgb, np.float32).reshape(-1, 3), np.ascontiguousarray(alpha, np.float32).reshape(-1),
          np.asarray(background, np.float32).reshape(3), out.reshape(-1, 3))
    return out


#: The exponent bits of a float32: all set for inf and NaN.
_EXPONENT = np.uint32(0x7F800000)


@numba.njit(nogil=True, cache=True)
def _any_nonfinite(bits):
    """Any value of a float32 array (as uint32 bits) with every exponent bit set;
    integer ops, so the loop vectorises."""
    found = np.uint32(0)
    for i in range(bits.shape[0]):
        found |= np.uint32((bits[i] & _EXPONENT) == _EXPONENT)
    return found != 0


def nonfinite_pixels(image: np.ndarray) -> int:
    """Pixels of an (H, W, C) float32 image with a NaN or inf in any channel
    (one integer pass; counted only when there are any)."""
    image = np.ascontiguousarray(image, np.float32)
    if not _any_nonfinite(image.reshape(-1).view(np.uint32)):
        return 0
    return int((~np.isfinite(image)).any(axis=-1).sum())


def encode_lut(linear: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """lut[uint16(clip(x, 0, 1) (len(lut) - 1) + 0.5)] of every value of a
    float32 array (any shape; NaN as 0). Returns ``lut``'s dtype, same shape."""
    flat = np.ascontiguousarray(linear, np.float32).reshape(1, -1)  # one row: ``encode_into``'s kernel
    out = np.empty(flat.shape, lut.dtype)
    _encode_into(flat, np.float32(len(lut) - 1), lut, out, 0, 0)
    return out.reshape(np.shape(linear))


def compose(parts: list, size: tuple[int, int]) -> np.ndarray:
    """The frame of ``size`` (height, width) with each part (x, y, (h, w, 3)
    float32) at its top-left (x, y) and black between them (a single part
    that fills the frame is returned as it is). Returns (height, width, 3) float32."""
    if len(parts) == 1 and parts[0][:2] == (0, 0) and parts[0][2].shape[:2] == tuple(size):
        return parts[0][2]
    out = np.zeros(tuple(size) + (3,), np.float32)
    for x, y, p in parts:
        out[y:y + p.shape[0], x:x + p.shape[1]] = p
    return out


@numba.njit(nogil=True, cache=True)
def _encode_into(linear, scale, lut, out, y0, x0):
    """lut[uint16(clip(x, 0, 1) scale + 0.5)] (NaN as 0) of the rows of
    ``linear`` into ``out[y0 + r, x0 + j]``; returns whether any value was
    NaN or inf (x - x is 0 only for finite x)."""
    found = False
    for r in range(linear.shape[0]):
        row = out[y0 + r]
        for j in range(linear.shape[1]):
            x = linear[r, j]
            found |= not (x - x == 0.0)
            if not x > 0.0:  # negative, zero or NaN
                x = np.float32(0.0)
            elif x > 1.0:
                x = np.float32(1.0)
            row[x0 + j] = lut[np.uint16(x * scale + np.float32(0.5))]
    return found


def encode_into(part: np.ndarray, lut: np.ndarray, out: np.ndarray, x: int, y: int) -> bool:
    """Write ``encode_lut(part, lut)`` into ``out[y:y + h, x:x + w]`` in one
    pass (no copy of the part, no separate check) and return whether the
    part had a NaN or inf. part : (h, w, c) float32; out : (H, W, c) of
    ``lut``'s dtype, C-contiguous; the part lies inside it."""
    h, w, c = part.shape
    if y < 0 or x < 0 or y + h > out.shape[0] or x + w > out.shape[1] or out.shape[2] != c:
        raise ValueError(f"a part of {h}x{w}x{c} at ({x}, {y}) is not inside a frame of {out.shape}")
    if not out.flags.c_contiguous:
        raise ValueError("the encoded frame must be C-contiguous")
    flat = np.ascontiguousarray(part, np.float32).reshape(h, w * c)
    return bool(_encode_into(flat, np.float32(len(lut) - 1), lut, out.reshape(out.shape[0], -1), y, x * c))
