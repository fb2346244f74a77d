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
write. In Jupyter both results display themselves: a frame (and a crop of
it) as a PNG, while what is computed from a frame is a plain numpy array
(FrameImage); a render as its animation (an HTML5 video), figure or first
frame, with a caption, and as a few lines of text (Rendered).
"""

from __future__ import annotations

import base64
import functools
import html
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
from ..output.images import write_png
from ..pipeline.jobs import Job, job_from_dict, load_job
from ..pipeline.renderer import encode_frame, panel_pixels, render_frame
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

    def __repr__(self) -> str:
        """A few lines: the folder, the frames on disk, the products and this
        run's counts (the manifest, config and summary are attributes)."""
        lines = [f"Rendered({self.out_dir.as_posix()!r})", f"  frames: {self._frames_text()}"]
        products = self._products()
        lines.append("  products: " + (", ".join(self._name(p) for p in products) if products else "none"))
        s = self.summary
        if s is not None:
            warned = f"; {len(s.warnings)} warning{'s' if len(s.warnings) != 1 else ''} (.summary.warnings)" \
                if s.warnings else ""
            lines.append(f"  this run: {s.rendered} rendered, {s.skipped} already done, in {s.seconds:.1f} s{warned}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        """The animation as an HTML5 video (embedded up to MAX_EMBEDDED_VIDEO_BYTES,
        else linked by path), or else the figure sheet or the first frame, then a
        line naming the folder, the frames and the products."""
        products = ", ".join(self._name(p) for p in self._products()) or "none"
        caption = (f"<p><code>{html.escape(self.out_dir.as_posix())}</code>: frames "
                   f"{html.escape(self._frames_text())}; products {html.escape(products)}</p>")
        mp4 = self.animations.get("mp4")
        video = self.out_dir / mp4["file"] if mp4 is not None else None
        if video is not None and video.is_file():
            if video.stat().st_size <= MAX_EMBEDDED_VIDEO_BYTES:
                src = "data:video/mp4;base64," + base64.b64encode(video.read_bytes()).decode()
            else:
                src = video.as_posix()
            return (f"<video controls loop width='{mp4['width']}' src='{html.escape(src)}'>"
                    f"{len(self.frames)} frames in {html.escape(self.out_dir.as_posix())}</video>" + caption)
        shown = next((p for p in (self.figure, *self.frames[:1]) if p is not None and p.is_file()), None)
        if shown is None:
            return caption
        data = base64.b64encode(shown.read_bytes()).decode()
        return f"<img src='data:image/png;base64,{data}' alt='{html.escape(shown.name)}'>" + caption

    def _frames_text(self) -> str:
        """The frames on disk: '3 of 6 on disk (frames/frame_0000.png ... frames/frame_0002.png)'."""
        total = self.manifest.get("frame_count")
        if total is None and not self.frames:
            return "none (a figure-only run)" if self.summary is None else "none"
        text = f"{len(self.frames)} of {total} on disk" if total is not None else f"{len(self.frames)} on disk"
        if self.frames:
            first, last = self._name(self.frames[0]), self._name(self.frames[-1])
            text += f" ({first})" if len(self.frames) == 1 else f" ({first} ... {last})"
        return text

    def _products(self) -> list[Path]:
        """The run's product files as the CLI lists them (animations, the figure
        and its vector files, the explorer page, the manifest); a figure-only run's figure."""
        if self.summary is not None:
            return list(self.summary.products)
        return [self.figure] if self.figure is not None else []

    def _name(self, path: Path) -> str:
        """``path`` from the output folder (as given when it is outside it)."""
        try:
            return path.relative_to(self.out_dir).as_posix()
        except ValueError:
            return path.as_posix()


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


#: What a FrameImage holds while it is a picture, and so while it stays one:
#: (height, width, channels), at least one pixel, RGB or RGBA, in one of the
#: PNG sample types (uint16: a frame of ``output.bit_depth: 16``).
PICTURE_CHANNELS = (3, 4)
PICTURE_DTYPES = (np.dtype(np.uint8), np.dtype(np.uint16))

#: The ndarray methods that make an array out of a frame without a ufunc (views,
#: reorderings, index and dtype changes): what they return stays a FrameImage
#: only while it is a picture of the frame's dtype (FrameImage's docstring).
ARRAY_METHODS = ("astype", "view", "reshape", "ravel", "flatten", "squeeze", "transpose", "swapaxes",
                 "repeat", "take", "compress", "choose", "diagonal", "dot", "trace",
                 "argmax", "argmin", "argsort", "argpartition")


