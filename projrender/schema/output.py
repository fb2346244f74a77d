"""``output``: where the files go and which: AOVs, EXR precision, PNG bit
depth, separate panels, animations, vector files, the explorer. Animation
and vector format names are the output format registry's."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, BeforeValidator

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
    dir: Annotated[str | None, AfterValidator(check_no_parent)] = None  # defaults to outputs/<name>
    aovs: list[Literal[AOVS]] = []  # any: one EXR per panel camera per frame (coverage is its A)
    exr: Literal["float", "half"] = "half"  # colour, A and normals (bench: exr); Z and id stay float
    bit_depth: Literal[8, 16] = 8  # PNG frames
    panels: Literal["combined", "separate"] = "combined"  # separate: each panel also on its own
    animation: list[Annotated[str, named_in(ANIMATIONS)]] = []
    fps: Positive = 24.0
    gif_width: PositiveInt | None = 960  # GIFs are scaled to this width (null: full size)
    vector: VectorFormats = []  # svg, pdf or both: each frame also as vector/frame_NNNN.svg / .pdf
    explorer: bool = False  # explorer/index.html: scrub the sweep, toggle the overlays (a complete sweep)
