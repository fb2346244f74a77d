"""The software rasteriser against geometry we can work out by hand."""

import math

import numba
import numpy as np
import pytest

from projrender.drawing import clip, raster, target as target_mod
from projrender.maths.camera import Camera
from projrender.overlay import volume

W, H = 320, 240
WHITE = (1.0, 1.0, 1.0, 1.0)


def camera(O=0.0, eye=(0, 0, 0), target=(0, 0, -1)):
    return Camera.look_at(eye, target, width=W, height=H, fov_y=50, near=0.5, far=100, O=O, focus=5.0)


def blank(cam, depth=None):
    img = np.zeros((H, W, 3), np.float32)
    if depth is None:
        return target_mod.Target.blank(img, cam.clip_from_eye, cam.eye_from_world)
    return target_mod.Target(img, depth.astype(np.float32), cam.clip_from_eye, cam.eye_from_world)


def coverage(t):
    return t.image[..., 0]


@pytest.mark.parametrize("width", [1.0, 2.0, 3.5])
@pytest.mark.parametrize("angle", [0.0, 17.0, 45.0, 71.0, 90.0])
def test_antialiased_coverage_equals_the_segment_area(width, angle):
    cam = camera()
    t = blank(cam)
    a = np.radians(angle)
    p0 = np.array([-0.8 * math.cos(a), -0.8 * math.sin(a), -5.0]) * [1, 0.7, 1]
    p1 = np.array([0.8 * math.cos(a), 0.8 * math.sin(a), -5.0]) * [1, 0.7, 1]
    raster.draw_segments(t, [p0], [p1], WHITE, width=width)
    xy = cam.project(np.array([p0, p1]))
    area = width * np.linalg.norm(xy[1] - xy[0])
    assert coverage(t).sum() == pytest.approx(area, rel=0.02)
    assert coverage(t).max() <= 1.0 + 1e-6
    assert 0 < np.count_nonzero((coverage(t) > 0) & (coverage(t) < 1))  # antialiased, not Bresenham


def test_dashes_cover_their_share():
    cam = camera()
    t = blank(cam)
    raster.draw_segments(t, [[-1, 0.1, -5]], [[1, -0.2, -5]], WHITE, width=2.0, dash=(6.0, 4.0))
    xy = cam.project(np.array([[-1, 0.1, -5], [1, -0.2, -5]]))
    area = 2.0 * np.linalg.norm(xy[1] - xy[0])
    assert coverage(t).sum() == pytest.approx(0.6 * area, rel=0.05)


def test_a_segment_crossing_the_eye_plane_draws_only_its_visible_part():
    """From 5 in front to 5 behind the camera: only the part beyond the near
    plane, running from the front end towards the right edge; nothing of the
    part behind wraps round to the left."""
    cam = camera()
    t = blank(cam)
    front, behind = np.array([-1.0, 0.0, -5.0]), np.array([3.0, 0.0, 5.0])
    n = raster.draw_segments(t, [front], [behind], WHITE, width=2.0)
    assert n == 1
    drawn = np.argwhere(coverage(t) > 0.01)
    start = cam.project(front[None])[0]
    assert drawn[:, 1].min() >= start[0] - 2.5  # nothing left of the visible end
    assert drawn[:, 1].max() == W - 1  # it leaves through the right edge
    assert np.abs(drawn[:, 0] + 0.5 - H / 2).max() <= 2.0  # on the horizon row
    # dividing the hidden end by its negative w (no clipping first) would put it here:
    wrapped = cam.project(behind[None])[0]
    assert wrapped[0] < start[0] - 20


def test_a_segment_entirely_behind_the_camera_draws_nothing():
    t = blank(camera())
    assert raster.draw_segments(t, [[0, 0, 1]], [[1, 1, 3]], WHITE) == 0
    assert coverage(t).sum() == 0


def test_non_finite_endpoints_are_rejected():
    t = blank(camera())
    n = raster.draw_segments(t, [[np.nan, 0, -5], [0, 0, -5]], [[1, 0, -5], [np.inf, 0, -5]], WHITE)
    assert n == 0 and coverage(t).sum() == 0


def test_huge_segments_are_clipped_in_float_before_integers():
    cam = camera()
    t = blank(cam)
    raster.draw_segments(t, [[-1e12, 0, -5]], [[1e12, 0, -5]], WHITE, width=2.0)
    # exactly one band across the whole width
    assert coverage(t).sum() == pytest.approx(2.0 * W, rel=0.01)


