"""The sweep's label plan: where each panel's corner labels (the title, the
live matrix, the legend) go, chosen once for the whole sweep so that they
keep still in an animation, where they hide the least of the lesson.

A few frames of the sweep, evenly spread (first and last included), are
rendered small without their text; a panel's lesson in each is what is not
its background (geometry and overlay ink). ``drawing.labelplan`` then picks
the corners, and for an observer the side of the virtual eye its label keeps
(from the boxes ``overlay.eye`` gives at full size in the sampled frames). The plan depends on the config and the scene alone, so every
process, shard and worker computes the same one; a job that shares another's
scene (the explorer's layers) uses that job's plan, so its labels do not
move when an overlay is switched off.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Callable

import numpy as np

from ..drawing import labelboxes
from ..drawing.labelplan import PanelPlan, corner_box, plan_panel, plan_side
from ..drawing.target import Target
from ..drawing.text import text_size_px
from ..maths import spaces
from ..overlay import colours as col
from ..overlay import eye as eyes
from ..overlay import volume
from ..overlay.draw import corner_margin, eye_label_size, eyes_key, title_block
from ..panels import kind_of, matrix_panel
from ..panels.camera import OBSERVER
from ..schema.config import Config
from .jobs import Job
from .records import frame_cameras

#: Frames the plan looks at (evenly spread over the sweep), the scale they
#: are rendered at (a quarter of each side: a sixteenth of the tracing), and
#: the smallest side of a sample panel.
PLAN_FRAMES = 8
PLAN_SCALE = 0.25
PLAN_MIN_PX = 48
#: A pixel is lesson (geometry or ink) when it differs from the panel's
#: background by more than this (linear).
LESSON_DELTA = 1e-3


def label_plan(job: Job, render: Callable[[Config, int], object]) -> dict[str, PanelPlan]:
    """The sweep's plan ({panel: PanelPlan}) of ``job`` (or of the job it shares
    its scene with), computed on first use: ``render(cfg, k)`` renders frame
    k's config (a Frame), without a plan. A config that pins it
    (``pinned.labels``) has that plan (a panel it leaves out: none)."""
    given = job.config.pinned.labels
    if given is not None:
        return pinned_plan(given)
    owner = job._plan_of or job
    if owner._label_plan is None:
        owner._label_plan = {}  # the sample frames render without one
        owner._label_plan = _plan(owner, owner.frames, render)
    return owner._label_plan


def pinned_plan(given: dict) -> dict[str, PanelPlan]:
    """{panel: PanelPlan} of ``pinned.labels`` (schema.pinned.PinnedPanel each)."""
    return {name: PanelPlan(dict(p.corners), {}, tuple(p.strip), p.eye_side) for name, p in given.items()}


def plan_record(plan: dict[str, PanelPlan]) -> dict:
    """What ``pinned.labels`` takes for ``plan`` (the inverse of pinned_plan)."""
    return {name: {"corners": dict(p.corners), "strip": list(p.strip), "eye_side": p.eye_side}
            for name, p in plan.items()}


def frames_plan(job: Job, frames: list[Config], render: Callable[[Config, int], object]) -> dict[str, PanelPlan]:
    """The plan of a set of frames of ``job`` that is not its sweep (a figure
    sheet's cells, at their size and text): ``render(cfg, k)`` renders the
    k-th without a plan. Every cell keeps the same corners and sides."""
    return _plan(job, frames, render)


def _planned_panels(cfg: Config) -> list[str]:
    return [p for p in cfg.panels if kind_of(cfg, p).corner_labels] if cfg.overlay.labels.show else []


def scaled_config(cfg: Config, scale: float) -> Config:
    """``cfg`` at ``scale`` of each side, its lengths scaled alike (its dpi too)."""
    dpi = cfg.image.dpi * scale
    image = cfg.image.model_copy(update={"width": max(1, round(cfg.image.width * scale)),
                                         "height": max(1, round(cfg.image.height * scale)), "dpi": dpi})
    return cfg.model_copy(update={"image": image, "overlay": cfg.overlay.in_px(dpi, cfg.image.dpi)})


def sample_config(cfg: Config) -> Config:
    """Frame ``cfg`` small (PLAN_SCALE, its lengths scaled alike) and without text."""
    small = scaled_config(cfg, min(max(PLAN_SCALE, PLAN_MIN_PX / min(cfg.image.width, cfg.image.height)), 1.0))
    overlay = small.overlay
    overlay = overlay.model_copy(update={"labels": overlay.labels.model_copy(update={"show": False}),
                                         "rays": overlay.rays.model_copy(update={"legend": False})})
    return small.model_copy(update={"overlay": overlay})


def _plan(job: Job, frames: list[Config], render) -> dict[str, PanelPlan]:
    # what the text is laid out for: every layer drawn (a frame with one off keeps the same corners)
    frames = [cfg.model_copy(update={"overlay": cfg.overlay.for_layout()}) for cfg in frames]
    names = _planned_panels(frames[0])
    if not names:
        return {}
    n = len(frames)
    picks = sorted({int(k) for k in np.round(np.linspace(0, n - 1, min(PLAN_FRAMES, n)))})
    masks: dict[str, list[np.ndarray]] = {name: [] for name in names}
    for k in picks:
        cfg = frames[k]
        frame = render(sample_config(cfg), k)
        background = spaces.srgb_to_linear(cfg.scene.background)
        for name in names:
            masks[name].append(np.abs(frame.panels[name] - background).max(axis=-1) > LESSON_DELTA)
    cfg = frames[0]
    panel = (cfg.image.width, cfg.image.height)
    plan = {name: plan_panel(masks[name], panel, _label_sizes(job, cfg, name), corner_margin(_text_px(cfg)))
            for name in names}
    for name in names:
        if kind_of(cfg, name) is OBSERVER and cfg.overlay.virtual_eye.show:
            sizes = _label_sizes(job, cfg, name)
            blocked = [corner_box(c, sizes[k], panel, corner_margin(_text_px(cfg)))
                       for k, c in plan[name].corners.items()]
            boxes = [_eye_boxes(frames[k], name) for k in picks]
            plan[name].eye_side, _ = plan_side(masks[name], panel, boxes, blocked)
    return plan


def _eye_boxes(cfg: Config, name: str) -> list:
    """The virtual eye's label box on each side (eye.SIDES) in panel
    ``name`` of frame ``cfg``, at full size: where the frame will put it."""
    cameras = frame_cameras(cfg)
    primary, observer = cameras["primary"], cameras[name]
    canvas = np.empty((cfg.image.height, cfg.image.width, 3), np.float32)
    target = Target.blank(canvas, observer.clip_from_eye, observer.eye_from_world)
    size = _text_px(cfg)
    cop, _ = volume.virtual_eye(primary)
    place = eyes.eye_place(target, primary, cop, cfg.overlay.in_px(cfg.image.dpi).virtual_eye.radius, size)
    label = eye_label_size(place.text, size, col.theme_colours(cfg.theme))
    return [eyes.side_box(place, label, s) for s in range(eyes.SIDES)]


def _text_px(cfg: Config) -> int:
    labels = cfg.overlay.in_px(cfg.image.dpi).labels
    return text_size_px(cfg.image.height, labels.size, labels.min_text)


def _label_sizes(job: Job, cfg: Config, name: str) -> dict[str, tuple[int, int]]:
    """{kind: (width, height)} of the corner labels panel ``name`` shows, at full size."""
    size = _text_px(cfg)
    labels, rays = cfg.overlay.labels, cfg.overlay.rays
    colours = col.theme_colours(cfg.theme)
    sizes = {}
    if labels.titles:
        title = getattr(cfg.cameras.get(name), "title", None)
        block = title_block(name, cfg.cameras["primary"].O, labels, size, colours, title)
        sizes["title"] = (block.width, block.height)
    if labels.matrix and matrix_panel(cfg) == name:
        sizes["matrix"] = labelboxes.matrix_box_size(size, compact=False)
    if cfg.overlay.virtual_eye.camera and kind_of(cfg, name) is OBSERVER and labels.show:
        key = eyes_key(cfg.overlay.virtual_eye, size, colours)
        sizes["key"] = (key.width, key.height)
    scale = rays.range or job.ray_range
    if rays.show and rays.legend and scale is not None and kind_of(cfg, name).uses_samples and name != "primary":
        ramp = col.colormap_rgba(rays.colormap, np.linspace(scale[0], scale[1], 64), *scale)
        box = labelboxes.legend_box(SimpleNamespace(height=cfg.image.height), ramp, scale[0], scale[1],
                                    rays.color_by, size, colours)
        if box is not None:
            sizes["legend"] = (box.width, box.height)
    return sizes
