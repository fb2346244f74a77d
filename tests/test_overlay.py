"""Overlay content and the observer panel, checked against the matrices."""

import json

import numpy as np
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.drawing import labelboxes, labels, raster, target as target_mod
from projrender.maths import projection, spaces
from projrender.maths.camera import Camera
from projrender.overlay import colours as colours_mod, eye as overlay_eye, rays as rays_mod, volume
from projrender.pipeline import records as frame_records, renderer, write as frame_write

OBJECTS = [
    {"shape": "sphere", "radius": 1.0, "center": [0, 0.5, 0], "color": [0.9, 0.4, 0.2]},
    {"shape": "box", "size": 1.0, "center": [1.8, 0.5, -2.5], "color": [0.2, 0.5, 0.9]},
    {"shape": "plane", "size": [20, 20], "center": [0, -0.5, -2], "color": [0.5, 0.5, 0.5]},
    {"shape": "plane", "size": [30, 30], "center": [0, 0, -8], "rotate": [90, 0, 0], "color": [0.3, 0.3, 0.35]},
]
PRIMARY = {"eye": [0, 1.0, 6], "target": [0, 0.5, 0], "fov_y": 40, "near": 1.0, "far": 20}
OBSERVER = {"eye": [9, 5, 8], "target": [0, 0.5, 1], "fov_y": 50, "near": 0.5, "far": 60}


def observer_job(make_job, O=0.0, sampling="image", **top):
    cams = {"primary": PRIMARY | {"O": O}, "observer": OBSERVER}
    raw = scene_dict(OBJECTS, width=160, height=90, panels=["primary", "observer"], **top)
    raw["cameras"] = cams
    rays = raw.setdefault("overlay", {}).setdefault("rays", {})
    if isinstance(rays, dict):
        rays.update({"grid": [7, 4], "sampling": sampling})
    return make_job(raw=raw)


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_view_volume_corners_are_the_unprojected_ndc_corners(O):
    cam = Camera.look_at([1, 2, 5], [0, 0, 0], width=160, height=90, near=0.5, far=12, O=O, focus=4.0)
    corners = volume.view_volume(cam)
    np.testing.assert_allclose(corners, projection.unproject(cam.world_from_clip, volume.VOLUME_CORNERS_NDC),
                               atol=1e-9)
    ndc = spaces.transform_points(cam.clip_from_world, corners)
    np.testing.assert_allclose(ndc, volume.VOLUME_CORNERS_NDC, atol=1e-9)
    near, far = corners[:4], corners[4:]
    side = far - near
    if O == 1.0:  # a box: the far face is the near face moved along the view axis
        np.testing.assert_allclose(side, np.broadcast_to(side[0], side.shape), atol=1e-9)
        np.testing.assert_allclose(np.cross(side[0], cam.world_from_eye[:3, 2]), 0, atol=1e-9)
    else:
        assert np.linalg.norm(far[1] - far[0]) > np.linalg.norm(near[1] - near[0]) * 1.01


def test_infinite_view_volume_is_cut_at_the_given_depth():
    cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=160, height=90, near=0.5, far=np.inf, O=0.3)
    corners = volume.view_volume(cam, far_depth=30.0)
    depth = -spaces.transform_points(cam.eye_from_world, corners)[:, 2]
    np.testing.assert_allclose(depth, [0.5] * 4 + [30.0] * 4, rtol=1e-12)
    ndc = spaces.transform_points(cam.clip_from_world, corners)
    np.testing.assert_allclose(ndc[:, :2], volume.VOLUME_CORNERS_NDC[:, :2], atol=1e-9)


@pytest.mark.parametrize("O", [0.0, 1.0])
def test_projection_rays_converge_at_O0_and_are_parallel_at_O1(make_job, O):
    job = observer_job(make_job, O)
    geometry, tracer = job.scene()
    primary = frame_records.frame_cameras(job.frames[0])["primary"]
    s = rays_mod.trace_pixels(tracer, primary, rays_mod.grid_pixels(160, 90, (7, 4)))
    m = s.mask
    assert m.sum() > 20
    ray = s.near[m] - s.hit[m]
    if O == 0.0:  # every line through the eye
        to_eye = primary.eye - s.hit[m]
        cross = np.linalg.norm(np.cross(ray, to_eye), axis=1) / np.linalg.norm(ray, axis=1)
        assert cross.max() < 1e-9
    else:  # all parallel to the camera's back axis
        unit = ray / np.linalg.norm(ray, axis=1)[:, None]
        np.testing.assert_allclose(unit, np.broadcast_to(primary.world_from_eye[:3, 2], unit.shape), atol=1e-9)


