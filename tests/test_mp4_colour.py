"""The MP4's colour as players see it: the stream says BT.709 (primaries,
transfer, matrix) in TV range, read three ways (ffmpeg's report, the MP4's
``colr`` box, the H.264 VUI), and the frames decoded as those tags say are
as close to the frame PNGs as 4:2:0 chroma allows.

imageio-ffmpeg ships ffmpeg only (no ffprobe): the tags are read from
``ffmpeg -i``'s report, the file's bytes and ffmpeg's ``trace_headers``
bitstream filter. The 4:2:0 limit is the float64 round trip of the same
PNGs through 8-bit TV-range BT.709 Y'CbCr 4:2:0 alone
(``benchmarks.choices.yuv420_roundtrip``), not a measured number."""

import re
import struct
import subprocess

import imageio_ffmpeg
import numpy as np
import pytest

from benchmarks.choices import chart_rms, colour_chart, decode_as_player, error_levels, yuv420_roundtrip
from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.output import images
from projrender.output.ffmpeg import even
from projrender.output.formats import mp4 as mp4_format
from projrender.pipeline import jobs

FFMPEG = imageio_ffmpeg.get_ffmpeg_exe()
#: ISO/IEC 23091-2 (H.264's VUI, the MP4 colr box) codes: BT.709 for
#: primaries, transfer and matrix; chroma sited at the centre of its block.
CICP_BT709, CHROMA_LOC_CENTER = 1, 1
#: What x264 at CRF 18 may add to the 4:2:0 round trip's RMS error on
#: rendered frames (a factor: its share grows with the error there is to
#: code) and on flat patches (8-bit levels: there the round trip is exact
#: but for rounding).
CODEC_FACTOR, CODEC_LEVELS = 1.25, 1.5
#: What it may add to the mean error of a channel (8-bit levels; 0.33 in
#: blue measured, 1.3 in green for a BT.601 conversion tagged BT.709).
BIAS_LEVELS = 0.6

SATURATED = [
    {"shape": "plane", "size": [12, 12], "center": [0, -0.6, -1], "color": [0.5, 0.5, 0.5]},
    {"shape": "sphere", "radius": 0.8, "center": [-1.0, 0.3, 0], "color": [1.0, 0.05, 0.05]},
    {"shape": "box", "size": 0.9, "center": [1.0, -0.15, -0.5], "rotate": [0, 30, 0], "color": [0.05, 0.9, 0.1]},
    {"shape": "cylinder", "radius": 0.35, "height": 1.6, "center": [0, 0.2, -2], "color": [0.1, 0.2, 1.0]},
    {"shape": "torus", "radii": [0.45, 0.15], "center": [0.2, -0.4, 1.2], "color": [1.0, 0.8, 0.0]},
]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Four frames of saturated objects, two 160x90 panels, and their MP4
    (made by the sweep, as a user's is). Returns (frames (N, H, W, 3) uint8
    read from the frame PNGs, the MP4's path, its encoded (w, h))."""
    out = tmp_path_factory.mktemp("mp4")
    raw = scene_dict(SATURATED, width=160, height=90, frames=4,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}}, panels=["primary", "observer"],
                     cameras={"primary": {"eye": [0, 1.2, 6], "target": [0, 0, 0], "fov_y": 40, "near": 1, "far": 30},
                              "observer": {"eye": [7, 4, 9], "target": [0, 0, 0], "fov_y": 50}},
                     output={"animation": ["mp4"]})
    raw["scene"]["background"] = [0.05, 0.06, 0.2]
    batch_sweep.render_sweep(jobs.job_from_dict(raw, out))
    frames = np.stack([images.read_image(p)[0][..., :3] for p in sorted((out / "frames").glob("frame_*.png"))])
    h, w = even(frames[0]).shape[:2]
    return frames, out / "test.mp4", (w, h)


