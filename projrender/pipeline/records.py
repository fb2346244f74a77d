"""What a frame's files are called and what its record says: the paths of
its files (the frame PNG last, the one that marks it done), every camera's
matrices, and the header keys every file of a frame carries."""

from __future__ import annotations

import numpy as np

from ..maths.camera import Camera
from ..maths.projection import center_of_projection, center_of_projection_h
from ..panels import kind_of
from ..output.formats import VECTORS
from ..schema.config import Config

#: Header keys (PNG text chunks, EXR attributes) every file of a frame carries.
DIGEST_KEY = "projrender:digest"
RECORD_KEY = "projrender:record"
CAMERA_KEY = "projrender:camera"


def frame_cameras(cfg: Config) -> dict[str, Camera]:
    return {name: c.camera(cfg.image.width, cfg.image.height) for name, c in cfg.cameras.items()}


def json_matrix(m: np.ndarray) -> list:
    """A (4, 4) matrix as nested lists of Python floats."""
    return [[float(x) for x in row] for row in m]


def projection_record(clip_from_eye: np.ndarray, clip_from_space: np.ndarray, O: float, focus: float,
                      near_scale: str, back=(0.0, 0.0, 1.0)) -> dict:
    """What a record says of a projection: O, focus, near_scale, clip_from_eye
    (4x4 lists) and the centre of projection in the space ``clip_from_space``
    maps from (eye or world): ``center_of_projection`` the point (null at
    O = 1) and ``center_of_projection_h`` the homogeneous point [x, y, z, w]
    (``projection.center_of_projection_h``: unit length, w = 0 and the
    direction of projection towards the viewer at infinity). back : (3,) the
    camera's back axis in that space (default eye space's +z), which orients
    the direction only where the matrix cannot (O = 1 with far = inf)."""
    cop = center_of_projection(clip_from_space)
    cop_h = center_of_projection_h(clip_from_space, back=back)
    return {"O": O, "focus": focus, "near_scale": near_scale, "clip_from_eye": json_matrix(clip_from_eye),
            "center_of_projection": None if cop is None else cop.tolist(),
            "center_of_projection_h": [float(x) for x in cop_h]}


def camera_record(cam: Camera) -> dict:
    """What the manifest says of a camera: enough to check pixels against
    numbers (its projection's record, the centre in world space, its pose
    and its resolution)."""
    return {"width": cam.width, "height": cam.height, "eye_from_world": cam.eye_from_world.tolist(),
            **projection_record(cam.clip_from_eye, cam.clip_from_world, cam.O, cam.focus, cam.near_scale,
                                back=cam.world_from_eye[:3, 2])}


def camera_records(cameras: dict[str, Camera]) -> dict[str, dict]:
    """camera_record of each camera of a frame: what the manifest lists."""
    return {name: camera_record(cam) for name, cam in cameras.items()}


def frame_matrices(cfg: Config) -> dict[str, dict]:
    """Every camera's record (matrices included) of the frame whose config is
    ``cfg``, without rendering: the same numbers the manifest lists for it."""
    return camera_records(frame_cameras(cfg))


def frame_digits(frames: int) -> int:
    return max(4, len(str(frames - 1)))


def frame_files(cfg: Config, count: int, k: int) -> dict[str, str]:
    """Paths (relative to the output folder) of frame k's files in a sweep of
    ``count`` frames with base config ``cfg``; "frame" is written last and
    carries the frame's record, so it marks the frame done."""
    d = frame_digits(count)
    files = {}
    if cfg.output.panels == "separate":
        for name in cfg.panels:
            files[f"panel_{name}"] = f"panels/{name}/frame_{k:0{d}d}.png"
    for name in cfg.panels:
        files.update(kind_of(cfg, name).files(cfg, name, f"{k:0{d}d}"))
    if any(kind_of(cfg, p).writes_sidecar(cfg) for p in cfg.panels):
        files["sidecar"] = f"rays/frame_{k:0{d}d}.json"
    for fmt in cfg.output.vector:
        files[VECTORS.get(fmt).record_key] = f"vector/frame_{k:0{d}d}{VECTORS.get(fmt).suffix}"
    files["frame"] = f"frames/frame_{k:0{d}d}.png"
    return files