def sphere_depth(cam, centre, radius):
    """Analytic eye depth of a sphere per pixel (inf where missed)."""
    from projrender.maths import spaces
    xs, ys = spaces.pixel_centres_ndc(W, H)
    o, d = cam.rays_ndc(xs[None, :], ys[:, None])
    oc = o - centre
    a, b, c = (d * d).sum(-1), (oc * d).sum(-1), (oc * oc).sum(-1) - radius ** 2
    disc = b * b - a * c
    with np.errstate(invalid="ignore"):
        tt = (-b - np.sqrt(disc)) / a
    return np.where(disc >= 0, cam.depth_at(tt), np.inf)


def test_a_ray_ending_on_the_far_side_of_a_sphere_is_hidden_and_markers_on_it_are_visible():
    cam = camera()
    centre, r = np.array([0.0, 0.0, -6.0]), 1.0
    t = blank(cam, sphere_depth(cam, centre, r))
    back = centre + [0.3, 0.2, -math.sqrt(r * r - 0.13)]  # on the far side, seen through the sphere
    front = centre + [0.3, 0.2, math.sqrt(r * r - 0.13)]
    outside = np.array([2.5, 0.2, -6.0])
    raster.draw_segments(t, [back], [outside], (1, 0, 0, 1), width=2.0)
    red = t.image[..., 0] > 0.05
    inside_disc = np.isfinite(t.depth)
    assert red.sum() > 20
    assert not (red & inside_disc & (t.depth < 5.5)).any()  # hidden where the sphere is in front
    # the front point's marker shows, the back point's does not
    t2 = blank(cam, sphere_depth(cam, centre, r))
    shown = raster.draw_discs(t2, [front, back], [(0, 1, 0, 1), (0, 0, 1, 1)], radius=3.0)
    assert shown.all()  # both project inside the view...
    px_front, px_back = cam.project(np.array([front, back]))
    assert t2.image[int(px_front[1]), int(px_front[0]), 1] > 0.9  # ...the front marker is drawn
    assert t2.image[..., 2].max() == 0  # the back one is hidden as a whole
    # and a ray from the front point stays visible right up to its end
    t3 = blank(cam, sphere_depth(cam, centre, r))
    raster.draw_segments(t3, [front], [front + [0, 0, 3.0]], WHITE, width=2.0)
    end = cam.project(front[None])[0]
    assert coverage(t3)[int(end[1]), int(end[0])] > 0.3


def test_depth_along_a_segment_is_perspective_correct():
    """A segment that dives through a wall at z = -6 stops where it crosses it."""
    cam = camera()
    t = blank(cam, np.full((H, W), 6.0))
    p0, p1 = np.array([-1.0, -0.3, -2.0]), np.array([2.0, 0.5, -14.0])
    raster.draw_segments(t, [p0], [p1], WHITE, width=1.0)
    s = (6.0 - 2.0) / 12.0  # world parameter where z = -6
    cross = cam.project((p0 + s * (p1 - p0))[None])[0]
    cols = np.flatnonzero(coverage(t).max(axis=0) > 0.1)
    # screen-linear interpolation would put the cut far from here
    assert abs(cols.max() + 0.5 - cross[0]) < 2.0
    naive = cam.project(p0[None])[0] + s * (cam.project(p1[None])[0] - cam.project(p0[None])[0])
    assert abs(naive[0] - cross[0]) > 10


