"""The centre of projection as a homogeneous point (issue 21, item 5).

Every expectation here is a closed form worked out from the definitions, not
from the null vector under test:

- the look-at pose: right = up x back, up' = back x right, back = (eye -
  target) / |eye - target| (the eye looks down -z);
- the blend P(O) is a perspective camera moved back by D = d O / (1 - O)
  along +z_eye (docs/design.md, "The centre of projection");
- the oblique shear maps x' = x - k_x (z + a), y' = y - k_y (z + a), z' = z
  (k = factor (cos angle, sin angle), a = the focus distance). The rays of the
  orthographic camera are parallel to z' in sheared space, so in eye space
  the direction of projection d has d'= (d_x - k_x d_z, d_y - k_y d_z, d_z)
  parallel to (0, 0, 1): d = (k_x, k_y, 1) / sqrt(1 + factor^2), tilted off
  the view axis by arctan(factor) (26.57 deg for cabinet, 45 for cavalier).
  Seen in a top view (the x-z plane) the cabinet rays lean by
  arctan(factor cos angle) = arcsin(1/3) = 19.47 deg: that is the "19.5
  degrees" once reported, the tilt's shadow on one plane, not the tilt;
- a finite centre of the sheared blend sits where the sheared camera's does,
  (0, 0, D) in sheared space, so in eye space at (k_x (D + a), k_y (D + a), D).
"""

import json
import math

import numpy as np
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.drawing import target as target_mod
from projrender.maths import projection
from projrender.maths.camera import Camera
from projrender.overlay import colours as colours_mod, draw as overlay_draw, volume
from projrender.pipeline import renderer
from projrender.schema.overlay import VirtualEyeOverlay

EYE, TARGET = np.array([1.5, 2.0, 6.0]), np.array([0.0, 0.5, 0.0])
#: (angle in degrees, factor): cabinet, cavalier and general ones
OBLIQUES = [(45.0, 0.5), (45.0, 1.0), (30.0, 0.7), (120.0, 0.3), (0.0, 2.0), (270.0, 0.25), (200.0, 1.5)]
#: what a null vector of a well-scaled matrix may leave in x_c, y_c, w_c
NULL_TOLERANCE = 1e-12


def pose(eye, target, up=(0.0, 1.0, 0.0)):
    """(right, up, back) of a look-at camera, world unit vectors, by hand."""
    back = np.subtract(eye, target) / np.linalg.norm(np.subtract(eye, target))
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    return right, np.cross(back, right), back


def world_vector(eye_vector, eye=EYE, target=TARGET):
    right, up, back = pose(eye, target)
    return eye_vector[0] * right + eye_vector[1] * up + eye_vector[2] * back


def oblique_direction_eye(angle_deg, factor):
    """The direction of projection towards the viewer, eye space, unit (closed form)."""
    a = math.radians(angle_deg)
    return np.array([factor * math.cos(a), factor * math.sin(a), 1.0]) / math.hypot(1.0, factor)


def unit_h(point):
    """A finite point as the unit homogeneous vector with w > 0."""
    h = np.append(point, 1.0)
    return h / np.linalg.norm(h)


def oblique_camera(angle, factor, O=1.0, far=20.0, eye=EYE, target=TARGET, **kw):
    return Camera.look_at(eye, target, width=160, height=90, near=0.8, far=far, O=O, oblique=(angle, factor), **kw)


def assert_is_the_null_vector(cam, h):
    """clip_from_world @ h is (0, 0, z_c < 0, 0): every ray passes through h,
    and it lies on the viewer's side of the near plane."""
    clip = cam.clip_from_world @ h
    scale = np.linalg.norm(cam.clip_from_world)
    np.testing.assert_allclose(clip[[0, 1, 3]], 0.0, atol=NULL_TOLERANCE * scale)
    assert clip[2] <= 0.0 and np.linalg.norm(h) == pytest.approx(1.0, abs=1e-15)


# ------------------------------------------------------------------ at infinity


