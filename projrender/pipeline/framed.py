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
from ..geometry.scene import build_scene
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
    if len(points):
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-9)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    else:
        centre, radius, corners = np.zeros(3), 1.0, np.zeros((0, 3))
    records: list[dict] = [{} for _ in frames]
    placed = [dict(cfg.cameras) for cfg in frames]
    for name in names:
        c = base.cameras[name]
        lessons = [framing.lesson(p, far_depth(p, cfg.overlay.view_volume.far, (centre, radius)), points,
                                  c.framing.fit, c.framing.eye_limit) for p, cfg in zip(primaries, frames)]
        closed = c.frustum is None and c.projection is None and c.near_scale == "focus"
        lens = framing.Lens(maker(c, w, h), closed, c.fov_y, w / h, c.O)
        poses = framing.solve(primaries, lessons, lens, c.azimuth, c.elevation, c.framing.margin,
                              c.framing.mode == "fixed", corners)
        for k, (cfg, pose) in enumerate(zip(frames, poses)):
            cam = cfg.cameras[name].model_copy(update={
                "eye": tuple(map(float, pose.eye)), "target": tuple(map(float, pose.target)),
                "up": tuple(map(float, pose.up)), "near": float(pose.near), "far": float(pose.far),
                **({"fov_y": float(pose.fov_y)} if lens.closed else {})})
            problem = camera_problem(cam, w, h)
            if problem:
                raise ConfigError(with_source(source, f"cameras.{name}.framing (frame {k}): the pose it chose "
                                                      f"cannot be used: {problem}"))
            placed[k][name] = cam
            records[k][name] = pose.record() | ({} if lens.closed else {"fov_y": c.fov_y}) | \
                {"virtual_eye": eye_shown(primaries[k], cam.camera(w, h))}
    frames = [cfg.model_copy(update={"cameras": cams}) for cfg, cams in zip(frames, placed)]
    return base, frames, records  # the base keeps the framing as written: the digest and manifest are of it


def eye_shown(primary, observer) -> str:
    """How the observer's panel shows the primary's virtual eye: "marker" where
    it is in view, "arrow" (at the panel's edge) where it is not."""
    cop = primary.center_of_projection()
    if cop is None:
        return "arrow"
    clip = observer.clip_from_world @ np.append(cop, 1.0)
    return "marker" if clip[3] > 0 and abs(clip[0]) <= clip[3] and abs(clip[1]) <= clip[3] else "arrow"


def placed(base: Config, frames: list[Config], records: list[dict] | None) -> tuple[Config, list[Config]]:
    """(base, frames) with the framed cameras at the poses ``records`` give
    (``frame_observers``' third value, from another process): nothing solved."""
    if not records:
        return base, frames
    out = []
    for cfg, record in zip(frames, records):
        cams = dict(cfg.cameras)
        for name, r in record.items():
            cams[name] = cams[name].model_copy(update={"eye": tuple(r["eye"]), "target": tuple(r["target"]),
                                                       "up": tuple(r["up"]), "near": r["near"], "far": r["far"],
                                                       "fov_y": r["fov_y"]})
        out.append(cfg.model_copy(update={"cameras": cams}))
    return base, out


#: Record keys that place a framed camera, and the config keys they set.
PLACING = ("eye", "target", "up", "near", "far", "fov_y")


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
    cams = dict(cfg.cameras)
    for name in records[i]:
        a, b = records[i][name], records[min(i + 1, n - 1)][name]
        value = {}
        for key in PLACING:
            x, y = np.asarray(a[key], np.float64), np.asarray(b[key], np.float64)
            v = x if t == 0.0 else x + t * (y - x)
            value[key] = tuple(map(float, v)) if v.ndim else float(v)
        cams[name] = cams[name].model_copy(update=value)
    return cfg.model_copy(update={"cameras": cams})
