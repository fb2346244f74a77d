"""``projrender bench``: speed against accuracy, every method measured in one run.

Each category gives points (time, error), one per method or setting, charted
error against time with the Pareto front (no other point is both faster and
more accurate) and projrender's default marked:

tessellation      a sphere cut into N segments against the exact float64
                  ray-sphere intersection: silhouette error (px, found by
                  bisection along radial lines) against BVH build + trace;
                  the automatic N of the chord-error rule is one of the points
samples           1, 4, 16, 64 stratified samples per pixel against 256: RMS
                  error of the linear image against render time
hit precision     Embree float32 in world coordinates, rebased float32,
                  rebased float32 + float64 refinement, float64 numpy
                  (trimesh's ray_triangle): reprojection error of the hit to
                  its pixel centre (px) against seconds per million rays
antialiasing      the rasteriser's box-filter coverage, point sampling and
                  2x2 / 4x4 supersampling, against 16x16 supersampled exact
                  coverage: relative L1 coverage error against time
cost growth       trace time against ray count and against triangle count
                  (log-log, fitted slope), for both Embree backends; their
                  "error" is the accuracy that buys: the pixel footprint on
                  the sphere (scene units) for ray counts, the silhouette
                  error for triangle counts
tracer            the backends (Embree's one-ray API through embreex, its
                  16-ray packets, the float64 reference BVH) on the W scene
                  (an icosphere of 20,480 triangles over a ground quad):
                  seconds per million camera rays (built and traced, every
                  thread) against the largest relative t error before
                  refinement, measured against the float64 reference
png               the frame PNG's zlib level 0-9 on a rendered frame: file
                  size against encode + write time; the default is chosen
                  from this chart (io.PNG_COMPRESSION)
exr               a frame's AOV EXR (colour, coverage, depth) in float and
                  half colour with each lossless compression: file size
                  against write time; the default (output.exr) is chosen
                  from this chart
mp4               x264's presets on a short sweep: file size against encode
                  time (the decoded frames' RMS error in the labels, CPU
                  time in the data); the default (io.MP4_PRESET) is chosen
                  from this chart

Times are the best of a few repeats (this kind of machine drifts); errors are
deterministic. ``--quick`` keeps every category small enough for CI.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import __version__, io, pipeline, raster, scene, spaces, views
from .camera import Camera
from .reference import ReferenceTracer
from .trace import CHUNK_RAYS, EmbreeTracer, Tracer, make_tracer

#: Radial lines along which a silhouette is bisected, and the bisection depth.
SILHOUETTE_ANGLES = 90
BISECTION_STEPS = 40


@dataclass
class Point:
    category: str
    label: str
    time_s: float
    error: float
    time_unit: str
    error_unit: str
    default: bool = False
    extra: dict = field(default_factory=dict)
    pareto: bool = False


def best_time(fn, repeats: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def pareto(points: list[Point]) -> None:
    """Mark the points no other point beats on both time and error."""
    for p in points:
        p.pareto = not any(q is not p and q.time_s <= p.time_s and q.error <= p.error
                           and (q.time_s < p.time_s or q.error < p.error) for q in points)


# ------------------------------------------------------------------ spheres


def sphere_camera(width: int, height: int, distance: float = 4.0) -> Camera:
    """Looking down -z at a unit sphere on the axis, ``distance`` away."""
    return Camera.look_at([0, 0, distance], [0, 0, 0], width=width, height=height, fov_y=40, near=0.5, far=20)


def exact_silhouette_px(camera: Camera, radius: float) -> float:
    """Image radius (px) of a sphere at the origin on a perspective (O = 0)
    camera's axis: f_px tan(asin(R / D)), with f_px = (H / 2) n / t."""
    d = float(np.linalg.norm(camera.eye))
    f_px = camera.height / 2.0 * camera.frustum.near / camera.frustum.top
    return f_px * math.tan(math.asin(radius / d))


