"""Worker processes: a pool of spawned processes (no threads or Embree state
is forked), each building the scene once and rendering many frames sent to
it over a pipe. A worker ends within a second of its parent (even a
``kill -9``), never holds the parent's stdout, and one that dies is
reported with the frame it was rendering."""

from __future__ import annotations

import collections
import ctypes
import hashlib
import json
import os
import resource
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .. import faults
from ..errors import WorkerDied
from ..pipeline.jobs import Job, job_from_dict
from ..pipeline.renderer import render_frame
from ..pipeline.write import write_frame


@dataclass(frozen=True)
class JobSpec:
    """What a worker process needs to rebuild a Job, picklable: the config
    mapping, absolute paths (a worker started elsewhere, as a dask worker
    is, has another working folder) and the built geometry, so that a worker
    reads no input file (it needs the output folder only)."""

    raw: dict
    out_dir: str
    base_dir: str
    source: str
    threads: int | None
    digest: str  # of the config and geometry: a worker keeps one Job per digest
    built: tuple = ()  # Job._geometry: (SceneGeometry, float32 origin (3,))
    framing: list | None = None  # Job.framing: the framed observers' poses, not solved again

    @property
    def key(self) -> str:
        text = json.dumps([self.digest, self.out_dir, self.base_dir, self.threads], default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    @classmethod
    def of(cls, job: Job, threads: int | None) -> "JobSpec":
        job.geometry()
        return cls(job.raw, os.path.abspath(job.out_dir), os.path.abspath(job.base_dir), job.source, threads,
                   job.digest, job._geometry, job.framing)


_JOBS: dict[str, Job] = {}  # per process: the scene is built once and kept


def _process_job(spec: JobSpec) -> Job:
    job = _JOBS.get(spec.key)
    if job is None:
        job = job_from_dict(spec.raw, Path(spec.out_dir), Path(spec.base_dir), spec.source, spec.threads,
                            built=spec.built, framing=spec.framing)
        _JOBS[spec.key] = job
    return job


def render_task(spec: JobSpec, k: int) -> tuple[dict, int]:
    """Render and write frame k in whatever process runs this; returns the
    frame's record and the process's peak resident memory in bytes."""
    job = _process_job(spec)
    record = write_frame(job, render_frame(job, k))
    faults.hook("written", k)
    return record, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


#: Linux prctl option: a signal for this process when its parent dies.
PR_SET_PDEATHSIG = 1
#: How often a worker checks that its parent is still there (the portable
#: guard, for systems without prctl): an orphan exits within this.
PARENT_POLL_SECONDS = 0.5
#: Exit status of a worker whose parent is gone.
EXIT_ORPHANED = 3
#: What reading from or writing to a pipe whose other end is gone raises
#: (EOFError at a clean end, ConnectionResetError or BrokenPipeError after a kill -9).
PARENT_GONE = (EOFError, OSError)
#: How long a worker may take to stop when asked (it finishes its frame).
STOP_SECONDS = 10.0


def _guard_parent(parent: int) -> None:
    """End this process as soon as ``parent`` dies: SIGKILL from the kernel
    on Linux (PR_SET_PDEATHSIG), and everywhere a thread polling getppid."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(EXIT_ORPHANED)

    if os.getppid() != parent:  # died before prctl took effect
        os._exit(EXIT_ORPHANED)
    threading.Thread(target=watch, name="projrender-parent-guard", daemon=True).start()


def _worker_main(conn, spec: JobSpec, parent: int) -> None:
    """A worker process: render the frames the parent sends until it sends
    None; send back ("done", k, record, rss) or ("error", k, exception)."""
    _guard_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent decides
    signal.signal(signal.SIGTERM, _stop_worker)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # never hold the parent's stdout (a pipe to tee must end with the parent)
    os.close(devnull)
    try:
        _serve(conn, spec)
    except PARENT_GONE:  # the pipe broke: the parent is gone and nobody is left to tell
        os._exit(EXIT_ORPHANED)


def _serve(conn, spec: JobSpec) -> None:
    while True:
        k = conn.recv()
        if k is None:
            return
        try:
            record, rss = render_task(spec, k)
        except Exception as exc:
            try:
                conn.send(("error", k, exc))
            except PARENT_GONE:
                raise
            except Exception:  # an exception that does not pickle
                conn.send(("error", k, RuntimeError(f"frame {k}: {type(exc).__name__}: {exc}")))
            return
        conn.send(("done", k, record, rss))


def _stop_worker(signum, frame) -> None:
    """SIGTERM: the parent stops this worker; unwinding runs the finally
    blocks that remove temporaries. What a writer cut short prints is noise."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)
    sys.exit(128 + signum)


@dataclass
class _Worker:
    process: object  # multiprocessing.Process
    conn: object  # its end of the pipe
    frame: int | None = None  # the frame it renders


def run_processes(job: Job, todo: list[int], workers: int, threads: int, finished) -> int:
    """A pool of ``workers`` processes (spawned: no threads or Embree state is
    forked); each builds the scene once and renders many frames, one at a
    time, sent over a pipe. A worker that dies is reported (WorkerDied) with
    the frame it was rendering; the others are stopped."""
    import multiprocessing
    from multiprocessing.connection import wait as wait_any

    ctx = multiprocessing.get_context("spawn")
    spec = JobSpec.of(job, threads)  # tracing threads per process
    queue = collections.deque(todo)
    pool: list[_Worker] = []
    peak = 0

    def give(w: _Worker) -> None:
        frame = queue.popleft() if queue else None
        try:
            w.conn.send(frame)
        except OSError:  # it died between two frames
            w.process.join(STOP_SECONDS)
            raise WorkerDied(w.frame if frame is None else frame, w.process.exitcode) from None
        w.frame = frame

    ok = False
    try:
        for _ in range(min(workers, len(todo))):
            mine, theirs = ctx.Pipe()
            proc = ctx.Process(target=_worker_main, args=(theirs, spec, os.getpid()), daemon=True)
            proc.start()
            theirs.close()
            pool.append(_Worker(proc, mine))
        for w in pool:
            give(w)
        while any(w.frame is not None for w in pool):
            busy = [w for w in pool if w.frame is not None]
            ready = wait_any([w.conn for w in busy] + [w.process.sentinel for w in busy])
            for w in busy:
                if w.conn in ready or w.conn.poll():
                    try:
                        message = w.conn.recv()
                    except EOFError:
                        message = None
                    if message is None:
                        w.process.join(STOP_SECONDS)
                        raise WorkerDied(w.frame, w.process.exitcode)
                    if message[0] == "error":
                        raise message[2]
                    _, _, record, rss = message
                    peak = max(peak, rss)
                    finished(record)
                    give(w)
                elif w.process.sentinel in ready:
                    w.process.join(STOP_SECONDS)
                    raise WorkerDied(w.frame, w.process.exitcode)
        ok = True
    finally:
        _stop(pool, graceful=ok)
    return peak


def _stop(pool: list[_Worker], graceful: bool) -> None:
    """End every worker: asked (they are idle) or, after a failure, SIGTERM
    (a worker's temporaries go with it), then SIGKILL if it lingers."""
    for w in pool:
        if not graceful and w.process.is_alive():
            w.process.terminate()
    for w in pool:
        w.process.join(STOP_SECONDS)
        if w.process.is_alive():
            w.process.kill()
            w.process.join()
        w.conn.close()
