"""The frame's last pass: parts laid into the encoded frame, encoded and
checked for NaN and inf at once (issue 24, "memory passes fused").

Expectations are written out here: the sRGB curve in closed form, the
table index rule (clip, times 65535, plus a half, truncated), the layout by
slicing, the non-finite parts by ``np.isfinite``.
"""

from __future__ import annotations

import numpy as np
import pytest

from projrender.drawing import pixelops
from projrender.output import images


def srgb8_by_hand(linear: np.ndarray) -> np.ndarray:
    """uint8 sRGB of linear values as the 16-bit table does it, NaN as 0."""
    x = np.nan_to_num(np.asarray(linear, np.float64), nan=0.0, posinf=1.0, neginf=0.0)
    i = np.floor(np.clip(x, 0.0, 1.0).astype(np.float32) * np.float32(65535) + np.float32(0.5))
    v = i / 65535.0
    curve = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    return np.round(curve * 255.0).astype(np.uint8)


def parts_and_size(rng, nan_in=()):
    """Two 5x7 panels side by side and a 3x14 strip under them; NaN/inf in ``nan_in``."""
    parts = [(0, 0, rng.random((5, 7, 3), dtype=np.float32) * 1.2 - 0.1),
             (7, 0, rng.random((5, 7, 3), dtype=np.float32)),
             (0, 5, rng.random((3, 14, 3), dtype=np.float32))]
    for i in nan_in:
        parts[i][2][1, 2, 0] = np.nan
        parts[i][2][2, 3, 2] = np.inf
    return parts, (8, 14)


@pytest.mark.parametrize("nan_in", [(), (1,), (0, 2)])
def test_encoded_parts_equal_the_layout_encoded_by_hand_and_name_the_non_finite_parts(nan_in):
    parts, size = parts_and_size(np.random.default_rng(7), nan_in)
    encoded, bad = images.encode_parts(parts, size)
    expected = np.zeros(size + (3,), np.uint8)
    expected[0:5, 0:7] = srgb8_by_hand(parts[0][2])
    expected[0:5, 7:14] = srgb8_by_hand(parts[1][2])
    expected[5:8, 0:14] = srgb8_by_hand(parts[2][2])
    assert encoded.dtype == np.uint8 and encoded.shape == (8, 14, 3)
    np.testing.assert_array_equal(encoded, expected)
    assert bad == [i for i, (_, _, p) in enumerate(parts) if not np.isfinite(p).all()] == list(nan_in)


def test_gaps_between_parts_stay_black_and_16_bits_take_the_same_layout():
    rng = np.random.default_rng(3)
    parts = [(0, 0, rng.random((4, 4, 3), dtype=np.float32)), (4, 0, rng.random((4, 4, 3), dtype=np.float32)),
             (0, 4, rng.random((4, 4, 3), dtype=np.float32))]  # a 2x2 grid of three: one cell empty
    encoded, bad = images.encode_parts(parts, (8, 8))
    assert bad == [] and not encoded[4:, 4:].any() and encoded[:4, :4].all()
    wide, bad16 = images.encode_parts(parts, (8, 8), bit_depth=16)
    composed = np.zeros((8, 8, 3), np.float32)
    for x, y, p in parts:
        composed[y:y + 4, x:x + 4] = p
    v = composed.astype(np.float64)
    by_hand = np.round(np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055) * 65535).astype(np.uint16)
    assert wide.dtype == np.uint16 and bad16 == []
    np.testing.assert_array_equal(wide, by_hand)


def test_a_part_outside_the_frame_is_refused():
    out = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(ValueError, match="not inside a frame"):
        pixelops.encode_into(np.zeros((2, 3, 3), np.float32), np.zeros(4, np.uint8), out, 2, 0)


def test_a_written_frame_is_its_panels_and_strip_laid_out(tmp_path):
    """write_frame's PNG against the frame's own arrays, laid out here: two
    panels in a row and the label strip under them."""
    from projrender.output.images import read_image
    from projrender.pipeline import renderer, write
    from projrender.pipeline.jobs import job_from_dict
    from projrender.pipeline.records import frame_files
    from test_label_plan import railway

    raw = railway(frames=3, width=200, height=112)  # the label plan's own case of a strip
    raw["scene"]["objects"].append({"shape": "box", "size": [60, 40, 0.2], "center": [0, 0, -12],
                                    "color": [0.5, 0.3, 0.2]})
    job = job_from_dict(raw, tmp_path / "out")
    frame = renderer.render_frame(job, 1)
    names = list(frame.panels)
    assert len(names) == 2 and frame.strip is not None
    job.out_dir.mkdir(parents=True, exist_ok=True)
    write.write_frame(job, frame)
    png, _ = read_image(job.out_dir / frame_files(job.config, len(job.frames), 1)["frame"])
    assert png.shape == (112 + frame.strip[1], 400, 3)
    np.testing.assert_array_equal(png[:112, :200], srgb8_by_hand(frame.panels[names[0]]))
    np.testing.assert_array_equal(png[:112, 200:], srgb8_by_hand(frame.panels[names[1]]))
    np.testing.assert_array_equal(png[112:], srgb8_by_hand(frame.parts[-1][2]))
