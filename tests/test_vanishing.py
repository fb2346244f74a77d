"""Vanishing points and the horizon against the analytic maths: a pinhole's
closed form at O = 0, clip_from_world @ (d, 0) up to scale for any pose, O,
oblique shear and off-axis screen, horizons through their planes' points,
drawn extensions through their point, 1 / (1 - O) growth, and the limits
O = 1 - 1e-9 (finite, huge, exact) and O = 1 (at infinity)."""

import math

import numpy as np
import pytest

from conftest import scene_dict
from projrender.maths import vanishing as vmath
from projrender.maths.camera import Camera
from projrender.pipeline import renderer, write
from projrender.pipeline.jobs import job_from_dict

#: Relative agreement of two exact computations in float64.
EXACT_RTOL = 1e-9
#: A drawn extension's supporting line passes this close to its point (px).
THROUGH_PX = 0.05
W, H = 320, 180


def record_of(tmp_path, camera, directions, O=None, normal=(0, 1, 0), objects=None):
    raw = scene_dict(objects or [{"shape": "box", "size": [1, 1, 1], "center": [0, 0.5, -2], "color": [1, 1, 1]}],
                     camera, width=W, height=H, overlay={"vanishing": {"directions": directions,
                                                                       "horizon": {"normal": list(normal)}}})
    if O is not None:
        raw["cameras"]["primary"]["O"] = O
    job = job_from_dict(raw, tmp_path / "out")
    frame = renderer.render_frame(job, 0)
    return write.frame_record(job, frame), frame


def clip_from_world(record) -> np.ndarray:
    cam = record["cameras"]["primary"]
    return np.array(cam["clip_from_eye"]) @ np.array(cam["eye_from_world"])


def test_a_pinhole_at_O0_matches_the_closed_form(tmp_path):
    # camera at the origin looking down -z: a direction d vanishes at the principal point plus
    # f * (d_x, d_y) / -d_z, with f = (H / 2) / tan(fov_y / 2) pixels (square pixels), y up
    fov = 50.0
    dirs = [[0.3, 0.1, -1.0], [-0.5, 0.2, -0.7], [0.0, -0.4, -1.0]]
    rec, _ = record_of(tmp_path, {"eye": [0, 0, 0], "target": [0, 0, -1], "fov_y": fov, "near": 0.1, "far": 50}, dirs)
    f = (H / 2) / math.tan(math.radians(fov) / 2)
    for d, got in zip(dirs, rec["cameras"]["primary"]["vanishing"]):
        expected = (W / 2 + f * d[0] / -d[2], H / 2 - f * d[1] / -d[2])
        assert got["pixel"] == pytest.approx(expected, rel=EXACT_RTOL, abs=1e-9)
        assert got["in_panel"] == (0 <= expected[0] < W and 0 <= expected[1] < H)


CAMERAS = [
    {"eye": [3, 2, 5], "target": [0, 0, -1], "fov_y": 40, "near": 0.5, "far": 30},
    {"eye": [-4, 1, 2], "target": [1, 0.5, -3], "fov_y": 65, "near": 0.3, "far": 80,
     "projection": {"oblique": {"angle": 30, "factor": 0.7}}},
    {"eye": [0.5, 1.5, 6], "near": 1, "far": 40,
     "screen": {"lower_left": [-1, 0, 0], "lower_right": [1, 0, 0], "upper_left": [-1, 1.2, 0]}},
]


