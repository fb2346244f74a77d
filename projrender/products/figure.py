"""The figure sheet: frames at chosen values of O (or chosen frames),
rendered at the size they take on the sheet, with each frame's matrix in a
strip under it, a caption under that and the sweep's colour legend under
the grid (``figure.png``, its dpi in the header; ``figure.svg`` /
``figure.pdf`` with ``figure.vector``, at the sheet's physical size). The
sheet's arithmetic is ``drawing.arrange``'s."""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..drawing import arrange, labelboxes
from ..drawing.labels import PanelLayout, Placed
from ..drawing.marks import Recorder, recording
from ..drawing.target import Target
from ..drawing.text import MIN_TEXT_PX
from ..maths.spaces import POINTS_PER_INCH
from ..pipeline.framed import placed_at
from ..pipeline.jobs import Job
from ..pipeline.renderer import render_config
from ..pipeline.sweepplan import frames_plan
from ..output.document import figure_document
from ..output.formats import VECTORS
from ..output.images import decodes, encode_srgb8, read_attributes, write_png
from ..output.staging import staged_files
from ..overlay.colours import colormap_rgba, linear, theme_colours
from ..schema.config import Config
from ..schema.figure import caption_fields
from ..schema.schedule import PRIMARY_O, config_at, frame_parameter, parameter_for_O

log = logging.getLogger("projrender")

FIGURE = "figure.png"
FIGURE_KEY = "projrender:figure"
#: figure.png's header key of the sheet's record (JSON, render_figure's).
FIGURE_RECORD_KEY = "projrender:figure_record"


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
    """(config, O, u) of each cell of the figure: for ``figure.O``, the sweep
    at the parameter u where the primary camera's O comes closest to the
    asked value, with O set to it exactly; for ``figure.frames``, each frame
    as the sweep renders it."""
    fig = job.config.figure
    if fig.frames is not None:
        n = len(job.frames)
        return [(job.frames[k], job.frames[k].cameras["primary"].O, frame_parameter(k, n)) for k in fig.frames]
    out = []
    for O in fig.O:
        u = parameter_for_O(job.config, O)
        cfg = placed_at(config_at(job.raw, job.config, u, {PRIMARY_O: O}, job.source), job.framing, u)
        out.append((cfg, O, u))
    return out


def figure_description(cfg: Config) -> str:
    """The figure sheet's size in pixels, at its dpi and in inches, for the summary."""
    plan = arrange.figure_plan(cfg)
    layout, dpi = plan.layout, cfg.figure.dpi
    pt = POINTS_PER_INCH / dpi
    small = "".join(f"; {what} {px} px ({px * pt:.1f} pt), below min_text" for what, px in plan.small_text())
    if not plan.reachable:
        small += (f"; captions {layout.caption_px} px, below the readable {plan.readable_px} px: the strips "
                  f"outgrow the sheet (more columns, or another figure.aspect)")
    return (f"{layout.width}x{layout.height} px = {layout.width / dpi:.2f}x{layout.height / dpi:.2f} in at {dpi} dpi, "
            f"{layout.columns} columns, captions {layout.caption_px} px ({layout.caption_px * pt:.1f} pt), panel "
            f"text {plan.text_px} px ({plan.text_px * pt:.1f} pt){small}")


@dataclass
class Figure:
    """What render_figure made: figure.png's path and the sheet's record (for
    the manifest): each cell's O, sweep parameter, frame and dropped labels,
    and the texts drawn below ``min_text``."""

    path: Path
    record: dict


