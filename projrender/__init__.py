"""projrender: headless batch renderer of figures and animations about camera projection.

The Python API (``projrender.render``, ``projrender.frame``, ``projrender.load``)
lives in projrender.api and is imported on first use, so that ``import
projrender`` (and the pytest plugin) stays light. The design, the module
map and the layering rule are in docs/design.md.
"""

__version__ = "0.1.0"

_API = ("render", "frame", "load", "Rendered", "FrameImage")


def __getattr__(name):
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'projrender' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))
