"""Sweeps as batch jobs: frame selection, resuming, shards, workers, Dask, manifests.

Nothing is lost when a job dies: every file is written atomically, and a
frame is done when its PNG (written last, carrying the frame's record and the
config digest in its header) and every other file of the frame read back
cleanly with the same digest. A rerun renders exactly the frames that are not
done, so a killed and restarted render ends with the same files as one that
was never interrupted; a changed config (another digest) renders everything
again and never lists old frames.

The same frames come out of one process, many processes (``workers``), a job
array (``shard`` K/N: every N-th frame, each shard writing its own manifest
part, merged by ``assemble``) or a Dask cluster (through its
concurrent.futures interface): a frame is a pure function of the config and
its index, and each is written under its own name.
"""

from __future__ import annotations

import collections
import ctypes
import fcntl
import hashlib
import json
import logging
import os
import resource
import signal
import socket
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import __version__, compose, io, labels, pipeline, raster, sweep, vector
from . import layout as panel_layout
from .config import Config, ConfigError
from .pipeline import DIGEST_KEY, RECORD_KEY, Job

log = logging.getLogger("projrender")

MANIFEST = "manifest.json"
FIGURE = "figure.png"
#: Subfolders whose numbered files belong to frames (stale ones are removed).
FRAME_FOLDERS = ("frames", "aov", "rays", "panels", "vector")
#: The output folder's lock (not an output: it stays, unlocked, after a run).
LOCK_FILE = ".projrender.lock"
#: Frames rendered and waiting for the writer, at most: a slow write (a
#: busy disk, a PNG that compresses badly) does not stall the tracer, and
#: memory stays bounded (a 1080p frame's buffers are about 100 MB).
WRITE_AHEAD = 3
#: Test hook: "kill-at:K" makes the process that wrote frame K SIGKILL itself
#: right after; "interrupt-after:N" sends SIGINT to the render (to its process
#: group when it leads one, like Ctrl-C) once N frames rendered by this run
#: are reported done. Read in _fault only; unset, nothing happens.
FAULT_ENV = "PROJRENDER_FAULT"


def _fault(kind: str, k: int) -> bool:
    """Whether the fault hook asks for ``kind`` at frame k."""
    text = os.environ.get(FAULT_ENV, "")
    name, _, frame = text.partition(":")
    return name == kind and frame.strip().isdigit() and int(frame) == k


def _after_write(k: int) -> None:
    if _fault("kill-at", k):
        os.kill(os.getpid(), signal.SIGKILL)


def _after_finish(rendered: int) -> None:
    if _fault("interrupt-after", rendered):
        if os.getpgrp() == os.getpid():
            os.killpg(os.getpgrp(), signal.SIGINT)
        else:
            os.kill(os.getpid(), signal.SIGINT)


# ------------------------------------------------------------------ failures


