"""Image and manifest writers; every file is written atomically (DESIGN section 5).

A file is written under a temporary name in its final folder, fsync'ed, then
renamed over the final name (``os.replace`` is atomic on POSIX), and the
folder is fsync'ed, so an interrupted batch leaves each file whole or absent.
Images go through OpenImageIO (format chosen by name, not by the temporary
file's extension).
"""

from __future__ import annotations

import json
import os
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from . import spaces

#: Temporary files carry this marker, so leftovers of a killed run are easy to find.
TMP_MARKER = ".projrender-tmp"
#: zlib level for PNG frames: 1 is several times faster than 6 on rendered
#: frames and the files are only slightly larger (large flat areas compress anyway).
PNG_COMPRESSION = 1
#: libpng row filter: "up" alone (32) instead of the adaptive choice among all
#: five: measured on a 1080p frame of the main job, 3x faster and 3% smaller.
PNG_FILTER_UP = 32
#: Entries of the linear -> sRGB 8-bit lookup table: its step (1/65535) is
#: 0.05 of an 8-bit level even at sRGB's steepest point (slope 12.92 at 0).
SRGB_LUT_SIZE = 1 << 16
_SRGB8_LUT = np.round(spaces.linear_to_srgb(np.linspace(0.0, 1.0, SRGB_LUT_SIZE)) * 255.0).astype(np.uint8)


def encode_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear light to 8-bit sRGB, any shape, through a lookup table (fast, exact to 0.05 LSB)."""
    idx = np.clip(linear, 0.0, 1.0) * np.float32(SRGB_LUT_SIZE - 1) + np.float32(0.5)
    return _SRGB8_LUT[idx.astype(np.uint16)]


def fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_path(final: Path):
    """Yield a temporary path beside ``final``; on success it replaces ``final``."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.parent / f".{final.name}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, final)
        fsync_dir(final.parent)
    finally:
        if tmp.exists():
            tmp.unlink()


def _write_image(path: Path, pixels: np.ndarray, fmt: str, spec: oiio.ImageSpec) -> None:
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(fmt)
        if out is None or not out.open(str(tmp), spec):
            raise OSError(f"{path}: cannot open for writing ({oiio.geterror()})")
        ok = out.write_image(np.ascontiguousarray(pixels))
        out.close()
        if not ok:
            raise OSError(f"{path}: write failed ({oiio.geterror()})")


def write_png(path: Path, pixels: np.ndarray, attributes: dict | None = None) -> None:
    """Write (H, W, C) uint8 (already sRGB-encoded) as PNG, atomically."""
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
    spec.attribute("png:compressionLevel", PNG_COMPRESSION)
    spec.attribute("png:filter", PNG_FILTER_UP)
    spec.attribute("oiio:ColorSpace", "sRGB")
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    _write_image(path, pixels, "png", spec)


def write_exr(path: Path, channels: dict[str, np.ndarray], attributes: dict | None = None) -> None:
    """Write named (H, W) float channels as a float32 EXR, atomically.

    attributes : header entries; str and float values are stored as such.
    """
    names = list(channels)
    stack = np.stack([np.asarray(channels[n], dtype=np.float32) for n in names], axis=-1)
    h, w, c = stack.shape
    spec = oiio.ImageSpec(w, h, c, oiio.FLOAT)
    spec.channelnames = tuple(names)
    if "A" in names:
        spec.alpha_channel = names.index("A")
    if "Z" in names:
        spec.z_channel = names.index("Z")
    spec.attribute("compression", "zip")
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    _write_image(path, stack, "openexr", spec)


def write_json(path: Path, obj) -> None:
    """Write JSON (sorted keys, 2-space indent), atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            json.dump(obj, f, indent=2, sort_keys=True, allow_nan=False)
            f.write("\n")


def read_image(path: Path) -> tuple[np.ndarray, oiio.ImageSpec]:
    """Read any image OpenImageIO knows: (pixels (H, W, C) in the file's type, spec)."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"{path}: cannot read image ({oiio.geterror()})")
    try:
        spec = inp.spec()
        pixels = inp.read_image(spec.format)
    finally:
        inp.close()
    if pixels is None:
        raise OSError(f"{path}: cannot decode image ({oiio.geterror()})")
    return np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels), spec
