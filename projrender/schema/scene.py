"""``scene``: the background, the ambient share and the objects, each an
analytic shape (``shapes``) or a mesh file, told apart by their keys."""

from __future__ import annotations

from typing import Annotated, Any, Union

from pydantic import Discriminator, Field, Tag

from .shapes import SHAPES, Placement
from .types import Color, Strict, Unit

#: Share of the object colour that does not depend on the light (headlight Lambert).
DEFAULT_AMBIENT = 0.2


class MeshObject(Placement):
    """``mesh: FILE``: a triangle mesh in any format trimesh reads (OBJ, PLY,
    STL, glTF/GLB scenes flattened with their node transforms); materials
    are ignored. A file that cannot be read (missing, a name too long, not
    mesh data) is an error naming the key, e.g.
    ``scene.objects[0].mesh: cannot read FILE: File name too long``."""

    mesh: Annotated[str, Field(description="The mesh file, relative to the config file's folder.")]


def object_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        return "mesh" if "mesh" in v else v.get("shape")
    return "mesh" if hasattr(v, "mesh") else getattr(v, "shape", None)


SceneObject = Annotated[
    Union[tuple(Annotated[m, Tag(k)] for k, m in SHAPES.items()) + (Annotated[MeshObject, Tag("mesh")],)],
    Discriminator(object_kind),
]


class SceneConfig(Strict):
    """What the cameras see: the objects, shaded by a headlight (Lambert, the
    light at the eye) and an ambient share, in front of a background.

    Bad geometry never crashes a render: faces with out-of-range indices (an
    OBJ that trimesh refuses for one is read face by face), non-finite
    vertices or zero area (relative to the object's bounding box) are dropped
    and counted, non-manifold edges are reported, and an empty mesh or scene
    is a warning (the frame shows the background). Warnings go to stderr and
    into ``manifest.json``.

    Small objects are as good as large ones: nothing depends on the unit of
    length (shapes are revolved and boxes built without absolute
    tolerances), so a scene in millimetres and the same scene in metres,
    cameras included, have the same triangles and the same coverage. Sizes
    float64 cannot resolve (a 0.25 tube on a 1e16 ring) are dropped as
    zero-area faces with a warning; any positive size gives a segment count
    in [8, 1024], never an exception."""

    background: Color = Field((0.05, 0.05, 0.07), description="The colour behind the objects, sRGB; not given: the "
                                                              "theme's `background`.")
    ambient: Unit = Field(DEFAULT_AMBIENT, description="The share of an object's colour that does not depend on "
                                                       "the light, in [0, 1].")
    objects: list[SceneObject] = Field([], description="The objects, each an analytic `shape` or a `mesh` file.")
