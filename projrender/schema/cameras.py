"""``cameras``: the primary camera and the observers. Each camera reads its
keys into the matrices of maths.camera (``CameraConfig.camera``), and the
config is refused when they give no usable projection (``camera_problem``)."""

from __future__ import annotations

import math
from typing import Any, Annotated, Literal, Union

import numpy as np
from pydantic import AfterValidator, Discriminator, Field, Tag, model_validator

from ..maths import spaces
from ..maths.camera import Camera
from ..maths.projection import NEAR_SCALE_MODES, OBLIQUE_PRESETS, Frustum, screen_frustum
from ..maths.tolerances import MAX_PROJECTION_CONDITION
from .types import Finite, Positive, Strict, Title, Unit, Vec3, check_far, check_finite, check_fov, check_non_negative, check_positive


class ObliqueConfig(Strict):
    """An oblique projection given by its numbers: a shear of eye space about
    the focus plane, which stays where it is. A point a distance s behind that
    plane moves ``factor`` · s across the screen in the direction ``angle``, so
    at O = 1 a cube seen face-on shows its receding edges at ``angle``,
    ``factor`` times their length."""

    angle: Finite = Field(45.0, description="Direction of the receding axis on the screen, in degrees from +x "
                                            "towards +y.")
    factor: Annotated[float, AfterValidator(check_finite), AfterValidator(check_non_negative)] = Field(
        0.5, description="Share of a receding length that shows on the screen, ≥ 0: 1 is cavalier, 0.5 cabinet.")


class ProjectionConfig(Strict):
    """Extras composed with P(O) in eye space: clip_from_eye = P(O) · sheared_from_eye."""

    oblique: Annotated[Union[Annotated[Literal[tuple(OBLIQUE_PRESETS)], Tag("preset")],
                             Annotated[ObliqueConfig, Tag("shear")]],
                       Discriminator(lambda v: "preset" if isinstance(v, str) else "shear")] | None = Field(
        None, description="An oblique projection: `cavalier` or `cabinet` (both at 45°), or a mapping of "
                          "`angle` and `factor`, whose keys can be swept (`cameras.primary.projection.oblique.angle`); "
                          "null: none.")

    @property
    def oblique_shear(self) -> tuple[float, float] | None:
        """(angle, factor) of the oblique shear, or None."""
        if self.oblique is None:
            return None
        if isinstance(self.oblique, str):
            return OBLIQUE_PRESETS[self.oblique]
        return self.oblique.angle, self.oblique.factor


class ScreenConfig(Strict):
    """An off-axis camera for a physical screen seen from ``eye`` (Kooima's
    generalised perspective projection): the frustum passes through the
    screen's edges, and with ``focus`` left to its default the screen maps to
    the ndc corners for every O. Sweep ``eye`` for head tracking. The corners
    are world points, seen from the front of the screen; the fourth corner
    completes the rectangle."""

    lower_left: Annotated[Vec3, Field(description="The screen's lower-left corner, world coordinates.")]
    lower_right: Annotated[Vec3, Field(description="Its lower-right corner: the bottom edge runs from "
                                                   "`lower_left` to here.")]
    upper_left: Annotated[Vec3, Field(description="Its upper-left corner: the left edge runs from "
                                                  "`lower_left` to here.")]


#: Where a framed observer looks from by default: from the side and a little above (degrees).
DEFAULT_AZIMUTH, DEFAULT_ELEVATION = 35.0, 25.0
#: What a framed observer can be asked to keep in view (``overlay.framing.PARTS``).
FRAMING_PARTS = ("view_volume", "image_plane", "scene", "virtual_eye")


class FramingConfig(Strict):
    """How an observer frames the lesson by itself: from ``azimuth`` and
    ``elevation`` about the primary camera's view axis, as close as it can
    with everything in ``fit`` inside its panel less the ``margin``."""

    mode: Literal["auto", "fixed"] = Field("auto", description="`auto`: solved every frame, then smoothed over "
                                                               "the sweep; `fixed`: one pose that fits every frame.")
    fit: list[Literal[FRAMING_PARTS]] = Field(list(FRAMING_PARTS), min_length=1, description=(
        "What must be in view: `view_volume` (the primary's, its far face where the overlays draw it), "
        "`image_plane`, `scene` (what the primary sees), `virtual_eye` (while near enough: `eye_limit`)."))
    margin: Annotated[float, Field(ge=0.0, le=0.4)] = Field(0.08, description="The share of the panel's half-width "
                                                                              "and half-height kept free at its edges.")
    eye_limit: Positive = Field(3.0, description="The virtual eye is fitted while it is at most this many view "
                                                 "volume sizes away; farther, it is drawn as the arrow at the "
                                                 "panel's edge.")

    @model_validator(mode="before")
    @classmethod
    def _named(cls, data: Any) -> Any:
        return {"mode": data} if isinstance(data, str) else data


