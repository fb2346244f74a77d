"""The value types of the config and the strict mapping every section is.

Numbers are finite and within MAX_MAGNITUDE (``far`` may be +inf), lengths
positive, colours sRGB in [0, 1]; a mapping rejects unknown keys with the
closest known one as a hint. Error messages quote at most MAX_EXCERPT
characters of a bad value.
"""

from __future__ import annotations

import difflib
import math
import re
import reprlib
from pathlib import Path
from typing import Annotated, Any, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator
from pydantic_core import PydanticCustomError

from ..maths.spaces import POINTS_PER_INCH

#: Longest quotation of a bad value in an error message: a message names the
#: value, it does not reproduce it (a YAML alias bomb expands to megabytes).
MAX_EXCERPT = 60
_SHORT_REPR = reprlib.Repr()
for _attr, _n in dict(maxlevel=2, maxdict=3, maxlist=4, maxtuple=4, maxset=3, maxstring=MAX_EXCERPT, maxlong=24,
                      maxother=MAX_EXCERPT).items():
    setattr(_SHORT_REPR, _attr, _n)


def excerpt(value) -> str:
    """A short, bounded repr of any value, for error messages."""
    text = _SHORT_REPR.repr(value)
    return text if len(text) <= MAX_EXCERPT else text[:MAX_EXCERPT - 3] + "..."


def quoted(value) -> str:
    return "'" + str(value)[:MAX_EXCERPT] + ("...'" if len(str(value)) > MAX_EXCERPT else "'")


#: Largest magnitude of any number in a config (coordinates, lengths, angles):
#: squares and products of two such numbers stay far inside float64, and
#: float64 still resolves 1/8 of a unit at 1e15. Beyond it the maths overflows.
MAX_MAGNITUDE = 1e15


def check_finite(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError(f"must be a finite number, got {v}")
    if abs(v) > MAX_MAGNITUDE:
        raise ValueError(f"must be within ±{MAX_MAGNITUDE:.0e}, got {v:.6g}")
    return v


def check_far(v: float) -> float:
    """A far plane: a number within the magnitude limit, or +inf (unbounded)."""
    return v if v == math.inf else check_finite(v)


def check_positive(v: float) -> float:
    if not v > 0:
        raise ValueError(f"must be > 0, got {v}")
    return v


def check_unit(v: float) -> float:
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"must be in [0, 1], got {v}")
    return v


def check_fov(v: float) -> float:
    if not 0.0 < v < 180.0:
        raise ValueError(f"must be in (0, 180) degrees, got {v}")
    return v


def scalar_or_list(scalar, sequence):
    """A number or a list, told apart by the YAML type (one error, not two)."""
    return Annotated[
        Union[Annotated[scalar, Tag("number")], Annotated[sequence, Tag("list")]],
        Discriminator(lambda v: "list" if isinstance(v, (list, tuple)) else "number"),
    ]


#: A name that becomes part of a file's path (the job's, a camera's, a panel
#: kind's, an object's): ASCII letters, digits and ``_ + -``, starting with a
#: letter, a digit or ``_``, at most MAX_NAME_LENGTH characters. So it cannot
#: climb out of the output folder, hide as a dot file, carry a NUL byte or a
#: path separator, exceed a file system's name length (``aov/<camera>_NNNN.exr``
#: stays far below 255 bytes), or be read as two parts of a dotted key
#: (``sweep.vary: {cameras.<name>.eye: ...}``).
PATH_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_+-]*")
MAX_NAME_LENGTH = 64
PATH_NAME_RULE = (f"ASCII letters, digits, _ + and -, starting with a letter, digit or _, at most "
                  f"{MAX_NAME_LENGTH} characters")


def path_name_problem(v) -> str | None:
    """Why ``v`` cannot be a name that goes into a file's path, or None."""
    if not isinstance(v, str) or not PATH_NAME.fullmatch(v) or len(v) > MAX_NAME_LENGTH:
        return f"must be a plain name ({PATH_NAME_RULE}), got {excerpt(v)}"
    return None


#: Longest panel title: a title is a line, not a paragraph.
MAX_TITLE_LENGTH = 80


