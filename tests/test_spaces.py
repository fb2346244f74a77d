"""maths.spaces against values worked out by hand: raster <-> ndc (report
eq. 3), the homogeneous divide, the sRGB transfer function (IEC 61966-2-1),
and float64 arithmetic whatever the input's type."""

import numpy as np
import pytest

from projrender.maths import spaces, vanishing

W, H = 8, 6


def test_raster_corners_and_centres_map_to_the_ndc_worked_out_by_hand():
    px = np.array([[0.0, 0.0], [8.0, 6.0], [0.5, 0.5], [4.0, 3.0], [6.0, 1.5]])
    ndc = np.array([[-1.0, 1.0], [1.0, -1.0], [-0.875, 1.0 - 1.0 / 6.0], [0.0, 0.0], [0.5, 0.5]])
    np.testing.assert_allclose(spaces.ndc_from_raster(px, W, H), ndc, rtol=0, atol=1e-15)
    np.testing.assert_allclose(spaces.raster_from_ndc(ndc, W, H), px, rtol=0, atol=1e-15)
    # a point with depth (x_n, y_n, z_n): only x and y are mapped
    with_z = np.column_stack([ndc, np.linspace(-1, 1, len(ndc))])
    assert spaces.raster_from_ndc(with_z, W, H).shape == (len(ndc), 2)


def test_integer_and_float32_inputs_are_computed_in_float64():
    """Integers and float32 values are exact in float64; the maps must do
    float64 arithmetic on them (float32 arithmetic is off by ~1e-7)."""
    assert spaces.ndc_from_raster(np.array([[3, 2]]), W, H).tolist() == [[-0.25, 1.0 - 4.0 / 6.0]]
    x32 = np.array([[0.1, 0.3]], np.float32)
    x, y = (float(v) for v in x32[0])
    got = spaces.raster_from_ndc(x32, 1920, 1080)
    assert got.dtype == np.float64
    assert got.tolist() == [[(x + 1.0) * 960.0, (1.0 - y) * 540.0]]


def test_transform_points_divides_by_the_homogeneous_w():
    # w = z: (x, y, z) -> (x / z, y / z, 1), after a translation by (1, 0, 0)
    m = np.array([[1.0, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 0]])
    got = spaces.transform_points(m, [[2.0, 4.0, 2.0], [-1.0, 3.0, 4.0]])
    np.testing.assert_array_equal(got, [[1.5, 2.0, 1.0], [0.0, 0.75, 1.0]])


#: IEC 61966-2-1's encoding of linear light: the segment's end, mid grey and
#: half, to the seven digits published (the 8-bit code 128 decodes to 0.2158605).
SRGB_PUBLISHED = [(0.0, 0.0), (0.0031308, 0.04045), (0.18, 0.4613561), (0.5, 0.7353570), (1.0, 1.0)]


@pytest.mark.parametrize("linear, encoded", SRGB_PUBLISHED)
def test_srgb_encoding_gives_the_published_values(linear, encoded):
    assert spaces.linear_to_srgb(linear) == pytest.approx(encoded, abs=1e-7)
    assert spaces.srgb_to_linear(encoded) == pytest.approx(linear, abs=1e-7)


def test_srgb_encoding_is_linear_up_to_the_segment_end_and_clips_outside_0_1():
    # at 0.0031308 exactly, the standard's linear branch (<=): 12.92 x
    assert spaces.linear_to_srgb(0.0031308) == 0.0031308 * 12.92
    assert spaces.linear_to_srgb(0.002) == 0.002 * 12.92
    assert spaces.srgb_to_linear(128 / 255) == pytest.approx(0.2158605, abs=5e-8)
    np.testing.assert_allclose(spaces.linear_to_srgb([-0.5, 2.0]), [0.0, 1.0], rtol=0, atol=1e-15)
    grid = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(spaces.srgb_to_linear(spaces.linear_to_srgb(grid)), grid, rtol=1e-12, atol=1e-15)


def test_float32_srgb_values_are_encoded_and_decoded_in_float64():
    c32 = np.array([0.1, 0.7, 0.02], np.float32)
    np.testing.assert_array_equal(spaces.linear_to_srgb(c32), spaces.linear_to_srgb(c32.astype(np.float64)))
    np.testing.assert_array_equal(spaces.srgb_to_linear(c32), spaces.srgb_to_linear(c32.astype(np.float64)))


def test_srgb_decoding_is_linear_up_to_its_segment_end():
    assert spaces.srgb_to_linear(0.04045) == 0.04045 / 12.92  # the standard's <=
    assert spaces.srgb_to_linear(0.02) == 0.02 / 12.92


#: maths.vanishing's functions of a homogeneous point or line, with an
#: argument that float32 arithmetic rounds differently from float64.
VANISHING_OF_A_POINT = [
    lambda p: vanishing.at_infinity(p),
    lambda p: vanishing.point_pixel(p, 1920, 1080),
    lambda p: vanishing.image_direction(p, 1920, 1080),
    lambda p: vanishing.line_at_infinity(p),
    lambda p: vanishing.line_in_pixels(p, 1920, 1080),
]


@pytest.mark.parametrize("fn", VANISHING_OF_A_POINT)
def test_vanishing_maths_on_float32_points_is_the_float64_maths_of_their_values(fn):
    p32 = np.array([0.1, 0.3, 0.7], np.float32)
    got, want = fn(p32), fn(p32.astype(np.float64))
    assert np.asarray(got).dtype == np.asarray(want).dtype
    np.testing.assert_array_equal(got, want)


def test_vanishing_points_and_horizons_of_float32_cameras_are_float64():
    m32 = np.array([[1.3, 0.1, 0.2, 0.0], [0.0, 1.7, 0.3, 0.0], [0, 0, -1.0, -0.2], [0.1, 0.2, -1.0, 0.0]],
                   np.float32)
    d32 = np.array([0.3, 0.1, -0.7], np.float32)
    for fn in (vanishing.picture_block, lambda m: vanishing.vanishing_point_h(m, d32),
               lambda m: vanishing.horizon_h(m, d32)):
        got, want = fn(m32), fn(m32.astype(np.float64))
        assert got.dtype == np.float64
        np.testing.assert_array_equal(got, want)