def test_translucent_quads_blend_over_in_linear_light():
    cam = camera()
    t = blank(cam)
    t.image[:] = 0.5
    quad = np.array([[-10, -10, -5], [10, -10, -5], [10, 10, -5], [-10, 10, -5.0]])
    raster.draw_polygon(t, quad, (1.0, 0.0, 0.0, 0.25))
    np.testing.assert_allclose(t.image[H // 2, W // 2], [0.5 * 0.75 + 0.25, 0.375, 0.375], atol=1e-6)
    # every pixel exactly once: the diagonal of the two triangles is not blended twice
    assert np.ptp(t.image[..., 0]) < 1e-6


def test_textured_quad_maps_the_texture_perspective_correctly():
    cam = camera()
    tex = np.zeros((H, W, 3), np.float32)
    tex[:, :, 0] = (np.arange(W) + 0.5)[None, :] / W  # u ramp
    tex[:, :, 1] = (np.arange(H) + 0.5)[:, None] / H  # v ramp
    # the near-plane quad fills the view exactly: the image comes back
    quad, uv = volume.near_plane_quad(cam)
    t = blank(cam)
    raster.draw_polygon(t, quad, (1, 1, 1, 1), texture=tex, uv=uv)
    np.testing.assert_allclose(t.image[..., :2], tex[..., :2], atol=2e-3)
    # tilted away in depth: the middle of the quad in world space shows u = 0.5,
    # although it is not the middle of the quad on the screen
    tilted = np.array([[-1, 1, -2], [1, 1, -6], [1, -1, -6], [-1, -1, -2.0]])
    t2 = blank(cam)
    raster.draw_polygon(t2, tilted, (1, 1, 1, 1), texture=tex, uv=uv)
    mid = cam.project(np.array([[0.0, 0.0, -4.0]]))[0]
    assert t2.image[int(mid[1]), int(mid[0]), 0] == pytest.approx(0.5, abs=0.02)
    left, right = cam.project(np.array([[-1, 0, -2.0], [1, 0, -6.0]]))
    assert abs((left[0] + right[0]) / 2 - mid[0]) > 20  # screen-linear mapping would be wrong here


def test_a_wide_short_texture_drawn_small_stays_defined():
    """A 960x12 primary image on a quad a few pixels across: the one-level
    mipmap once had zero rows, and the kernel read whatever memory lay
    beyond it (NaN pixels that changed from run to run)."""
    tex = np.full((12, 960, 3), 0.25, np.float32)
    assert raster.prefilter(tex, 5.0).shape[:2] == (1, 80) and np.all(raster.prefilter(tex, 5.0) == 0.25)
    cam = camera()
    quad = np.array([[-0.05, 0.01, -4], [0.05, 0.01, -4], [0.05, -0.01, -4], [-0.05, -0.01, -4.0]])
    images = []
    for _ in range(3):
        t = blank(cam)
        raster.draw_polygon(t, quad, (1, 1, 1, 1), texture=tex, uv=np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]))
        images.append(t.image)
    assert np.isfinite(images[0]).all() and (images[0] == 0.25).any()
    assert all(np.array_equal(images[0], other) for other in images[1:])


