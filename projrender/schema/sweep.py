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
    """``{from, to, ease}``: the value at the sweep parameter u is
    from + ease(u) · (to − from), and exactly ``to`` on the last frame."""

    from_: Value = Field(alias="from", description="The value at u = 0: a number or a list of numbers.")
    to: Annotated[Value, Field(description="The value at u = 1, the same shape as `from`.")]
    ease: Literal[EASES] = Field("linear", description="How u is eased: `linear`, `smoothstep` (3u² − 2u³), "
                                                       "`ease-in` (u²) or `ease-out` (1 − (1 − u)²).")

    @model_validator(mode="after")
    def _same_shape(self):
        a, b = self.from_, self.to
        if isinstance(a, list) != isinstance(b, list) or (isinstance(a, list) and len(a) != len(b)):
            raise ValueError(f"from and to must have the same shape, got {a} and {b}")
        return self


class SweepConfig(Strict):
    """How many frames, and what varies over them. Frame k of N has the sweep
    parameter u = k / (N − 1), or 0 for a single frame. Every frame's config
    is validated before anything is rendered, so a value that breaks a rule
    halfway through the sweep is an error naming the frame."""

    frames: PositiveInt = Field(1, description="The number of frames, ≥ 1.")
    vary: dict[str, Annotated[Union[Annotated[Range, Tag("range")], Annotated[list[Value], Tag("list")]],
                              Discriminator(lambda v: "list" if isinstance(v, list) else "range")]] = Field(
        {}, description="A dotted key of any numeric value (`cameras.primary.O`, `cameras.observer.eye`, "
                        "`scene.objects.2.center`) to a range, or to a list with one value per frame. `sweep`, "
                        "`image`, `output`, `name`, `panels`, `layout`, `trace`, `figure`, `executor`, `scheduler`, "
                        "`workers` and `limits` cannot vary.")

    @model_validator(mode="after")
    def _lists_have_one_value_per_frame(self):
        for key, spec in self.vary.items():
            if isinstance(spec, list) and len(spec) != self.frames:
                raise PydanticCustomError(
                    "vary_length", "vary.{key}: a list needs one value per frame ({frames}), got {n}",
                    {"key": key, "frames": self.frames, "n": len(spec)})
        return self
