"""The packets backend: Embree's 16-ray packets through the library embreex ships.

The promise: for every pixel the same triangle as embreex's one-ray API
(both robust), t within one float32 ulp (in practice bit-identical), and so
the same frames; the library is found, checked, and its absence costs a
warning, not a render.
"""

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from benchmarks import harness
from conftest import edge_and_vertex_rays, scene_dict
from projrender.maths.camera import Camera, stratified_offsets
from projrender.pipeline import jobs, renderer
from projrender.schema.yamlfile import read_yaml
from projrender.tracing import make_tracer, packets, TracerFallback
from projrender.tracing.embree import EmbreeTracer
from projrender.tracing.packets import PacketsUnavailable, PacketTracer
from projrender.views.view import row_bands

GOLDEN = Path(__file__).parent / "golden" / "configs"
#: The issue's bound on t between the backends, before the float64 refinement.
T_ULPS = 1
#: The fused float64 refinement against numpy's: a few float64 ulps (2.2e-16 each).
REFINE_RTOL = 1e-14


def both(meshes, threads=1, origin=None):
    """A packet tracer and an embreex tracer over the same meshes, in the same frame."""
    p = PacketTracer(meshes, threads=threads, origin=origin)
    return p, EmbreeTracer(meshes, threads=threads, origin=p.origin)


def trace_image(tracer, camera, offsets=None, t_max=1.0):
    """(Hits fields, directions) of every pixel, band by band as render_view traces them."""
    parts = tracer.map(lambda rows: tracer.trace_pixels(camera, rows, offsets, t_max), row_bands(camera))
    fields = {f: np.concatenate([getattr(h, f) for h, _ in parts]) for f in ("t", "geom_id", "prim_id", "normal")}
    return fields, np.concatenate([d for _, d in parts])


def assert_same_hits(a, b, where=""):
    """The same triangle for every ray, t within T_ULPS float32 ulps, the same normal."""
    np.testing.assert_array_equal(a["geom_id"], b["geom_id"], err_msg=where)
    np.testing.assert_array_equal(a["prim_id"], b["prim_id"], err_msg=where)
    hit = a["geom_id"] >= 0
    ulp = np.spacing(np.abs(b["t"][hit]))
    assert np.all(np.abs(a["t"][hit] - b["t"][hit]) <= T_ULPS * ulp), where
    assert np.all(np.isinf(a["t"][~hit])) and np.all(np.isinf(b["t"][~hit])), where
    np.testing.assert_array_equal(a["normal"], b["normal"], err_msg=where)


# ---------------------------------------------------------------- the library


def test_the_wheel_ships_an_embree_4_library_that_loads_and_is_checked():
    assert packets.library_candidates(), "embreex's Embree library was not found"
    lib = packets.library()
    assert lib.version // 10000 == packets.EMBREE_MAJOR
    assert "embree4" in lib.path.name


#: RTC_DEVICE_PROPERTY_NATIVE_RAY{4,8,16}_SUPPORTED, written out from Embree 4's rtcore_device.h.
NATIVE_PROPERTY = {4: 32, 8: 33, 16: 34}


def test_the_packet_width_is_the_widest_the_cpu_traces_natively(monkeypatch):
    lib = packets.library()
    native = [w for w, prop in NATIVE_PROPERTY.items() if lib.GetDeviceProperty(lib.device, prop)]
    assert native, "Embree reports no native packet width"
    monkeypatch.delenv(packets.WIDTH_ENV, raising=False)
    assert lib.width == max(native)
    assert PacketTracer(harness.w_scene(1)).width == max(native)
    cpuinfo = Path("/proc/cpuinfo")  # what the CPU has decides it, never what one machine had (Linux: flags)
    if cpuinfo.is_file():
        flags = set(next(line for line in cpuinfo.read_text().splitlines() if line.startswith("flags")).split())
        assert (16 not in native or "avx512f" in flags) and (8 not in native or "avx" in flags)
        assert "avx2" not in flags or 8 in native
    monkeypatch.setenv(packets.WIDTH_ENV, "4")
    assert PacketTracer(harness.w_scene(1)).width == 4
    monkeypatch.setenv(packets.WIDTH_ENV, "32")
    with pytest.raises(PacketsUnavailable, match="not one of 4, 8, 16"):
        _ = lib.width


