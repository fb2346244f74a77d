"""The AOV EXR as compositors read it: OpenEXR's standard worldToCamera and
worldToNDC attributes (M44f, row vectors, RenderMan's camera space and NDC:
ImfStandardAttributes.h) and the object ids as a UINT channel.

The header is read twice, with the OpenEXR package and by parsing the file's
bytes (so a transpose in the binding would show), and the matrices are held
to the manifest's and, independently of projrender's maths, to a camera
built here from the config's parameters: world points on the sphere, hit by
rays through pixel centres, must land on those pixel centres in NDC."""

import json
import math
import struct

import numpy as np
import OpenEXR
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.pipeline import jobs

WIDTH, HEIGHT = 64, 36
EYE, TARGET, UP = np.array([0.5, 1.0, 6.0]), np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
FOV_Y, NEAR, FAR = 40.0, 0.5, 30.0
SPHERE_CENTRE, SPHERE_RADIUS = np.array([-1.2, 0.0, 0.0]), 1.0
BOX_CENTRE, BOX_SIZE = np.array([1.3, 0.0, -0.5]), 1.2
#: Rays this far (relative) inside or outside an object's exact surface are
#: classified without doubt (the render's jittered sample and its tessellation
#: are within a pixel: 0.12 scene units here).
MARGIN = 0.15
#: OpenEXR's pixel type codes in a chlist (ImfPixelType.h).
EXR_UINT, EXR_HALF, EXR_FLOAT = 0, 1, 2
#: M44f is float32: what its elements keep of the float64 matrices.
F32_RTOL = 1e-6


@pytest.fixture(scope="module")
def render(tmp_path_factory):
    """Two frames, O = 0 (a pinhole the test can build) and O = 1, of a sphere
    (object 0) and a box (object 1) on a black background; returns the
    output folder and the manifest."""
    out = tmp_path_factory.mktemp("exr")
    objects = [{"shape": "sphere", "radius": SPHERE_RADIUS, "center": SPHERE_CENTRE.tolist(), "color": [1, 0.5, 0.2]},
               {"shape": "box", "size": BOX_SIZE, "center": BOX_CENTRE.tolist(), "color": [0.2, 0.5, 1]}]
    raw = scene_dict(objects, width=WIDTH, height=HEIGHT, frames=2,
                     camera={"eye": EYE.tolist(), "target": TARGET.tolist(), "fov_y": FOV_Y, "near": NEAR,
                             "far": FAR},
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     output={"aovs": ["depth", "object_id"]})
    batch_sweep.render_sweep(jobs.job_from_dict(raw, out))
    return out, json.loads((out / "manifest.json").read_text())


