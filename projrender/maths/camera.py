"""A camera: pose + frustum + P(O) + resolution, and its rays (docs/design.md, "Rays by unprojection").

Rays come from one rule for every O and every frustum: unprojection. The ray
through ndc (x_n, y_n) starts at p_near = world_from_clip (x_n, y_n, -1, 1)
and points at p_far = world_from_clip (x_n, y_n, +1, 1), each divided by w;
t = 0 on the near plane, t = 1 on the far plane, directions unnormalised.

In P(O) z_c and w_c depend on z_e alone, so on each ndc plane the
unprojected point is affine in (x_n, y_n):  p(x_n, y_n) = c + x_n a_x + y_n a_y.
We unproject three points per plane in float64 and build every ray as an
outer sum (float32 for the cast, after rebasing), instead of a 4x4 multiply
and divide per pixel.

Eye depth is affine along every ray, depth(t) = n + t (f - n), so the depth
of a hit needs only its t.

An infinite far plane (f = inf) is allowed. Rows 0, 1 and 3 of P(O) do not
involve f, so the ray *lines* do not depend on f: rays are built with a
finite stand-in far plane (``INFINITE_FAR_STAND_IN`` times the near distance)
and are then unbounded (t in [0, inf)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from . import projection, spaces
from .projection import Frustum

#: Rays of a camera with far = inf are built against a far plane at this many
#: near distances; any finite value > 1 gives the same lines (rows 0, 1, 3 of
#: P(O) do not involve f), 2 keeps t of the order of depth / near.
INFINITE_FAR_STAND_IN = 2.0


@dataclass(frozen=True, eq=False)
class Camera:
    """A camera in the projection family P(O).

    eye_from_world : (4, 4) float64 rigid motion; frustum : the view volume at
    O = 0 (the near-plane scale s(O) is applied inside P(O)); focus : d, the
    distance (scene units) of the plane that keeps its size across O.
    """

    eye_from_world: np.ndarray
    frustum: Frustum
    width: int
    height: int
    O: float = 0.0
    focus: float = 1.0
    near_scale: str = "focus"
    sheared_from_eye: np.ndarray | None = None  # an oblique shear in eye space, applied before P(O)
    screen: np.ndarray | None = None  # (4, 3) world corners of an off-axis screen, for drawing

    @classmethod
    def look_at(cls, eye, target, up=(0.0, 1.0, 0.0), *, width: int, height: int,
                fov_y: float | None = 40.0, frustum=None, near: float = 0.1,
                far: float = 100.0, focus: float | None = None,
                near_scale: str = "focus", O: float = 0.0, oblique=None) -> "Camera":
        """Build a camera from a pose and either fov_y (degrees, symmetric,
        aspect = width / height) or frustum = (l, r, b, t) at the near plane.
        focus defaults to |target - eye|; oblique = (angle_deg, factor) shears
        eye space about the focus plane (``projection.oblique_shear``)."""
        eye_from_world = spaces.look_at(eye, target, up)
        if frustum is not None:
            fr = Frustum(*map(float, frustum), near, far)
        else:
            fr = Frustum.from_fov(fov_y, width / height, near, far)
        if focus is None:
            focus = float(np.linalg.norm(np.subtract(target, eye)))
        shear = None if oblique is None else projection.oblique_shear(*oblique, about=focus)
        return cls(eye_from_world, fr, int(width), int(height), float(O), float(focus), near_scale, shear)

    @classmethod
    def from_screen(cls, eye, lower_left, lower_right, upper_left, *, width: int, height: int,
                    near: float = 0.1, far: float = 100.0, focus: float | None = None,
                    near_scale: str = "focus", O: float = 0.0, oblique=None) -> "Camera":
        """An off-axis camera for a physical screen seen from ``eye`` (Kooima's
        generalised perspective projection); focus defaults to the eye's
        distance to the screen's plane, so the screen keeps its place in the
        image for every O and its corners map to the ndc corners."""
        eye_from_world, (l, r, b, t), dist = projection.screen_frustum(eye, lower_left, lower_right, upper_left, near)
        focus = dist if focus is None else float(focus)
        shear = None if oblique is None else projection.oblique_shear(*oblique, about=focus)
        corners = np.array([lower_left, lower_right, np.add(lower_right, np.subtract(upper_left, lower_left)),
                            upper_left], np.float64)
        return cls(eye_from_world, Frustum(l, r, b, t, near, far), int(width), int(height), float(O), focus,
                   near_scale, shear, corners)

    def with_(self, **changes) -> "Camera":
        return replace(self, **changes)

    # ---------------------------------------------------------------- matrices

    def _projection(self, fr: Frustum) -> np.ndarray:
        m = projection.blended(fr, self.O, self.focus, self.near_scale)
        return m if self.sheared_from_eye is None else m @ self.sheared_from_eye

    @cached_property
    def clip_from_eye(self) -> np.ndarray:
        """P(O) (times the oblique shear, if any), (4, 4) float64 (the limit
        matrix when far = inf)."""
        return self._projection(self.frustum)

    @cached_property
    def world_from_eye(self) -> np.ndarray:
        return spaces.rigid_inverse(self.eye_from_world)

    @cached_property
    def clip_from_world(self) -> np.ndarray:
        return self.clip_from_eye @ self.eye_from_world

    @cached_property
    def ray_far(self) -> float:
        """Eye depth at which rays have t = 1: far, or a finite stand-in for far = inf."""
        fr = self.frustum
        return fr.far if not fr.infinite else INFINITE_FAR_STAND_IN * fr.near

    @cached_property
    def world_from_clip(self) -> np.ndarray:
        """Inverse of clip_from_world, (4, 4) float64. For far = inf it inverts
        the matrix with the stand-in far plane (same rays, finite far)."""
        fr = self.frustum
        if fr.infinite:
            fr = replace(fr, far=self.ray_far)
        return self.world_from_eye @ np.linalg.inv(self._projection(fr))

    @property
    def eye(self) -> np.ndarray:
        """The camera position in world space, (3,) float64."""
        return self.world_from_eye[:3, 3].copy()

    @property
    def pixels(self) -> int:
        return self.width * self.height

    def center_of_projection(self) -> np.ndarray | None:
        """World position of the centre of projection (the 'virtual eye'), (3,)
        float64, or None at O = 1. In eye space it is (0, 0, d O / (1 - O))."""
        return projection.center_of_projection(self.clip_from_world)

    def center_of_projection_h(self) -> np.ndarray:
        """The centre of projection in world space as a homogeneous point, (4,)
        float64 of unit length (``projection.center_of_projection_h``): w > 0
        when finite, else w = 0 and (x, y, z) the direction of projection
        pointing back towards the viewer (for an oblique camera tilted off the
        view axis by arctan(factor)), for every camera kind. The camera's back
        axis orients it where the matrix cannot (O = 1 with far = inf)."""
        return projection.center_of_projection_h(self.clip_from_world, back=self.world_from_eye[:3, 2])

    def depth_at(self, t: np.ndarray) -> np.ndarray:
        """Eye depth -z_e of the point at parameter t on any ray: n + t (f - n)."""
        n = self.frustum.near
        return n + np.asarray(t, dtype=np.float64) * (self.ray_far - n)

    # ---------------------------------------------------------------- rays

    @cached_property
    def plane_bases(self) -> tuple[np.ndarray, np.ndarray]:
        """Affine forms of the near and far planes in world space.

        Returns (near, far), each (3, 3) float64 with rows (c, a_x, a_y) such
        that the point unprojected from ndc (x_n, y_n, -1 or +1) is
        c + x_n a_x + y_n a_y.
        """
        out = []
        for z_n in (-1.0, 1.0):
            c, px, py = projection.unproject(self.world_from_clip,
                                             [[0.0, 0.0, z_n], [1.0, 0.0, z_n], [0.0, 1.0, z_n]])
            out.append(np.stack([c, px - c, py - c]))
        return out[0], out[1]

    def ray_bases(self, origin=None, dtype=np.float64) -> np.ndarray:
        """The affine unprojection's coefficients, rebased and cast: (6, 3) of
        ``dtype`` with rows c0, a_x, a_y (the near plane, c0 less ``origin``,
        subtracted in float64) and dc, da_x, da_y (far plane minus near), so
        that the ray through ndc (x, y) is o = c0 + x a_x + y a_y,
        d = dc + x da_x + y da_y."""
        near, far = self.plane_bases
        shift = np.zeros(3) if origin is None else np.asarray(origin, dtype=np.float64)
        return np.ascontiguousarray(np.concatenate([[near[0] - shift], near[1:], far - near]), dtype=dtype)

    def rays_ndc(self, x_n, y_n, origin=None, dtype=np.float64):
        """Rays through ndc points, by the affine unprojection (``ray_bases``).

        x_n, y_n : broadcastable arrays of shape S (e.g. (1, W) and (H, 1)).
        origin : (3,) float64 subtracted (in float64) before the cast, i.e.
        the rays are returned in a frame rebased to ``origin``.
        Returns (origins, directions), each S + (3,) of ``dtype``; the point
        at parameter t is origins + t * directions, t = 0 on the near plane,
        t = 1 at eye depth ``ray_far``. Evaluated as (c0 + x a_x) + y a_y in
        ``dtype``, the order packets.py's lanes follow.
        """
        c0, ax0, ay0, dc, dax, day = self.ray_bases(origin, dtype)
        x = np.asarray(x_n, dtype=dtype)[..., None]
        y = np.asarray(y_n, dtype=dtype)[..., None]
        return c0 + x * ax0 + y * ay0, dc + x * dax + y * day

    def sample_ndc(self, rows: tuple[int, int] | None = None, offsets=None, dtype=np.float64,
                   index: np.ndarray | None = None):
        """ndc (x_n, y_n) of the samples of rows [r0, r1) (default all): the
        pixel centres, or ``offsets`` (H, W, 2) in [0, 1) inside each pixel.
        Returns two arrays of ``dtype`` that broadcast to (r1 - r0, W) (for
        the centres a (1, W) row and an (r1 - r0, 1) column: numpy then
        computes each term once per column or row), or (m,) each for the flat
        positions ``index`` within the rows."""
        r0, r1 = rows if rows is not None else (0, self.height)
        shape = (r1 - r0, self.width)
        if offsets is None and index is None:
            xs, ys = spaces.pixel_centres_ndc(self.width, self.height)
            return xs[None, :].astype(dtype), ys[r0:r1, None].astype(dtype)
        flat = np.arange((r1 - r0) * self.width) if index is None else np.asarray(index)
        row, col = np.divmod(flat, self.width)
        row = row + r0
        inside = 0.5 if offsets is None else offsets[row, col]
        ndc = spaces.ndc_from_raster(np.column_stack([col, row]) + inside, self.width, self.height)
        x_n, y_n = ndc[..., 0].astype(dtype), ndc[..., 1].astype(dtype)
        if index is None:
            return x_n.reshape(shape), y_n.reshape(shape)
        return x_n, y_n

    def sample_grid(self, rows: tuple[int, int], offsets=None, dtype=np.float64):
        """``sample_ndc`` as two (r1 - r0, W) arrays (read-only broadcasts for
        the centres): what a per-pixel kernel indexes."""
        shape = (rows[1] - rows[0], self.width)
        return tuple(np.broadcast_to(a, shape) for a in self.sample_ndc(rows, offsets, dtype))

    def pixel_rays(self, origin=None, offsets=None, rows: tuple[int, int] | None = None, dtype=np.float32,
                   index: np.ndarray | None = None):
        """Rays for every pixel of rows [r0, r1) (default: all), row-major
        from the top-left, or for the pixels ``index`` of those rows only.

        offsets : None for pixel centres, or (H, W, 2) float positions inside
        each pixel in [0, 1) (stratified jitter). index : (m,) int, flat
        positions within the rows (row-major). Returns (origins, directions),
        each (n, 3) of ``dtype`` (float32 for Embree, float64 to refine hits),
        rebased to ``origin``; a pixel's ray is the same whichever of these
        calls builds it.
        """
        x_n, y_n = self.sample_ndc(rows, offsets, dtype, index)
        o, d = self.rays_ndc(x_n, y_n, origin, dtype=dtype)
        return o.reshape(-1, 3), d.reshape(-1, 3)

    def pixel_ndc(self, pixels: np.ndarray) -> np.ndarray:
        """ndc (x_n, y_n) of continuous raster positions, (n, 2) -> (n, 2)."""
        return spaces.ndc_from_raster(pixels, self.width, self.height)

    def project(self, points_world: np.ndarray) -> np.ndarray:
        """World points to continuous raster coordinates (column, row), (n, 3) -> (n, 2)."""
        ndc = spaces.transform_points(self.clip_from_world, points_world)
        return spaces.raster_from_ndc(ndc, self.width, self.height)

    @cached_property
    def max_off_axis_secant(self) -> float:
        """1 / cos of the largest angle between a corner ray and the view axis
        (-z_e): how much more a displacement across a ray is magnified at the
        image corner than on the axis. 1 for parallel rays."""
        near, far = self.plane_bases
        worst = 1.0
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                d_world = (far[0] - near[0]) + sx * (far[1] - near[1]) + sy * (far[2] - near[2])
                d_eye = self.eye_from_world[:3, :3] @ d_world
                worst = max(worst, float(np.linalg.norm(d_eye) / abs(d_eye[2])))
        return worst

    def pixels_per_unit(self, depth: float) -> float:
        """Image-space magnification (pixels per scene unit) across the rays at
        eye depth ``depth`` >= near, for the worst direction and image position.

        x_n = (P00 x_e + P02 z_e + P03) / w_c, so a lateral step moves
        W/2 * P00 / w_c pixels; the corner factor adds the tilt of the rays.
        """
        p = self.clip_from_eye
        w = p[3, 2] * (-depth) + p[3, 3]
        lateral = projection.pixels_per_unit_w(p, self.width, self.height) / w
        return lateral * self.max_off_axis_secant


def stratified_offsets(sample: int, samples: int, seed: int, width: int, height: int) -> np.ndarray:
    """Positions inside each pixel for sample ``sample`` of ``samples``.

    The pixel is split into sx * sy strata (sy the largest divisor of
    ``samples`` not above its square root); sample k takes stratum
    (k mod sx, k div sx) and a uniform jitter inside it from a generator
    seeded with (seed, k), so the pattern is a pure function of the config.
    Returns (H, W, 2) float64 in [0, 1).
    """
    sy = max(d for d in range(1, int(math.isqrt(samples)) + 1) if samples % d == 0)
    sx = samples // sy
    rng = np.random.default_rng([seed, sample])
    u = rng.random((height, width, 2))
    out = np.empty_like(u)
    out[..., 0] = ((sample % sx) + u[..., 0]) / sx
    out[..., 1] = ((sample // sx) + u[..., 1]) / sy
    return out