def silhouette_error_px(tracer: Tracer, camera: Camera, radius: float, angles: int = SILHOUETTE_ANGLES) -> float:
    """Largest distance (px) between the traced silhouette of a sphere on the
    camera's axis and the exact one, along ``angles`` radial lines, each
    bisected to 1e-6 px between a point inside and one outside."""
    exact = exact_silhouette_px(camera, radius)
    centre = np.array([camera.width / 2.0, camera.height / 2.0])
    theta = (np.arange(angles) + 0.5) * 2 * math.pi / angles
    direction = np.column_stack([np.cos(theta), np.sin(theta)])
    lo = np.full(angles, 0.5 * exact)  # inside the sphere's image
    hi = np.full(angles, 1.5 * exact)  # outside
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        ndc = camera.pixel_ndc(centre + mid[:, None] * direction)
        o, d = camera.rays_ndc(ndc[:, 0], ndc[:, 1], tracer.origin)
        hit = tracer.cast(o.astype(np.float32), d.astype(np.float32), 1.0).mask
        lo, hi = np.where(hit, mid, lo), np.where(hit, hi, mid)
    return float(np.abs(0.5 * (lo + hi) - exact).max())


def sphere_depth_error(tracer: Tracer, camera: Camera, radius: float) -> float:
    """Largest |depth of the mesh - depth of the sphere| (scene units) over the
    pixels whose ray meets the sphere at incidence cos > 0.5."""
    xs, ys = spaces.pixel_centres_ndc(camera.width, camera.height)
    o, d = camera.rays_ndc(xs[None, :], ys[:, None])
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    a, b, c = (d * d).sum(1), (o * d).sum(1), (o * o).sum(1) - radius ** 2
    disc = b * b - a * c
    ok = disc > 0
    t_exact = np.where(ok, (-b - np.sqrt(np.where(ok, disc, 0))) / a, np.nan)
    normal = (o + t_exact[:, None] * d) / radius
    cos = np.abs((normal * d).sum(1)) / np.sqrt(a)
    idx = np.flatnonzero(ok & (cos > 0.5))
    ol, dl = o[idx] - tracer.origin, d[idx]
    hits = tracer.cast(ol.astype(np.float32), dl.astype(np.float32), 1.0)
    m = hits.mask
    t = tracer.refine(ol[m], dl[m], hits, np.flatnonzero(m))
    return float(np.abs(camera.depth_at(t) - camera.depth_at(t_exact[idx][m])).max())


def sphere_tracer(segments: int | None, camera: Camera, radius: float = 1.0,
                  backend: str = "embree") -> tuple[Tracer, int, int]:
    """A one-thread ``backend`` tracer over a sphere with ``segments`` (None:
    the automatic rule for ``camera``). Returns (tracer, segments, triangles)."""
    if segments is None:
        geo = scene.build_scene([{"shape": "sphere", "radius": radius, "color": (1, 1, 1)}], [camera])
        v, f, n = geo.objects[0].vertices, geo.objects[0].faces, geo.objects[0].segments
    else:
        mesh, n = scene.shape_mesh("sphere", {"radius": radius}, 0.0, segments=segments)
        v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    return make_tracer(backend, [(v, f)], threads=1), n, len(f)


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


# ------------------------------------------------------------------ samples


BENCH_SCENE = [
    {"shape": "plane", "size": [20, 20], "center": [0, -0.5, -3], "color": [0.42, 0.44, 0.46]},
    {"shape": "sphere", "radius": 0.8, "center": [0, 0.3, 0], "color": [0.9, 0.5, 0.3]},
    {"shape": "box", "size": 0.8, "center": [1.6, -0.1, -2], "rotate": [0, 25, 0], "color": [0.3, 0.55, 0.9]},
    {"shape": "cylinder", "radius": 0.25, "height": 2.0, "center": [-1.6, 0.5, -1], "color": [0.85, 0.85, 0.8]},
    {"shape": "torus", "radii": [0.5, 0.15], "center": [-0.5, -0.35, 1.5], "color": [0.8, 0.7, 0.25]},
]


def bench_job(width: int, height: int, out: Path, **more) -> pipeline.Job:
    """The bench scene seen by one camera; ``more``: further top-level config sections."""
    raw = {"name": "bench", "image": {"width": width, "height": height},
           "scene": {"objects": BENCH_SCENE},
           "cameras": {"primary": {"eye": [0.5, 1.2, 5], "target": [0, 0.2, 0], "fov_y": 40, "near": 1, "far": 30,
                                   "O": 0.3}}, **more}
    return pipeline.job_from_dict(raw, out)


