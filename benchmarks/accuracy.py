"""Accuracy against cost: tessellation, samples per pixel, hit precision,
line antialiasing and how the trace cost grows (see ``bench.py``)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import (Point, bench_job, best_time, silhouette_error_px, sphere_camera, sphere_depth_error,
                                sphere_tracer)

from projrender.drawing import raster, target as target_mod
from projrender.geometry import scene
from projrender.maths import spaces
from projrender.maths.camera import Camera
from projrender.schema.scene import DEFAULT_AMBIENT
from projrender.tracing import make_tracer
from projrender.tracing.base import CHUNK_RAYS
from projrender.tracing.embree import EmbreeTracer
from projrender.tracing.reference import ReferenceTracer
from projrender.views import view as view_mod
def tessellation(quick: bool) -> list[Point]:
    cam = sphere_camera(320, 240) if quick else sphere_camera(640, 480)
    levels = [8, 16, 32, 64, 128] if quick else [8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384]
    auto_segments = sphere_tracer(None, cam)[1]
    levels = sorted(set(levels) | {auto_segments})
    o, d = cam.pixel_rays()

    def build_and_trace(n):
        tracer, segs, tris = sphere_tracer(n, cam)
        tracer.intersect(o - tracer.origin.astype(np.float32), d, 1.0)  # the first call commits the BVH
        return tracer, segs, tris

    times = {n: math.inf for n in levels}
    for _ in range(3 if quick else 5):  # round robin, so a slow spell of the machine hits every level
        for n in levels:
            t0 = time.perf_counter()
            build_and_trace(n)
            times[n] = min(times[n], time.perf_counter() - t0)
    points = []
    for n in levels:
        tracer, segs, tris = sphere_tracer(n, cam)
        auto = n == auto_segments
        label = f"auto ({segs} segments)" if auto else f"{segs} segments"
        points.append(Point("tessellation", label, times[n], silhouette_error_px(tracer, cam, 1.0),
                            "s (BVH build + trace)", "px (silhouette)", default=auto,
                            extra={"segments": segs, "triangles": tris,
                                   "depth_error": sphere_depth_error(tracer, cam, 1.0)}))
    return points


def samples_per_pixel(quick: bool, out: Path) -> list[Point]:
    w, h = (160, 90) if quick else (320, 180)
    job = bench_job(w, h, out)
    _, tracer = job.scene()
    cam = job.views()[0]
    palette = job.palette()
    reference = view_mod.render_view(tracer, cam, palette, ambient=DEFAULT_AMBIENT, samples=256, seed=99).rgb
    points = []
    for spp in (1, 4, 16, 64):
        t, view = best_time(lambda: view_mod.render_view(tracer, cam, palette, ambient=DEFAULT_AMBIENT, samples=spp, seed=1),
                            3 if spp <= 16 else 1)
        rms = float(np.sqrt(np.mean((view.rgb - reference) ** 2)))
        points.append(Point("samples", f"{spp} spp", t, rms, "s per frame", "RMS (linear)", default=spp == 1,
                            extra={"resolution": [w, h]}))
    return points


# ------------------------------------------------------------------ hit precision


#: The hit-precision scene sits this far from the world origin, where float32
#: world coordinates have a step of about 1e-3.
FAR_OFFSET = 1e4


def hit_precision(quick: bool) -> list[Point]:
    offset = np.array([FAR_OFFSET, 0.5 * FAR_OFFSET, -FAR_OFFSET])
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=64)
    v, f = np.asarray(mesh.vertices) + offset, np.asarray(mesh.faces)
    cam = Camera.look_at(offset + [0, 0.3, 4], offset, width=160 if quick else 320, height=120 if quick else 240,
                         fov_y=40, near=0.5, far=20)
    xs, ys = spaces.pixel_centres_ndc(cam.width, cam.height)
    o64w, d64 = cam.rays_ndc(xs[None, :], ys[:, None])
    o64w, d64 = o64w.reshape(-1, 3), d64.reshape(-1, 3)
    rows, cols = np.divmod(np.arange(len(o64w)), cam.width)
    centres = np.column_stack([cols + 0.5, rows + 0.5])
    n_rays = len(o64w)

    def error(points, index):
        return float(np.abs(cam.project(points) - centres[index]).max())

    out = []
    world = EmbreeTracer([(v, f)], threads=1, origin=np.zeros(3))
    rebased = EmbreeTracer([(v, f)], threads=1)
    reference = ReferenceTracer([(v, f)], threads=1, origin=rebased.origin)
    o_ref = o64w - reference.origin
    reference.cast(o_ref[:10], d64[:10], 1.0)  # compile

    def exact():
        hits = reference.cast(o_ref, d64, 1.0)
        m = hits.mask
        return hits, reference.origin + o_ref[m] + hits.t[m, None] * d64[m]

    t_ref, (truth, x_ref) = best_time(exact, 1)

    def wrong(hits) -> float:
        """Share of the rays on another triangle than the float64 reference's."""
        return float(((hits.prim_id != truth.prim_id) | (hits.geom_id != truth.geom_id)).mean())

    for label, tracer in (("float32, world coordinates", world), ("float32, rebased", rebased)):
        o32 = (o64w - tracer.origin).astype(np.float32)
        d32 = d64.astype(np.float32)
        tracer.cast(o32[:10], d32[:10], 1.0)  # commit

        def run():
            hits = tracer.cast(o32, d32, 1.0)
            m = hits.mask
            return hits, tracer.origin + o32[m].astype(np.float64) + hits.t[m, None].astype(np.float64) * d32[m]

        t, (hits, x) = best_time(run, 3)
        out.append(Point("hit precision", label, t / n_rays * 1e6, error(x, np.flatnonzero(hits.mask)), "s per Mray",
                         "px (reprojection, max)",
                         extra={"rays_per_s": n_rays / t, "wrong_triangles_vs_reference": wrong(hits)}))
    o32 = (o64w - rebased.origin).astype(np.float32)
    d32 = d64.astype(np.float32)

    def refined():
        hits = rebased.cast(o32, d32, 1.0)
        idx = np.flatnonzero(hits.mask)
        ol = o64w[idx] - rebased.origin
        tt = rebased.refine(ol, d64[idx], hits, idx)
        return idx, rebased.origin + ol + tt[:, None] * d64[idx]

    t, (idx, x) = best_time(refined, 3)
    out.append(Point("hit precision", "float32 + float64 refinement", t / n_rays * 1e6, error(x, idx), "s per Mray",
                     "px (reprojection, max)", default=True, extra={"rays_per_s": n_rays / t}))
    out.append(Point("hit precision", "float64 reference tracer (BVH, numba)", t_ref / n_rays * 1e6,
                     error(x_ref, np.flatnonzero(truth.mask)), "s per Mray", "px (reprojection, max)",
                     extra={"rays_per_s": n_rays / t_ref, "wrong_triangles_vs_reference": 0.0}))
    import trimesh
    from trimesh.ray.ray_triangle import RayMeshIntersector

    try:
        import rtree  # noqa: F401  (trimesh's ray_triangle finds candidate triangles with it)
    except ImportError:
        return out + [Point("hit precision", "float64 numpy (trimesh ray_triangle): skipped, "
                            "pip install 'projrender[bench]'", math.nan, math.nan, "s per Mray",
                            "px (reprojection, max)")]
    sub = np.arange(0, n_rays, 8 if quick else 4)  # pure numpy is slow: a subset of the rays
    intersector = RayMeshIntersector(trimesh.Trimesh(v, f, process=False))

    def numpy64():
        loc, ray, _ = intersector.intersects_location(o64w[sub], d64[sub], multiple_hits=False)
        return loc, ray

    t, (loc, ray) = best_time(numpy64, 1)
    out.append(Point("hit precision", "float64 numpy (trimesh ray_triangle)", t / len(sub) * 1e6,
                     error(loc, sub[ray]), "s per Mray", "px (reprojection, max)",
                     extra={"rays_per_s": len(sub) / t}))
    return out