def test_both_sampling_methods_find_the_same_visible_points(make_job):
    job = observer_job(make_job, 0.4)
    _, tracer = job.scene()
    primary = frame_records.frame_cameras(job.frames[0])["primary"]
    far = rays_mod.trace_far_plane(tracer, primary, (16, 9))
    m = far.mask
    assert m.sum() > 15
    image = rays_mod.trace_pixels(tracer, primary, far.pixel[m])
    np.testing.assert_allclose(image.hit, far.hit[m], atol=1e-9)
    # each second ray passes through its probe's hit, and finds a visible point no farther
    back = far.probe_hit[m]
    on_ray = np.cross(image.hit - image.near, back - image.near)
    assert np.abs(on_ray).max() < 1e-6
    assert np.all(image.depth <= -spaces.transform_points(primary.eye_from_world, back)[:, 2] + 1e-9)
    # the probes travel along +z_eye from the far plane
    d = far.probe_hit[m] - far.probe_start[m]
    np.testing.assert_allclose(np.cross(d, primary.world_from_eye[:3, 2]), 0, atol=1e-9)


@pytest.mark.parametrize("sampling", ["image", "far-plane"])
def test_sidecar_rays_check_out_against_the_manifest(make_job, sampling):
    job = observer_job(make_job, 0.6, sampling, sweep={"frames": 2, "vary": {"cameras.primary.O": [0.6, 1.0]}})
    summary = batch_sweep.render_sweep(job)
    manifest = json.loads(summary.manifest.read_text())
    for entry in manifest["frames"]:
        cam = entry["cameras"]["primary"]
        clip_from_world = np.array(cam["clip_from_eye"]) @ np.array(cam["eye_from_world"])
        side = json.loads((summary.out_dir / entry["files"]["sidecar"]).read_text())
        assert side["sampling"] == sampling and len(side["rays"]) == 7 * 4
        hits = [r for r in side["rays"] if r["hit"] is not None]
        assert len(hits) > 10
        hit = np.array([r["hit"] for r in hits])
        ndc = spaces.transform_points(clip_from_world, hit)
        px = spaces.raster_from_ndc(ndc, cam["width"], cam["height"])
        np.testing.assert_allclose(px, [r["pixel"] for r in hits], atol=1e-6)
        near = np.array([r["near"] for r in side["rays"]])
        np.testing.assert_allclose(spaces.transform_points(clip_from_world, near)[:, 2], -1.0, atol=1e-9)
        depth = -spaces.transform_points(np.array(cam["eye_from_world"]), near)[:, 2]
        np.testing.assert_allclose(depth, PRIMARY["near"], rtol=1e-9)
        eye = np.linalg.inv(np.array(cam["eye_from_world"]))[:3, 3]
        np.testing.assert_allclose([r["distance"] for r in hits], np.linalg.norm(hit - eye, axis=1), rtol=1e-9)
        # the manifest's centre of projection: d O / (1 - O) behind the eye, or none at O = 1
        O, d = cam["O"], cam["focus"]
        back = np.array(cam["eye_from_world"])[2, :3]
        if O < 1:
            np.testing.assert_allclose(cam["center_of_projection"], eye + back * d * O / (1 - O), atol=1e-9)
        else:
            assert cam["center_of_projection"] is None


