"""The choices of backend and file format, each measured so its default is
read off a chart: the tracer backends, the PNG zlib level, the EXR formats,
x264's presets, and the tracer's throughput (see ``bench.py``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from benchmarks.harness import bench_job, best_time, Point, sphere_camera, trace_camera, w_camera, w_scene

from projrender.geometry import scene
from projrender.output import images
from projrender.output.formats import mp4 as mp4_format
from projrender.pipeline import renderer, write as frame_write
from projrender.tracing import make_tracer
def tracers(quick: bool) -> list[Point]:
    """The backends on the W scene (see the module docstring): s per Mray against max relative t error."""
    w, h = (640, 360) if quick else (1920, 1080)
    cam = w_camera(w, h)
    meshes = w_scene()
    truth_rows = (h // 2 - h // 16, h // 2 + h // 16)  # the reference is slow: a strip across the sphere
    built = {b: make_tracer(b, meshes) for b in ("reference", "packets", "embree")}  # the truth first
    origin = built["packets"].origin
    assert all(np.array_equal(t.origin, origin) for t in built.values())
    points, truth = [], None
    strip = slice(truth_rows[0] * w, truth_rows[1] * w)
    for backend, tracer in built.items():
        rows = truth_rows if backend == "reference" else None
        trace_camera(tracer, cam, (0, 1))  # compile and commit outside the clock
        seconds, traced = best_time(lambda: trace_camera(tracer, cam, rows), 1 if backend == "reference" else 5)
        n = (rows[1] - rows[0]) * w if rows else w * h
        t, geom, prim = traced if rows else (a[strip] for a in traced)
        if truth is None:
            truth = t, geom, prim
        same = (geom == truth[1]) & (prim == truth[2]) & (geom >= 0)
        error = float(np.max(np.abs(t[same] - truth[0][same]) / truth[0][same])) if same.any() else 0.0
        points.append(Point("tracer", backend, seconds / n * 1e6, error, "s per million rays",
                            "max relative t error (before refinement)", default=backend == "packets",
                            extra={"mrays_per_s": n / seconds / 1e6, "threads": tracer.threads, "rays": n,
                                   "triangles": sum(len(f) for _, f in meshes),
                                   "other_triangle": float(((geom != truth[1]) | (prim != truth[2])).mean())}))
        tracer.close()
    return points


# ------------------------------------------------------------------ png


#: zlib levels the png category measures (PNG allows 0-9).
PNG_LEVELS = tuple(range(10))


def png_levels(quick: bool, out: Path) -> list[Point]:
    """Encode + atomic write of a rendered frame at every zlib level: the
    file size (KiB) against the time, best of a few."""
    w, h = (640, 360) if quick else (1920, 1080)
    job = bench_job(w, h, out)
    pixels = images.encode_srgb(renderer.render_frame(job, 0).image)
    path = Path(out) / "level.png"
    points = []
    for level in PNG_LEVELS:
        t, _ = best_time(lambda: images.write_png(path, pixels, level=level), 3 if quick else 5)
        points.append(Point("png", f"level {level}", t, path.stat().st_size / 1024, "s per frame (encode + write)",
                            "KiB per frame", default=level == images.PNG_COMPRESSION, extra={"resolution": [w, h]}))
    return points


# ------------------------------------------------------------------ exr


def exr_formats(quick: bool, out: Path) -> list[Point]:
    """The AOV EXR of a rendered frame (colour, coverage, depth) in float and
    half colour, with each lossless compression: the file size (KiB)
    against the time of the atomic write, best of a few."""
    from projrender.schema.output import OutputConfig

    w, h = (640, 360) if quick else (960, 540)
    job = bench_job(w, h, out, output={"aovs": ["depth"]})
    view = renderer.render_frame(job, 0).views["primary"]
    path = Path(out) / "aov.exr"
    default = OutputConfig().exr
    points = []
    for fmt in ("float", "half"):
        channels, half = frame_write.aov_channels(view, fmt == "half")
        for compression in images.EXR_COMPRESSIONS:
            t, _ = best_time(lambda: images.write_exr(path, channels, half=half, compression=compression),
                             3 if quick else 5)
            points.append(Point("exr", f"{fmt} {compression}", t, path.stat().st_size / 1024,
                                "s per file (write)", "KiB per file",
                                default=fmt == default and compression == "zip",
                                extra={"resolution": [w, h], "channels": list(channels)}))
    return points


# ------------------------------------------------------------------ mp4


def mp4_presets(quick: bool, out: Path) -> list[Point]:
    """x264's presets (at CRF output.formats.mp4.CRF) on the frames of a short sweep (O
    from 0 to 1): the file size (KiB) against the encode's wall time, best of
    a few; the RMS error of the decoded frames against the frames (8-bit
    levels, in the label) and the encoder's CPU time in ``extra``."""
    import resource

    import imageio_ffmpeg

    w, h, n = (320, 180, 12) if quick else (960, 540, 48)
    job = bench_job(w, h, out, sweep={"frames": n, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}})
    frames = [images.encode_srgb8(renderer.render_frame(job, k).image)[..., :3] for k in range(n)]
    path = Path(out) / "sweep.mp4"
    points = []
    for preset in mp4_format.PRESETS:
        def encode():
            used = resource.getrusage(resource.RUSAGE_CHILDREN)
            mp4_format.encode(path, frames, 24, preset)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return after.ru_utime + after.ru_stime - used.ru_utime - used.ru_stime
        t, cpu = best_time(encode, 1 if quick else 2)
        reader = imageio_ffmpeg.read_frames(str(path))
        size = next(reader)["size"]
        squares, count = 0, 0  # frame by frame, in integers: the whole sweep in float64 would be gigabytes
        fh, fw = frames[0].shape[:2]  # the panels and, under them, the label strip
        for frame, data in zip(frames, reader):
            decoded = np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[:fh, :fw]
            squares += int(((decoded.astype(np.int32) - frame) ** 2).sum())
            count += 1
        if count != n:
            raise RuntimeError(f"the {preset} MP4 decodes to {count} frames, not {n}")
        rms = math.sqrt(squares / (n * fh * fw * 3))
        points.append(Point("mp4", f"{preset} (RMS {rms:.2f})", t, path.stat().st_size / 1024,
                            "s per animation (encode)", "KiB per animation", default=preset == mp4_format.PRESET,
                            extra={"preset": preset, "rms_8bit": rms, "cpu_s": cpu, "frames": n,
                                   "resolution": [w, h], "crf": mp4_format.CRF}))
    return points


# ------------------------------------------------------------------ throughput


def throughput(quick: bool) -> dict:
    """Mrays/s of projrender's default tracer (packets, threaded) and of one
    raw embreex call (one thread) on the same rays and scene."""
    from embreex import mesh_construction, rtcore_scene

    cam = sphere_camera(640, 480) if quick else sphere_camera(1920, 1080)
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=128)
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    tracer = make_tracer("packets", [(v, f)])
    o, d = cam.pixel_rays(tracer.origin)
    tracer.intersect(o[:10], d[:10], 1.0)
    t_ours, _ = best_time(lambda: tracer.intersect(o, d, 1.0), 3)
    raw = rtcore_scene.EmbreeScene(robust=True)
    mesh_construction.TriangleMesh(raw, (v - tracer.origin).astype(np.float32), f.astype(np.int32))
    raw.run(o[:10], d[:10], dists=1.0, output=1)
    t_raw, _ = best_time(lambda: raw.run(o, d, dists=1.0, output=1), 3)
    n = len(o)
    return {"rays": n, "threads": tracer.threads, "projrender_mrays_per_s": n / t_ours / 1e6,
            "raw_embreex_one_call_mrays_per_s": n / t_raw / 1e6, "ratio": t_raw / t_ours}