class CameraConfig(Strict):
    """A camera: a pose (``eye``, ``target``, ``up``) or a physical ``screen``,
    a frustum, and the blend P(O) = (1 − O) · P_p / d + O · P_o of its
    perspective and orthographic matrices, in units of the focus distance d.
    The keys are checked by the functions that build the
    matrices, and the camera must give finite matrices that float64 can
    invert at the image's aspect (a near plane of 5e-324 does not)."""

    eye: Vec3 | None = Field(None, description="Where the camera stands (the centre of projection at O = 0), "
                                               "world coordinates; required unless the camera has `framing`.")
    target: Vec3 = Field((0.0, 0.0, 0.0), description="The world point the camera looks at; not the eye.")
    up: Vec3 = Field((0.0, 1.0, 0.0), description="The world direction that is up in the picture; not parallel "
                                                  "to the view direction.")
    fov_y: Annotated[float, AfterValidator(check_finite), AfterValidator(check_fov)] = Field(
        40.0, description="Vertical field of view in degrees, in (0, 180): a frustum symmetric about the view "
                          "direction, at the image's aspect.")
    frustum: tuple[Finite, Finite, Finite, Finite] | None = Field(
        None, description="[l, r, b, t]: the edges of the view at the near plane, eye-space units (asymmetric "
                          "allowed); not with `fov_y`. Null: the frustum of `fov_y`.")
    near: Positive = Field(0.1, description="Distance from the eye to the near plane, > 0.")
    far: Annotated[float, AfterValidator(check_positive), AfterValidator(check_far)] = Field(
        100.0, description="Distance from the eye to the far plane, > `near`; `.inf` for none.")
    focus: Positive | None = Field(
        None, description="The focus distance d of the blend, > 0 (1 reproduces the report's matrix). Null: "
                          "|target − eye|, or with `screen` the eye's distance to the screen's plane.")
    near_scale: Literal[NEAR_SCALE_MODES] = Field(
        "focus", description="The factor s(O) on l, r, b, t before both matrices are built: `none` (s = 1), "
                             "`ease5` (the report's s = 1 + (d/n − 1)·O⁵) or `focus` (s = 1 + (d/n − 1)·O: the "
                             "plane at depth d keeps its image size for every O, the dolly-zoom identity).")
    O: Unit = Field(0.0, description="The blend, in [0, 1]: 0 perspective, 1 orthographic.")
    projection: ProjectionConfig | None = Field(None, description="Extras composed with P(O); null: none.")
    screen: ScreenConfig | None = Field(
        None, description="A physical screen the eye looks at, making this an off-axis camera; not with "
                          "`target`, `up`, `fov_y` or `frustum`. Null: an ordinary camera.")
    title: Title | None = Field(None, description="The title of the camera's panel (one line, up to 80 "
                                                  "characters); null: the camera's name.")
    framing: FramingConfig | None = Field(
        None, description="An observer that places itself: `auto`, `fixed` or a mapping (FramingConfig); "
                          "then `eye`, `target`, `up`, `near` and `far` are chosen every frame, not given.")
    azimuth: Finite = Field(DEFAULT_AZIMUTH, description="With `framing`: degrees about the primary's view axis (0: from "
                                              "behind the primary, along its axis; 90: from its right).")
    elevation: Annotated[float, Field(ge=-90.0, le=90.0)] = Field(
        DEFAULT_ELEVATION, description="With `framing`: degrees above the primary's view axis (90: from above).")

    @model_validator(mode="after")
    def _consistent(self):
        if self.framing is not None:
            given = sorted({"eye", "target", "up", "near", "far", "screen"} & self.model_fields_set)
            if given:
                raise ValueError(f"framing: the framing chooses the pose and the clip range; do not give "
                                 f"{', '.join(given)}")
        elif self.eye is None:
            raise ValueError("eye: required (or give framing)")
        elif (self.azimuth, self.elevation) != (DEFAULT_AZIMUTH, DEFAULT_ELEVATION):
            raise ValueError("azimuth, elevation: only with framing")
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
        if self.eye is None:  # framed: the pose is checked when it is chosen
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
    if c.eye is None:  # a framed camera before its framing: checked once it has a pose
        return None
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
