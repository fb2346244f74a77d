"""Beyond the report: ndc panel, depth precision, oblique and off-axis projections, SVG overlays."""

import json
import math
import re
from xml.etree import ElementTree

import numpy as np
import pytest

from conftest import scene_dict
from projrender import errors
from projrender.drawing import clip, target as target_mod
from projrender.maths import clipspace, depthbuffer, projection, spaces
from projrender.maths.camera import Camera
from projrender.overlay import volume
from projrender.panels import depth as depth_panel
from projrender.pipeline import jobs, records as frame_records, renderer, write as frame_write
from projrender.schema import config as schema
from projrender.tracing.embree import EmbreeTracer

OBJECTS = [
    {"shape": "sphere", "radius": 0.8, "center": [0, 0.3, 0], "color": [0.9, 0.5, 0.3]},
    {"shape": "box", "size": 0.8, "center": [1.4, -0.1, -2.5], "rotate": [0, 25, 0], "color": [0.3, 0.55, 0.9]},
    {"shape": "plane", "size": [12, 16], "center": [0, -0.5, -3], "color": [0.42, 0.44, 0.46]},
]
PRIMARY = {"eye": [0, 1.2, 5], "target": [0, 0.2, 0], "fov_y": 40, "near": 1.5, "far": 14}


def job_with(make_job, O=0.3, panels=("primary", "ndc"), **top):
    raw = scene_dict(OBJECTS, dict(PRIMARY, O=O), width=160, height=90, panels=list(panels), **top)
    raw["cameras"]["observer"] = {"eye": [8, 5, 8], "target": [0, 0.3, -1], "fov_y": 50, "near": 0.3, "far": 60}
    raw.setdefault("overlay", {})["rays"] = {"grid": [8, 5]}
    return make_job(raw=raw)


# ------------------------------------------------------------------ ndc


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("divide", [1.0, 0.0])
def test_warped_hits_in_the_ndc_panel_are_P_of_the_world_hits(make_job, O, divide):
    """Tracing the warped mesh along each sampled ray's display-space line
    finds the display image of the ray's world hit: P(O) hit / w."""
    job = job_with(make_job, O)
    geometry, _ = job.scene()
    primary = job.views()[0]
    samples = jobs.sample_rays(job, job.frames[0], primary)
    m = samples.mask
    assert m.sum() > 20
    expected = clipspace.display_from_world(samples.hit[m], primary.clip_from_world, divide)
    clip = np.column_stack([samples.hit[m], np.ones(m.sum())]) @ primary.clip_from_world.T
    np.testing.assert_allclose(expected[:, :2], (clip[:, :2] / clip[:, 3:] ** divide), rtol=1e-12)
    warped = clipspace.warp_meshes([(o.vertices, o.faces) for o in geometry.objects], primary.clip_from_world, divide)
    tracer = EmbreeTracer([w for w in warped if len(w[1])])
    top = expected.copy()
    top[:, 2] = 50.0  # in front of everything, on the same display-space line (rays are parallel to z)
    o = (top - tracer.origin).astype(np.float32)
    d = np.tile(np.float32([0, 0, -100.0]), (len(o), 1))
    hits = tracer.intersect(o, d, 1.0)
    assert hits.mask.all()
    found = top + hits.t[:, None].astype(np.float64) * d
    scale = np.abs(expected).max()
    np.testing.assert_allclose(found, expected, atol=2e-5 * scale)


def test_ndc_cube_corners_are_where_the_frustum_corners_map(make_job):
    for O in (0.0, 0.4, 1.0):
        cam = job_with(make_job, O).views()[0]
        corners = clipspace.display_from_world(volume.view_volume(cam), cam.clip_from_world)
        np.testing.assert_allclose(corners, volume.VOLUME_CORNERS_NDC * [1, 1, -1], atol=1e-9)


def test_clipping_keeps_only_what_is_inside_the_view_volume():
    rng = np.random.default_rng(2)
    tri = rng.uniform(-3, 3, (400, 3, 4))
    tri[..., 3] = rng.uniform(-1, 3, (400, 3))  # some vertices behind the eye (w < 0)
    out = clipspace.clip_triangles(tri)
    assert len(out) > 50
    w = out[..., 3:]
    assert np.all(w > -1e-12) and np.all(np.abs(out[..., :3]) <= w + 1e-9)
    # area is preserved for triangles entirely inside
    inside = np.array([[[0.1, 0.1, 0.1, 1], [0.5, 0.1, 0.2, 1], [0.1, 0.4, 0.3, 1]]])
    np.testing.assert_array_equal(clipspace.clip_triangles(inside), inside)


