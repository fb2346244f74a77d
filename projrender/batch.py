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

import hashlib
import json
import logging
import os
import resource
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree

import numpy as np

from . import __version__, compose, io, pipeline, sweep
from .config import Config, ConfigError
from .pipeline import DIGEST_KEY, RECORD_KEY, Job

log = logging.getLogger("projrender")

MANIFEST = "manifest.json"
FIGURE = "figure.png"
#: Subfolders whose numbered files belong to frames (stale ones are removed).
FRAME_FOLDERS = ("frames", "aov", "rays", "panels", "vector")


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


def verify_frame(out_dir: Path, files: dict[str, str], digest: str) -> dict | None:
    """The record of a frame that is done (every file there, readable to the
    last pixel, made from the config with ``digest``), or None."""
    frame = Path(out_dir) / files["frame"]
    if not frame.is_file():
        return None
    head = io.read_attributes(frame)
    if head is None or head.get(DIGEST_KEY) != digest or RECORD_KEY not in head:
        return None
    record = json.loads(head[RECORD_KEY])
    if record.get("files") != files:
        return None
    for key, rel in files.items():
        path = Path(out_dir) / rel
        if not path.is_file():
            return None
        if path.suffix == ".json":
            try:
                if json.loads(path.read_text()).get("digest") != digest:
                    return None
            except (OSError, ValueError):
                return None
            continue
        if path.suffix == ".svg":
            try:
                if ElementTree.parse(path).getroot().get("data-projrender-digest") != digest:
                    return None
            except (OSError, ElementTree.ParseError):
                return None
            continue
        if key != "frame":
            h = io.read_attributes(path)
            if h is None or h.get(DIGEST_KEY) != digest:
                return None
        if not io.decodes(path):
            return None
    return record


def remove_stale_frames(job: Job) -> int:
    """Remove numbered frame files past the end of the sweep (left by a longer,
    older config): they can never belong to this one."""
    n = len(job.frames)
    removed = 0
    for folder in FRAME_FOLDERS:
        for path in (job.out_dir / folder).rglob("*") if (job.out_dir / folder).is_dir() else ():
            stem = path.stem.rsplit("_", 1)[-1]
            if path.is_file() and stem.isdigit() and int(stem) >= n and io.TMP_MARKER not in path.name:
                path.unlink()
                removed += 1
    return removed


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
    return record, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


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
    figure: Path | None = None
    peak_rss: int = 0  # bytes, the largest of any process that rendered


def render_sweep(job: Job, *, frames: list[int] | None = None, shard: tuple[int, int] | None = None,
                 workers: int | None = None, executor: str | None = None, scheduler: str | None = None,
                 threads: int | None = None, force: bool = False,
                 progress: Callable[[int, int], None] | None = None) -> Summary:
    """Render the selected frames that are not done yet, then write the
    manifest (or this shard's part) and, for a complete sweep, the animations
    and the figure. progress(done, total) is called as frames finish."""
    t0 = time.perf_counter()
    cfg = job.config
    workers = workers or cfg.workers
    executor = executor or ("dask" if scheduler or cfg.scheduler else cfg.executor)
    scheduler = scheduler or cfg.scheduler
    job.out_dir.mkdir(parents=True, exist_ok=True)
    io.remove_stale_temporaries(job.out_dir)
    manifest_path = job.out_dir / (MANIFEST if shard is None else f"manifest.shard-{shard[0]}-of-{shard[1]}.json")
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

    if executor == "dask":
        peak = _run_dask(job, todo, scheduler, workers, threads, finished)
    elif workers > 1 and len(todo) > 1:
        peak = _run_processes(job, todo, workers, threads, finished)
    else:
        peak = _run_here(job, todo, timings, finished)
    summary = Summary(total, len(todo), skipped, 0.0, job.out_dir, None, job.scene()[0].warnings, timings,
                      peak_rss=peak)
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
    io.write_json(manifest_path, manifest(job, entries, shard, summary.animations))
    summary.manifest = manifest_path
    summary.seconds = time.perf_counter() - t0
    return summary