def samples_per_pixel(quick: bool, out: Path) -> list[Point]:
    w, h = (160, 90) if quick else (320, 180)
    job = bench_job(w, h, out)
    _, tracer = job.scene()
    cam = job.views()[0]
    palette = job.palette()
    reference = pipeline.render_view(tracer, cam, palette, samples=256, seed=99).rgb
    points = []
    for spp in (1, 4, 16, 64):
        t, view = best_time(lambda: pipeline.render_view(tracer, cam, palette, samples=spp, seed=1),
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
    target = raster.Target.blank(np.zeros((size, size, 3), np.float32), np.eye(4), np.eye(4))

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


# ------------------------------------------------------------------ tracers


def w_scene(subdivisions: int = 5) -> list[tuple[np.ndarray, np.ndarray]]:
    """The W scene: a unit icosphere of 20,480 triangles (5 subdivisions; 20 x
    4^subdivisions) on an 8 x 8 ground quad at y = -1."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    ground = np.array([[-4, -1, -4], [4, -1, -4], [4, -1, 4], [-4, -1, 4]], float)
    return [(np.asarray(sphere.vertices), np.asarray(sphere.faces)), (ground, np.array([[0, 2, 1], [0, 3, 2]]))]


def w_camera(width: int, height: int) -> Camera:
    """Looking at the W scene's sphere from slightly above: sphere, ground and sky in view."""
    return Camera.look_at([0, 0.6, 4.0], [0, 0, 0], width=width, height=height, fov_y=40, near=0.5, far=20)


def trace_camera(tracer: Tracer, camera: Camera, rows: tuple[int, int] | None = None):
    """Every pixel of rows [r0, r1) (default all) built and traced in bands on
    the tracer's threads, as render_view does: each band's hits go into the
    frame's (t, geom, prim) arrays ((n,) float64, int32, int32: float64 holds
    every backend's t exactly), allocated here as render_view allocates its
    buffers, and are dropped, so the next band reuses their memory. Returns
    the three arrays."""
    r0, r1 = rows or (0, camera.height)
    w = camera.width
    n = (r1 - r0) * w
    out = (np.empty(n, np.float64), np.empty(n, np.int32), np.empty(n, np.int32))

    def band(b):
        hits, _ = tracer.trace_pixels(camera, b, None, 1.0)
        s = slice((b[0] - r0) * w, (b[1] - r0) * w)
        out[0][s], out[1][s], out[2][s] = hits.t, hits.geom_id, hits.prim_id

    tracer.map(band, views.row_bands(camera, rows))
    return out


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
    pixels = io.encode_srgb(pipeline.render_frame(job, 0).image)
    path = Path(out) / "level.png"
    points = []
    for level in PNG_LEVELS:
        t, _ = best_time(lambda: io.write_png(path, pixels, level=level), 3 if quick else 5)
        points.append(Point("png", f"level {level}", t, path.stat().st_size / 1024, "s per frame (encode + write)",
                            "KiB per frame", default=level == io.PNG_COMPRESSION, extra={"resolution": [w, h]}))
    return points


# ------------------------------------------------------------------ exr


def exr_formats(quick: bool, out: Path) -> list[Point]:
    """The AOV EXR of a rendered frame (colour, coverage, depth) in float and
    half colour, with each lossless compression: the file size (KiB)
    against the time of the atomic write, best of a few."""
    from .config import OutputConfig

    w, h = (640, 360) if quick else (960, 540)
    job = bench_job(w, h, out, output={"aovs": ["depth"]})
    view = pipeline.render_frame(job, 0).views["primary"]
    path = Path(out) / "aov.exr"
    default = OutputConfig().exr
    points = []
    for fmt in ("float", "half"):
        channels, half = pipeline.aov_channels(view, fmt == "half")
        for compression in io.EXR_COMPRESSIONS:
            t, _ = best_time(lambda: io.write_exr(path, channels, half=half, compression=compression),
                             3 if quick else 5)
            points.append(Point("exr", f"{fmt} {compression}", t, path.stat().st_size / 1024,
                                "s per file (write)", "KiB per file",
                                default=fmt == default and compression == "zip",
                                extra={"resolution": [w, h], "channels": list(channels)}))
    return points


# ------------------------------------------------------------------ mp4


def mp4_presets(quick: bool, out: Path) -> list[Point]:
    """x264's presets (at CRF io.MP4_CRF) on the frames of a short sweep (O
    from 0 to 1): the file size (KiB) against the encode's wall time, best of
    a few; the RMS error of the decoded frames against the frames (8-bit
    levels, in the label) and the encoder's CPU time in ``extra``."""
    import resource

    import imageio_ffmpeg

    w, h, n = (320, 180, 12) if quick else (960, 540, 48)
    job = bench_job(w, h, out, sweep={"frames": n, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}})
    frames = [io.encode_srgb8(pipeline.render_frame(job, k).image)[..., :3] for k in range(n)]
    path = Path(out) / "sweep.mp4"
    points = []
    for preset in io.MP4_PRESETS:
        def encode():
            used = resource.getrusage(resource.RUSAGE_CHILDREN)
            io.write_mp4(path, frames, 24, preset)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return after.ru_utime + after.ru_stime - used.ru_utime - used.ru_stime
        t, cpu = best_time(encode, 1 if quick else 2)
        reader = imageio_ffmpeg.read_frames(str(path))
        size = next(reader)["size"]
        squares, count = 0, 0  # frame by frame, in integers: the whole sweep in float64 would be gigabytes
        for frame, data in zip(frames, reader):
            decoded = np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[:h, :w]
            squares += int(((decoded.astype(np.int32) - frame) ** 2).sum())
            count += 1
        if count != n:
            raise RuntimeError(f"the {preset} MP4 decodes to {count} frames, not {n}")
        rms = math.sqrt(squares / (n * h * w * 3))
        points.append(Point("mp4", f"{preset} (RMS {rms:.2f})", t, path.stat().st_size / 1024,
                            "s per animation (encode)", "KiB per animation", default=preset == io.MP4_PRESET,
                            extra={"preset": preset, "rms_8bit": rms, "cpu_s": cpu, "frames": n,
                                   "resolution": [w, h], "crf": io.MP4_CRF}))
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