def raw_header(path) -> dict:
    """The EXR's header attributes straight from its bytes: {name: (type, value bytes)}."""
    data = path.read_bytes()
    assert data[:4] == b"\x76\x2f\x31\x01"
    pos, attrs = 8, {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        (size,) = struct.unpack_from("<i", data, type_end + 1)
        start = type_end + 5
        attrs[data[pos:name_end].decode()] = (data[name_end + 1:type_end].decode(), data[start:start + size])
        pos = start + size
    return attrs


def raw_channels(value: bytes) -> dict:
    """A chlist attribute's channels: {name: pixel type code}."""
    pos, out = 0, {}
    while value[pos] != 0:
        end = value.index(b"\0", pos)
        (kind,) = struct.unpack_from("<i", value, end + 1)
        out[value[pos:end].decode()] = kind
        pos = end + 1 + 16  # pixel type, pLinear + 3 reserved, x and y sampling
    return out


def raw_m44f(attrs: dict, name: str) -> np.ndarray:
    kind, value = attrs[name]
    assert kind == "m44f", f"{name} is {kind}, not OpenEXR's M44f"
    return np.frombuffer(value, "<f4").reshape(4, 4).astype(np.float64)  # Imath's x[i][j], row by row


def pinhole_basis():
    """The camera of the config, built here: (right, up, back) world unit vectors (gluLookAt's)."""
    back = (EYE - TARGET) / np.linalg.norm(EYE - TARGET)
    right = np.cross(UP, back)
    right /= np.linalg.norm(right)
    return right, np.cross(back, right), back


def pixel_rays():
    """World directions (H, W, 3) of the O = 0 camera's rays through every pixel centre."""
    right, up, back = pinhole_basis()
    tan_y = math.tan(math.radians(FOV_Y) / 2)
    cols, rows = np.meshgrid(np.arange(WIDTH) + 0.5, np.arange(HEIGHT) + 0.5)
    sx = (2 * cols / WIDTH - 1) * tan_y * WIDTH / HEIGHT
    sy = (1 - 2 * rows / HEIGHT) * tan_y
    d = sx[..., None] * right + sy[..., None] * up - back
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sphere_hits(d: np.ndarray, radius: float):
    """Distance along unit rays ``d`` from the eye to a sphere about SPHERE_CENTRE (NaN: missed)."""
    oc = EYE - SPHERE_CENTRE
    b = d @ oc
    disc = b * b - (oc @ oc - radius ** 2)
    with np.errstate(invalid="ignore"):
        return np.where(disc > 0, -b - np.sqrt(disc), np.nan)


def box_hit(d: np.ndarray, size: float) -> np.ndarray:
    """Whether unit rays ``d`` from the eye meet the axis-aligned cube of edge ``size`` about BOX_CENTRE."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (BOX_CENTRE - size / 2 - EYE) / d
        t1 = (BOX_CENTRE + size / 2 - EYE) / d
    near = np.minimum(t0, t1).max(axis=-1)
    far = np.maximum(t0, t1).min(axis=-1)
    return (near <= far) & (far > 0)


def times(points: np.ndarray, row_matrix: np.ndarray) -> np.ndarray:
    """World points (..., 3) as rows [x y z 1] times a 4x4 matrix (OpenEXR's convention)."""
    return np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1) @ row_matrix


@pytest.mark.parametrize("frame", [0, 1])
def test_attributes_reproduce_the_manifest(render, frame):
    out, manifest = render
    cam = manifest["frames"][frame]["cameras"]["primary"]
    eye_from_world, clip_from_eye = np.array(cam["eye_from_world"]), np.array(cam["clip_from_eye"])
    # OpenEXR's camera space looks down +z (left-handed); its NDC is [0, 1] with y down
    expected_camera = (np.diag([1.0, 1.0, -1.0, 1.0]) @ eye_from_world).T
    ndc01_from_clip = np.array([[0.5, 0, 0, 0.5], [0, -0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1]])
    expected_ndc = (ndc01_from_clip @ clip_from_eye @ eye_from_world).T
    path = out / manifest["frames"][frame]["files"]["aov_primary"]
    attrs = raw_header(path)
    with OpenEXR.File(str(path), header_only=True) as exr:
        header = dict(exr.header())  # the binding empties its dict when the file closes
    for name, expected in (("worldToCamera", expected_camera), ("worldToNDC", expected_ndc)):
        stored = raw_m44f(attrs, name)
        assert header[name].dtype == np.float32
        np.testing.assert_array_equal(header[name], stored)  # the package reads what the bytes say
        np.testing.assert_allclose(stored, expected, rtol=F32_RTOL, atol=F32_RTOL * np.abs(expected).max())
    # the record beside them still carries projrender's own matrices
    assert json.loads(header["projrender:camera"])["eye_from_world"] == cam["eye_from_world"]


def test_world_points_land_where_openexr_says(render):
    """Independently of projrender's maths: the exact sphere hit of the ray
    through each pixel centre of the O = 0 camera (built here from the
    config) times worldToNDC, divided by w, is that pixel centre over (W, H);
    times worldToCamera it is in front (z > 0) at the EXR's own depth Z."""
    out, manifest = render
    path = out / manifest["frames"][0]["files"]["aov_primary"]
    attrs = raw_header(path)
    to_camera, to_ndc = raw_m44f(attrs, "worldToCamera"), raw_m44f(attrs, "worldToNDC")
    d = pixel_rays()
    t = sphere_hits(d, SPHERE_RADIUS * (1 - MARGIN))  # well inside the silhouette
    inside = np.isfinite(t)
    assert inside.sum() > 100
    hits = EYE + sphere_hits(d, SPHERE_RADIUS)[inside][:, None] * d[inside]
    ndc = times(hits, to_ndc)
    ndc = ndc[:, :3] / ndc[:, 3:]
    rows, cols = np.nonzero(inside)
    np.testing.assert_allclose(ndc[:, 0], (cols + 0.5) / WIDTH, atol=1e-5)
    np.testing.assert_allclose(ndc[:, 1], (rows + 0.5) / HEIGHT, atol=1e-5)
    assert np.all((ndc[:, 2] > 0) & (ndc[:, 2] < 1))  # between the near (0) and far (1) planes
    camera = times(hits, to_camera)
    np.testing.assert_allclose(camera[:, 3], 1.0, atol=1e-6)  # a rigid motion (with a reflection)
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        depth = exr.channels()["Z"].pixels.copy()
    assert np.all(camera[:, 2] > 0)
    # the render samples a jittered point of the pixel on a mesh inscribed in the sphere: within 0.05
    np.testing.assert_allclose(camera[:, 2], depth[inside], atol=0.05)
    # the corners of the picture: the far plane's corner rays land on NDC's corners, z = 1
    right, up, back = pinhole_basis()
    tan_y = math.tan(math.radians(FOV_Y) / 2)
    for sx, sy, corner in ((-1, 1, (0, 0)), (1, 1, (1, 0)), (-1, -1, (0, 1)), (1, -1, (1, 1))):
        p = EYE + FAR * (sx * tan_y * WIDTH / HEIGHT * right + sy * tan_y * up - back)
        q = times(p, to_ndc)
        np.testing.assert_allclose(q[:3] / q[3], [*corner, 1.0], atol=1e-5)


@pytest.mark.parametrize("frame", [0, 1])
def test_the_view_axis_lands_on_the_picture_centre_for_every_O(render, frame):
    out, manifest = render
    attrs = raw_header(out / manifest["frames"][frame]["files"]["aov_primary"])
    to_ndc, to_camera = raw_m44f(attrs, "worldToNDC"), raw_m44f(attrs, "worldToCamera")
    q = times(TARGET, to_ndc)
    np.testing.assert_allclose(q[:2] / q[3], [0.5, 0.5], atol=1e-6)
    np.testing.assert_allclose(times(TARGET, to_camera)[:3], [0, 0, np.linalg.norm(EYE - TARGET)], atol=1e-5)


def test_object_ids_are_a_uint_channel(render):
    out, manifest = render
    path = out / manifest["frames"][0]["files"]["aov_primary"]
    assert raw_channels(raw_header(path)["channels"][1]) == {
        "R": EXR_HALF, "G": EXR_HALF, "B": EXR_HALF, "A": EXR_HALF, "Z": EXR_FLOAT, "id": EXR_FLOAT,
        "objectid": EXR_UINT}
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        channels = exr.channels()
        assert channels["objectid"].type() == OpenEXR.UINT
        ids, float_ids = channels["objectid"].pixels.copy(), channels["id"].pixels.copy()
    assert ids.dtype == np.uint32 and ids.shape == (HEIGHT, WIDTH)
    # the float ids as before; nothing hit is -1 there and 0xFFFFFFFF (-1's 32 bits) here
    np.testing.assert_array_equal(ids.view(np.int32), float_ids.astype(np.int32))
    assert set(np.unique(float_ids)) == {-1.0, 0.0, 1.0}
    # and the objects' indices worked out here from the exact shapes
    d = pixel_rays()
    sphere = np.isfinite(sphere_hits(d, SPHERE_RADIUS * (1 - MARGIN)))
    box = box_hit(d, BOX_SIZE * (1 - MARGIN))
    near_sphere = np.isfinite(sphere_hits(d, SPHERE_RADIUS * (1 + MARGIN)))
    near_box = box_hit(d, BOX_SIZE * (1 + MARGIN))
    empty = ~near_sphere & ~near_box
    assert sphere.sum() > 100 and box.sum() > 50 and empty.sum() > 500
    assert np.all(ids[sphere & ~near_box] == 0)
    assert np.all(ids[box & ~near_sphere] == 1)
    assert np.all(ids[empty] == 0xFFFFFFFF)
