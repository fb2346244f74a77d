"""The drawing kernels compiled ahead in a process of their own (``drawing.warm``, issue 24).

Each test runs real processes against an empty numba cache of its own
(``NUMBA_CACHE_DIR`` in tmp_path), so nothing here depends on what earlier
tests compiled.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

#: Renders the config in argv[1] into argv[2] and prints the drawing kernels it compiled itself.
PROBE = r"""
import json, sys
from numba.core import event
record = event.RecordingListener()
event.register("numba:compile", record)
import projrender
projrender.render(json.loads(sys.argv[1]), sys.argv[2])
compiled = sorted({e.data["dispatcher"].py_func.__module__ + "." + e.data["dispatcher"].py_func.__name__
                   for _, e in record.buffer if e.is_start and e.data.get("dispatcher") is not None})
print(json.dumps(compiled))
"""

#: Two panels, every layer a lesson draws: rays, markers, the view volume, the image plane, the eye, labels.
CONFIG = {"image": {"width": 96, "height": 54, "samples": 1}, "panels": ["primary", "observer"],
          "sweep": {"frames": 1},
          "scene": {"objects": [{"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [0.8, 0.3, 0.2]},
                                {"shape": "box", "size": [6, 0.2, 4], "center": [0, -1.2, 0],
                                 "color": [0.6, 0.6, 0.6]}]},
          "cameras": {"primary": {"eye": [0, 0.5, 5], "target": [0, 0, 0]},
                      "observer": {"eye": [7, 3, 6], "target": [0, 0, 0], "far": 200}}}
DRAWING = ("projrender.drawing.",)


def env_for(cache, helper: bool) -> dict:
    return {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PROJRENDER_WARM_KERNELS": "1" if helper else "0"}


@pytest.mark.slow
def test_after_the_warm_process_a_render_compiles_no_drawing_kernel_itself(tmp_path):
    cache = tmp_path / "numba"
    cold = [sys.executable, "-c", "from projrender.drawing import warm; print(warm.cold())"]
    assert subprocess.run(cold, env=env_for(cache, False), capture_output=True, text=True,
                          check=True).stdout.strip() == "True"
    subprocess.run([sys.executable, "-m", "projrender.drawing.warm"], env=env_for(cache, False), check=True)
    assert subprocess.run(cold, env=env_for(cache, False), capture_output=True, text=True,
                          check=True).stdout.strip() == "False"
    done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(CONFIG), str(tmp_path / "out")],
                          env=env_for(cache, False), capture_output=True, text=True, check=True)
    compiled = json.loads(done.stdout.strip().splitlines()[-1])
    # the probe sees compiles: the tracing kernels were compiled here (the warm process leaves them)
    assert "projrender.tracing.packets._trace_pixels" in compiled, compiled
    # and every drawing kernel came from the warm process's cache, at the types a frame uses
    assert not [name for name in compiled if name.startswith(DRAWING)], compiled


def test_a_render_that_ends_first_leaves_no_compiling_process(tmp_path):
    started = subprocess.run(
        [sys.executable, "-c", "from projrender.drawing import warm; warm.start(); print(warm._process.pid)"],
        env=env_for(tmp_path / "numba", True), capture_output=True, text=True, check=True)
    pid = int(started.stdout.strip())
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:  # the parent has exited; its atexit stopped the child
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        if open(f"/proc/{pid}/stat").read().split()[2] == "Z":  # a zombie of a reaped-by-init parent: gone
            break
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        pytest.fail(f"the warm process {pid} outlived the render that started it")


def test_no_process_is_started_when_told_not_to(tmp_path):
    script = "from projrender.drawing import warm; warm.start(); print(warm._process is None)"
    off = subprocess.run([sys.executable, "-c", script], env=env_for(tmp_path / "numba", False),
                         capture_output=True, text=True, check=True)
    assert off.stdout.strip() == "True"
