"""``figure``: a sheet of frames at chosen values of O, for a slide or a page:
its aspect, a width in physical units at a dpi, text sizes in points."""

from __future__ import annotations

import math
import re
import string
from typing import Annotated, Any

from pydantic import AfterValidator, Field, model_validator
from pydantic_core import PydanticCustomError

from .output import VectorFormats
from .types import Length, PositiveInt, Strict, Unit, excerpt, length_px

#: The names a caption may format: O, the sweep parameter u, the frame index.
CAPTION_FIELDS = ("O", "u", "frame")
#: Characters of a bad field or spec that a message shows.
SHOWN_NAME = 40
#: A format spec's parts: [[fill]align][sign][z][#][0][width][grouping][.precision][type].
FORMAT_SPEC = re.compile(r"(?:.?[<>=^])?[-+ ]?z?#?0?(?P<width>\d*)[_,]?(?:\.(?P<precision>\d+))?[a-zA-Z%]?")


def caption_fields(caption: str) -> list[tuple[str, str, int, int]]:
    """Each replacement field of a caption as (name, spec, width, precision),
    read without formatting anything; ValueError (naming the rule) for a
    caption that is not a format string of CAPTION_FIELDS: bad braces, an
    unknown, positional, attribute or index field, or a nested field in a spec."""
    try:
        parsed = list(string.Formatter().parse(caption))
    except ValueError as exc:
        raise ValueError(f"caption: cannot format {excerpt(caption)} ({exc}); use {{O}}, {{u}} or {{frame}}") from None
    fields = []
    for _, name, spec, _ in parsed:
        if name is None:
            continue
        if name not in CAPTION_FIELDS:
            raise ValueError(f"caption: {{{name[:SHOWN_NAME]}}} is not a field it can show; use {{O}}, {{u}} or "
                             f"{{frame}}")
        m = FORMAT_SPEC.fullmatch(spec or "")
        if "{" in (spec or "") or m is None:
            raise ValueError(f"caption: {{{name}:{spec[:SHOWN_NAME]}}} is not a format spec of a number "
                             f"(e.g. {{O:.2f}}, {{frame:>4}})")
        fields.append((name, spec, int(m["width"] or 0), int(m["precision"] or 0)))
    return fields