def visible_points(target: target_mod.Target, points: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Which world points (n, 3) of ``mask`` (n,) are on the panel and pass the
    depth test at their centre pixel (as the markers are drawn). Returns (n,) bool."""
    ok, xy, z = raster.project_points(target, np.where(mask[:, None], points, 0.0))
    inside, visible = target.centre_test(xy, z)
    return ok & mask & inside & visible


def test_observer_panel_shows_markers_on_the_visible_hits(make_job):
    off = {"view_volume": False, "image_plane": False, "virtual_eye": False, "labels": False}
    rays = {"grid": [7, 4], "extend": False, "color": [0.0, 1.0, 0.0], "marker_radius": 3.0}
    job = observer_job(make_job, 0.0, overlay=off | {"rays": rays})
    frame = renderer.render_frame(job, 0)
    observer = frame.cameras["observer"]
    target = target_mod.Target(frame.panels["observer"], frame.views["observer"].depth,
                           observer.clip_from_eye, observer.eye_from_world)
    visible = visible_points(target, frame.samples.hit, frame.samples.mask)
    assert visible.sum() > 5
    xy = observer.project(frame.samples.hit[visible])
    green = frame.panels["observer"][xy[:, 1].astype(int), xy[:, 0].astype(int)]
    assert np.all(green[:, 1] > 0.8) and np.all(green[:, 0] < 0.3)


def test_every_overlay_element_can_be_switched_off(make_job):
    off = {"view_volume": False, "image_plane": False, "rays": False, "virtual_eye": False, "labels": False}
    job = observer_job(make_job, 0.3, overlay=off)
    frame = renderer.render_frame(job, 0)
    bg = spaces.srgb_to_linear(job.config.scene.background)
    for name in ("primary", "observer"):
        np.testing.assert_array_equal(frame.panels[name], frame.views[name].over(bg))
    assert frame.samples is None
    on = renderer.render_frame(observer_job(make_job, 0.3), 0)
    assert np.abs(on.panels["observer"] - frame.panels["observer"]).max() > 0.3


def test_near_plane_shows_the_primary_image(make_job):
    """From an observer right behind the primary camera, the textured near
    plane is the primary picture, scaled."""
    raw = scene_dict(OBJECTS, width=160, height=90, panels=["primary", "behind"])
    raw["cameras"] = {"primary": PRIMARY, "behind": PRIMARY | {"eye": [0, 1.0 + 0.5 / 12, 6.5], "near": 0.1}}
    raw["overlay"] = {"view_volume": False, "rays": False, "virtual_eye": False, "labels": False,
                      "image_plane": {"opacity": 1.0}}
    frame = renderer.render_frame(make_job(raw=raw), 0)
    quad, _ = volume.near_plane_quad(frame.cameras["primary"])
    xy = frame.cameras["behind"].project(quad)
    x0, x1 = int(np.ceil(xy[:, 0].min())) + 1, int(xy[:, 0].max()) - 1
    y0, y1 = int(np.ceil(xy[:, 1].min())) + 1, int(xy[:, 1].max()) - 1
    seen = frame.panels["behind"][y0:y1, x0:x1]
    primary = frame.views["primary"].over(spaces.srgb_to_linear(raw["scene"]["background"]))
    rows = ((np.arange(y0, y1) + 0.5 - xy[:, 1].min()) / np.ptp(xy[:, 1]) * 90).astype(int).clip(0, 89)
    cols = ((np.arange(x0, x1) + 0.5 - xy[:, 0].min()) / np.ptp(xy[:, 0]) * 160).astype(int).clip(0, 159)
    expected = primary[rows][:, cols]
    assert np.mean(np.abs(seen - expected)) < 0.05


def test_matrix_label_highlights_what_changed():
    fr = projection.Frustum.from_fov(40, 2, 0.5, 20)
    a, b = projection.blended(fr, 0.3, 5.0), projection.blended(fr, 0.4, 5.0)

    def drawn(previous):
        img = np.zeros((200, 400, 3), np.float32)
        box = labelboxes.matrix_box(b, previous, 13, colours_mod.theme_colours())
        box.candidates = [(10, 10)]
        layout = labels.solve([box], 400, 200)
        labelboxes.draw_labels(target_mod.Target.blank(img, np.eye(4), np.eye(4)), layout, colours_mod.theme_colours())
        return img

    orange = lambda img: (img[..., 0] > 0.8) & (img[..., 2] < 0.2)  # noqa: E731
    assert orange(drawn(a)).sum() > 30
    assert not orange(drawn(b)).any()


def test_edge_arrow_points_where_the_virtual_eye_went():
    cam = Camera.look_at([0, 0, 0], [0, 0, -1], width=200, height=100, near=0.5, far=50)
    for point, side in (([-3.0, 0.0, 2.0], "left"), ([3.0, 0.0, 2.0], "right"), ([-50.0, 0.0, -5.0], "left"),
                        ([0.0, 40.0, -5.0], "top")):
        clip = volume.virtual_eye_direction(cam.clip_from_world, np.array(point), None)
        tip, d = overlay_eye.arrow_tip(np.array([100, 50]) + 1e6 * np.array([clip[0], -clip[1]]), 200, 100, 10)
        expected = {"left": tip[0] == pytest.approx(10), "right": tip[0] == pytest.approx(190),
                    "top": tip[1] == pytest.approx(10)}[side]
        assert expected, (point, tip)
    clip = volume.virtual_eye_direction(cam.clip_from_world, None, np.array([1.0, 0, 0]))
    assert clip[3] == 0 and clip[0] > 0  # at infinity, off to the right


@pytest.mark.parametrize("mode,shape", [("row", (90, 480)), ("column", (270, 160)), ("grid", (180, 320))])
def test_layouts_and_separate_panels(make_job, mode, shape):
    raw = scene_dict(OBJECTS, width=160, height=90, panels=["primary", "observer", "top"], layout=mode,
                     output={"panels": "separate"})
    raw["cameras"] = {"primary": PRIMARY, "observer": OBSERVER, "top": {"eye": [0, 12, 0.01], "fov_y": 60}}
    job = make_job(raw=raw)
    frame = renderer.render_frame(job, 0)
    strip = frame.strip[1] if frame.strip is not None else 0  # the matrix's strip, when the frame is wide enough
    assert frame.image.shape[:2] == (shape[0] + strip, shape[1])
    assert (strip > 0) == (shape[1] >= 320)  # 160x90 panels hold no matrix; a 160-px frame no strip for it
    entry = frame_write.write_frame(job, frame)
    for name in ("primary", "observer", "top"):
        assert (job.out_dir / entry["files"][f"panel_{name}"]).is_file()


def test_the_near_plane_quad_runs_clockwise_from_the_top_left_with_its_texture_corners():
    # a camera at the origin looking down -z: the near plane (z = -1) spans x in [-a h, a h], y in [-h, h]
    cam = Camera.look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), width=200, height=100, fov_y=90.0, near=1.0, far=10.0)
    corners, uv = volume.near_plane_quad(cam)
    np.testing.assert_allclose(corners, [[-2, 1, -1], [2, 1, -1], [2, -1, -1], [-2, -1, -1]], rtol=0, atol=1e-12)
    assert uv.tolist() == [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def test_the_virtual_eye_in_an_observers_clip_space_by_hand():
    clip_from_world = np.diag([2.0, 3.0, 5.0, 7.0])
    np.testing.assert_array_equal(volume.virtual_eye_direction(clip_from_world, (1.0, 1.0, 1.0)), [2, 3, 5, 7])
    np.testing.assert_array_equal(volume.virtual_eye_direction(clip_from_world, (1.0, 2.0, 3.0, 0.5)),
                                  [2, 6, 15, 3.5])
    # at infinity, the direction is a point with w = 0
    np.testing.assert_array_equal(volume.virtual_eye_direction(clip_from_world, None, (1.0, 1.0, 1.0)),
                                  [2, 3, 5, 0])
    with pytest.raises(ValueError, match="^virtual_eye_direction: a centre at infinity needs its direction$"):
        volume.virtual_eye_direction(clip_from_world, None)


def test_volume_corners_of_float32_ndc_are_float64_maths():
    cam = Camera.look_at((0.3, 0.2, 4.0), (0.0, 0.0, 0.0), width=64, height=48, fov_y=50.0, near=0.5, far=20.0)
    x32, y32 = np.array([0.1, -0.7], np.float32), np.array([0.3, 0.9], np.float32)
    np.testing.assert_array_equal(volume.volume_points(cam, x32, y32, 3.0),
                                  volume.volume_points(cam, x32.astype(np.float64), y32.astype(np.float64), 3.0))


def test_an_infinite_view_volume_is_cut_just_past_the_scene():
    # the scene's bounding sphere centred 10 in front of the eye, radius 2: cut at depth 12
    cam = Camera.look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), width=64, height=48, fov_y=50.0, near=0.5,
                         far=float("inf"))
    assert volume.scene_far(cam, (np.array([0.0, 3.0, -10.0]), 2.0)) == 12.0
    # a scene behind the near plane: twice the near distance
    assert volume.scene_far(cam, (np.array([0.0, 0.0, 5.0]), 1.0)) == 1.0
    finite = cam.with_(frustum=cam.frustum.__class__(*[getattr(cam.frustum, k) for k in
                                                       ("left", "right", "bottom", "top", "near")], 30.0))
    assert volume.scene_far(finite, (np.array([0.0, 0.0, -100.0]), 2.0)) == 30.0
    assert volume.far_depth(finite, 7.5, (np.zeros(3), 1.0)) == 7.5
