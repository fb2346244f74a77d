"""A pytest plugin for the mutation run: every numba kernel compiled before mutmut forks.

mutmut runs each mutant's tests in a child forked from one server process.
Whatever that process has compiled, every child inherits; whatever it has
not, every child compiles (or loads from numba's cache) again and throws
away when it exits, which costs seconds of a limit meant for the tests. So
the server, while it collects the tests (``-p benchmarks.mutation.warmup``),
renders frame 0 of every golden config with every tracer backend and draws
one of everything (``projrender.drawing.warm.exercise``). Nothing is
written but numba's cache; the frames are thrown away.
"""

from __future__ import annotations

import copy
import os
import tempfile
from pathlib import Path

import yaml

GOLDEN_CONFIGS = Path(__file__).resolve().parents[2] / "tests" / "golden" / "configs"


def stop_library_threads() -> None:
    """Stop OpenEXR's and OpenImageIO's thread pools (rendering starts
    them): a forked child has a pool's bookkeeping but not its threads, and
    its first EXR write would wait on them forever. A child's render starts
    pools of its own (images.use_threads); the bytes do not depend on them."""
    import OpenEXR
    import OpenImageIO as oiio

    OpenEXR.set_global_thread_count(0)
    oiio.attribute("threads", 1)


def compile_kernels() -> None:
    """Render frame 0 of each golden config with each backend (depth AOV on)."""
    from projrender.drawing import warm
    from projrender.pipeline import jobs, renderer
    from projrender.tracing import BACKENDS

    warm.exercise()
    with tempfile.TemporaryDirectory() as out:
        for config in sorted(GOLDEN_CONFIGS.glob("*.yaml")):
            raw = yaml.safe_load(config.read_text())
            for backend in BACKENDS:
                data = copy.deepcopy(raw)
                data.setdefault("trace", {})["backend"] = backend
                data.setdefault("output", {})["aovs"] = ["depth"]
                job = jobs.job_from_dict(data, Path(out) / backend, base_dir=config.parent)
                renderer.render_frame(job, 0)


_compiled = False


def pytest_configure(config) -> None:
    """Once per process: the children forked after it find the flag set."""
    global _compiled
    if not _compiled:
        compile_kernels()
        # before every fork, not once: mutmut's server runs its clean tests itself, which start the pools again
        os.register_at_fork(before=stop_library_threads)
        _compiled = True
