"""render_frame and write_frame: the only module that knows every stage of a frame.

A frame is a pure function of (config, frame index): the frame's cameras are
built from its config, rays are traced through the scene built once per
process, shaded, overlaid and written. Nothing carries over between frames
but the Embree scene. Sweeps (resuming, shards, workers) are in ``batch``.
"""

from __future__ import annotations

import hashlib
import logging
from contextlib import nullcontext
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from . import __version__, compose, io, overlay, panels, pixelops, raster, spaces, sweep, vector
from . import layout as panel_layout
from .camera import Camera
from .config import Config, ConfigError, read_yaml, validate, with_source
from .overlay import RaySamples
from .scene import SceneError, SceneGeometry, build_scene, float32_frame, mesh_file_problem
from .trace import Tracer, make_tracer
from .views import Clock, View, render_view

log = logging.getLogger("projrender")


def frame_cameras(cfg: Config) -> dict[str, Camera]:
    return {name: c.camera(cfg.image.width, cfg.image.height) for name, c in cfg.cameras.items()}


# ------------------------------------------------------------------------ job

#: Frames sampled (evenly spread) for the sweep's default ray colour scale.
RANGE_FRAMES = 64


@dataclass
class Job:
    """A validated sweep: the base config, one config per frame, where it goes."""

    config: Config
    frames: list[Config]
    out_dir: Path
    base_dir: Path = Path(".")
    source: str = ""
    raw: dict = field(default_factory=dict, repr=False)  # the YAML mapping it came from
    threads: int | None = None  # tracing threads (default: every core)
    _scene: tuple[SceneGeometry, Tracer] | None = field(default=None, repr=False)

    @cached_property
    def digest(self) -> str:
        """Config digest plus what the loaders made of every object (vertices,
        faces and colour after building the scene, so the files a mesh file
        refers to, such as a glTF's external ``.bin``, count too): what the
        pixels depend on."""
        h = hashlib.sha256(self.config.digest().encode())
        h.update(__version__.encode())
        geometry, _ = self.scene()
        for o in geometry.objects:
            for array in (o.vertices, o.faces, o.color):
                a = np.ascontiguousarray(array)
                h.update(f"{a.dtype.str}{a.shape}".encode())
                h.update(a.tobytes())
        return h.hexdigest()

    def views(self) -> list[Camera]:
        """Every camera that renders a panel, in every frame (for tessellation)."""
        return [cam for cfg in self.frames for name, cam in frame_cameras(cfg).items() if name in cfg.panels]

    def scene(self) -> tuple[SceneGeometry, Tracer]:
        """The scene geometry and its tracer (``trace.backend``), built once per process."""
        if self._scene is None:
            objects = [o.model_dump() for o in self.config.scene.objects]
            views = self.views()
            geometry = build_scene(objects, views, self.base_dir)
            tracer = make_tracer(self.config.trace.backend, [(o.vertices, o.faces) for o in geometry.objects],
                                 threads=self.threads, origin=float32_frame(geometry, views))
            self._scene = (geometry, tracer)
        return self._scene

    @cached_property
    def bounds(self) -> tuple[np.ndarray, float]:
        """Bounding sphere (centre (3,), radius) of the scene's geometry (once per process)."""
        geometry, _ = self.scene()
        if not geometry.objects:
            return np.zeros(3), 1.0
        v = np.concatenate([o.vertices for o in geometry.objects])
        lo, hi = v.min(0), v.max(0)
        return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-9)

    @cached_property
    def ray_range(self) -> tuple[float, float] | None:
        """The default colour scale of the rays (``overlay.rays.range`` unset,
        ``color_by`` set): the robust percentiles (``overlay.sampled_range``)
        of the sampled values over the whole sweep, so the scale does not
        flicker from frame to frame; up to RANGE_FRAMES frames, evenly spread,
        are sampled. None when the rays are not coloured by a value."""
        rays = self.config.overlay.rays
        if rays.color_by == "none" or rays.range is not None or not rays.show:
            return None
        picks = np.unique(np.round(np.linspace(0, len(self.frames) - 1, min(RANGE_FRAMES, len(self.frames)))))
        values = []
        for k in picks.astype(int):
            cfg = self.frames[k]
            primary = frame_cameras(cfg)["primary"]
            samples = sample_rays(self, cfg, primary)
            values.append(overlay.ray_values(samples, rays.color_by, primary)[samples.mask])
        first = frame_cameras(self.frames[0])["primary"]
        return overlay.sampled_range(np.concatenate(values), overlay.value_range(first, *self.bounds, rays.color_by))

    def palette(self) -> np.ndarray:
        """Linear RGB per geometry id, (k, 3) float32."""
        geometry, _ = self.scene()
        return np.array([o.color for o in geometry.objects], dtype=np.float32).reshape(-1, 3)


