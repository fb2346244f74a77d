"""The float32 frame Embree traces in (docs/design.md, "Precision", and S01, S17).

Float32 resolves a coordinate to about 6e-8 of its magnitude, so the
precision of a hit depends on its distance from the frame's origin. The
origin is chosen where the cameras look, and what no camera sees does not
pull it away; what the cameras see that float32 cannot place to a tenth of
a pixel in that frame is named in a warning.
"""

from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from ..maths import spaces
from ..maths.camera import Camera
from .scene import SceneGeometry, bbox_centre

log = logging.getLogger("projrender")

#: Vertices per object (an even stride through its list) tested against each
#: view when choosing the float32 frame: enough to find what a camera sees,
#: and the cost stays linear in views rather than in triangles.
FRAME_SAMPLES = 4096
#: Largest float32 spacing of the rebased coordinates, in pixels at the
#: point, tolerated for geometry a camera sees (or a camera's own rays).
FLOAT32_PRECISION_PX = 0.1
#: Largest float32 (Embree skips triangles with a vertex beyond it).
FLOAT32_MAX = float(np.finfo(np.float32).max)


def vertex_samples(vertices: np.ndarray) -> np.ndarray:
    """At most FRAME_SAMPLES of (v, 3) vertices, an even stride through them."""
    return vertices[:: max(1, -(-len(vertices) // FRAME_SAMPLES))]


def visible(cam: Camera, points: np.ndarray, far_depth: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which of (n, 3) world points are inside the view volume of ``cam`` (its
    far face at eye depth ``far_depth`` when the frustum has none), and their
    eye depths. Returns (mask (n,), depth (n,))."""
    eye = spaces.homogeneous(cam.eye_from_world, points)[:, :3]
    clip = spaces.homogeneous(cam.clip_from_eye, eye)
    depth, w = -eye[:, 2], clip[:, 3]
    fr = cam.frustum
    far = far_depth if fr.infinite and far_depth is not None else fr.far
    inside = (depth >= fr.near) & (depth <= far) & (w > 0)
    inside &= (np.abs(clip[:, 0]) <= w) & (np.abs(clip[:, 1]) <= w)
    return inside, depth


def float32_frame(geometry: SceneGeometry, views: Sequence[Camera]) -> np.ndarray:
    """The origin (3,) float64 of the float32 frame Embree traces in, chosen
    so that what the cameras see is precise; warns (log and
    ``geometry.warnings``) about what is not.

    Float32 resolves a coordinate to about 6e-8 of its magnitude, so the
    precision of a hit depends on its distance from the frame's origin. The
    origin is the centre of the bounding box of the geometry inside the view
    volume of at least one view (tested on up to FRAME_SAMPLES vertices per
    object, in float64, for every camera of every frame in ``views``): what no
    camera sees (a far-away object outside every view) does not pull it away.
    If no vertex is inside any view (the camera looks between a large plane's
    corners, or at nothing), it is the first view's eye, where the rays start.

    The warning: for each object a camera sees, the float32 spacing at the
    larger of |point - origin| and |camera's near-plane centre - origin| (the
    rays start there) is converted into pixels at the point's depth
    (``Camera.pixels_per_unit``); above FLOAT32_PRECISION_PX the object is
    named. Objects far apart that the cameras see together cannot all be
    precise in one float32 frame. Objects with vertices beyond float32's
    range from the origin (not rendered) are named too.
    """
    views = list(views)
    objects = geometry.objects
    if not objects:
        return np.zeros(3)
    samples = [vertex_samples(o.vertices) for o in objects]
    points = np.concatenate(samples)  # (n, 3), every object's samples
    owner = np.repeat(np.arange(len(objects)), [len(p) for p in samples])  # (n,) object index
    seen = []  # per view that sees something: (view, indices into points, depths)
    any_view = np.zeros(len(points), bool)  # the points some view sees
    with np.errstate(over="ignore", invalid="ignore"):  # a point that overflows is not inside any view
        for cam in views:
            mask, depth = visible(cam, points)
            if mask.any():
                seen.append((cam, np.flatnonzero(mask), depth[mask]))
                any_view |= mask
    if seen:
        origin = bbox_centre(points[any_view])
    else:  # nothing seen: precise rays at least (and large triangles around the camera)
        origin = views[0].eye if views else bbox_centre(points)
    worst = np.zeros(len(objects))  # per object: float32 spacing in pixels where a camera sees it
    with np.errstate(over="ignore", invalid="ignore"):
        far = np.abs(points - origin).max(axis=1)  # each point's largest coordinate from the origin
        for cam, idx, depth in seen:
            start = cam.plane_bases[0][0]  # the near-plane centre: where the camera's rays start
            reach = np.maximum(far[idx], np.abs(start - origin).max())
            px = np.spacing(reach.astype(np.float32)).astype(np.float64) * cam.pixels_per_unit(depth)
            np.maximum.at(worst, owner[idx], np.where(np.isfinite(px), px, np.inf))  # beyond float32: inf
    for obj, bad in zip(objects, worst):
        with np.errstate(over="ignore", invalid="ignore"):
            lost = ~(np.abs(obj.vertices - origin) <= FLOAT32_MAX).all(axis=1)
        messages = []
        if lost.any():
            messages.append(f"{obj.name}: {int(lost.sum())} of {len(lost)} vertices are beyond float32's range "
                            f"(3.4e38) from what the cameras see; their triangles are not rendered")
        if bad > FLOAT32_PRECISION_PX:
            messages.append(f"{obj.name}: float32 resolves it only to {bad:.2g} px where a camera sees it "
                            f"(limit {FLOAT32_PRECISION_PX} px): the cameras see objects too far apart for one "
                            f"float32 frame; move them closer or keep the far ones out of view")
        for message in messages:
            geometry.warnings.append(message)
            log.warning(message)
    return origin
