"""Writing a frame: its files atomically, the frame PNG last, carrying the
frame's record (files, sha256 of every other file, every camera's matrices)
and the config digest, so that a frame on disk is done exactly when that
PNG reads back (docs/design.md, "Frames, files and determinism")."""

from __future__ import annotations

import numpy as np

from ..output.atomic import sha256_file
from ..output.document import frame_document
from ..output.formats import VECTORS
from ..output.images import write_exr, write_png
from ..output.jsonfile import dumps, write_json
from ..maths import spaces
from ..overlay.colours import RANGE_PERCENTILES, readable_stretch
from ..panels import kind_of
from ..views.view import Clock, View
from ..schema.config import Config
from ..overlay.vanishing import records as vanishing_records
from .jobs import Job
from .records import CAMERA_KEY, DIGEST_KEY, RECORD_KEY, camera_records, frame_files
from .renderer import Frame, encode_frame, panel_pixels

#: OpenEXR's camera space (ImfStandardAttributes.h, as RenderMan's) from
#: projrender's eye space: OpenEXR's is left-handed, x right, y up and +z
#: the viewing direction (points in front have z > 0), projrender's looks
#: down -z, so only z changes sign.
EXR_CAMERA_FROM_EYE = np.diag([1.0, 1.0, -1.0, 1.0])
#: OpenEXR's NDC (RenderMan's) from projrender's clip space: after the divide
#: by w, x runs from 0 at the picture's left edge to 1 at its right, y from 0
#: at the top edge to 1 at the bottom (x = (x_n + 1) / 2, y = (1 - y_n) / 2,
#: so raster column = x W, row = y H); z = (z_n + 1) / 2, 0 on the near plane
#: and 1 on the far plane (OpenEXR discards z); w is clip space's w.
EXR_NDC_FROM_CLIP = np.array([[0.5, 0.0, 0.0, 0.5],
                              [0.0, -0.5, 0.0, 0.5],
                              [0.0, 0.0, 0.5, 0.5],
                              [0.0, 0.0, 0.0, 1.0]])
#: The UINT object id of a pixel where nothing was hit: -1 as 32 bits.
OBJECT_ID_NONE = 0xFFFFFFFF

def frame_record(job: Job, frame: Frame) -> dict:
    """The frame's manifest entry: index, O, files, every camera (the files'
    sha256 are added by write_frame)."""
    record = {"index": frame.index, "O": frame.cameras["primary"].O,
              "files": frame_files(job.config, len(job.frames), frame.index),
              "cameras": camera_records(frame.cameras), "dropped_labels": frame.dropped_labels}
    cfg = job.frames[frame.index]
    if cfg.overlay.vanishing.show:  # every camera's vanishing points and horizon, exact
        directions = job.vanishing_directions(cfg)
        for name, cam in frame.cameras.items():
            record["cameras"][name].update(vanishing_records(cam.clip_from_world, directions,
                                                             cfg.overlay.vanishing.horizon_normal,
                                                             cam.width, cam.height))
    empty = [name for name in job.frames[frame.index].panels
             if name in frame.views and not frame.views[name].alpha.any()]
    if empty:
        record["empty_panels"] = empty  # panels that show no geometry: the sweep says so once
    if job.framing is not None and frame.index < len(job.framing):  # the framed observers' poses, as chosen
        record["framing"] = job.framing[frame.index]
    return record


def write_frame(job: Job, frame: Frame, timings: dict | None = None) -> dict:
    """Write the frame's files atomically, the frame PNG (which carries the
    record and marks the frame done) last. Returns the manifest entry."""
    clock = Clock(timings)
    record = frame_record(job, frame)
    files = record["files"]
    out = job.out_dir
    cfg = job.config.output
    digest = job.digest
    with clock("write"):
        encoded = encode_frame(frame, cfg.bit_depth)  # checks every part first: a NaN stops the frame here
        for name in frame.panels:
            if f"panel_{name}" in files:
                head = {DIGEST_KEY: digest}
                if name in record["cameras"]:  # camera panels; ndc and depth panels have no camera of their own
                    head[CAMERA_KEY] = _dumps(record["cameras"][name])
                write_png(out / files[f"panel_{name}"], panel_pixels(frame, encoded, name), head)
        for name, view in frame.views.items():
            if f"aov_{name}" in files:
                channels, half = aov_channels(view, cfg.exr == "half")
                write_exr(out / files[f"aov_{name}"], channels,
                             {DIGEST_KEY: digest, CAMERA_KEY: _dumps(record["cameras"][name]),
                              "projrender:O": float(frame.cameras[name].O), "projrender:frame": frame.index,
                              **exr_camera_attributes(frame.cameras[name].eye_from_world,
                                                      frame.cameras[name].clip_from_eye)},
                             half=half)
        if "sidecar" in files:
            geometry = job.geometry()
            frame_cfg = job.frames[frame.index]
            extra = {}
            for name in frame_cfg.panels:  # the numbers a panel shows (the depth chart's)
                extra.update(kind_of(frame_cfg, name).sidecar(job, frame_cfg, frame.cameras["primary"],
                                                                      frame.samples))
            write_json(out / files["sidecar"], {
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
                **({"vanishing_extensions": frame.extensions} if frame_cfg.overlay.vanishing.show else {}),
                **extra,
            })
        if frame.vectors is not None and job.config.output.vector:
            doc = frame_document(frame.vectors, (job.config.image.height, job.config.image.width),
                                 job.config.layout, digest, job.config.image.dpi, frame.strip)
            for fmt in job.config.output.vector:
                vector = VECTORS.get(fmt)
                vector.write(out / files[vector.record_key], doc)
        # every file but the frame PNG, as written: a file changed later no longer matches
        record["sha256"] = {key: sha256_file(out / rel) for key, rel in files.items() if key != "frame"}
        write_png(out / files["frame"], encoded,
                     {DIGEST_KEY: digest, RECORD_KEY: _dumps(record)})
    return record


