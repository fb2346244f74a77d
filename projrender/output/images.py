"""Images in and out: PNG frames through OpenImageIO, EXR AOVs through OpenEXR's
own binding (``write_exr`` says why), sRGB encoding, and reading headers and
pixels back. Every write is atomic (``atomic.atomic_path``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenEXR
import OpenImageIO as oiio

from ..drawing import pixelops
from ..maths import spaces
from . import native
from .atomic import atomic_path, write_error
from .native import library_messages

#: zlib level for PNG frames, from the bench's png chart (a rendered 1080p
#: frame, encode + atomic write): levels 1-3 take the same time (18.3, 18.7,
#: 19.2 ms) and 3 is 9% smaller (179 against 196 KiB); 4 costs 40% more
#: time for 17% less, 6 (zlib's default) 75% more, 9 fifteen times as much.
PNG_COMPRESSION = 3
#: libpng row filter: "up" alone (32) instead of the adaptive choice among all
#: five: measured on a 1080p frame of the main job, 3x faster and 3% smaller.
PNG_FILTER_UP = 32
#: Entries of the linear -> sRGB 8-bit lookup table: its step (1/65535) is
#: 0.05 of an 8-bit level even at sRGB's steepest point (slope 12.92 at 0).
SRGB_LUT_SIZE = 1 << 16
_SRGB8_LUT = np.round(spaces.linear_to_srgb(np.linspace(0.0, 1.0, SRGB_LUT_SIZE)) * 255.0).astype(np.uint8)


def encode_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear light to 8-bit sRGB, any shape, through a lookup table (fast, exact to 0.05 LSB)."""
    return pixelops.encode_lut(linear, _SRGB8_LUT)


def encode_srgb16(linear: np.ndarray) -> np.ndarray:
    """Linear light to 16-bit sRGB, any shape (the transfer function itself:
    a 16-bit table would be too coarse near black)."""
    return np.round(spaces.linear_to_srgb(linear) * 65535.0).astype(np.uint16)


def encode_srgb(linear: np.ndarray, bit_depth: int = 8) -> np.ndarray:
    return encode_srgb16(linear) if bit_depth == 16 else encode_srgb8(linear)


def encode_parts(parts, size: tuple[int, int], bit_depth: int = 8) -> tuple[np.ndarray, list[int]]:
    """A frame of ``size`` (height, width) made of ``parts`` [(x, y, (h, w, 3)
    float32 linear)], black between them, encoded as ``encode_srgb`` encodes
    it, and the indices of the parts with a NaN or inf. At 8 bits one pass
    per part lays it in, encodes and checks it (``pixelops.encode_into``).
    Returns ((height, width, 3) uint8 or uint16, [part index, ...])."""
    if bit_depth != 16:
        out = np.zeros(tuple(size) + (3,), np.uint8)
        return out, [i for i, (x, y, part) in enumerate(parts) if pixelops.encode_into(part, _SRGB8_LUT, out, x, y)]
    bad = [i for i, (_, _, part) in enumerate(parts) if pixelops.nonfinite_pixels(part)]
    return encode_srgb16(pixelops.compose(parts, size)), bad


def use_threads(n: int) -> None:
    """Threads OpenImageIO and OpenEXR (its process-wide pool, which
    compresses an EXR's blocks) may use in this process. The EXR bytes do
    not depend on the count: blocks are compressed independently and written
    in order."""
    n = int(n)
    oiio.attribute("threads", n)
    oiio.attribute("exr_threads", n)
    pool = n if n > 1 else 0  # 0: no pool, the calling thread compresses
    if OpenEXR.global_thread_count() != pool:  # called every frame: the pool is rebuilt only on a change
        OpenEXR.set_global_thread_count(pool)