def load_job(path: Path, out_dir: Path | None = None, threads: int | None = None) -> Job:
    """Validate a config file completely (every frame, every mesh file) before
    anything is written; the scene's tracer uses ``threads`` (default: every
    core). Raises ConfigError naming the file or key."""
    path = Path(path)
    return job_from_dict(read_yaml(path), out_dir, path.parent, str(path), threads)


def job_from_dict(raw: dict, out_dir: Path | None = None, base_dir: Path = Path("."),
                  source: str = "", threads: int | None = None, scene_of: Job | None = None) -> Job:
    """A Job from a config mapping (what the YAML file holds); mesh paths are
    relative to ``base_dir``. Builds the scene, so every error comes first,
    or takes ``scene_of``'s (another job of the same objects and cameras,
    differing only in what is drawn over them: built once, not again)."""
    raw = dict(raw)
    raw.setdefault("name", "projrender")
    base = validate(raw, source=source)
    frames = sweep.frame_configs(raw, base, source=source)
    if base.figure is not None:
        try:
            panel_layout.figure_plan(base)  # the sheet has room for its frames
        except panel_layout.FigureTooSmall as exc:
            raise ConfigError(with_source(source, str(exc))) from None
    base_dir = Path(base_dir)
    for i, obj in enumerate(base.scene.objects):
        mesh = getattr(obj, "mesh", None)
        problem = mesh and mesh_file_problem(base_dir / mesh)
        if problem:
            raise ConfigError(with_source(source, f"scene.objects[{i}].mesh: {problem}"))
    out = Path(out_dir) if out_dir is not None else Path(base.output.dir or f"outputs/{base.name}")
    job = Job(base, frames, out, base_dir, source, raw, threads,
              _scene=scene_of.scene() if scene_of is not None else None)
    try:
        job.scene()
    except SceneError as exc:
        raise ConfigError(with_source(source, str(exc))) from None
    return job


# ---------------------------------------------------------------------- views


# --------------------------------------------------------------------- frames


@dataclass
class Frame:
    """A rendered frame: the composed image (linear), the panels, what each camera saw."""

    index: int
    image: np.ndarray  # (rows * H, cols * W, 3) float32 linear, panels laid out
    panels: dict[str, np.ndarray]  # name -> (H, W, 3) float32 linear
    views: dict[str, View]
    cameras: dict[str, Camera]  # every camera of the frame
    samples: RaySamples | None = None  # the primary camera's sampled rays, if any panel shows them
    vectors: list | None = None  # per panel, what was drawn (raster.Recorder), for output.vector
    layout: dict = field(default_factory=dict)  # panel name -> labels.PanelLayout: where its text went

    @property
    def dropped_labels(self) -> dict[str, list[dict]]:
        """Per panel, the labels that found no place: {text, kind, reason}."""
        return {name: list(layout.dropped) for name, layout in self.layout.items() if layout.dropped}


def sample_rays(job: Job, cfg: Config, primary: Camera) -> RaySamples:
    """The primary camera's projection rays for the overlays and the sidecar."""
    _, tracer = job.scene()
    rays = cfg.overlay.rays
    if rays.sampling == "image":
        return overlay.trace_pixels(tracer, primary, overlay.grid_pixels(primary.width, primary.height, rays.grid))
    far = primary.frustum.far if not primary.frustum.infinite else \
        overlay.far_depth(primary, cfg.overlay.view_volume.far, job.bounds)
    return overlay.trace_far_plane(tracer, primary, rays.grid, far)


