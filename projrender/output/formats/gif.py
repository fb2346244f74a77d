"""``gif``: a looping GIF preview, scaled to ``output.gif_width``, one palette
for the whole animation."""

from __future__ import annotations

import itertools
from pathlib import Path

from ..ffmpeg import pipe


def encode(path: Path, frames, fps: float, width: int | None = None) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 frames as a looping GIF, atomically: ffmpeg (from
    imageio-ffmpeg) builds one palette for the whole animation (palettegen,
    stats of the frame differences) and maps every frame onto it with an
    ordered dither, so colours do not flicker between frames and flat areas
    compress well. ``width``: scale to this width (Lanczos), even height.
    Returns the encoded (width, height)."""
    frames = iter(frames)
    first = next(frames)
    h, w = first.shape[:2]
    out_w = min(width or w, w)
    out_h = max(2, int(round(h * out_w / w / 2)) * 2)
    chain = (f"scale={out_w}:{out_h}:flags=lanczos,split[a][b];[a]palettegen=stats_mode=diff[p];"
             f"[b][p]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle")
    args = ["-filter_complex", chain, "-loop", "0", "-f", "gif"]
    pipe(path, args, itertools.chain([first], frames), (w, h), fps)
    return out_w, out_h


class GIF:
    """The GIF animation format (see ``formats``); its size is ``output.gif_width``."""

    suffix = ".gif"
    settings = None  # fixed filters; the width is the output section's gif_width

    def write(self, path: Path, frames, output) -> tuple[int, int]:
        return encode(path, frames, output.fps, output.gif_width)


FORMAT = GIF()
