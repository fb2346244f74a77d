"""Registries: the implementations of one kind, by name (tracer backends,
output formats, panel kinds, shapes).

An entry is the implementation itself, or where it lives as
``"package.module:attribute"``, imported the first time it is asked for.
So the schema can list the tracer backends and output formats by name
without importing Embree, numba or an encoder (the way imageio lists its
plugins), and a backend whose library is missing costs nothing until it is
chosen. A name not registered is an error that lists the known ones and
suggests the closest.
"""

from __future__ import annotations

import difflib
import importlib
from typing import Any, Iterator


class Registry:
    """Name -> implementation (or ``"module:attribute"`` naming it) for one ``kind``."""

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, Any] = {}

    def register(self, name: str, target: Any) -> Any:
        """Add ``target`` under ``name`` (a new name); returns ``target``."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.kind}: a name must be a non-empty string, got {name!r}")
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = target
        return target

    def unregister(self, name: str) -> None:
        """Remove ``name`` (tests register toys and take them away again)."""
        self._entries.pop(name, None)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        return tuple(self._entries)

    def get(self, name: str) -> Any:
        """The implementation registered as ``name``, imported on first use;
        ValueError (``unknown``'s message) for a name not registered."""
        if name not in self._entries:
            raise ValueError(self.unknown(name))
        target = self._entries[name]
        if isinstance(target, str):
            module, _, attribute = target.partition(":")
            target = getattr(importlib.import_module(module), attribute)
            self._entries[name] = target
        return target

    __getitem__ = get

    def items(self) -> list[tuple[str, Any]]:
        """(name, implementation) of every entry, each loaded."""
        return [(name, self.get(name)) for name in self._entries]

    def unknown(self, name: object) -> str:
        """The message for a name that is not registered: the known ones, and the closest."""
        close = difflib.get_close_matches(str(name)[:60], list(self._entries), n=1, cutoff=0.6)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"unknown {self.kind} {str(name)[:60]!r}; expected one of {', '.join(self._entries)}{hint}"
