"""Observers that frame the lesson by themselves (``framing`` on a camera).

What the lesson needs in view, per frame (``fitted``): the primary camera's
view volume (its eight corners, the far face where the overlays draw it),
its image plane, the scene points it sees, and its virtual eye while that is
at most ``eye_limit`` view-volume sizes away (farther, the panel draws the
eye as the arrow at its edge). An observer with ``framing`` looks at them
from ``azimuth`` and ``elevation`` degrees about the primary's view axis
(azimuth 0, elevation 0: from behind the primary, along its axis; azimuth
90: from its right; elevation 90: from above), from the nearest distance at
which every fitted point projects inside the panel's ndc square less the
margin, the target moved so that they are centred.

The virtual eye stays fitted while it is within ``eye_limit`` view-volume
sizes and the rest, framed with it, still fills EYE_FILL of the panel (so
that the rest fills it when the eye goes over to the arrow). No fitted
point comes nearer the observer than MIN_DEPTH_SHARE of its distance. Over a sweep (``solve``) the view direction and the target are
averaged over SMOOTH_FRAMES frames, the distance each frame needs is found
for them, and its logarithm replaced by its upper envelope of slope
MAX_LOG_STEP a frame: every frame still fits, the distance changes by at
most that factor a frame (second differences at most twice it) and turns
back only where what is fitted does. Where the distance cannot come nearer
(a lesson deep along the view: MIN_DEPTH_SHARE binds) the field of view is
narrowed until the lesson fills the panel, smoothed the same way.
``fixed``: one pose, the mean direction and the distance the worst frame
needs. Near and far are then set
per frame just inside and outside the fitted points' depths (near as far
out as it can be), far past the scene too.

The distance has a closed form for the usual observer (``fov_y``, no
oblique shear, ``near_scale: focus``): a point at (x, y) across the view
and s towards the observer from the target is inside the margin m when
D >= (1 - O) s + max(|x| / t_x, |y| / t_y) / (1 - m), t the tangents of the
half fields of view; any other lens is solved by bisection on the real
projection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry.frame32 import visible
from ..maths.camera import Camera
from .volume import near_plane_quad, view_volume, virtual_eye

#: What can be fitted, in the order a record lists it.
PARTS = ("view_volume", "image_plane", "scene", "virtual_eye")
#: Frames the view direction and the target are averaged over (odd), and the
#: largest change of log(distance) from one frame to the next.
SMOOTH_FRAMES = 9
MAX_LOG_STEP = 0.05
#: The virtual eye is fitted only while the rest, framed with it, still fills this share of the panel.
EYE_FILL = 0.7
#: No fitted point is nearer the observer than this share of its distance to the target (its near
#: plane must stay in front of them all, and a marker at the lens would cover the panel).
MIN_DEPTH_SHARE = 0.2
#: Near is this share of the nearest fitted depth, far this multiple of the farthest.
NEAR_SHARE, FAR_SHARE = 0.9, 1.1
#: Bisection steps for the distance, in a bracket [D, 2D] (relative precision 2^-STEPS).
STEPS = 40
#: Centring: the target moved to the middle of what it sees and the distance solved again until the
#: middle is this close to the panel's centre (ndc), at most CENTRING passes.
CENTRED, CENTRING, CENTRING_STEP = 1e-4, 60, 0.5


@dataclass
class Lesson:
    """What one frame asks an observer to show: world points (n, 3) and the
    parts they come from; ``eye``, the virtual eye (3,) when it may be fitted."""

    points: np.ndarray
    parts: list[str]
    eye: np.ndarray | None = None


@dataclass
class Pose:
    """A framed observer in one frame: its pose, clip range and field of view
    (degrees: the lens's, narrowed where the lesson is deep along the view),
    what it fits and how much of the panel that fills (the larger share of
    its width or height)."""

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    near: float
    far: float
    fov_y: float
    parts: list[str] = field(default_factory=list)
    fill: float = 0.0

    def record(self) -> dict:
        return {"eye": self.eye.tolist(), "target": self.target.tolist(), "up": self.up.tolist(),
                "fov_y": self.fov_y, "near": self.near, "far": self.far, "fitted": list(self.parts),
                "fill": self.fill}


def lesson(primary: Camera, far_depth: float, scene_points: np.ndarray, parts, eye_limit: float) -> Lesson:
    """The points frame ``primary`` asks to be in view. far_depth : where its
    view volume's far face is drawn (``volume.far_depth``); scene_points :
    (m, 3) world samples of the scene's vertices."""
    volume = view_volume(primary, far_depth)
    size = float(np.linalg.norm(volume.max(axis=0) - volume.min(axis=0)))
    chunks, used = [], []
    if "view_volume" in parts:
        chunks.append(volume)
        used.append("view_volume")
    if "image_plane" in parts:
        chunks.append(near_plane_quad(primary)[0])
        used.append("image_plane")
    if "scene" in parts and len(scene_points):
        seen = scene_points[visible(primary, scene_points, far_depth)[0]]
        if len(seen):
            chunks.append(seen)
            used.append("scene")
    cop, _ = virtual_eye(primary)
    near_enough = cop is not None and "virtual_eye" in parts and \
        float(np.linalg.norm(cop - volume.mean(axis=0))) <= eye_limit * size
    points = np.concatenate(chunks) if chunks else volume
    return Lesson(points, used, np.asarray(cop, np.float64) if near_enough else None)


def direction(primary: Camera, azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray]:
    """(the unit world direction from the target to the observer, its up):
    ``azimuth`` and ``elevation`` degrees about the primary's view axis."""
    right, up, back = primary.eye_from_world[:3, :3]  # the eye axes in world coordinates (rows)
    az, el = math.radians(azimuth), math.radians(elevation)
    level = math.cos(az) * back + math.sin(az) * right
    d = math.cos(el) * level + math.sin(el) * up
    u = -math.sin(el) * level + math.cos(el) * up  # up in the orbit: never along d, so any elevation works
    return d / np.linalg.norm(d), u / np.linalg.norm(u)


class Lens:
    """An observer's projection, for the solve: ``make(eye, target, up, focus)``
    builds its Camera; ``closed`` when the distance has the closed form
    (fov_y, no shear, near_scale focus: tangents ``tx``, ``ty``, blend ``O``)."""

    def __init__(self, make, closed: bool, fov_y: float, aspect: float, O: float):
        self.make, self.closed, self.O, self.fov_y = make, closed, float(O), fov_y
        self.ty = math.tan(math.radians(fov_y) / 2.0)
        self.tx = self.ty * aspect

    @staticmethod
    def basis(d: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The observer's right and up (world, unit) looking along -d (spaces.look_at's)."""
        right = np.cross(up, d)
        right /= np.linalg.norm(right)
        return right, np.cross(d, right)

    def ndc(self, target, d, up, distance, points) -> np.ndarray:
        """ndc (n, 2) of ``points`` seen from target + distance d (inf behind the observer)."""
        if self.closed:
            right, upv = self.basis(d, up)
            rel = points - target
            depth = distance - (1.0 - self.O) * (rel @ d)
            with np.errstate(divide="ignore", invalid="ignore"):
                out = np.c_[(rel @ right) / (self.tx * depth), (rel @ upv) / (self.ty * depth)]
            out[~(depth > 0)] = np.inf
            return out
        cam = self.make(target + distance * d, target, up, distance)
        clip = np.c_[points, np.ones(len(points))] @ cam.clip_from_world.T
        with np.errstate(divide="ignore", invalid="ignore"):
            out = clip[:, :2] / clip[:, 3:4]
        out[~(clip[:, 3] > 0)] = np.inf
        return out

    def need(self, target, d, up, points, margin: float, start: float = 1.0) -> float:
        """The least distance along ``d`` from ``target`` at which every point
        is inside [-(1 - margin), 1 - margin]²."""
        limit = 1.0 - margin
        toward = (points - target) @ d
        in_front = float(toward.max()) / (1.0 - MIN_DEPTH_SHARE)  # every point MIN_DEPTH_SHARE of D away or more
        if self.closed:
            right, upv = self.basis(d, up)
            rel = points - target
            across = np.maximum(np.abs(rel @ right) / self.tx, np.abs(rel @ upv) / self.ty) / limit
            return max(float(np.max((1.0 - self.O) * toward + across)), in_front)

        def fits(distance):
            return distance >= in_front and bool(np.all(np.abs(self.ndc(target, d, up, distance, points)) <= limit))

        lo, hi = 0.5 * max(start, 1e-9), max(start, 1e-9)
        while not fits(hi):
            lo, hi = hi, hi * 2.0
            if hi > 1e300:
                raise ValueError("no distance frames these points")
        while fits(lo) and lo > 1e-300:  # the bracket's lower end must not fit
            lo, hi = lo * 0.5, lo
        for _ in range(STEPS):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if fits(mid) else (mid, hi)
        return hi

    def centred(self, target, d, up, points, margin: float, start: float) -> tuple[np.ndarray, float]:
        """(target, distance): the target moved to the world point the middle of
        the points' ndc extent shows at the target's depth, the distance solved
        for it each time, until the middle is within CENTRED of the centre."""
        distance = self.need(target, d, up, points, margin, start)
        for _ in range(CENTRING):
            ndc = self.ndc(target, d, up, distance, points)
            mid = 0.5 * (ndc.min(axis=0) + ndc.max(axis=0))
            if np.abs(mid).max() <= CENTRED:
                break
            right, upv = self.basis(d, up)
            # the view's half-size at the target's depth is t x distance, whatever O (the focus is there);
            # half a step: points far nearer than the target move more than it (perspective)
            target = target + CENTRING_STEP * distance * (mid[0] * self.tx * right + mid[1] * self.ty * upv)
            distance = self.need(target, d, up, points, margin, distance)
        return target, distance

    def fill(self, target, d, up, distance, points) -> float:
        ndc = self.ndc(target, d, up, distance, points)
        return float(((ndc.max(axis=0) - ndc.min(axis=0)) / 2.0).max())

    def clip_range(self, target, d, up, distance, points, scene_corners) -> tuple[float, float]:
        """(near, far): just inside the nearest fitted depth, past the farthest fitted or scene depth."""
        depth = distance - (points - target) @ d
        far = float(depth.max())
        if len(scene_corners):
            far = max(far, float((distance - (scene_corners - target) @ d).max()))
        return max(NEAR_SHARE * float(depth.min()), 1e-6 * far), FAR_SHARE * far


def _moving_average(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average along axis 0, the window shrunk symmetrically at the ends."""
    n, half = len(values), width // 2
    out = np.empty_like(values, dtype=np.float64)
    for k in range(n):
        r = min(half, k, n - 1 - k)
        out[k] = values[k - r:k + r + 1].mean(axis=0)
    return out


def upper_envelope(log_distance: np.ndarray, step: float = MAX_LOG_STEP) -> np.ndarray:
    """The least sequence at or above ``log_distance`` (n,) whose first
    differences are at most ``step``: max over j of value_j - step |k - j|,
    by one pass each way (linear in the frames: a sweep may have 10,000)."""
    out = np.array(log_distance, dtype=np.float64)
    for k in range(1, len(out)):
        out[k] = max(out[k], out[k - 1] - step)
    for k in range(len(out) - 2, -1, -1):
        out[k] = max(out[k], out[k + 1] - step)
    return out


def _middle(points: np.ndarray) -> np.ndarray:
    """The centre of the bounding box of (n, 3) points."""
    return 0.5 * (points.min(axis=0) + points.max(axis=0))


def _fitted(lens: Lens, l: Lesson, d, up, margin: float, fixed: bool):
    """(points, eye fitted, their centred target or None): the lesson's points
    with the virtual eye if the rest, framed with it, still fills EYE_FILL. The
    target is solved only where a frame gets its own (not ``fixed``)."""
    if l.eye is not None:
        both = np.vstack([l.points, l.eye[None]])
        target, distance = lens.centred(_middle(both), d, up, both, margin, 1.0)
        if lens.fill(target, d, up, distance, l.points) >= EYE_FILL:
            return both, True, target
    if fixed:
        return l.points, False, None
    return l.points, False, lens.centred(_middle(l.points), d, up, l.points, margin, 1.0)[0]


def solve(primaries: list[Camera], lessons: list[Lesson], lens: Lens, azimuth: float, elevation: float,
          margin: float, fixed: bool, scene_corners: np.ndarray) -> list[Pose]:
    """Every frame's pose of one framed observer (see the module docstring)."""
    n = len(primaries)
    pairs = [direction(p, azimuth, elevation) for p in primaries]
    dirs, ups = np.array([d for d, _ in pairs]), np.array([u for _, u in pairs])
    if fixed:
        dirs = np.repeat(_unit(dirs.mean(axis=0))[None], n, axis=0)
        ups = np.repeat(_orthogonal(ups.mean(axis=0), dirs[0])[None], n, axis=0)
    elif n > 1:
        dirs = np.array([_unit(v) for v in _moving_average(dirs, SMOOTH_FRAMES)])
        ups = np.array([_orthogonal(u, d) for u, d in zip(_moving_average(ups, SMOOTH_FRAMES), dirs)])
    fitted = [_fitted(lens, l, d, u, margin, fixed) for l, d, u in zip(lessons, dirs, ups)]
    points = [p for p, _, _ in fitted]
    if fixed:
        every = np.concatenate(points)
        target, _ = lens.centred(_middle(every), dirs[0], ups[0], every, margin, 1.0)
        targets = np.repeat(target[None], n, axis=0)
        distances = np.full(n, max(lens.need(target, dirs[0], ups[0], p, margin) for p in points))
    else:
        raw = np.array([t for _, _, t in fitted])
        targets = _moving_average(raw, SMOOTH_FRAMES) if n > 1 else raw
        need = np.array([lens.need(t, d, u, p, margin) for p, t, d, u in zip(points, targets, dirs, ups)])
        distances = np.exp(upper_envelope(np.log(need))) if n > 1 else need
    ndc = [lens.ndc(t, d, u, dist, p) for p, t, d, u, dist in zip(points, targets, dirs, ups, distances)]
    fills = np.array([float(((x.max(axis=0) - x.min(axis=0)) / 2.0).max()) for x in ndc])
    zoom = np.ones(n)  # the share of the lens's tangents: the field of view narrowed where the distance
    if lens.closed:    # cannot come nearer (MIN_DEPTH_SHARE) and the lesson would fill less than it could
        want = np.minimum(np.array([np.abs(x).max() for x in ndc]) / (1.0 - margin), 1.0)  # farthest at the margin
        zoom = np.full(n, want.max()) if fixed else np.minimum(np.exp(upper_envelope(np.log(want))), 1.0)
    poses = []
    for l, (p, eye, _), t, d, u, dist, fill, z in zip(lessons, fitted, targets, dirs, ups, distances, fills, zoom):
        near, far = lens.clip_range(t, d, u, dist, p, scene_corners)
        fov = lens.fov_y if z == 1.0 else math.degrees(2.0 * math.atan(lens.ty * z))
        poses.append(Pose(t + dist * d, t, u, near, far, fov, list(l.parts) + (["virtual_eye"] if eye else []),
                          fill / z))
    return poses


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _orthogonal(u: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``u`` made orthogonal to the unit ``d`` and of unit length."""
    return _unit(u - (u @ d) * d)