def ffmpeg_report_colour(path) -> tuple[str | None, list[str]]:
    """The range and the colour names of ffmpeg's ``-i`` line for the video
    stream, e.g. ``yuv420p(tv, bt709, progressive)``: ("tv", ["bt709"]); one
    name means primaries, transfer and matrix agree, else matrix/primaries/transfer;
    (None, []) for an untagged ``yuv420p(progressive)``."""
    text = subprocess.run([FFMPEG, "-hide_banner", "-i", str(path)], capture_output=True, text=True).stderr
    fields = re.search(r"Video: h264.*?yuv420p\(([^)]*)\)", text).group(1).split(", ")
    return (fields[0], fields[1].split("/")) if len(fields) > 2 else (None, [])


def tagged_matrix(path) -> str:
    """The matrix a player decodes the stream with: its tag, which must be TV range BT.709."""
    assert ffmpeg_report_colour(path) == ("tv", ["bt709"])
    return "bt709"


def colr_box(path) -> tuple[int, int, int, int]:
    """The MP4's ``colr`` box of type ``nclx``: (primaries, transfer, matrix, full range flag)."""
    data = path.read_bytes()
    at = data.index(b"colrnclx") + 8
    primaries, transfer, matrix = struct.unpack_from(">HHH", data, at)
    return primaries, transfer, matrix, data[at + 6] >> 7


def h264_vui(path) -> dict:
    """The SPS's VUI fields as ffmpeg's trace_headers bitstream filter prints them."""
    text = subprocess.run([FFMPEG, "-hide_banner", "-i", str(path), "-c:v", "copy", "-bsf:v", "trace_headers",
                           "-frames:v", "1", "-f", "null", "-"], capture_output=True, text=True).stderr
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"\] \d+\s+(\w+)\s+[01]+ = (\d+)", text)}


def test_the_stream_is_tagged_bt709_in_tv_range(sweep):
    _, path, _ = sweep
    assert ffmpeg_report_colour(path) == ("tv", ["bt709"])
    assert colr_box(path) == (CICP_BT709, CICP_BT709, CICP_BT709, 0)
    vui = h264_vui(path)
    assert (vui["colour_primaries"], vui["transfer_characteristics"], vui["matrix_coefficients"]) == (CICP_BT709,) * 3
    assert vui["video_full_range_flag"] == 0
    assert vui["chroma_sample_loc_type_top_field"] == vui["chroma_sample_loc_type_bottom_field"] == CHROMA_LOC_CENTER


def test_decoded_frames_are_within_the_420_limit_of_the_pngs(sweep):
    """Decoded as a player does with the stream's own tags, the MP4's frames
    are within CODEC_FACTOR of the error of 4:2:0 alone, and no channel is
    biased by more than BIAS_LEVELS beyond it."""
    frames, path, size = sweep
    decoded = decode_as_player(path, size, matrix=tagged_matrix(path))
    assert len(decoded) == len(frames)
    got = error_levels(decoded, frames)
    limit = error_levels(yuv420_roundtrip(np.stack([even(f) for f in frames])), frames)
    assert got["rms"] <= CODEC_FACTOR * limit["rms"], (got, limit)
    for channel in range(3):
        assert abs(got["bias_rgb"][channel]) <= abs(limit["bias_rgb"][channel]) + BIAS_LEVELS, (got, limit)


def test_saturated_colours_keep_their_values(tmp_path):
    """Flat patches of saturated and skin colours: inside them 4:2:0 loses
    nothing but rounding, so what the MP4 adds is the codec's alone and a
    wrong matrix shows whole (control: the untagged BT.601 stream of before
    issue 23, decoded as an HD player or browser guesses, as BT.709)."""
    chart = colour_chart()
    limit = chart_rms(yuv420_roundtrip(chart), chart)
    path = tmp_path / "chart.mp4"
    size = mp4_format.encode(path, chart, 24)
    assert chart_rms(decode_as_player(path, size, matrix=tagged_matrix(path)), chart) <= limit + CODEC_LEVELS
    before = tmp_path / "before.mp4"
    mp4_format.encode(before, chart, 24, colour="untagged")
    assert chart_rms(decode_as_player(before, size, matrix="bt709"), chart) > 4 * (limit + CODEC_LEVELS)