@pytest.mark.parametrize("camera", CAMERAS, ids=["blend", "oblique", "off-axis"])
@pytest.mark.parametrize("O", [0.0, 0.37, 0.93])
def test_point_h_is_clip_from_world_of_the_point_at_infinity_and_the_horizon_holds_its_plane(tmp_path, camera, O):
    rng = np.random.default_rng(7)
    dirs = [list(v) for v in rng.normal(size=(3, 3))]
    rec, _ = record_of(tmp_path, camera | {"O": O}, dirs, normal=(0.2, 1.0, 0.1))
    m = clip_from_world(rec)
    for d, got in zip(dirs, rec["cameras"]["primary"]["vanishing"]):
        unit = np.array(d) / np.linalg.norm(d)
        assert got["direction"] == pytest.approx(unit.tolist(), rel=EXACT_RTOL)
        expected = (m @ np.append(unit, 0.0))[[0, 1, 3]]  # rows x, y, w of the point at infinity's image
        h = np.array(got["point_h"])
        assert np.linalg.norm(np.cross(h, expected)) <= EXACT_RTOL * np.linalg.norm(h) * np.linalg.norm(expected)
        x, y = expected[0] / expected[2], expected[1] / expected[2]
        assert got["pixel"] == pytest.approx([(x + 1) * W / 2, (1 - y) * H / 2], rel=EXACT_RTOL)
    # directions in the plane with that normal vanish on its horizon
    a, b, c = rec["cameras"]["primary"]["horizon"]
    n = np.array([0.2, 1.0, 0.1])
    for d in np.cross(n, rng.normal(size=(4, 3))):
        v = (m @ np.append(d, 0.0))[[0, 1, 3]]
        px, py = ((v[0] / v[2]) + 1) * W / 2, (1 - v[1] / v[2]) * H / 2
        assert abs(a * px + b * py + c) <= EXACT_RTOL * max(1.0, abs(px), abs(py), abs(c))


def test_drawn_extensions_are_their_edges_lines_through_the_point(tmp_path):
    objects = [{"shape": "box", "size": [1, 0.6, 2], "center": [x, 0.3, z], "rotate": [0, 20, 0],
                "color": [0.8, 0.5, 0.3]} for x, z in ((-1.2, -2), (1.2, -4), (0, -7))]
    rec, frame = record_of(tmp_path, {"eye": [0.5, 1.8, 4], "target": [0, 0.3, -4], "fov_y": 55, "near": 0.5,
                                      "far": 40, "O": 0.3}, "auto", objects=objects)
    points = rec["cameras"]["primary"]["vanishing"]
    assert len(points) == 3  # a box's three axes, turned by 20 degrees about y
    axes = {tuple(np.round(np.abs(p["direction"]), 6)) for p in points}
    c, s = math.cos(math.radians(20)), math.sin(math.radians(20))
    assert axes == {tuple(np.round(np.abs(v), 6)) for v in ([c, 0, -s], [0, 1, 0], [s, 0, c])}
    assert frame.extensions
    for e in frame.extensions:
        p = points[e["family"]]["pixel"]
        if p is None:
            continue
        (x0, y0), (x1, y1) = e["edge"]  # the edge's own picture: its line must pass through the point
        dist = abs((x1 - x0) * (y0 - p[1]) - (x0 - p[0]) * (y1 - y0)) / math.hypot(x1 - x0, y1 - y0)
        assert dist <= THROUGH_PX, (e, p)
        assert math.dist(e["b"], p) <= THROUGH_PX  # the dashes run to the point
        assert min(math.dist(e["a"], q) for q in e["edge"]) <= THROUGH_PX  # from the edge's end


def test_the_point_runs_off_like_1_over_1_minus_O_and_is_at_infinity_at_O1(tmp_path):
    cam = {"eye": [0.5, 1.0, 4], "target": [0, 0.5, -4], "fov_y": 50, "near": 0.5, "far": 40, "near_scale": "none"}
    d = [0.2, 0.0, -1.0]
    runs = []
    for O in (0.9, 0.99, 0.999, 1 - 1e-9):
        rec, _ = record_of(tmp_path / str(O), cam | {"O": O}, [d])
        got = rec["cameras"]["primary"]["vanishing"][0]
        m = clip_from_world(rec)
        v = (m @ np.append(np.array(d) / np.linalg.norm(d), 0.0))[[0, 1, 3]]
        assert got["pixel"] is not None and np.isfinite(got["pixel"]).all()
        expected = [(v[0] / v[2] + 1) * W / 2, (1 - v[1] / v[2]) * H / 2]
        assert got["pixel"] == pytest.approx(expected, rel=EXACT_RTOL)  # finite, huge and exact near O = 1
        runs.append(math.hypot(got["pixel"][0] - W / 2, got["pixel"][1] - H / 2) * (1 - O))
    # distance x (1 - O) settles to a limit: the point runs off like 1 / (1 - O)
    assert max(runs[1:]) / min(runs[1:]) < 1 + 1e-2 and abs(runs[-1] - runs[-2]) < 1e-3 * runs[-1]
    rec, _ = record_of(tmp_path / "1", cam | {"O": 1.0}, [d])
    got = rec["cameras"]["primary"]["vanishing"][0]
    assert got["pixel"] is None and got["point_h"][2] == 0.0 and not got["in_panel"]
    assert rec["cameras"]["primary"]["horizon"] is None  # the line at infinity


