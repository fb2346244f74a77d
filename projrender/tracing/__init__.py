"""Ray tracing backends by name, and ``make_tracer`` with its fallback chain.

Every backend implements one protocol (``base.Tracer``): the same rays in the
same rebased frame, the same Hits. ``trace.backend`` in a config names one:

``packets``    Embree's packet kernels (``rtcIntersect16``) through ctypes on
               the library the embreex wheel ships (``packets.py``; default);
``embree``     Embree's one-ray API through embreex (``embree.py``);
``reference``  projrender's float64 BVH, exact and slow (``reference.py``).

This module imports no backend (and nothing that imports numba or Embree)
until a tracer is made: the registry holds where each backend lives and
loads it when it is first asked for, so the schema can list the names
without loading Embree or numba. A backend that cannot run here (its library
is missing) raises ``base.BackendUnavailable`` when it is built, and
``make_tracer`` falls back along ``FALLBACK`` with one ``TracerFallback``
warning saying why. Adding a backend: docs/design.md, "Adding a tracer backend".
"""

from __future__ import annotations

import warnings

from ..registry import Registry

#: Backend name -> the Tracer class (or where it lives); the first is the default.
BACKENDS = Registry("tracer backend")
BACKENDS.register("packets", "projrender.tracing.packets:PacketTracer")
BACKENDS.register("embree", "projrender.tracing.embree:EmbreeTracer")
BACKENDS.register("reference", "projrender.tracing.reference:ReferenceTracer")

#: What a backend that cannot run here falls back to.
FALLBACK = {"packets": "embree"}


class TracerFallback(UserWarning):
    """A backend could not be used; the next one of its fallback chain traces instead."""


def default_backend() -> str:
    """The backend a config gets when it names none."""
    return BACKENDS.names()[0]


def make_tracer(backend: str, meshes, threads: int | None = None, origin=None):
    """The tracer of ``backend`` over ``meshes`` (a sequence of (vertices
    (v, 3) float64 world, faces (f, 3) int); a hit's geometry id is the index
    in it), rebased at ``origin`` (default: the meshes' bounding-box centre),
    with ``threads`` threads (default: every core). Where the backend cannot
    run, the next of its FALLBACK chain does, with one TracerFallback warning.
    ValueError for a name not registered."""
    from .base import BackendUnavailable

    while True:
        cls = BACKENDS.get(backend)
        try:
            return cls(meshes, threads=threads, origin=origin)
        except BackendUnavailable as exc:
            if backend not in FALLBACK:
                raise
            nxt = FALLBACK[backend]
            warnings.warn(f"{backend} tracing unavailable ({exc}); tracing with the {nxt} backend", TracerFallback)
            backend = nxt
