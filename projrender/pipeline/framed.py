"""Framed observers over a sweep: ``overlay.framing`` solved for every
camera with ``framing``, and each frame's config given the poses.

The lesson's scene points come from the scene tessellated for the cameras
that have a pose (the primary of every frame, the observers placed by
hand): what the framed observers are then placed to show. The poses are
written into every frame's camera (``eye``, ``target``, ``up``, ``near``,
``far``), so that the tessellation, the records and every panel use them
as if they had been given, and each is checked as a given pose would be.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..geometry.frame32 import vertex_samples
from ..geometry.scene import bounding_box, bounding_sphere, build_scene
from ..overlay import framing
from ..overlay.volume import far_depth
from ..schema.cameras import CameraConfig, camera_problem
from ..schema.config import Config
from ..schema.messages import with_source

#: The solve's stand-in clip range, in units of the distance (x and y in ndc do not depend on it).
SOLVE_NEAR, SOLVE_FAR = 1e-3, 1e3


def framed_names(cfg: Config) -> list[str]:
    return [name for name, c in cfg.cameras.items() if c.framing is not None]


def maker(c: CameraConfig, width: int, height: int):
    """make(eye, target, up, focus) -> the Camera of ``c`` at that pose (the solve's clip range)."""
    def make(eye, target, up, focus):
        pose = c.model_copy(update={"eye": tuple(map(float, eye)), "target": tuple(map(float, target)),
                                    "up": tuple(map(float, up)), "near": SOLVE_NEAR * focus,
                                    "far": SOLVE_FAR * focus})
        return pose.camera(width, height)
    return make


def frame_observers(base: Config, frames: list[Config], base_dir: Path, source: str = "", geometry=None) \
        -> tuple[Config, list[Config], list[dict] | None]:
    """(base, frames, records): the configs with every framed camera placed,
    and per frame {camera: its framing record} (None without framed cameras).
    ``geometry``: the scene as these frames would tessellate it, already
    built (a live state's, whose tessellation is pinned). ConfigError naming
    the camera when a pose cannot be used."""
    names = framed_names(base)
    if not names:
        return base, frames, None
    w, h = base.image.width, base.image.height
    primaries = [cfg.cameras["primary"].camera(w, h) for cfg in frames]
    if geometry is None:
        views = list(primaries) + [cfg.cameras[n].camera(w, h) for cfg in frames for n in cfg.panels
                                   if n in cfg.cameras and n != "primary" and cfg.cameras[n].framing is None]
        objects = [o.model_dump() for o in base.scene.objects]
        geometry = build_scene(objects, views, base_dir, pinned=base.pinned.tessellation)
    points = np.concatenate([vertex_samples(o.vertices) for o in geometry.objects]) if geometry.objects \
        else np.zeros((0, 3))
    box = bounding_box(geometry)
    corners = np.zeros((0, 3)) if box is None else \
        np.array([[x, y, z] for x in box[:, 0] for y in box[:, 1] for z in box[:, 2]])
    bounds = bounding_sphere(geometry)  # as Job.bounds: where the overlays draw an infinite view volume's far face
    records: list[dict] = [{} for _ in frames]
    for name in names:
        c = base.cameras[name]
        lessons = [framing.lesson(p, far_depth(p, cfg.overlay.view_volume.far, bounds), points,
                                  c.framing.fit, c.framing.eye_limit) for p, cfg in zip(primaries, frames)]
        closed = c.frustum is None and c.projection is None and c.near_scale == "focus"
        lens = framing.Lens(maker(c, w, h), closed, c.fov_y, w / h, c.O)
        poses = framing.solve(primaries, lessons, lens, c.azimuth, c.elevation, c.framing.margin,
                              c.framing.mode == "fixed", corners)
        for k, pose in enumerate(poses):
            record = pose.record()
            cam = _posed(frames[k].cameras[name], record)
            problem = camera_problem(cam, w, h)
            if problem:
                raise ConfigError(with_source(source, f"cameras.{name}.framing (frame {k}): the pose it chose "
                                                      f"cannot be used: {problem}"))
            records[k][name] = record | {"virtual_eye": eye_shown(primaries[k], cam.camera(w, h))}
    return base, placed(frames, records), records  # the base keeps the framing as written: the digest and manifest


def eye_shown(primary, observer) -> str:
    """How the observer's panel shows the primary's virtual eye: "marker" where
    it is in view, "arrow" (at the panel's edge) where it is not."""
    cop = primary.center_of_projection()
    if cop is None:
        return "arrow"
    clip = observer.clip_from_world @ np.append(cop, 1.0)
    return "marker" if clip[3] > 0 and abs(clip[0]) <= clip[3] and abs(clip[1]) <= clip[3] else "arrow"


#: Record keys that place a framed camera: the config keys they set.
PLACING = ("eye", "target", "up", "near", "far", "fov_y")


def _posed(camera: CameraConfig, record: dict) -> CameraConfig:
    """``camera`` at the pose a framing record gives (PLACING)."""
    return camera.model_copy(update={key: tuple(map(float, record[key])) if key in ("eye", "target", "up")
                                     else float(record[key]) for key in PLACING})


def _placed_frame(cfg: Config, record: dict) -> Config:
    """``cfg`` with each camera ``record`` names ({camera: framing record}) at its pose."""
    cams = dict(cfg.cameras)
    for name, r in record.items():
        cams[name] = _posed(cams[name], r)
    return cfg.model_copy(update={"cameras": cams})


def placed(frames: list[Config], records: list[dict] | None) -> list[Config]:
    """The frames with the framed cameras at the poses ``records`` give
    (``frame_observers``' third value, maybe from another process): nothing solved."""
    return frames if not records else [_placed_frame(cfg, r) for cfg, r in zip(frames, records)]


def placed_at(cfg: Config, records: list[dict] | None, u: float) -> Config:
    """``cfg`` (a config between frames, at sweep parameter u) with each framed
    camera at the pose interpolated linearly between the two frames around u
    (a frame's own pose at a frame): where a figure takes its cells."""
    if not records:
        return cfg
    n = len(records)
    p = min(max(u, 0.0), 1.0) * (n - 1)
    i = min(int(np.floor(p)), max(n - 2, 0))
    t = p - i if n > 1 else 0.0
    between = {}
    for name, a in records[i].items():
        b = records[min(i + 1, n - 1)][name]
        between[name] = {key: np.asarray(a[key], np.float64) if t == 0.0 else
                         np.asarray(a[key], np.float64) + t * (np.asarray(b[key], np.float64) -
                                                               np.asarray(a[key], np.float64)) for key in PLACING}
    return _placed_frame(cfg, between)
