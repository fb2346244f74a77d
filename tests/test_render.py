"""Rays, tracing and shading against analytic answers."""

import json
import math

import numpy as np
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.maths import spaces
from projrender.maths.camera import Camera, stratified_offsets
from projrender.output import atomic, images
from projrender.pipeline import jobs, renderer
from projrender.schema.scene import DEFAULT_AMBIENT
from projrender.tracing.embree import EmbreeTracer
from projrender.views import view as view_mod

#: reprojection of a hit to its pixel centre (issue 2)
REPROJECTION_TOLERANCE_PX = 1e-3

BACKDROP = [
    {"shape": "sphere", "radius": 1.0, "center": [0.3, -0.2, 0], "color": [1, 0.5, 0.2]},
    {"shape": "box", "size": [0.8, 0.8, 0.8], "center": [-1.2, 0.6, 0.8], "rotate": [10, 30, 5]},
    {"shape": "plane", "size": [40, 40], "center": [0, 0, -4], "rotate": [90, 0, 0]},
]


def cameras_under_test():
    base = dict(width=96, height=64, near=0.5, far=40.0)
    for O in (0.0, 0.3, 0.7, 1.0):
        yield f"O={O}", Camera.look_at([0.5, 1.0, 6.0], [0, 0, 0], fov_y=45, O=O, **base)
    yield "asymmetric", Camera.look_at([0.5, 1.0, 6.0], [0, 0, 0], frustum=[-0.1, 0.3, -0.12, 0.2], O=0.4, **base)


@pytest.fixture(scope="module")
def backdrop(tmp_path_factory):
    job = jobs.job_from_dict(scene_dict(BACKDROP), tmp_path_factory.mktemp("o"))
    return job.scene()


@pytest.mark.parametrize("label,cam", list(cameras_under_test()))
def test_every_hit_reprojects_to_its_pixel_centre(backdrop, label, cam):
    _, tracer = backdrop
    o32, d32 = cam.pixel_rays(tracer.origin)
    hits = tracer.intersect(o32, d32, 1.0)
    idx = np.flatnonzero(hits.mask)
    assert len(idx) == cam.pixels  # the backdrop fills the view
    # the float32 rays that were cast, and their float32 hits
    x = o32[idx].astype(np.float64) + hits.t[idx, None].astype(np.float64) * d32[idx] + tracer.origin
    rows, cols = np.divmod(idx, cam.width)
    centres = np.column_stack([cols + 0.5, rows + 0.5])
    err = np.abs(cam.project(x) - centres).max()
    assert err < REPROJECTION_TOLERANCE_PX, f"{label}: {err} px"
    # float64 rays with the refined t: exact to float64
    o64, d64 = cam.pixel_rays(tracer.origin, dtype=np.float64, index=idx)
    t64 = tracer.refine(o64, d64, hits, idx)
    x64 = o64 + t64[:, None] * d64 + tracer.origin
    assert np.abs(cam.project(x64) - centres).max() < 1e-7


@pytest.mark.parametrize("label,cam", list(cameras_under_test()))
def test_rays_start_on_the_near_plane_and_end_on_the_far_plane(label, cam):
    o, d = cam.pixel_rays()
    for t, z_n in ((0.0, -1.0), (1.0, 1.0)):
        pts = o.astype(np.float64) + t * d.astype(np.float64)
        ndc = spaces.transform_points(cam.clip_from_world, pts)
        np.testing.assert_allclose(ndc[:, 2], z_n, atol=2e-4)
        depth = -spaces.transform_points(cam.eye_from_world, pts)[:, 2]
        np.testing.assert_allclose(depth, cam.depth_at(t), rtol=1e-5)


