"""Scene building: shapes, placement, mesh files, tessellation rule, bad geometry."""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from projrender.errors import ConfigError
from projrender.geometry import clean, meshfile, scene
from projrender.maths.camera import Camera
from projrender.pipeline import renderer
from projrender.schema.shapes import SHAPES, tessellate

VIEW = Camera.look_at([0, 0, 10], [0, 0, 0], width=320, height=240, near=0.5, far=50)


def build(obj, views=(VIEW,), base_dir=".", validated=True):
    """build_scene of one object; ``validated=False`` skips the config's rules
    (sizes beyond its magnitude limit), to test the scene code's own robustness."""
    model = SHAPES[obj["shape"]] if "shape" in obj else None
    full = (model.model_validate(obj).model_dump() if validated else model.model_construct().model_dump() | obj) if model else \
        {"color": (0.8, 0.8, 0.8)} | obj
    return scene.build_scene([full], list(views), Path(base_dir))


@pytest.mark.parametrize("obj,extent", [
    ({"shape": "sphere", "radius": 0.7}, [1.4, 1.4, 1.4]),
    ({"shape": "box", "size": [1, 2, 3]}, [1, 2, 3]),
    ({"shape": "cylinder", "radius": 0.5, "height": 2}, [1, 2, 1]),
    ({"shape": "cone", "radius": 0.5, "height": 2}, [1, 2, 1]),
    ({"shape": "capsule", "radius": 0.5, "height": 3}, [1, 3, 1]),
    ({"shape": "torus", "radii": [1.0, 0.25]}, [2.5, 0.5, 2.5]),
    ({"shape": "plane", "size": [4, 6]}, [4, 0, 6]),
])
def test_shapes_are_centred_closed_and_axis_up(obj, extent):
    obj = obj | {"center": [1, 2, 3]}
    o = build(obj).objects[0]
    lo, hi = o.vertices.min(0), o.vertices.max(0)
    np.testing.assert_allclose((lo + hi) / 2, [1, 2, 3], atol=1e-9)
    np.testing.assert_allclose(hi - lo, extent, rtol=0.02, atol=1e-9)  # rtol: polygon vs circle
    mesh = trimesh.Trimesh(o.vertices, o.faces, process=False)
    if obj["shape"] != "plane":
        assert mesh.is_watertight and mesh.volume > 0  # closed, outward normals


def test_placement_order_is_scale_rotate_translate():
    o = build({"shape": "box", "size": [2, 1, 1], "scale": [1, 3, 1], "rotate": [0, 0, 90], "center": [5, 0, 0]}).objects[0]
    lo, hi = o.vertices.min(0), o.vertices.max(0)
    # scaled to 2 x 3 x 1, then turned 90 degrees about z: 3 x 2 x 1, then moved
    np.testing.assert_allclose(hi - lo, [3, 2, 1], atol=1e-9)
    np.testing.assert_allclose((lo + hi) / 2, [5, 0, 0], atol=1e-9)
    m = scene.world_from_object((0, 0, 0), (90, 90, 0), 1.0)
    # x first: y -> z; then y: z -> x
    np.testing.assert_allclose(m[:3, :3] @ [0, 1, 0], [1, 0, 0], atol=1e-12)


def test_segments_rule_keeps_the_sagitta_under_the_tolerance():
    for radius, tol in [(1.0, 1e-3), (5.0, 0.01), (0.1, 1e-4)]:
        n = tessellate.segments_for(radius, tol)
        assert radius * (1 - math.cos(math.pi / n)) <= tol
        assert radius * (1 - math.cos(math.pi / (n - 1))) > tol or n == tessellate.MIN_SEGMENTS
    assert tessellate.segments_for(1.0, 1e-12) == tessellate.MAX_SEGMENTS
    assert tessellate.segments_for(1.0, 10.0) == tessellate.MIN_SEGMENTS


def test_bigger_images_and_closer_cameras_get_finer_tessellation():
    small = Camera.look_at([0, 0, 10], [0, 0, 0], width=320, height=240, near=0.5, far=50)
    large = Camera.look_at([0, 0, 10], [0, 0, 0], width=1920, height=1080, near=0.5, far=50)
    close = Camera.look_at([0, 0, 3], [0, 0, 0], width=320, height=240, near=0.5, far=50)
    tri = {name: build({"shape": "sphere", "radius": 1.0}, [cam]).triangle_count
           for name, cam in [("small", small), ("large", large), ("close", close)]}
    assert tri["small"] < tri["large"] and tri["small"] < tri["close"]
    # the closest view of a sweep decides
    assert build({"shape": "sphere", "radius": 1.0}, [small, close]).triangle_count == tri["close"]