#: The last 12 bytes of every complete PNG: the empty IEND chunk and its CRC.
PNG_IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def png_complete(path: Path) -> bool:
    """Whether the file ends with a PNG's IEND chunk (decoders may accept a
    file cut short before it; a failed write may leave one)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() < len(PNG_IEND):
                return False
            f.seek(-len(PNG_IEND), os.SEEK_END)
            return f.read() == PNG_IEND
    except OSError:
        return False


def _write_image(path: Path, pixels: np.ndarray, fmt: str, spec: oiio.ImageSpec) -> None:
    """OpenImageIO does not report every failed write (a PNG on a full disk
    comes out cut short, with success): the result of open, write_image and
    close is checked, and a PNG must end with IEND, before the rename."""
    with atomic_path(path) as tmp, library_messages() as said:
        out = oiio.ImageOutput.create(fmt)
        if out is None or not out.open(str(tmp), spec):
            raise write_error(path, reason=(out.geterror() if out is not None else "") or oiio.geterror()
                               or "cannot open for writing")
        ok = out.write_image(np.ascontiguousarray(pixels))
        reason = out.geterror()
        closed = out.close()
        reason = reason or out.geterror() or oiio.geterror()
        if not (ok and closed) or (fmt == "png" and not png_complete(tmp)):
            raise write_error(path, reason=native.reason(reason, *said) if reason or said else "write failed")


def write_png(path: Path, pixels: np.ndarray, attributes: dict | None = None, level: int | None = None) -> None:
    """Write (H, W, C) uint8 or uint16 (already sRGB-encoded) as PNG, atomically.
    attributes : text chunks (str) and other header entries; level : zlib
    level 0-9 (default PNG_COMPRESSION)."""
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.UINT16 if pixels.dtype == np.uint16 else oiio.UINT8)
    spec.attribute("png:compressionLevel", PNG_COMPRESSION if level is None else int(level))
    spec.attribute("png:filter", PNG_FILTER_UP)
    spec.attribute("oiio:ColorSpace", "sRGB")
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    _write_image(path, pixels, "png", spec)


#: The lossless EXR compressions write_exr offers (the bench's exr category
#: measures them): zip (deflate, 16 scanlines a block) is the default.
EXR_COMPRESSIONS = {"zip": OpenEXR.ZIP_COMPRESSION, "rle": OpenEXR.RLE_COMPRESSION, "none": OpenEXR.NO_COMPRESSION}


def write_exr(path: Path, channels: dict[str, np.ndarray], attributes: dict | None = None,
              half: tuple[str, ...] = (), compression: str = "zip") -> None:
    """Write named (H, W) channels as a scanline EXR, atomically: uint32
    arrays as OpenEXR's UINT pixel type, the rest as floats, 16-bit for the
    channels named in ``half`` and 32-bit otherwise.

    attributes : header entries; str, int and float values are stored as such,
    (4, 4) arrays as M44f (float32, element [i][j] as Imath's ``x[i][j]``).
    compression : one of EXR_COMPRESSIONS (lossless; zip unless told).

    Written with OpenEXR's own binding, each channel from its own array:
    OpenImageIO converts an interleaved buffer to mixed per-channel formats
    one strided channel at a time (70 ms for a 960x540 RGBA half + Z float
    file, against 35 ms here; the compressed bytes are the same size).
    """
    # a new dict: the binding replaces its values
    data = {name: _exr_pixels(name, values, half) for name, values in channels.items()}
    header = {**_exr_attributes(path, attributes or {}), "compression": EXR_COMPRESSIONS[compression],
              "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        try:
            with OpenEXR.File(header, data) as exr:
                exr.write(str(tmp))
        except RuntimeError as exc:  # the binding's write errors carry no errno
            raise write_error(path, reason=str(exc) or "write failed") from exc


def _exr_pixels(name: str, values: np.ndarray, half: tuple[str, ...]) -> np.ndarray:
    """A channel's (H, W) array in the type the binding stores it as: uint32
    for UINT, float16 for the ``half`` channels, float32 for the rest."""
    values = np.asarray(values)
    if values.dtype == np.uint32:
        return np.ascontiguousarray(values)
    return np.ascontiguousarray(values, np.float16 if name in half else np.float32)


#: The shape of a matrix header entry (OpenEXR's M44f).
EXR_MATRIX_SHAPE = (4, 4)


def _exr_attributes(path: Path, attributes: dict) -> dict:
    """The header entries as the binding stores them: str, int and float
    (numpy scalars as Python numbers) and finite (4, 4) matrices as float32
    arrays (M44f: the binding writes a float64 array as M44d, which readers
    of the standard attributes do not expect); anything else is a TypeError
    naming the key (the binding would drop or refuse it while writing)."""
    out = {}
    for key, value in attributes.items():
        if isinstance(value, np.ndarray):
            if value.shape != EXR_MATRIX_SHAPE or not np.isfinite(value).all():
                raise TypeError(f"{path}: EXR attribute {key!r}: an array must be a finite 4x4 matrix, "
                                f"not {value.shape}")
            out[key] = np.ascontiguousarray(value, np.float32)
            continue
        value = value.item() if isinstance(value, np.generic) else value
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise TypeError(f"{path}: EXR attribute {key!r}: {type(value).__name__} is not str, int, float "
                            f"or a 4x4 matrix")
        out[key] = value
    return out


def read_attributes(path: Path) -> dict | None:
    """The header of an image without decoding its pixels: width, height,
    channels and every extra attribute; None if the file cannot be opened
    (what the decoder said is dropped: the caller says the file is damaged)."""
    with library_messages():
        inp = oiio.ImageInput.open(str(path))
        if inp is None:
            oiio.geterror()
            return None
        try:
            spec = inp.spec()
            out = {a.name: a.value for a in spec.extra_attribs}
            out.update(width=spec.width, height=spec.height, channels=spec.nchannels,
                       channelnames=tuple(spec.channelnames), format=str(spec.format))
            return out
        finally:
            inp.close()
            oiio.geterror()


def decodes(path: Path) -> bool:
    """Whether every pixel of the image reads back (a truncated file does not)."""
    return decode_problem(path) is None


def decode_problem(path: Path) -> str | None:
    """Why the image does not read back to its last pixel, in one line (the
    decoder's and libpng's words), or None when it does."""
    with library_messages() as said:
        inp = oiio.ImageInput.open(str(path))
        if inp is None:
            return native.reason(oiio.geterror(), *said)
        try:
            ok = inp.read_image(inp.spec().format) is not None
        finally:
            inp.close()
        text = oiio.geterror()  # and clear it
    return None if ok else native.reason(text, *said)


def read_image(path: Path, as_float: bool = False) -> tuple[np.ndarray, oiio.ImageSpec]:
    """Read any image OpenImageIO knows: (pixels (H, W, C) in the file's type,
    or float32 normalised to [0, 1] for integer files when ``as_float``; spec).
    Raises OSError naming the file and why, in one line."""
    with library_messages() as said:
        inp = oiio.ImageInput.open(str(path))
        if inp is None:
            raise OSError(f"{path}: cannot read image ({native.reason(oiio.geterror() or 'unknown format', *said)})")
        try:
            spec = inp.spec()
            pixels = inp.read_image("float" if as_float else spec.format)
        finally:
            inp.close()
        text = oiio.geterror()
    if pixels is None:
        raise OSError(f"{path}: cannot decode image ({native.reason(text, *said)})")
    return np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels), spec