def test_the_ndc_panel_shows_the_finite_points_where_the_pixel_and_the_far_limit_put_them(tmp_path):
    from projrender.overlay import vanishing as overlay_vanishing

    cam = {"eye": [0.5, 1.0, 4], "target": [0, 0.5, -4], "fov_y": 50, "near": 0.5, "far": 40, "O": 0.4}
    d = [0.1, 0.0, -1.0]
    rec, _ = record_of(tmp_path, cam, [d])
    got = rec["cameras"]["primary"]["vanishing"][0]
    p = np.array(rec["cameras"]["primary"]["clip_from_eye"])
    (i, point), = overlay_vanishing.ndc_marks(clip_from_world(rec), [np.array(d)], None)[0]
    # x_n, y_n: the recorded pixel in ndc; z_n: where depth -> infinity sends it, P[2,2] / P[3,2]
    assert point[:2] == pytest.approx([2 * got["pixel"][0] / W - 1, 1 - 2 * got["pixel"][1] / H], rel=EXACT_RTOL)
    assert -point[2] == pytest.approx(p[2, 2] / p[3, 2], rel=EXACT_RTOL)
    rec1, _ = record_of(tmp_path / "1", cam | {"O": 1.0}, [d])
    assert overlay_vanishing.ndc_marks(clip_from_world(rec1), [np.array(d)], (0, 1, 0)) == ([], None)


def test_auto_takes_a_turned_cylinders_axis_too(tmp_path):
    # a cylinder has no crease edge along its axis (only its rims): auto adds the axis, turned by rotate
    objects = [{"shape": "cylinder", "radius": 0.3, "height": 3.0, "center": [0, 1, -3], "rotate": [30, 0, 0],
                "color": [0.8, 0.8, 0.8]}]
    rec, _ = record_of(tmp_path, {"eye": [2, 1.5, 4], "target": [0, 1, -3], "fov_y": 50, "near": 0.5, "far": 40},
                       "auto", objects=objects)
    dirs = [np.array(p["direction"]) for p in rec["cameras"]["primary"]["vanishing"]]
    axis = np.array([0.0, math.cos(math.radians(30)), math.sin(math.radians(30))])  # y turned 30 degrees about x
    assert any(abs(abs(d @ axis) - 1) < 1e-9 for d in dirs), dirs


def test_the_sidecar_lists_every_drawn_extension_with_its_family(tmp_path):
    import json

    from projrender.batch import sweep as batch_sweep

    objects = [{"shape": "box", "size": [1, 0.6, 2], "center": [0, 0.3, -3], "color": [0.8, 0.5, 0.3]}]
    raw = scene_dict(objects, {"eye": [0.5, 1.8, 4], "target": [0, 0.3, -3], "fov_y": 55, "near": 0.5, "far": 40},
                     width=W, height=H, overlay={"vanishing": {"directions": [[0, 0, 1]]}})
    job = job_from_dict(raw, tmp_path / "out")
    batch_sweep.render_sweep(job)
    manifest = json.loads((job.out_dir / "manifest.json").read_text())
    entry = manifest["frames"][0]
    sidecar = json.loads((job.out_dir / entry["files"]["sidecar"]).read_text())
    ext = sidecar["vanishing_extensions"]
    point = entry["cameras"]["primary"]["vanishing"][0]["pixel"]
    assert len(ext) >= 3 and {e["family"] for e in ext} == {0}  # the box's visible edges along z
    assert all(math.dist(e["b"], point) <= THROUGH_PX for e in ext)


# ---------------------------------------------------------------- the helpers, by hand



@pytest.mark.parametrize("point, expected", [
    ((1.0, 1.0, 0.0), (2.0 / math.sqrt(5.0), -1.0 / math.sqrt(5.0))),  # ndc (1, 1) is (W/2, -H/2) px = (100, -50)
    ((0.0, 2.0, 0.0), (0.0, -1.0)),  # up in ndc is up the image: rows decrease
    ((3.0, 0.0, 0.0), (1.0, 0.0)),
    ((0.0, 1e-3, 0.0), (0.0, -1.0)),  # a short step is still a unit direction
    ((0.0, 0.0, 0.0), (1.0, 0.0)),  # no direction at all: +x, by convention
])
def test_the_image_direction_of_a_point_at_infinity_worked_out_by_hand(point, expected):
    np.testing.assert_allclose(vmath.image_direction(np.array(point), 200, 100), expected, rtol=0, atol=1e-15)


