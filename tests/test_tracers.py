"""The Tracer protocol's backends: the float64 reference is exact, and Embree agrees with it."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from projrender.geometry import scene
from projrender.maths.camera import Camera
from projrender.pipeline import jobs, renderer
from projrender.schema.yamlfile import read_yaml
from projrender.tracing import BACKENDS, base, make_tracer
from projrender.tracing.embree import EmbreeTracer
from projrender.tracing.reference import ReferenceTracer

GOLDEN = Path(__file__).parent / "golden" / "configs"
#: Share of pixels whose coverage (hit or miss) may differ between the
#: backends: float32 Embree and float64 reference disagree only on rays
#: that graze a silhouette within float32's resolution.
COVERAGE_AGREEMENT = 0.999
#: Refined depth agrees to this (relative): both refine against the same plane.
DEPTH_RTOL = 1e-6


def sphere_mesh(segments=32):
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=segments)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def test_the_reference_hits_points_inside_triangles_at_their_exact_distance():
    v, f = sphere_mesh()
    rng = np.random.default_rng(1)
    k = rng.integers(0, len(f), 500)
    w = rng.dirichlet([2, 2, 2], 500)  # well inside each triangle
    targets = np.einsum("ij,ijk->ik", w, v[f[k]])
    starts = targets * 4.0  # outside the sphere, looking at its front
    tracer = ReferenceTracer([(v, f)], origin=np.zeros(3))
    hits = tracer.cast(starts, targets - starts, 2.0)
    assert hits.mask.all() and np.array_equal(hits.prim_id, k)
    np.testing.assert_allclose(hits.t, 1.0, rtol=0, atol=1e-14)  # the target is at t = 1 exactly


def test_rays_through_every_vertex_and_edge_of_a_closed_mesh_hit_it_in_the_reference():
    v, f = sphere_mesh(24)
    edges = np.unique(np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    targets = np.vstack([v, 0.5 * (v[edges[:, 0]] + v[edges[:, 1]])])
    start = targets * 3.0 + np.random.default_rng(4).normal(0, 0.2, targets.shape)
    hits = ReferenceTracer([(v, f)]).cast(start - scene_centre(v), (targets - start) * 2.0, 1.0)
    assert hits.mask.all(), f"{(~hits.mask).sum()} rays leaked"


def scene_centre(v):
    return 0.5 * (v.min(0) + v.max(0))


def test_both_backends_report_the_same_triangles_and_normals_on_random_rays():
    v, f = sphere_mesh(48)
    rng = np.random.default_rng(7)
    o = rng.normal(0, 1, (4000, 3))
    o = 3.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.normal(0, 0.6, (4000, 3)) - o  # roughly at the sphere, some missing it
    embree = EmbreeTracer([(v, f)], threads=1)
    reference = ReferenceTracer([(v, f)])
    a = embree.cast((o - embree.origin).astype(np.float32), d.astype(np.float32), 1.0)
    b = reference.cast(o - reference.origin, d, 1.0)
    same = (a.geom_id == b.geom_id) & (a.prim_id == b.prim_id)
    assert same.mean() > 0.999 and b.mask.sum() > 1000
    both = a.mask & b.mask & same
    np.testing.assert_allclose(a.normal[both], b.normal[both], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(a.t[both], b.t[both], rtol=1e-5)


def test_the_factory_knows_every_backend_and_names_the_choices():
    v, f = sphere_mesh(8)
    for backend in BACKENDS:
        tracer = make_tracer(backend, [(v, f)], threads=1)
        assert not tracer.empty and tracer.threads == 1
        tracer.close()
    with pytest.raises(ValueError, match="embree, reference"):
        make_tracer("optix", [(v, f)])


@pytest.mark.parametrize("config", sorted(GOLDEN.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_golden_config_renders_alike_with_both_backends(tmp_path, config):
    raw = read_yaml(config)
    views = {}
    for backend in BACKENDS:
        data = yaml.safe_load(yaml.safe_dump(raw))
        data.setdefault("trace", {})["backend"] = backend
        data.setdefault("output", {})["aovs"] = ["depth"]
        job = jobs.job_from_dict(data, tmp_path / backend, base_dir=config.parent)
        frame = renderer.render_frame(job, 0)
        views[backend] = frame.views
    for name, a in views["embree"].items():
        b = views["reference"][name]
        agree = ((a.alpha > 0) == (b.alpha > 0)).mean()
        assert agree >= COVERAGE_AGREEMENT, f"{config.stem}/{name}: coverage agrees on {agree:.4%} of pixels"
        m = np.isfinite(a.depth) & np.isfinite(b.depth) & (a.alpha == 1) & (b.alpha == 1)
        np.testing.assert_allclose(a.depth[m], b.depth[m], rtol=DEPTH_RTOL, err_msg=f"{config.stem}/{name}")


# ---------------------------------------------------------------- what every backend shares (tracing.base)



def test_the_scene_origin_is_the_centre_of_the_bounding_box_of_every_vertex():
    a = ([[0, 0, 0], [2, 4, 6]], [[0, 1, 1]])  # integer vertices: float64 maths
    b = (np.array([[-1.0, 10.0, 3.0]], np.float32), [[0, 0, 0]])
    assert base.scene_origin([a, b]).tolist() == [0.5, 5.0, 3.0]
    assert base.scene_origin([]).tolist() == [0.0, 0.0, 0.0]
    assert base.scene_origin([(np.zeros((0, 3)), np.zeros((0, 3), int))]).tolist() == [0.0, 0.0, 0.0]
    with np.errstate(all="raise"):  # vertices beyond float range give an inf origin, quietly
        assert np.isinf(base.scene_origin([(np.array([[1e308, 0, 0], [1.7e308, 0, 0]]), [[0, 1, 1]])])[0])


@pytest.mark.parametrize("backend", ["packets", "embree", "reference"])
def test_every_backend_reports_misses_alike_and_closes_twice(backend):
    v, f = sphere_mesh(16)
    tracer = make_tracer(backend, [(v, f)], threads=2)
    origins = np.tile(np.float32([5.0, 5.0, 5.0]), (3, 1))  # looking away from the sphere
    hits = tracer.intersect(origins, np.tile(np.float32([1.0, 0.0, 0.0]), (3, 1)), 1.0)
    assert hits.t.dtype == (np.float64 if backend == "reference" else np.float32)  # the reference is float64
    assert np.isposinf(hits.t).all()
    assert hits.geom_id.dtype == hits.prim_id.dtype == np.int32
    assert (hits.geom_id == base.MISS).all() and (hits.prim_id == base.MISS).all()
    assert hits.normal.dtype == np.float32 and hits.normal.shape == (3, 3) and not hits.normal.any()
    tracer.close()
    tracer.close()


def test_an_empty_scenes_misses_have_the_hit_types():
    hits = base.RebasedTracer.misses(4)
    assert hits.t.dtype == np.float32 and np.isposinf(hits.t).all()
    assert hits.geom_id.dtype == hits.prim_id.dtype == np.int32 and (hits.geom_id == base.MISS).all()
    assert (hits.prim_id == base.MISS).all()
    assert hits.normal.dtype == np.float32 and hits.normal.shape == (4, 3) and not hits.normal.any()


def wall_at_x1(backend: str, threads: int = 1):
    """A tracer of one large triangle in the plane x = 1, in the world frame (origin 0)."""
    v = np.array([[1.0, -1e3, -1e3], [1.0, 1e3, -1e3], [1.0, 0.0, 1e3]])
    return make_tracer(backend, [(v, np.array([[0, 1, 2]]))], threads=threads, origin=np.zeros(3))


@pytest.mark.parametrize("backend", ["packets", "embree", "reference"])
def test_more_rays_than_a_chunk_keep_their_order_and_their_t_max(backend):
    """A wall at x = 1, rays from x = 0 with directions of length 2: the
    hit is at t = 0.5; with t_max = 0.4 every ray misses, in every chunk."""
    tracer = wall_at_x1(backend, threads=2)
    n = base.CHUNK_RAYS + 7
    y = np.linspace(-0.5, 0.5, n, dtype=np.float32)
    origins = np.column_stack([np.zeros(n, np.float32), y, np.zeros(n, np.float32)])
    directions = np.tile(np.float32([2.0, 0.0, 0.0]), (n, 1))
    directions[-1] = (-2.0, 0.0, 0.0)  # the last ray, in the last chunk, looks away
    hits = tracer.intersect(origins, directions, 1.0)
    assert len(hits.t) == n and hits.mask[:-1].all() and not hits.mask[-1]
    np.testing.assert_allclose(hits.t[:-1], 0.5, rtol=1e-6)
    assert not tracer.intersect(origins, directions, 0.4).mask.any()
    tracer.close()


def test_refinement_of_float32_rays_is_float64_maths_on_their_values():
    tracer = wall_at_x1("reference")
    o32 = np.array([[0.1, 0.2, 0.3], [0.3, 0.1, 0.2]], np.float32)
    d32 = np.array([[0.7, 0.1, 0.0], [0.3, 0.0, 0.1]], np.float32)
    hits = tracer.intersect(o32, d32, 10.0)
    got = tracer.refine(o32, d32, hits, [0, 1])
    # t = (1 - o_x) / d_x, of the float32 values, in float64
    expected = [(1.0 - float(o32[i, 0])) / float(d32[i, 0]) for i in range(2)]
    assert got.dtype == np.float64 and got.tolist() == expected


def test_a_band_of_rows_traces_the_rays_of_those_rows_only():
    cam = Camera.look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), width=16, height=8, fov_y=40.0, near=0.5, far=20.0)
    v, f = sphere_mesh(16)
    tracer = make_tracer("reference", [(v, f)], threads=1)
    hits, directions = tracer.trace_pixels(cam, (2, 5), None, 1.0)
    _, all_directions = cam.pixel_rays(tracer.origin)
    assert len(directions) == 3 * 16 and len(hits.t) == 3 * 16
    np.testing.assert_array_equal(directions, all_directions[2 * 16:5 * 16])


def test_the_triangle_planes_are_the_unnormalised_normals_and_their_offsets():
    v = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 3.0, 1.0], [0.0, 0.0, 0.0]])
    planes = base.triangle_planes([(v, np.array([[0, 1, 2], [0, 3, 1]]))])
    # (v1 - v0) x (v2 - v0) = (2, 0, 0) x (0, 3, 0) = (0, 0, 6), n . v0 = 6; then (0, 0, -1) x (2, 0, 0)
    assert planes.tolist() == [[0.0, 0.0, 6.0, 6.0], [0.0, -2.0, 0.0, 0.0]]
    assert base.triangle_planes([]).shape == (0, 4)
    with np.errstate(all="raise"):  # vertices near the float range overflow quietly
        assert not np.isfinite(base.triangle_planes([(v * 1e300, np.array([[0, 1, 2]]))])).all()
        # rebased 2.7e308 away: inf vertices (overflow), and their edges inf - inf (invalid), quietly
        far = np.array([[1.7e308, 0.0, 0.0], [1.7e308, 1.0, 0.0], [1.7e308, 0.0, 1.0]])
        tracer = make_tracer("packets", [(far, np.array([[0, 1, 2]]))], threads=1, origin=(-1e308, 0.0, 0.0))
        assert np.isinf(tracer.local_meshes[0][0][:, 0]).all() and np.isnan(tracer.plane_table()[0]).any()
        tracer.close()


def test_a_scene_without_triangles_is_empty_for_every_backend():
    for backend in BACKENDS:
        tracer = make_tracer(backend, [], threads=1)
        assert tracer.empty
        tracer.close()


def test_tracing_uses_every_core_unless_told(monkeypatch):
    monkeypatch.delenv("PROJRENDER_THREADS", raising=False)
    monkeypatch.setattr(base.os, "cpu_count", lambda: 1)
    assert base.default_threads() == 1
    monkeypatch.setattr(base.os, "cpu_count", lambda: None)  # unknown: one
    assert base.default_threads() == 1
    monkeypatch.setattr(base.os, "cpu_count", lambda: 6)
    assert base.default_threads() == 6
    monkeypatch.setenv("PROJRENDER_THREADS", "3")
    assert base.default_threads() == 3


def test_rays_reach_t_1_unless_told():
    """The wall at x = 1 is at t = 1 / 0.6 along directions of length 0.6: beyond the default t_max of 1."""
    tracer = wall_at_x1("reference")
    o, d = np.zeros((2, 3), np.float32), np.tile(np.float32([0.6, 0.0, 0.0]), (2, 1))
    assert not tracer.intersect(o, d).mask.any() and tracer.intersect(o, d, 2.0).mask.all()
    # the wall at depth 1, past the far plane at 0.9 (t = 0.9 / 0.8 there): a pixel's ray ends at far
    cam = Camera.look_at((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), width=4, height=2, fov_y=10.0, near=0.1, far=0.9)
    assert not tracer.trace_pixels(cam, (0, 2), None)[0].mask.any()
    assert tracer.trace_pixels(cam, (0, 2), None, 1.2)[0].mask.all()


def test_the_scene_origin_of_float32_vertices_is_their_float64_midpoint():
    v32 = np.array([[0.1, 0.7, -0.3], [0.3, 0.9, 0.2]], np.float32)
    assert base.scene_origin([(v32, [[0, 1, 1]])]).tolist() == [
        0.5 * (float(v32[0, i]) + float(v32[1, i])) for i in range(3)]
