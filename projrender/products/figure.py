"""The figure sheet: frames at chosen values of O, rendered at the size they
take on the sheet, with a caption under each (``figure.png``, its dpi in
the header; ``figure.svg`` / ``figure.pdf`` with ``figure.vector``).
The sheet's arithmetic is ``drawing.arrange``'s."""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

from ..drawing import arrange
from ..drawing.marks import Recorder, recording
from ..pipeline.jobs import Job
from ..pipeline.renderer import render_config
from ..output.document import figure_document
from ..output.formats import VECTORS
from ..output.images import decodes, encode_srgb8, read_attributes, write_png
from ..output.staging import staged_files
from ..overlay.colours import theme_colours
from ..schema.config import Config
from ..schema.schedule import PRIMARY_O, config_at, parameter_for_O

log = logging.getLogger("projrender")

FIGURE = "figure.png"
FIGURE_KEY = "projrender:figure"


def figure_digest(job: Job) -> str:
    """What the figure depends on: the frames' config and the figure section."""
    text = job.digest + json.dumps(job.config.figure.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def figure_current(job: Job) -> bool:
    """Whether figure.png (and each figure.vector file) on disk is complete and
    carries the digest of this job's figure."""
    path = job.out_dir / FIGURE
    head = read_attributes(path) if path.is_file() else None
    digest = figure_digest(job)
    if head is None or head.get(FIGURE_KEY) != digest or not decodes(path):
        return False
    return all(VECTORS.get(fmt).digest(path.with_suffix(VECTORS.get(fmt).suffix)) == digest
               for fmt in job.config.figure.vector)


def figure_configs(job: Job) -> list[tuple[Config, float, float]]:
    """(config, O, u) of each cell of the figure: the sweep at the parameter u
    where the primary camera's O comes closest to the asked value, with O set
    to it exactly."""
    fig = job.config.figure
    out = []
    for O in fig.O:
        u = parameter_for_O(job.config, O)
        cfg = config_at(job.raw, job.config, u, {PRIMARY_O: O}, job.source)
        out.append((cfg, O, u))
    return out


def figure_description(cfg: Config) -> str:
    """The figure sheet's size in pixels and at its dpi, for the summary."""
    plan = arrange.figure_plan(cfg)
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
    plan = arrange.figure_plan(job.config)
    for key, px in (("caption_size", plan.layout.caption_px), ("text_size", plan.text_px)):
        if getattr(fig, key) is not None and px < plan.readable_px:  # the default's limits are in the summary
            log.warning(f"figure.{key}: {getattr(fig, key)} is {px} px, below the {plan.readable_px} px that read "
                        f"from the back of a lecture hall (1/{round(1 / arrange.MIN_TEXT_SHARE)} of the sheet's "
                        f"{plan.layout.height} px height); use a larger size")
    cells, captions, recorded = [], [], []
    n = len(job.frames)
    for cfg, O, u in figure_configs(job):
        cfg = figure_cell_config(cfg, plan)
        frame = render_config(job, cfg, index=-1, record=bool(fig.vector))
        cells.append(frame.image)
        recorded.append(frame.vectors)
        captions.append(fig.caption.format(O=O, u=u, frame=int(round(u * (n - 1)))))
    caption_marks = Recorder()  # the captions, drawn over the cells
    with recording(caption_marks):
        colours = theme_colours(job.config.theme)
        sheet = arrange.figure_sheet(cells, captions, plan.layout, colours)
    path = job.out_dir / FIGURE
    vectors = {fmt: path.with_suffix(VECTORS.get(fmt).suffix) for fmt in fig.vector}
    with staged_files([path, *vectors.values()]) as staged:  # the sheet's files replace the old ones together
        write_png(staged[path], encode_srgb8(sheet), {"XResolution": float(fig.dpi), "YResolution": float(fig.dpi),
                                                      "ResolutionUnit": "inch", FIGURE_KEY: figure_digest(job)})
        if fig.vector:
            origins = [arrange.figure_cell_origin(i, plan.layout) for i in range(len(cells))]
            doc = figure_document(recorded, origins, (plan.panel[1], plan.panel[0]), job.config.layout,
                                  caption_marks, sheet.shape[:2], figure_digest(job), colours.figure_background)
            for fmt, final in vectors.items():
                VECTORS.get(fmt).write(staged[final], doc)
    return path


def figure_cell_config(cfg: Config, plan: arrange.FigurePlan) -> Config:
    """A figure frame's config at the plan's panel size and text size."""
    image = cfg.image.model_copy(update={"width": plan.panel[0], "height": plan.panel[1]})
    text = cfg.overlay.labels.model_copy(update={"size": float(plan.text_px)})
    return cfg.model_copy(update={"image": image, "overlay": cfg.overlay.model_copy(update={"labels": text})})