def _animation_settings(job: Job) -> dict:
    out = job.config.output
    return {"digest": job.digest, "fps": out.fps, "gif_width": out.gif_width}


def _animations(job: Job, entries: list[dict], manifest_path: Path, changed: bool) -> dict:
    """The animations of a complete sweep, encoded again only if a frame was
    rendered, a file is missing, or the settings changed since the manifest."""
    out = job.config.output
    previous = {}
    if manifest_path.is_file():
        previous = json.loads(manifest_path.read_text()).get("animations", {})
    settings = _animation_settings(job)
    current = {fmt: a for fmt, a in previous.items()
               if fmt in out.animation and a.get("settings") == settings and (job.out_dir / a["file"]).is_file()}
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
    return head is not None and head.get(FIGURE_KEY) == _figure_digest(job) and io.decodes(job.out_dir / FIGURE)


def _drop_if_stale(path: Path, digest: str) -> None:
    """A manifest from another config must not outlive a restarted render."""
    if path.is_file():
        try:
            stale = json.loads(path.read_text()).get("config_digest") != digest
        except (OSError, ValueError):
            stale = True
        if stale:
            path.unlink()


def _all_done(job: Job, records: dict[int, dict]) -> list[dict]:
    out = []
    for k in range(len(job.frames)):
        record = records.get(k) or verify_frame(job.out_dir, pipeline.frame_files(job, k), job.digest)
        if record is not None:
            out.append(record)
    return out


def _run_here(job: Job, todo: list[int], timings: dict, finished) -> int:
    """In this process: frame k + 1 renders while frame k is written (the
    writers release the GIL)."""
    pending: Future | None = None
    with ThreadPoolExecutor(1) as writer:
        for k in todo:
            frame = pipeline.render_frame(job, k, timings)
            if pending is not None:
                finished(pending.result())
            pending = writer.submit(pipeline.write_frame, job, frame, timings)
        if pending is not None:
            finished(pending.result())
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


def _run_processes(job: Job, todo: list[int], workers: int, threads: int | None, finished) -> int:
    """A pool of ``workers`` processes (spawned: no threads or Embree state is
    forked); each builds the scene once and renders many frames."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    spec = JobSpec.of(job, _threads_per_worker(workers, threads))
    with ProcessPoolExecutor(max_workers=min(workers, len(todo)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        return _collect([pool.submit(render_task, spec, k) for k in todo], finished)


def _run_dask(job: Job, todo: list[int], scheduler: str | None, workers: int, threads: int | None,
              finished) -> int:
    """On a dask.distributed cluster through its concurrent.futures executor:
    the scheduler at ``scheduler``, or a LocalCluster of ``workers`` processes."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("executor dask needs dask.distributed: pip install 'projrender[dask]'") from None
    if not todo:
        return 0
    cluster = None
    if scheduler:
        client = Client(scheduler)
        spec = JobSpec.of(job, threads)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        spec = JobSpec.of(job, _threads_per_worker(workers, threads))
    try:
        pool = client.get_executor(pure=False)
        return _collect([pool.submit(render_task, spec, k) for k in todo], finished)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ------------------------------------------------------------------ manifest


def manifest(job: Job, entries: list[dict], shard: tuple[int, int] | None = None,
             animations: dict | None = None) -> dict:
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
        "frames": entries,
    }


@dataclass
class Assembled:
    manifest: Path
    frames: int
    animations: dict


