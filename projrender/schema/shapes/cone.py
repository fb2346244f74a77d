"""``shape: cone``: a cone along +y, base at -height/2, apex at +height/2."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from .base import RadiusHeight
from .registry import register_shape


class Cone(RadiusHeight):
    """``shape: cone``: a cone along +y, centred on its origin: the base at
    −height/2, the apex at +height/2."""

    shape: Annotated[Literal["cone"], Field(description="`cone`.")]

    @staticmethod
    def profile(r: float, h: float) -> np.ndarray:
        return np.array([[0, -h / 2], [r, -h / 2], [0, h / 2]])


register_shape(Cone)
