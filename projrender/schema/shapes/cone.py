"""``shape: cone``: a cone along +y, base at -height/2, apex at +height/2."""

from __future__ import annotations

from typing import Literal

import numpy as np

from .base import RadiusHeight
from .registry import register_shape


class Cone(RadiusHeight):
    shape: Literal["cone"]

    @staticmethod
    def profile(r: float, h: float) -> np.ndarray:
        return np.array([[0, -h / 2], [r, -h / 2], [0, h / 2]])


register_shape(Cone)