def test_objects_behind_every_camera_get_the_coarsest_tessellation():
    o = build({"shape": "sphere", "radius": 1.0, "center": [0, 0, 30]}).objects[0]
    assert o.segments == tessellate.MIN_SEGMENTS


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "glb"])
def test_mesh_files_load_in_any_trimesh_format(tmp_path, ext):
    box = trimesh.creation.box(extents=[1, 2, 3])
    box.export(tmp_path / f"box.{ext}")
    o = build({"mesh": f"box.{ext}", "translate": [0, 1, 0], "scale": 2.0}, base_dir=tmp_path).objects[0]
    np.testing.assert_allclose(o.vertices.max(0) - o.vertices.min(0), [2, 4, 6], atol=1e-6)
    np.testing.assert_allclose((o.vertices.max(0) + o.vertices.min(0)) / 2, [0, 1, 0], atol=1e-6)
    assert len(o.faces) == 12


def test_gltf_scenes_are_flattened_with_their_transforms(tmp_path):
    s = trimesh.Scene()
    s.add_geometry(trimesh.creation.box(extents=[1, 1, 1]), node_name="a",
                   transform=trimesh.transformations.translation_matrix([3, 0, 0]))
    s.add_geometry(trimesh.creation.box(extents=[1, 1, 1]), node_name="b",
                   transform=trimesh.transformations.translation_matrix([0, 0, -4]))
    s.export(tmp_path / "two.glb")
    o = build({"mesh": "two.glb"}, base_dir=tmp_path).objects[0]
    np.testing.assert_allclose(o.vertices.min(0), [-0.5, -0.5, -4.5], atol=1e-6)
    np.testing.assert_allclose(o.vertices.max(0), [3.5, 0.5, 0.5], atol=1e-6)
    assert len(o.faces) == 24


def test_clean_triangles_drops_and_reports():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0], [1, 1, 0], [2, 2, 0.0]])
    f = np.array([[0, 1, 2],      # fine
                  [0, 1, 3],      # NaN vertex
                  [0, 1, 9],      # index out of range
                  [0, 4, 5],      # collinear: zero area
                  [1, 1, 2],      # repeated index: zero area
                  [1, 4, 2]])     # fine
    v2, f2, msgs = clean.clean_triangles(v, f, "m")
    assert len(f2) == 2 and np.isfinite(v2).all() and f2.max() < len(v2)
    text = " | ".join(msgs)
    assert "dropped 1 of 6 faces (vertex index out of range)" in text
    assert "dropped 1 of 6 faces (non-finite vertex)" in text
    assert "dropped 2 of 6 faces (zero area)" in text


def test_non_manifold_and_empty_meshes_are_reported():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    fan = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])  # edge 0-1 shared by three faces
    _, f, msgs = clean.clean_triangles(v, fan, "fan")
    assert len(f) == 3 and any("non-manifold (1 edges" in m for m in msgs)
    _, f, msgs = clean.clean_triangles(np.zeros((0, 3)), np.zeros((0, 3), int), "nothing")
    assert len(f) == 0 and "empty mesh" in msgs[0]


