"""The stability suite: where numerical methods fail (docs/design.md, "Where methods fail").

Each case has a number. Where a case can fail silently, a control shows the
failure the fix prevents (so the test can fail).
"""

import json
import math

import numpy as np
import pytest

from conftest import edge_and_vertex_rays, scene_dict
from projrender import errors
from projrender.apps import comparison as cmp
from projrender.batch import resume, sweep as batch_sweep
from projrender.drawing import clip, raster, target as target_mod
from projrender.geometry import scene
from projrender.maths import spaces
from projrender.maths.camera import Camera
from projrender.output import images
from projrender.pipeline import jobs, records as frame_records, renderer
from projrender.schema import config as schema
from projrender.schema.scene import DEFAULT_AMBIENT
from projrender.tracing.base import spawn_origins
from projrender.tracing.embree import EmbreeTracer
from projrender.tracing.packets import PacketTracer
from projrender.tracing.reference import ReferenceTracer
from projrender.views import view as view_mod

#: The float32 Embree backends (one-ray and packets): the cases of float32 tracing run on both.
EMBREE_TRACERS = pytest.mark.parametrize("embree_tracer", [EmbreeTracer, PacketTracer], ids=["embree", "packets"])

OBJECTS = [
    {"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [0.9, 0.5, 0.3]},
    {"shape": "box", "size": 0.7, "center": [1.2, 0.3, -2], "rotate": [0, 30, 0], "color": [0.3, 0.55, 0.9]},
    {"shape": "plane", "size": [20, 20], "center": [0, -1, 0], "color": [0.5, 0.5, 0.5]},
]
CAMERA = {"eye": [0.6, 0.8, 4], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30}


def moved(offset, k=1.0, **camera):
    objs = []
    for o in OBJECTS:
        o = dict(o)
        o["center"] = list(np.add(np.multiply(o["center"], k), offset))
        for key in ("radius", "size"):
            if key in o:
                o[key] = np.multiply(o[key], k).tolist()
        objs.append(o)
    cam = dict(CAMERA, eye=list(np.add(np.multiply(CAMERA["eye"], k), offset)),
               target=list(np.add(np.multiply(CAMERA["target"], k), offset)), near=CAMERA["near"] * k,
               far=CAMERA["far"] * k)
    cam.update(camera)
    return scene_dict(objs, cam, width=96, height=72)


def picture(make_job, raw):
    return images.encode_srgb8(renderer.render_frame(make_job(raw=raw), 0).views["primary"].over((0, 0, 0))).astype(int)


@pytest.mark.parametrize("offset", [1e3, 1e4, 1e5, 1e6])
def test_S01_far_from_the_origin_rebasing_keeps_the_picture(make_job, offset):
    origin = picture(make_job, moved([0, 0, 0]))
    far = picture(make_job, moved([offset, -0.5 * offset, 0.7 * offset]))
    assert (np.abs(far - origin) > 1).mean() < 1e-3


@EMBREE_TRACERS
def test_S01_control_without_rebasing_float32_puts_rays_on_wrong_triangles(make_job, embree_tracer):
    """The failure rebasing prevents: raw world coordinates cast to float32,
    measured against the float64 reference tracer on the same far scene and
    float64 rays. Measured on this scene at 96x72: 16% of the rays on another
    triangle at 1e6 (and a quarter at 640x480); rebased, at most 0.1%."""
    far_job = make_job(raw=moved([1e6, -5e5, 7e5]))
    geometry, rebased = far_job.scene()
    meshes = [(o.vertices, o.faces) for o in geometry.objects]
    cam = far_job.views()[0]
    reference = ReferenceTracer(meshes, origin=rebased.origin)
    xs, ys = spaces.pixel_centres_ndc(cam.width, cam.height)
    o64, d64 = cam.rays_ndc(xs[None, :], ys[:, None], reference.origin)
    truth = reference.cast(o64.reshape(-1, 3), d64.reshape(-1, 3), 1.0)
    raw = embree_tracer(meshes, origin=np.zeros(3))
    for tracer, limit in ((rebased, 1e-3), (raw, None)):
        hits = tracer.intersect(*cam.pixel_rays(tracer.origin), 1.0)
        wrong = ((hits.prim_id != truth.prim_id) | (hits.geom_id != truth.geom_id)).mean()
        if limit is not None:
            assert wrong <= limit
        else:
            assert wrong > 0.1


def test_S02_the_same_scene_in_millimetres_and_metres_gives_the_same_picture(make_job):
    metres = picture(make_job, moved([0, 0, 0], O=0.5))
    millimetres = picture(make_job, moved([0, 0, 0], k=1000.0, O=0.5))
    assert (np.abs(metres - millimetres) > 1).mean() < 1e-3
    # the report's blend (focus one unit) does not survive the change of unit
    report_m = picture(make_job, moved([0, 0, 0], O=0.5, focus=1.0))
    report_mm = picture(make_job, moved([0, 0, 0], k=1000.0, O=0.5, focus=1.0))
    assert (np.abs(report_m - report_mm) > 1).mean() > 0.05


def test_S03_O_just_below_one_is_continuous_with_O_one(make_job):
    near_one = make_job(raw=moved([0, 0, 0], O=1 - 1e-9))
    one = make_job(raw=moved([0, 0, 0], O=1.0))
    a, b = near_one.views()[0], one.views()[0]
    np.testing.assert_allclose(a.clip_from_eye, b.clip_from_eye, rtol=1e-7, atol=1e-9)
    cop = a.center_of_projection()
    assert cop is not None and np.linalg.norm(cop - a.eye) == pytest.approx(a.focus * 1e9, rel=1e-6)
    assert b.center_of_projection() is None
    pa, pb = picture(make_job, moved([0, 0, 0], O=1 - 1e-9)), picture(make_job, moved([0, 0, 0], O=1.0))
    assert (np.abs(pa - pb) > 1).mean() < 1e-3


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_S04_an_infinite_far_plane_uses_the_limit_matrix(make_job, O):
    inf = make_job(raw=moved([0, 0, 0], O=O, far=math.inf))
    cam = inf.views()[0]
    assert np.isfinite(cam.clip_from_eye).all()
    if O == 1.0:
        assert list(cam.clip_from_eye[2]) == [0, 0, 0, -1]  # the singular limit: every depth at z_n = -1
    big = picture(make_job, moved([0, 0, 0], O=O, far=1e6))
    assert (np.abs(picture(make_job, moved([0, 0, 0], O=O, far=math.inf)) - big) > 1).mean() < 1e-3


@EMBREE_TRACERS
def test_S05_rays_through_shared_edges_and_vertices_of_a_closed_mesh_do_not_leak(embree_tracer):
    v, f, start, targets = edge_and_vertex_rays()  # from outside, aimed exactly at them
    tracer = embree_tracer([(v, f)])  # both are robust
    o = (start - tracer.origin).astype(np.float32)
    d = (targets - start).astype(np.float32) * 2.0
    hits = tracer.intersect(o, d, 1.0)
    assert hits.mask.all(), f"{(~hits.mask).sum()} of {len(o)} rays leaked through edges or vertices"


@EMBREE_TRACERS
def test_S06_a_ray_recast_from_a_hit_never_hits_its_own_triangle(embree_tracer):
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=48)
    v, f = np.asarray(mesh.vertices) + [3e3, 0, 0], np.asarray(mesh.faces)
    tracer = embree_tracer([(v, f)])
    cam = Camera.look_at([3e3, 0.5, 4], [3e3, 0, 0], width=64, height=64, near=0.5, far=20)
    o, d = cam.pixel_rays(tracer.origin)
    hits = tracer.intersect(o, d, 1.0)
    m = hits.mask
    p32 = o[m] + hits.t[m, None] * d[m]  # float32 hit points, as Embree gives them
    n = hits.normal[m] / np.linalg.norm(hits.normal[m], axis=1)[:, None]
    n *= np.sign((n * (p32 - (v.mean(0) - tracer.origin))).sum(1))[:, None]  # outward
    rng = np.random.default_rng(0)
    out = rng.normal(size=n.shape)
    out = np.where(((out * n).sum(1) < 0)[:, None], -out, out)  # leaving the (convex) surface
    out = (out / np.linalg.norm(out, axis=1)[:, None] * 5).astype(np.float32)
    recast = tracer.intersect(spawn_origins(p32, n), out, 1.0)
    assert recast.mask.sum() == 0  # nothing but its own surface could be hit: no self-hit at all
    naive = tracer.intersect(p32.astype(np.float32), out, 1.0)
    assert naive.mask.mean() > 0.05  # control: without the offset, rays start behind their own triangle


