"""Exactness claims against expectations computed here from the camera's and
the scene's parameters alone (issue 27): the depth of flat geometry, the
view volume's corners in eye space, the explorer's layer switches."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from projrender.pipeline.jobs import job_from_dict
from projrender.pipeline.records import frame_cameras
from projrender.pipeline.renderer import trace_views
from projrender.tracing.base import refine_pixels

W, H = 64, 48
#: The camera at the origin looking down -z with y up: its eye space is the world, so an eye depth is -z.
POSE = {"eye": [0.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "up": [0.0, 1.0, 0.0]}
#: Relative error of the refined (float64) depth; of a float32 depth, in units of its last place.
REFINED_RTOL, FLOAT32_ULPS = 1e-12, 4
CAMERAS = {
    "perspective": {"O": 0.0, "fov_y": 50},
    "blend": {"O": 0.5, "fov_y": 50},
    "orthographic": {"O": 1.0, "fov_y": 50},
    "oblique": {"O": 0.0, "fov_y": 50, "projection": {"oblique": "cavalier"}},
    "off-axis": {"O": 0.0, "frustum": [-0.03, 0.07, -0.02, 0.05]},
}


def wall(distance: float, tilt: float = 0.0) -> dict:
    """A plane facing the camera at eye depth ``distance`` (turned upright: rotate x 90 degrees)."""
    return {"shape": "plane", "size": [5000.0, 5000.0], "rotate": [90.0, 0.0, 0.0], "center": [0.0, 0.0, -distance],
            "color": [0.5, 0.5, 0.5]}


def job_of(camera: dict, objects: list[dict], refine: bool = True):
    data = {"image": {"width": W, "height": H}, "scene": {"objects": objects},
            "cameras": {"primary": {**POSE, "near": 0.5, "far": 1000.0, **camera}},
            "trace": {"refine": refine}, "output": {"aovs": ["depth"]}}
    return job_from_dict(data, "/tmp/x")


@pytest.mark.parametrize("kind", CAMERAS)
@pytest.mark.parametrize("distance", [3.0, 17.25, 250.0])
def test_the_refined_depth_of_a_facing_wall_is_its_distance(kind, distance):
    """Every pixel's ray meets the wall z = -distance, whatever the projection:
    its eye depth is the distance. The refined float64 t, taken along the
    pixel's ray, lands there to 1e-12; the depth AOV is that, rounded to float32."""
    job = job_of(CAMERAS[kind], [wall(distance)])
    tracer = job.tracer()
    camera = frame_cameras(job.frames[0])["primary"]
    hits, _ = tracer.trace_pixels(camera, (0, H), None, 1.0)
    idx = np.flatnonzero(hits.geom_id >= 0)
    assert len(idx) == W * H  # the wall fills the view
    t = refine_pixels(tracer, camera, (0, H), None, hits, idx)
    origins, directions = camera.pixel_rays(tracer.origin, None, (0, H), np.float64)
    z = (origins[idx, 2] + t * directions[idx, 2]) + tracer.origin[2]  # world z = eye z here
    assert np.abs(-z - distance).max() <= REFINED_RTOL * distance
    depth = trace_views(job, job.frames[0], aovs={"depth"})["primary"].depth
    assert np.array_equal(depth, np.full((H, W), np.float32(distance)))  # the exact depth, rounded once


@pytest.mark.parametrize("kind", CAMERAS)
def test_the_unrefined_depth_is_the_distance_to_float32_rounding(kind):
    distance = 17.25
    job = job_of(CAMERAS[kind], [wall(distance)], refine=False)
    depth = trace_views(job, job.frames[0], aovs={"depth"})["primary"].depth.astype(np.float64)
    assert np.abs(depth - distance).max() <= FLOAT32_ULPS * np.spacing(np.float32(distance))


def test_the_depth_of_a_boxs_front_face_is_its_distance():
    """A box 2 units deep, its front face at eye depth 9: the pixels that see
    the front face have depth 9 (to 1e-12 refined), the rest see the wall at 40."""
    box = {"shape": "box", "size": [3.0, 2.0, 2.0], "center": [0.4, -0.3, -10.0], "color": [0.8, 0.2, 0.2]}
    job = job_of(CAMERAS["perspective"], [box, wall(40.0)])
    depth = trace_views(job, job.frames[0], aovs={"depth"})["primary"].depth
    values = set(np.unique(depth).tolist())
    assert values == {float(np.float32(9.0)), float(np.float32(40.0))}


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
def test_the_view_volume_corners_lie_on_the_near_and_far_planes(O):
    """The view volume's corners in eye space (the camera at the origin looking
    down -z: eye space is the world): four at z = -near, four at z = -far; at
    O = 0 each at x = +-depth tan(fov/2) aspect, y = +-depth tan(fov/2)."""
    from projrender.overlay.volume import view_volume

    near, far, fov = 0.5, 12.0, 50.0
    job = job_of({"O": O, "fov_y": fov, "near": near, "far": far}, [wall(6.0)])
    corners = view_volume(frame_cameras(job.frames[0])["primary"])
    z = np.sort(corners[:, 2])
    assert np.allclose(z[:4], -far, rtol=1e-12) and np.allclose(z[4:], -near, rtol=1e-12)
    if O == 0.0:
        depth = -corners[:, 2]
        ty = math.tan(math.radians(fov) / 2)
        assert np.allclose(np.abs(corners[:, 1]), depth * ty, rtol=1e-12)
        assert np.allclose(np.abs(corners[:, 0]), depth * ty * W / H, rtol=1e-12)


