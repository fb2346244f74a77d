"""P(O) for slides and notes: the matrix as aligned text or paste-ready LaTeX.

The numbers come from the caller (``pipeline.records.frame_matrices`` for a config's
frame, ``projection.blended`` otherwise); this module only formats them.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

#: LaTeX environments ``latex`` can wrap the matrix in.
LATEX_ENVS = ("display", "inline", "equation", "align")
#: Decimals of a matrix entry in LaTeX unless --digits says otherwise.
DEFAULT_DIGITS = 4
#: Significant digits of a matrix entry in text unless --digits says otherwise.
DEFAULT_SIGNIFICANT = 6


def short(x: float) -> str:
    """A parameter's value for a name: two decimals when they are exact (0.50), else 6 significant digits."""
    return f"{x:.2f}" if round(x, 2) == x else f"{x:.6g}"


class Numbers:
    """How one output of ``matrix`` writes its numbers. With ``digits`` given,
    every number (the entries, O, d, the centre of projection, the oblique
    shear, the numbers of the comments) has ``digits`` decimals in LaTeX and
    ``digits`` significant digits in text; without, the defaults: entries to
    DEFAULT_DIGITS decimals (LaTeX) or DEFAULT_SIGNIFICANT significant digits
    (text), O (and d in LaTeX) as ``short``, the others as ``:g``."""

    def __init__(self, latex: bool = False, digits: int | None = None):
        self.latex, self.given = latex, digits is not None
        self.digits = digits if digits is not None else DEFAULT_DIGITS if latex else DEFAULT_SIGNIFICANT

    def __call__(self, x: float) -> str:
        """A number other than an entry or a parameter: d, the centre of projection, the shear."""
        if not self.given:
            return f"{x:g}"
        return f"{x:.{self.digits}f}" if self.latex else f"{x:.{self.digits}g}"

    def parameter(self, x: float) -> str:
        """O in a matrix's name (and d in LaTeX math)."""
        return self(x) if self.given else short(x)


def camera_extras(c) -> tuple[tuple[float, float] | None, str]:
    """(oblique (angle, factor) or None, where the focus d comes from) of a
    camera config, for naming its matrix."""
    oblique = c.projection.oblique_shear if c.projection is not None else None
    how = "the config's focus" if c.focus is not None else "eye to screen" if c.screen is not None else "eye to target"
    return oblique, how


def matrix_name(O: float, oblique: tuple[float, float] | None = None, number: Callable[[float], str] = short) -> str:
    """``P(O = 0.50)`` (O written by ``number``), times the oblique shear S when there is one."""
    return f"P(O = {number(O)})" + (" S" if oblique is not None else "")


def fixed_entries(m: np.ndarray, digits: int) -> list[list[tuple[str, str]]]:
    """Each entry as (sign, unsigned digits) with ``digits`` decimals; an exact
    zero is ("", "0")."""
    out = []
    for row in np.asarray(m, np.float64):
        cells = []
        for x in row:
            if x == 0:
                cells.append(("", "0"))
            else:
                text = f"{abs(x):.{digits}f}"
                cells.append(("-" if x < 0 else "", text))
        out.append(cells)
    return out


def _column_shape(cells: list[tuple[str, str]]) -> tuple[bool, int]:
    """(any negative, widest integer part) of one column."""
    return any(s for s, _ in cells), max(len(t.split(".")[0]) for _, t in cells)


def latex_matrix(m: np.ndarray, digits: int = DEFAULT_DIGITS, env: str = "bmatrix") -> str:
    """A (4, 4) matrix as ``\\begin{env} ... \\end{env}`` with every entry to
    ``digits`` decimals, decimal points aligned in each column (missing signs,
    digits and decimals filled with \\phantom), and the source padded so its
    columns line up too."""
    entries = fixed_entries(m, digits)
    cols = len(entries[0])
    shapes = [_column_shape([row[c] for row in entries]) for c in range(cols)]
    tex = []
    for row in entries:
        cells = []
        for (negative, width), (sign, text) in zip(shapes, row):
            whole, _, frac = text.partition(".")
            lead = sign or (r"\phantom{-}" if negative else "")
            pad = r"\phantom{" + "0" * (width - len(whole)) + "}" if width > len(whole) else ""
            tail = "." + frac if frac else (r"\phantom{." + "0" * digits + "}" if digits > 0 else "")
            cells.append(pad + lead + whole + tail)
        tex.append(cells)
    widths = [max(len(r[c]) for r in tex) for c in range(cols)]
    rows = ["  " + " & ".join(cell.rjust(w) for cell, w in zip(r, widths)) for r in tex]
    return f"\\begin{{{env}}}\n" + " \\\\\n".join(rows) + f"\n\\end{{{env}}}"


def latex(m: np.ndarray, O: float, focus: float, *, digits: int | None = None, env: str = "display",
          oblique: tuple[float, float] | None = None, comments: list[str] = ()) -> str:
    """Complete LaTeX math for clip_from_eye: ``\\[ P(O = 0.50) = [...], \\quad
    d = 4.00 \\]`` (env: display, inline, equation or align), preceded by
    ``%`` comment lines; every number with ``digits`` decimals (None: as
    ``Numbers`` says). Needs amsmath (bmatrix, align)."""
    if env not in LATEX_ENVS:
        raise ValueError(f"latex environment must be one of {', '.join(LATEX_ENVS)}, got {env!r}")
    number = Numbers(latex=True, digits=digits)
    digits = number.digits
    name = matrix_name(O, oblique, number.parameter).replace(" S", r"\,S")
    d = f"d = {number.parameter(focus)}"
    lines = [f"% {c}" for c in comments]
    if oblique is not None:
        lines.append(f"% S: the oblique shear (angle {number(oblique[0])} deg, factor {number(oblique[1])}) "
                     f"about the focus plane")
    if env == "inline":  # a small matrix inside running text
        body = latex_matrix(m, digits, "smallmatrix")
        lines.append(f"$ {name} = \\left[ {body} \\right], \\; {d} $")
    elif env == "align":
        lines += ["\\begin{align}", f"{name} &= {latex_matrix(m, digits)}, & {d.replace(' = ', ' &= ')}",
                  "\\end{align}"]
    else:
        open_, close = ("\\[", "\\]") if env == "display" else ("\\begin{equation}", "\\end{equation}")
        lines += [open_, f"{name} = {latex_matrix(m, digits)}, \\quad {d}", close]
    return "\n".join(lines)


def text(m: np.ndarray, digits: int = DEFAULT_SIGNIFICANT) -> list[str]:
    """The matrix as four aligned lines of ``digits`` significant digits."""
    cells = [[f"{x:.{digits}g}" if x != 0 else "0" for x in row] for row in np.asarray(m, np.float64)]
    width = max(len(c) for row in cells for c in row)
    return ["  [" + "  ".join(c.rjust(width) for c in row) + " ]" for row in cells]
