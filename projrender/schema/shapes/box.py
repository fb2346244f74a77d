"""``shape: box``: an axis-aligned box about the origin."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..types import Positive, PositiveVec3, scalar_or_list
from .base import Placement
from .registry import register_shape
from .tessellate import Mesh

#: The unit cube's corners, x slowest, and two triangles a face, wound outward
#: (made at unit size and scaled: no absolute tolerance anywhere).
UNIT_CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
UNIT_FACES = np.array([[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4],
                       [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]], np.int64)


class Box(Placement):
    """``shape: box``: a box centred on its origin, its edges along the axes."""

    shape: Annotated[Literal["box"], Field(description="`box`.")]
    size: scalar_or_list(Positive, PositiveVec3) = Field(1.0, description="Edge lengths: a number (a cube) or "
                                                                         "[x, y, z], each > 0.")

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        size = np.broadcast_to(np.asarray(p["size"], float), (3,))
        return Mesh(UNIT_CORNERS * size, UNIT_FACES.copy()), None

    @staticmethod
    def bounding_radius(p) -> float:
        return float(np.linalg.norm(np.broadcast_to(np.asarray(p["size"], float), (3,)))) / 2


register_shape(Box)