def render_figure(job: Job) -> Figure:
    """Render just the figure's frames, at the size the sheet gives them, and
    lay them out with captions in one image (``figure.png``, with the dpi in
    its header), and as figure.svg / figure.pdf when ``figure.vector`` asks.
    Each frame's matrix goes in the label strip under it and the sweep's
    colour legend under the grid, never over a panel; a text the sheet
    cannot hold at ``min_text`` is drawn smaller with a warning."""
    fig = job.config.figure
    plan = arrange.figure_plan(job.config)
    pt = POINTS_PER_INCH / fig.dpi
    small = [{"what": what, "px": px, "pt": round(px * pt, 2)} for what, px in plan.small_text()]
    for what in plan.dropped:
        log.warning(f"figure: no room for the {what} under the frames ({plan.layout.width}x{plan.layout.height} px "
                    f"sheet): left out; a larger figure.width, or fewer frames")
    for s in small:
        log.warning(f"figure: {s['what']} drawn at {s['px']} px ({s['pt']:.1f} pt), below the readable "
                    f"{plan.least_px} px ({plan.least_px * pt:.1f} pt: min_text, and never under {MIN_TEXT_PX} px): "
                    f"the sheet holds no more; use fewer frames per row, a larger figure.width, or lower "
                    f"overlay.labels.min_text")
    cells, captions, recorded, matrices, records = [], [], [], [], []
    n = len(job.frames)
    chosen = figure_configs(job)
    cell_configs = [figure_cell_config(cfg, plan) for cfg, _, _ in chosen]
    # the cells' own label plan, at their size and text: every cell keeps the same corners and sides
    corners = frames_plan(job, cell_configs, lambda c, k: render_config(job, c, -1, plan=False, strip=False))
    for cfg, (_, O, u) in zip(cell_configs, chosen):
        frame = render_config(job, cfg, index=-1, record=bool(fig.vector), strip=False, corners=corners)
        cells.append(frame.image)
        recorded.append(frame.vectors)
        matrices.append(frame.cameras["primary"].clip_from_eye)
        k = int(round(u * (n - 1)))
        captions.append(fig.caption.format(O=O, u=u, frame=k))
        records.append({"O": float(O), "u": float(u), "frame": k, "dropped_labels": frame.dropped_labels})
    caption_marks = Recorder()  # the captions, matrices and legend, drawn over the sheet
    colours = theme_colours(job.config.theme)
    dropped = list(plan.dropped)
    strips = _strip_drawer(job, plan, matrices, colours, records, small, dropped)
    with recording(caption_marks):
        sheet = arrange.figure_sheet(cells, captions, plan.layout, colours, strips)
    _warn_dropped(records, dropped[len(plan.dropped):], plan)
    path = job.out_dir / FIGURE
    vectors = {fmt: path.with_suffix(VECTORS.get(fmt).suffix) for fmt in fig.vector}
    record = {"file": FIGURE, "width": plan.layout.width, "height": plan.layout.height, "dpi": fig.dpi,
              "cells": records, "small_text": small, "dropped": dropped}
    with staged_files([path, *vectors.values()]) as staged:  # the sheet's files replace the old ones together
        write_png(staged[path], encode_srgb8(sheet), {"XResolution": float(fig.dpi), "YResolution": float(fig.dpi),
                                                      "ResolutionUnit": "inch", FIGURE_KEY: figure_digest(job),
                                                      FIGURE_RECORD_KEY: json.dumps(record)})
        if fig.vector:
            origins = [arrange.figure_cell_origin(i, plan.layout) for i in range(len(cells))]
            doc = figure_document(recorded, origins, (plan.panel[1], plan.panel[0]), job.config.layout,
                                  caption_marks, sheet.shape[:2], figure_digest(job), colours.figure_background,
                                  fig.dpi)
            for fmt, final in vectors.items():
                VECTORS.get(fmt).write(staged[final], doc)
    return Figure(path, record)


def figure_record(job: Job) -> dict | None:
    """The record of the current figure.png (what render_figure returned when
    it made it, kept in its header), or None when there is none."""
    head = read_attributes(job.out_dir / FIGURE) if (job.out_dir / FIGURE).is_file() else None
    try:
        return json.loads(head[FIGURE_RECORD_KEY]) if head and head.get(FIGURE_KEY) == figure_digest(job) else None
    except (KeyError, ValueError):
        return None


