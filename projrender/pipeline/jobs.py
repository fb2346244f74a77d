"""A job: a validated sweep (one config per frame), where it goes, and its
scene, built once per process: the geometry (tessellated for every camera
of the sweep) and the tracer. Everything a frame is rendered from that does
not change from frame to frame lives here."""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..drawing import arrange
from ..errors import ConfigError
from ..geometry.edges import CREASE_ANGLE_DEG, dominant_directions, edge_set
from ..geometry.frame32 import float32_frame, vertex_samples, visible
from ..geometry.meshfile import SceneError, mesh_file_problem
from ..geometry.scene import SceneGeometry, bounding_sphere, build_scene, world_from_object
from ..maths.camera import Camera
from ..overlay.colours import ray_values, sampled_range, value_range
from ..overlay.rays import RaySamples, grid_pixels, trace_far_plane, trace_pixels
from ..overlay.volume import far_depth, view_volume
from ..schema.config import Config, validate
from ..schema.schedule import frame_configs
from ..schema.messages import with_source
from ..schema.yamlfile import read_yaml
from ..tracing import make_tracer
from ..tracing.base import Tracer
from ..version import __version__
from .framed import frame_observers, placed
from .records import frame_cameras

log = logging.getLogger("projrender")

#: Frames sampled (evenly spread) for the sweep's default ray colour scale.
RANGE_FRAMES = 64


#: Shapes with a round side along their local y axis: ``auto`` adds that axis to the edge directions.
ROUND_SHAPES = ("cylinder", "cone", "capsule")


