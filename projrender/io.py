"""Image and manifest writers; every file is written atomically (DESIGN section 5).

A file is written under a temporary name in its final folder, fsync'ed, then
renamed over the final name (``os.replace`` is atomic on POSIX), and the
folder is fsync'ed, so an interrupted batch leaves each file whole or absent.
Images go through OpenImageIO (format chosen by name, not by the temporary
file's extension).
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from . import spaces

#: Temporary files carry this marker, so leftovers of a killed run are easy to
#: find; their names also say which host and process wrote them.
TMP_MARKER = ".projrender-tmp"
_HOST = socket.gethostname().replace(".", "_")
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


def encode_srgb16(linear: np.ndarray) -> np.ndarray:
    """Linear light to 16-bit sRGB, any shape (the transfer function itself:
    a 16-bit table would be too coarse near black)."""
    return np.round(spaces.linear_to_srgb(linear) * 65535.0).astype(np.uint16)


def encode_srgb(linear: np.ndarray, bit_depth: int = 8) -> np.ndarray:
    return encode_srgb16(linear) if bit_depth == 16 else encode_srgb8(linear)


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
    tmp = final.parent / f".{final.name}.{_HOST}.{os.getpid()}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"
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


#: A temporary file from another host is left alone this long (its writer may
#: still be running; on this host we can ask whether the writer is alive).
FOREIGN_TMP_SECONDS = 3600.0


def remove_stale_temporaries(folder: Path) -> int:
    """Delete temporary files under ``folder`` whose writer is gone (a killed
    render): on this host, when their process no longer exists; from other
    hosts, when older than FOREIGN_TMP_SECONDS. Returns how many went."""
    removed = 0
    for tmp in Path(folder).rglob(f"*{TMP_MARKER}"):
        parts = tmp.name[: -len(TMP_MARKER)].split(".")
        host, pid = (parts[-3], parts[-2]) if len(parts) >= 3 else ("", "")
        if host == _HOST and pid.isdigit():
            alive = int(pid) == os.getpid() or _alive(int(pid))
        else:
            alive = time.time() - tmp.stat().st_mtime < FOREIGN_TMP_SECONDS
        if not alive:
            tmp.unlink(missing_ok=True)
            removed += 1
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def use_threads(n: int) -> None:
    """Threads OpenImageIO (and OpenEXR's compression) may use in this process."""
    oiio.attribute("threads", int(n))
    oiio.attribute("exr_threads", int(n))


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
    """Write (H, W, C) uint8 or uint16 (already sRGB-encoded) as PNG, atomically.
    attributes : text chunks (str) and other header entries."""
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.UINT16 if pixels.dtype == np.uint16 else oiio.UINT8)
    spec.attribute("png:compressionLevel", PNG_COMPRESSION)
    spec.attribute("png:filter", PNG_FILTER_UP)
    spec.attribute("oiio:ColorSpace", "sRGB")
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    _write_image(path, pixels, "png", spec)


def write_exr(path: Path, channels: dict[str, np.ndarray], attributes: dict | None = None,
              half: tuple[str, ...] = ()) -> None:
    """Write named (H, W) float channels as an EXR, atomically; the channels
    named in ``half`` are stored as 16-bit floats, the rest as 32-bit.

    attributes : header entries; str and float values are stored as such.
    """
    names = list(channels)
    stack = np.stack([np.asarray(channels[n], dtype=np.float32) for n in names], axis=-1)
    h, w, c = stack.shape
    spec = oiio.ImageSpec(w, h, c, oiio.HALF if half else oiio.FLOAT)
    spec.channelnames = tuple(names)
    spec.channelformats = tuple(oiio.TypeDesc("half" if n in half else "float") for n in names)
    if "A" in names:
        spec.alpha_channel = names.index("A")
    if "Z" in names:
        spec.z_channel = names.index("Z")
    spec.attribute("compression", "zip")
    for k, v in (attributes or {}).items():
        spec.attribute(k, v)
    _write_image(path, stack, "openexr", spec)


#: How non-finite numbers are written in JSON, which has none: as strings
#: (a far plane at infinity reads "inf"), so every file stays strict JSON.
NONFINITE_JSON = {math.inf: "inf", -math.inf: "-inf"}
NAN_JSON = "nan"


