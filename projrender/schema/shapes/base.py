"""What every scene object has (its placement and colour), and the base of
the shapes sized by a radius and a height."""

from __future__ import annotations

import math

from pydantic import model_validator

from ..types import Color, Positive, PositiveVec3, Strict, Vec3, scalar_or_list
from .tessellate import revolve, segments_for

#: Shapes curved in two directions get half the chord tolerance in each
#: (their facets bend both ways).
CURVED_TWO_WAYS = 0.5


class Placement(Strict):
    """Where an object goes and its colour: world = T(translate) Rz Ry Rx S(scale) object."""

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