def render_frame(job: Job, k: int, timings: dict | None = None, views: dict[str, View] | None = None) -> Frame:
    """Render frame k of the sweep (pure function of the config and k);
    ``views``: frame k already traced (render_config)."""
    k = int(k)
    previous = job.frames[k - 1] if k > 0 else None
    return render_config(job, job.frames[k], k, previous, timings, views=views)


def trace_views(job: Job, cfg: Config, timings: dict | None = None, aovs=None) -> dict[str, View]:
    """What every panel of ``cfg`` traces: the primary's View with ``aovs``
    (default the config's), each observer's with depth too (the overlays'
    depth test), and each panel kind's own (``PanelKind.trace``)."""
    geometry, tracer = job.scene()
    cameras = frame_cameras(cfg)
    aovs = set(cfg.output.aovs if aovs is None else aovs)
    object_index = np.array([o.index for o in geometry.objects], np.int32)
    options = dict(samples=cfg.image.samples, seed=cfg.image.seed, ambient=cfg.scene.ambient,
                   refine=cfg.trace.refine, object_index=object_index, timings=timings)
    palette = job.palette()
    views = {"primary": render_view(tracer, cameras["primary"], palette, aovs=aovs, **options)}
    for name in cfg.panels:
        if name in cfg.cameras and name != "primary":
            views[name] = render_view(tracer, cameras[name], palette, aovs=aovs | {"depth"}, **options)
        elif name != "primary":
            own = panels.kind_of(cfg, name).trace(job, cfg, cameras, options)
            if own is not None:
                views[name] = own
    return views


def render_config(job: Job, cfg: Config, index: int, previous: Config | None = None,
                  timings: dict | None = None, record: bool = False,
                  views: dict[str, View] | None = None) -> Frame:
    """Render one frame's config with the job's scene. ``previous`` (the
    config of the frame before, if any) decides which matrix entries are
    highlighted as changed. The panels' marks are recorded for vector output
    when the config asks for it or ``record``. ``views``: what trace_views
    gives for a config with the same scene, cameras and image (one that
    differs only in what is drawn over them), else traced here."""
    _, tracer = job.scene()
    if job.ray_range is not None and cfg.overlay.rays.range is None:  # the sweep's colour scale
        rays = cfg.overlay.rays.model_copy(update={"range": job.ray_range})
        cfg = cfg.model_copy(update={"overlay": cfg.overlay.model_copy(update={"rays": rays})})
    raster.use_threads(tracer.threads)  # every stage keeps to the job's thread budget
    io.use_threads(tracer.threads)
    cameras = frame_cameras(cfg)
    primary = cameras["primary"]
    background = spaces.srgb_to_linear(cfg.scene.background)
    if views is None:
        views = trace_views(job, cfg, timings)
    clock = Clock(timings)
    with clock("overlay"):
        sampled = any(panels.kind_of(cfg, p).uses_samples for p in cfg.panels) and cfg.overlay.rays.show
        before = (previous.cameras["primary"].camera(cfg.image.width, cfg.image.height).clip_from_eye
                  if previous is not None else None)
        ctx = panels.FrameContext(
            job=job, cfg=cfg, cameras=cameras, views=views,
            samples=sample_rays(job, cfg, primary) if sampled else None,
            primary_image=views["primary"].over(background), background=background,
            size=compose.text_size_px(cfg.image.height, cfg.overlay.labels.size), bounds=job.bounds,
            far_depth=overlay.far_depth(primary, cfg.overlay.view_volume.far, job.bounds),
            matrix=(primary.clip_from_eye, before), matrix_panel=panels.matrix_panel(cfg))
        images, vectors, layouts = {}, [], {}
        record = record or bool(cfg.output.vector)
        for name in cfg.panels:
            rec = raster.Recorder() if record else None
            with raster.recording(rec) if rec is not None else nullcontext():
                img, layouts[name] = panels.kind_of(cfg, name).draw(ctx, name)
            if rec is not None:
                rec.finish(img)
                vectors.append(rec)
            images[name] = img
        image = panel_layout.layout([images[p] for p in cfg.panels], cfg.layout)
    return Frame(index, image, images, views, cameras, ctx.samples, vectors if record else None, layouts)


