"""Image and manifest writers; every file is written atomically (docs/design.md, "Frames, files and determinism").

A file is written under a temporary name in its final folder, fsync'ed, then
renamed over the final name (``os.replace`` is atomic on POSIX), and the
folder is fsync'ed, so an interrupted batch leaves each file whole or absent.
Images go through OpenImageIO (format chosen by name, not by the temporary
file's extension), EXRs through OpenEXR's binding (write_exr says why).
"""

from __future__ import annotations

import errno
import hashlib
import itertools
import json
import math
import os
import queue
import socket
import subprocess
import threading
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import OpenEXR
import OpenImageIO as oiio

from . import pixelops, spaces

#: Temporary files carry this marker, so leftovers of a killed run are easy to
#: find; their names also say which host and process wrote them.
TMP_MARKER = ".projrender-tmp"
HOST = socket.gethostname().replace(".", "_")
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


def fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class WriteError(OSError):
    """A file could not be written (its temporary is gone, the final name
    untouched). Built as WriteError(errno, reason, path), so it pickles."""

    def __str__(self) -> str:
        if self.errno in NO_SPACE_ERRNOS:
            return f"no space left on device writing {self.filename}"
        return f"cannot write {self.filename}: {self.strerror}"


#: errno values that mean the device (or the user's quota) is full.
NO_SPACE_ERRNOS = (errno.ENOSPC, errno.EDQUOT)
#: Text of the tools' messages (OpenImageIO, ffmpeg) for a full device.
NO_SPACE_TEXT = "No space left on device"


def _write_error(final: Path, exc: OSError | None = None, reason: str = "") -> WriteError:
    """A WriteError for ``final``: the errno of ``exc``, or ENOSPC when the
    reason says so or the folder's device has no free block left (some
    writers lose a failed write silently)."""
    code = exc.errno if exc is not None and exc.errno else None
    reason = reason or (exc.strerror if exc is not None and exc.strerror else str(exc or "write failed"))
    if code is None and (NO_SPACE_TEXT in reason or _device_full(final.parent)):
        code = errno.ENOSPC
    return WriteError(code or errno.EIO, reason, str(final))


def _device_full(folder: Path) -> bool:
    try:
        return os.statvfs(folder).f_bavail == 0
    except OSError:
        return False


@contextmanager
def atomic_path(final: Path):
    """Yield a temporary path beside ``final``; on success it replaces ``final``.
    Any failure (of the writer, fsync or rename) removes the temporary, leaves
    ``final`` as it was and raises WriteError naming ``final``."""
    final = Path(final)
    tmp = final.parent / f".{final.name}.{HOST}.{os.getpid()}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, final)
        fsync_dir(final.parent)
    except WriteError:
        raise
    except OSError as exc:
        raise _write_error(final, exc) from None
    finally:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass


def check_writable(folder: Path) -> None:
    """Create and remove a temporary file in ``folder``; raises OSError if it cannot."""
    probe = Path(folder) / f".probe.{HOST}.{os.getpid()}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"
    fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    os.close(fd)
    probe.unlink()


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
        if host == HOST and pid.isdigit():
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
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(fmt)
        if out is None or not out.open(str(tmp), spec):
            raise _write_error(path, reason=(out.geterror() if out is not None else "") or oiio.geterror()
                               or "cannot open for writing")
        ok = out.write_image(np.ascontiguousarray(pixels))
        reason = out.geterror()
        closed = out.close()
        reason = reason or out.geterror() or oiio.geterror()
        if not (ok and closed) or (fmt == "png" and not png_complete(tmp)):
            raise _write_error(path, reason=reason or "write failed")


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
    """Write named (H, W) float channels as a scanline EXR, atomically; the
    channels named in ``half`` are stored as 16-bit floats, the rest as 32-bit.

    attributes : header entries; str, int and float values are stored as such.
    compression : one of EXR_COMPRESSIONS (lossless; zip unless told).

    Written with OpenEXR's own binding, each channel from its own array:
    OpenImageIO converts an interleaved buffer to mixed per-channel formats
    one strided channel at a time (70 ms for a 960x540 RGBA half + Z float
    file, against 35 ms here; the compressed bytes are the same size).
    """
    data = {name: np.ascontiguousarray(values, np.float16 if name in half else np.float32)
            for name, values in channels.items()}  # a new dict: the binding replaces its values
    header = {**_exr_attributes(path, attributes or {}), "compression": EXR_COMPRESSIONS[compression],
              "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        try:
            with OpenEXR.File(header, data) as exr:
                exr.write(str(tmp))
        except RuntimeError as exc:  # the binding's write errors carry no errno
            raise _write_error(path, reason=str(exc) or "write failed") from exc


def _exr_attributes(path: Path, attributes: dict) -> dict:
    """The header entries as the binding stores them: str, int and float
    (numpy scalars as Python numbers); anything else is a TypeError naming
    the key (the binding would drop or refuse it while writing)."""
    out = {}
    for key, value in attributes.items():
        value = value.item() if isinstance(value, np.generic) else value
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise TypeError(f"{path}: EXR attribute {key!r}: {type(value).__name__} is not str, int or float")
        out[key] = value
    return out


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
    write_text(path, dumps(obj, indent=2, sort_keys=True) + "\n")


def write_text(path: Path, text: str) -> None:
    """Write a text file (SVG, JSON), atomically; every write and the close
    are checked (a failure raises WriteError)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_bytes(path: Path, data: bytes) -> None:
    """Write a binary file (PDF, say), atomically; a failure raises WriteError."""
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
        out.update(width=spec.width, height=spec.height, channels=spec.nchannels,
                   channelnames=tuple(spec.channelnames), format=str(spec.format))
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
#: x264's speed preset, from the bench's mp4 chart (48 frames of 960x540:
#: the smallest file of every preset up to "slow", in half the time of x264's
#: default "medium"). On the main job's 120 frames of 1920x540: 2.5 s of CPU
#: against medium's 5.0, a 3% smaller file, 0.24 dB less PSNR (33.16 against
#: 33.40 dB, which the 4:2:0 chroma of thin lines caps for every preset).
MP4_PRESET = "veryfast"
#: The x264 presets, fastest first (the bench's mp4 category measures them).
MP4_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow")


def _ffmpeg(path: Path, args: list[str], frames, size: tuple[int, int], fps: float) -> None:
    """Pipe (H, W, 3) uint8 frames of ``size`` (w, h) through ffmpeg ``args``
    into ``path``, atomically; ffmpeg's exit status is checked."""
    import imageio_ffmpeg

    w, h = size
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(float(fps)), "-i", "-", *args]
    with atomic_path(path) as tmp:
        proc = subprocess.Popen(cmd + [str(tmp)], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE)
        try:
            for frame in frames:
                proc.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:
            pass  # ffmpeg stopped: its status and message say why
        finally:
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            err = proc.stderr.read().decode(errors="replace").strip()
            status = proc.wait()
        if status != 0:
            raise _write_error(path, reason=err.splitlines()[-1] if err else f"ffmpeg exited with {status}")