def test_bad_mesh_file_renders_with_warnings(make_job, tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv inf 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 2\n")
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    job = make_job(objects=[{"mesh": "bad.obj"}, {"mesh": "empty.obj"},
                            {"shape": "sphere", "radius": 0.5}], base_dir=tmp_path)
    geometry, _ = job.scene()
    assert len(geometry.objects) == 2
    text = " | ".join(geometry.warnings)
    assert "non-finite vertex" in text and "zero area" in text and "empty" in text
    assert renderer.render_frame(job, 0).image.max() > 0


# ---------------------------------------------------------- center, translate

def _far_box(tmp_path, offset=(100.0, 200.0, -50.0)):
    """An OBJ box whose vertices are all far from the file's origin."""
    box = trimesh.creation.box(extents=[1, 2, 3])
    box.apply_translation(offset)
    box.export(tmp_path / "far.obj")
    return np.asarray(offset)


def test_center_puts_the_bounding_box_centre_there_translate_moves_the_origin(tmp_path):
    _far_box(tmp_path)
    placement = {"rotate": [10, 20, 30], "scale": [2.0, 1.0, 0.5]}
    centred = build({"mesh": "far.obj", "center": [1, 2, 3]} | placement, base_dir=tmp_path).objects[0]
    np.testing.assert_allclose((centred.vertices.min(0) + centred.vertices.max(0)) / 2, [1, 2, 3], atol=1e-9)
    moved = build({"mesh": "far.obj", "translate": [1, 2, 3]} | placement, base_dir=tmp_path).objects[0]
    m = scene.world_from_object([1, 2, 3], placement["rotate"], placement["scale"])
    file_vertices = trimesh.load(tmp_path / "far.obj", process=False).vertices
    expected = np.asarray(file_vertices) @ m[:3, :3].T + m[:3, 3]  # world = T(translate) Rz Ry Rx S object
    np.testing.assert_allclose(np.sort(moved.vertices, axis=0), np.sort(expected, axis=0), atol=1e-9)
    # same shape, same orientation: only where it goes differs
    np.testing.assert_allclose(np.ptp(moved.vertices, axis=0), np.ptp(centred.vertices, axis=0), atol=1e-9)
    assert np.linalg.norm((moved.vertices.min(0) + moved.vertices.max(0)) / 2 - [1, 2, 3]) > 100


def test_center_of_a_turned_cone_is_its_bounding_box_centre():
    """A cone's origin is the middle of its axis; turned, its bounding box is not centred there."""
    o = build({"shape": "cone", "radius": 0.5, "height": 2, "rotate": [0, 0, 45], "center": [1, 2, 3]}).objects[0]
    np.testing.assert_allclose((o.vertices.min(0) + o.vertices.max(0)) / 2, [1, 2, 3], atol=1e-9)
    t = build({"shape": "cone", "radius": 0.5, "height": 2, "rotate": [0, 0, 45], "translate": [1, 2, 3]}).objects[0]
    assert np.linalg.norm((t.vertices.min(0) + t.vertices.max(0)) / 2 - [1, 2, 3]) > 0.1


def test_center_and_translate_together_are_an_error():
    with pytest.raises(Exception, match="give center .* or translate .*not both"):
        SHAPES["sphere"].model_validate({"shape": "sphere", "center": [0, 0, 0], "translate": [1, 0, 0]})


# -------------------------------------------------------------- bad mesh files

def test_an_obj_face_with_an_index_out_of_range_is_dropped_and_counted(make_job, tmp_path):
    (tmp_path / "two.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\nf 1 2 99\n")
    job = make_job(objects=[{"mesh": "two.obj"}], base_dir=tmp_path)
    geometry, _ = job.scene()
    assert [len(o.faces) for o in geometry.objects] == [1]
    assert any("dropped 1 of 2 faces (vertex index out of range)" in w for w in geometry.warnings)
    assert renderer.render_frame(job, 0).views["primary"].alpha.sum() > 10


def test_a_mesh_file_name_too_long_is_an_error_naming_the_key(make_job, tmp_path):
    name = "a" * 300 + ".obj"
    with pytest.raises(ConfigError) as exc:
        make_job(objects=[{"mesh": name}], base_dir=tmp_path)
    assert "scene.objects[0].mesh: cannot read" in str(exc.value) and "File name too long" in str(exc.value)
    with pytest.raises(meshfile.SceneError, match=r"scene.objects\[0\].mesh: cannot read .*File name too long"):
        build({"mesh": name}, base_dir=tmp_path)


# ------------------------------------------------------------------ odd sizes

@pytest.mark.parametrize("obj,views,kept", [
    # the chord rule divided by acos(1) = 0; float64 cannot tell the tube's points apart at 1e16: dropped
    ({"shape": "torus", "radii": [1e16, 0.25]}, (VIEW,), False),
    ({"shape": "torus", "radii": [1e300, 1e-300]}, (VIEW,), False),
    ({"shape": "sphere", "radius": 1e300}, (), True),  # () : the coarsest tessellation, to stay fast
    ({"shape": "sphere", "radius": 1e-300}, (VIEW,), True),  # its area underflowed to 0: "degenerate"
])
def test_huge_and_tiny_sizes_build_without_exceptions_or_numpy_warnings(obj, views, kept):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy RuntimeWarning would be an exception here
        geometry = build(obj, views, validated=False)  # the config refuses these sizes; the scene code copes anyway
    assert (geometry.triangle_count > 0) == kept
    assert all(np.isfinite(o.vertices).all() for o in geometry.objects)
    for o in geometry.objects:
        assert o.segments is None or tessellate.MIN_SEGMENTS <= o.segments <= tessellate.MAX_SEGMENTS


def test_an_eye_at_1e308_does_not_overflow_the_tessellation_rule():
    far_eye = np.eye(4)
    far_eye[2, 3] = -1e308  # eye at z = 1e308 looking down -z
    cam = Camera(far_eye, VIEW.frustum, 64, 48)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = scene.max_pixels_per_unit(np.array([0.0, 0.0, -1e308]), 1.0, [cam])
        o = build({"shape": "sphere", "radius": 1.0, "center": [0, 0, -1e308]}, [cam], validated=False).objects[0]
    assert m == math.inf or m >= 0
    assert tessellate.MIN_SEGMENTS <= o.segments <= tessellate.MAX_SEGMENTS


@pytest.mark.parametrize("asked", [9, 10, 11, 12, 13])
def test_a_capsule_rounds_its_segments_up_to_whole_quarter_caps(asked):
    """Each cap is a quarter circle: n is rounded up to a multiple of 4, never
    down to fewer chords than the tolerance asked for (9 once became 10: two
    chords a quarter where 9 / 4 were needed)."""
    mesh, n = SHAPES["capsule"].tessellate({"radius": 0.5, "height": 2.0}, 1e-3, segments=asked)
    assert n % 4 == 0 and asked <= n < asked + 4
    assert len(mesh.vertices) > 0