def frame_digits(frames: int) -> int:
    return max(4, len(str(frames - 1)))


def frame_files(job: Job, k: int) -> dict[str, str]:
    """Paths (relative to the output folder) of frame k's files; "frame" is
    written last and carries the frame's record, so it marks the frame done."""
    d = frame_digits(len(job.frames))
    cfg = job.config
    files = {}
    if cfg.output.panels == "separate":
        for name in cfg.panels:
            files[f"panel_{name}"] = f"panels/{name}/frame_{k:0{d}d}.png"
    for name in cfg.panels:
        files.update(panels.kind_of(cfg, name).files(cfg, name, f"{k:0{d}d}"))
    if any(panels.kind_of(cfg, p).writes_sidecar(cfg) for p in cfg.panels):
        files["sidecar"] = f"rays/frame_{k:0{d}d}.json"
    for fmt in cfg.output.vector:  # "vector" is the SVG (as before there was a PDF), "vector_pdf" the PDF
        files["vector" if fmt == "svg" else f"vector_{fmt}"] = f"vector/frame_{k:0{d}d}.{fmt}"
    files["frame"] = f"frames/frame_{k:0{d}d}.png"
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


#: Header keys (PNG text chunks, EXR attributes) every file of a frame carries.
DIGEST_KEY = "projrender:digest"
RECORD_KEY = "projrender:record"
CAMERA_KEY = "projrender:camera"


def camera_records(cameras: dict[str, Camera]) -> dict[str, dict]:
    """camera_record of each camera of a frame: what the manifest lists."""
    return {name: camera_record(cam) for name, cam in cameras.items()}


def frame_matrices(cfg: Config) -> dict[str, dict]:
    """Every camera's record (matrices included) of the frame whose config is
    ``cfg``, without rendering: the same numbers the manifest lists for it."""
    return camera_records(frame_cameras(cfg))


def load_frames(path: Path) -> list[Config]:
    """The validated config of every frame of the sweep in ``path``, without
    building the scene (for the numbers alone). Raises ConfigError."""
    path = Path(path)
    raw = dict(read_yaml(path))
    raw.setdefault("name", "projrender")
    base = validate(raw, source=str(path))
    return sweep.frame_configs(raw, base, source=str(path))


def frame_record(job: Job, frame: Frame) -> dict:
    """The frame's manifest entry: index, O, files, every camera (the files'
    sha256 are added by write_frame)."""
    return {"index": frame.index, "O": frame.cameras["primary"].O, "files": frame_files(job, frame.index),
            "cameras": camera_records(frame.cameras),
            "dropped_labels": frame.dropped_labels}


