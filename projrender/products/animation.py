"""The animations of a complete sweep: every format of ``output.animation``
(the output format registry's) encoded side by side from one read of the
frames, and encoded again only when a frame, a file or a setting changed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..drawing import arrange
from ..drawing.text import text_size_px
from ..pipeline.jobs import Job
from ..output import manifest
from ..output.ffmpeg import encode_together
from ..output.formats import ANIMATIONS
from ..output.images import read_image
from ..output.staging import staged_files
from ..schema.config import Config


def file_name(name: str, fmt: str) -> str:
    """The animation file of format ``fmt`` for a job called ``name``."""
    return f"{name}{ANIMATIONS.get(fmt).suffix}"


def frames_8bit(out_dir: Path, entries: list[dict]):
    for e in entries:
        pixels, _ = read_image(out_dir / e["files"]["frame"])
        if pixels.dtype == np.uint16:
            pixels = ((pixels.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
        yield pixels[..., :3]


def animation_settings(digest: str, output) -> dict:
    """What the animations depend on besides the frames (the config digest,
    the output section's fps and gif_width, each format's encoder settings):
    a change encodes them again."""
    settings = {"digest": digest, "fps": output.fps, "gif_width": output.gif_width}
    for name, fmt in ANIMATIONS.items():
        if fmt.settings:
            settings[name] = dict(fmt.settings)
    return settings


def animate(out_dir: Path, entries: list[dict], formats, output, name: str) -> dict:
    """Encode the frames (in index order) in each of ``formats`` beside them,
    the encoders side by side on one read of the frames (``encode_together``).
    ``output``: the output section (fps, gif_width). Returns {format: {"file",
    "width", "height", "bytes", "frames", "fps"}}."""
    paths = {fmt: Path(out_dir) / file_name(name, fmt) for fmt in formats}
    with staged_files(paths.values()) as staged:  # all the formats replace the old files together
        writers = {fmt: (lambda frames, fmt=fmt: ANIMATIONS.get(fmt).write(staged[paths[fmt]], frames, output))
                   for fmt in formats}
        sizes = encode_together(writers, frames_8bit(Path(out_dir), entries))
    return {fmt: {"file": paths[fmt].name, "width": sizes[fmt][0], "height": sizes[fmt][1],
                  "bytes": paths[fmt].stat().st_size, "frames": len(entries), "fps": output.fps} for fmt in formats}


def current_animations(job: Job, entries: list[dict], manifest_path: Path, changed: bool) -> dict:
    """The animations of a complete sweep, encoded again only if a frame was
    rendered, a file is missing, or the settings changed since the manifest."""
    out = job.config.output
    previous = (manifest.checked(manifest_path) or {}).get("animations") or {}
    settings = animation_settings(job.digest, out)
    current = {fmt: a for fmt, a in previous.items()
               if fmt in out.animation and isinstance(a, dict) and a.get("settings") == settings
               and a.get("file") == file_name(job.config.name, fmt) and (job.out_dir / a["file"]).is_file()}
    todo = list(out.animation) if changed else [f for f in out.animation if f not in current]
    if todo:
        made = animate(job.out_dir, entries, todo, out, job.config.name)
        for a in made.values():
            a["settings"] = settings
        current.update(made)
    return {fmt: current[fmt] for fmt in out.animation}


def gif_text_px(cfg: Config, gif_width: int) -> float:
    """The panel text's size (px) in a GIF ``gif_width`` wide: the frames'
    text size scaled with the frame. A GIF is a preview: its text is not
    rendered again at its size."""
    _, cols = arrange.grid_shape(len(cfg.panels), cfg.layout)
    frame_width = cols * cfg.image.width
    labels = cfg.overlay.in_px(cfg.image.dpi).labels
    return text_size_px(cfg.image.height, labels.size, labels.min_text) * min(1.0, gif_width / frame_width)
