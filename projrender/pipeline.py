"""render_frame and render_sweep: the only module that knows every stage.

A frame is a pure function of (config, frame index): the frame's cameras are
built from its config, rays are traced through the scene built once per
sweep, shaded, and written. Nothing carries over between frames but the
Embree scene.
"""

from __future__ import annotations

import hashlib
import json
import logging
import threading
import time
from contextlib import contextmanager
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import __version__, io, spaces, sweep
from .camera import Camera, stratified_offsets
from .config import CameraConfig, Config, ConfigError, read_yaml, validate
from .scene import SceneError, SceneGeometry, build_scene
from .shade import shade
from .trace import CHUNK_RAYS, Tracer

log = logging.getLogger("projrender")


def camera_from_config(c: CameraConfig, width: int, height: int) -> Camera:
    """The Camera a validated camera config describes, at a panel's resolution."""
    return Camera.look_at(c.eye, c.target, c.up, width=width, height=height, fov_y=c.fov_y,
                          frustum=c.frustum, near=c.near, far=c.far, focus=c.focus_distance,
                          near_scale=c.near_scale, O=c.O)


def frame_cameras(cfg: Config) -> dict[str, Camera]:
    return {name: camera_from_config(c, cfg.image.width, cfg.image.height) for name, c in cfg.cameras.items()}


# ------------------------------------------------------------------------ job


@dataclass
class Job:
    """A validated sweep: the base config, one config per frame, where it goes."""

    config: Config
    frames: list[Config]
    out_dir: Path
    base_dir: Path = Path(".")
    source: str = ""
    _scene: tuple[SceneGeometry, Tracer] | None = field(default=None, repr=False)

    @property
    def digest(self) -> str:
        """Config digest plus the bytes of every mesh file: what the pixels depend on."""
        h = hashlib.sha256(self.config.digest().encode())
        h.update(__version__.encode())
        for obj in self.config.scene.objects:
            if getattr(obj, "mesh", None):
                h.update((self.base_dir / obj.mesh).read_bytes())
        return h.hexdigest()

    def views(self) -> list[Camera]:
        """Every camera that renders a panel, in every frame (for tessellation)."""
        return [cam for cfg in self.frames for name, cam in frame_cameras(cfg).items() if name in cfg.panels]

    def scene(self) -> tuple[SceneGeometry, Tracer]:
        """The scene geometry and its Embree tracer, built once per process."""
        if self._scene is None:
            objects = [o.model_dump() for o in self.config.scene.objects]
            geometry = build_scene(objects, self.views(), self.base_dir)
            tracer = Tracer([(o.vertices, o.faces) for o in geometry.objects])
            self._scene = (geometry, tracer)
        return self._scene

    def palette(self) -> np.ndarray:
        """Linear RGB per geometry id, (k, 3) float32."""
        geometry, _ = self.scene()
        return np.array([o.color for o in geometry.objects], dtype=np.float32).reshape(-1, 3)


def load_job(path: Path, out_dir: Path | None = None) -> Job:
    """Validate a config file completely (every frame, every mesh file) before
    anything is written. Raises ConfigError naming the file or key."""
    path = Path(path)
    return job_from_dict(read_yaml(path), out_dir, path.parent, str(path))


def job_from_dict(raw: dict, out_dir: Path | None = None, base_dir: Path = Path("."),
                  source: str = "") -> Job:
    """A Job from a config mapping (what the YAML file holds); mesh paths are
    relative to ``base_dir``. Builds the scene, so every error comes first."""
    raw = dict(raw)
    raw.setdefault("name", "projrender")
    base = validate(raw, source=source)
    frames = sweep.frame_configs(raw, base, source=source)
    base_dir = Path(base_dir)
    for i, obj in enumerate(base.scene.objects):
        mesh = getattr(obj, "mesh", None)
        if mesh and not (base_dir / mesh).is_file():
            raise ConfigError(f"{source + ': ' if source else ''}scene.objects[{i}].mesh: "
                              f"file not found: {base_dir / mesh}")
    out = Path(out_dir) if out_dir is not None else Path(base.output.dir or f"outputs/{base.name}")
    job = Job(base, frames, out, base_dir, source)
    try:
        job.scene()
    except SceneError as exc:
        raise ConfigError(f"{source}: {exc}" if source else str(exc)) from None
    return job


# ---------------------------------------------------------------------- views