def test_ndc_panel_renders_with_parallel_rays(make_job):
    job = job_with(make_job, 0.0, panels=("observer", "ndc"))
    frame = renderer.render_frame(job, 0)
    assert frame.panels["ndc"].shape == (90, 160, 3) and frame.panels["ndc"].max() > 0.2
    s = frame.samples
    m = s.mask
    hit = clipspace.display_from_world(s.hit[m], frame.cameras["primary"].clip_from_world)
    near = clipspace.display_from_world(s.near[m], frame.cameras["primary"].clip_from_world)
    np.testing.assert_allclose(hit[:, :2], near[:, :2], atol=1e-9)  # parallel to z in ndc
    np.testing.assert_allclose(near[:, 2], 1.0, atol=1e-9)  # on the near face


# ------------------------------------------------------------------ depth


@pytest.mark.parametrize("O", [0.0, 0.35, 1.0])
def test_depth_chart_curve_is_the_analytic_zn(O):
    cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=160, height=90, near=0.5, far=40, O=O)
    data = depth_panel.depth_chart(cam, "unorm24", 40.0)
    eye_points = np.column_stack([np.zeros_like(data["depth"]), np.zeros_like(data["depth"]), -data["depth"]])
    clip = spaces.homogeneous(cam.clip_from_eye, eye_points)
    np.testing.assert_allclose(data["z_n"], clip[:, 2] / clip[:, 3], atol=1e-12)
    assert data["z_n"][0] == pytest.approx(-1) and data["z_n"][-1] == pytest.approx(1)
    img = depth_panel.depth_panel(320, 180, cam, None, "unorm24", 40.0, 12, (0.05, 0.05, 0.07))
    assert img.shape == (180, 320, 3) and np.ptp(img) > 0.3


def quantised(cam, depth, fmt):
    """The value a buffer of ``fmt`` really holds for eye depth ``depth``,
    computed the way the hardware does (float32 arithmetic for float formats)."""
    z_n = depthbuffer.ndc_depth(cam.clip_from_eye, depth)
    if fmt == "float32-reversed-gl":  # the reversed z_n rounded to float32, then mapped in float32
        return (np.float32(-z_n) + np.float32(1.0)) / np.float32(2.0)
    stored = depthbuffer.stored_depth(z_n, fmt)
    if fmt == "unorm16":
        return np.round(stored * 65535.0)
    if fmt == "unorm24":
        return np.round(stored * 16777215.0)
    return np.float32(stored)


def cell_width(cam, depth, fmt):
    """Width (eye depth) of the quantisation cell around ``depth``, by bisection."""
    q0 = quantised(cam, depth, fmt)
    ends = []
    for sign in (-1.0, 1.0):
        lo, hi = 0.0, depth * 0.5
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if quantised(cam, depth + sign * mid, fmt) == q0 else (lo, mid)
        ends.append(hi)
    return ends[0] + ends[1]


@pytest.mark.parametrize("fmt", depthbuffer.DEPTH_FORMATS)
def test_depth_resolution_of_each_format_matches_the_quantisation(fmt):
    cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=160, height=90, near=0.5, far=100, O=0.0)
    for depth in (1.0, 10.0, 80.0):
        analytic = float(depthbuffer.depth_resolution(cam.clip_from_eye, depth, fmt))
        measured = cell_width(cam, depth, fmt)
        assert measured == pytest.approx(analytic, rel=0.02), (fmt, depth)
    # reversed float32 beats a 24-bit buffer far away, by orders of magnitude
    far = 80.0
    assert depthbuffer.depth_resolution(cam.clip_from_eye, far, "float32-reversed") < \
        1e-2 * depthbuffer.depth_resolution(cam.clip_from_eye, far, "unorm24")


#: The issue's case: n = 0.1, f = 1000, at z = 500.
NEAR, FAR = 0.1, 1000.0


def issue_camera(O=0.0):
    return Camera.look_at([0, 0, 5], [0, 0, 0], width=160, height=90, near=NEAR, far=FAR, O=O)


@pytest.mark.parametrize("bits", [16, 24])
def test_unorm_step_is_the_closed_form(bits):
    cam = issue_camera()
    depth = np.geomspace(NEAR, FAR, 50)
    closed = depth ** 2 * (FAR - NEAR) / (FAR * NEAR * 2 ** bits)
    np.testing.assert_allclose(depthbuffer.depth_resolution(cam.clip_from_eye, depth, f"unorm{bits}"), closed,
                               rtol=2.0 ** -bits * 1.01)