@EMBREE_TRACERS
def test_S07_inverted_meshes_still_shade(make_job, embree_tracer):
    job = make_job(objects=[{"shape": "box", "size": 1.0, "rotate": [20, 30, 0]}])
    geometry, tracer = job.scene()
    obj = geometry.objects[0]
    flipped = embree_tracer([(obj.vertices, obj.faces[:, ::-1])])  # every normal inwards
    cam, palette = job.views()[0], np.array([obj.color], np.float32)
    outward = view_mod.render_view(tracer, cam, palette, ambient=DEFAULT_AMBIENT, aovs={"normal"})
    inward = view_mod.render_view(flipped, cam, palette, ambient=DEFAULT_AMBIENT, aovs={"normal"})
    np.testing.assert_allclose(outward.rgb, inward.rgb, rtol=1e-6, atol=1e-7)
    assert outward.rgb.max() > 0.3
    np.testing.assert_allclose(outward.normal, inward.normal, atol=1e-6)  # faced towards the camera


@pytest.mark.parametrize("camera,message", [
    ({"near": 0.0}, "cameras.primary.near: must be > 0"),
    ({"near": -1.0}, "cameras.primary.near: must be > 0"),
    ({"near": 2.0, "far": 2.0}, "cameras.primary: far (2.0) must be greater than near (2.0)"),
    ({"O": -0.1}, "cameras.primary.O: must be in [0, 1], got -0.1"),
    ({"O": 1.5}, "cameras.primary.O: must be in [0, 1], got 1.5"),
    ({"eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 1, 0]},
     "cameras.primary: eye/target/up: up is parallel to the view direction"),
])
def test_S08_bad_projections_are_errors_naming_the_key(camera, message):
    raw = scene_dict(camera=dict(CAMERA, **camera))
    with pytest.raises(errors.ConfigError) as exc:
        schema.validate(raw)
    assert message in str(exc.value)


def test_S09_a_segment_crossing_the_eye_plane_is_clipped_before_the_divide():
    cam = Camera.look_at([0, 0, 0], [0, 0, -1], width=160, height=120, near=0.5, far=50)
    target = target_mod.Target.blank(np.zeros((120, 160, 3), np.float32), cam.clip_from_eye, cam.eye_from_world)
    keep, screen, inv_w, t = clip.clip_segments(target, np.array([[-1.0, 0, -5]]), np.array([[3.0, 0, 5]]))
    assert keep[0] and np.all(inv_w > 0)
    assert screen[0, 0] < screen[0, 2]  # still runs left to right: nothing wrapped round
    # a point behind the eye divided without clipping lands on the wrong side
    behind = cam.project(np.array([[3.0, 0, 5]]))[0]
    assert behind[0] < screen[0, 0]
    assert clip.clip_segments(target, np.array([[np.nan, 0, -5]]), np.array([[1.0, 0, -5]]))[0].sum() == 0


def test_S10_overlay_depth_test_uses_eye_depth_with_a_pixel_bias():
    cam = Camera.look_at([0, 0, 0], [0, 0, -1], width=160, height=120, near=0.5, far=50)
    # a wall at depth 10 and one at depth 40: the bias grows with the footprint
    for depth in (10.0, 40.0):
        wall = np.full((120, 160), depth, np.float32)
        t = target_mod.Target(np.zeros((120, 160, 3), np.float32), wall, cam.clip_from_eye, cam.eye_from_world)
        fp = target_mod.footprint(depth, cam.clip_from_eye, 160, 120)
        on = np.array([[0.0, 0.0, -depth]])
        just_behind = np.array([[0.0, 0.0, -depth - 3 * fp]])  # three pixels' worth behind the wall
        assert raster.draw_discs(t, on, (1, 1, 1, 1)).all() and t.image.max() > 0.9
        t.image[:] = 0
        raster.draw_discs(t, just_behind, (1, 1, 1, 1))
        assert t.image.max() == 0


def test_S11_a_nan_pixel_fails_a_golden_comparison_whatever_the_thresholds(tmp_path):
    ref = np.zeros((8, 8), np.float32)
    res = ref.copy()
    res[3, 4] = np.inf
    images.write_exr(tmp_path / "a.exr", {"Y": ref})
    images.write_exr(tmp_path / "b.exr", {"Y": res})
    loose = cmp.Thresholds(fail=1e30, failpercent=100, warn=1e30, allow=10 ** 9)
    r = cmp.compare_images(tmp_path / "a.exr", tmp_path / "b.exr", loose)
    assert r.status == "fail" and "non-finite" in r.message


def test_S12_an_empty_scene_renders_its_background_with_a_warning(make_job):
    job = make_job(objects=[])
    assert any("empty" in w for w in job.scene()[0].warnings)
    view = renderer.render_frame(job, 0).views["primary"]
    assert not view.alpha.any()


def test_S13_an_interrupted_batch_never_counts_a_truncated_frame(tmp_path):
    job = jobs.job_from_dict(scene_dict(output={"aovs": ["depth"]}), tmp_path)
    batch_sweep.render_sweep(job)
    files = frame_records.frame_files(job.config, len(job.frames), 0)
    assert resume.verify_frame(tmp_path, files, job.digest) is not None
    exr = tmp_path / files["aov_primary"]
    exr.write_bytes(exr.read_bytes()[: exr.stat().st_size // 2])
    assert resume.verify_frame(tmp_path, files, job.digest) is None


def test_S14_degenerate_nan_bearing_and_empty_meshes_render_with_warnings(make_job, tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv 2 2 0\n"
                                      "f 1 2 3\nf 1 2 4\nf 1 1 2\nf 1 5 5\n")
    (tmp_path / "empty.obj").write_text("# nothing\n")
    job = make_job(objects=[{"mesh": "bad.obj", "translate": [-0.5, -0.5, 0]}, {"mesh": "empty.obj"}],
                   base_dir=tmp_path)
    geometry, _ = job.scene()
    text = " | ".join(geometry.warnings)
    assert "dropped 1 of 4 faces (non-finite vertex)" in text and "dropped 2 of 4 faces (zero area)" in text
    assert "empty mesh" in text
    view = renderer.render_frame(job, 0).views["primary"]
    assert view.alpha.sum() > 10  # the one good triangle is there
    m = json.loads(json.dumps(geometry.warnings))  # warnings are plain strings, manifest-ready
    assert len(m) == len(geometry.warnings)


@EMBREE_TRACERS
def test_S15_normals_from_embree_are_normalised_and_faced(embree_tracer):
    mesh, _ = scene.shape_mesh("sphere", {"radius": 2.0}, 0.0, segments=32)
    tracer = embree_tracer([(np.asarray(mesh.vertices), np.asarray(mesh.faces)[:, ::-1])])  # inside out
    cam = Camera.look_at([0, 0, 6], [0, 0, 0], width=32, height=32, near=0.5, far=20)
    o, d = cam.pixel_rays(tracer.origin)
    hits = tracer.intersect(o, d, 1.0)
    lengths = np.linalg.norm(hits.normal[hits.mask], axis=1)
    assert np.ptp(lengths) > 1e-3  # Embree's Ng is not unit length...
    from projrender.views.shade import facing_normals
    n = facing_normals(hits.normal[hits.mask], d[hits.mask])
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-6)  # ...ours is
    assert np.all((n * d[hits.mask]).sum(1) < 0)  # and faces the ray


@pytest.mark.parametrize("k", [1e-2, 1e-3])
def test_S16_small_scenes_keep_every_triangle_and_pixel(make_job, k):
    """The same scene in metres and scaled by k (cameras too): trimesh's revolve
    dropped triangles below an absolute area of 1e-8 (at 1920x1080 8% of
    the sphere's at k = 0.01, the whole sphere at 0.001)."""
    def scaled(scale, width, height):
        raw = moved([0, 0, 0], k=scale)
        raw["image"].update(width=width, height=height)
        return make_job(raw=raw)

    def counts(job):
        geometry, _ = job.scene()
        return [len(o.faces) for o in geometry.objects], geometry.warnings

    assert counts(scaled(k, 1920, 1080)) == (counts(scaled(1.0, 1920, 1080))[0], [])  # the tessellation alone
    metres, small = scaled(1.0, 240, 180), scaled(k, 240, 180)
    assert counts(small) == (counts(metres)[0], [])
    np.testing.assert_array_equal(renderer.render_frame(small, 0).views["primary"].alpha > 0,
                                  renderer.render_frame(metres, 0).views["primary"].alpha > 0)


def _far_box_scene(far_box_center, camera):
    objects = [{"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [1, 1, 1]}]
    if far_box_center is not None:
        objects.append({"shape": "box", "size": 0.1, "center": far_box_center, "name": "far_box"})
    return scene_dict(objects, camera, width=96, height=72)


def test_S17_an_object_no_camera_sees_does_not_cost_precision_where_the_cameras_look(make_job):
    """A 0.1 box 1e7 units away, outside every view: rebased to the scene's
    bounding-box centre (5e6 away), float32 turned the sphere into a blocky blob."""
    camera = {"eye": [0, 0, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30}
    alone = make_job(raw=_far_box_scene(None, camera))
    with_box = make_job(raw=_far_box_scene([1e7, 0, 0], camera))
    mask = renderer.render_frame(alone, 0).views["primary"].alpha > 0
    box_mask = renderer.render_frame(with_box, 0).views["primary"].alpha > 0
    assert mask.sum() > 500
    assert (mask != box_mask).sum() <= 4  # a handful of silhouette pixels at most
    assert not any("float32" in w for w in with_box.scene()[0].warnings)  # the box is seen by no camera


def test_S17_visible_geometry_float32_cannot_place_is_named_in_a_warning(make_job):
    """The far box inside the view volume (far = 1e8): the cameras see objects
    1e7 apart, so no float32 frame is precise for both; the sphere near the
    camera is the one that suffers, the far box (1e5 units per pixel) is fine."""
    camera = {"eye": [0, 0, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 1e8}
    job = make_job(raw=_far_box_scene([3e6, 0, -1e7], camera))
    warnings = [w for w in job.scene()[0].warnings if "float32" in w]
    assert len(warnings) == 1 and warnings[0].startswith("objects[0] (sphere): float32 resolves it only to")


def test_S18_a_vanishing_point_near_O1_is_finite_huge_and_exact_and_at_O1_at_infinity(make_job):
    """The point is the image of (d, 0), kept homogeneous: at O = 1 - 1e-9 it
    is about 1e9 principal distances out and exact; at O = 1 it is at
    infinity (w = 0 exactly). Control: projecting a far point p + t d instead
    (t = 1e6 scene units) puts it at the wrong pixel as O -> 1, where the far
    point's own picture is nowhere near the lines' meeting point."""
    from projrender.maths import vanishing

    d = np.array([0.2, 0.0, -1.0]) / math.hypot(0.2, 1.0)
    for O in (1 - 1e-9, 1.0):
        job = make_job(raw=moved([0, 0, 0], O=O))
        cam = frame_records.frame_cameras(job.frames[0])["primary"]
        h = vanishing.vanishing_point_h(cam.clip_from_world, d)
        px = vanishing.point_pixel(h, cam.width, cam.height)
        exact = (cam.clip_from_world @ np.append(d, 0.0).astype(np.longdouble))[[0, 1, 3]]
        if O == 1.0:
            assert px is None and h[2] == 0.0
            continue
        ndc = exact[:2] / exact[2]
        expected = [(float(ndc[0]) + 1) * cam.width / 2, (1 - float(ndc[1])) * cam.height / 2]
        assert px.tolist() == pytest.approx(expected, rel=1e-9)
        assert math.hypot(px[0] - cam.width / 2, px[1] - cam.height / 2) > 1e6  # huge, yet finite
        far = cam.project((cam.eye + 1e6 * d)[None])[0]  # the control: a far point's picture
        assert math.hypot(*(far - px)) > 1e3 * cam.width


def test_S06_a_spawned_origin_is_its_point_moved_a_few_float_steps_along_the_normal():
    """Waechter and Binder's offset, worked out with nextafter: a coordinate
    of size >= 1/32 moves int(256 n_i) float32 steps towards the normal's
    side; a smaller one moves by n_i / 65536 (float32 maths)."""
    points = np.array([[3e3, -2.5, 0.01], [-1.0, 0.5, -0.03125], [0.0, 1e-3, 40.0]], np.float32)  # 1/32 exactly
    normals = np.array([[0.6, -0.8, 0.0], [-0.36, 0.48, 0.8], [1.0, -0.5, -0.25]], np.float32)
    expected = np.empty_like(points)
    for (i, j), p in np.ndenumerate(points):
        n = normals[i, j]
        if abs(p) < 1.0 / 32.0:
            expected[i, j] = p + np.float32(1.0 / 65536.0) * n
        else:
            q = p
            for _ in range(abs(int(np.float32(256.0) * n))):
                q = np.nextafter(q, np.float32(np.inf if n > 0 else -np.inf))
            expected[i, j] = q
    got = spawn_origins(points.astype(np.float64), normals.astype(np.float64))
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, expected)
    assert (((got.astype(np.float64) - points) * normals).sum(1) > 0).all()  # off the surface, on its side