def test_a_point_at_infinity_is_so_at_every_scale_and_the_zero_point_too():
    for s in (1e-6, 1.0, 1e6):
        assert vmath.at_infinity(s * np.array([1.0, 0.0, 1e-14]))  # |w| = 1e-14 |p|: rounding of a zero
        assert not vmath.at_infinity(s * np.array([1.0, 0.0, 1e-12]))
        assert vmath.line_at_infinity(s * np.array([1e-14, 0.0, 1.0]))
        assert not vmath.line_at_infinity(s * np.array([1e-12, 0.0, 1.0]))
    assert vmath.at_infinity(np.zeros(3)) and vmath.line_at_infinity(np.zeros(3))
    assert not vmath.line_at_infinity(np.array([1.0, 0.0, 0.0]))
    assert not vmath.line_at_infinity(np.array([0.0, 1.0, 0.0]))


def test_a_finite_point_lands_on_its_pixel():
    # (x, y, w) = (0.5, -0.25, 0.5): ndc (1, -0.5) -> column W, row 3H/4
    np.testing.assert_array_equal(vmath.point_pixel(np.array([0.5, -0.25, 0.5]), 200, 100), [200.0, 75.0])
    assert vmath.point_pixel(np.array([1.0, 2.0, 0.0]), 200, 100) is None


def test_lines_in_pixels_are_the_ndc_lines_worked_out_by_hand_with_unit_normals():
    # x_n = 0 is column W / 2; y_n = 0 is row H / 2; x_n + y_n = 0 through the centre, normal (1/W, -1/H)
    np.testing.assert_allclose(vmath.line_in_pixels(np.array([1.0, 0.0, 0.0]), 200, 100), [1.0, 0.0, -100.0],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(vmath.line_in_pixels(np.array([0.0, 1.0, 0.0]), 200, 100), [0.0, -1.0, 50.0],
                               rtol=0, atol=1e-12)
    diagonal = vmath.line_in_pixels(np.array([1.0, 1.0, 0.0]), 200, 100)
    a, b = 1.0 / 100.0, -1.0 / 50.0
    np.testing.assert_allclose(diagonal, np.array([a, b, -(a * 100.0 + b * 50.0)]) / math.hypot(a, b),
                               rtol=0, atol=1e-12)
    # the line at infinity stays as it is (no normal to make unit)
    np.testing.assert_array_equal(vmath.line_in_pixels(np.array([0.0, 0.0, 2.0]), 200, 100), [0.0, 0.0, 2.0])


def test_the_horizon_is_a_unit_line_and_the_zero_normal_gives_the_zero_line():
    cam = Camera.look_at((0.3, 1.0, 5.0), (0.0, 0.0, 0.0), width=W, height=H, fov_y=50.0, near=0.5, far=40.0)
    for normal in ((0.0, 1.0, 0.0), (0.0, 1e-3, 0.0), (0.0, 1e3, 0.0)):
        line = vmath.horizon_h(cam.clip_from_world, normal)
        assert np.linalg.norm(line) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(line, vmath.horizon_h(cam.clip_from_world, (0.0, 1.0, 0.0)), rtol=0, atol=1e-15)
    assert vmath.horizon_h(cam.clip_from_world, (0.0, 0.0, 0.0)).tolist() == [0.0, 0.0, 0.0]


def test_along_the_view_is_a_parallel_camera_looking_down_its_direction_at_any_scale():
    cam = Camera.look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), width=W, height=H, fov_y=50.0, near=0.5, far=40.0,
                         O=1.0)
    assert vmath.along_the_view(vmath.vanishing_point_h(cam.clip_from_world, (0.0, 0.0, 1.0)), cam.clip_from_world)
    assert not vmath.along_the_view(vmath.vanishing_point_h(cam.clip_from_world, (1.0, 0.0, 0.0)),
                                    cam.clip_from_world)
    # rounding residue of a zero point, for a matrix 1e3 times larger: still along the view
    big = cam.clip_from_world * 1e3
    assert vmath.along_the_view(np.array([1e-11, 0.0, 0.0]), big)
    assert not vmath.along_the_view(np.array([1e-9, 0.0, 0.0]), big)