@pytest.mark.parametrize("angle,factor", OBLIQUES)
def test_direction_of_projection_of_oblique_cameras_is_the_sheared_rays(angle, factor):
    cam = oblique_camera(angle, factor)
    h = cam.center_of_projection_h()
    assert h[3] == 0.0
    expected = world_vector(oblique_direction_eye(angle, factor))
    np.testing.assert_allclose(h[:3], expected, atol=1e-12)
    assert_is_the_null_vector(cam, h)
    # tilted off the view axis by arctan(factor), towards the receding angle
    back = pose(EYE, TARGET)[2]
    assert math.degrees(math.acos(h[:3] @ back)) == pytest.approx(math.degrees(math.atan(factor)), abs=1e-9)
    # and along the camera's own rays (which go from the near plane away from the viewer)
    _, d = cam.rays_ndc(np.array([-0.9, 0.0, 0.7]), np.array([0.8, 0.0, -0.6]))
    np.testing.assert_allclose(-d / np.linalg.norm(d, axis=1, keepdims=True), np.broadcast_to(h[:3], d.shape),
                               atol=1e-12)


def test_cabinet_and_cavalier_tilts_in_numbers():
    cabinet = projection.OBLIQUE_PRESETS["cabinet"]
    cavalier = projection.OBLIQUE_PRESETS["cavalier"]
    cam = Camera.look_at([0, 0, 6], [0, 0, 0], width=64, height=48, near=2, far=14, O=1.0, oblique=cabinet)
    d = cam.center_of_projection_h()
    # the world axes are the eye axes here: (0.5 cos 45, 0.5 sin 45, 1) / sqrt(1.25)
    np.testing.assert_allclose(d, [1 / math.sqrt(10), 1 / math.sqrt(10), 2 / math.sqrt(5), 0.0], atol=1e-15)
    assert math.degrees(math.atan2(math.hypot(d[0], d[1]), d[2])) == pytest.approx(26.565051177, abs=1e-9)
    # the "19.5 degrees": the same rays seen in a top view, tan = 0.5 cos 45 (sin = 1/3)
    assert math.degrees(math.atan2(d[0], d[2])) == pytest.approx(19.471220634, abs=1e-9)
    assert d[0] / math.hypot(d[0], d[2]) == pytest.approx(1 / 3, abs=1e-15)
    cam = cam.with_(sheared_from_eye=projection.oblique_shear(*cavalier, about=cam.focus))
    d = cam.center_of_projection_h()
    np.testing.assert_allclose(d, [0.5, 0.5, math.sqrt(0.5), 0.0], atol=1e-15)
    assert math.degrees(math.atan2(math.hypot(d[0], d[1]), d[2])) == pytest.approx(45.0, abs=1e-12)


