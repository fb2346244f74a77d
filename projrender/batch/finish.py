"""What is made once every frame of a sweep is done, in the order each needs
the one before: the animations (from the frames on disk), the figure sheet
(it renders, so only with the job's scene), the stale files of an earlier
config removed, the manifest (it lists the animations), and the explorer
(it reads the manifest). ``render`` and ``assemble`` both end here."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from ..pipeline.jobs import Job
from ..output import manifest
from ..output.jsonfile import write_json
from ..products.animation import animate, current_animations
from ..products.explorer import EXPLORER_DIR, explorer_digest, write_explorer
from ..products.figure import FIGURE, figure_current, render_figure
from ..schema.config import Config
from ..version import __version__
from .stale import remove_stale_outputs

log = logging.getLogger("projrender")


@dataclass
class Products:
    animations: dict
    figure: Path | None = None
    explorer: Path | None = None  # explorer/index.html


def job_manifest(job: Job, entries: list[dict], shard: tuple[int, int] | None = None,
                 animations: dict | None = None, stale_animations: set[str] = frozenset()) -> dict:
    """The manifest of ``job`` with the frames ``entries`` done (manifest.build)."""
    geometry = job.geometry()
    return manifest.build(
        version=__version__, name=job.config.name, source=job.source, digest=job.digest,
        config_data=job.config.model_dump(mode="json", by_alias=True), frame_count=len(job.frames),
        image=job.config.image.model_dump(), panels=job.config.panels,
        scene={"triangles": geometry.triangle_count,
               "objects": [{"name": o.name, "index": o.index, "triangles": int(len(o.faces)), "segments": o.segments}
                           for o in geometry.objects],
               "warnings": geometry.warnings},
        entries=entries, shard=shard, animations=animations, stale_animations=stale_animations)


def finish_render(job: Job, entries: list[dict], manifest_path: Path, rendered: bool, old_animations: set[str],
                  threads: int | None = None, recorded: dict[str, str] | None = None) -> Products:
    """The products of a complete sweep after a render: each made again only
    when a frame was ``rendered`` or it is missing or out of date.
    ``recorded``: the files earlier renders provably made (stale.recorded_files)."""
    cfg = job.config
    products = Products(current_animations(job, entries, manifest_path, changed=rendered) if cfg.output.animation
                        else {})
    if cfg.figure is not None:
        products.figure = job.out_dir / FIGURE
        if rendered or not figure_current(job):
            render_figure(job)
    remove_stale_outputs(job, old_animations, recorded or {})
    write_json(manifest_path, job_manifest(job, entries, None, products.animations))
    _explorer(job.out_dir, cfg, job.digest, products, rendered, threads, job)
    return products


def finish_assembled(out_dir: Path, cfg: Config, first: dict, entries: list[dict], formats: list[str] | None,
                     fps: float | None) -> Products:
    """The products of a complete sweep from its frames alone (``assemble``:
    no scene, so no figure): the animations in ``formats`` (default the
    config's) at ``fps`` (default the config's), and the manifest ``first``
    (a part's) merged with every frame."""
    output = cfg.output if fps is None else cfg.output.model_copy(update={"fps": fps})
    products = Products(animate(out_dir, entries, cfg.output.animation if formats is None else formats, output,
                                cfg.name))
    write_json(out_dir / manifest.MANIFEST,
               dict(first, frames=entries, complete=True, shard=None, animations=products.animations))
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
    if rendered or not products.explorer.is_file():
        write_explorer(out_dir, threads, scene_of=job)