def test_depth_bias_is_measured_in_pixels_not_raw_depth():
    cam = camera()
    near, far = blank(cam, np.full((H, W), 2.0)), blank(cam, np.full((H, W), 50.0))
    # a flat wall: the bias is DEPTH_BIAS_PX footprints, which grow with depth
    fp2 = target_mod.footprint(2.0, cam.clip_from_eye, W, H)
    assert near.bias[H // 2, W // 2] == pytest.approx(target_mod.DEPTH_BIAS_PX * fp2, rel=1e-5)
    assert far.bias[H // 2, W // 2] == pytest.approx(25 * near.bias[H // 2, W // 2], rel=1e-4)
    # orthographic: the footprint does not change with depth
    ortho = camera(O=1.0)
    assert target_mod.footprint(2.0, ortho.clip_from_eye, W, H) == pytest.approx(
        target_mod.footprint(50.0, ortho.clip_from_eye, W, H))


def test_output_does_not_depend_on_the_order_of_bands():
    """The kernel splits the image into ROW_BANDS bands of ceil(H / ROW_BANDS)
    rows, drawn on the threads in any order; each pixel still sees the
    segments in their order, so overlapping translucent segments blend to the
    same bits whatever the thread count (the order the bands run in) and
    wherever the band edges fall (another image height moves them)."""
    rng = np.random.default_rng(3)
    n = 300
    col = np.column_stack([rng.random((n, 3)), np.full(n, 0.5)])
    cam = camera()
    p0 = rng.uniform([-2, -1.5, -6], [2, 1.5, -4], (n, 3))
    p1 = p0 + rng.normal(0, 0.8, (n, 3))
    before = numba.get_num_threads()
    images = []
    try:
        for threads in (1, numba.config.NUMBA_NUM_THREADS):
            target_mod.use_threads(threads)
            t = blank(cam)
            raster.draw_segments(t, p0, p1, col, width=2.5)
            images.append(t.image)
    finally:
        target_mod.use_threads(before)
    assert images[0].max() > 0.5 and (images[0] > 0).mean() > 0.2  # many overlapping segments drawn
    np.testing.assert_array_equal(images[0], images[1])
    # screen segments well inside both images (nothing clipped): a taller image moves the band edges
    a = rng.uniform([4, 4], [W - 4, H - 4], (n, 2))
    b = np.clip(a + rng.normal(0, 40, (n, 2)), 4, [W - 4, H - 4])
    tall = H + 37
    assert -(-H // raster.ROW_BANDS) != -(-tall // raster.ROW_BANDS)
    short_t = target_mod.Target.blank(np.zeros((H, W, 3), np.float32), cam.clip_from_eye, cam.eye_from_world)
    tall_t = target_mod.Target.blank(np.zeros((tall, W, 3), np.float32), cam.clip_from_eye, cam.eye_from_world)
    raster.draw_screen_segments(short_t, a, b, col, width=3.0)
    raster.draw_screen_segments(tall_t, a, b, col, width=3.0)
    assert short_t.image.max() > 0.5
    np.testing.assert_array_equal(tall_t.image[:H], short_t.image)
    assert not tall_t.image[H + 1:].any()


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_the_footprint_is_one_pixel_at_its_depth(O):
    cam = camera(O=O, eye=(1, 2, 3), target=(0, 0, -4))
    for depth in (2.0, 7.0, 40.0):
        fp = target_mod.footprint(depth, cam.clip_from_eye, W, H)
        eye = np.array([[0, 0, -depth, 1], [fp, 0, -depth, 1], [0, fp, -depth, 1]])
        xy = cam.project((eye @ cam.world_from_eye.T)[:, :3])
        step = max(abs(xy[1, 0] - xy[0, 0]), abs(xy[2, 1] - xy[0, 1]))  # the finer axis
        assert step == pytest.approx(1.0, rel=1e-9)
        # the tessellation rule's magnification is at least the centre's (the corners' rays tilt)
        assert cam.pixels_per_unit(depth) * fp >= 1.0 - 1e-12


def test_the_perspective_parameter_finds_the_world_point_under_a_screen_point():
    cam = camera(O=0.2)
    a, b = np.array([-1.0, 0.5, -2.0]), np.array([2.0, -1.0, -30.0])  # 15 times deeper: far from linear
    w = np.array([cam.clip_from_world[3, :3] @ p + cam.clip_from_world[3, 3] for p in (a, b)])
    s = np.linspace(0.0, 1.0, 11)
    u = clip.perspective_parameter(s, 1.0 / w[0], 1.0 / w[1])
    screen = cam.project(np.array([a, b]))
    np.testing.assert_allclose(cam.project(a + u[:, None] * (b - a)), screen[0] + s[:, None] * (screen[1] - screen[0]),
                               atol=1e-9)
    assert np.abs(u - s).max() > 0.1  # the screen parameter alone would be far off


#: How long a child forked after a draw may take to draw once more (s); a
#: child waiting on its parent's band threads never finishes.
FORKED_DRAW_TIMEOUT_S = 60.0


def _segments_image(p0, p1):
    target_mod.use_threads(2)
    t = blank(camera())
    raster.draw_segments(t, p0, p1, WHITE, width=2.0)
    return t.image


def test_a_process_forked_after_drawing_draws_the_same_pixels():
    """A child forked after a draw (multiprocessing's default start on Linux)
    has the band pool but none of its threads; it must make its own and draw
    what the parent draws, not wait forever on its first band."""
    import multiprocessing

    rng = np.random.default_rng(5)
    p0 = rng.uniform([-2, -1.5, -6], [2, 1.5, -4], (40, 3))
    p1 = p0 + rng.normal(0, 0.8, (40, 3))
    before = numba.get_num_threads()
    try:
        expected = _segments_image(p0, p1)  # the band threads now run in this process
        assert expected.max() > 0.5
        receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)
        child = multiprocessing.get_context("fork").Process(
            target=lambda: send.send_bytes(_segments_image(p0, p1).tobytes()))
        child.start()
        got = receive.recv_bytes() if receive.poll(FORKED_DRAW_TIMEOUT_S) else None
        child.join(10)  # it has sent its image, or is stuck and killed
        if child.is_alive():
            child.kill()
            child.join()
    finally:
        target_mod.use_threads(before)
    assert got is not None, "the forked child never finished its draw"
    np.testing.assert_array_equal(np.frombuffer(got, np.float32).reshape(expected.shape), expected)
