"""Output formats by name: animations (a complete sweep's frames as one file)
and vector documents (a frame or figure sheet as lines, markers and text).

Each format is one module here holding one object, ``FORMAT``, registered
below by where it lives and loaded on first use, so the schema and the CLI
read the names without importing an encoder. What a format provides:

animation (``ANIMATIONS``)
    ``suffix``; ``settings``: what the file depends on besides the frames and
    the output section (the encoder's own settings, or None), recorded in the
    manifest so that a change encodes it again;
    ``write(path, frames, output) -> (width, height)``: frames an iterable of
    (H, W, 3) uint8 sRGB, ``output`` the config's output section (``fps``,
    ``gif_width``), the file written atomically.
vector (``VECTORS``)
    ``suffix``; ``record_key``: the frame record's key of the file;
    ``write(path, document)``: an ``output.document.Document``, atomically;
    ``digest(path) -> str | None``: the config digest a complete file
    carries (None: incomplete, unreadable, or none).

Adding a format: docs/design.md, "Adding an output format".
"""

from __future__ import annotations

from ...registry import Registry

ANIMATIONS = Registry("animation format")
ANIMATIONS.register("mp4", "projrender.output.formats.mp4:FORMAT")
ANIMATIONS.register("gif", "projrender.output.formats.gif:FORMAT")

VECTORS = Registry("vector format")
VECTORS.register("svg", "projrender.output.formats.svg:FORMAT")
VECTORS.register("pdf", "projrender.output.formats.pdf:FORMAT")