def json_safe(obj):
    """``obj`` with every non-finite float replaced by "inf", "-inf" or "nan"
    (NONFINITE_JSON), and numpy scalars and arrays by Python numbers and lists."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return NAN_JSON if math.isnan(obj) else NONFINITE_JSON[obj]
    return obj


def dumps(obj, **kwargs) -> str:
    """Strict JSON text of ``obj`` (non-finite numbers as strings, json_safe)."""
    return json.dumps(json_safe(obj), allow_nan=False, **kwargs)


def write_json(path: Path, obj) -> None:
    """Write strict JSON (sorted keys, 2-space indent; json_safe), atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(dumps(obj, indent=2, sort_keys=True))
            f.write("\n")


def write_text(path: Path, text: str) -> None:
    """Write a text file (SVG, say), atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_bytes(path: Path, data: bytes) -> None:
    """Write a binary file (PDF, say), atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def read_attributes(path: Path) -> dict | None:
    """The header of an image without decoding its pixels: width, height,
    channels and every extra attribute; None if the file cannot be opened."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        oiio.geterror()
        return None
    try:
        spec = inp.spec()
        out = {a.name: a.value for a in spec.extra_attribs}
        out.update(width=spec.width, height=spec.height, channels=spec.nchannels)
        return out
    finally:
        inp.close()


def decodes(path: Path) -> bool:
    """Whether every pixel of the image reads back (a truncated file does not)."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        oiio.geterror()
        return False
    try:
        ok = inp.read_image(inp.spec().format) is not None
    finally:
        inp.close()
    oiio.geterror()  # clear the message of a failed read
    return ok


def read_image(path: Path, as_float: bool = False) -> tuple[np.ndarray, oiio.ImageSpec]:
    """Read any image OpenImageIO knows: (pixels (H, W, C) in the file's type,
    or float32 normalised to [0, 1] for integer files when ``as_float``; spec)."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"{path}: cannot read image ({oiio.geterror() or 'unknown format'})")
    try:
        spec = inp.spec()
        pixels = inp.read_image("float" if as_float else spec.format)
    finally:
        inp.close()
    if pixels is None:
        raise OSError(f"{path}: cannot decode image ({oiio.geterror()})")
    return np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels), spec


# ------------------------------------------------------------------ animation


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad to even width and height by repeating the last row/column (yuv420p
    halves the chroma resolution, so H.264 needs both even)."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if (h % 2 or w % 2) else frame


#: x264 constant rate factor: 18 is visually lossless for flat-shaded figures.
MP4_CRF = 18


def write_mp4(path: Path, frames, fps: float) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 sRGB frames as H.264 MP4 (yuv420p, even size,
    faststart), atomically, through imageio-ffmpeg. Returns the encoded size."""
    import imageio_ffmpeg

    frames = iter(frames)
    first = _even(next(frames))
    h, w = first.shape[:2]
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(
            str(tmp), (w, h), fps=float(fps), codec="libx264", pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
            quality=None, macro_block_size=1,
            output_params=["-crf", str(MP4_CRF), "-preset", "medium", "-movflags", "+faststart", "-f", "mp4"])
        writer.send(None)
        writer.send(np.ascontiguousarray(first))
        for frame in frames:
            writer.send(np.ascontiguousarray(_even(frame)))
        writer.close()
    return w, h


def write_gif(path: Path, frames, fps: float, width: int | None = None) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 frames as a looping GIF, atomically: ffmpeg (from
    imageio-ffmpeg) builds one palette for the whole animation (palettegen,
    stats of the frame differences) and maps every frame onto it with an
    ordered dither, so colours do not flicker between frames and flat areas
    compress well. ``width``: scale to this width (Lanczos), even height."""
    import subprocess

    import imageio_ffmpeg

    frames = iter(frames)
    first = next(frames)
    h, w = first.shape[:2]
    out_w = min(width or w, w)
    out_h = max(2, int(round(h * out_w / w / 2)) * 2)
    chain = (f"scale={out_w}:{out_h}:flags=lanczos,split[a][b];[a]palettegen=stats_mode=diff[p];"
             f"[b][p]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle")
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(float(fps)), "-i", "-", "-filter_complex", chain, "-loop", "0", "-f", "gif"]
    with atomic_path(path) as tmp:
        proc = subprocess.Popen(cmd + [str(tmp)], stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            proc.stdin.write(np.ascontiguousarray(first).tobytes())
            for frame in frames:
                proc.stdin.write(np.ascontiguousarray(frame).tobytes())
            proc.stdin.close()
        except BrokenPipeError:
            pass
        err = proc.stderr.read().decode(errors="replace")
        if proc.wait() != 0:
            raise OSError(f"{path}: ffmpeg could not write the GIF: {err.strip()}")
    return out_w, out_h