#: Each layer the explorer and the live page switch, and the config key that switches it: written out.
LAYER_KEYS = {
    "rays": ("overlay", "rays", "show"),
    "markers": ("overlay", "rays", "markers"),
    "probes": ("overlay", "rays", "probes"),
    "view_volume": ("overlay", "view_volume", "show"),
    "image_plane": ("overlay", "image_plane", "show"),
    "virtual_eye": ("overlay", "virtual_eye", "show"),
    "vanishing": ("overlay", "vanishing", "show"),
    "edges": ("overlay", "edges", "show"),
    "labels": ("overlay", "labels", "titles"),
    "matrix": ("overlay", "labels", "matrix"),
}


def test_the_layer_switches_are_the_keys_written_out():
    from projrender.live.state import LAYERS as LIVE
    from projrender.products.explorer import LAYERS as EXPLORER

    assert EXPLORER == LAYER_KEYS and LIVE == LAYER_KEYS


def test_a_layer_off_is_the_config_with_its_key_edited_by_hand():
    """config_without (what the explorer's patches are rendered from) of the view
    volume and the markers is the config with those two keys written in by hand."""
    from projrender.products.explorer import config_without

    base = {"image": {"width": W, "height": H}, "scene": {"objects": [wall(5.0)]},
            "cameras": {"primary": {**POSE}}, "overlay": {"rays": {"grid": [3, 2]}}}
    by_hand = copy.deepcopy(base)
    by_hand["overlay"]["view_volume"] = {"show": False}
    by_hand["overlay"]["rays"]["markers"] = False
    assert config_without(base, "view_volume", "markers") == by_hand


# ---------------------------------------------------------------- the refinement, on any plane and any pose

from projrender.maths.camera import Camera  # noqa: E402
from projrender.tracing import make_tracer  # noqa: E402
from projrender.tracing.base import Hits  # noqa: E402

#: A plane with no zero component in its normal, through a point off every axis.
TILTED_NORMAL, TILTED_POINT = np.array([0.3, -0.5, 0.8]), np.array([0.4, -0.2, -7.0])


def tilted_triangle(size: float = 1e3) -> tuple[np.ndarray, np.ndarray]:
    """One large triangle of the plane (n, p), wound so that its normal is +n."""
    n = TILTED_NORMAL / np.linalg.norm(TILTED_NORMAL)
    u = np.cross(n, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    v = TILTED_POINT + size * np.array([u, -0.5 * u + 0.87 * w, -0.5 * u - 0.87 * w])
    return v, np.array([[0, 1, 2]])


@pytest.mark.parametrize("backend", ["packets", "embree"])
def test_the_refined_t_of_a_rolled_camera_on_a_tilted_plane_is_the_ray_plane_distance(backend):
    """t = (n . p - n . o) / (n . d) along each pixel's ray (Camera.pixel_rays
    in float64), worked out here, for a camera rolled and tilted so that
    every component of its rays' bases and of the plane's normal counts."""
    v, f = tilted_triangle()
    tracer = make_tracer(backend, [(v, f)], threads=1)
    camera = Camera.look_at((1.5, 0.7, 2.0), (0.2, -0.4, -7.0), up=(0.35, 1.0, 0.2), width=W, height=H,
                            fov_y=40.0, near=0.5, far=100.0)
    hits, _ = tracer.trace_pixels(camera, (0, H), None, 1.0)
    idx = np.flatnonzero(hits.geom_id >= 0)
    assert len(idx) == W * H
    t = refine_pixels(tracer, camera, (0, H), None, hits, idx)
    o, d = camera.pixel_rays(tracer.origin, None, (0, H), np.float64)
    n, p = TILTED_NORMAL, TILTED_POINT - tracer.origin
    expected = (n @ p - o[idx] @ n) / (d[idx] @ n)
    np.testing.assert_allclose(t, expected, rtol=REFINED_RTOL, atol=0)
    given = tracer.refine(o[idx], d[idx], hits, idx)  # the same rays handed over: the same t
    np.testing.assert_allclose(given, expected, rtol=REFINED_RTOL, atol=0)
    tracer.close()


def test_a_ray_grazing_the_plane_keeps_the_tracers_t():
    """Where |n . d| < GRAZING_TOLERANCE |n| |d| the plane's t is a division by
    almost zero: the tracer's t is kept. |n| = 6 and |d| = 10 here, so the
    test of the cosine against the tolerance is seen to scale with both (and
    with the normal's y component: the plane is y = 0)."""
    v = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [3.0, 0.0, 0.0]])  # n = (0, 6, 0), the plane y = 0
    tracer = make_tracer("reference", [(v, np.array([[0, 1, 2]]))], threads=1, origin=np.zeros(3))
    cos = np.array([0.0, 0.5e-12, 2e-12, 0.6])  # |n . d| / (|n| |d|) of four rays
    d = np.column_stack([10.0 * np.sqrt(1.0 - cos ** 2), -10.0 * cos, np.zeros(4)])
    o = np.array([[0.1, 0.0, 0.2], [0.1, 1e-12, 0.2], [0.1, 1e-11, 0.2], [0.1, 3.0, 0.2]])
    hits = Hits(np.array([0.25, 0.5, 0.75, 0.1], np.float32), np.zeros(4, np.int32), np.zeros(4, np.int32),
                np.zeros((4, 3), np.float32))
    t = tracer.refine(o, d, hits, np.arange(4))
    assert t[:2].tolist() == [0.25, 0.5]  # grazing: the tracer's t
    assert t[2] == pytest.approx(1e-11 / (10.0 * 2e-12), rel=1e-9) and t[3] == pytest.approx(3.0 / 6.0, rel=1e-15)
    tracer.close()
