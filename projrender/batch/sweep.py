"""A sweep as a batch job: render the selected frames that are not done yet,
in this process, in worker processes or on a Dask cluster, then write the
manifest (or a shard's part) and, once every frame is done, ``finish``.

Nothing is lost when a job dies: every file is written atomically and a
frame is done when it reads back (``resume``). A rerun renders exactly the
frames that are not done, so a killed and restarted render ends with the
same files as one that was never interrupted; a changed config (another
digest) renders everything again and never lists old frames. The same
frames come out of one process, many processes, a job array (``shard``
K/N) or a Dask cluster: a frame is a pure function of the config and its
index, and each is written under its own name.
"""

from __future__ import annotations

import os
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .. import faults
from ..drawing import warm
from ..errors import ConfigError, Interrupted, WorkerDied
from ..options import env_threads
from ..pipeline.jobs import Job, frame_ranges
from ..pipeline.records import frame_files
from ..output import manifest
from ..output.atomic import remove_stale_temporaries
from ..output.folder import output_lock, prepare_output
from ..output.jsonfile import write_json
from ..schema.messages import with_source
from .cluster import run_dask
from .finish import finish_render, job_manifest
from .local import run_here
from .processes import run_processes
from .resume import all_done, verify_frame
from .selection import select
from .stale import recorded_files, remove_stale_frames


log = logging.getLogger("projrender")


@dataclass
class Summary:
    frames: int  # in the selection
    rendered: int
    skipped: int  # already done
    seconds: float  # the whole run: checking, frames, products
    out_dir: Path
    manifest: Path | None
    warnings: list[str]
    timings: dict = field(default_factory=dict)  # tracing stages (this process's frames)
    animations: dict = field(default_factory=dict)
    explorer: Path | None = None  # explorer/index.html, if output.explorer
    figure: Path | None = None
    peak_rss: int = 0  # bytes, the largest of any process that rendered
    threads: int = 0  # tracing threads per process (0: a remote cluster's workers chose)
    #: seconds of each step: "frames" (rendering them), and of a complete sweep's products
    #: "animations", "figure", "explorer" (those the config has; finish.Products.seconds)
    steps: dict[str, float] = field(default_factory=dict)
    #: every product file, True when this run wrote it (False: up to date, kept): the
    #: animations, figure.png and its vector files, explorer/index.html, the manifest
    products: dict[Path, bool] = field(default_factory=dict)

    @property
    def frames_per_second(self) -> float | None:
        """Frames rendered per second of rendering them (products not counted); None if none were."""
        seconds = self.steps.get("frames", 0.0)
        return self.rendered / seconds if self.rendered and seconds > 0 else None


#: Why a config file may not name the Dask scheduler to render on by itself.
SCHEDULER_FROM_CONFIG = ("scheduler: a config may not choose the cluster to render on: it would send the job to "
                         "the host it names and unpickle that host's replies; give the address on the command "
                         "line (--scheduler) or to render(scheduler=...), or allow the config's with "
                         "--allow-scheduler-from-config")


def warn_empty_panels(entries: list[dict], count: int) -> None:
    """One warning per panel that shows no geometry in some of the frames
    ``entries`` (their records' ``empty_panels``), naming the frames."""
    empty: dict[str, list[int]] = {}
    for e in entries:
        for name in e.get("empty_panels", ()):
            empty.setdefault(name, []).append(e["index"])
    for name, ks in empty.items():
        log.warning(f"panel {name} shows no geometry in {len(ks)} of {count} frames ({frame_ranges(sorted(ks))}): "
                    f"the scene is outside its view or beyond its far plane")