def write_frame(job: Job, frame: Frame, timings: dict | None = None) -> dict:
    """Write the frame's files atomically, the frame PNG (which carries the
    record and marks the frame done) last. Returns the manifest entry."""
    check_finite(frame)
    clock = Clock(timings)
    record = frame_record(job, frame)
    files = record["files"]
    out = job.out_dir
    cfg = job.config.output
    digest = job.digest
    with clock("write"):
        for name, panel in frame.panels.items():
            if f"panel_{name}" in files:
                head = {DIGEST_KEY: digest}
                if name in record["cameras"]:  # camera panels; ndc and depth panels have no camera of their own
                    head[CAMERA_KEY] = _dumps(record["cameras"][name])
                io.write_png(out / files[f"panel_{name}"], io.encode_srgb(panel, cfg.bit_depth), head)
        for name, view in frame.views.items():
            if f"aov_{name}" in files:
                channels, half = aov_channels(view, cfg.exr == "half")
                io.write_exr(out / files[f"aov_{name}"], channels,
                             {DIGEST_KEY: digest, CAMERA_KEY: _dumps(record["cameras"][name]),
                              "projrender:O": float(frame.cameras[name].O), "projrender:frame": frame.index},
                             half=half)
        if "sidecar" in files:
            geometry, _ = job.scene()
            frame_cfg = job.frames[frame.index]
            extra = {}
            for name in frame_cfg.panels:  # the numbers a panel shows (the depth chart's)
                extra.update(panels.kind_of(frame_cfg, name).sidecar(job, frame_cfg, frame.cameras["primary"],
                                                                      frame.samples))
            io.write_json(out / files["sidecar"], {
                "digest": digest,
                "frame": frame.index,
                "camera": "primary",
                "sampling": job.frames[frame.index].overlay.rays.sampling,
                "O": frame.cameras["primary"].O,
                "width": frame.cameras["primary"].width,
                "height": frame.cameras["primary"].height,
                "conventions": "pixel: raster (column, row), row 0 at the top, pixel centres at +0.5; "
                               "hit, near: world; distance: |hit - eye|; depth: -z_eye",
                "color": _color_record(job, frame_cfg),
                "rays": [] if frame.samples is None else frame.samples.records([o.name for o in geometry.objects]),
                "dropped_labels": frame.dropped_labels,
                **extra,
            })
        if frame.vectors is not None and ("vector" in files or "vector_pdf" in files):
            doc = vector.frame_document(frame.vectors, (job.config.image.height, job.config.image.width),
                                        job.config.layout, digest)
            if "vector" in files:
                io.write_text(out / files["vector"], vector.svg(doc))
            if "vector_pdf" in files:
                io.write_bytes(out / files["vector_pdf"], vector.pdf(doc))
        # every file but the frame PNG, as written: a file changed later no longer matches
        record["sha256"] = {key: io.sha256_file(out / rel) for key, rel in files.items() if key != "frame"}
        io.write_png(out / files["frame"], io.encode_srgb(frame.image, cfg.bit_depth),
                     {DIGEST_KEY: digest, RECORD_KEY: _dumps(record)})
    return record


def _color_record(job: Job, cfg: Config) -> dict:
    """What the rays' colours mean: the value, the colormap and the scale."""
    rays = cfg.overlay.rays
    if rays.color_by == "none":
        return {"by": "none"}
    scale = rays.range if rays.range is not None else job.ray_range
    if scale is None:  # the rays are not drawn
        return {"by": rays.color_by, "colormap": rays.colormap, "range": None, "range_from": "rays not shown"}
    rule = ("overlay.rays.range" if rays.range is not None else
            f"percentiles {overlay.RANGE_PERCENTILES[0]:g} and {overlay.RANGE_PERCENTILES[1]:g} of the sampled "
            f"values over the sweep")
    return {"by": rays.color_by, "colormap": rays.colormap, "range": [float(scale[0]), float(scale[1])],
            "range_from": rule}


def aov_channels(view: View, half: bool) -> tuple[dict[str, np.ndarray], tuple[str, ...]]:
    """EXR channels of a view: R G B A always (A is the coverage AOV), Z, N.X N.Y N.Z
    and id as computed (Z is 0 where nothing was hit); with ``half`` the colour and normals are 16-bit."""
    r, g, b = np.moveaxis(view.rgb, -1, 0)
    channels = {"R": r, "G": g, "B": b, "A": view.alpha}
    if view.depth is not None:
        channels["Z"] = np.where(np.isfinite(view.depth), view.depth, np.float32(0))  # 0: no hit, in the file
    if view.normal is not None:
        channels.update({"N.X": view.normal[..., 0], "N.Y": view.normal[..., 1], "N.Z": view.normal[..., 2]})
    if view.object_id is not None:
        channels["id"] = view.object_id.astype(np.float32)
    return channels, (("R", "G", "B", "A", "N.X", "N.Y", "N.Z") if half else ())


def _dumps(obj) -> str:
    return io.dumps(obj, sort_keys=True)


class NonFiniteColour(RuntimeError):
    """A rendered colour buffer holds NaN or inf (the PNG encoder would make it black)."""


def check_finite(frame: Frame) -> None:
    """Raise NonFiniteColour, naming the frame and panel, if any panel of
    ``frame`` has a NaN or inf (the composed image is copies of the panels
    on black: it holds nothing they do not)."""
    for name, pixels in frame.panels.items():
        bad = pixelops.nonfinite_pixels(pixels)
        if bad:
            raise NonFiniteColour(f"frame {frame.index}, panel {name}: {bad} non-finite pixels (NaN or inf) "
                                  f"in the colour buffer")
