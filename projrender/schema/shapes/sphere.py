"""``shape: sphere``: a UV sphere about the origin."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field

from ..types import Positive
from .base import CURVED_TWO_WAYS, Placement
from .registry import register_shape
from .tessellate import arc, revolve, segments_for


class Sphere(Placement):
    """``shape: sphere``: a UV sphere centred on its origin."""

    shape: Annotated[Literal["sphere"], Field(description="`sphere`.")]
    radius: Positive = Field(1.0, description="Radius, > 0.")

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


register_shape(Sphere)
