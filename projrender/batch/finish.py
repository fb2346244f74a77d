"""What is made once every frame of a sweep is done, in the order each needs
the one before: the animations (from the frames on disk), the figure sheet
(it renders, so only with the job's scene), the stale files of an earlier
config removed, the manifest (it lists the animations), and the explorer
(it reads the manifest). ``render`` and ``assemble`` both end here; each
step is timed and every file it makes is listed (``Products``), for the
summary."""

from __future__ import annotations

import logging
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from ..pipeline.jobs import Job
from ..output import manifest
from ..output.formats import VECTORS
from ..output.jsonfile import write_json
from ..products.animation import animate, current_animations, file_name
from ..products.explorer import EXPLORER_DIR, explorer_digest, write_explorer
from ..products.figure import FIGURE, figure_current, figure_record, render_figure
from ..schema.config import Config
from ..version import __version__
from .stale import remove_stale_outputs

log = logging.getLogger("projrender")


@dataclass
class Products:
    """What finishing a complete sweep made: the animations (as the manifest
    lists them), the figure sheet and the explorer's page; ``files``: every
    product file, in the order made, True when this run wrote it (False: it
    was up to date and kept), the manifest included; ``seconds``: how long
    each step took (checking and making): "animations", "figure", "explorer"
    (only the steps the config has)."""

    animations: dict
    figure: Path | None = None
    explorer: Path | None = None  # explorer/index.html
    files: dict[Path, bool] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @contextmanager
    def step(self, name: str):
        """Time the block as step ``name``."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0

    def animation_files(self, out_dir: Path, before: dict[str, tuple | None]) -> None:
        """List the animation files, written when their file changed since ``before`` (``_stamps``)."""
        for a in self.animations.values():
            path = out_dir / a["file"]
            self.files[path] = _stamp(path) != before.get(a["file"])


def _stamp(path: Path) -> tuple | None:
    """What changes when a file is replaced (files are written whole and renamed into place)."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_ino, st.st_mtime_ns, st.st_size


def _stamps(out_dir: Path, files: list[str]) -> dict[str, tuple | None]:
    return {f: _stamp(out_dir / f) for f in files}


def figure_files(path: Path, cfg: Config) -> list[Path]:
    """figure.png and its figure.vector files (figure.svg, figure.pdf)."""
    return [path, *(path.with_suffix(VECTORS.get(fmt).suffix) for fmt in cfg.figure.vector)]


def job_manifest(job: Job, entries: list[dict], shard: tuple[int, int] | None = None,
                 animations: dict | None = None, stale_animations: set[str] = frozenset(),
                 figure: dict | None = None) -> dict:
    """The manifest of ``job`` with the frames ``entries`` done (manifest.build);
    ``figure``: the figure sheet's record (``products.figure.figure_record``)."""
    geometry = job.geometry()
    return manifest.build(
        version=__version__, name=job.config.name, source=job.source, digest=job.digest,
        config_data=job.config.model_dump(mode="json", by_alias=True), frame_count=len(job.frames),
        image=job.config.image.model_dump(), panels=job.config.panels,
        scene={"triangles": geometry.triangle_count,
               "objects": [{"name": o.name, "index": o.index, "triangles": int(len(o.faces)), "segments": o.segments}
                           for o in geometry.objects],
               "warnings": geometry.warnings},
        entries=entries, shard=shard, animations=animations, stale_animations=stale_animations, figure=figure)


def finish_render(job: Job, entries: list[dict], manifest_path: Path, rendered: bool, old_animations: set[str],
                  threads: int | None = None, recorded: dict[str, str] | None = None) -> Products:
    """The products of a complete sweep after a render: each made again only
    when a frame was ``rendered`` or it is missing or out of date.
    ``recorded``: the files earlier renders provably made (stale.recorded_files)."""
    cfg = job.config
    products = Products({})
    if cfg.output.animation:
        before = _stamps(job.out_dir, [file_name(cfg.name, fmt) for fmt in cfg.output.animation])
        with products.step("animations"):
            products.animations = current_animations(job, entries, manifest_path, changed=rendered)
        products.animation_files(job.out_dir, before)
    if cfg.figure is not None:
        products.figure = job.out_dir / FIGURE
        with products.step("figure"):
            made = rendered or not figure_current(job)
            if made:
                render_figure(job)
        products.files.update(dict.fromkeys(figure_files(products.figure, cfg), made))
    remove_stale_outputs(job, old_animations, recorded or {})
    sheet = figure_record(job) if cfg.figure is not None else None
    write_json(manifest_path, job_manifest(job, entries, None, products.animations, figure=sheet))
    products.files[manifest_path] = True
    _explorer(job.out_dir, cfg, job.digest, products, rendered, threads, job)
    return products


def finish_assembled(out_dir: Path, cfg: Config, first: dict, entries: list[dict], formats: list[str] | None,
                     fps: float | None) -> Products:
    """The products of a complete sweep from its frames alone (``assemble``:
    no scene, so no figure): the animations in ``formats`` (default the
    config's) at ``fps`` (default the config's), and the manifest ``first``
    (a part's) merged with every frame."""
    output = cfg.output if fps is None else cfg.output.model_copy(update={"fps": fps})
    products = Products({})
    formats = cfg.output.animation if formats is None else formats
    if formats:
        with products.step("animations"):
            products.animations = animate(out_dir, entries, formats, output, cfg.name)
        products.files.update(dict.fromkeys((out_dir / a["file"] for a in products.animations.values()), True))
    write_json(out_dir / manifest.MANIFEST,
               dict(first, frames=entries, complete=True, shard=None, animations=products.animations))
    products.files[out_dir / manifest.MANIFEST] = True
    _explorer(out_dir, cfg, first["config_digest"], products, True)
    return products


def _explorer(out_dir: Path, cfg: Config, digest: str, products: Products, rendered: bool,
              threads: int | None = None, job: Job | None = None) -> None:
    """The explorer of the manifest just written, when the config asks for it
    (built again after a render, or when it is missing); without it, an
    explorer of another render (``digest`` differs) is reported."""
    if not cfg.output.explorer:
        shown = explorer_digest(out_dir)
        if shown is not None and shown != digest:
            log.warning(f"{EXPLORER_DIR}/ shows an earlier render, not this one; run projrender explore "
                        f"{out_dir} to update it, or remove it")
        return
    products.explorer = out_dir / EXPLORER_DIR / "index.html"
    with products.step("explorer"):
        made = rendered or not products.explorer.is_file()
        if made:
            write_explorer(out_dir, threads, scene_of=job)
    products.files[products.explorer] = made
