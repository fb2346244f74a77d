"""The primary camera's view volume, image plane and virtual eye in world space (docs/design.md).

Everything comes from the primary camera's matrices, so it holds for every
O, every frustum, shear and off-axis screen: the view volume is the eight
ndc corners (+-1, +-1, +-1) unprojected (at O = 1 a box); the near plane
carries the primary image; the virtual eye is the centre of projection,
d O / (1 - O) behind the camera, at infinity at O = 1 (then the direction of
projection: along the view axis, or tilted for an oblique shear), always
taken as the homogeneous null vector of the camera's matrix.
"""

from __future__ import annotations

import numpy as np

from ..maths import projection, spaces
from ..maths.camera import Camera

#: corner order of ``view_volume``: near (x-, y-), (x+, y-), (x+, y+), (x-, y+), then far
VOLUME_CORNERS_NDC = np.array([[x, y, z] for z in (-1.0, 1.0) for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1))],
                              dtype=np.float64)
VOLUME_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                         [0, 4], [1, 5], [2, 6], [3, 7]])
VOLUME_FACES = np.array([[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]])

def volume_points(camera: Camera, x_n, y_n, depth: float) -> np.ndarray:
    """World points of the rays through ndc (x_n, y_n) at eye depth ``depth``:
    the near point plus t = (depth - n) / (f - n) times the ray (depth is
    affine in t). (n,) arrays -> (n, 3) float64."""
    o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, np.float64))
    n = camera.frustum.near
    return o + ((depth - n) / (camera.ray_far - n)) * d


def view_volume(camera: Camera, far_depth: float | None = None) -> np.ndarray:
    """The eight corners of the view volume in world space, (8, 3) float64, in
    VOLUME_CORNERS_NDC order: world_from_clip of the ndc cube's corners. For
    far = inf the far face is drawn at eye depth ``far_depth``."""
    if not camera.frustum.infinite:
        return projection.unproject(camera.world_from_clip, VOLUME_CORNERS_NDC)
    near = volume_points(camera, VOLUME_CORNERS_NDC[:4, 0], VOLUME_CORNERS_NDC[:4, 1], camera.frustum.near)
    far = volume_points(camera, VOLUME_CORNERS_NDC[:4, 0], VOLUME_CORNERS_NDC[:4, 1], far_depth)
    return np.vstack([near, far])


def near_plane_quad(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The near-plane rectangle (4, 3) world, top-left first going clockwise on
    the image, and its texture coordinates (4, 2) (u right, v down)."""
    corners = volume_points(camera, np.array([-1.0, 1.0, 1.0, -1.0]), np.array([1.0, 1.0, -1.0, -1.0]),
                            camera.frustum.near)
    return corners, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def virtual_eye(camera: Camera) -> tuple[np.ndarray | None, np.ndarray]:
    """(centre of projection in world or None at infinity, the same centre as a
    homogeneous point: ``Camera.center_of_projection_h``, (4,), w = 0 and the
    direction of projection towards the viewer at infinity), for every camera
    kind (blended, oblique, off-axis). The finite centre is d O / (1 - O) behind
    the eye along the view axis (shifted sideways by an oblique shear)."""
    return camera.center_of_projection(), camera.center_of_projection_h()


def scene_far(primary: Camera, bounds) -> float:
    """Eye depth where an infinite view volume is cut for drawing: just past the scene."""
    if not primary.frustum.infinite:
        return primary.frustum.far
    centre, radius = bounds
    depth = -spaces.transform_points(primary.eye_from_world, centre[None])[0, 2]
    return max(2.0 * primary.frustum.near, depth + radius)


def far_depth(camera: Camera, view_volume_far: float | None, bounds) -> float:
    """Eye depth of the far face the overlays draw: ``overlay.view_volume.far``
    when set, else ``scene_far`` (the frustum's far, or just past the scene)."""
    return view_volume_far or scene_far(camera, bounds)


def virtual_eye_direction(clip_from_world: np.ndarray, cop, direction=None) -> np.ndarray:
    """Clip coordinates of the centre of projection seen by an observer, (4,).

    cop : the centre as a homogeneous point (4,) (``virtual_eye``'s second
    value: right for every camera, the direction of projection at infinity),
    or as a world point (3,), or None with ``direction`` (3,), the world
    direction in which it lies at infinity. x_c and y_c (before the divide)
    are the ndc direction in which a ray through the observer's image centre
    moves towards the centre of projection, behind the observer (w_c < 0) too.
    """
    if cop is None:
        if direction is None:
            raise ValueError("virtual_eye_direction: a centre at infinity needs its direction")
        h = np.append(direction, 0.0)
    else:
        cop = np.asarray(cop, dtype=np.float64)
        h = cop if cop.shape == (4,) else np.append(cop, 1.0)
    return clip_from_world @ h