def test_reversed_float32_with_and_without_clip_control():
    cam = issue_camera()
    clip_control = float(depthbuffer.depth_resolution(cam.clip_from_eye, 500.0, "float32-reversed"))
    gl = float(depthbuffer.depth_resolution(cam.clip_from_eye, 500.0, "float32-reversed-gl"))
    # GL's [-1, 1]: z_n near -1 keeps float32's spacing of 1 (2^-24) whatever the mapping does after
    slope = 2 * FAR * NEAR / ((FAR - NEAR) * 500.0 ** 2)
    assert gl == pytest.approx(2.0 ** -24 / slope, rel=1e-9) and gl == pytest.approx(7.45e-2, rel=1e-3)
    assert clip_control == pytest.approx(1.82e-5, rel=1e-2)
    assert gl == pytest.approx(cell_width(cam, 500.0, "float32-reversed-gl"), rel=0.02)
    assert clip_control == pytest.approx(cell_width(cam, 500.0, "float32-reversed"), rel=0.02)
    assert "glClipControl" in depthbuffer.DEPTH_CONVENTIONS["float32-reversed"]


def test_depth_steps_at_the_ends_of_the_range():
    cam = issue_camera()
    inside = FAR * (1 - 1e-6)
    # standard float32 at z = f stores 1.0: the spacing below it, as just inside (no 2x jump)
    at_far, before = depthbuffer.depth_resolution(cam.clip_from_eye, np.array([FAR, inside]), "float32")
    assert at_far == pytest.approx(before, rel=1e-4)
    # reversed at z = f stores 0: no subnormal spacing
    assert depthbuffer.depth_step(0.0, "float32-reversed") >= np.finfo(np.float32).tiny
    # float64's rounding of z_n at the near plane (about 1e-16) does not change the step there
    ends = [depthbuffer.depth_step(depthbuffer.stored_depth(z, "float32"), "float32")
            for z in (-1.0, np.nextafter(-1.0, 0.0), np.nextafter(-1.0, -2.0))]
    assert ends[0] == ends[1] == ends[2]


@pytest.mark.parametrize("fmt", depthbuffer.DEPTH_FORMATS)
def test_depth_chart_axis_is_stable_and_short(fmt):
    axes = set()
    for near in (0.1, 0.1 * (1 + 2e-16), 0.1 * (1 - 2e-16)):
        cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=160, height=90, near=near, far=FAR, O=0.0)
        data = depth_panel.depth_chart(cam, fmt, FAR)
        axes.add(tuple(data["resolution_axis"]))
        lo, hi = data["resolution_axis"]
        shown = data["resolution"][data["shown"]]
        assert lo <= shown.min() and shown.max() <= hi and data["shown"].sum() >= len(data["depth"]) - 1
        assert math.log10(hi / lo) <= 12  # not 30 decades for one end sample
    assert len(axes) == 1


def test_a_depth_panel_without_rays_still_has_its_numbers(make_job):
    job = job_with(make_job, O=0.5, panels=("primary", "depth"))
    raw = dict(job.raw, overlay={"rays": {"show": False, "color_by": "depth"}})
    job = make_job(raw=raw)
    frame_write.write_frame(job, renderer.render_frame(job, 0))
    sidecar = json.loads((job.out_dir / frame_records.frame_files(job.config, len(job.frames), 0)["sidecar"]).read_text())
    assert sidecar["rays"] == [] and sidecar["color"]["range"] is None
    assert len(sidecar["depth_chart"]["depth"]) == depth_panel.DEPTH_CHART_POINTS and "hits" not in sidecar["depth_chart"]


def test_depth_chart_numbers_are_in_the_sidecar(make_job):
    job = job_with(make_job, O=0.0, panels=("primary", "depth"))
    frame_write.write_frame(job, renderer.render_frame(job, 0))
    sidecar = json.loads((job.out_dir / frame_records.frame_files(job.config, len(job.frames), 0)["sidecar"]).read_text())
    chart = sidecar["depth_chart"]
    assert chart["format"] == "unorm24" and "[0, 1]" in chart["convention"]
    depth = np.array(chart["depth"])
    n, f = PRIMARY["near"], PRIMARY["far"]
    assert depth[0] == n and depth[-1] == pytest.approx(f)
    clip_from_eye = np.array(job.frames[0].cameras["primary"].camera(160, 90).clip_from_eye)
    np.testing.assert_allclose(chart["z_n"], depthbuffer.ndc_depth(clip_from_eye, depth), atol=1e-15)
    np.testing.assert_allclose(chart["resolution"], depth ** 2 * (f - n) / (f * n * 2 ** 24), rtol=1e-6)
    assert len(chart["hits"]) > 0 and len(chart["hits"][0]) == 2


