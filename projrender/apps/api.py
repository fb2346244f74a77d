"""The Python API: what the CLI does, for notebooks and scripts.

    import projrender
    result = projrender.render("configs/transition.yaml", frames="0:12")
    result.manifest["frames"][3]["cameras"]["primary"]["clip_from_eye"]
    projrender.frame("configs/transition.yaml", 60)            # (H, W, 3) uint8, writes nothing
    projrender.frame({"cameras": {"primary": {"eye": [0, 0, 5]}}, "scene": ...}, 0)

A config is a path to a YAML file or a mapping holding what such a file
holds (mesh paths then start at the working directory). ``render`` writes
exactly what ``projrender render`` writes (the CLI is a thin layer over it);
``frame`` renders one frame in memory, equal to the PNG ``render`` would
write. In Jupyter both results display themselves: a frame as a PNG, a
render as its animation (an HTML5 video) or its first frame.
"""

from __future__ import annotations

import base64
import json
import numbers
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import options
from ..batch.selection import parse_frames, parse_shard
from ..batch.sweep import Summary, render_sweep
from ..errors import ConfigError
from ..output.folder import output_lock, prepare_output
from ..output.images import encode_srgb, write_png
from ..pipeline.jobs import Job, job_from_dict, load_job
from ..pipeline.renderer import check_finite, render_frame
from ..products.figure import render_figure
from ..schema.config import Config

#: Largest animation embedded in a notebook as a data URL (bigger ones are
#: linked by path: a notebook should not carry tens of megabytes).
MAX_EMBEDDED_VIDEO_BYTES = 20 << 20


def load(config: str | Path | Mapping, out: str | Path | None = None, threads: int | None = None) -> Job:
    """The validated sweep of ``config`` (a YAML path or a mapping); ConfigError if it is bad."""
    threads = options.threads(threads)
    if isinstance(config, Mapping):
        return job_from_dict(dict(config), _path(out, "out"), Path("."), "<mapping>", threads)
    return load_job(_path(config, "config"), _path(out, "out"), threads)


def _path(value, name: str) -> Path | None:
    """A path argument (str or os.PathLike), or None; TypeError for anything else."""
    if value is None:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name}: must be a path (str or os.PathLike), got {type(value).__name__}")
    return Path(value)


def _selection(frames, count: int) -> list[int] | None:
    """None (all), 'A:B[:S]' or 'K' (as --frames), an int, or an iterable of ints;
    TypeError for other types (a bool, a float), ConfigError for frames not in the sweep."""
    if frames is None:
        return None
    if isinstance(frames, str):
        return parse_frames(frames, count)
    picks = [frames] if isinstance(frames, numbers.Integral) and not isinstance(frames, bool) else frames
    if not isinstance(picks, Iterable):
        raise TypeError(f"frames: must be 'A:B[:S]', a frame number or frame numbers, got {type(frames).__name__}")
    chosen = [options.whole(k, "frames", -(2 ** 63), 2 ** 63) for k in picks]
    bad = [k for k in chosen if not 0 <= k < count]
    if bad or not chosen:
        raise ConfigError(f"frames: {bad[0] if bad else 'nothing'} is not a frame of the sweep (0 to {count - 1})")
    return chosen


def _shard(shard) -> tuple[int, int] | None:
    """None, 'K/N' or (K, N) with 1 <= K <= N."""
    if shard is None:
        return None
    if isinstance(shard, str):
        return parse_shard(shard)
    if not isinstance(shard, (tuple, list)) or len(shard) != 2:
        raise TypeError(f"shard: must be 'K/N' or (K, N), got {type(shard).__name__}")
    n = options.whole(shard[1], "shard N", 1, 2 ** 31)
    return options.whole(shard[0], "shard K", 1, n), n


class Progress:
    """A progress reporter for render(): one bar on a terminal (frames done,
    rate, ETA), plain lines at most every LOG_SECONDS in a log, nothing if quiet."""

    LOG_SECONDS = 10.0
    WIDTH = 30

    def __init__(self, label: str, quiet: bool = False, stream=None):
        self.label, self.quiet = label, quiet
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = self.first = None
        self.last_line = 0.0

    def __call__(self, done: int, total: int) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if self.start is None:
            self.start, self.first = now, done  # frames already on disk do not count towards the rate
        rate = (done - self.first) / (now - self.start) if now > self.start and done > self.first else 0.0
        eta = (total - done) / rate if rate > 0 else None
        text = f"{done}/{total} frames, {rate:.2f} frames/s, ETA {_clock(eta)}"
        if self.tty:
            filled = int(self.WIDTH * done / max(total, 1))
            bar = "#" * filled + "." * (self.WIDTH - filled)
            self.stream.write(f"\r{self.label} [{bar}] {text}" + ("\n" if done == total else ""))
            self.stream.flush()
        elif done == total or now - self.last_line >= self.LOG_SECONDS or done == self.first:
            self.stream.write(f"{self.label}: {text}\n")
            self.stream.flush()
            self.last_line = now


def _clock(seconds) -> str:
    if seconds is None:
        return "--:--"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m}:{s:02d}"


