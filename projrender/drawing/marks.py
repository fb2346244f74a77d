"""What a panel draws, recorded for vector output (SVG, PDF).

While a ``Recorder`` is active (``recording``), every drawing primitive adds
its marks in drawing order: opaque lines, discs, polygons, images and text as
vectors in raster coordinates; a block of translucent drawing (``drawing``
with ``translucent``) as one ``Patch``, the rasteriser's own linear-light
pixels where it changed the panel, since a browser or PDF viewer would blend
the opacity in sRGB. ``record_base`` sets the raster layer under the marks.
Nothing is recorded when no recorder is active.
"""

from __future__ import annotations

import contextvars
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

@dataclass
class Line:
    """A straight stroke in raster coordinates, butt ends; dash (on, off) px
    with ``phase`` px of the pattern already used at (x0, y0)."""

    x0: float
    y0: float
    x1: float
    y1: float
    rgba: np.ndarray  # (4,) linear
    width: float
    dash: tuple = (0.0, 0.0)
    phase: float = 0.0


@dataclass
class Disc:
    x: float
    y: float
    radius: float
    rgba: np.ndarray  # (4,) linear


@dataclass
class Polygon:
    points: np.ndarray  # (k, 2) raster
    rgba: np.ndarray  # (4,) linear


@dataclass
class Image:
    """Pixels written as they are (a colour bar): (h, w, 3) linear, top-left at (x, y)."""

    x: int
    y: int
    pixels: np.ndarray


@dataclass
class Text:
    """Text with its baseline starting at (x, y), ``size`` px em, one of the
    bundled fonts (drawing.text.FONT, FONT_BOLD, MONO)."""

    x: float
    y: float
    text: str
    size: int
    font: str
    rgba: np.ndarray  # (4,) linear


@dataclass
class Patch:
    """What translucent marks did to the panel, composited in linear light by
    the rasteriser: ``pixels`` (h, w, 3) linear with top-left at (x, y), and
    ``mask`` (h, w) bool of the pixels they changed. Vector output draws it as
    an image (opaque where ``mask``), in the place of ``marks``, the vector
    form of the same marks (kept for comparison)."""

    x: int
    y: int
    pixels: np.ndarray
    mask: np.ndarray
    marks: list


@dataclass
class Recorder:
    """What one panel draws, for vector output: the raster layer (``base``,
    everything drawn before the overlays: the traced scene, translucent faces,
    the image plane) and then ``marks``, one list in drawing order (Line,
    Disc, Polygon, Image, Text, Patch). Opaque marks are kept as vectors;
    translucent ones (and depth-tested polygons) as Patches of the
    rasteriser's own pixels, since a browser or PDF viewer would blend them
    in sRGB, not in linear light."""

    base: np.ndarray | None = None
    marks: list = field(default_factory=list)
    _held: list = field(default_factory=list, repr=False)  # marks of the translucent block being drawn

    def add(self, mark) -> None:
        (self._held[-1] if self._held else self.marks).append(mark)

    def set_base(self, image: np.ndarray) -> None:
        """The raster layer is ``image`` as it is now; marks so far are in it."""
        self.base = image.copy()
        self.marks.clear()

    def finish(self, image: np.ndarray) -> None:
        """After the panel is drawn: a panel that never set its base (the
        depth chart) is all raster, ``image``."""
        if self.base is None:
            self.set_base(image)

    def _patch(self, image: np.ndarray, before: np.ndarray, held: list, ox: int = 0, oy: int = 0) -> None:
        """Record ``held`` as a Patch of what changed from ``before``, the
        pixels of ``image`` at (ox, oy) and on before the marks were drawn."""
        changed = (image[oy:oy + before.shape[0], ox:ox + before.shape[1]] != before).any(axis=-1)
        if not changed.any():
            return
        ys, xs = np.nonzero(changed)
        y0, y1, x0, x1 = int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1
        changed = changed[y0:y1, x0:x1]
        y0, y1, x0, x1 = y0 + oy, y1 + oy, x0 + ox, x1 + ox  # panel coordinates
        last = self.marks[-1] if self.marks else None
        if isinstance(last, Patch):  # nothing opaque in between: one patch for both
            ly1, lx1 = last.y + last.mask.shape[0], last.x + last.mask.shape[1]
            uy0, uy1, ux0, ux1 = min(y0, last.y), max(y1, ly1), min(x0, last.x), max(x1, lx1)
            mask = np.zeros((uy1 - uy0, ux1 - ux0), bool)
            mask[y0 - uy0:y1 - uy0, x0 - ux0:x1 - ux0] = changed
            mask[last.y - uy0:ly1 - uy0, last.x - ux0:lx1 - ux0] |= last.mask
            self.marks[-1] = Patch(ux0, uy0, image[uy0:uy1, ux0:ux1].copy(), mask, last.marks + held)
            return
        self.marks.append(Patch(x0, y0, image[y0:y1, x0:x1].copy(), changed.copy(), held))


_RECORDER: contextvars.ContextVar = contextvars.ContextVar("projrender_recorder", default=None)


@contextmanager
def recording(recorder: Recorder):
    """Record what is drawn inside the block (in this thread) into ``recorder``."""
    token = _RECORDER.set(recorder)
    try:
        yield recorder
    finally:
        _RECORDER.reset(token)


def recorder() -> Recorder | None:
    return _RECORDER.get()


@contextmanager
def drawing(image: np.ndarray, translucent: bool, region: tuple | None = None):
    """Wrap drawing into ``image`` (a panel, (H, W, 3) linear); yields the
    recorder (or None) to ``add`` the block's marks to. When ``translucent``,
    the block's marks are recorded as one Patch of the pixels it changed,
    looked for in ``region`` (x0, y0, x1, y1) if given, else everywhere."""
    rec = _RECORDER.get()
    if rec is None or not translucent or rec._held:
        yield rec
        return
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (0, 0, w, h) if region is None else region
    x0, y0, x1, y1 = max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))
    before = image[y0:y1, x0:x1].copy()
    held: list = []
    rec._held.append(held)
    try:
        yield rec
    finally:
        rec._held.pop()
    if x0 < x1 and y0 < y1:
        rec._patch(image, before, held, x0, y0)


#: Pixels beyond a mark's geometry its antialiased edge can reach.
REGION_PAD_PX = 2.0


def changed_box(points: np.ndarray, pad=0.0) -> tuple:
    """The box (x0, y0, x1, y1) a translucent block can change: around raster
    points (m, 2), each widened by ``pad`` (scalar or (m,)) and REGION_PAD_PX."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    if len(points) == 0:
        return (0, 0, 0, 0)
    reach = np.broadcast_to(np.asarray(pad, np.float64), (len(points),))[:, None] + REGION_PAD_PX
    lo, hi = np.floor((points - reach).min(0)), np.ceil((points + reach).max(0)) + 1
    return (lo[0], lo[1], hi[0], hi[1])


def record_base(image: np.ndarray) -> None:
    """The raster layer the recorded marks go on top of: a copy of ``image`` now."""
    rec = _RECORDER.get()
    if rec is not None:
        rec.set_base(image)