#: Frames each encoder of encode_together may have queued (each about one
#: frame's bytes): enough to ride out one encoder's stalls, little memory.
ENCODER_QUEUE_FRAMES = 4
#: How often (s) a waiting encoder looks whether encode_together was stopped.
ENCODER_POLL_SECONDS = 0.05


class _Stop(Exception):
    """encode_together was stopped: an encoder must not finish its file."""


def encode_together(writers: dict, frames) -> dict:
    """Run every writer (name -> callable(frames) -> result) on one pass over
    ``frames``: each in its own thread, fed through a queue of
    ENCODER_QUEUE_FRAMES, so the frames are read (decoded) once and the
    encoders (ffmpeg processes) run side by side. Returns {name: result}.

    If reading a frame fails, or the caller is interrupted (Ctrl-C) while
    the encoders run, every encoder still reading frames stops before it
    finishes its file (atomic writes: nothing is left) and the error is
    raised once they have ended; a file whose frames were all read may be
    completed. A writer's own error stalls neither the reader nor the other
    writers and is raised after they end; when every writer has failed the
    frames are no longer read."""
    end = object()
    stopped = threading.Event()
    queues = {name: queue.Queue(ENCODER_QUEUE_FRAMES) for name in writers}
    results, errors = {}, {}

    def take(q):
        while True:
            if stopped.is_set():
                raise _Stop
            try:
                return q.get(timeout=ENCODER_POLL_SECONDS)
            except queue.Empty:
                pass

    def run(name):
        q, seen_end = queues[name], [False]

        def feed():
            while (item := take(q)) is not end:
                yield item
            seen_end[0] = True

        try:
            results[name] = writers[name](feed())
        except BaseException as exc:  # noqa: BLE001 - raised again in the caller's thread
            errors[name] = exc
        try:  # drain: the reader never waits on a writer that ended early
            while not seen_end[0] and take(q) is not end:
                pass
        except _Stop:
            pass
        finally:
            done[name].set()

    def wait_all():  # Event.wait, not Thread.join: a join cut short by Ctrl-C may not wait again
        for event in done.values():
            event.wait()

    done = {name: threading.Event() for name in writers}
    for name in writers:
        threading.Thread(target=run, args=(name,), daemon=True).start()
    try:
        for frame in frames:
            if len(errors) == len(writers):
                break
            for q in queues.values():
                q.put(frame)
        for q in queues.values():
            q.put(end)
        wait_all()
    except BaseException as exc:
        stopped.set()
        wait_all()
        own = next((e for e in errors.values() if not isinstance(e, _Stop)), None)
        raise exc from own
    for exc in errors.values():
        raise exc
    return results


def write_mp4(path: Path, frames, fps: float, preset: str = "") -> tuple[int, int]:
    """Encode (H, W, 3) uint8 sRGB frames as H.264 MP4 (yuv420p, even size,
    faststart, CRF MP4_CRF), atomically, with imageio-ffmpeg's ffmpeg; x264's
    ``preset`` (default MP4_PRESET). Returns the encoded size."""
    frames = iter(frames)
    first = _even(next(frames))
    h, w = first.shape[:2]
    args = ["-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", str(MP4_CRF), "-preset", preset or MP4_PRESET,
            "-movflags", "+faststart", "-f", "mp4"]
    _ffmpeg(path, args, itertools.chain([first], map(_even, frames)), (w, h), fps)
    return w, h


def write_gif(path: Path, frames, fps: float, width: int | None = None) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 frames as a looping GIF, atomically: ffmpeg (from
    imageio-ffmpeg) builds one palette for the whole animation (palettegen,
    stats of the frame differences) and maps every frame onto it with an
    ordered dither, so colours do not flicker between frames and flat areas
    compress well. ``width``: scale to this width (Lanczos), even height."""
    frames = iter(frames)
    first = next(frames)
    h, w = first.shape[:2]
    out_w = min(width or w, w)
    out_h = max(2, int(round(h * out_w / w / 2)) * 2)
    chain = (f"scale={out_w}:{out_h}:flags=lanczos,split[a][b];[a]palettegen=stats_mode=diff[p];"
             f"[b][p]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle")
    args = ["-filter_complex", chain, "-loop", "0", "-f", "gif"]
    _ffmpeg(path, args, itertools.chain([first], frames), (w, h), fps)
    return out_w, out_h