# ------------------------------------------------------------------ oblique


def test_cabinet_projection_of_a_unit_cube():
    d = 6.0
    cam = Camera.look_at([0, 0, d], [0, 0, 0], width=400, height=400, fov_y=30, near=1, far=20, O=1.0,
                         oblique=projection.OBLIQUE_PRESETS["cabinet"])
    front = np.array([[-0.5, -0.5, 0.5], [0.5, -0.5, 0.5]])  # a front edge, on the focus plane's side
    back = front - [0, 0, 1.0]  # the receding edge's far end
    f0, f1 = cam.project(front)
    b0 = cam.project(back[:1])[0]
    receding = b0 - f0
    angle = math.degrees(math.atan2(-receding[1], receding[0]))  # raster y is down
    assert angle == pytest.approx(45.0, abs=1e-9)
    assert np.linalg.norm(receding) == pytest.approx(0.5 * np.linalg.norm(f1 - f0), rel=1e-9)
    # cavalier: full length; and the view volume becomes a parallelepiped
    cav = cam.with_(sheared_from_eye=projection.oblique_shear(*projection.OBLIQUE_PRESETS["cavalier"], about=d))
    b0, f0, f1 = cav.project(back[:1])[0], *cav.project(front)
    assert np.linalg.norm(b0 - f0) == pytest.approx(np.linalg.norm(f1 - f0), rel=1e-9)
    corners = volume.view_volume(cam)
    sides = corners[4:] - corners[:4]
    np.testing.assert_allclose(sides, np.broadcast_to(sides[0], sides.shape), atol=1e-9)
    assert abs(np.dot(sides[0] / np.linalg.norm(sides[0]), [0, 0, -1])) < 0.999  # slanted, not a box


def test_oblique_angle_is_sweepable(make_job):
    raw = scene_dict(OBJECTS, dict(PRIMARY, O=1.0, projection={"oblique": {"angle": 0, "factor": 0.5}}),
                     frames=3, vary={"cameras.primary.projection.oblique.angle": {"from": 0, "to": 90}})
    job = make_job(raw=raw)
    shears = [frame_records.frame_cameras(c)["primary"].sheared_from_eye for c in job.frames]
    assert shears[0][1, 2] == pytest.approx(0) and shears[2][0, 2] == pytest.approx(0, abs=1e-12)
    assert shears[1][0, 2] == pytest.approx(shears[1][1, 2])  # 45 degrees


# ------------------------------------------------------------------ off-axis


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_off_axis_camera_maps_the_screen_corners_to_the_ndc_corners(O):
    ll, lr, ul = np.array([-0.8, 0.7, 0.0]), np.array([0.8, 0.7, 0.0]), np.array([-0.8, 1.6, 0.0])
    for eye in ([0.3, 1.0, 1.5], [-0.9, 1.5, 0.7], [2.0, 0.2, 3.0]):
        cam = Camera.from_screen(eye, ll, lr, ul, width=320, height=180, near=0.1, far=20, O=O)
        ndc_corners = spaces.transform_points(cam.clip_from_world, cam.screen)
        np.testing.assert_allclose(ndc_corners[:, :2], [[-1, -1], [1, -1], [1, 1], [-1, 1]], atol=1e-12)
    # a tilted screen works the same
    rot = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    cam = Camera.from_screen(rot @ [0.2, 1.1, 2.0], rot @ ll, rot @ lr, rot @ ul, width=320, height=180,
                             near=0.1, far=20, O=O)
    np.testing.assert_allclose(spaces.transform_points(cam.clip_from_world, cam.screen)[:, :2],
                               [[-1, -1], [1, -1], [1, 1], [-1, 1]], atol=1e-9)


@pytest.mark.parametrize("camera,message", [
    ({"fov_y": 40}, "screen: the screen decides the view; do not give fov_y"),
    ({"screen": {"lower_left": [0, 0, 0], "lower_right": [1, 0, 0], "upper_left": [0.3, 1, 0]}},
     "screen: the corners must make a rectangle"),
    ({"eye": [0, 0.5, -2]}, "the eye must be in front of the screen"),
])
def test_off_axis_config_errors(camera, message):
    cam = {"eye": [0, 0.5, 2], "screen": {"lower_left": [-1, 0, 0], "lower_right": [1, 0, 0],
                                          "upper_left": [-1, 1, 0]}} | camera
    with pytest.raises(errors.ConfigError, match=re.escape(message)):
        schema.validate(scene_dict(camera=cam))


