import contextlib
import copy
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from projrender.pipeline.jobs import job_from_dict

ROOT = Path(__file__).resolve().parents[1]

#: Property-based tests: a fixed, derandomised profile for CI (the same cases
#: every run, about a minute for the config fuzz) and a long one for local runs.
FUZZ_EXAMPLES_CI = 500
FUZZ_EXAMPLES_DEV = 5000
_QUIET_CHECKS = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
settings.register_profile("ci", max_examples=FUZZ_EXAMPLES_CI, derandomize=True, deadline=None, database=None,
                          suppress_health_check=_QUIET_CHECKS)
settings.register_profile("dev", max_examples=FUZZ_EXAMPLES_DEV, deadline=None, suppress_health_check=_QUIET_CHECKS)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def scene_dict(objects=None, camera=None, width=64, height=48, frames=1, vary=None, **top):
    """A small config mapping: one sphere seen by a primary camera."""
    cfg = {
        "name": "test",
        "image": {"width": width, "height": height, "samples": 1},
        "scene": {"background": [0, 0, 0], "objects": objects if objects is not None else [
            {"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [1, 1, 1]}]},
        "cameras": {"primary": camera or {"eye": [0, 0, 5], "target": [0, 0, 0], "fov_y": 40,
                                          "near": 0.5, "far": 30}},
        "sweep": {"frames": frames, "vary": vary or {}},
    }
    cfg.update(copy.deepcopy(top))
    return cfg


@pytest.fixture
def make_job(tmp_path):
    def make(raw=None, base_dir=ROOT, **kw):
        raw = raw if raw is not None else scene_dict(**kw)
        return job_from_dict(raw, tmp_path / "out", base_dir=base_dir)
    return make


@pytest.fixture
def cli_env():
    """Run the CLI as a user would: a subprocess of this interpreter."""
    return [sys.executable, "-m", "projrender"]


def edge_and_vertex_rays():
    """A 24-segment unit sphere and rays from outside aimed exactly at each
    of its vertices and edge midpoints (where traversal ties and leaks
    happen). Returns (vertices, faces, start (n, 3), targets (n, 3)) float64."""
    import numpy as np

    from projrender.geometry import scene

    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=24)
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    edges = np.unique(np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    targets = np.vstack([v, 0.5 * (v[edges[:, 0]] + v[edges[:, 1]])])  # every vertex and edge midpoint
    start = targets * 3.0 + np.random.default_rng(4).normal(0, 0.2, targets.shape)
    return v, f, start, targets


#: Debian's Chromium, which .ci/run installs (no browser is downloaded).
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def chromium(args: list, profile: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run headless Chromium with ``args`` after the flags every test uses (no
    sandbox, GPU, network or first-run work; its own profile folder)."""
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                           "--disable-quic", "--no-first-run", "--disable-background-networking",
                           "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}", *args],
                          check=True, capture_output=True, text=True, timeout=timeout)


def tree_state(root: Path) -> dict:
    """Every path under ``root`` (not following symlinks) with what it is: a
    file's sha256, a link's target, or "dir": to assert that nothing changed."""
    import hashlib

    state = {}
    for path in sorted(Path(root).rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_symlink():
            state[rel] = "link -> " + os.readlink(path)
        elif path.is_dir():
            state[rel] = "dir"
        else:
            state[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return state


@contextlib.contextmanager
def read_only(folder: Path):
    """Make ``folder`` really read-only while the block runs: a read-only bind
    mount of it when this is root (root writes through any mode bits), its
    mode bits otherwise."""
    folder = Path(folder)
    if os.geteuid() != 0:
        modes = {p: p.stat().st_mode for p in [folder, *folder.rglob("*")] if p.is_dir()}
        for p in modes:
            p.chmod(0o555)
        try:
            yield
        finally:
            for p, mode in modes.items():
                p.chmod(mode)
        return
    subprocess.run(["mount", "--bind", str(folder), str(folder)], check=True)
    try:
        subprocess.run(["mount", "-o", "remount,bind,ro", str(folder)], check=True)
        yield
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def damage_pixels(png: Path) -> None:
    """Zero 16 bytes of a PNG's image data (its header and IEND stay whole, so
    only decoding finds it: libpng reports the IDAT chunk), in a new file put
    in its place (the explorer's copy is a hard link of the frame: damage in
    place would reach it too)."""
    data = bytearray(png.read_bytes())
    at = data.rindex(b"IDAT") + 8
    data[at:at + 16] = bytes(16)
    png.with_suffix(".new").write_bytes(bytes(data))
    os.replace(png.with_suffix(".new"), png)