def assemble(out_dir: Path, formats: list[str] | None = None, fps: float | None = None) -> Assembled:
    """Merge the manifest parts in ``out_dir`` (shards, or an earlier run) into
    manifest.json, checking every frame on disk, and build the animations."""
    out_dir = Path(out_dir)
    parts = sorted(out_dir.glob("manifest.shard-*.json"))
    if (out_dir / MANIFEST).is_file():
        parts.append(out_dir / MANIFEST)
    if not parts:
        raise ConfigError(f"{out_dir}: no manifest.json or manifest.shard-*.json to assemble")
    loaded = []
    for p in parts:
        try:
            loaded.append(json.loads(p.read_text()))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{p}: cannot read manifest ({exc})") from None
    digests = {m["config_digest"] for m in loaded}
    if len(digests) > 1:
        names = ", ".join(p.name for p in parts)
        raise ConfigError(f"{out_dir}: manifest parts come from different configs ({names}); "
                          f"render the shards again with one config")
    first = loaded[0]
    digest, count = first["config_digest"], first["frame_count"]
    cfg = Config.model_validate(first["config_data"])
    light = Job(cfg, [cfg] * count, out_dir)  # for file names only: no scene needed
    entries, missing = [], []
    for k in range(count):
        record = verify_frame(out_dir, pipeline.frame_files(light, k), digest)
        (entries.append(record) if record is not None else missing.append(k))
    if missing:
        raise ConfigError(f"{out_dir}: {len(missing)} of {count} frames are missing or damaged "
                          f"({_ranges(missing)}); render them (projrender render CONFIG resumes)")
    formats = cfg.output.animation if formats is None else formats
    animations = animate(out_dir, entries, formats, fps or cfg.output.fps, cfg.output.gif_width, cfg.name)
    merged = dict(first, frames=entries, complete=True, shard=None, animations=animations)
    io.write_json(out_dir / MANIFEST, merged)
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
    """Encode the frames (in index order) as MP4 and/or GIF beside them.
    Returns {format: {"file", "width", "height", "bytes", "frames"}}."""
    out = {}
    for fmt in formats:
        path = out_dir / f"{name}.{fmt}"
        if fmt == "mp4":
            w, h = io.write_mp4(path, _frames_8bit(out_dir, entries), fps)
        else:
            w, h = io.write_gif(path, _frames_8bit(out_dir, entries), fps, gif_width)
        out[fmt] = {"file": path.name, "width": w, "height": h, "bytes": path.stat().st_size,
                    "frames": len(entries), "fps": fps}
    return out


def gif_text_px(cfg: Config, gif_width: int) -> float:
    """The panel text's size (px) in a GIF ``gif_width`` wide: the frames'
    text size scaled with the frame. A GIF is a preview: its text is not
    rendered again at its size."""
    _, cols = compose.layout_grid(len(cfg.panels), cfg.layout)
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
    plan = compose.figure_plan(cfg)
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
    its header)."""
    fig = job.config.figure
    plan = compose.figure_plan(job.config)
    for key, px in (("caption_size", plan.layout.caption_px), ("text_size", plan.text_px)):
        if getattr(fig, key) is not None and px < plan.readable_px:  # the default's limits are in the summary
            log.warning(f"figure.{key}: {getattr(fig, key)} is {px} px, below the {plan.readable_px} px that read "
                        f"from the back of a lecture hall (1/{round(1 / compose.MIN_TEXT_SHARE)} of the sheet's "
                        f"{plan.layout.height} px height); use a larger size")
    cells, captions = [], []
    n = len(job.frames)
    for cfg, O, u in figure_configs(job):
        cfg = figure_cell_config(cfg, plan)
        frame = pipeline.render_config(job, cfg, index=-1)
        cells.append(frame.image)
        captions.append(fig.caption.format(O=O, u=u, frame=int(round(u * (n - 1)))))
    sheet = compose.figure_sheet(cells, captions, plan.layout)
    path = job.out_dir / FIGURE
    io.write_png(path, io.encode_srgb8(sheet), {"XResolution": float(fig.dpi), "YResolution": float(fig.dpi),
                                                "ResolutionUnit": "inch", FIGURE_KEY: _figure_digest(job)})
    return path


def figure_cell_config(cfg: Config, plan: compose.FigurePlan) -> Config:
    """A figure frame's config at the plan's panel size and text size."""
    image = cfg.image.model_copy(update={"width": plan.panel[0], "height": plan.panel[1]})
    labels = cfg.overlay.labels.model_copy(update={"size": float(plan.text_px)})
    return cfg.model_copy(update={"image": image, "overlay": cfg.overlay.model_copy(update={"labels": labels})})
