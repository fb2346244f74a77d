"""The drawing kernels compiled ahead, in a process of their own, when numba's cache is cold.

With an empty kernel cache (a fresh install, a newcomer's Quick start) the
first render compiles every numba kernel it calls, one after another: about
10 s on a 2-core AMD EPYC, over half of it the drawing kernels (triangles,
segments, discs, the depth bias, the box filter, the frame's passes). A
render that finds the cache cold (``cold``) starts ``python -m
projrender.drawing.warm`` (``start``), which compiles and caches them by
drawing one of everything on a small target (``exercise``, through the same
wrappers a frame draws with, so the argument types are a frame's). The
render meanwhile imports, builds its scene and compiles and runs the
tracing kernels on the other core; before it first draws, it waits for the
process (``ready``) and loads the drawing kernels from the cache.

Nothing but numba's own cache is written (where every render writes it);
the pixels do not depend on which process compiled a kernel. A render that
ends first stops the process (its cache files are written whole or not at
all: numba writes them to a temporary name and renames).
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading

import numpy as np

from ..maths.camera import Camera
from . import pixelops, raster
from .target import Target

#: Set to 0 to never start the process (every kernel compiles in the render itself).
WARM_ENV = "PROJRENDER_WARM_KERNELS"
#: While these (the two largest, which nearly every frame's overlays use) have no cache index, the cache
#: is cold. Not every kernel: a render that never shrank a texture has no ``_box_down`` and is not cold.
COLD_WHEN_MISSING = (raster._segments_kernel, raster._triangles_kernel)
#: How long ``ready`` waits for the process at most (s): a stalled compile costs the render this, no more.
READY_TIMEOUT_S = 120.0

_lock = threading.Lock()
_process: subprocess.Popen | None = None


def exercise() -> None:
    """Draw one of everything on a 16 x 12 target: depth-tested and hidden
    segments (dashed), screen segments, discs, polygons flat and textured
    (a texture large enough to be box-filtered), the frame's passes."""
    camera = Camera.look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), width=16, height=12, fov_y=40.0, far=20.0)
    depth = np.full((12, 16), 4.0, np.float32)
    depth[:, :4] = np.inf  # some sky: the bias kernel's both branches
    target = Target(np.zeros((12, 16, 3), np.float32), depth, camera.clip_from_eye, camera.eye_from_world)
    p0, p1 = np.array([[-1.0, -1.0, 0.5], [0.0, 1.0, -1.0]]), np.array([[1.0, 1.0, 0.5], [0.5, -1.0, 1.0]])
    colour = np.array([1.0, 0.5, 0.2, 0.8])
    for test in (True, "hidden", False):
        raster.draw_segments(target, p0, p1, colour, width=2.0, dash=(2.0, 1.0), depth_test=test)
    raster.draw_screen_segments(target, [[1.0, 1.0]], [[14.0, 10.0]], colour, width=1.5)
    raster.draw_discs(target, [[0.0, 0.0, 0.5]], colour, radius=2.0)
    raster.draw_screen_discs(target, [[3.0, 3.0]], colour, radius=2.0)
    quad = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    raster.draw_polygon(target, quad, colour)
    uv = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    raster.draw_polygon(target, quad, colour, texture=np.ones((96, 128, 3), np.float32), uv=uv)
    raster.draw_screen_polygon(target, [[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]], colour)
    rgb, alpha = np.zeros((12, 16, 3), np.float32), np.zeros((12, 16), np.float32)
    image = pixelops.over(rgb, alpha, np.zeros(3, np.float32))
    pixelops.nonfinite_pixels(image)
    pixelops.encode_into(image, np.zeros(1 << 16, np.uint8), np.zeros((12, 16, 3), np.uint8), 0, 0)


def cold() -> bool:
    """Whether a kernel of COLD_WHEN_MISSING has no entry in numba's cache
    yet (its index file is missing). False when that cannot be told (numba's
    cache layout is its own): then nothing is started."""
    try:
        return any(not os.path.exists(k._cache._cache_file._index_path) for k in COLD_WHEN_MISSING)
    except (AttributeError, TypeError):
        return False


def start() -> None:
    """Start compiling the drawing kernels in a process of their own if the
    cache is cold (and WARM_ENV is not 0); at most one per process."""
    global _process
    if os.environ.get(WARM_ENV, "1") == "0":
        return
    with _lock:
        if _process is not None or not cold():
            return
        _process = subprocess.Popen([sys.executable, "-m", "projrender.drawing.warm"], stdin=subprocess.DEVNULL,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    atexit.register(_stop)


def ready() -> None:
    """Wait for the process ``start`` started, if any (at most READY_TIMEOUT_S):
    from here on the drawing kernels load from the cache."""
    global _process
    with _lock:
        process, _process = _process, None
    if process is not None:
        try:
            process.wait(READY_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _stop() -> None:
    """At exit: a process still compiling is stopped (the render no longer needs it)."""
    with _lock:
        process = _process
    if process is not None and process.poll() is None:
        process.terminate()
        process.wait()


if __name__ == "__main__":
    exercise()
