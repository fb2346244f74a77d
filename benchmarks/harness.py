"""The benchmark harness: points of (time, error), the Pareto front, the scenes
and cameras the categories share, and the charts. ``python3 -m
benchmarks.bench`` runs every category (``bench.py`` lists them); the
``bench_*.py`` scripts measure the speed goals of the issues."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from projrender.geometry import scene
from projrender.maths import spaces
from projrender.maths.camera import Camera
from projrender.pipeline import jobs
from projrender.tracing import make_tracer
from projrender.tracing.base import Tracer
from projrender.views import view as view_mod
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


def process_env(**extra: str) -> dict:
    """The environment for a measured process: this one's, with ``extra``,
    and with Python's bytecode cache on (PYTHONDONTWRITEBYTECODE removed: a
    sandbox or CI may set it, a user's install has its .pyc files, and
    without them every import compiles projrender's modules from source,
    about 0.3 s a process here)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra)
    return env


def cpu_record() -> dict:
    """The machine a measurement ran on: the CPU's model name (lscpu's), its
    AVX-512 flags (none on an empty list), whether it has AVX2, its widest
    vector unit (bits: 512 with AVX-512F, 256 with AVX, else 128), logical cores."""
    import os

    model, flags = "", set()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and not model:
                    model = value.strip()
                elif key.strip() == "flags" and not flags:
                    flags = set(value.split())
    except OSError:
        pass
    vector = 512 if "avx512f" in flags else 256 if "avx" in flags else 128
    return {"model": model, "avx512": sorted(f for f in flags if f.startswith("avx512")), "avx2": "avx2" in flags,
            "vector_bits": vector, "cores": os.cpu_count()}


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


# ------------------------------------------------------------------ scenes


BENCH_SCENE = [
    {"shape": "plane", "size": [20, 20], "center": [0, -0.5, -3], "color": [0.42, 0.44, 0.46]},
    {"shape": "sphere", "radius": 0.8, "center": [0, 0.3, 0], "color": [0.9, 0.5, 0.3]},
    {"shape": "box", "size": 0.8, "center": [1.6, -0.1, -2], "rotate": [0, 25, 0], "color": [0.3, 0.55, 0.9]},
    {"shape": "cylinder", "radius": 0.25, "height": 2.0, "center": [-1.6, 0.5, -1], "color": [0.85, 0.85, 0.8]},
    {"shape": "torus", "radii": [0.5, 0.15], "center": [-0.5, -0.35, 1.5], "color": [0.8, 0.7, 0.25]},
]


def bench_job(width: int, height: int, out: Path, **more) -> jobs.Job:
    """The bench scene seen by one camera; ``more``: further top-level config sections."""
    raw = {"name": "bench", "image": {"width": width, "height": height},
           "scene": {"objects": BENCH_SCENE},
           "cameras": {"primary": {"eye": [0.5, 1.2, 5], "target": [0, 0.2, 0], "fov_y": 40, "near": 1, "far": 30,
                                   "O": 0.3}}, **more}
    return jobs.job_from_dict(raw, out)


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

    tracer.map(band, view_mod.row_bands(camera, rows))
    return out


# ------------------------------------------------------------------ charts


CHARTS = {
    "tessellation": "tessellation.png",
    "samples": "samples.png",
    "hit precision": "hit_precision.png",
    "antialiasing": "antialiasing.png",
    "tracer": "tracer.png",
    "png": "png_levels.png",
    "exr": "exr_formats.png",
    "mp4": "mp4_presets.png",
    "mp4 colour": "mp4_colour.png",
}


#: An axis whose values span this factor or more is drawn in log scale (less: linear, readable ticks).
LOG_AXIS_SPAN = 10.0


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
    for axis, values in ((ax.xaxis, [p.time_s for p in points]), (ax.yaxis, [p.error for p in points])):
        positive = [v for v in values if v > 0]
        if positive and max(positive) / min(positive) >= LOG_AXIS_SPAN:  # a decade or more: log
            (ax.set_xscale if axis is ax.xaxis else ax.set_yscale)("log")
    ax.set_xlabel(f"time ({points[0].time_unit})")
    ax.set_ylabel(f"error ({points[0].error_unit})")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