# ------------------------------------------------------------------ antialiasing


def _rect_coverage(xs, ys, a, b, half_width):
    """Whether points (arrays) lie in the rectangle of half-width hw around a->b."""
    d = b - a
    length = math.hypot(*d)
    u = d / length
    rx, ry = xs - a[0], ys - a[1]
    along = rx * u[0] + ry * u[1]
    across = np.abs(ry * u[0] - rx * u[1])
    return (along >= 0) & (along <= length) & (across <= half_width)


def supersampled(a, b, width, size, n):
    """Coverage of the segment's rectangle by n x n samples per pixel, (size, size)."""
    y, x = np.mgrid[0:size, 0:size]
    offsets = (np.arange(n) + 0.5) / n
    cov = np.zeros((size, size))
    for oy in offsets:
        for ox in offsets:
            cov += _rect_coverage(x + ox, y + oy, a, b, width / 2)
    return cov / (n * n)


def line_antialiasing(quick: bool) -> list[Point]:
    size = 48
    count = 40 if quick else 200
    rng = np.random.default_rng(5)
    centre = rng.uniform(16, 32, (count, 2))
    angle = rng.uniform(0, math.pi, count)
    length = rng.uniform(10, 24, count)
    a = centre - 0.5 * length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    b = centre + 0.5 * length[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    width = 2.0
    refs = [supersampled(a[i], b[i], width, size, 16) for i in range(count)]
    target = target_mod.Target.blank(np.zeros((size, size, 3), np.float32), np.eye(4), np.eye(4))

    def ours():
        maps = []
        for i in range(count):
            target.image[:] = 0
            raster.draw_screen_segments(target, a[i][None], b[i][None], (1, 1, 1, 1), width=width)
            maps.append(target.image[..., 0].astype(np.float64).copy())
        return maps

    methods = [("box-filter coverage (projrender)", ours, True)]
    for n, label in ((1, "point sampling (aliased)"), (2, "2x2 supersampling"), (4, "4x4 supersampling")):
        methods.append((label, lambda n=n: [supersampled(a[i], b[i], width, size, n) for i in range(count)], False))
    raster.draw_screen_segments(target, a[:1], b[:1], (1, 1, 1, 1), width=width)  # compile / load the kernel
    out = []
    total = sum(r.sum() for r in refs)
    for label, fn, default in methods:
        t, maps = best_time(fn, 3)
        err = sum(np.abs(m - r).sum() for m, r in zip(maps, refs)) / total
        out.append(Point("antialiasing", label, t / count, float(err), "s per segment",
                         "relative L1 coverage error", default=default))
    return out


# ------------------------------------------------------------------ cost growth


#: The Embree backends the cost-growth chart follows.
GROWTH_BACKENDS = ("packets", "embree")


def cost_growth(quick: bool) -> tuple[list[Point], dict]:
    """Trace time against rays (every thread) and triangles (one thread), per
    Embree backend. Returns the points and the fitted log-log slopes,
    {backend: {"rays": k, "triangles": k}}."""
    points = []
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=64)
    sphere = [(np.asarray(mesh.vertices), np.asarray(mesh.faces))]
    exps = range(14, 19) if quick else range(14, 22)
    cam_t = sphere_camera(256, 256) if quick else sphere_camera(512, 512)
    o_t, d_t = cam_t.pixel_rays()
    for backend in GROWTH_BACKENDS:
        tracer_mt = make_tracer(backend, sphere)
        for e in exps:
            side = int(round(math.sqrt(2 ** e)))
            cam = sphere_camera(side, side)
            o, d = cam.pixel_rays(tracer_mt.origin)
            tracer_mt.intersect(o[:CHUNK_RAYS], d[:CHUNK_RAYS], 1.0)
            t, _ = best_time(lambda: tracer_mt.intersect(o, d, 1.0), 3)
            footprint = 1.0 / cam.pixels_per_unit(3.0)
            points.append(Point("cost growth: rays", f"{backend}: {len(o)} rays", t, footprint, "s (trace)",
                                "scene units per pixel at the sphere", extra={"rays": len(o), "backend": backend}))
        tracer_mt.close()
        for n in ((16, 32, 64, 128, 256) if quick else (16, 32, 64, 128, 256, 512, 1024)):
            tr, _, tris = sphere_tracer(n, cam_t, backend=backend)  # one thread: the growth of the work itself
            oo = o_t - tr.origin.astype(np.float32)
            tr.cast(oo[:10], d_t[:10], 1.0)  # commit outside the clock
            t, _ = best_time(lambda: tr.intersect(oo, d_t, 1.0), 3)
            points.append(Point("cost growth: triangles", f"{backend}: {tris} triangles", t,
                                silhouette_error_px(tr, cam_t, 1.0), "s (trace)", "px (silhouette)",
                                extra={"triangles": tris, "backend": backend}))
    slopes = {backend: {key: growth_fit(points, cat, key, backend)[0] for cat, key in GROWTH_AXES}
              for backend in GROWTH_BACKENDS}
    return points, slopes


#: The cost-growth categories and the quantity each grows with.
GROWTH_AXES = (("cost growth: rays", "rays"), ("cost growth: triangles", "triangles"))


def growth_fit(points: list[Point], category: str, key: str, backend: str):
    """Least-squares line through log(time) against log(``key``) of one
    backend's points: (slope, intercept, x, time)."""
    pts = [p for p in points if p.category == category and p.extra["backend"] == backend]
    x = np.array([p.extra[key] for p in pts], float)
    y = np.array([p.time_s for p in pts])
    k, c = np.polyfit(np.log(x), np.log(y), 1)
    return float(k), float(c), x, y


def growth_chart(points: list[Point], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), dpi=110)
    for ax, (cat, key) in zip(axes, GROWTH_AXES):
        for backend, colour in zip(GROWTH_BACKENDS, ("#4c72b0", "#55a868")):
            k, c, x, y = growth_fit(points, cat, key, backend)
            ax.loglog(x, y, "o", color=colour, label=f"{backend}: slope {k:.2f}")
            ax.loglog(x, np.exp(c) * x ** k, "--", color=colour, alpha=0.7)
        ax.set_xlabel(key)
        ax.set_ylabel("trace time (s)")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
    fig.suptitle("cost growth")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
