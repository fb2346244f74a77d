"""``sweep``: how many frames, and ``vary``: a dotted key to a range (with an
ease) or to one value per frame. ``frames.py`` applies it."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Discriminator, Field, Tag, model_validator
from pydantic_core import PydanticCustomError

from .types import Finite, PositiveInt, Strict, scalar_or_list


EASES = ("linear", "smoothstep", "ease-in", "ease-out")
Value = scalar_or_list(Finite, list[Finite])


class Range(Strict):
    from_: Value = Field(alias="from")
    to: Value
    ease: Literal[EASES] = "linear"

    @model_validator(mode="after")
    def _same_shape(self):
        a, b = self.from_, self.to
        if isinstance(a, list) != isinstance(b, list) or (isinstance(a, list) and len(a) != len(b)):
            raise ValueError(f"from and to must have the same shape, got {a} and {b}")
        return self


class SweepConfig(Strict):
    frames: PositiveInt = 1
    vary: dict[str, Annotated[Union[Annotated[Range, Tag("range")], Annotated[list[Value], Tag("list")]],
                              Discriminator(lambda v: "list" if isinstance(v, list) else "range")]] = {}

    @model_validator(mode="after")
    def _lists_have_one_value_per_frame(self):
        for key, spec in self.vary.items():
            if isinstance(spec, list) and len(spec) != self.frames:
                raise PydanticCustomError(
                    "vary_length", "vary.{key}: a list needs one value per frame ({frames}), got {n}",
                    {"key": key, "frames": self.frames, "n": len(spec)})
        return self
