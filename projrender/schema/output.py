"""``output``: where the files go and which: AOVs, EXR precision, PNG bit
depth, separate panels, animations, vector files, the explorer. Animation
and vector format names are the output format registry's."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, BeforeValidator, Field

from ..output.formats import ANIMATIONS, VECTORS
from .types import Positive, PositiveInt, Strict, named_in, check_no_parent

AOVS = ("depth", "normal", "object_id", "coverage")


def one_or_list(v):
    """``svg`` stands for [svg], null for none."""
    return [] if v is None else [v] if isinstance(v, str) else v


def unique(v: list) -> list:
    return list(dict.fromkeys(v))


VectorFormats = Annotated[list[Annotated[str, named_in(VECTORS)]], BeforeValidator(one_or_list), AfterValidator(unique)]


class OutputConfig(Strict):
    """Where a job's files go, and what is written besides the PNG frames:
    AOVs as EXR files, the panels on their own, vector files, animations and
    the explorer. Animations and the explorer are built once the sweep is
    complete."""

    dir: Annotated[str | None, AfterValidator(check_no_parent)] = Field(
        None, description="The output folder, relative to the working directory; it must not climb out with "
                          "`..`. Null: `outputs/<name>`.")
    aovs: list[Literal[AOVS]] = Field(
        [], description="Any of `depth`, `normal`, `object_id`, `coverage`: one EXR per panel camera per frame, "
                        "channels R G B A [Z] [N.X N.Y N.Z] [id] (coverage is A).")
    exr: Literal["float", "half"] = Field("half", description="Precision of the EXRs' colour, A and normals: "
                                                              "`half` or `float`; Z and id are always float.")
    bit_depth: Literal[8, 16] = Field(8, description="Bits per channel of the PNG frames: 8 or 16.")
    panels: Literal["combined", "separate"] = Field(
        "combined", description="`separate`: each panel also on its own, in `panels/<panel>/`; `combined`: the "
                                "whole frame only.")
    animation: list[Annotated[str, named_in(ANIMATIONS)]] = Field(
        [], description="Animations made of the frames: any of `mp4`, `gif` (or a format registered by a plug-in).")
    fps: Positive = Field(24.0, description="Frames per second of the animations.")
    gif_width: PositiveInt | None = Field(960, description="The width GIFs are scaled to, pixels; null: full size.")
    vector: VectorFormats = Field([], description="`svg`, `pdf` or both: each frame also as "
                                                  "`vector/frame_NNNN.svg` / `.pdf`.")
    explorer: bool = Field(False, description="Write `explorer/index.html`, a page to scrub the sweep and toggle "
                                              "the overlays.")