# ------------------------------------------------------------------ output


CHARTS = {
    "tessellation": "tessellation.png",
    "samples": "samples.png",
    "hit precision": "hit_precision.png",
    "antialiasing": "antialiasing.png",
    "tracer": "tracer.png",
    "png": "png_levels.png",
    "exr": "exr_formats.png",
    "mp4": "mp4_presets.png",
}


def chart(points: list[Point], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    xs, ys = [p.time_s for p in points], [max(p.error, 1e-16) for p in points]
    ax.scatter(xs, ys, color="#4c72b0", zorder=3)
    front = sorted((p for p in points if p.pareto), key=lambda p: p.time_s)
    ax.step([p.time_s for p in front], [max(p.error, 1e-16) for p in front], where="post", color="#dd8452",
            label="Pareto front", zorder=2)
    for p in points:
        ax.annotate(p.label, (p.time_s, max(p.error, 1e-16)), textcoords="offset points", xytext=(5, 4), fontsize=7)
        if p.default:
            ax.scatter([p.time_s], [max(p.error, 1e-16)], marker="*", s=260, color="#c44e52", zorder=4,
                       label="projrender's default")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"time ({points[0].time_unit})")
    ax.set_ylabel(f"error ({points[0].error_unit})")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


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


def run(quick: bool, out: Path) -> dict:
    """Every category; writes bench.json, bench.csv and the charts into ``out``."""
    import tempfile

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        points = tessellation(quick) + samples_per_pixel(quick, Path(tmp)) + hit_precision(quick) \
            + line_antialiasing(quick) + tracers(quick) + png_levels(quick, Path(tmp)) \
            + exr_formats(quick, Path(tmp)) + mp4_presets(quick, Path(tmp))
    growth, slopes = cost_growth(quick)
    categories = {}
    for p in points + growth:
        categories.setdefault(p.category, []).append(p)
    for pts in categories.values():
        pareto(pts)
    for cat, name in CHARTS.items():
        chart(categories[cat], out / name, cat)
    growth_chart(growth, out / "cost_growth.png")
    tp = throughput(quick)
    result = {
        "projrender": __version__, "quick": quick, "seconds": time.perf_counter() - t0,
        "categories": {cat: [asdict(p) for p in pts] for cat, pts in categories.items()},
        "slopes": slopes, "throughput": tp,
        "charts": sorted(list(CHARTS.values()) + ["cost_growth.png"]),
    }
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    with open(out / "bench.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["category", "label", "time_s", "time_unit", "error", "error_unit", "default", "pareto"])
        for p in points + growth:
            writer.writerow([p.category, p.label, f"{p.time_s:.6g}", p.time_unit, f"{p.error:.6g}", p.error_unit,
                             int(p.default), int(p.pareto)])
    return result