def check_title(v: str) -> str:
    """A panel's title: one line of printable text, at most MAX_TITLE_LENGTH characters."""
    if not v.strip() or len(v) > MAX_TITLE_LENGTH or not v.isprintable():
        raise ValueError(f"must be one line of printable text, 1 to {MAX_TITLE_LENGTH} characters, got {excerpt(v)}")
    return v


def check_path_name(v: str) -> str:
    problem = path_name_problem(v)
    if problem:
        raise ValueError(problem)
    return v


PathName = Annotated[str, AfterValidator(check_path_name)]
Title = Annotated[str, AfterValidator(check_title)]


def check_no_parent(v: str | None) -> str | None:
    if v is not None and ".." in Path(v).parts:
        raise ValueError(f"must not climb out with '..', got {v!r}")
    return v


#: Inches per unit of a physical length (px lengths need no dpi).
LENGTH_UNITS = {"in": 1.0, "cm": 1.0 / 2.54, "mm": 1.0 / 25.4, "pt": 1.0 / 72.0}
LENGTH_RULE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(in|cm|mm|pt|px)\s*$")


def check_length(v: Any) -> Any:
    """A length: a number of pixels, or a string with a unit (13.33in, 33.9cm, 339mm, 24pt, 2000px)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise ValueError(f"must be a length such as 13.33in, 24pt or 2000px, got {excerpt(v)}")
    if isinstance(v, str):
        m = LENGTH_RULE.match(v)
        if not m:
            raise ValueError(f"must be a number with a unit (in, cm, mm, pt, px), e.g. 13.33in, got {excerpt(v)}")
        number = float(m.group(1))
    else:
        number = float(v)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"must be a positive length, got {excerpt(v)}")
    if number > MAX_MAGNITUDE:
        raise ValueError(f"must be within {MAX_MAGNITUDE:.0e}, got {number:.6g}")
    return v


def length_px(v, dpi: float) -> float:
    """A validated length in pixels at ``dpi`` (pixels per inch): a number
    (or ``px``) is pixels as it is; a physical length is converted."""
    if isinstance(v, str):
        m = LENGTH_RULE.match(v)
        number, unit = float(m.group(1)), m.group(2)
        return number if unit == "px" else number * LENGTH_UNITS[unit] * dpi
    return float(v)


def length_pt(v, px_dpi: float) -> float:
    """A validated length in points, its pixels (a number, or ``px``) taken
    at ``px_dpi``: the physical size a length of a frame has."""
    return length_px(v, px_dpi) * POINTS_PER_INCH / px_dpi


#: A length: pixels as a number, or a string with a unit (``in``, ``cm``,
#: ``mm``, ``pt``, ``px``).
Length = Annotated[Any, AfterValidator(check_length)]


Finite = Annotated[float, AfterValidator(check_finite)]
Positive = Annotated[float, AfterValidator(check_finite), AfterValidator(check_positive)]
Unit = Annotated[float, AfterValidator(check_unit)]
PositiveInt = Annotated[int, Field(ge=1)]
Vec3 = tuple[Finite, Finite, Finite]
PositiveVec3 = tuple[Positive, Positive, Positive]
Color = tuple[Unit, Unit, Unit]


class Strict(BaseModel):
    """A mapping that rejects unknown keys, suggesting the closest known one."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = sorted(f.alias or name for name, f in cls.model_fields.items())
            for key in data:
                if key not in known:
                    close = difflib.get_close_matches(str(key)[:MAX_EXCERPT], known, n=1, cutoff=0.6)
                    hint = f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(known)}"
                    raise PydanticCustomError("unknown_key", "unknown key {key}{hint}", {"key": quoted(key), "hint": hint})
        return data


def check_non_negative(v: float) -> float:
    if not v >= 0:
        raise ValueError(f"must be >= 0, got {v}")
    return v


def named_in(registry) -> AfterValidator:
    """A validator of a name that ``registry`` (a ``projrender.registry.Registry``)
    knows when the value is validated: a name registered later (a plug-in, a
    test's toy) is accepted too. The message lists the known names."""
    def check(v: str) -> str:
        if v not in registry:
            raise ValueError(registry.unknown(v))
        return v
    return AfterValidator(check)
