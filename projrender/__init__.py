"""projrender: headless batch renderer of figures and animations about camera projection.

The Python API (``projrender.render``, ``projrender.frame``, ``projrender.load``)
and the exceptions it raises are imported on first use, so that ``import
projrender`` (and the pytest plugin) stays light. The package's layers and
the rule that imports only point down them: docs/design.md, "Module map".
"""

from .version import __version__

#: Public name -> the module that defines it (imported when first asked for).
_PUBLIC = {"render": "projrender.apps.api", "frame": "projrender.apps.api", "load": "projrender.apps.api",
           "Rendered": "projrender.apps.api", "FrameImage": "projrender.apps.api",
           "ConfigError": "projrender.errors", "WriteError": "projrender.errors",
           "NonFiniteColour": "projrender.errors", "WorkerDied": "projrender.errors",
           "Interrupted": "projrender.errors", "RemoveError": "projrender.errors"}


def __getattr__(name):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'projrender' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_PUBLIC))
