"""Dask workers started by hand, in another folder than the client's: with a
relative config path, a relative mesh path and a relative ``--out``, the
frames land in the client's output folder, byte-identical to a local render,
and the workers write nothing where they run and read no input file (the
client resolves every path and ships the built geometry)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import scene_dict, tree_state

pytest.importorskip("distributed")  # the test extra installs it: CI runs this test

#: How long the scheduler and the worker may take to come up.
START_SECONDS = 60


def dask_cli(name: str) -> list[str]:
    """``dask scheduler`` / ``dask worker``, the commands a user runs, from this interpreter's environment."""
    return [str(Path(sys.executable).with_name("dask")), name]


def start(cmd, cwd, log):
    return subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


TETRAHEDRON = "v 1 1 1\nv -1 -1 1\nv -1 1 -1\nv 1 -1 -1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n"


@pytest.mark.slow
def test_workers_in_another_folder_render_what_a_local_render_does(tmp_path):
    client_dir, worker_dir, sched_dir = (tmp_path / n for n in ("client", "worker", "scheduler"))
    for d in (client_dir, worker_dir, sched_dir):
        d.mkdir()
    (client_dir / "model.obj").write_text(TETRAHEDRON)
    raw = scene_dict([{"mesh": "model.obj", "color": [0.9, 0.4, 0.2]}], width=32, height=24, frames=3,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}})
    (client_dir / "c.yaml").write_text(yaml.safe_dump(raw))
    address_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")
    scheduler = start(dask_cli("scheduler") + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                               "--scheduler-file", str(address_file)], sched_dir, log)
    worker = None
    try:
        deadline = time.monotonic() + START_SECONDS
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert address_file.exists(), (tmp_path / "dask.log").read_text()
        address = json.loads(address_file.read_text())["address"]
        worker = start(dask_cli("worker") + [address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                                             "--no-dashboard", "--local-directory", str(tmp_path / "scratch")],
                       worker_dir, log)
        before = tree_state(worker_dir)
        remote = subprocess.run([sys.executable, "-m", "projrender", "render", "c.yaml", "--out", "out",
                                 "--scheduler", address, "--threads", "1", "--quiet"],
                                cwd=client_dir, capture_output=True, text=True, timeout=300)
        assert remote.returncode == 0, remote.stderr + (tmp_path / "dask.log").read_text()
        assert tree_state(worker_dir) == before, "a worker wrote into the folder it runs in"
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                stop(proc)
        log.close()
    local = subprocess.run([sys.executable, "-m", "projrender", "render", str(client_dir / "c.yaml"), "--out",
                            str(tmp_path / "local"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert local.returncode == 0, local.stderr
    frames = sorted(p.name for p in (tmp_path / "local" / "frames").iterdir())
    assert len(frames) == 3
    assert sorted(p.name for p in (client_dir / "out" / "frames").iterdir()) == frames
    for name in frames:
        assert (client_dir / "out" / "frames" / name).read_bytes() == \
               (tmp_path / "local" / "frames" / name).read_bytes(), name


def test_the_job_a_worker_gets_needs_no_input_file(tmp_path, monkeypatch):
    """What is shipped (JobSpec) builds the job with the mesh file gone and
    from another working folder: absolute paths and the built geometry."""
    import pickle

    from projrender.batch.processes import JobSpec, _process_job
    from projrender.pipeline.jobs import load_job

    (tmp_path / "model.obj").write_text(TETRAHEDRON)
    raw = scene_dict([{"mesh": "model.obj"}], width=16, height=12)
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(raw))
    monkeypatch.chdir(tmp_path)
    job = load_job(Path("c.yaml"), Path("out"))
    spec = pickle.loads(pickle.dumps(JobSpec.of(job, 1)))
    (tmp_path / "model.obj").unlink()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    there = _process_job(spec)
    assert there.out_dir == tmp_path / "out"
    assert there.digest == job.digest
    assert there.geometry().objects[0].faces.shape == (4, 3)