class WorkerDied(RuntimeError):
    """A worker process ended (a signal, an exit) while rendering ``frame``."""

    def __init__(self, frame: int, exitcode: int | None):
        self.frame, self.exitcode = frame, exitcode
        self.done = self.total = 0  # set by render_sweep: frames of the selection on disk
        super().__init__(frame, exitcode)

    @property
    def cause(self) -> str:
        if self.exitcode is not None and self.exitcode < 0:
            try:
                return signal.Signals(-self.exitcode).name
            except ValueError:
                return f"signal {-self.exitcode}"
        return f"exit status {self.exitcode}"

    def __str__(self) -> str:
        return (f"worker rendering frame {self.frame} died ({self.cause}); {self.done} of {self.total} "
                f"frames are done; run again to finish")


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) stopped a sweep; ``done`` of ``total`` frames are on disk."""

    def __init__(self, done: int, total: int):
        self.done, self.total = done, total
        super().__init__(done, total)

    def __str__(self) -> str:
        return f"interrupted after {self.done} of {self.total} frames; run again to finish"


# ------------------------------------------------------------------ output folder


def prepare_output(out_dir: Path, label: str = "output folder") -> None:
    """Create the output folder (and its parents) and check that files can be
    written in it, before anything is rendered. ``label`` names the setting in
    messages (e.g. --out). Raises ConfigError."""
    out = Path(out_dir)
    where = f"{label} {out}"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{where}: is a file, not a folder; give a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot create it ({exc.strerror}); give a writable folder") from None
    for name in FRAME_FOLDERS:
        if (out / name).exists() and not (out / name).is_dir():
            raise ConfigError(f"{where}: {name} is a file, not a folder; move it away")
    try:
        io.check_writable(out)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot write there ({exc.strerror}); give a writable folder") from None


@contextmanager
def output_lock(out_dir: Path, wait: bool = False, shared: bool = False):
    """Hold the output folder's lock (flock on LOCK_FILE, which names the
    holder's pid, host and start time) while the block runs. Another holder
    means ConfigError, or waiting for it with ``wait``. ``shared``: shards of
    a job array may hold it together; a whole render or assemble may not."""
    out = Path(out_dir)
    path = out / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create its lock file {LOCK_FILE} ({exc.strerror})") from None
    try:
        mode = fcntl.LOCK_SH if shared else fcntl.LOCK_EX
        try:
            fcntl.flock(fd, mode if wait else mode | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(f"{out}: locked by {_lock_holder(fd)}; wait for it or use --wait") from None
        holder = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%d %H:%M:%S %Z", time.localtime())}
        if not shared:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(holder) + "\n").encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def _lock_holder(fd: int) -> str:
    try:
        h = json.loads(os.pread(fd, 4096, 0).decode())
        return f"process {int(h['pid'])} on {h['host']} (started {h['started']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


# ------------------------------------------------------------------ selection


def parse_frames(text: str, count: int) -> list[int]:
    """Frames 'A:B[:S]' (Python slice: B excluded, any part may be empty) or 'K'."""
    try:
        parts = [int(p) if p.strip() else None for p in text.split(":")]
    except ValueError:
        raise ConfigError(f"--frames: expected A:B[:S] or a frame number, got {text!r}") from None
    if len(parts) == 1:
        if parts[0] is None or not 0 <= parts[0] < count:
            raise ConfigError(f"--frames: frame {text} is not in the sweep (0 to {count - 1})")
        return [parts[0]]
    if len(parts) > 3 or (len(parts) == 3 and parts[2] is not None and parts[2] <= 0):
        raise ConfigError(f"--frames: expected A:B[:S] with S > 0, got {text!r}")
    chosen = list(range(count))[slice(*parts)]
    if not chosen:
        raise ConfigError(f"--frames: {text} selects no frame of the sweep (0 to {count - 1})")
    return chosen


def parse_shard(text: str) -> tuple[int, int]:
    """'K/N' with 1 <= K <= N (K is 1-based)."""
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise ConfigError(f"--shard: expected K/N (e.g. 1/4), got {text!r}") from None
    if not (n >= 1 and 1 <= k <= n):
        raise ConfigError(f"--shard: K/N needs 1 <= K <= N (K is 1-based), got {text!r}")
    return k, n


def select(count: int, frames: list[int] | None = None, shard: tuple[int, int] | None = None) -> list[int]:
    """The frames to render: the selection, then every N-th of it for shard K/N
    (interleaved, so each shard gets frames from all along the sweep)."""
    chosen = list(range(count)) if frames is None else frames
    if shard is not None:
        k, n = shard
        chosen = chosen[k - 1::n]
    return chosen


# ------------------------------------------------------------------ resuming


#: Keys of a frame record (the frame PNG's projrender:record) that verification reads.
RECORD_KEYS = {"index": int, "files": dict, "sha256": dict, "cameras": dict}


def read_record(head: dict) -> dict | None:
    """The frame record in a frame PNG's header, or None if it is not JSON or
    lacks a key of RECORD_KEYS."""
    try:
        record = json.loads(head[RECORD_KEY])
    except (KeyError, TypeError, ValueError):
        return None
    if not isinstance(record, dict) or not all(isinstance(record.get(k), t) for k, t in RECORD_KEYS.items()):
        return None
    return record


def verify_frame(out_dir: Path, files: dict[str, str], digest: str, warn: bool = True) -> dict | None:
    """The record of a frame that is done, or None. Done: the frame PNG ends
    with IEND, decodes to the last pixel and carries ``digest`` and a record
    naming ``files``; every other file is there with the sha256 the record
    gives. A header that cannot be read is logged (with ``warn``)."""
    out_dir = Path(out_dir)
    frame = out_dir / files["frame"]
    if not frame.is_file():
        return None
    head = io.read_attributes(frame)
    if head is None or head.get(DIGEST_KEY) != digest:
        return None
    record = read_record(head)
    if record is None:
        if warn:
            log.warning(f"{_frame_label(files)}: header unreadable; rendering it again")
        return None
    if record["files"] != files:
        return None
    for key, rel in files.items():
        if key == "frame":
            continue
        path = out_dir / rel
        try:
            if not path.is_file() or record["sha256"].get(key) != io.sha256_file(path):
                return None
        except OSError:
            return None
    if not io.png_complete(frame) or not io.decodes(frame):
        return None
    return record


def _frame_label(files: dict[str, str]) -> str:
    stem = Path(files["frame"]).stem.rsplit("_", 1)[-1]
    return f"frame {int(stem)}" if stem.isdigit() else files["frame"]


def _frame_folder_files(job: Job):
    """(folder, path) of every file under the FRAME_FOLDERS of the job's
    output, temporaries aside, in sorted order."""
    for folder in FRAME_FOLDERS:
        root = job.out_dir / folder
        for path in sorted(root.rglob("*")) if root.is_dir() else ():
            if path.is_file() and io.TMP_MARKER not in path.name:
                yield folder, path


def remove_stale_frames(job: Job) -> int:
    """Remove numbered frame files past the end of the sweep (left by a longer,
    older config): they can never belong to this one."""
    n = len(job.frames)
    removed = 0
    for _, path in _frame_folder_files(job):
        stem = path.stem.rsplit("_", 1)[-1]
        if stem.isdigit() and int(stem) >= n:
            path.unlink()
            removed += 1
    return removed


def remove_stale_outputs(job: Job, old_animations: set[str]) -> int:
    """After a complete render: remove the files in FRAME_FOLDERS that the
    config does not make (AOVs, separate panels or SVGs turned off, another
    frame count), and the animations an earlier manifest recorded that this
    config does not make (another name or format). Logs what went."""
    keep = {rel for k in range(len(job.frames)) for rel in pipeline.frame_files(job, k).values()}
    current = {f"{job.config.name}.{fmt}" for fmt in job.config.output.animation}
    gone: dict[str, int] = {}
    for folder, path in _frame_folder_files(job):
        if path.relative_to(job.out_dir).as_posix() not in keep:
            path.unlink()
            gone[folder + "/"] = gone.get(folder + "/", 0) + 1
    for name in sorted(old_animations - current):
        path = job.out_dir / name
        if Path(name).name == name and path.is_file():
            path.unlink()
            gone[name] = gone.get(name, 0) + 1
    n = sum(gone.values())
    if n:
        log.warning(f"removed {n} stale file{'s' if n > 1 else ''} ({', '.join(gone)})")
    return n


# ------------------------------------------------------------------ workers


@dataclass(frozen=True)
class JobSpec:
    """What a worker process needs to rebuild a Job: small and picklable."""

    raw: dict
    out_dir: str
    base_dir: str
    source: str
    threads: int | None

    @property
    def key(self) -> str:
        text = json.dumps([self.raw, self.out_dir, self.base_dir, self.threads], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    @classmethod
    def of(cls, job: Job, threads: int | None) -> "JobSpec":
        return cls(job.raw, str(job.out_dir), str(job.base_dir), job.source, threads)


_JOBS: dict[str, Job] = {}  # per process: the scene is built once and kept


def _process_job(spec: JobSpec) -> Job:
    job = _JOBS.get(spec.key)
    if job is None:
        job = pipeline.job_from_dict(spec.raw, Path(spec.out_dir), Path(spec.base_dir), spec.source, spec.threads)
        _JOBS[spec.key] = job
    return job


def render_task(spec: JobSpec, k: int) -> tuple[dict, int]:
    """Render and write frame k in whatever process runs this; returns the
    frame's record and the process's peak resident memory in bytes."""
    job = _process_job(spec)
    record = pipeline.write_frame(job, pipeline.render_frame(job, k))
    _after_write(k)
    return record, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


#: Linux prctl option: a signal for this process when its parent dies.
PR_SET_PDEATHSIG = 1
#: How often a worker checks that its parent is still there (the portable
#: guard, for systems without prctl): an orphan exits within this.
PARENT_POLL_SECONDS = 0.5
#: Exit status of a worker whose parent is gone.
EXIT_ORPHANED = 3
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
    while True:
        try:
            k = conn.recv()
        except EOFError:
            return
        if k is None:
            return
        try:
            record, rss = render_task(spec, k)
        except Exception as exc:
            try:
                conn.send(("error", k, exc))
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


def _run_processes(job: Job, todo: list[int], workers: int, threads: int, finished) -> int:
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


# ------------------------------------------------------------------ sweeps


@dataclass
class Summary:
    frames: int  # in the selection
    rendered: int
    skipped: int  # already done
    seconds: float
    out_dir: Path
    manifest: Path | None
    warnings: list[str]
    timings: dict = field(default_factory=dict)
    animations: dict = field(default_factory=dict)
    explorer: Path | None = None  # explorer/index.html, if output.explorer
    figure: Path | None = None
    peak_rss: int = 0  # bytes, the largest of any process that rendered
    threads: int = 0  # tracing threads per process (0: a remote cluster's workers chose)


def render_sweep(job: Job, *, frames: list[int] | None = None, shard: tuple[int, int] | None = None,
                 workers: int | None = None, executor: str | None = None, scheduler: str | None = None,
                 threads: int | None = None, force: bool = False,
                 progress: Callable[[int, int], None] | None = None, wait: bool = False,
                 out_label: str = "output folder") -> Summary:
    """Render the selected frames that are not done yet, then write the
    manifest (or this shard's part) and, for a complete sweep, the animations
    and the figure. progress(done, total) is called as frames finish.

    The output folder is checked (prepare_output, ``out_label`` naming it)
    and locked (output_lock; ``wait`` for another holder) first. When the
    sweep stops early the frames done stay, with a manifest listing them:
    Ctrl-C raises Interrupted, a dead worker WorkerDied (both with the count
    done), a failed write io.WriteError."""
    prepare_output(job.out_dir, out_label)
    with output_lock(job.out_dir, wait=wait, shared=shard is not None):
        return _sweep(job, frames, shard, workers, executor, scheduler, threads, force, progress)


def _sweep(job: Job, frames, shard, workers, executor, scheduler, threads, force, progress) -> Summary:
    t0 = time.perf_counter()
    cfg = job.config
    workers = workers or cfg.workers
    executor = executor or ("dask" if scheduler or cfg.scheduler else cfg.executor)
    scheduler = scheduler or cfg.scheduler
    io.remove_stale_temporaries(job.out_dir)
    manifest_path = job.out_dir / (MANIFEST if shard is None else f"manifest.shard-{shard[0]}-of-{shard[1]}.json")
    old_animations = _animation_files(read_manifest(manifest_path))
    _drop_if_stale(manifest_path, job.digest)
    if shard is None:
        remove_stale_frames(job)
    selection = select(len(job.frames), frames, shard)
    records: dict[int, dict] = {}
    if not force:
        for k in selection:
            record = verify_frame(job.out_dir, pipeline.frame_files(job, k), job.digest)
            if record is not None:
                records[k] = record
    todo = [k for k in selection if k not in records]
    skipped = len(records)
    total = len(selection)
    if progress:
        progress(skipped, total)
    timings: dict = {}
    done_count = [skipped]

    def finished(record: dict) -> None:
        records[record["index"]] = record
        done_count[0] += 1
        if progress:
            progress(done_count[0], total)
        _after_finish(done_count[0] - skipped)

    try:
        if executor == "dask":  # a remote cluster's workers keep their own count unless told
            per_process = threads if scheduler else _threads_per_worker(workers, threads)
            peak = _run_dask(job, todo, scheduler, workers, per_process, finished)
        elif workers > 1 and len(todo) > 1:
            per_process = _threads_per_worker(workers, threads)
            peak = _run_processes(job, todo, workers, per_process, finished)
        else:
            per_process = job.scene()[1].threads
            peak = _run_here(job, todo, timings, finished)
        summary = Summary(total, len(todo), skipped, 0.0, job.out_dir, None, job.scene()[0].warnings, timings,
                          peak_rss=peak, threads=per_process or 0)
        entries = [records[k] for k in sorted(records)]
        if shard is None:
            entries = _all_done(job, records)  # resumed frames outside the selection count too
            complete = len(entries) == len(job.frames)
            if complete and cfg.output.animation:
                summary.animations = _animations(job, entries, manifest_path, changed=bool(todo))
            if complete and cfg.figure is not None:
                summary.figure = job.out_dir / FIGURE
                if todo or not _figure_current(job):
                    render_figure(job)
            if complete:
                remove_stale_outputs(job, old_animations)
                old_animations = set()
        io.write_json(manifest_path, manifest(job, entries, shard, summary.animations, old_animations))
        if shard is None and complete and cfg.output.explorer:
            from . import explorer  # reads the manifest just written

            summary.explorer = job.out_dir / explorer.EXPLORER_DIR / "index.html"
            if todo or not summary.explorer.is_file():
                explorer.write_explorer(job.out_dir, threads, scene_of=job)
    except BaseException as exc:
        if isinstance(exc, ConfigError):
            raise  # bad input (say, no Dask): nothing to salvage, nothing written
        done = _salvage(job, records, selection, shard, manifest_path, old_animations)
        if isinstance(exc, KeyboardInterrupt):
            raise Interrupted(done, total) from None
        if isinstance(exc, WorkerDied):
            exc.done, exc.total = done, total
        raise
    summary.manifest = manifest_path
    summary.seconds = time.perf_counter() - t0
    return summary


def _salvage(job: Job, records: dict[int, dict], selection: list[int], shard, manifest_path: Path,
             old_animations: set[str]) -> int:
    """After a sweep stopped early (workers already ended): remove the dead
    writers' temporaries, list the frames done in the manifest (if it can be
    written) and return how many of the selection are done. ``records``: the
    frames known done; the others are checked (a worker may have written one
    it never reported)."""
    io.remove_stale_temporaries(job.out_dir)
    done = _all_done(job, records)
    chosen = set(selection)
    try:
        io.write_json(manifest_path, manifest(job, [e for e in done if shard is None or e["index"] in chosen], shard,
                                              {}, old_animations))
    except OSError:
        pass  # a full disk: the frames on disk still count on the next run
    return sum(e["index"] in chosen for e in done)


def _animation_settings(job: Job) -> dict:
    """What the animations depend on besides the frames: a change encodes them again."""
    out = job.config.output
    return {"digest": job.digest, "fps": out.fps, "gif_width": out.gif_width,
            "mp4": {"crf": io.MP4_CRF, "preset": io.MP4_PRESET}}


def _animations(job: Job, entries: list[dict], manifest_path: Path, changed: bool) -> dict:
    """The animations of a complete sweep, encoded again only if a frame was
    rendered, a file is missing, or the settings changed since the manifest."""
    out = job.config.output
    previous = (read_manifest(manifest_path) or {}).get("animations")
    previous = previous if isinstance(previous, dict) else {}
    settings = _animation_settings(job)
    current = {fmt: a for fmt, a in previous.items()
               if fmt in out.animation and isinstance(a, dict) and a.get("settings") == settings
               and a.get("file") == f"{job.config.name}.{fmt}" and (job.out_dir / a["file"]).is_file()}
    todo = list(out.animation) if changed else [f for f in out.animation if f not in current]
    if todo:
        made = animate(job.out_dir, entries, todo, out.fps, out.gif_width, job.config.name)
        for a in made.values():
            a["settings"] = settings
        current.update(made)
    return {fmt: current[fmt] for fmt in out.animation}


FIGURE_KEY = "projrender:figure"


def _figure_digest(job: Job) -> str:
    """What the figure depends on: the frames' config and the figure section."""
    text = job.digest + json.dumps(job.config.figure.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _figure_current(job: Job) -> bool:
    head = io.read_attributes(job.out_dir / FIGURE) if (job.out_dir / FIGURE).is_file() else None
    digest = _figure_digest(job)
    if head is None or head.get(FIGURE_KEY) != digest or not io.decodes(job.out_dir / FIGURE):
        return False
    return all(_vector_digest(job.out_dir / FIGURE.replace(".png", f".{fmt}")) == digest
               for fmt in job.config.figure.vector)


def _vector_digest(path: Path) -> str | None:
    """The digest an SVG or PDF written by ``vector`` carries, or None."""
    return vector.pdf_digest(path) if path.suffix == ".pdf" else vector.svg_digest(path)


def read_manifest(path: Path) -> dict | None:
    """A manifest's JSON object, or None (missing, unreadable, not JSON, not an object)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _animation_files(m: dict | None) -> set[str]:
    """The animation files a manifest records (its own and earlier stale ones)."""
    if m is None:
        return set()
    animations = m.get("animations") if isinstance(m.get("animations"), dict) else {}
    files = {a.get("file") for a in animations.values() if isinstance(a, dict)}
    stale = m.get("stale_animations") if isinstance(m.get("stale_animations"), list) else []
    return {f for f in files | set(stale) if isinstance(f, str)}


def _drop_if_stale(path: Path, digest: str) -> None:
    """A manifest from another config (or one that cannot be read) must not
    outlive a restarted render."""
    m = read_manifest(path)
    if path.is_file() and (m is None or m.get("config_digest") != digest):
        path.unlink()


def _all_done(job: Job, records: dict[int, dict]) -> list[dict]:
    """The record of every frame of the sweep that is done, in frame order:
    ``records`` (known done), the others verified on disk."""
    out = []
    for k in range(len(job.frames)):
        record = records.get(k) or verify_frame(job.out_dir, pipeline.frame_files(job, k), job.digest, warn=False)
        if record is not None:
            out.append(record)
    return out


def _run_here(job: Job, todo: list[int], timings: dict, finished) -> int:
    """In this process: the next frames render while the writer thread
    encodes and writes the ones before (the writers release the GIL); the
    renderer waits only when WRITE_AHEAD frames are queued."""
    def write(frame: pipeline.Frame) -> dict:
        record = pipeline.write_frame(job, frame, timings)
        _after_write(frame.index)
        return record

    pending: collections.deque[Future] = collections.deque()
    with ThreadPoolExecutor(1) as writer:
        for k in todo:
            frame = pipeline.render_frame(job, k, timings)
            pending.append(writer.submit(write, frame))
            while len(pending) > WRITE_AHEAD or (pending and pending[0].done()):
                finished(pending.popleft().result())  # in frame order
        while pending:
            finished(pending.popleft().result())
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _threads_per_worker(workers: int, threads: int | None) -> int:
    return threads or int(os.environ.get("PROJRENDER_THREADS", 0)) or max(1, (os.cpu_count() or 1) // workers)


def _collect(futures: list[Future], finished) -> int:
    peak = 0
    remaining = set(futures)
    while remaining:
        done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
        for f in done:
            record, rss = f.result()
            peak = max(peak, rss)
            finished(record)
    return peak


def _run_dask(job: Job, todo: list[int], scheduler: str | None, workers: int, threads: int | None,
              finished) -> int:
    """On a dask.distributed cluster through its concurrent.futures executor:
    the scheduler at ``scheduler``, or a LocalCluster of ``workers`` processes;
    ``threads`` tracing threads per process (None: each worker's cores)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("executor dask needs dask.distributed: pip install 'projrender[dask]'") from None
    if not todo:
        return 0
    cluster = None
    spec = JobSpec.of(job, threads)
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        pool = client.get_executor(pure=False)
        return _collect([pool.submit(render_task, spec, k) for k in todo], finished)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ------------------------------------------------------------------ manifest


def manifest(job: Job, entries: list[dict], shard: tuple[int, int] | None = None,
             animations: dict | None = None, stale_animations: set[str] = frozenset()) -> dict:
    """The manifest; ``stale_animations``: animations of an earlier config,
    removed once this sweep is complete."""
    geometry, _ = job.scene()
    return {
        "projrender": __version__,
        "name": job.config.name,
        "config": job.source,
        "config_digest": job.digest,
        "config_data": job.config.model_dump(mode="json", by_alias=True),
        "frame_count": len(job.frames),
        "complete": len(entries) == len(job.frames),
        "shard": list(shard) if shard else None,
        "image": job.config.image.model_dump(),
        "panels": job.config.panels,
        "scene": {
            "triangles": geometry.triangle_count,
            "objects": [{"name": o.name, "index": o.index, "triangles": int(len(o.faces)), "segments": o.segments}
                        for o in geometry.objects],
            "warnings": geometry.warnings,
        },
        "animations": animations or {},
        "stale_animations": sorted(stale_animations),
        "frames": entries,
    }


@dataclass
class Assembled:
    manifest: Path
    frames: int
    animations: dict


#: Keys every manifest (part) has, with their types, for assemble.
MANIFEST_KEYS = {"config_digest": str, "frame_count": int, "config_data": dict}


def assemble(out_dir: Path, formats: list[str] | None = None, fps: float | None = None,
             wait: bool = False) -> Assembled:
    """Merge the manifest parts in ``out_dir`` (shards, or an earlier run) into
    manifest.json, checking every frame on disk, and build the animations.
    Holds the folder's lock (``wait``: for another holder)."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise ConfigError(f"{out_dir}: not a folder; give a render's output folder")
    with output_lock(out_dir, wait=wait):
        return _assemble(out_dir, formats, fps)


def _assemble(out_dir: Path, formats: list[str] | None, fps: float | None) -> Assembled:
    parts = sorted(out_dir.glob("manifest.shard-*.json"))
    if (out_dir / MANIFEST).is_file():
        parts.append(out_dir / MANIFEST)
    if not parts:
        raise ConfigError(f"{out_dir}: no manifest.json or manifest.shard-*.json to assemble")
    loaded = []
    for p in parts:
        m = read_manifest(p)
        bad = "not a JSON object" if m is None else next(
            (f"{k}: missing or not {t.__name__}" for k, t in MANIFEST_KEYS.items() if not isinstance(m.get(k), t)),
            None)
        if bad:
            raise ConfigError(f"{p}: not a projrender manifest ({bad}); render again to write it")
        loaded.append(m)
    digests = {m["config_digest"] for m in loaded}
    if len(digests) > 1:
        names = ", ".join(p.name for p in parts)
        raise ConfigError(f"{out_dir}: manifest parts come from different configs ({names}); "
                          f"render the shards again with one config")
    first = loaded[0]
    digest, count = first["config_digest"], first["frame_count"]
    try:
        cfg = Config.model_validate(first["config_data"])
    except ValueError as exc:
        detail = str(exc).splitlines()[1] if len(str(exc).splitlines()) > 1 else str(exc)
        raise ConfigError(f"{parts[0]}: config_data: not a valid config ({detail}); render again") from None
    light = Job(cfg, [cfg] * count, out_dir)  # for file names only: no scene needed
    entries, missing = [], []
    for k in range(count):
        record = verify_frame(out_dir, pipeline.frame_files(light, k), digest, warn=False)  # listed below
        (entries.append(record) if record is not None else missing.append(k))
    if missing:
        raise ConfigError(f"{out_dir}: {len(missing)} of {count} frames are missing or damaged "
                          f"({_ranges(missing)}); render them (projrender render CONFIG resumes)")
    formats = cfg.output.animation if formats is None else formats
    animations = animate(out_dir, entries, formats, fps or cfg.output.fps, cfg.output.gif_width, cfg.name)
    merged = dict(first, frames=entries, complete=True, shard=None, animations=animations)
    io.write_json(out_dir / MANIFEST, merged)
    if cfg.output.explorer:
        from . import explorer  # reads the manifest just written

        explorer.write_explorer(out_dir)
    return Assembled(out_dir / MANIFEST, len(entries), animations)


def _ranges(ks: list[int]) -> str:
    out, start = [], None
    for i, k in enumerate(ks):
        if start is None:
            start = k
        if i == len(ks) - 1 or ks[i + 1] != k + 1:
            out.append(str(start) if start == k else f"{start}-{k}")
            start = None
    return ", ".join(out)


# ------------------------------------------------------------------ animation


def _frames_8bit(out_dir: Path, entries: list[dict]):
    for e in entries:
        pixels, _ = io.read_image(out_dir / e["files"]["frame"])
        if pixels.dtype == np.uint16:
            pixels = ((pixels.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
        yield pixels[..., :3]


def animate(out_dir: Path, entries: list[dict], formats, fps: float, gif_width: int | None,
            name: str) -> dict:
    """Encode the frames (in index order) as MP4 and/or GIF beside them, the
    encoders side by side on one read of the frames (io.encode_together).
    Returns {format: {"file", "width", "height", "bytes", "frames", "fps"}}."""
    paths = {fmt: out_dir / f"{name}.{fmt}" for fmt in formats}
    writers = {fmt: (lambda frames, p=paths[fmt]: io.write_mp4(p, frames, fps)) if fmt == "mp4"
               else (lambda frames, p=paths[fmt]: io.write_gif(p, frames, fps, gif_width)) for fmt in formats}
    sizes = io.encode_together(writers, _frames_8bit(out_dir, entries))
    return {fmt: {"file": paths[fmt].name, "width": sizes[fmt][0], "height": sizes[fmt][1],
                  "bytes": paths[fmt].stat().st_size, "frames": len(entries), "fps": fps} for fmt in formats}


def gif_text_px(cfg: Config, gif_width: int) -> float:
    """The panel text's size (px) in a GIF ``gif_width`` wide: the frames'
    text size scaled with the frame. A GIF is a preview: its text is not
    rendered again at its size."""
    _, cols = panel_layout.layout_grid(len(cfg.panels), cfg.layout)
    frame_width = cols * cfg.image.width
    return compose.text_size_px(cfg.image.height, cfg.overlay.labels.size) * min(1.0, gif_width / frame_width)


# ------------------------------------------------------------------ figures


def figure_configs(job: Job) -> list[tuple[Config, float, float]]:
    """(config, O, u) of each cell of the figure: the sweep at the parameter u
    where the primary camera's O comes closest to the asked value, with O set
    to it exactly."""
    fig = job.config.figure
    out = []
    for O in fig.O:
        u = sweep.parameter_for_O(job.config, O)
        cfg = sweep.config_at(job.raw, job.config, u, {sweep.PRIMARY_O: O}, job.source)
        out.append((cfg, O, u))
    return out


def figure_description(cfg: Config) -> str:
    """The figure sheet's size in pixels and at its dpi, for the summary."""
    plan = panel_layout.figure_plan(cfg)
    layout, dpi = plan.layout, cfg.figure.dpi
    small = (f" (the panels hold no more; {plan.readable_px} px read from the back of a hall: fewer frames, "
             f"or figure.text_size)" if plan.text_px < plan.readable_px and cfg.figure.text_size is None else "")
    if not plan.reachable:
        small += (f"; captions {layout.caption_px} px, below the readable {plan.readable_px} px: the strips "
                  f"outgrow the sheet (more columns, or another figure.aspect)")
    return (f"{layout.width}x{layout.height} px = {layout.width / dpi:.2f}x{layout.height / dpi:.2f} in at {dpi} dpi, "
            f"{layout.columns} columns, captions {layout.caption_px} px, panel text {plan.text_px} px{small}")


def render_figure(job: Job) -> Path:
    """Render just the figure's frames, at the size the sheet gives them, and
    lay them out with captions in one image (``figure.png``, with the dpi in
    its header), and as figure.svg / figure.pdf when ``figure.vector`` asks."""
    fig = job.config.figure
    plan = panel_layout.figure_plan(job.config)
    for key, px in (("caption_size", plan.layout.caption_px), ("text_size", plan.text_px)):
        if getattr(fig, key) is not None and px < plan.readable_px:  # the default's limits are in the summary
            log.warning(f"figure.{key}: {getattr(fig, key)} is {px} px, below the {plan.readable_px} px that read "
                        f"from the back of a lecture hall (1/{round(1 / panel_layout.MIN_TEXT_SHARE)} of the sheet's "
                        f"{plan.layout.height} px height); use a larger size")
    cells, captions, recorded = [], [], []
    n = len(job.frames)
    for cfg, O, u in figure_configs(job):
        cfg = figure_cell_config(cfg, plan)
        frame = pipeline.render_config(job, cfg, index=-1, record=bool(fig.vector))
        cells.append(frame.image)
        recorded.append(frame.vectors)
        captions.append(fig.caption.format(O=O, u=u, frame=int(round(u * (n - 1)))))
    caption_marks = raster.Recorder()  # the captions, drawn over the cells
    with raster.recording(caption_marks):
        colours = labels.theme_colours(job.config.theme)
        sheet = panel_layout.figure_sheet(cells, captions, plan.layout, colours)
    path = job.out_dir / FIGURE
    io.write_png(path, io.encode_srgb8(sheet), {"XResolution": float(fig.dpi), "YResolution": float(fig.dpi),
                                                "ResolutionUnit": "inch", FIGURE_KEY: _figure_digest(job)})
    if fig.vector:
        origins = [panel_layout.figure_cell_origin(i, plan.layout) for i in range(len(cells))]
        doc = vector.figure_document(recorded, origins, (plan.panel[1], plan.panel[0]), job.config.layout,
                                     caption_marks, sheet.shape[:2], _figure_digest(job), colours.figure_background)
        if "svg" in fig.vector:
            io.write_text(path.with_suffix(".svg"), vector.svg(doc))
        if "pdf" in fig.vector:
            io.write_bytes(path.with_suffix(".pdf"), vector.pdf(doc))
    return path


def figure_cell_config(cfg: Config, plan: panel_layout.FigurePlan) -> Config:
    """A figure frame's config at the plan's panel size and text size."""
    image = cfg.image.model_copy(update={"width": plan.panel[0], "height": plan.panel[1]})
    labels = cfg.overlay.labels.model_copy(update={"size": float(plan.text_px)})
    return cfg.model_copy(update={"image": image, "overlay": cfg.overlay.model_copy(update={"labels": labels})})