@dataclass
class Rendered:
    """What render() made: the output folder, the manifest (as a dict), the
    frame PNGs on disk (in index order) and the run's summary (None for a
    figure-only run)."""

    out_dir: Path
    manifest: dict
    frames: list[Path]
    config: Config | None = None  # the validated config
    summary: Summary | None = None
    figure: Path | None = None
    animations: dict = field(default_factory=dict)

    def _repr_html_(self) -> str:
        mp4 = self.animations.get("mp4")
        if mp4 is not None:
            path = self.out_dir / mp4["file"]
            if path.stat().st_size <= MAX_EMBEDDED_VIDEO_BYTES:
                src = "data:video/mp4;base64," + base64.b64encode(path.read_bytes()).decode()
            else:
                src = path.as_posix()
            return (f"<video controls loop width='{mp4['width']}' src='{src}'>"
                    f"{len(self.frames)} frames in {self.out_dir}</video>")
        shown = self.figure or (self.frames[0] if self.frames else None)
        if shown is None:
            return f"<p>nothing rendered in {self.out_dir}</p>"
        data = base64.b64encode(shown.read_bytes()).decode()
        return f"<img src='data:image/png;base64,{data}' alt='{shown.name}'>"


def render(config: str | Path | Mapping, out: str | Path | None = None, frames=None, workers: int | None = None,
           quiet: bool = True, *, shard: tuple[int, int] | str | None = None, threads: int | None = None,
           executor: str | None = None, scheduler: str | None = None, force: bool = False, wait: bool = False,
           figure_only: bool = False, progress: Callable[[int, int], None] | None = None,
           allow_scheduler_from_config: bool = False) -> Rendered:
    """Render the sweep of ``config`` into ``out`` (default: output.dir, or
    outputs/<name>), resuming: frames already done are kept. ``frames``: None
    (all), 'A:B[:S]', an int or an iterable of ints; ``shard``: (K, N) or
    'K/N'. Writes exactly what ``projrender render`` writes and raises what
    it reports (projrender.ConfigError for bad input; projrender.WorkerDied,
    OSError (projrender.WriteError for a failed write), projrender.NonFiniteColour,
    KeyboardInterrupt (projrender.Interrupted when a sweep stopped)). ``quiet=False`` shows
    progress on stderr. Every argument is checked (``projrender.options``)
    before anything is created. A config's ``scheduler`` is used only with
    ``allow_scheduler_from_config`` (``batch.sweep.SCHEDULER_FROM_CONFIG`` says why)."""
    workers, executor = options.workers(workers), options.executor(executor)
    scheduler = options.text(scheduler, "scheduler")
    for name, value in (("quiet", quiet), ("force", force), ("wait", wait), ("figure_only", figure_only),
                        ("allow_scheduler_from_config", allow_scheduler_from_config)):
        options.flag(value, name)
    part = _shard(shard)
    job = load(config, out, threads)
    chosen = _selection(frames, len(job.frames))
    label = "--out" if out is not None else ("output.dir" if job.config.output.dir else "output folder")
    if figure_only:
        if job.config.figure is None:
            raise ConfigError(f"{job.source}: --figure: the config has no figure section")
        prepare_output(job.out_dir, label)
        with output_lock(job.out_dir, wait=wait):
            path = render_figure(job).path
        return Rendered(job.out_dir, {}, [], job.config, None, path)
    summary = render_sweep(job, frames=chosen, shard=part, workers=workers, executor=executor, scheduler=scheduler,
                           threads=threads, force=force, wait=wait, out_label=label,
                           progress=progress or Progress(f"rendering {job.config.name}", quiet),
                           allow_scheduler_from_config=allow_scheduler_from_config)
    manifest = json.loads(summary.manifest.read_text()) if summary.manifest is not None else {}
    paths = [job.out_dir / e["files"]["frame"] for e in manifest.get("frames", [])]
    return Rendered(job.out_dir, manifest, paths, job.config, summary, summary.figure, summary.animations)


class FrameImage(np.ndarray):
    """An (H, W, 3) sRGB image (uint8, or uint16 for ``output.bit_depth: 16``)
    that shows itself in Jupyter (``_repr_png_``); otherwise a plain array."""

    def _repr_png_(self) -> bytes:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "frame.png"
            write_png(path, np.asarray(self))
            return path.read_bytes()


def frame(config: str | Path | Mapping, k: int = 0, panel: str | None = None,
          threads: int | None = None) -> FrameImage:
    """Frame ``k`` of the sweep (or one ``panel`` of it, by its name in
    ``panels``), rendered in memory and encoded as the PNG would be: equal
    to the decoded ``frames/frame_K.png`` (or ``panels/NAME/frame_K.png``).
    Writes nothing. TypeError for a ``k`` that is not a whole number (a
    float, a bool) or a ``panel`` that is not a string."""
    options.whole(k, "k", -(2 ** 63), 2 ** 63)
    panel = options.text(panel, "panel")
    job = load(config, None, threads)
    (k,) = _selection(int(k), len(job.frames))
    rendered = render_frame(job, k)
    check_finite(rendered)
    if panel is None:
        pixels = rendered.image
    elif panel in rendered.panels:
        pixels = rendered.panels[panel]
    else:
        raise ConfigError(f"panel: no panel named {panel!r} (panels: {', '.join(rendered.panels)})")
    return encode_srgb(pixels, job.config.output.bit_depth).view(FrameImage)