#: Job attributes computed from the geometry alone: a job that shares another's scene takes them too.
GEOMETRIC = ("edge_sets", "bounds", "_auto_directions")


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
    _geometry: tuple[SceneGeometry, np.ndarray] | None = field(default=None, repr=False)  # and the float32 origin
    _tracer: Tracer | None = field(default=None, repr=False)
    #: the sweep's label plan (pipeline.renderer.label_plan), or the job whose plan this one uses
    _label_plan: dict | None = field(default=None, repr=False)
    _auto_directions: list | None = field(default=None, repr=False)
    _plan_of: "Job | None" = field(default=None, repr=False)
    #: per frame, {camera: its framing record} of the framed observers (``framed``), or None
    framing: list | None = field(default=None, repr=False)

    @cached_property
    def digest(self) -> str:
        """Config digest plus what the loaders made of every object (vertices,
        faces and colour after building the scene, so the files a mesh file
        refers to, such as a glTF's external ``.bin``, count too): what the
        pixels depend on."""
        h = hashlib.sha256(self.config.digest().encode())
        h.update(__version__.encode())
        geometry = self.geometry()
        for o in geometry.objects:
            for array in (o.vertices, o.faces, o.color):
                a = np.ascontiguousarray(array)
                h.update(f"{a.dtype.str}{a.shape}".encode())
                h.update(a.tobytes())
        return h.hexdigest()

    def views(self) -> list[Camera]:
        """Every camera that renders a panel, in every frame (for tessellation)."""
        return [cam for cfg in self.frames for name, cam in frame_cameras(cfg).items() if name in cfg.panels]

    def geometry(self) -> SceneGeometry:
        """The scene in world space and its warnings, built once per process
        (with the float32 frame the tracer will use: its warnings too)."""
        if self._geometry is None:
            objects = [o.model_dump() for o in self.config.scene.objects]
            views = self.views()
            geometry = build_scene(objects, views, self.base_dir, max_triangles=self.config.limits.triangles,
                                   pinned=self.config.pinned.tessellation)
            origin = self.config.pinned.origin
            self._geometry = (geometry, float32_frame(geometry, views) if origin is None
                              else np.asarray(origin, np.float64))
        return self._geometry[0]

    @property
    def frame_origin(self) -> np.ndarray:
        """The origin (3,) float64 of the float32 frame the tracer works in (``geometry.frame32``)."""
        self.geometry()
        return self._geometry[1]

    def tracer(self) -> Tracer:
        """The scene's tracer (``trace.backend``), built once per process on first use."""
        if self._tracer is None:
            geometry = self.geometry()
            self._tracer = make_tracer(self.config.trace.backend, [(o.vertices, o.faces) for o in geometry.objects],
                                       threads=self.threads, origin=self._geometry[1])
        return self._tracer

    def scene(self) -> tuple[SceneGeometry, Tracer]:
        """(geometry(), tracer())."""
        return self.geometry(), self.tracer()

    def share_scene(self, other: "Job") -> None:
        """Use ``other``'s geometry, tracer and label plan (a job of the same
        objects and cameras, differing only in what is drawn over them: its
        labels go where ``other``'s do)."""
        other.geometry()
        self._geometry, self._tracer = other._geometry, other.tracer()
        self._plan_of = other._plan_of or other
        for name in GEOMETRIC:  # what is computed from the geometry alone, if other has it already
            if name in other.__dict__:
                self.__dict__[name] = other.__dict__[name]

    @cached_property
    def edge_sets(self) -> list:
        """Every object's edges with their creases (``geometry.edges``), once per process."""
        return [edge_set(o.vertices, o.faces, CREASE_ANGLE_DEG) for o in self.geometry().objects]

    def vanishing_directions(self, cfg: Config) -> list[np.ndarray]:
        """The unit world directions ``overlay.vanishing`` shows: as listed, or
        ``auto``, the scene's dominant edge directions (at most three)."""
        asked = cfg.overlay.vanishing.directions
        if asked == "auto":
            if self._auto_directions is None:
                self._auto_directions = dominant_directions(self.edge_sets, axes=self._round_axes())
            return self._auto_directions
        return [np.asarray(d, np.float64) / np.linalg.norm(d) for d in asked]

    def _round_axes(self) -> list:
        """(axis, weight) of every cylinder, cone and capsule: their local y
        axis turned by ``rotate``, weighted by twice their height (the two
        outlines along it)."""
        out = []
        for obj in self.config.scene.objects:
            o = obj.model_dump()
            if o.get("shape") in ROUND_SHAPES:
                turn = world_from_object((0.0, 0.0, 0.0), o.get("rotate") or (0, 0, 0), o.get("scale") or 1.0)
                out.append((turn[:3, :3] @ np.array([0.0, 1.0, 0.0]), 2.0 * float(o.get("height") or 1.0)))
        return out

    @cached_property
    def bounds(self) -> tuple[np.ndarray, float]:
        """Bounding sphere (centre (3,), radius) of the scene's geometry (once per process)."""
        return bounding_sphere(self.geometry())

    @cached_property
    def ray_range(self) -> tuple[float, float] | None:
        """The default colour scale of the rays (``overlay.rays.range`` unset,
        ``color_by`` set): the robust percentiles (``overlay.colours.sampled_range``)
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
            values.append(ray_values(samples, rays.color_by, primary)[samples.mask])
        first = frame_cameras(self.frames[0])["primary"]
        return sampled_range(np.concatenate(values), value_range(first, *self.bounds, rays.color_by))

    def palette(self) -> np.ndarray:
        """Linear RGB per geometry id, (k, 3) float32."""
        geometry = self.geometry()
        return np.array([o.color for o in geometry.objects], dtype=np.float32).reshape(-1, 3)


def load_job(path: Path, out_dir: Path | None = None, threads: int | None = None) -> Job:
    """Validate a config file completely (every frame, every mesh file) before
    anything is written; the scene's tracer uses ``threads`` (default: every
    core). Raises ConfigError naming the file or key."""
    path = Path(path)
    return job_from_dict(read_yaml(path), out_dir, path.parent, str(path), threads)


def job_from_dict(raw: dict, out_dir: Path | None = None, base_dir: Path = Path("."),
                  source: str = "", threads: int | None = None, scene_of: Job | None = None,
                  built: tuple = (), framing: list | None = None) -> Job:
    """A Job from a config mapping (what the YAML file holds); mesh paths are
    relative to ``base_dir``. Builds the scene's geometry, so every error comes
    first (the tracer waits for the first trace), or takes ``scene_of``'s (another job of the same objects and cameras,
    differing only in what is drawn over them: built once, not again), or
    ``built`` (another process's ``Job._geometry``, shipped to a worker: no
    mesh file is read) with ``framing`` (its ``Job.framing``: the framed
    observers' poses, not solved again). Framed observers are placed
    (``framed.frame_observers``) before the scene is built for them."""
    raw = dict(raw)
    raw.setdefault("name", "projrender")
    base = validate(raw, source=source)
    frames = frame_configs(raw, base, source=source)
    if base.figure is not None:
        try:
            arrange.figure_plan(base)  # the sheet has room for its frames
        except arrange.FigureTooSmall as exc:
            raise ConfigError(with_source(source, str(exc))) from None
    base_dir = Path(base_dir)
    if built:
        frames = placed(frames, framing)
        return Job(base, frames, Path(out_dir), base_dir, source, raw, threads, _geometry=tuple(built),
                   framing=framing)
    for i, obj in enumerate(base.scene.objects):
        mesh = getattr(obj, "mesh", None)
        problem = mesh and mesh_file_problem(base_dir / mesh)
        if problem:
            raise ConfigError(with_source(source, f"scene.objects[{i}].mesh: {problem}"))
    out = Path(out_dir) if out_dir is not None else Path(base.output.dir or f"outputs/{base.name}")
    try:
        base, frames, framing = frame_observers(base, frames, base_dir, source)
    except SceneError as exc:
        raise ConfigError(with_source(source, str(exc))) from None
    job = Job(base, frames, out, base_dir, source, raw, threads, framing=framing)
    if scene_of is not None:
        job.share_scene(scene_of)
    try:
        job.geometry()
    except SceneError as exc:
        raise ConfigError(with_source(source, str(exc))) from None
    for problem in observer_problems(job):
        log.warning(problem)
    return job


#: A far plane is suggested this much beyond what it must reach.
FAR_MARGIN = 1.1


def observer_problems(job: Job) -> list[str]:
    """One line per observer whose far plane cuts the primary camera's drawn
    view volume (or leaves the whole scene beyond it) in some frames, naming
    the frames and the far plane that would reach, and one per observer
    placed by hand that sees no vertex of the scene (FRAME_SAMPLES a mesh) in
    some frames: such a panel shows a cut volume, or nothing, and says
    nothing itself."""
    cut: dict[str, list] = {}
    blind: dict[str, list[int]] = {}
    centre, radius = job.bounds
    objects = job.geometry().objects
    points = np.concatenate([vertex_samples(o.vertices) for o in objects]) if objects else None
    for k, cfg in enumerate(job.frames):
        cameras = frame_cameras(cfg)
        primary = cameras["primary"]
        corners = view_volume(primary, far_depth(primary, cfg.overlay.view_volume.far, job.bounds))
        for name in cfg.panels:
            cam = cameras.get(name)
            if name == "primary" or cam is None:
                continue
            if points is not None and cfg.cameras[name].framing is None and not visible(cam, points)[0].any():
                blind.setdefault(name, []).append(k)
            if cam.frustum.infinite:
                continue
            depths = -(corners @ cam.eye_from_world[2, :3] + cam.eye_from_world[2, 3])
            scene = -(centre @ cam.eye_from_world[2, :3] + cam.eye_from_world[2, 3]) - radius
            reach = max(float(depths.max()), float(scene) + 2 * radius if scene > cam.frustum.far else 0.0)
            if reach > cam.frustum.far:
                cut.setdefault(name, []).append((k, reach, cam.frustum.far))
    out = []
    for name, hits in cut.items():
        ks = [k for k, _, _ in hits]
        need = max(r for _, r, _ in hits)
        out.append(f"cameras.{name}.far: {hits[0][2]:g} cuts the primary camera's view volume (or the scene) "
                   f"in {len(ks)} of {len(job.frames)} frames ({frame_ranges(ks)}); the panel shows it cut; "
                   f"give far: {need * FAR_MARGIN:.3g} or more")
    for name, ks in blind.items():
        out.append(f"cameras.{name}: sees none of the scene in {len(ks)} of {len(job.frames)} frames "
                   f"({frame_ranges(ks)}): the panel shows the background only; turn it towards the scene, or "
                   f"give it framing: auto")
    return out


def frame_ranges(ks: list[int]) -> str:
    """"0-3, 7, 9-12" of sorted frame indices."""
    out, start = [], None
    for i, k in enumerate(ks):
        start = k if start is None else start
        if i == len(ks) - 1 or ks[i + 1] != k + 1:
            out.append(str(start) if start == k else f"{start}-{k}")
            start = None
    return ", ".join(out)


def load_frames(path: Path) -> list[Config]:
    """The validated config of every frame of the sweep in ``path``, without
    building the scene (for the numbers alone). Raises ConfigError."""
    path = Path(path)
    raw = dict(read_yaml(path))
    raw.setdefault("name", "projrender")
    base = validate(raw, source=str(path))
    return frame_configs(raw, base, source=str(path))


def sample_rays(job: Job, cfg: Config, primary: Camera) -> RaySamples:
    """The primary camera's projection rays for the overlays and the sidecar."""
    tracer = job.tracer()
    rays = cfg.overlay.rays
    if rays.sampling == "image":
        return trace_pixels(tracer, primary, grid_pixels(primary.width, primary.height, rays.grid))
    far = primary.frustum.far if not primary.frustum.infinite else \
        far_depth(primary, cfg.overlay.view_volume.far, job.bounds)
    return trace_far_plane(tracer, primary, rays.grid, far)