@dataclass
class View:
    """What one camera sees. rgb : (H, W, 3) float32 linear, premultiplied by
    alpha (background excluded); alpha : (H, W) coverage; depth : (H, W) eye
    depth -z_e of the nearest hit, 0 where nothing was hit."""

    rgb: np.ndarray
    alpha: np.ndarray
    depth: np.ndarray

    def over(self, background) -> np.ndarray:
        """The image over a linear background colour, (H, W, 3) float32."""
        bg = np.asarray(background, dtype=np.float32)
        return self.rgb + (1.0 - self.alpha)[..., None] * bg


def render_view(tracer: Tracer, camera: Camera, palette: np.ndarray, *, samples: int = 1,
                seed: int = 0, ambient: float = 0.2, depth: bool = False, refine: bool = True,
                timings: dict | None = None) -> View:
    """Trace and shade every pixel of ``camera``; ``samples`` stratified jittered
    samples per pixel are averaged in linear light. Depth (and its float64
    refinement) is computed only when asked for.

    The image is cut into bands of rows of about CHUNK_RAYS pixels; each band
    goes through rays -> Embree -> shading -> depth on one of the tracer's
    threads, with its arrays in cache. Bands write disjoint rows, so the
    result does not depend on the thread count.
    """
    w, h = camera.width, camera.height
    rgb = np.zeros((h * w, 3), np.float32)
    alpha = np.zeros(h * w, np.float32)
    nearest = np.full(h * w, np.inf)
    t_max = np.inf if camera.frustum.infinite else 1.0
    clock = _Clock(timings)
    rows_per_band = max(1, CHUNK_RAYS // w)
    bands = [(r, min(r + rows_per_band, h)) for r in range(0, h, rows_per_band)]

    def band(rows, offsets):
        first = rows[0] * w
        sl = slice(first, rows[1] * w)
        with clock("rays"):
            origins, directions = camera.pixel_rays(tracer.origin, offsets, rows)
        with clock("trace"):
            hits = tracer.cast(origins, directions, t_max)
        with clock("shade"):
            c, a = shade(hits, directions, palette, ambient)
            rgb[sl] += c
            alpha[sl] += a
        if depth:
            with clock("depth"):
                idx = np.flatnonzero(hits.mask)
                t = hits.t[idx].astype(np.float64)
                if refine and len(idx):
                    o64, d64 = _rays64(camera, idx + first, offsets, tracer.origin)
                    t = tracer.refine(o64, d64, hits, idx)
                nearest[idx + first] = np.minimum(nearest[idx + first], camera.depth_at(t))

    for k in range(samples):
        offsets = None if samples == 1 else stratified_offsets(k, samples, seed, w, h)
        tracer.map(lambda rows: band(rows, offsets), bands)
    if samples > 1:
        rgb /= samples
        alpha /= samples
    z = np.where(np.isfinite(nearest), nearest, 0.0).astype(np.float32)
    return View(rgb.reshape(h, w, 3), alpha.reshape(h, w), z.reshape(h, w))


def _rays64(camera: Camera, idx: np.ndarray, offsets, origin) -> tuple[np.ndarray, np.ndarray]:
    """float64 rays (rebased) of the pixels ``idx`` (flat, row-major)."""
    rows, cols = np.divmod(idx, camera.width)
    if offsets is None:
        px = np.column_stack([cols + 0.5, rows + 0.5])
    else:
        px = np.column_stack([cols, rows]) + offsets.reshape(-1, 2)[idx]
    ndc = camera.pixel_ndc(px)
    return camera.rays_ndc(ndc[:, 0], ndc[:, 1], origin)


class _Clock:
    """Accumulates time per stage into a dict, summed over threads (or does nothing)."""

    def __init__(self, timings: dict | None):
        self.timings = timings
        self.lock = threading.Lock()

    @contextmanager
    def __call__(self, stage: str):
        t0 = time.perf_counter()
        yield
        if self.timings is not None:
            with self.lock:
                self.timings[stage] = self.timings.get(stage, 0.0) + time.perf_counter() - t0


# --------------------------------------------------------------------- frames


@dataclass
class Frame:
    """A rendered frame: the composed image (linear), per-camera views, cameras."""

    index: int
    image: np.ndarray  # (H, W_total, 3) float32 linear, panels side by side
    views: dict[str, View]
    cameras: dict[str, Camera]


def render_frame(job: Job, k: int, timings: dict | None = None) -> Frame:
    """Render frame k of the sweep (pure function of the config and k)."""
    cfg = job.frames[k]
    _, tracer = job.scene()
    palette = job.palette()
    cameras = frame_cameras(cfg)
    background = spaces.srgb_to_linear(cfg.scene.background)
    views = {}
    for name in cfg.panels:
        views[name] = render_view(tracer, cameras[name], palette, samples=cfg.image.samples,
                                  seed=cfg.image.seed, ambient=cfg.scene.ambient,
                                  depth="depth" in cfg.output.aovs, refine=cfg.trace.refine,
                                  timings=timings)
    image = np.concatenate([views[p].over(background) for p in cfg.panels], axis=1)
    return Frame(k, image, views, {p: cameras[p] for p in cfg.panels})


def frame_digits(frames: int) -> int:
    return max(4, len(str(frames - 1)))


def frame_files(job: Job, k: int) -> dict[str, str]:
    """Paths (relative to the output folder) of frame k's files."""
    d = frame_digits(len(job.frames))
    files = {"frame": f"frames/frame_{k:0{d}d}.png"}
    if "depth" in job.config.output.aovs:
        for name in job.config.panels:
            files[f"aov_{name}"] = f"aov/{name}_{k:0{d}d}.exr"
    return files


def camera_record(cam: Camera) -> dict:
    """What the manifest says of a camera: enough to check pixels against numbers."""
    cop = cam.center_of_projection()
    return {
        "width": cam.width,
        "height": cam.height,
        "O": cam.O,
        "focus": cam.focus,
        "near_scale": cam.near_scale,
        "eye_from_world": cam.eye_from_world.tolist(),
        "clip_from_eye": _json_matrix(cam.clip_from_eye),
        "center_of_projection": None if cop is None else cop.tolist(),
    }


def _json_matrix(m: np.ndarray) -> list:
    return [[float(x) for x in row] for row in m]


def write_frame(job: Job, frame: Frame, timings: dict | None = None) -> dict:
    """Write frame's files atomically; returns its manifest entry."""
    clock = _Clock(timings)
    files = frame_files(job, frame.index)
    records = {name: camera_record(cam) for name, cam in frame.cameras.items()}
    with clock("write"):
        io.write_png(job.out_dir / files["frame"], io.encode_srgb8(frame.image))
        for name, view in frame.views.items():
            key = f"aov_{name}"
            if key in files:
                r, g, b = np.moveaxis(view.rgb, -1, 0)
                io.write_exr(job.out_dir / files[key], {"R": r, "G": g, "B": b, "A": view.alpha, "Z": view.depth},
                             {"projrender:camera": _dumps(records[name]), "projrender:O": float(frame.cameras[name].O),
                              "projrender:frame": frame.index})
    return {"index": frame.index, "O": job.frames[frame.index].cameras["primary"].O,
            "files": files, "cameras": records}


def _dumps(obj) -> str:
    return json.dumps(obj, sort_keys=True)


# ---------------------------------------------------------------------- sweep


@dataclass
class Summary:
    frames: int
    seconds: float
    out_dir: Path
    manifest: Path
    warnings: list[str]
    timings: dict


def manifest(job: Job, entries: list[dict]) -> dict:
    geometry, _ = job.scene()
    return {
        "projrender": __version__,
        "name": job.config.name,
        "config": job.source,
        "config_digest": job.digest,
        "image": job.config.image.model_dump(),
        "panels": job.config.panels,
        "scene": {
            "triangles": geometry.triangle_count,
            "objects": [{"name": o.name, "triangles": int(len(o.faces)), "segments": o.segments}
                        for o in geometry.objects],
            "warnings": geometry.warnings,
        },
        "frames": entries,
    }


def render_sweep(job: Job, progress: Callable[[int], None] | None = None) -> Summary:
    """Render every frame; the PNG/EXR writes of frame k overlap the tracing of
    frame k + 1 (the writers release the GIL). Writes manifest.json last."""
    t0 = time.perf_counter()
    timings: dict = {}
    entries: list[dict] = []
    pending: Future | None = None
    with ThreadPoolExecutor(1) as writer:
        for k in range(len(job.frames)):
            frame = render_frame(job, k, timings)
            if pending is not None:
                entries.append(pending.result())
                if progress:
                    progress(1)
            pending = writer.submit(write_frame, job, frame, timings)
        if pending is not None:
            entries.append(pending.result())
            if progress:
                progress(1)
    path = job.out_dir / "manifest.json"
    io.write_json(path, manifest(job, entries))
    geometry, _ = job.scene()
    return Summary(len(entries), time.perf_counter() - t0, job.out_dir, path, geometry.warnings, timings)
