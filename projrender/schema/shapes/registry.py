"""The analytic shapes by name (``shape:`` in a scene object).

A shape is one pydantic model (a ``base.Placement``) with its own YAML keys,
its mesh in object space and its reach:

``tessellate(params, tolerance, segments=None) -> (Mesh, segments or None)``
    the mesh to a chord ``tolerance`` (object units), or with ``segments``
    around its main curve whatever the tolerance; the segments used (None
    for flat shapes);
``bounding_radius(params) -> float``
    the radius of a sphere about its origin that encloses it (the
    tessellation rule needs it).

``params`` is the object's mapping (its model_dump). Each shape's module
registers it at its bottom; the schema's union of objects is built from
SHAPES once, when the package is imported (docs/design.md, "Adding a shape").
"""

from __future__ import annotations

from ...registry import Registry

SHAPES = Registry("shape")


def register_shape(model: type) -> type:
    """Add an analytic shape model to SHAPES under its ``shape`` literal. A
    model without ``tessellate`` or ``bounding_radius`` is an error."""
    name = model.model_fields["shape"].annotation.__args__[0]
    for method in ("tessellate", "bounding_radius"):
        if getattr(model, method, None) is None:  # its own, or a shape base's (Placement has neither)
            raise TypeError(f"shape {name!r}: {model.__name__} defines no {method}(params, ...)")
    return SHAPES.register(name, model)