def is_picture(array: np.ndarray) -> bool:
    """Whether ``array`` is an image a notebook can show as it is: (H, W, 3|4)
    with H, W >= 1, uint8 or uint16 (PICTURE_CHANNELS, PICTURE_DTYPES)."""
    return (array.ndim == 3 and array.shape[0] > 0 and array.shape[1] > 0
            and array.shape[2] in PICTURE_CHANNELS and array.dtype in PICTURE_DTYPES)


class FrameImage(np.ndarray):
    """An (H, W, 3) sRGB image (uint8, or uint16 for ``output.bit_depth: 16``)
    that shows itself in Jupyter (``_repr_png_``); otherwise a plain array.

    It stays a FrameImage only while it is still the picture: what moves or
    copies whole pixels without computing them (a crop, ``image[::2, ::2]``,
    a flip, ``np.rot90``, ``image.transpose(1, 0, 2)``, ``image.copy()``) is
    a FrameImage when it is (h, w, 3|4), h, w >= 1, of the frame's dtype, and
    so is the frame after an in-place change (``image //= 2``). Everything
    else is a plain ``numpy.ndarray`` or numpy scalar, which a notebook shows
    as text: arithmetic, comparisons and reductions (every ufunc:
    ``image.mean()``, ``image // 2``, ``image > 0``), dtype changes
    (``image.astype(int)``) and any other shape (``image[..., 0]``,
    ``image.mean(axis=2)``, ``np.stack([image, image])``). A uint8 array of
    that shape shows as a picture through ``array.view(FrameImage)``."""

    def __array_ufunc__(self, ufunc, method, *inputs, out=None, **kwargs):
        """Every ufunc computes on plain arrays (NEP 13) and so returns them;
        an in-place operation (``out=``) returns its own outputs (``image += 1``
        leaves ``image`` a FrameImage)."""
        inputs = tuple(np.asarray(x) if isinstance(x, FrameImage) else x for x in inputs)
        if out is not None:
            kwargs["out"] = tuple(np.asarray(o) if isinstance(o, FrameImage) else o for o in out)
        results = getattr(ufunc, method)(*inputs, **kwargs)
        if out is None or method == "at":
            return results
        results = results if isinstance(results, tuple) else (results,)
        kept = tuple(r if o is None else o for r, o in zip(results, out))
        return kept[0] if len(kept) == 1 else kept

    def __array_function__(self, func, types, args, kwargs):
        """numpy's functions as for any array (NEP 18), then the rule above on
        what they return (a flip is a picture, a stack is not)."""
        return _kept(super().__array_function__(func, types, args, kwargs), self)

    def __getitem__(self, key):
        return _kept(super().__getitem__(key), self)

    @property
    def T(self):
        return _kept(super().T, self)

    if hasattr(np.ndarray, "mT"):  # numpy 2
        @property
        def mT(self):
            return _kept(super().mT, self)

    def _repr_png_(self) -> bytes | None:
        """The picture as PNG bytes; None (no picture: the notebook shows the
        text) for an array that is not one (``is_picture``)."""
        import tempfile

        if not is_picture(self):
            return None
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "frame.png"
            write_png(path, np.ascontiguousarray(self))
            return path.read_bytes()


def _kept(result, like: FrameImage):
    """``result`` of an operation on ``like``: a FrameImage only if it is one
    and still a picture of ``like``'s dtype, else the same data as a plain array."""
    if isinstance(result, FrameImage) and not (result.dtype == like.dtype and is_picture(result)):
        return np.asarray(result)
    return result


def _keeping_pictures(name: str):
    """ndarray's method ``name``, its result passed through ``_kept``."""
    method = getattr(np.ndarray, name)

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        return _kept(method(self, *args, **kwargs), self)
    return wrapper


for _name in ARRAY_METHODS:
    setattr(FrameImage, _name, _keeping_pictures(_name))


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
    if panel is not None and panel not in rendered.panels:
        raise ConfigError(f"panel: no panel named {panel!r} (panels: {', '.join(rendered.panels)})")
    pixels = encode_frame(rendered, job.config.output.bit_depth)
    if panel is not None:
        pixels = np.ascontiguousarray(panel_pixels(rendered, pixels, panel))
    return pixels.view(FrameImage)

