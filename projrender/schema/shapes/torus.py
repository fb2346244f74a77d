"""``shape: torus``: a ring in the xz plane about the origin."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..types import Positive
from .base import CURVED_TWO_WAYS, Placement
from .registry import register_shape
from .tessellate import arc, revolve, segments_for


class Torus(Placement):
    """``shape: torus``: a ring in the xz plane, centred on its origin."""

    shape: Annotated[Literal["torus"], Field(description="`torus`.")]
    radii: tuple[Positive, Positive] = Field((1.0, 0.25), description="[major, minor]: the radius of the ring's "
                                                                      "centre line and of its tube; major > minor.")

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


register_shape(Torus)