@pytest.mark.parametrize("width", packets.WIDTHS)
def test_every_packet_width_traces_the_same_hits_bit_for_bit(width):
    """Forced to each width (its own tiles), the same rays give the same hits as the 16-wide packets and the
    one-ray API, partial tiles and jitter included."""
    meshes = harness.w_scene(3)
    wide = PacketTracer(meshes, width=16)
    forced = PacketTracer(meshes, width=width, origin=wide.origin)
    one = EmbreeTracer(meshes, origin=wide.origin)
    cam = Camera.look_at([0.3, 0.7, 3.5], [0, 0, 0], width=37, height=23, near=0.5, far=12.0, O=0.3)
    for offsets in (None, stratified_offsets(1, 3, 7, 37, 23)):
        a, da = trace_image(forced, cam, offsets)
        b, db = trace_image(wide, cam, offsets)
        for field in a:
            np.testing.assert_array_equal(a[field], b[field], err_msg=f"{field} at width {width}")
        np.testing.assert_array_equal(da, db)
        assert_same_hits(a, trace_image(one, cam, offsets)[0], f"width {width}")
        o, d = cam.pixel_rays(wide.origin, offsets)
        c = forced.cast(o, d)
        for field in a:
            np.testing.assert_array_equal(getattr(c, field), b[field], err_msg=f"cast {field} at width {width}")
    assert (a["geom_id"] >= 0).any() and (a["geom_id"] < 0).any()
    # rays through every vertex and edge: the lanes that may tie are traced again one by one
    v, f, start, targets = edge_and_vertex_rays()
    tied = PacketTracer([(v, f)], width=width)
    one = EmbreeTracer([(v, f)], origin=tied.origin)
    o, d = (start - tied.origin).astype(np.float32), ((targets - start) * 2.0).astype(np.float32)
    a, b = tied.intersect(o, d), one.intersect(o, d)
    assert a.mask.all()
    assert_same_hits(vars(a), vars(b), f"edges and vertices at width {width}")


def test_a_library_that_is_not_embree_is_refused_with_the_reason(monkeypatch):
    libs = packets.library_candidates()[0].parent
    other = sorted(libs.glob("libtbb*"))  # a real shared library without Embree's API
    assert other
    with pytest.raises(PacketsUnavailable, match="has no rtcNewDevice: not an Embree 4 library"):
        packets.Library(other[0])
    with pytest.raises(PacketsUnavailable, match="cannot load"):
        packets.Library(Path(__file__))
    monkeypatch.setattr(packets, "EMBREE_MAJOR", packets.EMBREE_MAJOR + 1)  # as if a future major were loaded
    with pytest.raises(PacketsUnavailable, match="the packet layout written here is Embree"):
        packets.Library(packets.library_candidates()[0])


def test_without_the_library_the_packets_backend_falls_back_to_embree_with_one_warning(monkeypatch, tmp_path):
    monkeypatch.setenv(packets.LIBRARY_ENV, str(tmp_path / "missing.so"))
    packets.library.cache_clear()
    try:
        with pytest.warns(TracerFallback, match="packets tracing unavailable .*missing.so.*embree backend"):
            tracer = make_tracer("packets", harness.w_scene(1), threads=1)
        assert isinstance(tracer, EmbreeTracer)
    finally:
        monkeypatch.delenv(packets.LIBRARY_ENV)
        packets.library.cache_clear()
    assert isinstance(make_tracer("packets", harness.w_scene(1), threads=1), PacketTracer)