def test_panel_kind_names_are_reserved():
    raw = scene_dict()
    raw["cameras"]["ndc"] = {"eye": [1, 1, 1]}
    with pytest.raises(errors.ConfigError, match="'ndc' is a panel kind"):
        schema.validate(raw)
    with pytest.raises(errors.ConfigError, match="give stage or divide, not both"):
        schema.validate(scene_dict(ndc_panel={"stage": "clip", "divide": 0.5}))
    assert schema.validate(scene_dict(ndc_panel={"stage": "clip"})).ndc_panel.divide == 0.0


# ------------------------------------------------------------------ SVG


def test_svg_parses_and_its_lines_end_where_the_raster_draws_them(make_job):
    raw = scene_dict([{"shape": "box", "size": [9, 6, 0.5], "center": [0, 0, -4], "color": [1, 1, 1]}],
                     dict(PRIMARY, far=12), width=200, height=120, panels=["primary", "observer"],
                     output={"vector": "svg"})
    raw["cameras"]["observer"] = {"eye": [9, 5, 9], "target": [0, 0.5, 1], "fov_y": 50, "near": 0.3, "far": 60}
    raw["overlay"] = {"view_volume": {"faces": False}, "rays": {"grid": [4, 3], "misses": True}}
    job = make_job(raw=raw)
    frame = renderer.render_frame(job, 0)
    record = frame_write.write_frame(job, frame)
    root = ElementTree.parse(job.out_dir / record["files"]["vector"]).getroot()
    assert root.get("data-projrender-digest") == job.digest
    ns = {"s": "http://www.w3.org/2000/svg"}
    groups = root.findall("s:g", ns)
    # two panels, and the label strip under them when the plan moved the matrix there (a 200x120 panel)
    assert len(groups) == 2 + (frame.strip is not None) and groups[1].get("transform") == "translate(200 0)"
    lines = [[float(line.get(k)) for k in ("x1", "y1", "x2", "y2")] for line in groups[1].findall("s:line", ns)]
    # the rays (opaque: vectors; the translucent edges and misses are raster patches), clipped as the
    # raster clips them; a ray the sphere hides in part is its visible runs, each on the clipped segment
    observer = frame.cameras["observer"]
    target = target_mod.Target.blank(np.zeros((120, 200, 3), np.float32), observer.clip_from_eye,
                                 observer.eye_from_world)
    m = frame.samples.mask
    assert m.sum() >= 6
    _, screen, _, _ = clip.clip_segments(target, frame.samples.hit[m], frame.samples.near[m])
    assert len(lines) >= len(screen)

    def on_segment(p, seg):
        a, b = seg[:2], seg[2:]
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
        return np.hypot(*(a + t * (b - a) - p)) < 1e-3

    for line in np.array(lines):
        assert any(on_segment(line[:2], seg) and on_segment(line[2:], seg) for seg in screen), line
    assert groups[1].find("s:image", ns) is not None and len(groups[1].findall("s:text", ns)) >= 1
    # the sampled pixels on the primary panel: the opaque dots are circles, drawn after the image that holds
    # their translucent dark rings (base, rings)
    children = [c.tag.split("}")[1] for c in groups[0]]
    assert children.count("circle") == int(frame.samples.mask.sum())
    assert children[:2] == ["image", "image"] and children.index("circle") == 2


@pytest.mark.parametrize("background", [(1.0, 1.0, 1.0), (0.92, 0.92, 0.9), (0.0, 0.0, 0.0), (0.003, 0.003, 0.005)])
def test_the_depth_chart_has_ink_that_reads_on_its_background(background):
    """Dark ink on light backgrounds (the light theme), light ink on dark ones:
    the chart's text (its darkest, or lightest, pixels) reaches WCAG 4.5 : 1."""
    from projrender.drawing import labels

    cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=320, height=180, fov_y=40, near=0.5, far=40, O=0.3)
    img = depth_panel.depth_panel(320, 180, cam, None, "unorm24", 40.0, 12, background)
    lum = labels.luminance(img.reshape(-1, 3))
    bg = float(labels.luminance(np.asarray(background, np.float64)[None])[0])
    ink = lum.min() if bg > depth_panel.CHART_LIGHT_BACKGROUND else lum.max()
    assert float(labels.contrast(np.array([ink]), bg).min()) >= 4.5
