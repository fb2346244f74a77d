"""``shape: capsule``: a cylinder with hemispherical caps along +y."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..types import Positive
from .base import CURVED_TWO_WAYS, RadiusHeight
from .registry import register_shape
from .tessellate import arc, revolve, segments_for


class Capsule(RadiusHeight):
    """``shape: capsule``: a cylinder with hemispherical caps, along +y,
    centred on its origin."""

    shape: Annotated[Literal["capsule"], Field(description="`capsule`.")]
    height: Positive = Field(2.0, description="Length along the y axis end to end, caps included; at least "
                                              "2 × radius.")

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


register_shape(Capsule)