def analytic_sphere_depth(cam, centre, radius):
    """Eye depth of the first ray-sphere intersection per pixel (nan = miss), float64."""
    xs, ys = spaces.pixel_centres_ndc(cam.width, cam.height)
    o, d = cam.rays_ndc(xs[None, :], ys[:, None])
    oc = o - centre
    a = np.einsum("...i,...i", d, d)
    b = np.einsum("...i,...i", oc, d)
    c = np.einsum("...i,...i", oc, oc) - radius ** 2
    disc = b * b - a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / a
    t = np.where(disc >= 0, t, np.nan)
    # the cosine of incidence, for the tolerance
    hit = o + t[..., None] * d
    n = (hit - centre) / radius
    cos = np.abs(np.einsum("...i,...i", n, d)) / np.sqrt(a)
    return cam.depth_at(t), cos


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_depth_aov_of_a_sphere_matches_the_analytic_intersection(make_job, O):
    centre, radius = np.array([0.2, -0.1, 0.0]), 1.0
    job = make_job(objects=[{"shape": "sphere", "radius": radius, "center": centre.tolist()}],
                   camera={"eye": [0, 0, 4], "fov_y": 40, "near": 0.5, "far": 20, "O": O},
                   width=160, height=120, output={"aovs": ["depth"]})
    frame = renderer.render_frame(job, 0)
    view, cam = frame.views["primary"], frame.cameras["primary"]
    expected, cos = analytic_sphere_depth(cam, centre, radius)
    analytic_hit = np.isfinite(expected)
    rendered_hit = view.alpha > 0
    # coverage differs from the analytic disc only on its rim
    assert (analytic_hit != rendered_hit).sum() <= 0.02 * analytic_hit.sum()
    assert np.all(np.isinf(view.depth[~rendered_hit]))  # in memory; the EXR's Z has 0 there
    # depth: within the chord error of the tessellation (>= the sagitta) over cos(incidence)
    geometry, _ = job.scene()
    n = geometry.objects[0].segments
    sagitta = 2 * radius * (1 - math.cos(math.pi / n))
    inner = analytic_hit & rendered_hit & (cos > 0.3)
    err = np.abs(view.depth[inner] - expected[inner])
    assert err.max() <= sagitta / cos[inner].min() + 1e-6
    assert err.max() > 0  # a tessellated sphere is not the sphere: the test can fail


