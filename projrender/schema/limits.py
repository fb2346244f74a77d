"""``limits``: resource ceilings, estimated from the config and checked before
anything is allocated or written (``check``), with the key to lower or raise."""

from __future__ import annotations

import string

from pydantic import Field

from .figure import caption_fields
from .types import Positive, PositiveInt, Strict, excerpt

#: Peak bytes per panel pixel of rendering and writing one frame: measured
#: 49-83 (primary alone to two panels with every AOV), with a margin.
BYTES_PER_PANEL_PIXEL = 96
#: Bytes per pixel of a figure sheet (float32 RGB) and per sampled ray
#: (its record, segments and label), for the same estimate.
BYTES_PER_SHEET_PIXEL = 12
BYTES_PER_SAMPLED_RAY = 1024
GIB = 1 << 30


class LimitsConfig(Strict):
    """Resource ceilings, checked before anything is allocated or written, so
    that a typo (``width: 100000``) is an error instead of an attempt to
    allocate some 900 GiB. The message says what the config needs and which
    key to lower or to raise, e.g.
    ``image: a frame of 1 panel(s) of 100000x100000 pixels needs about 894 GiB (limits.memory_gib: 8); ...``.
    Raise them for a job that really needs more: ``limits`` does not change
    the frames (it is not in the digest)."""

    frames: PositiveInt = Field(10_000, description="Most frames in a sweep (each is validated up front).")
    memory_gib: Positive = Field(8.0, description="Most estimated peak memory, GiB, of one frame (about 96 bytes "
                                                  "per panel pixel) or of the figure sheet, per process.")
    rays: PositiveInt = Field(100_000, description="Most sampled projection rays per frame: the product of "
                                                   "`overlay.rays.grid`, counted when the rays are shown.")
    samples: PositiveInt = Field(1024, description="Most samples per pixel, `image.samples`.")
    text: PositiveInt = Field(200, description="Most characters of a formatted text, `figure.caption` (its "
                                               "fields' widths and precisions are checked before it is "
                                               "formatted).")
    triangles: PositiveInt = Field(2_000_000, description="Most triangles of the analytic shapes' tessellation, "
                                                          "counted before any is built (a narrow field of view "
                                                          "or a close camera asks for finer ones; a sphere at "
                                                          "the finest is about 1 million).")


def check_limits(cfg) -> None:
    """Raise ValueError, naming the key to lower or to raise, when the config
    (a validated ``Config``) needs more than its ``limits``: frames, samples,
    sampled rays, or the estimated peak memory of one frame (or the figure
    sheet)."""
    lim, img = cfg.limits, cfg.image
    if cfg.sweep.frames > lim.frames:
        raise ValueError(f"sweep.frames: {cfg.sweep.frames} frames exceed limits.frames ({lim.frames}); "
                         f"raise limits.frames to render more")
    if img.samples > lim.samples:
        raise ValueError(f"image.samples: {img.samples} exceeds limits.samples ({lim.samples}); "
                         f"raise limits.samples if you mean it")
    rays = cfg.overlay.rays.grid[0] * cfg.overlay.rays.grid[1]
    if cfg.overlay.rays.show and rays > lim.rays:
        raise ValueError(f"overlay.rays.grid: {rays} sampled rays exceed limits.rays ({lim.rays}); "
                         f"use a smaller grid or raise limits.rays")
    if cfg.figure is not None:
        check_caption(cfg.figure.caption, cfg.figure.O or [0.0, 1.0], cfg.sweep.frames, lim.text)
    pixels = img.width * img.height
    need = len(cfg.panels) * pixels * BYTES_PER_PANEL_PIXEL + rays * BYTES_PER_SAMPLED_RAY
    what = f"a frame of {len(cfg.panels)} panel(s) of {img.width}x{img.height} pixels"
    if cfg.figure is not None:
        sheet = cfg.figure.count * len(cfg.panels) * pixels * BYTES_PER_SHEET_PIXEL
        if cfg.figure.width is not None:  # the sheet at its own size, and its cells
            w = cfg.figure.width_px
            sheet = max(sheet, 2 * int(w * w / cfg.figure.aspect_ratio) * BYTES_PER_SHEET_PIXEL)
        if sheet > need:
            need, what = need + sheet, f"the figure sheet of {cfg.figure.count} frames"
    if need > lim.memory_gib * GIB:
        raise ValueError(f"image: {what} needs about {need / GIB:.3g} GiB (limits.memory_gib: "
                         f"{lim.memory_gib:g}); lower image.width and image.height (or the panels, "
                         f"or figure.O), or raise limits.memory_gib")


#: Characters a number's digits may take beyond its precision (sign, digits
#: before the point, exponent, grouping): the caption's fields show O and u
#: in [0, 1] and a frame index below limits.frames.
NUMBER_CHARS = 24


def check_caption(caption: str, values_of_O, frames: int, limit: int) -> None:
    """ValueError unless ``caption`` formats to at most ``limit`` characters
    for every O of the figure: bounded from its fields' widths and precisions
    first (nothing is formatted that could be large), then formatted."""
    fields = caption_fields(caption)
    literal = sum(len(text) for text, *_ in string.Formatter().parse(caption))
    bound = literal + sum(max(width, precision + NUMBER_CHARS) for _, _, width, precision in fields)
    if bound > limit:
        raise ValueError(f"figure.caption: formats to up to {bound} characters (its text, and its fields' "
                         f"widths and precisions), more than limits.text ({limit}); shorten it or raise "
                         f"limits.text")
    for O in values_of_O:
        try:
            text = caption.format(O=O, u=1.0, frame=frames - 1)
        except Exception as exc:  # str.format raises ValueError, TypeError, ... for a spec the number refuses
            raise ValueError(f"figure.caption: cannot format {excerpt(caption)} ({exc}); use {{O}}, {{u}} or "
                             f"{{frame}}") from None
        if len(text) > limit:
            raise ValueError(f"figure.caption: formats to {len(text)} characters, more than limits.text "
                             f"({limit}); shorten it or raise limits.text")
