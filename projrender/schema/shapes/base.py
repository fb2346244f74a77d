"""What every scene object has (its placement and colour), and the base of
the shapes sized by a radius and a height."""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from ..types import Color, PathName, Positive, PositiveVec3, Strict, Vec3, scalar_or_list
from .tessellate import revolve, segments_for

#: Shapes curved in two directions get half the chord tolerance in each
#: (their facets bend both ways).
CURVED_TWO_WAYS = 0.5


class Placement(Strict):
    """The keys of every scene object, an analytic ``shape`` or a ``mesh``
    file: where it goes, and its colour. An object is placed by

        world = T(translate) · Rz · Ry · Rx · S(scale) · object

    ``center`` picks the translation for you: use it to place a mesh stored
    away from its origin. The analytic shapes are centred on their origin,
    so for them ``center`` and ``translate`` agree unless a rotation makes
    the bounding box lopsided (a turned cone), or an odd segment count does
    (by at most half the chord error)."""

    center: Vec3 | None = Field(None, description="Where the centre of the object's world bounding box (after "
                                                  "rotate and scale, as tessellated, bad faces dropped) goes, "
                                                  "exactly; not with `translate`. Null: placed by `translate`.")
    translate: Vec3 | None = Field(None, description="Where the object's origin goes (a mesh file's own origin, "
                                                     "wherever its vertices are); not with `center`. Null (and no "
                                                     "`center`): [0, 0, 0].")
    rotate: Vec3 = Field((0.0, 0.0, 0.0), description="Rotation in degrees about x, then y, then z.")
    scale: scalar_or_list(Positive, PositiveVec3) = Field(1.0, description="A number or [sx, sy, sz], each > 0.")
    color: Color = Field((0.8, 0.8, 0.8), description="The object's colour, sRGB.")
    name: PathName | None = Field(None, description="The object's name in warnings, the manifest and the "
                                                    "sidecars, a plain name as the job's; null: `objects[i] (shape)`.")

    @model_validator(mode="after")
    def _one_offset(self):
        if self.center is not None and self.translate is not None:
            raise ValueError("give center (where the bounding-box centre goes) or translate "
                             "(where the origin goes), not both")
        return self


class RadiusHeight(Placement):
    """A solid of revolution sized by its radius and its height along the
    axis (y), centred on its origin: the corner of its axial section is the
    farthest point. A subclass gives its ``profile(r, h)`` (k, 2) polyline
    from the bottom of the axis to its top (or its own ``tessellate``)."""

    radius: Positive = Field(0.5, description="Radius about the y axis, > 0.")
    height: Positive = Field(1.0, description="Length along the y axis, > 0.")

    @staticmethod
    def bounding_radius(p) -> float:
        return float(math.hypot(p["radius"], p["height"] / 2))

    @classmethod
    def tessellate(cls, p, tolerance: float, segments: int | None = None):
        """The ``profile`` (r, y) polyline revolved about y into enough segments for ``tolerance``."""
        r, h = p["radius"], p["height"]
        n = segments_for(r, tolerance, segments)
        return revolve(cls.profile(r, h), n), n
