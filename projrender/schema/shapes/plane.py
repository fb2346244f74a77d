"""``shape: plane``: a rectangle in the xz plane, normal +y, two triangles."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..types import Positive
from .base import Placement
from .registry import register_shape
from .tessellate import Mesh


class Plane(Placement):
    """``shape: plane``: a rectangle in the xz plane, centred on its origin,
    normal +y: two triangles."""

    shape: Annotated[Literal["plane"], Field(description="`plane`.")]
    size: tuple[Positive, Positive] = Field((10.0, 10.0), description="Lengths along x and z, each > 0.")

    @staticmethod
    def tessellate(p, tolerance: float, segments: int | None = None):
        sx, sz = p["size"]
        v = np.array([[-sx, 0, -sz], [sx, 0, -sz], [sx, 0, sz], [-sx, 0, sz]]) / 2.0
        return Mesh(v, np.array([[0, 2, 1], [0, 3, 2]], np.int64)), None

    @staticmethod
    def bounding_radius(p) -> float:
        return float(np.hypot(*p["size"])) / 2


register_shape(Plane)
