"""Panel kinds, one module each: the camera panels (``camera.py``: the
primary camera's picture and the observers), ``ndc`` and ``depth``. Their
base classes and registry are ``base.py``; importing the package registers
every built-in kind."""

from . import camera, depth, ndc  # noqa: F401  (each registers its kinds)
from .base import FrameContext, PanelKind, kind_of, matrix_panel, register

__all__ = ["FrameContext", "PanelKind", "kind_of", "matrix_panel", "register"]