def render_sweep(job: Job, *, frames: list[int] | None = None, shard: tuple[int, int] | None = None,
                 workers: int | None = None, executor: str | None = None, scheduler: str | None = None,
                 threads: int | None = None, force: bool = False,
                 progress: Callable[[int, int], None] | None = None, wait: bool = False,
                 out_label: str = "output folder", allow_scheduler_from_config: bool = False) -> Summary:
    """Render the selected frames that are not done yet, then write the
    manifest (or this shard's part) and, for a complete sweep, the animations
    and the figure. progress(done, total) is called as frames finish.

    The output folder is checked (prepare_output, ``out_label`` naming it)
    and locked (output_lock; ``wait`` for another holder) first. When the
    sweep stops early the frames done stay, with a manifest listing them:
    Ctrl-C raises Interrupted, a dead worker WorkerDied (both with the count
    done), a failed write WriteError. The config's ``scheduler`` is used only
    with ``allow_scheduler_from_config`` (SCHEDULER_FROM_CONFIG)."""
    if job.config.scheduler is not None and scheduler is None and not allow_scheduler_from_config:
        raise ConfigError(with_source(job.source, SCHEDULER_FROM_CONFIG))
    if scheduler is None and job.config.scheduler is not None:
        scheduler = job.config.scheduler
    prepare_output(job.out_dir, out_label)
    with output_lock(job.out_dir, wait=wait, shared=shard is not None):
        return _sweep(job, frames, shard, workers, executor, scheduler, threads, force, progress)


def _sweep(job: Job, frames, shard, workers, executor, scheduler, threads, force, progress) -> Summary:
    t0 = time.perf_counter()
    cfg = job.config
    workers = workers or cfg.workers
    executor = executor or ("dask" if scheduler else cfg.executor)
    remove_stale_temporaries(job.out_dir)
    manifest_path = job.out_dir / manifest.part_name(shard)
    earlier = manifest.checked(manifest_path)  # None: missing, or not to be trusted
    old_animations = manifest.animation_files(earlier)
    recorded = recorded_files(job.out_dir, [earlier])  # what earlier renders provably made, before any is replaced
    manifest.drop_if_stale(manifest_path, job.digest)
    if shard is None:
        remove_stale_frames(job, recorded)
    selection = select(len(job.frames), frames, shard)
    records: dict[int, dict] = {}
    if not force:
        for k in selection:
            record = verify_frame(job.out_dir, frame_files(cfg, len(job.frames), k), job.digest)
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
        faults.hook("finished", done_count[0] - skipped)

    t_frames = time.perf_counter()
    try:
        if executor == "dask":  # a remote cluster's workers keep their own count unless told
            per_process = threads if scheduler else _threads_per_worker(workers, threads)
            peak = run_dask(job, todo, scheduler, workers, per_process, finished)
        elif workers > 1 and len(todo) > 1:
            per_process = _threads_per_worker(workers, threads)
            peak = run_processes(job, todo, workers, per_process, finished)
        else:
            if todo:
                warm.start()  # a cold kernel cache: the drawing kernels compile beside the tracing
            per_process = job.tracer().threads
            peak = run_here(job, todo, timings, finished)
        summary = Summary(total, len(todo), skipped, 0.0, job.out_dir, None, job.geometry().warnings, timings,
                          peak_rss=peak, threads=per_process or 0, steps={"frames": time.perf_counter() - t_frames})
        entries = all_done(job, records) if shard is None else [records[k] for k in sorted(records)]
        if todo:
            warn_empty_panels(entries, len(job.frames))
        if shard is None and len(entries) == len(job.frames):  # resumed frames outside the selection count too
            products = finish_render(job, entries, manifest_path, bool(todo), old_animations, threads, recorded)
            summary.animations, summary.figure, summary.explorer = (products.animations, products.figure,
                                                                    products.explorer)
            summary.steps.update(products.seconds)
            summary.products = products.files
        else:
            write_json(manifest_path, job_manifest(job, entries, shard, {}, old_animations))
            summary.products = {manifest_path: True}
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
    remove_stale_temporaries(job.out_dir)
    done = all_done(job, records)
    chosen = set(selection)
    try:
        write_json(manifest_path, job_manifest(job, [e for e in done if shard is None or e["index"] in chosen], shard,
                                               {}, old_animations))
    except OSError:
        pass  # a full disk: the frames on disk still count on the next run
    return sum(e["index"] in chosen for e in done)


def _threads_per_worker(workers: int, threads: int | None) -> int:
    """Tracing threads per worker process: asked for, PROJRENDER_THREADS, or the cores shared out."""
    return threads or env_threads() or max(1, (os.cpu_count() or 1) // workers)
