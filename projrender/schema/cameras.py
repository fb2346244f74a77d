"""``cameras``: the primary camera and the observers. Each camera reads its
keys into the matrices of maths.camera (``CameraConfig.camera``), and the
config is refused when they give no usable projection (``camera_problem``)."""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import AfterValidator, Discriminator, Tag, model_validator

from ..maths import spaces
from ..maths.camera import Camera
from ..maths.projection import NEAR_SCALE_MODES, OBLIQUE_PRESETS, Frustum, screen_frustum
from ..maths.tolerances import MAX_PROJECTION_CONDITION
from .types import Finite, Positive, Strict, Unit, Vec3, check_finite, check_far, check_fov, check_non_negative, check_positive


class ObliqueConfig(Strict):
    angle: Finite = 45.0  # degrees from +x of the receding axis on the screen
    factor: Annotated[float, AfterValidator(check_finite), AfterValidator(check_non_negative)] = 0.5  # 1 cavalier, 1/2 cabinet


class ProjectionConfig(Strict):
    """Extras composed with P(O) in eye space."""

    oblique: Annotated[Union[Annotated[Literal[tuple(OBLIQUE_PRESETS)], Tag("preset")],
                             Annotated[ObliqueConfig, Tag("shear")]],
                       Discriminator(lambda v: "preset" if isinstance(v, str) else "shear")] | None = None

    @property
    def oblique_shear(self) -> tuple[float, float] | None:
        """(angle, factor) of the oblique shear, or None."""
        if self.oblique is None:
            return None
        if isinstance(self.oblique, str):
            return OBLIQUE_PRESETS[self.oblique]
        return self.oblique.angle, self.oblique.factor


class ScreenConfig(Strict):
    """A physical screen (off-axis projection): three corners seen from the front."""

    lower_left: Vec3
    lower_right: Vec3
    upper_left: Vec3


class CameraConfig(Strict):
    eye: Vec3
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: Annotated[float, AfterValidator(check_finite), AfterValidator(check_fov)] = 40.0
    frustum: tuple[Finite, Finite, Finite, Finite] | None = None  # l, r, b, t at the near plane
    near: Positive = 0.1
    far: Annotated[float, AfterValidator(check_positive), AfterValidator(check_far)] = 100.0  # may be .inf
    focus: Positive | None = None  # defaults to |target - eye|
    near_scale: Literal[NEAR_SCALE_MODES] = "focus"
    O: Unit = 0.0
    projection: ProjectionConfig | None = None
    screen: ScreenConfig | None = None  # an off-axis camera: the eye looks at this screen

    @model_validator(mode="after")
    def _consistent(self):
        if self.frustum is not None and "fov_y" in self.model_fields_set:
            raise ValueError("give fov_y or frustum, not both")
        if not self.far > self.near:
            raise ValueError(f"far ({self.far}) must be greater than near ({self.near})")
        if self.screen is not None:
            given = sorted({"fov_y", "frustum", "target", "up"} & self.model_fields_set)
            if given:
                raise ValueError(f"screen: the screen decides the view; do not give {', '.join(given)}")
            s = self.screen
            try:
                screen_frustum(self.eye, s.lower_left, s.lower_right, s.upper_left, self.near)
            except ValueError as exc:
                raise ValueError(str(exc)) from None
            return self
        try:
            spaces.look_at(self.eye, self.target, self.up)
        except ValueError as exc:
            raise ValueError(f"eye/target/up: {exc}") from None
        if self.frustum is not None:
            l, r, b, t = self.frustum
            try:
                Frustum(l, r, b, t, self.near, self.far)
            except ValueError as exc:
                raise ValueError(str(exc)) from None
        return self

    @property
    def focus_distance(self) -> float:
        if self.focus is not None:
            return self.focus
        return math.dist(self.eye, self.target)

    def camera(self, width: int, height: int) -> Camera:
        """The Camera this config describes, at a panel's resolution: the one
        function that turns camera keys into matrices (validation and
        rendering both use it)."""
        oblique = self.projection.oblique_shear if self.projection is not None else None
        if self.screen is not None:
            s = self.screen
            return Camera.from_screen(self.eye, s.lower_left, s.lower_right, s.upper_left, width=width,
                                      height=height, near=self.near, far=self.far, focus=self.focus,
                                      near_scale=self.near_scale, O=self.O, oblique=oblique)
        return Camera.look_at(self.eye, self.target, self.up, width=width, height=height, fov_y=self.fov_y,
                              frustum=self.frustum, near=self.near, far=self.far, focus=self.focus_distance,
                              near_scale=self.near_scale, O=self.O, oblique=oblique)


def camera_problem(c: CameraConfig, width: int, height: int) -> str | None:
    """Why camera ``c`` cannot be rendered at width x height, or None: its
    matrices (clip_from_world and its inverse) must exist and be finite.
    Catches what the per-key rules cannot: a near plane so close that the
    frustum collapses in float64, a shear or ratio that overflows."""
    with np.errstate(all="ignore"):
        try:
            cam = c.camera(width, height)
            matrices = (cam.clip_from_world, cam.world_from_clip)
        except (ValueError, ZeroDivisionError, OverflowError, np.linalg.LinAlgError) as exc:
            return f"these keys give no usable projection ({exc})"
        if not all(np.isfinite(m).all() for m in matrices):
            return ("near, far, frustum, focus and projection give a projection matrix with non-finite entries "
                    "(the numbers are too far apart for float64); bring them closer together")
        # the matrix rays are unprojected with (far = inf: the stand-in far plane; P(1) itself is singular there)
        condition = np.linalg.cond(cam.eye_from_world @ cam.world_from_clip)
        if not condition <= MAX_PROJECTION_CONDITION:
            return (f"near, far, frustum, focus and projection give a projection matrix that float64 cannot "
                    f"invert reliably (condition number {condition:.2g}); bring the near plane, the frustum "
                    f"and the far plane closer together in scale")
    return None
