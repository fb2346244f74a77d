"""``scene``: the background, the ambient share and the objects, each an
analytic shape (``shapes``) or a mesh file, told apart by their keys."""

from __future__ import annotations

from typing import Annotated, Any, Union

from pydantic import Discriminator, Tag

from .shapes import SHAPES, Placement
from .types import Color, Strict, Unit

#: Share of the object colour that does not depend on the light (headlight Lambert).
DEFAULT_AMBIENT = 0.2


class MeshObject(Placement):
    mesh: str  # a file trimesh reads, relative to the config file's folder


def object_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        return "mesh" if "mesh" in v else v.get("shape")
    return "mesh" if hasattr(v, "mesh") else getattr(v, "shape", None)


SceneObject = Annotated[
    Union[tuple(Annotated[m, Tag(k)] for k, m in SHAPES.items()) + (Annotated[MeshObject, Tag("mesh")],)],
    Discriminator(object_kind),
]


class SceneConfig(Strict):
    background: Color = (0.05, 0.05, 0.07)
    ambient: Unit = DEFAULT_AMBIENT
    objects: list[SceneObject] = []
