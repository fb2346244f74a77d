"""``mp4``: H.264 in MP4 (yuv420p, odd sizes padded to even, CRF 18,
faststart), encoded by imageio-ffmpeg's ffmpeg with x264's PRESET."""

from __future__ import annotations

import itertools
from pathlib import Path

from ..ffmpeg import even, pipe

#: x264 constant rate factor: 18 is visually lossless for flat-shaded figures.
CRF = 18
#: x264's speed preset, from the bench's mp4 chart (48 frames of 960x540:
#: the smallest file of every preset up to "slow", in half the time of x264's
#: default "medium"). On the main job's 120 frames of 1920x540: 2.5 s of CPU
#: against medium's 5.0, a 3% smaller file, 0.24 dB less PSNR (33.16 against
#: 33.40 dB, which the 4:2:0 chroma of thin lines caps for every preset).
PRESET = "veryfast"
#: The x264 presets, fastest first (the bench's mp4 category measures them).
PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow")


def encode(path: Path, frames, fps: float, preset: str = PRESET, crf: int = CRF) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 sRGB frames as H.264 MP4, atomically, with x264's
    ``preset`` and constant rate factor ``crf``. Returns the encoded (width, height)."""
    frames = iter(frames)
    first = even(next(frames))
    h, w = first.shape[:2]
    args = ["-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", str(crf), "-preset", preset,
            "-movflags", "+faststart", "-f", "mp4"]
    pipe(path, args, itertools.chain([first], map(even, frames)), (w, h), fps)
    return w, h


class MP4:
    """The MP4 animation format (see ``formats``): its settings are what it
    encodes with, and what the manifest records."""

    suffix = ".mp4"

    def __init__(self):
        self.settings = {"crf": CRF, "preset": PRESET}

    def write(self, path: Path, frames, output) -> tuple[int, int]:
        return encode(path, frames, output.fps, self.settings["preset"], self.settings["crf"])


FORMAT = MP4()
