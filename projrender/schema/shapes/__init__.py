"""The analytic shapes, one module each (its keys, its mesh, its bounds), and
their registry (``registry.SHAPES``). Importing the package registers every
built-in shape, in the order errors list them."""

from . import sphere, box, cylinder, cone, torus, capsule, plane  # noqa: F401  (each registers itself)
from .base import Placement
from .registry import SHAPES, register_shape
from .tessellate import MAX_SEGMENTS, MIN_SEGMENTS, Mesh, segments_for

__all__ = ["SHAPES", "register_shape", "Placement", "Mesh", "MAX_SEGMENTS", "MIN_SEGMENTS", "segments_for"]