def test_the_cli_falls_back_with_a_one_line_warning_and_renders(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump(scene_dict([{"shape": "sphere", "radius": 1.0}],
                                             {"eye": [0, 0, 4], "target": [0, 0, 0], "fov_y": 40, "near": 0.5,
                                              "far": 10}, width=32, height=24)))
    env = dict(os.environ, **{packets.LIBRARY_ENV: str(tmp_path / "missing.so")})
    run = subprocess.run([sys.executable, "-m", "projrender", "render", str(cfg), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stderr.splitlines() if "packets tracing unavailable" in line]
    assert len(lines) == 1 and lines[0].startswith("warning: TracerFallback:"), run.stderr
    assert "Traceback" not in run.stderr
    assert list((tmp_path / "o").rglob("*.png"))


def test_a_packet_tracer_is_not_pickled():
    tracer = PacketTracer(harness.w_scene(1), threads=1)
    with pytest.raises(TypeError, match="build one per process"):
        pickle.dumps(tracer)
    tracer.close()


# ---------------------------------------------------------- identical results


@pytest.mark.parametrize("config", sorted(GOLDEN.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_golden_config_hits_the_same_triangles_and_renders_the_same_frame(tmp_path, config):
    raw = read_yaml(config)
    frames = {}
    for backend in ("packets", "embree"):
        data = yaml.safe_load(yaml.safe_dump(raw))
        data.setdefault("trace", {})["backend"] = backend
        job = jobs.job_from_dict(data, tmp_path / backend, base_dir=config.parent)
        frames[backend] = (job, renderer.render_frame(job, 0))
    (job_p, frame_p), (job_e, frame_e) = frames["packets"], frames["embree"]
    assert isinstance(job_p.scene()[1], PacketTracer) and isinstance(job_e.scene()[1], EmbreeTracer)
    for name, cam in frame_p.cameras.items():  # every camera, whether or not it is drawn as a panel
        a, da = trace_image(job_p.scene()[1], cam, t_max=np.inf if cam.frustum.infinite else 1.0)
        b, db = trace_image(job_e.scene()[1], cam, t_max=np.inf if cam.frustum.infinite else 1.0)
        assert_same_hits(a, b, f"{config.stem}/{name}")
        np.testing.assert_array_equal(da, db)
    np.testing.assert_array_equal(frame_p.image, frame_e.image)  # bit-identical frames
    for name, view in frame_p.views.items():
        for aov in ("rgb", "alpha", "depth", "normal", "object_id"):
            x, y = getattr(view, aov), getattr(frame_e.views[name], aov)
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y, err_msg=f"{config.stem}/{name}/{aov}")


@pytest.mark.parametrize("width,height", [(37, 23), (4, 4), (1, 9), (130, 1)])
def test_partial_tiles_jitter_and_an_infinite_far_plane_trace_as_the_one_ray_api(width, height):
    p, e = both(harness.w_scene(3))
    for far in (12.0, np.inf):
        cam = Camera.look_at([0.3, 0.7, 3.5], [0, 0, 0], width=width, height=height, near=0.5, far=far, O=0.3)
        t_max = np.inf if far == np.inf else 1.0
        for offsets in (None, stratified_offsets(1, 3, 7, width, height)):
            a, da = trace_image(p, cam, offsets, t_max)
            b, db = trace_image(e, cam, offsets, t_max)
            assert_same_hits(a, b, f"{width}x{height} far={far}")
            np.testing.assert_array_equal(da, db)
            o, d = cam.pixel_rays(p.origin, offsets)
            np.testing.assert_array_equal(da, d)  # the lanes build Camera.pixel_rays's rays, bit for bit
            c = p.cast(o, d, t_max)  # and the prebuilt-ray kernel agrees with the tiled one
            assert_same_hits({f: getattr(c, f) for f in a}, a)
    assert (a["geom_id"] >= 0).any() or width * height < 10


def test_rays_through_every_vertex_and_edge_hit_the_same_triangle_as_the_one_ray_api():
    """Ties at shared edges are where traversal order could pick another triangle."""
    v, f, start, targets = edge_and_vertex_rays()
    p, e = both([(v, f)])
    o = (start - p.origin).astype(np.float32)
    d = ((targets - start) * 2.0).astype(np.float32)
    a, b = p.intersect(o, d), e.intersect(o, d)
    assert a.mask.all()
    assert_same_hits(vars(a), vars(b))


@pytest.mark.parametrize("offset", [0.0, 1e4, 1e6])
def test_far_from_the_origin_both_backends_agree_on_every_pixel(offset):
    shift = np.array([offset, -0.5 * offset, 0.7 * offset])
    meshes = [(v + shift, f) for v, f in harness.w_scene(4)]
    cam = Camera.look_at(shift + [0.6, 0.8, 4], shift, width=96, height=72, near=0.5, far=30)
    p, e = both(meshes, origin=shift)
    assert_same_hits(trace_image(p, cam)[0], trace_image(e, cam)[0], f"offset {offset}")


def test_the_frame_does_not_depend_on_the_thread_count(tmp_path):
    raw = scene_dict([{"shape": "sphere", "radius": 1.0}, {"shape": "box", "size": 0.8, "center": [1.2, 0, -1]}],
                     {"eye": [0.5, 0.6, 4], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 10},
                     width=301, height=250)  # several bands, tiles cut at the right and bottom edges
    raw["image"]["samples"] = 2
    images = []
    for threads in (1, 2, 3):
        job = jobs.job_from_dict(raw, tmp_path / str(threads), threads=threads)
        frame = renderer.render_frame(job, 0)
        assert isinstance(job.scene()[1], PacketTracer) and job.scene()[1].threads == threads
        images.append(frame.image)
    for image in images[1:]:
        np.testing.assert_array_equal(image, images[0])


@pytest.mark.parametrize("jitter", [False, True])
def test_the_fused_refinement_equals_refining_the_cameras_float64_rays(jitter):
    from projrender.tracing.base import refine_pixels

    p = PacketTracer(harness.w_scene(3), threads=1)
    cam = Camera.look_at([0.3, 0.7, 3.5], [0, 0, 0], width=67, height=45, near=0.5, far=12, O=0.4)
    offsets = stratified_offsets(2, 4, 3, cam.width, cam.height) if jitter else None
    rows = (5, 40)
    hits, _ = p.trace_pixels(cam, rows, offsets)
    idx = np.flatnonzero(hits.mask)
    assert len(idx) > 500
    o64, d64 = cam.pixel_rays(p.origin, offsets, rows, np.float64, index=idx)
    # the same to float64 rounding: numpy's einsum sums the dot products in another order
    np.testing.assert_allclose(refine_pixels(p, cam, rows, offsets, hits, idx), p.refine(o64, d64, hits, idx),
                               rtol=REFINE_RTOL, atol=0)
