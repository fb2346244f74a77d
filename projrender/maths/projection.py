"""The projection family P(O): perspective, orthographic and their blend (docs/design.md, "The projection family").

All matrices are clip_from_eye, 4x4 float64, OpenGL conventions (eye looks
down -z; ndc z = -1 on the near plane, +1 on the far plane).

The report's blend P(O) = (1 - O) P_p + O P_o silently assumes a focus
distance of one scene unit: its w_c = (1 - O)(-z_e) + O adds a length to a
pure number. projrender blends in units of the focus distance d,

    P(O) = (1 - O) * P_p / d + O * P_o,

so both terms give w_c = 1 on the plane z_e = -d, the picture does not depend
on the scene's unit, and d = 1 is the report's matrix exactly. The report
prints the fourth row as (0, 0, -O, O); the blend of (0, 0, -1, 0) and
(0, 0, 0, 1) is (0, 0, O - 1, O) (erratum, with d = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from .tolerances import COP_AT_INFINITY_TOLERANCE, RECTANGLE_TOLERANCE

NEAR_SCALE_MODES = ("none", "ease5", "focus")


@dataclass(frozen=True)
class Frustum:
    """A view volume given at the near plane: x in [left, right], y in
    [bottom, top] at z_e = -near; the far plane at z_e = -far (may be inf).
    Asymmetric (off-axis) frusta are the general case, not a special one."""

    left: float
    right: float
    bottom: float
    top: float
    near: float
    far: float

    def __post_init__(self):
        if not self.near > 0.0:
            raise ValueError(f"near must be > 0, got {self.near}")
        if not self.far > self.near:
            raise ValueError(f"far must be > near ({self.near}), got {self.far}")
        if not self.right > self.left:
            raise ValueError(f"frustum right ({self.right}) must be > left ({self.left})")
        if not self.top > self.bottom:
            raise ValueError(f"frustum top ({self.top}) must be > bottom ({self.bottom})")

    @classmethod
    def from_fov(cls, fov_y_deg: float, aspect: float, near: float, far: float) -> "Frustum":
        """Symmetric frustum: t = n tan(fov_y / 2), r = t * aspect (aspect = W / H)."""
        if not 0.0 < fov_y_deg < 180.0:
            raise ValueError(f"fov_y must be in (0, 180) degrees, got {fov_y_deg}")
        top = near * math.tan(math.radians(fov_y_deg) / 2.0)
        right = top * aspect
        return cls(-right, right, -top, top, near, far)

    @property
    def infinite(self) -> bool:
        return math.isinf(self.far)

    def scaled(self, s: float) -> "Frustum":
        """The near-plane rectangle scaled by s about the axis (l, r, b, t times s)."""
        return replace(self, left=self.left * s, right=self.right * s,
                       bottom=self.bottom * s, top=self.top * s)


def perspective(fr: Frustum) -> np.ndarray:
    """P_p, report eq. (4); for far = inf the limit matrix (row 3: 0, 0, -1, -2n).

    Returns (4, 4) float64 clip_from_eye with w_c = -z_e.
    """
    l, r, b, t, n, f = fr.left, fr.right, fr.bottom, fr.top, fr.near, fr.far
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * n / (r - l)
    m[0, 2] = (r + l) / (r - l)
    m[1, 1] = 2.0 * n / (t - b)
    m[1, 2] = (t + b) / (t - b)
    if fr.infinite:
        m[2, 2], m[2, 3] = -1.0, -2.0 * n
    else:
        m[2, 2] = -(f + n) / (f - n)
        m[2, 3] = -2.0 * f * n / (f - n)
    m[3, 2] = -1.0
    return m


def orthographic(fr: Frustum) -> np.ndarray:
    """P_o, report eq. (5); for far = inf the limit matrix (row 3: 0, 0, 0, -1),
    which is singular: every depth maps to z_n = -1.

    Returns (4, 4) float64 clip_from_eye with w_c = 1.
    """
    l, r, b, t, n, f = fr.left, fr.right, fr.bottom, fr.top, fr.near, fr.far
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 / (r - l)
    m[0, 3] = -(r + l) / (r - l)
    m[1, 1] = 2.0 / (t - b)
    m[1, 3] = -(t + b) / (t - b)
    if fr.infinite:
        m[2, 3] = -1.0
    else:
        m[2, 2] = -2.0 / (f - n)
        m[2, 3] = -(f + n) / (f - n)
    m[3, 3] = 1.0
    return m


def near_plane_scale(mode: str, O: float, focus: float, near: float) -> float:
    """s(O), the factor on l, r, b, t before both matrices are built.

    none  : s = 1
    ease5 : s = 1 + (d/n - 1) O^5     (the report's easing)
    focus : s = 1 + (d/n - 1) O       (exact: the plane z_e = -d keeps its
                                       image size for every O)
    """
    k = focus / near - 1.0
    if mode == "none":
        return 1.0
    if mode == "ease5":
        return 1.0 + k * O ** 5
    if mode == "focus":
        return 1.0 + k * O
    raise ValueError(f"near_scale must be one of {', '.join(NEAR_SCALE_MODES)}, got {mode!r}")


def blended(fr: Frustum, O: float, focus: float, near_scale: str = "focus") -> np.ndarray:
    """P(O) = (1 - O) P_p(s fr) / d + O P_o(s fr), the unit-invariant blend.

    fr : the frustum at O = 0; O in [0, 1]; focus : d > 0, in scene units.
    Returns (4, 4) float64 clip_from_eye. P(0) = P_p / d (the same ndc as
    P_p), P(1) = P_o(s fr) exactly, and w_c = (1 - O)(-z_e)/d + O > 0 beyond
    the near plane. With d = 1 and near_scale='none' this is the report's
    element-wise blend with its fourth row corrected to (0, 0, O - 1, O).

    >>> fr = Frustum.from_fov(40.0, 1.5, near=0.5, far=30.0)
    >>> bool(np.array_equal(blended(fr, 0.0, focus=4.0), perspective(fr) / 4.0))   # P(0) = P_p / d
    True
    >>> bool(np.array_equal(blended(fr, 1.0, 4.0, "none"), orthographic(fr)))      # P(1) = P_o
    True
    >>> blended(fr, 0.5, focus=1.0, near_scale="none")[3].tolist()                 # the erratum's row
    [0.0, 0.0, -0.5, 0.5]
    """
    if not 0.0 <= O <= 1.0:
        raise ValueError(f"O must be in [0, 1], got {O}")
    if not focus > 0.0:
        raise ValueError(f"focus must be > 0, got {focus}")
    s = near_plane_scale(near_scale, O, focus, fr.near)
    scaled = fr.scaled(s)
    # at O = 1 the first term is exactly 0 * P_p, so P(1) == P_o bit for bit
    return (1.0 - O) / focus * perspective(scaled) + O * orthographic(scaled)


def _projection_null_vector(clip_from_x: np.ndarray) -> tuple[np.ndarray, bool]:
    """The null vector of rows 0, 1 and 3 (x_c, y_c, w_c) by signed 3x3 minors,
    and whether it is at infinity (|w| <= COP_AT_INFINITY_TOLERANCE times its
    length). clip_from_x : (4, 4). Returns ((4,) float64 unnormalised, bool)."""
    a = np.asarray(clip_from_x, dtype=np.float64)[[0, 1, 3]]
    null = np.array([(-1.0) ** k * np.linalg.det(np.delete(a, k, axis=1)) for k in range(4)])
    scale = np.linalg.norm(null)
    if scale == 0.0:
        raise ValueError("projection matrix has no unique centre of projection")
    return null, bool(abs(null[3]) <= COP_AT_INFINITY_TOLERANCE * scale)


def center_of_projection_h(clip_from_x: np.ndarray, back=None) -> np.ndarray:
    """The centre of projection as a homogeneous point [x, y, z, w] of the
    space x: the null vector of rows 0, 1 and 3 (x_c = y_c = w_c = 0), for
    every matrix (blend, shear, off-axis), finite or not.

    clip_from_x : (4, 4) float64. back : optional (3,), the camera's back axis
    (+z_eye) in the space x; it is read only when the matrix itself cannot
    orient a direction (the singular limit P_o with far = inf, whose depth row
    does not see depth). Returns (4,) float64 of unit length, normalised so:

    - finite centre (O < 1): w > 0, so (x, y, z) / w is the point;
    - at infinity (parallel rays: O = 1, orthographic or oblique): w = 0
      exactly and (x, y, z) is the unit direction of projection pointing from
      the scene back towards the viewer, where the rays converge. The sign
      is the one for which clip_from_x @ c = (0, 0, z_c, 0) has z_c < 0
      (moving along it goes in front of the near plane, z_n -> -inf); the
      finite centres of P(O) satisfy the same rule, so the unit vector is
      continuous as O -> 1: it tends to the direction the eye recedes in.

    In eye space P(O) gives (0, 0, D, 1) / |(0, 0, D, 1)| with D = d O / (1 - O),
    and (0, 0, 1, 0) at O = 1. ValueError if the matrix has no unique centre,
    or if only ``back`` could orient it and none is given.

    >>> fr = Frustum(-0.2, 0.3, -0.15, 0.15, near=0.5, far=30.0)
    >>> center_of_projection_h(blended(fr, 1.0, focus=4.0)).tolist()            # straight back
    [0.0, 0.0, 1.0, 0.0]
    >>> cabinet = blended(fr, 1.0, focus=4.0) @ oblique_shear(45.0, 0.5)
    >>> [round(float(x), 12) for x in center_of_projection_h(cabinet)]           # tilted by arctan(1/2)
    [0.316227766017, 0.316227766017, 0.894427191, 0.0]
    """
    null, at_infinity = _projection_null_vector(clip_from_x)
    m = np.asarray(clip_from_x, dtype=np.float64)
    if at_infinity:
        null[3] = 0.0
        side = float(m[2] @ null)  # z_c of the direction: < 0 towards the viewer
        if abs(side) <= COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[2]) * np.linalg.norm(null):
            if back is None:
                raise ValueError("the direction of projection cannot be oriented from this matrix "
                                 "(its depth row does not see depth): give the camera's back axis")
            side = -float(np.asarray(back, dtype=np.float64) @ null[:3])
        sign = -1.0 if side > 0.0 else 1.0
    else:
        sign = 1.0 if null[3] > 0.0 else -1.0
    return sign * null / np.linalg.norm(null) + 0.0  # + 0.0 turns -0.0 into 0.0


def center_of_projection(clip_from_x: np.ndarray) -> np.ndarray | None:
    """The point every projection ray passes through: x_c = y_c = w_c = 0.

    clip_from_x : (4, 4) float64. Returns (3,) float64 in the space x, or None
    when the centre is at infinity (parallel rays, O = 1). For P(O) in eye
    space this is (0, 0, d O / (1 - O)): the blended camera is a perspective
    camera moved back by d O / (1 - O) along +z.

    Computed as the null vector of rows 0, 1 and 3 (signed 3x3 minors), so it
    holds for any frustum, shear or off-axis matrix: the affine reading of
    ``center_of_projection_h``, (x, y, z) / w (the direction, w = 0, is there).

    >>> fr = Frustum(-0.2, 0.3, -0.15, 0.15, near=0.5, far=30.0)   # asymmetric
    >>> cop = center_of_projection(blended(fr, 0.75, focus=4.0))
    >>> [round(float(x), 12) for x in cop]                           # (0, 0, d O / (1 - O))
    [0.0, 0.0, 12.0]
    >>> center_of_projection(blended(fr, 1.0, focus=4.0)) is None    # at infinity: parallel rays
    True
    """
    null, at_infinity = _projection_null_vector(clip_from_x)
    if at_infinity:
        return None
    return null[:3] / null[3] + 0.0  # + 0.0 turns -0.0 into 0.0


def pixels_per_unit_w(clip_from_eye: np.ndarray, width: int, height: int) -> float:
    """Pixels per eye-space unit across the view where w_c = 1, for the finer
    of x and y: x_n = P00 x_e / w_c + ..., so a step of one unit moves W P00 / 2
    pixels. At eye depth d the pixel footprint is w_c(d) / this."""
    p = clip_from_eye
    return max(width * abs(p[0, 0]), height * abs(p[1, 1])) / 2.0


def unproject(x_from_clip: np.ndarray, ndc: np.ndarray) -> np.ndarray:
    """ndc points (x_n, y_n, z_n) to the space x: x_from_clip @ (ndc, 1), divided by w.

    x_from_clip : (4, 4) float64 (e.g. world_from_clip); ndc : (n, 3).
    Returns (n, 3) float64.
    """
    ndc = np.asarray(ndc, dtype=np.float64).reshape(-1, 3)
    h = ndc @ x_from_clip[:, :3].T + x_from_clip[:, 3]
    return h[:, :3] / h[:, 3:4]


# ------------------------------------------------------------------ oblique

#: Named oblique projections: (angle of the receding axis in degrees, factor).
OBLIQUE_PRESETS = {"cavalier": (45.0, 1.0), "cabinet": (45.0, 0.5)}


def oblique_shear(angle_deg: float, factor: float, about: float = 0.0) -> np.ndarray:
    """sheared_from_eye: the shear in eye space that makes an oblique projection.

    A point moved by s into the scene (z_e -> z_e - s) moves by factor * s
    along the screen direction at ``angle_deg`` from +x; the plane z_e =
    -about (the focus plane, say) does not move. Composed as
    clip_from_eye = P(O) @ sheared_from_eye, so with P_o (O = 1) a cube seen
    face-on shows its receding edges at the angle with ``factor`` times their
    length: cavalier (1) or cabinet (1/2). (4, 4) float64.
    """
    a = np.radians(angle_deg)
    kx, ky = factor * np.cos(a), factor * np.sin(a)
    m = np.eye(4)
    m[0, 2], m[0, 3] = -kx, -kx * about
    m[1, 2], m[1, 3] = -ky, -ky * about
    return m


# ------------------------------------------------------------------ off-axis screens


def screen_frustum(eye, lower_left, lower_right, upper_left, near: float):
    """Kooima's generalised perspective projection for a physical screen.

    eye, lower_left, lower_right, upper_left : (3,) world points (the screen's
    corners as seen from the front). Returns (eye_from_world (4, 4), (l, r, b,
    t) at the near plane, distance from the eye to the screen's plane). The
    camera looks along the screen's normal; the frustum passes through the
    screen's edges, so P_p maps the corners to the ndc corners exactly.
    """
    pe, pa, pb, pc = (np.asarray(p, np.float64) for p in (eye, lower_left, lower_right, upper_left))
    vr, vu = pb - pa, pc - pa
    if np.linalg.norm(vr) == 0 or np.linalg.norm(vu) == 0:
        raise ValueError("screen: corners must be distinct")
    vr, vu = vr / np.linalg.norm(vr), vu / np.linalg.norm(vu)
    if abs(vr @ vu) > RECTANGLE_TOLERANCE:
        raise ValueError(f"screen: the corners must make a rectangle (edges at {np.degrees(np.arccos(vr @ vu)):.3f} deg)")
    vn = np.cross(vr, vu)
    va, vb, vc = pa - pe, pb - pe, pc - pe
    dist = -(va @ vn)
    if not dist > 0:
        raise ValueError("screen: the eye must be in front of the screen (on the side its normal points to)")
    rot = np.vstack([vr, vu, vn])
    eye_from_world = np.eye(4)
    eye_from_world[:3, :3] = rot
    eye_from_world[:3, 3] = -rot @ pe
    k = near / dist
    return eye_from_world, (vr @ va * k, vr @ vb * k, vu @ va * k, vu @ vc * k), dist
