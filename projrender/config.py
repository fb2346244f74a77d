"""The YAML schema, validated with pydantic; errors name the key and the rule.

Every mapping is strict: an unknown key is an error, with a suggestion when it
looks like a misspelt known key. Messages read like
``cameras.primary.O: must be in [0, 1], got 1.5``.

The schema stands on the maths alone (spaces, projection): it checks poses and
frusta with the same functions that build the matrices, so whatever validates
can be rendered.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
import reprlib
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
import trimesh
import yaml
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag,
                      ValidationError, model_validator)
from pydantic_core import PydanticCustomError

from . import spaces
from .camera import Camera
from .shade import DEFAULT_AMBIENT
from .trace import BACKENDS
from .tessellate import arc, revolve, segments_for
from .projection import DEPTH_FORMATS, NEAR_SCALE_MODES, OBLIQUE_PRESETS, Frustum, screen_frustum
from .tolerances import MAX_PROJECTION_CONDITION


class ConfigError(ValueError):
    """Bad input: a message naming the file or key and the rule broken."""


# ------------------------------------------------------------------ value types


#: Largest magnitude of any number in a config (coordinates, lengths, angles):
#: squares and products of two such numbers stay far inside float64, and
#: float64 still resolves 1/8 of a unit at 1e15. Beyond it the maths overflows.
MAX_MAGNITUDE = 1e15


def _finite(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError(f"must be a finite number, got {v}")
    if abs(v) > MAX_MAGNITUDE:
        raise ValueError(f"must be within ±{MAX_MAGNITUDE:.0e}, got {v:.6g}")
    return v


def _finite_or_inf(v: float) -> float:
    """A far plane: a number within the magnitude limit, or +inf (unbounded)."""
    return v if v == math.inf else _finite(v)


def _positive(v: float) -> float:
    if not v > 0:
        raise ValueError(f"must be > 0, got {v}")
    return v


def _unit(v: float) -> float:
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"must be in [0, 1], got {v}")
    return v


def _fov(v: float) -> float:
    if not 0.0 < v < 180.0:
        raise ValueError(f"must be in (0, 180) degrees, got {v}")
    return v


def scalar_or_list(scalar, sequence):
    """A number or a list, told apart by the YAML type (one error, not two)."""
    return Annotated[
        Union[Annotated[scalar, Tag("number")], Annotated[sequence, Tag("list")]],
        Discriminator(lambda v: "list" if isinstance(v, (list, tuple)) else "number"),
    ]


#: A job name is a plain file stem (outputs/<name>, <name>.mp4): letters,
#: digits, _ first, then also . + - and spaces; no path separator, no "..".
NAME_RULE = re.compile(r"\w[\w.+ -]*")


def _file_stem(v: str) -> str:
    if not NAME_RULE.fullmatch(v) or ".." in v:
        raise ValueError(f"must be a plain file name (letters, digits, _ . + - and spaces; no / or ..), got {v!r}")
    return v


def _no_parent(v: str | None) -> str | None:
    if v is not None and ".." in Path(v).parts:
        raise ValueError(f"must not climb out with '..', got {v!r}")
    return v


Finite = Annotated[float, AfterValidator(_finite)]
Positive = Annotated[float, AfterValidator(_finite), AfterValidator(_positive)]
Unit = Annotated[float, AfterValidator(_unit)]
PositiveInt = Annotated[int, Field(ge=1)]
Vec3 = tuple[Finite, Finite, Finite]
PositiveVec3 = tuple[Positive, Positive, Positive]
Color = tuple[Unit, Unit, Unit]


class Strict(BaseModel):
    """A mapping that rejects unknown keys, suggesting the closest known one."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = sorted(f.alias or name for name, f in cls.model_fields.items())
            for key in data:
                if key not in known:
                    close = difflib.get_close_matches(str(key)[:MAX_EXCERPT], known, n=1, cutoff=0.6)
                    hint = f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(known)}"
                    raise PydanticCustomError("unknown_key", "unknown key {key}{hint}", {"key": _quoted(key), "hint": hint})
        return data


# ---------------------------------------------------------------------- objects


class Placement(Strict):
    center: Vec3 | None = None
    translate: Vec3 | None = None
    rotate: Vec3 = (0.0, 0.0, 0.0)
    scale: scalar_or_list(Positive, PositiveVec3) = 1.0
    color: Color = (0.8, 0.8, 0.8)
    name: str | None = None

    @model_validator(mode="after")
    def _one_offset(self):
        if self.center is not None and self.translate is not None:
            raise ValueError("give center (where the bounding-box centre goes) or translate "
                             "(where the origin goes), not both")
        return self


#: Shapes curved in two directions get half the chord tolerance in each
#: (their facets bend both ways).
CURVED_TWO_WAYS = 0.5