def _strip_drawer(job: Job, plan: arrange.FigurePlan, matrices: list, colours, records: list, small: list,
                  dropped: list):
    """What figure_sheet calls to draw cell i's matrix in its label strip
    (i None: the sheet's legend in its strip), noting what found no room (in
    the cell's ``records``, the legend in ``dropped``) and in ``small`` what
    was drawn below min_text."""
    rays = job.config.overlay.rays
    pt = POINTS_PER_INCH / job.config.figure.dpi

    def draw(i, sheet, box):
        target = Target.blank(sheet, np.eye(4), np.eye(4))
        x0, y0, x1, y1 = box
        size = plan.strip_px
        if i is None:
            lo, hi = rays.range or job.ray_range or (0.0, 1.0)
            ramp = colormap_rgba(rays.colormap, np.linspace(lo, hi, 64), lo, hi,
                                 linear(job.config.scene.background))  # the colours the rays have in the panels
            label = labelboxes.legend_bar(target, ramp, lo, hi, rays.color_by, size, colours,
                                          length=max(8, int(LEGEND_BAR_EMS * size)))
            at = (x0 + (x1 - x0 - label.width) // 2, y0 + (y1 - y0 - label.height) // 2)
        else:
            label = labelboxes.matrix_box(matrices[i], None, size, colours, compact=True)
            while label.width > x1 - x0 and size > MIN_TEXT_PX:  # wider entries than the strip was sized for
                size -= 1
                label = labelboxes.matrix_box(matrices[i], None, size, colours, compact=True)
            if size < plan.strip_px and size < plan.least_px:
                small.append({"what": f"matrix of cell {i}", "px": size, "pt": round(size * pt, 2)})
            at = (x0 + (x1 - x0 - label.width) // 2, y0 + (y1 - y0 - label.height) // 2)
        if label.width > x1 - x0 or label.height > y1 - y0:
            if i is None:
                dropped.append("legend")
            else:
                records[i]["dropped_labels"].setdefault("sheet", []).append(
                    {"text": label.text, "kind": label.kind, "reason": "no room in the figure's label strip"})
            return
        label.floor = 0.0  # on the sheet's own background: a backdrop only where the contrast needs one
        placed = Placed(label, (at[0], at[1], at[0] + label.width, at[1] + label.height))
        labelboxes.draw_labels(target, PanelLayout(placed=[placed]), colours)

    return draw


def _warn_dropped(records: list, dropped: list, plan: arrange.FigurePlan) -> None:
    """One warning line per kind of label the sheet's strips had no room for."""
    cells = [i for i, r in enumerate(records) if r["dropped_labels"].get("sheet")]
    if cells:
        log.warning(f"figure: no room for the matrix of cell{'s' if len(cells) > 1 else ''} "
                    f"{', '.join(map(str, cells))} in the label strip ({plan.strip_px} px text, "
                    f"{plan.layout.width}x{plan.layout.height} px sheet): left out; a larger figure.width, or "
                    f"fewer frames per row")
    for what in dropped:
        log.warning(f"figure: no room for the {what} under the frames ({plan.layout.width}x{plan.layout.height} "
                    f"px sheet): left out; a larger figure.width, or fewer frames")


#: The sheet's colour bar is this many text sizes long.
LEGEND_BAR_EMS = 12


def figure_cell_config(cfg: Config, plan: arrange.FigurePlan) -> Config:
    """A figure frame's config at the plan's panel size and text size, at
    the sheet's dpi: every overlay length keeps the physical size it has in
    the frames (a 1.5 px line of a 96-dpi frame, 1.125 pt, is 4.7 px at
    300 dpi), so the sheet shows what the frames show at its own size. The
    matrix and the legend are in the sheet's strips (plan.strip_px), and O
    in the caption when it shows O, so no panel repeats them."""
    fig = cfg.figure
    dpi = fig.dpi
    image = cfg.image.model_copy(update={"width": plan.panel[0], "height": plan.panel[1], "dpi": dpi})
    overlay = cfg.overlay.in_px(dpi, cfg.image.dpi)
    labels = {"size": float(plan.text_px)}
    if plan.strip_px or "matrix" in plan.dropped:  # in the strip, or left out: never over a panel
        labels["matrix"] = False
    if any(name == "O" for name, *_ in caption_fields(fig.caption)):
        labels["O"] = False
    legend_off = plan.layout.legend is not None or "legend" in plan.dropped
    rays = overlay.rays.model_copy(update={"legend": False}) if legend_off else overlay.rays
    overlay = overlay.model_copy(update={"labels": overlay.labels.model_copy(update=labels), "rays": rays})
    return cfg.model_copy(update={"image": image, "overlay": overlay})
