"""ffmpeg (imageio-ffmpeg's binary) fed frames through a pipe, and several
encoders fed from one read of the frames (``encode_together``).

The animation formats (``formats/mp4.py``, ``formats/gif.py``) give the
ffmpeg arguments; the pipe writes the file atomically and checks ffmpeg's
exit status.
"""

from __future__ import annotations

import queue
import subprocess
import threading
from pathlib import Path

import numpy as np

from .atomic import atomic_path, write_error


def even(frame: np.ndarray) -> np.ndarray:
    """Pad to even width and height by repeating the last row/column (yuv420p
    halves the chroma resolution, so H.264 needs both even)."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if (h % 2 or w % 2) else frame


def pipe(path: Path, args: list[str], frames, size: tuple[int, int], fps: float) -> None:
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
            raise write_error(path, reason=err.splitlines()[-1] if err else f"ffmpeg exited with {status}")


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