def test_tessellated_sphere_stays_within_a_quarter_pixel_of_the_silhouette(make_job):
    """Every facet plane of the automatic sphere lies within the chord tolerance
    (in pixels at the closest depth) of the analytic sphere."""
    job = make_job(objects=[{"shape": "sphere", "radius": 1.0}], width=640, height=480,
                   camera={"eye": [0, 0, 3], "fov_y": 40, "near": 0.5, "far": 20})
    geometry, _ = job.scene()
    obj = geometry.objects[0]
    tri = obj.vertices[obj.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    plane_distance = np.abs(np.einsum("ij,ij->i", normal, tri[:, 0]))
    deviation = 1.0 - plane_distance.min()  # deepest point of any facet below the sphere
    cam = job.views()[0]
    ppu = cam.pixels_per_unit(3.0 - 1.0)
    assert deviation * ppu <= 0.25
    assert deviation * ppu > 0.05  # and not absurdly finer than needed


def test_output_does_not_depend_on_the_thread_count(backdrop):
    geometry, _ = backdrop
    meshes = [(o.vertices, o.faces) for o in geometry.objects]
    palette = np.array([o.color for o in geometry.objects], np.float32)
    cam = Camera.look_at([0.5, 1.0, 6.0], [0, 0, 0], width=320, height=240, O=0.3, near=0.5, far=40)
    images = []
    for threads in (1, 2, 3):
        tracer = EmbreeTracer(meshes, threads=threads)
        view = view_mod.render_view(tracer, cam, palette, ambient=DEFAULT_AMBIENT, samples=4, seed=7, aovs={"depth", "normal", "object_id"},
                                    object_index=np.arange(len(meshes)))
        images.append((view.rgb, view.depth, view.normal, view.object_id))
        tracer.close()
    for other in images[1:]:
        for a, b in zip(other, images[0]):
            assert np.array_equal(a, b)


def test_samples_antialias_the_silhouette(make_job):
    one = renderer.render_frame(make_job(width=80, height=60), 0).views["primary"]
    many_job = make_job(raw=scene_dict(width=80, height=60, image={"width": 80, "height": 60, "samples": 16}))
    many = renderer.render_frame(many_job, 0).views["primary"]
    assert set(np.unique(one.alpha)) <= {0.0, 1.0}
    partial = (many.alpha > 0) & (many.alpha < 1)
    assert partial.sum() > 50  # a rim of fractional coverage
    # the area matches the analytic disc better than single samples do
    cam = many_job.views()[0]
    r_px = cam.pixels_per_unit(5.0) / cam.max_off_axis_secant * math.tan(math.asin(1 / 5)) * 5
    assert abs(many.alpha.sum() - math.pi * r_px ** 2) < 0.01 * math.pi * r_px ** 2
    # and the same config renders the same pixels again
    again = renderer.render_frame(many_job, 0).views["primary"]
    assert np.array_equal(again.rgb, many.rgb)


def test_infinite_far_plane_sees_everything_ahead(make_job):
    far_away = [{"shape": "sphere", "radius": 300.0, "center": [0, 0, -5000]}]
    for far, hit in ((1000.0, False), (math.inf, True)):
        for O in (0.0, 0.6, 1.0):
            view = renderer.render_frame(make_job(objects=far_away, camera={
                "eye": [0, 0, 5], "fov_y": 40, "near": 0.5, "far": far, "O": O, "focus": 5}), 0).views["primary"]
            assert bool(view.alpha[24, 32]) is hit, (far, O)


def test_sweep_writes_frames_aovs_and_manifest(make_job):
    vary = {"cameras.primary.O": {"from": 0.0, "to": 1.0, "ease": "linear"}}
    job = make_job(raw=scene_dict(frames=3, vary=vary, output={"aovs": ["depth"]}))
    summary = batch_sweep.render_sweep(job)
    m = json.loads(summary.manifest.read_text())
    assert [f["O"] for f in m["frames"]] == [0.0, 0.5, 1.0]
    for entry in m["frames"]:
        for rel in entry["files"].values():
            assert (summary.manifest.parent / rel).is_file()
        png, _ = images.read_image(summary.manifest.parent / entry["files"]["frame"])
        assert png.shape == (48, 64, 3) and png.dtype == np.uint8
        exr, spec = images.read_image(summary.manifest.parent / entry["files"]["aov_primary"])
        assert spec.channelnames == ("R", "G", "B", "A", "Z")
        assert np.all(exr[..., 4][exr[..., 3] == 0] == 0) and exr[..., 4].max() > 3.5
        cam = entry["cameras"]["primary"]
        assert cam["width"] == 64 and len(cam["clip_from_eye"]) == 4
    # the centre of projection: d O / (1 - O) behind the eye, None at O = 1
    eye = np.array([0, 0, 5.0])
    np.testing.assert_allclose(m["frames"][0]["cameras"]["primary"]["center_of_projection"], eye, atol=1e-9)
    np.testing.assert_allclose(m["frames"][1]["cameras"]["primary"]["center_of_projection"], eye + [0, 0, 5.0],
                               atol=1e-9)
    assert m["frames"][2]["cameras"]["primary"]["center_of_projection"] is None
    assert not list(summary.out_dir.rglob(f"*{atomic.TMP_MARKER}"))


@pytest.mark.parametrize("jitter", [False, True])
def test_a_pixels_ray_is_the_same_whichever_call_builds_it(jitter):
    """The rays of a subset of pixels (what refinement rebuilds in float64)
    equal those of the whole image, bit for bit, with or without jitter."""
    cam = Camera.look_at([0.3, 0.5, 4], [0, 0, 0], width=40, height=30, fov_y=50, near=0.5, far=20, O=0.4)
    offsets = stratified_offsets(1, 4, 3, 40, 30) if jitter else None
    whole = cam.pixel_rays([1.0, 2.0, 3.0], offsets, dtype=np.float64)
    rows = (10, 20)
    index = np.array([0, 7, 39, 40, 123, 399])
    part = cam.pixel_rays([1.0, 2.0, 3.0], offsets, rows, np.float64, index=index)
    for a, b in zip(whole, part):
        assert np.array_equal(a[rows[0] * 40 + index], b)