def _color_record(job: Job, cfg: Config) -> dict:
    """What the rays' colours mean: the value, the colormap, the scale, and
    the stretch of the colormap the scale runs over (the colours with 3 : 1
    contrast against the panel's background: value lo is the colormap at
    colormap_stretch[0], hi at colormap_stretch[1])."""
    rays = cfg.overlay.rays
    if rays.color_by == "none":
        return {"by": "none"}
    scale = rays.range if rays.range is not None else job.ray_range
    if scale is None:  # the rays are not drawn
        return {"by": rays.color_by, "colormap": rays.colormap, "range": None, "range_from": "rays not shown"}
    rule = ("overlay.rays.range" if rays.range is not None else
            f"percentiles {RANGE_PERCENTILES[0]:g} and {RANGE_PERCENTILES[1]:g} of the sampled "
            f"values over the sweep")
    stretch = readable_stretch(rays.colormap, spaces.srgb_to_linear(np.asarray(cfg.scene.background, float)))
    return {"by": rays.color_by, "colormap": rays.colormap, "range": [float(scale[0]), float(scale[1])],
            "range_from": rule, "colormap_stretch": [float(stretch[0]), float(stretch[1])]}


def exr_camera_attributes(eye_from_world: np.ndarray, clip_from_eye: np.ndarray) -> dict[str, np.ndarray]:
    """OpenEXR's standard ``worldToCamera`` and ``worldToNDC`` of a camera from
    its (4, 4) float64 matrices, as (4, 4) float32 arrays (M44f) in OpenEXR's
    convention: a world point as the row [x y z 1] times the matrix (Imath's
    ``V3f * M44f``), so each is the transpose of a column-vector matrix:
    worldToCamera = (EXR_CAMERA_FROM_EYE @ eye_from_world).T and
    worldToNDC = (EXR_NDC_FROM_CLIP @ clip_from_eye @ eye_from_world).T, whose
    product is divided by its w (docs/reference/outputs.md)."""
    exr_camera_from_world = EXR_CAMERA_FROM_EYE @ eye_from_world
    exr_ndc_from_world = EXR_NDC_FROM_CLIP @ clip_from_eye @ eye_from_world
    return {"worldToCamera": exr_camera_from_world.T.astype(np.float32),
            "worldToNDC": exr_ndc_from_world.T.astype(np.float32)}


def aov_channels(view: View, half: bool) -> tuple[dict[str, np.ndarray], tuple[str, ...]]:
    """EXR channels of a view: R G B A always (A is the coverage AOV), Z, N.X N.Y N.Z
    and the object ids as computed (Z is 0 where nothing was hit), each (H, W); with
    ``half`` the colour and normals are 16-bit. The ids twice: ``id`` as float
    (-1 where nothing was hit) and ``objectid`` as uint32, OpenEXR's UINT pixel
    type under the Deep IDs specification's name for an object identifier
    (OBJECT_ID_NONE where nothing was hit: the 32 bits of the int32 -1)."""
    r, g, b = np.moveaxis(view.rgb, -1, 0)
    channels = {"R": r, "G": g, "B": b, "A": view.alpha}
    if view.depth is not None:
        channels["Z"] = np.where(np.isfinite(view.depth), view.depth, np.float32(0))  # 0: no hit, in the file
    if view.normal is not None:
        channels.update({"N.X": view.normal[..., 0], "N.Y": view.normal[..., 1], "N.Z": view.normal[..., 2]})
    if view.object_id is not None:
        channels["id"] = view.object_id.astype(np.float32)
        channels["objectid"] = np.where(view.object_id < 0, np.uint32(OBJECT_ID_NONE),
                                        np.maximum(view.object_id, 0).astype(np.uint32))
    return channels, (("R", "G", "B", "A", "N.X", "N.Y", "N.Z") if half else ())


def _dumps(obj) -> str:
    return dumps(obj, sort_keys=True)