class Sphere(Placement):
    shape: Literal["sphere"]
    radius: Positive = 1.0

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        n = segments_for(p["radius"], tolerance * CURVED_TWO_WAYS, segments)
        n += -n % 4  # half the circle in the profile, with a vertex ring on the equator (symmetric)
        profile = arc(0, 0, p["radius"], -math.pi / 2, math.pi / 2, n // 2)
        profile[[0, -1], 0] = 0.0  # the poles are on the axis (cos(pi / 2) is 6e-17, not 0)
        return revolve(profile, n), n

    @staticmethod
    def bounding_radius(p) -> float:
        return float(p["radius"])


class Box(Placement):
    shape: Literal["box"]
    size: scalar_or_list(Positive, PositiveVec3) = 1.0

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        unit = trimesh.creation.box(extents=(1.0, 1.0, 1.0))  # trimesh merges vertices within 1e-8: unit size
        size = np.broadcast_to(np.asarray(p["size"], float), (3,))
        return trimesh.Trimesh(np.asarray(unit.vertices) * size, np.asarray(unit.faces), process=False), None

    @staticmethod
    def bounding_radius(p) -> float:
        return float(np.linalg.norm(np.broadcast_to(np.asarray(p["size"], float), (3,)))) / 2


class RadiusHeight(Placement):
    """A solid of revolution sized by its radius and its height along the
    axis (y), centred on its origin: the corner of its axial section is the
    farthest point. A subclass gives its ``profile(r, h)`` (k, 2) polyline
    from the bottom of the axis to its top (or its own ``tessellate``)."""

    radius: Positive = 0.5
    height: Positive = 1.0

    @staticmethod
    def bounding_radius(p) -> float:
        return float(math.hypot(p["radius"], p["height"] / 2))

    @classmethod
    def tessellate(cls, p, tolerance: float, segments: int | None = None):
        """The ``profile`` (r, y) polyline revolved about y into enough segments for ``tolerance``."""
        r, h = p["radius"], p["height"]
        n = segments_for(r, tolerance, segments)
        return revolve(cls.profile(r, h), n), n


class Cylinder(RadiusHeight):
    shape: Literal["cylinder"]

    @staticmethod
    def profile(r: float, h: float) -> np.ndarray:
        return np.array([[0, -h / 2], [r, -h / 2], [r, h / 2], [0, h / 2]])


class Cone(RadiusHeight):
    shape: Literal["cone"]

    @staticmethod
    def profile(r: float, h: float) -> np.ndarray:
        return np.array([[0, -h / 2], [r, -h / 2], [0, h / 2]])


class Torus(Placement):
    shape: Literal["torus"]
    radii: tuple[Positive, Positive] = (1.0, 0.25)

    @model_validator(mode="after")
    def _not_self_intersecting(self):
        if not self.radii[0] > self.radii[1]:
            raise ValueError(f"radii: the major radius must exceed the minor one, got {list(self.radii)}")
        return self

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        major, minor = p["radii"]
        n_major = segments_for(major + minor, tolerance * CURVED_TWO_WAYS, segments)
        n_minor = segments_for(minor, tolerance * CURVED_TWO_WAYS, segments)
        ring = arc(major, 0, minor, -math.pi, math.pi, n_minor)
        ring[-1] = ring[0]  # closed profile
        return revolve(ring, n_major), n_major

    @staticmethod
    def bounding_radius(p) -> float:
        return float(sum(p["radii"]))


class Capsule(RadiusHeight):
    shape: Literal["capsule"]
    height: Positive = 2.0  # end to end, caps included

    @model_validator(mode="after")
    def _tall_enough(self):
        if self.height < 2 * self.radius:
            raise ValueError(f"height (end to end) must be >= 2 * radius = {2 * self.radius}, got {self.height}")
        return self

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        r, h = p["radius"], p["height"]
        n = segments_for(r, tolerance * CURVED_TWO_WAYS, segments)
        n += -n % 4  # up to a multiple of 4: each cap is a quarter of the circle
        half = h / 2 - r
        profile = np.vstack([arc(0, -half, r, -math.pi / 2, 0, n // 4), arc(0, half, r, 0, math.pi / 2, n // 4)])
        profile[[0, -1], 0] = 0.0  # the poles are on the axis
        return revolve(profile, n), n


class Plane(Placement):
    shape: Literal["plane"]
    size: tuple[Positive, Positive] = (10.0, 10.0)  # along x and z; the normal is +y

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        sx, sz = p["size"]
        v = np.array([[-sx, 0, -sz], [sx, 0, -sz], [sx, 0, sz], [-sx, 0, sz]]) / 2.0
        return trimesh.Trimesh(v, [[0, 2, 1], [0, 3, 2]], process=False), None

    @staticmethod
    def bounding_radius(p) -> float:
        return float(np.hypot(*p["size"])) / 2


class MeshObject(Placement):
    mesh: str  # a file trimesh reads, relative to the config file's folder


#: Analytic shapes by name: each model says, besides its YAML keys, how it is
#: tessellated (``tessellate(params, tolerance, segments) -> (trimesh.Trimesh,
#: segments around its main curve or None)``, in object space) and how far it
#: reaches from its origin (``bounding_radius(params) -> float``, for the
#: tessellation rule). ``params`` is the object's mapping (its model_dump).
SHAPES: dict[str, type] = {}


def register_shape(model: type) -> type:
    """Add an analytic shape model to SHAPES (its name: its ``shape`` literal).
    A model without ``tessellate`` or ``bounding_radius`` is an error. Only
    at import, from the tuple below: the schema's union of shapes
    (SceneObject) is built from SHAPES once, after it."""
    name = model.model_fields["shape"].annotation.__args__[0]
    for method in ("tessellate", "bounding_radius"):
        if getattr(model, method, None) is None:  # its own, or a shape base's (Placement has neither)
            raise TypeError(f"shape {name!r}: {model.__name__} defines no {method}(params, ...)")
    if name in SHAPES:
        raise ValueError(f"shape {name!r} is registered twice")
    SHAPES[name] = model
    return model


for _model in (Sphere, Box, Cylinder, Cone, Torus, Capsule, Plane):
    register_shape(_model)


def _object_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        return "mesh" if "mesh" in v else v.get("shape")
    return "mesh" if hasattr(v, "mesh") else getattr(v, "shape", None)


SceneObject = Annotated[
    Union[tuple(Annotated[m, Tag(k)] for k, m in SHAPES.items()) + (Annotated[MeshObject, Tag("mesh")],)],
    Discriminator(_object_kind),
]


class SceneConfig(Strict):
    background: Color = (0.05, 0.05, 0.07)
    ambient: Unit = DEFAULT_AMBIENT
    objects: list[SceneObject] = []


# ---------------------------------------------------------------------- cameras


def _non_negative(v: float) -> float:
    if not v >= 0:
        raise ValueError(f"must be >= 0, got {v}")
    return v


class ObliqueConfig(Strict):
    angle: Finite = 45.0  # degrees from +x of the receding axis on the screen
    factor: Annotated[float, AfterValidator(_finite), AfterValidator(_non_negative)] = 0.5  # 1 cavalier, 1/2 cabinet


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
    fov_y: Annotated[float, AfterValidator(_finite), AfterValidator(_fov)] = 40.0
    frustum: tuple[Finite, Finite, Finite, Finite] | None = None  # l, r, b, t at the near plane
    near: Positive = 0.1
    far: Annotated[float, AfterValidator(_positive), AfterValidator(_finite_or_inf)] = 100.0  # may be .inf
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


# ------------------------------------------------------------- sweep and output

EASES = ("linear", "smoothstep", "ease-in", "ease-out")
Value = scalar_or_list(Finite, list[Finite])


class Range(Strict):
    from_: Value = Field(alias="from")
    to: Value
    ease: Literal[EASES] = "linear"

    @model_validator(mode="after")
    def _same_shape(self):
        a, b = self.from_, self.to
        if isinstance(a, list) != isinstance(b, list) or (isinstance(a, list) and len(a) != len(b)):
            raise ValueError(f"from and to must have the same shape, got {a} and {b}")
        return self


class SweepConfig(Strict):
    frames: PositiveInt = 1
    vary: dict[str, Annotated[Union[Annotated[Range, Tag("range")], Annotated[list[Value], Tag("list")]],
                              Discriminator(lambda v: "list" if isinstance(v, list) else "range")]] = {}

    @model_validator(mode="after")
    def _lists_have_one_value_per_frame(self):
        for key, spec in self.vary.items():
            if isinstance(spec, list) and len(spec) != self.frames:
                raise PydanticCustomError(
                    "vary_length", "vary.{key}: a list needs one value per frame ({frames}), got {n}",
                    {"key": key, "frames": self.frames, "n": len(spec)})
        return self


AOVS = ("depth", "normal", "object_id", "coverage")
ANIMATIONS = ("mp4", "gif")


VECTOR_FORMATS = ("svg", "pdf")


def _one_or_list(v):
    """``svg`` stands for [svg], null for none."""
    return [] if v is None else [v] if isinstance(v, str) else v


def _unique(v: list) -> list:
    return list(dict.fromkeys(v))


VectorFormats = Annotated[list[Literal[VECTOR_FORMATS]], BeforeValidator(_one_or_list), AfterValidator(_unique)]


class OutputConfig(Strict):
    dir: Annotated[str | None, AfterValidator(_no_parent)] = None  # defaults to outputs/<name>
    aovs: list[Literal[AOVS]] = []  # any: one EXR per panel camera per frame (coverage is its A)
    exr: Literal["float", "half"] = "half"  # colour, A and normals (bench: exr); Z and id stay float
    bit_depth: Literal[8, 16] = 8  # PNG frames
    panels: Literal["combined", "separate"] = "combined"  # separate: each panel also on its own
    animation: list[Literal[ANIMATIONS]] = []
    fps: Positive = 24.0
    gif_width: PositiveInt | None = 960  # GIFs are scaled to this width (null: full size)
    vector: VectorFormats = []  # svg, pdf or both: each frame also as vector/frame_NNNN.svg / .pdf
    explorer: bool = False  # explorer/index.html: scrub the sweep, toggle the overlays (a complete sweep)


#: Inches per unit of a physical length (px lengths need no dpi).
LENGTH_UNITS = {"in": 1.0, "cm": 1.0 / 2.54, "mm": 1.0 / 25.4, "pt": 1.0 / 72.0}
_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(in|cm|mm|pt|px)\s*$")


def _length(v: Any) -> Any:
    """A length: a number of pixels, or a string with a unit (13.33in, 33.9cm, 339mm, 24pt, 2000px)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ValueError(f"must be a length such as 13.33in, 24pt or 2000px, got {_excerpt(v)}")
    if isinstance(v, str):
        m = _LENGTH.match(v)
        if not m:
            raise ValueError(f"must be a number with a unit (in, cm, mm, pt, px), e.g. 13.33in, got {_excerpt(v)}")
        number = float(m.group(1))
    else:
        number = float(v)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"must be a positive length, got {_excerpt(v)}")
    if number > MAX_MAGNITUDE:
        raise ValueError(f"must be within {MAX_MAGNITUDE:.0e}, got {number:.6g}")
    return v


def length_px(v, dpi: float) -> float:
    """A validated length in pixels at ``dpi`` (pixels per inch)."""
    if isinstance(v, str):
        m = _LENGTH.match(v)
        number, unit = float(m.group(1)), m.group(2)
        return number if unit == "px" else number * LENGTH_UNITS[unit] * dpi
    return float(v)


def _aspect(v: Any) -> Any:
    """W:H (16:9) or a positive number (1.7778)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ValueError(f"must be W:H (e.g. 16:9) or a number, got {_excerpt(v)}")
    try:
        ratio = aspect_ratio(v)
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"must be W:H (e.g. 16:9, 4:3) or a number, got {_excerpt(v)}") from None
    if not (math.isfinite(ratio) and MIN_ASPECT <= ratio <= 1.0 / MIN_ASPECT):
        raise ValueError(f"must be between 1:{1 / MIN_ASPECT:g} and {1 / MIN_ASPECT:g}:1, got {_excerpt(v)}")
    return v


def aspect_ratio(v) -> float:
    """Width / height of a validated aspect."""
    if isinstance(v, str):
        w, h = v.split(":")
        return float(w) / float(h)
    return float(v)


Length = Annotated[Any, AfterValidator(_length)]
#: Sheets narrower or taller than 1:10 are not slides or pages.
MIN_ASPECT = 0.1
#: A figure width below this many pixels has no room for frames and captions.
MIN_FIGURE_WIDTH_PX = 100


class FigureConfig(Strict):
    """A sheet of frames at chosen values of the primary camera's O, for a
    slide or a page: a target aspect, a width in physical units at ``dpi``,
    text sizes in points."""

    O: Annotated[list[Unit], Field(min_length=1)]
    columns: PositiveInt | None = None  # default: the count that fills the aspect best
    caption: str = "O = {O:.2f}"
    aspect: Annotated[Any, AfterValidator(_aspect)] = "16:9"  # W:H or a number
    width: Length | None = None  # e.g. 13.33in (at dpi), 2000px; default: frames at the panels' size
    dpi: PositiveInt = 300
    vector: VectorFormats = []  # svg, pdf or both: the sheet also as figure.svg / figure.pdf
    caption_size: Length | None = None  # e.g. 24pt; default the readable minimum
    text_size: Length | None = None  # panel text in the frames, e.g. 14pt; default the readable minimum

    @model_validator(mode="after")
    def _caption_formats(self):
        try:
            self.caption.format(O=0.5, u=0.5, frame=0)
        except Exception as exc:  # str.format can raise almost anything (AttributeError for {O.x})
            raise ValueError(f"caption: cannot format {self.caption!r} ({exc}); use {{O}}, {{u}} or {{frame}}") from None
        if self.width is not None and self.width_px < MIN_FIGURE_WIDTH_PX:
            raise PydanticCustomError("subkey", "width: {width} is {px} px at {dpi} dpi; give at least {least} px "
                                                "(or a higher dpi)",
                                      {"width": self.width, "px": self.width_px, "dpi": self.dpi,
                                       "least": MIN_FIGURE_WIDTH_PX})
        return self

    @property
    def aspect_ratio(self) -> float:
        return aspect_ratio(self.aspect)

    @property
    def width_px(self) -> int | None:
        """The sheet's width in pixels (inches times dpi), or None."""
        return None if self.width is None else int(math.floor(length_px(self.width, self.dpi) + 0.5))

    def size_px(self, key: str) -> int | None:
        """caption_size or text_size in pixels (points times dpi / 72), or None."""
        v = getattr(self, key)
        return None if v is None else max(1, int(math.floor(length_px(v, self.dpi) + 0.5)))


class ImageConfig(Strict):
    width: PositiveInt = 960
    height: PositiveInt = 540
    samples: PositiveInt = 1
    seed: int = 0


class TraceConfig(Strict):
    refine: bool = True  # float64 re-intersection of every hit with its triangle
    # packets: Embree's 16-ray packets (falls back to embree, with a warning, where its library will not load);
    # embree: embreex's one-ray API; reference: float64 BVH, exact and slow (tests, accuracy studies)
    backend: Literal[BACKENDS] = BACKENDS[0]


# ---------------------------------------------------------------------- overlay


class Toggle(Strict):
    """An overlay element; ``false`` (or ``true``) stands for {show: false}."""

    show: bool = True

    @model_validator(mode="before")
    @classmethod
    def _bool_shorthand(cls, data: Any) -> Any:
        return {"show": data} if isinstance(data, bool) else data


class ViewVolumeOverlay(Toggle):
    edges: bool = True
    faces: bool = True
    color: Color = (0.55, 0.8, 1.0)
    opacity: Unit = 0.12  # of the faces
    width: Positive = 1.5  # px, of the edges
    far: Positive | None = None  # eye depth of the far face to draw when far = inf


class ImagePlaneOverlay(Toggle):
    opacity: Unit = 0.95


COLOR_BY = ("none", "distance", "depth", "ndc-depth")


def _known_colormap(name: str) -> str:
    from matplotlib import colormaps  # the registry the overlays draw from

    if name not in colormaps:
        close = difflib.get_close_matches(name, list(colormaps), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else " (see matplotlib's colormap list)"
        raise ValueError(f"unknown colormap {_excerpt(name)}{hint}")
    return name


class RaysOverlay(Toggle):
    grid: tuple[PositiveInt, PositiveInt] = (9, 5)
    sampling: Literal["image", "far-plane"] = "image"
    extend: bool = True  # dashed continuation from the near plane to the centre of projection
    probes: bool = True  # far-plane sampling: draw the probes from the far plane (dashed)
    markers: bool = True  # discs on the hits
    marker_radius: Positive = 3.0
    pixels: bool = True  # mark the sampled pixels on the primary panel
    misses: bool = False  # rays that hit nothing, drawn to the far plane
    width: Positive = 1.5
    color: Color = (1.0, 0.82, 0.3)
    color_by: Literal[COLOR_BY] = "none"
    colormap: Annotated[str, AfterValidator(_known_colormap)] = "viridis"  # any matplotlib colormap
    range: tuple[Finite, Finite] | None = None  # of color_by; default from the scene's bounds
    legend: bool = True
    labels: bool = False  # per-ray distance labels, placed so they do not overlap


class VirtualEyeOverlay(Toggle):
    color: Color = (1.0, 0.4, 0.4)
    radius: Positive = 6.0


class LabelsOverlay(Toggle):
    titles: bool = True
    O: bool = True
    matrix: bool = True
    size: Positive | None = None  # px; default height / 30


class OverlayConfig(Strict):
    view_volume: ViewVolumeOverlay = ViewVolumeOverlay()
    image_plane: ImagePlaneOverlay = ImagePlaneOverlay()
    rays: RaysOverlay = RaysOverlay()
    virtual_eye: VirtualEyeOverlay = VirtualEyeOverlay()
    labels: LabelsOverlay = LabelsOverlay()


# ---------------------------------------------------------------------- theme

#: Named themes, sRGB: dark (the default) for screens, light for white slides
#: and printed notes. ``background`` is the scene's default background;
#: ``view_volume``, ``rays`` and ``virtual_eye`` the overlays' default colours;
#: ``backdrop`` is what label backdrops blend towards, at least
#: ``backdrop_opacity`` (``matrix_opacity`` for the matrix box) and as much
#: more as each text needs to reach its WCAG contrast.
THEMES = {
    "dark": {"background": (0.05, 0.05, 0.07), "text": (0.965, 0.965, 0.965), "dim": (0.87, 0.87, 0.87),
             "highlight": (1.0, 0.77, 0.25), "backdrop": (0.0, 0.0, 0.0), "backdrop_opacity": 0.45,
             "matrix_opacity": 0.85, "view_volume": (0.55, 0.8, 1.0), "rays": (1.0, 0.82, 0.3),
             "virtual_eye": (1.0, 0.4, 0.4), "screen": (0.95, 0.95, 0.98), "figure_background": (0.1, 0.1, 0.11)},
    "light": {"background": (0.98, 0.98, 0.97), "text": (0.08, 0.08, 0.1), "dim": (0.3, 0.3, 0.33),
              "highlight": (0.72, 0.28, 0.0), "backdrop": (1.0, 1.0, 1.0), "backdrop_opacity": 0.6,
              "matrix_opacity": 0.85, "view_volume": (0.1, 0.35, 0.8), "rays": (0.85, 0.4, 0.0),
              "virtual_eye": (0.8, 0.1, 0.15), "screen": (0.25, 0.25, 0.3), "figure_background": (1.0, 1.0, 1.0)},
}
#: Overlay colours a theme sets when the config does not: (overlay key, theme key).
THEMED_OVERLAY_COLOURS = (("view_volume", "view_volume"), ("rays", "rays"), ("virtual_eye", "virtual_eye"))


class ThemeConfig(Strict):
    """``theme: dark | light`` or ``theme: {name: light, text: [...], ...}``:
    every colour of the theme can be set; what is not set comes from ``name``."""

    name: Literal[tuple(THEMES)] = "dark"
    background: Color
    text: Color
    dim: Color  # secondary text: the matrix heading, the legend's unit
    highlight: Color  # matrix entries that changed since the previous frame
    backdrop: Color
    backdrop_opacity: Unit
    matrix_opacity: Unit
    view_volume: Color
    rays: Color
    virtual_eye: Color
    screen: Color  # an off-axis camera's physical screen
    figure_background: Color

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data: Any) -> Any:
        if isinstance(data, str):
            data = {"name": data}
        if isinstance(data, dict):  # an unknown name is reported on its own, over the dark theme
            name = data.get("name", "dark")
            data = {**THEMES[name if isinstance(name, str) and name in THEMES else "dark"], **data}
        return data


def _theme_value(theme: Any, key: str):
    """What ``theme`` (raw YAML) gives for ``key``, or the dark theme's when it
    is not a valid theme (its own error is reported by ThemeConfig)."""
    name = theme if isinstance(theme, str) else theme.get("name", "dark") if isinstance(theme, dict) else "dark"
    preset = THEMES.get(name, THEMES["dark"]) if isinstance(name, str) else THEMES["dark"]
    value = theme.get(key) if isinstance(theme, dict) else None
    ok = isinstance(value, (list, tuple)) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1 for v in value)
    return list(value) if ok else list(preset[key])


def _themed_defaults(data: dict) -> dict:
    """The raw config with the theme's scene background and overlay colours
    filled in where the config does not set them."""
    theme = data.get("theme")
    if theme is None:
        return data
    data = dict(data)
    scene = data.get("scene", {})
    if isinstance(scene, dict) and "background" not in scene:
        data["scene"] = {**scene, "background": _theme_value(theme, "background")}
    overlay = data.get("overlay", {})
    if isinstance(overlay, dict):
        overlay = dict(overlay)
        for key, colour in THEMED_OVERLAY_COLOURS:
            sub = overlay.get(key, {})
            sub = {"show": True} if sub is True else sub
            if isinstance(sub, dict) and "color" not in sub:
                overlay[key] = {**sub, "color": _theme_value(theme, colour)}
        data["overlay"] = overlay
    return data


# ---------------------------------------------------------------------- limits

#: Peak bytes per panel pixel of rendering and writing one frame: measured
#: 49-83 (primary alone to two panels with every AOV), with a margin.
BYTES_PER_PANEL_PIXEL = 96
#: Bytes per pixel of a figure sheet (float32 RGB) and per sampled ray
#: (its record, segments and label), for the same estimate.
BYTES_PER_SHEET_PIXEL = 12
BYTES_PER_SAMPLED_RAY = 1024
GIB = 1 << 30


class LimitsConfig(Strict):
    """Resource ceilings, checked before anything is allocated or written.
    They keep a typo (``width: 100000``) from taking the machine down; raise
    them for a job that really needs more."""

    frames: PositiveInt = 10_000  # frames in a sweep (each is validated up front)
    memory_gib: Positive = 8.0  # estimated peak memory of one frame (or the figure sheet) per process
    rays: PositiveInt = 100_000  # sampled projection rays per frame (overlay.rays.grid)
    samples: PositiveInt = 1024  # image.samples


# ----------------------------------------------------------------- panel kinds

#: Names of panel kinds ``panels:`` accepts besides cameras: the built-in ones
#: (their sections are below); ``panels.register`` adds any other kind.
PANEL_KINDS = ["ndc", "depth"]


class NdcPanelConfig(Strict):
    """The canonical view volume panel: the scene as P(O) maps it, seen by its
    own camera in display space (x_n, y_n, -z_n), where the ndc cube is [-1, 1]^3."""

    eye: Vec3 = (3.4, 2.6, 4.6)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: Annotated[float, AfterValidator(_finite), AfterValidator(_fov)] = 40.0
    stage: Literal["clip", "ndc"] | None = None  # shorthand for divide 0 or 1
    divide: Unit = 1.0  # xyz_c / w_c^divide: 0 clip space, 1 ndc; sweep it to animate the divide

    @model_validator(mode="before")
    @classmethod
    def _stage_is_a_divide(cls, data: Any) -> Any:
        """``stage: clip`` is ``divide: 0`` and ``stage: ndc`` is ``divide: 1`` (the model stays frozen)."""
        if isinstance(data, dict) and data.get("stage") in ("clip", "ndc"):
            if "divide" in data:
                raise ValueError("give stage or divide, not both")
            data = {**data, "divide": 0.0 if data["stage"] == "clip" else 1.0}
        return data

    @model_validator(mode="after")
    def _pose(self):
        try:
            spaces.look_at(self.eye, self.target, self.up)
        except ValueError as exc:
            raise ValueError(f"eye/target/up: {exc}") from None
        return self


class DepthPanelConfig(Strict):
    """The depth panel: z_n against eye depth, and a depth buffer's resolution."""

    format: Literal[DEPTH_FORMATS] = "unorm24"


#: More worker processes than any machine has cores is a typo.
MAX_WORKERS = 1024


class Config(Strict):
    name: Annotated[str, AfterValidator(_file_stem)] = "projrender"
    output: OutputConfig = OutputConfig()
    image: ImageConfig = ImageConfig()
    scene: SceneConfig = SceneConfig()
    cameras: dict[str, CameraConfig]
    sweep: SweepConfig = SweepConfig()
    panels: list[str] = ["primary"]
    layout: Literal["row", "column", "grid"] = "row"
    overlay: OverlayConfig = OverlayConfig()
    ndc_panel: NdcPanelConfig = NdcPanelConfig()
    depth_panel: DepthPanelConfig = DepthPanelConfig()
    trace: TraceConfig = TraceConfig()
    figure: FigureConfig | None = None
    executor: Literal["local", "dask"] = "local"
    scheduler: str | None = None  # a dask.distributed scheduler address
    workers: Annotated[int, Field(ge=1, le=MAX_WORKERS)] = 1  # processes (local) or LocalCluster workers
    limits: LimitsConfig = LimitsConfig()
    theme: ThemeConfig = ThemeConfig()

    @model_validator(mode="before")
    @classmethod
    def _theme(cls, data: Any) -> Any:
        return _themed_defaults(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _cameras_and_panels(self):
        if "primary" not in self.cameras:
            raise ValueError("cameras: a 'primary' camera is required")
        if not self.panels:
            raise ValueError("panels: list at least one panel")
        for name in PANEL_KINDS:
            if name in self.cameras:
                raise ValueError(f"cameras: '{name}' is a panel kind; give the camera another name")
        for i, p in enumerate(self.panels):
            if p not in self.cameras and p not in PANEL_KINDS:
                raise PydanticCustomError("panel", "panels[{i}]: no camera or panel kind named '{p}' "
                                                   "(cameras: {names}; kinds: {kinds})",
                                          {"i": i, "p": p, "names": ", ".join(self.cameras),
                                           "kinds": ", ".join(PANEL_KINDS)})
        return self

    @model_validator(mode="after")
    def _cameras_render(self):
        for name, c in self.cameras.items():
            problem = camera_problem(c, self.image.width, self.image.height)
            if problem:
                raise ValueError(f"cameras.{name}: {problem}")
        return self

    @model_validator(mode="after")
    def _within_limits(self):
        lim, img = self.limits, self.image
        if self.sweep.frames > lim.frames:
            raise ValueError(f"sweep.frames: {self.sweep.frames} frames exceed limits.frames ({lim.frames}); "
                             f"raise limits.frames to render more")
        if img.samples > lim.samples:
            raise ValueError(f"image.samples: {img.samples} exceeds limits.samples ({lim.samples}); "
                             f"raise limits.samples if you mean it")
        rays = self.overlay.rays.grid[0] * self.overlay.rays.grid[1]
        if self.overlay.rays.show and rays > lim.rays:
            raise ValueError(f"overlay.rays.grid: {rays} sampled rays exceed limits.rays ({lim.rays}); "
                             f"use a smaller grid or raise limits.rays")
        pixels = img.width * img.height
        need = len(self.panels) * pixels * BYTES_PER_PANEL_PIXEL + rays * BYTES_PER_SAMPLED_RAY
        what = f"a frame of {len(self.panels)} panel(s) of {img.width}x{img.height} pixels"
        if self.figure is not None:
            sheet = len(self.figure.O) * len(self.panels) * pixels * BYTES_PER_SHEET_PIXEL
            if self.figure.width is not None:  # the sheet at its own size, and its cells
                w = self.figure.width_px
                sheet = max(sheet, 2 * int(w * w / self.figure.aspect_ratio) * BYTES_PER_SHEET_PIXEL)
            if sheet > need:
                need, what = need + sheet, f"the figure sheet of {len(self.figure.O)} frames"
        if need > lim.memory_gib * GIB:
            raise ValueError(f"image: {what} needs about {need / GIB:.3g} GiB (limits.memory_gib: "
                             f"{lim.memory_gib:g}); lower image.width and image.height (or the panels, "
                             f"or figure.O), or raise limits.memory_gib")
        return self

    def digest(self) -> str:
        """sha256 of the canonical JSON of everything that decides the frames'
        files (not where they go, how they are scheduled, or what is made of
        them afterwards: animations and figures)."""
        data = self.model_dump(mode="json", by_alias=True)
        for key in NOT_IN_DIGEST:
            data.pop(key, None)
        for key in OUTPUT_NOT_IN_DIGEST:
            data["output"].pop(key, None)
        text = json.dumps(data, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


#: Keys that do not change any frame's files.
NOT_IN_DIGEST = ("figure", "executor", "scheduler", "workers", "limits")
OUTPUT_NOT_IN_DIGEST = ("dir", "animation", "fps", "gif_width", "explorer")


# ----------------------------------------------------------------- formatting

#: union members pydantic names in error locations; they are not YAML keys
_UNION_TAGS = {"number", "list", "range", "shear", "preset"}
#: rules whose message starts with the sub-key it is about ('vary.x: ...')
_SUBKEY_RULES = ("vary_length", "panel", "subkey")


def format_loc(loc) -> str:
    """('scene', 'objects', 0, 'sphere', 'radius') -> 'scene.objects[0].radius'."""
    out, prev = "", None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _UNION_TAGS or "[" in str(part) or str(part).startswith("function-"):
            pass
        elif isinstance(prev, int) and (part in SHAPES or part == "mesh"):
            pass  # the object kind pydantic picked, not a key of the YAML
        else:
            out += ("." if out else "") + str(part)
        prev = part
    return out


#: Longest quotation of a bad value in an error message: a message names the
#: value, it does not reproduce it (a YAML alias bomb expands to megabytes).
MAX_EXCERPT = 60
_SHORT_REPR = reprlib.Repr()
for _attr, _n in dict(maxlevel=2, maxdict=3, maxlist=4, maxtuple=4, maxset=3, maxstring=MAX_EXCERPT, maxlong=24,
                      maxother=MAX_EXCERPT).items():
    setattr(_SHORT_REPR, _attr, _n)


def _excerpt(value) -> str:
    """A short, bounded repr of any value, for error messages."""
    text = _SHORT_REPR.repr(value)
    return text if len(text) <= MAX_EXCERPT else text[:MAX_EXCERPT - 3] + "..."


def _message(err: dict) -> str:
    kind, ctx = err["type"], err.get("ctx") or {}
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind in ("union_tag_invalid",):
        tag = ctx.get("tag", "")
        close = difflib.get_close_matches(str(tag).strip("'"), list(SHAPES), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"unknown shape {tag}; expected one of {', '.join(SHAPES)} (or a 'mesh' file){hint}"
    if kind == "union_tag_not_found":
        return f"each object needs a 'shape' ({', '.join(SHAPES)}) or a 'mesh' file"
    if kind == "missing":
        return "required key is missing"
    text = err["msg"]
    if "input" in err and kind not in ("unknown_key",) + _SUBKEY_RULES:
        text += f", got {_excerpt(err['input'])}"
    return text


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """One line per problem: 'key.path: rule, got value'. Duplicates (one per
    union member tried) are folded."""
    lines = []
    for err in exc.errors():
        where = format_loc(err["loc"])
        msg = _message(err)
        if err["type"] in _SUBKEY_RULES:
            head, msg = msg.split(": ", 1)  # the rule names a sub-key itself
            where = f"{where}.{head}" if where else head
        where = f"{prefix}.{where}" if prefix and where else (prefix or where)
        line = f"{where}: {msg}" if where else msg
        if line not in lines:
            lines.append(line)
    return "\n".join(lines)


# ---------------------------------------------------------------------- loading

#: Deepest nesting of YAML lists and mappings: a config needs about six; the
#: parser recurses per level, and Python's stack ends near a thousand.
MAX_YAML_DEPTH = 64
#: Most values a config may hold once its aliases are expanded: vary lists
#: with one value per frame at limits.frames stay far below it; an alias
#: bomb (a few hundred bytes naming each other) does not.
MAX_YAML_VALUES = 2_000_000
#: Longest integer literal: Python refuses to convert 4300 digits or more,
#: and no key of a config needs more than a handful.
MAX_INT_DIGITS = 100


def with_source(source: str, text: str) -> str:
    """Prefix every line of an error text with the file (or other source) it is about."""
    if not source:
        return text
    return "\n".join(f"{source}: {line}" for line in text.splitlines())


def _quoted(value) -> str:
    return "'" + str(value)[:MAX_EXCERPT] + ("...'" if len(str(value)) > MAX_EXCERPT else "'")


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing what would crash or mislead later:
    duplicate keys (PyYAML keeps the last silently), nesting deeper than
    MAX_YAML_DEPTH and integer literals longer than MAX_INT_DIGITS."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    line = key_node.start_mark.line + 1
                    if key_node.value in seen:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"key {_quoted(key_node.value)} is given twice (lines {seen[key_node.value]} "
                                        f"and {line}); keep one", key_node.start_mark)
                    seen[key_node.value] = line
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):
        digits = sum(ch.isdigit() for ch in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (at most {MAX_INT_DIGITS})", node.start_mark)
        return super().construct_yaml_int(node)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def _expanded_size(data, limit: int) -> int:
    """How many values ``data`` holds with every alias expanded (shared
    objects counted each time they are reached), stopping past ``limit``.
    Linear in the number of distinct objects: sizes are memoised by identity."""
    sizes: dict[int, int] = {}

    def size(node) -> int:
        if not isinstance(node, (dict, list)):
            return 1
        key = id(node)
        if key not in sizes:
            sizes[key] = limit + 1  # a cycle (impossible with the safe loader) counts as too big
            children = node.items() if isinstance(node, dict) else ((None, v) for v in node)
            total = 1
            for k, v in children:
                total += size(k) + size(v) if k is not None else size(v)
                if total > limit:
                    break
            sizes[key] = total
        return sizes[key]

    return size(data)


def parse_yaml(text: str | bytes, source: str = "") -> dict:
    """The mapping a config text holds, or ConfigError (one line, with line
    and column where the parser knows them). bytes must be UTF-8."""
    where = f"{source}: " if source else ""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = text[:exc.start].count(b"\n") + 1
            column = exc.start - (text.rfind(b"\n", 0, exc.start) + 1) + 1
            raise ConfigError(f"{where}not UTF-8 text: byte 0x{text[exc.start]:02x} at line {line}, "
                              f"column {column}") from None
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        if mark is None and hasattr(exc, "position"):  # a reader error: a character YAML does not allow
            line = text[:exc.position].count("\n")
            mark = yaml.Mark("", exc.position, line, exc.position - (text.rfind("\n", 0, exc.position) + 1),
                             None, None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or str(exc)
        problem = " ".join(str(problem).split())[:2 * MAX_EXCERPT]
        kind = "YAML syntax error" if isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError)) \
            else "YAML error"
        raise ConfigError(f"{where}{kind}{at}: {problem}") from None
    except RecursionError:
        raise ConfigError(f"{where}YAML error: nested too deeply (at most {MAX_YAML_DEPTH} levels)") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}the top level must be a mapping of keys, got {type(data).__name__}")
    if _expanded_size(data, MAX_YAML_VALUES) > MAX_YAML_VALUES:
        raise ConfigError(f"{where}the YAML expands to more than {MAX_YAML_VALUES} values "
                          f"(aliases repeating aliases?); a config needs far fewer")
    return data


def read_yaml(path: Path) -> dict:
    """The YAML mapping of a config file, or ConfigError naming the file."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read config ({exc.strerror or exc})") from None
    data = parse_yaml(text, str(path))
    data.setdefault("name", path.stem)
    return data


def validate(data: dict, prefix: str = "", source: str = "") -> Config:
    """Validate a raw mapping; ConfigError with key paths on failure (one
    line per problem, each starting with ``source``)."""
    try:
        with np.errstate(all="ignore"):  # overflow is judged by the rules, not printed by numpy
            return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(with_source(source, format_validation_error(exc, prefix))) from None
    except RecursionError:
        raise ConfigError(with_source(source, f"nested too deeply (at most {MAX_YAML_DEPTH} levels)")) from None
