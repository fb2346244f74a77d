"""``mp4``: H.264 in MP4 (yuv420p, odd sizes padded to even, CRF 18,
faststart), encoded by imageio-ffmpeg's ffmpeg with x264's PRESET, its
colour converted and tagged BT.709 (COLOURS)."""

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

#: swscale's flags for the RGB -> Y'CbCr 4:2:0 conversion: Lanczos for the
#: halved chroma planes (on the bench's frames, decoded as players do, 1%
#: less RMS error than swscale's bicubic default and 10% less than
#: bilinear; on hard colour edges as good as averaging) with exact rounding.
SWSCALE_FLAGS = "lanczos+accurate_rnd"
#: Where the conversion puts each chroma sample: the centre of its 2x2 luma
#: block (swscale's 4:2:0 default, in its 1/256 units), tagged so, because
#: H.264 takes "left" (co-sited with the block's left column) when untagged.
CHROMA_POSITION, CHROMA_LOCATION = 128, "center"
#: BT.709 tags, each as the filter graph's frame property and as the encoder's
#: option (older ffmpeg takes the options only, newer the frames' properties):
#: primaries, transfer, matrix and TV (limited) range, 16-235 luma.
_BT709_FRAMES = "setparams=color_primaries=bt709:color_trc=bt709:colorspace=bt709:range=tv"
_BT709_TAGS = ["-color_primaries", "bt709", "-color_trc", "bt709", "-colorspace", "bt709", "-color_range", "tv",
               "-chroma_sample_location", CHROMA_LOCATION]
#: The colour pipelines ``encode`` offers: ffmpeg arguments placed before the
#: encoder's. "bt709", the default: the conversion itself with BT.709's matrix
#: into TV range (swscale converts with BT.601's unless told) and the stream
#: tagged so that players decode it with the same. "untagged": ffmpeg's
#: defaults, as before issue 23 (BT.601's matrix, no tags, so players guess;
#: kept for the bench's mp4 colour chart).
COLOURS = {
    "bt709": ["-vf", f"scale=out_color_matrix=bt709:out_range=tv:flags={SWSCALE_FLAGS}:"
                     f"out_h_chr_pos={CHROMA_POSITION}:out_v_chr_pos={CHROMA_POSITION},format=yuv420p,"
                     f"{_BT709_FRAMES}", *_BT709_TAGS],
    "untagged": [],
}
#: The default colour pipeline.
COLOUR = "bt709"


def encode(path: Path, frames, fps: float, preset: str = PRESET, crf: int = CRF,
           colour: str = COLOUR) -> tuple[int, int]:
    """Encode (H, W, 3) uint8 sRGB frames as H.264 MP4, atomically, with x264's
    ``preset`` and constant rate factor ``crf``, converted and tagged by the
    ``colour`` pipeline (one of COLOURS). Returns the encoded (width, height)."""
    frames = iter(frames)
    first = even(next(frames))
    h, w = first.shape[:2]
    args = [*COLOURS[colour], "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", str(crf),
            "-preset", preset, "-movflags", "+faststart", "-f", "mp4"]
    pipe(path, args, itertools.chain([first], map(even, frames)), (w, h), fps)
    return w, h


class MP4:
    """The MP4 animation format (see ``formats``): its settings are what it
    encodes with, and what the manifest records."""

    suffix = ".mp4"

    def __init__(self):
        self.settings = {"crf": CRF, "preset": PRESET, "colour": COLOUR}

    def write(self, path: Path, frames, output) -> tuple[int, int]:
        return encode(path, frames, output.fps, self.settings["preset"], self.settings["crf"],
                      self.settings["colour"])


FORMAT = MP4()
