"""``shape: cylinder``: a capped cylinder along +y, centred on the origin."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from .base import RadiusHeight
from .registry import register_shape


class Cylinder(RadiusHeight):
    """``shape: cylinder``: a capped cylinder along +y, centred on its origin."""

    shape: Annotated[Literal["cylinder"], Field(description="`cylinder`.")]

    @staticmethod
    def profile(r: float, h: float) -> np.ndarray:
        return np.array([[0, -h / 2], [r, -h / 2], [r, h / 2], [0, h / 2]])


register_shape(Cylinder)