def check_aspect(v: Any) -> Any:
    """W:H (16:9) or a positive number (1.7778)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ValueError(f"must be W:H (e.g. 16:9) or a number, got {excerpt(v)}")
    try:
        ratio = aspect_ratio(v)
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"must be W:H (e.g. 16:9, 4:3) or a number, got {excerpt(v)}") from None
    if not (math.isfinite(ratio) and MIN_ASPECT <= ratio <= 1.0 / MIN_ASPECT):
        raise ValueError(f"must be between 1:{1 / MIN_ASPECT:g} and {1 / MIN_ASPECT:g}:1, got {excerpt(v)}")
    return v


def aspect_ratio(v) -> float:
    """Width / height of a validated aspect."""
    if isinstance(v, str):
        w, h = v.split(":")
        return float(w) / float(h)
    return float(v)


#: Sheets narrower or taller than 1:10 are not slides or pages.
MIN_ASPECT = 0.1
#: A figure width below this many pixels has no room for frames and captions.
MIN_FIGURE_WIDTH_PX = 100


class FigureConfig(Strict):
    """A sheet of frames for a slide or a page, written as ``figure.png``: one
    frame for each listed value of the primary camera's O (``O``), or for each
    listed frame of the sweep (``frames``), with a caption under it. A frame
    of ``O`` is taken where the sweep's O comes closest to the value (the
    other varied keys as they are at that moment), then O is set exactly.

    Readable at the size it is shown: no text below ``overlay.labels.min_text``
    (7 pt by default) at the sheet's ``dpi``, nor under 11 px. A sheet without
    a ``width`` is taken to fill the screen, and its captions are also at
    least 1/40 of its height (14 arcminutes from six screen heights away:
    29 px on a 2000×1125 slide). Where the sheet cannot hold a text at that
    size, it is drawn smaller with one ``warning: figure: ...`` line naming
    it and its size, and the manifest's ``figure.small_text`` records it."""

    O: Annotated[list[Unit], Field(min_length=1)] | None = Field(
        None, description="The values of the primary camera's O to show, each in [0, 1]: one frame each, in this "
                          "order. Give `O` or `frames`.")
    frames: Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)] | None = Field(
        None, description="The frames of the sweep to show, by index (from 0), in this order: for a sweep of "
                          "anything else than O (an oblique factor, a camera's position). Give `O` or `frames`.")
    columns: PositiveInt | None = Field(None, description="Frames per row; null: the count that fills the aspect "
                                                          "best (the least empty sheet, or with `width` the "
                                                          "largest frames).")
    caption: str = Field("O = {O:.2f}", description="The caption under each frame: a Python format string of "
                                                    "`{O}`, `{u}` (the sweep parameter) and `{frame}`.")
    aspect: Annotated[Any, AfterValidator(check_aspect)] = Field(
        "16:9", description="The sheet's shape, `W:H` or a number, between 1:10 and 10:1: the sheet is padded to "
                            "exactly this (to the pixel), the grid centred, a short last row centred.")
    width: Length | None = Field(
        None, description="The sheet's width, at least 100 px: `13.33in`, `33.87cm`, `338.7mm`, `960pt`, `2000px` "
                          "or a number of pixels, lengths converted at `dpi` (`{width: 13.33in, dpi: 150}` is "
                          "2000 px); the frames are rendered at the size they take on it, and panels under 16 px "
                          "are an error. Null: frames at the panels' size.")
    dpi: PositiveInt = Field(300, description="Pixels per inch: converts lengths and points to pixels, and goes "
                                              "into the PNG header.")
    vector: VectorFormats = Field([], description="`svg`, `pdf` or both: the same sheet also as vectors, "
                                                  "`figure.svg` / `figure.pdf`.")
    caption_size: Length | None = Field(None, description="Size of the captions, e.g. `24pt` (points × dpi / 72 "
                                                          "px); null: the readable minimum.")
    text_size: Length | None = Field(None, description="Size of the panel text in the frames (titles, O, matrix, "
                                                        "legend), e.g. `14pt`; null: the readable minimum, kept "
                                                        "within 1/11 of a frame's panel height and 1/21 of its "
                                                        "width so that the matrix box fits.")

    @model_validator(mode="after")
    def _one_selection(self):
        if (self.O is None) == (self.frames is None):
            raise PydanticCustomError("subkey", "{message}", {"message": (
                "O: give the values of O to show, or frames: the frames to show (one of the two)")})
        return self

    @property
    def count(self) -> int:
        """How many frames the sheet shows."""
        return len(self.O if self.O is not None else self.frames)

    @model_validator(mode="after")
    def _caption_formats(self):
        try:
            caption_fields(self.caption)  # what it formats is checked against limits.text, before it is formatted
        except ValueError as exc:
            raise PydanticCustomError("subkey", "{message}", {"message": str(exc)}) from None
        if self.width is not None and self.width_px < MIN_FIGURE_WIDTH_PX:
            raise PydanticCustomError("subkey", "width: {width} is {px} px at {dpi} dpi; give at least {least} px "
                                                "(or a higher dpi)",
                                      {"width": self.width, "px": self.width_px, "dpi": self.dpi,
                                       "least": MIN_FIGURE_WIDTH_PX})
        return self

    @property
    def aspect_ratio(self) -> float:
        return aspect_ratio(self.aspect)

    @property
    def width_px(self) -> int | None:
        """The sheet's width in pixels (inches times dpi), or None."""
        return None if self.width is None else int(math.floor(length_px(self.width, self.dpi) + 0.5))

    def size_px(self, key: str) -> int | None:
        """caption_size or text_size in pixels (points times dpi / 72), or None."""
        v = getattr(self, key)
        return None if v is None else max(1, int(math.floor(length_px(v, self.dpi) + 0.5)))