@pytest.mark.parametrize("O", [1.0, 0.5])
def test_the_sign_comes_from_the_geometry_not_from_the_minors(O):
    """A mirrored image (x_c negated) has the same rays and so the same
    centre, though every 3x3 minor of rows 0, 1 and 3 changes sign."""
    cam = oblique_camera(45.0, 0.5, O=O)
    mirrored = np.diag([-1.0, 1.0, 1.0, 1.0]) @ cam.clip_from_world
    D, a = cam.focus * O / (1 - O) if O < 1 else 0.0, cam.focus
    k = 0.5 * math.sqrt(0.5)
    expected = (np.append(world_vector(oblique_direction_eye(45.0, 0.5)), 0.0) if O == 1.0
                else unit_h(EYE + world_vector([k * (D + a), k * (D + a), D])))
    for m in (cam.clip_from_world, mirrored):
        np.testing.assert_allclose(projection.center_of_projection_h(m), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("far", [20.0, math.inf])
def test_orthographic_direction_is_the_back_axis_also_for_an_infinite_far_plane(far):
    cam = Camera.look_at(EYE, TARGET, width=160, height=90, near=0.8, far=far, O=1.0)
    h = cam.center_of_projection_h()
    np.testing.assert_allclose(h, np.append(pose(EYE, TARGET)[2], 0.0), atol=1e-15)
    assert cam.center_of_projection() is None


def test_infinite_far_plane_at_O1_is_oriented_by_the_back_axis_only():
    """The limit P_o with far = inf sends every depth to z_n = -1: its matrix
    cannot tell the viewer's side from the scene's, so the direction needs the
    camera's back axis (and without it, it is an error, not a guess)."""
    cam = oblique_camera(45.0, 0.5, far=math.inf)
    expected = world_vector(oblique_direction_eye(45.0, 0.5))
    np.testing.assert_allclose(cam.center_of_projection_h(), np.append(expected, 0.0), atol=1e-12)
    with pytest.raises(ValueError, match="back axis"):
        projection.center_of_projection_h(cam.clip_from_world)
    # a finite far plane has the same rows 0, 1 and 3 and orients it alone
    np.testing.assert_allclose(projection.center_of_projection_h(oblique_camera(45.0, 0.5).clip_from_world),
                               np.append(expected, 0.0), atol=1e-12)


@pytest.mark.parametrize("angle,factor", [(45.0, 0.5), (45.0, 1.0), (0.0, 0.0), (150.0, 0.8)])
@pytest.mark.parametrize("far", [20.0, math.inf])
def test_the_unit_vector_is_continuous_as_O_goes_to_one(angle, factor, far):
    """w > 0 for the finite centre and the sign rule at w = 0 agree: the unit
    vector of the centre just before O = 1 is the direction at O = 1."""
    near_one = oblique_camera(angle, factor, O=1.0 - 1e-9, far=far).center_of_projection_h()
    one = oblique_camera(angle, factor, O=1.0, far=far).center_of_projection_h()
    assert near_one[3] > 0.0 and one[3] == 0.0
    np.testing.assert_allclose(near_one, one, atol=1e-6)


# ------------------------------------------------------------------ finite centres


@pytest.mark.parametrize("O", [0.0, 0.25, 0.5, 0.9, 0.999])
@pytest.mark.parametrize("frustum", [None, (-0.3, 0.5, -0.2, 0.25)])
def test_blended_centre_is_D_behind_the_eye(O, frustum):
    d = 5.0
    cam = Camera.look_at(EYE, TARGET, width=160, height=90, near=0.8, far=20.0, O=O, focus=d, frustum=frustum)
    point = EYE + d * O / (1 - O) * pose(EYE, TARGET)[2]
    h = cam.center_of_projection_h()
    np.testing.assert_allclose(h, unit_h(point), rtol=1e-9, atol=1e-12)
    assert_is_the_null_vector(cam, h)
    np.testing.assert_allclose(cam.center_of_projection(), point, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("angle,factor", OBLIQUES[:4])
@pytest.mark.parametrize("O", [0.0, 0.4, 0.8])
def test_sheared_blend_centre_is_the_sheared_cameras_moved_back(angle, factor, O):
    cam = oblique_camera(angle, factor, O=O)
    a, D = cam.focus, cam.focus * O / (1 - O)
    k = factor * np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    point = EYE + world_vector([k[0] * (D + a), k[1] * (D + a), D])
    h = cam.center_of_projection_h()
    np.testing.assert_allclose(h, unit_h(point), rtol=1e-9, atol=1e-12)
    assert_is_the_null_vector(cam, h)


SCREEN = dict(lower_left=[-1.2, 0.2, -1.0], lower_right=[1.0, 0.2, -1.0], upper_left=[-1.2, 1.6, -1.0])


@pytest.mark.parametrize("O", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("oblique", [None, (45.0, 0.5)])
def test_off_axis_screen_centre_is_the_eye_moved_along_the_screen_normal(O, oblique):
    eye = np.array([0.7, 1.3, 2.5])  # off the screen's centre: an asymmetric frustum
    cam = Camera.from_screen(eye, **SCREEN, width=160, height=90, near=0.3, far=20.0, O=O, oblique=oblique)
    normal, dist = np.array([0.0, 0.0, 1.0]), 3.5  # the screen lies in z = -1, facing +z
    h = cam.center_of_projection_h()
    assert_is_the_null_vector(cam, h)
    if oblique is None and O == 0.0:
        np.testing.assert_allclose(h, unit_h(eye), atol=1e-12)  # the eye itself
    if oblique is None and O == 0.5:
        np.testing.assert_allclose(h, unit_h(eye + dist * normal), atol=1e-12)  # D = d O / (1 - O) = d
    if oblique is None and O == 1.0:
        np.testing.assert_allclose(h, [0.0, 0.0, 1.0, 0.0], atol=1e-15)  # the screen's normal
    if oblique is not None and O == 1.0:  # the eye axes are the world axes
        np.testing.assert_allclose(h, np.append(oblique_direction_eye(*oblique), 0.0), atol=1e-12)


def test_center_of_projection_is_the_affine_reading_of_the_homogeneous_point():
    for cam in (oblique_camera(45.0, 0.5, O=0.6), oblique_camera(45.0, 0.5, O=1.0),
                Camera.look_at(EYE, TARGET, width=64, height=48, O=0.3)):
        h, cop = cam.center_of_projection_h(), cam.center_of_projection()
        if h[3] == 0.0:
            assert cop is None
        else:
            np.testing.assert_allclose(cop, h[:3] / h[3], rtol=1e-12)


# ------------------------------------------------------------------ drawing


def test_virtual_eye_direction_uses_the_homogeneous_centre():
    primary = oblique_camera(45.0, 0.5)
    observer = Camera.look_at([-6, 5, 9], [0, 0, -1], width=160, height=90, fov_y=50, near=0.3, far=80)
    cop, h = volume.virtual_eye(primary)
    assert cop is None
    np.testing.assert_allclose(h, np.append(world_vector(oblique_direction_eye(45.0, 0.5)), 0.0), atol=1e-12)
    clip = volume.virtual_eye_direction(observer.clip_from_world, h)
    np.testing.assert_allclose(clip, observer.clip_from_world @ h, atol=1e-15)


def arrow_angle(image: np.ndarray, box=None) -> float:
    """The direction (degrees, raster: x right, y down) from the panel's centre
    to the centroid of the drawn pixels (of ``box``): the arrow is symmetric
    about the line from the centre through its tip."""
    weight = image.max(axis=-1)
    if box is not None:
        mask = np.zeros_like(weight, dtype=bool)
        mask[max(0, box[1]):box[3], max(0, box[0]):box[2]] = True
        weight = np.where(mask, weight, 0.0)
    rows, cols = np.indices(weight.shape)
    cx, cy = (cols + 0.5) * weight, (rows + 0.5) * weight
    x, y = cx.sum() / weight.sum(), cy.sum() / weight.sum()
    h, w = weight.shape
    return math.degrees(math.atan2(y - h / 2, x - w / 2))


def ray_image_angle(observer: Camera, direction: np.ndarray) -> float:
    """The raster direction (degrees) in which a ray along ``direction``
    through the observer panel's centre moves, by a finite step."""
    right, up, back = pose(observer.eye, observer.eye - observer.world_from_eye[:3, 2])
    q = observer.eye - 10.0 * back  # on the observer's axis: the panel centre
    a, b = observer.project(np.array([q, q + 1e-4 * direction]))
    return math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))


def angle_between(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


OBSERVERS = [([-6, 5, 9], [0, 0, -1]), ([9, 6, 9], [0, 0, -1]), ([10, 1, -2], [0, 0, -1])]


@pytest.mark.parametrize("observer_pose", OBSERVERS)
def test_the_drawn_arrow_points_along_the_sheared_rays(observer_pose):
    primary = Camera.look_at([0, 0, 6], [0, 0, 0], width=160, height=90, near=2, far=14, O=1.0,
                             oblique=projection.OBLIQUE_PRESETS["cabinet"])
    observer = Camera.look_at(*observer_pose, width=320, height=180, fov_y=50, near=0.3, far=80)
    expected = ray_image_angle(observer, oblique_direction_eye(45.0, 0.5))  # world axes = eye axes
    along_axis = ray_image_angle(observer, np.array([0.0, 0.0, 1.0]))
    assert angle_between(expected, along_axis) > 10.0  # the test tells the two apart
    image = np.zeros((180, 320, 3), np.float32)
    target = target_mod.Target.blank(image, observer.clip_from_eye, observer.eye_from_world)
    opts = VirtualEyeOverlay(color=(0.0, 1.0, 0.0))
    label, box = overlay_draw._virtual_eye(target, primary, None, opts, 24, colours_mod.theme_colours(None))
    assert label.text == "virtual eye: at infinity"
    assert angle_between(arrow_angle(image), expected) < 0.5


def test_the_drawn_arrow_points_at_a_finite_centre_off_a_wide_panel():
    """Off the panel but in front of the observer, the arrow points from the
    panel's centre at the centre's raster position: ndc steps are scaled by
    (W, H) / 2, so a 16:9 panel does not bend it."""
    primary = Camera.look_at([0, 1, 6], [0, 0.5, 0], width=160, height=90, near=1, far=20, O=0.6)
    observer = Camera.look_at([9, 5, 8], [0, 0.5, 1], width=320, height=180, fov_y=50, near=0.5, far=60)
    cop = centre_by_hand(primary, 0.6)
    xy = observer.project(cop[None])[0]
    assert not (0 <= xy[0] < 320 and 0 <= xy[1] < 180)  # off the panel
    expected = math.degrees(math.atan2(xy[1] - 90, xy[0] - 160))
    image = np.zeros((180, 320, 3), np.float32)
    target = target_mod.Target.blank(image, observer.clip_from_eye, observer.eye_from_world)
    label, _ = overlay_draw._virtual_eye(target, primary, primary.center_of_projection(),
                                         VirtualEyeOverlay(color=(0.0, 1.0, 0.0)), 24, colours_mod.theme_colours(None))
    assert label.text.endswith("behind")
    assert angle_between(arrow_angle(image), expected) < 0.5


def centre_by_hand(camera: Camera, O: float) -> np.ndarray:
    """The finite centre, by hand: d O / (1 - O) behind the eye."""
    return camera.eye + camera.focus * O / (1 - O) * pose(camera.eye, camera.eye - camera.world_from_eye[:3, 2])[2]


def test_the_rendered_observer_panel_points_its_arrow_along_the_sheared_rays(make_job):
    objects = [{"shape": "box", "size": 1.0, "center": [0, 0, 0], "color": [0.3, 0.3, 0.3]}]
    primary = {"eye": [0, 0, 6], "target": [0, 0, 0], "fov_y": 40, "near": 2, "far": 14, "O": 1.0,
               "projection": {"oblique": {"angle": 45, "factor": 0.5}}}
    observer_pose = OBSERVERS[0]
    images = []
    for colour in ([0.0, 1.0, 0.0], [1.0, 0.0, 1.0]):
        raw = scene_dict(objects, width=240, height=135, panels=["observer"],
                         overlay={"rays": {"show": False}, "virtual_eye": {"color": colour}})
        raw["cameras"] = {"primary": primary, "observer": {"eye": observer_pose[0], "target": observer_pose[1],
                                                           "fov_y": 50, "near": 0.3, "far": 80}}
        frame = renderer.render_frame(make_job(raw=raw), 0)
        (box,) = frame.layout["observer"].obstacles  # the arrow's box: no label goes there
        images.append(frame.panels["observer"])
    # only the arrow changes colour inside its box
    observer = frame.cameras["observer"]
    expected = ray_image_angle(observer, oblique_direction_eye(45.0, 0.5))
    assert angle_between(arrow_angle(np.abs(images[0] - images[1]), box), expected) < 0.5


# ------------------------------------------------------------------ the manifest


def test_manifest_records_the_homogeneous_centre_in_world_space(make_job):
    primary = {"eye": EYE.tolist(), "target": TARGET.tolist(), "fov_y": 40, "near": 0.8, "far": 20, "focus": 5.0,
               "projection": {"oblique": {"angle": 30, "factor": 0.7}}}
    raw = scene_dict(None, primary, width=32, height=24, frames=2, vary={"cameras.primary.O": [0.5, 1.0]})
    summary = batch_sweep.render_sweep(make_job(raw=raw))
    manifest = json.loads(summary.manifest.read_text())
    half, one = (f["cameras"]["primary"] for f in manifest["frames"])
    k = 0.7 * np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
    point = EYE + world_vector([k[0] * 10.0, k[1] * 10.0, 5.0])  # D = 5, a = 5
    np.testing.assert_allclose(half["center_of_projection_h"], unit_h(point), atol=1e-12)
    np.testing.assert_allclose(half["center_of_projection"], point, atol=1e-9)
    assert one["center_of_projection"] is None and one["center_of_projection_h"][3] == 0.0
    np.testing.assert_allclose(one["center_of_projection_h"][:3], world_vector(oblique_direction_eye(30, 0.7)),
                               atol=1e-12)
    for cam in (half, one):
        clip_from_world = np.array(cam["clip_from_eye"]) @ np.array(cam["eye_from_world"])
        np.testing.assert_allclose((clip_from_world @ cam["center_of_projection_h"])[[0, 1, 3]], 0.0, atol=1e-12)


def test_an_orthographic_camera_with_an_infinite_far_plane_looks_back_along_its_own_axis():
    """P_o with far = inf has a depth row that does not see depth: the
    direction of projection is oriented by the camera's back axis, +z_eye,
    which is (eye - target) / |eye - target| whatever the eye's position."""
    for eye, target in (((0.0, 0.0, -10.0), (0.0, 0.0, -20.0)), ((3.0, -4.0, 12.0), (3.0, 4.0, -3.0))):
        cam = Camera.look_at(eye, target, width=64, height=48, fov_y=40.0, near=0.5, far=math.inf, O=1.0)
        back = np.subtract(eye, target) / np.linalg.norm(np.subtract(eye, target))
        np.testing.assert_allclose(cam.center_of_projection_h(), [*back, 0.0], rtol=0, atol=1e-12)
