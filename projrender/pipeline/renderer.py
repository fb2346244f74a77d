"""Rendering a frame: a pure function of (config, frame index).

The frame's cameras are built from its config, rays are traced through the
job's scene (built once per process), shaded, and every panel is drawn by
its kind (``panels``) and laid out. Nothing carries over between frames but
the scene. Writing the frame's files is ``write``; sweeps (resuming, shards,
workers) are ``batch``.
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..drawing import arrange, warm
from ..drawing.labels import PanelLayout
from ..drawing.marks import Recorder, recording
from ..drawing.pixelops import compose, nonfinite_pixels
from ..drawing.target import use_threads as use_kernel_threads
from ..drawing.text import text_size_px
from ..errors import NonFiniteColour
from ..maths import spaces
from ..maths.camera import Camera
from ..output.images import encode_parts, use_threads as use_writer_threads
from ..overlay.colours import theme_colours, value_range
from ..overlay.draw import label_strip, strip_fits, strip_height
from ..overlay.rays import RaySamples
from ..overlay.volume import far_depth
from ..panels import FrameContext, kind_of, matrix_panel
from ..views.view import Clock, View, render_view
from ..schema.config import Config
from ..schema.overlay import drawn_layers
from .jobs import Job, sample_rays
from .records import frame_cameras
from .sweepplan import label_plan

@dataclass
class Frame:
    """A rendered frame: its parts (the panels laid out, the label strip under
    them), the panels, what each camera saw. The composed ``image`` is made
    only when asked for: the writer lays the parts straight into the encoded
    frame (``encode_frame``)."""

    index: int
    parts: list  # [(x, y, (h, w, 3) float32 linear)]: the panels in order, then the label strip
    size: tuple  # the frame's (height, width)
    panels: dict[str, np.ndarray]  # name -> (H, W, 3) float32 linear (the parts' own arrays)
    views: dict[str, View]
    cameras: dict[str, Camera]  # every camera of the frame
    samples: RaySamples | None = None  # the primary camera's sampled rays, if any panel shows them
    vectors: list | None = None  # per panel, what was drawn (marks.Recorder), for output.vector
    layout: dict = field(default_factory=dict)  # panel name -> labels.PanelLayout: where its text went
    strip: tuple | None = None  # the label strip under the panels: (its Recorder or None, its height px)
    extensions: list = field(default_factory=list)  # the vanishing extensions drawn ({family, a, b} px)

    @cached_property
    def image(self) -> np.ndarray:
        """(height, width, 3) float32 linear: the parts laid out, black between them."""
        return compose(self.parts, self.size)

    @property
    def dropped_labels(self) -> dict[str, list[dict]]:
        """Per panel, the labels that found no place: {text, kind, reason}."""
        return {name: list(layout.dropped) for name, layout in self.layout.items() if layout.dropped}


def render_frame(job: Job, k: int, timings: dict | None = None, views: dict[str, View] | None = None) -> Frame:
    """Render frame k of the sweep (pure function of the config and k);
    ``views``: frame k already traced (render_config)."""
    k = int(k)
    previous = job.frames[k - 1] if k > 0 else None
    return render_config(job, job.frames[k], k, previous, timings, views=views)


def trace_views(job: Job, cfg: Config, timings: dict | None = None, aovs=None) -> dict[str, View]:
    """What every panel of ``cfg`` traces: the primary's View with ``aovs``
    (default the config's), each observer's with depth too (the overlays'
    depth test), and each panel kind's own (``PanelKind.trace``)."""
    geometry, tracer = job.scene()
    cameras = frame_cameras(cfg)
    aovs = set(cfg.output.aovs if aovs is None else aovs)
    object_index = np.array([o.index for o in geometry.objects], np.int32)
    options = dict(samples=cfg.image.samples, seed=cfg.image.seed, ambient=cfg.scene.ambient,
                   refine=cfg.trace.refine, object_index=object_index, timings=timings)
    palette = job.palette()
    seen = {"depth"} if cfg.overlay.vanishing.show or cfg.overlay.edges.show else set()  # what the primary sees
    views = {"primary": render_view(tracer, cameras["primary"], palette, aovs=aovs | seen, **options)}
    for name in cfg.panels:
        if name in cfg.cameras and name != "primary":
            views[name] = render_view(tracer, cameras[name], palette, aovs=aovs | {"depth"}, **options)
        elif name != "primary":
            own = kind_of(cfg, name).trace(job, cfg, cameras, options)
            if own is not None:
                views[name] = own
    return views


def render_config(job: Job, cfg: Config, index: int, previous: Config | None = None,
                  timings: dict | None = None, record: bool = False,
                  views: dict[str, View] | None = None, plan: bool = True, strip: bool = True,
                  corners: dict | None = None, given: dict | None = None) -> Frame:
    """Render one frame's config with the job's scene. ``previous`` (the
    config of the frame before, if any) decides which matrix entries are
    highlighted as changed. The panels' marks are recorded for vector output
    when the config asks for it or ``record``. ``views``: what trace_views
    gives for a config with the same scene, cameras and image (one that
    differs only in what is drawn over them), else traced here. The
    panels' corner labels go where the sweep's label plan puts them
    (``sweepplan``; not with ``plan`` False; ``corners``: another plan, a
    figure's), and what it takes out of them into a strip under the panels
    (not with ``strip`` False: a figure has strips of its own).

    The text is laid out on the frame with every layer drawn
    (``OverlayConfig.for_layout``): a config that draws fewer is first drawn
    that way and its layouts followed, unless ``given``
    (panel -> PanelLayout, of such a frame) brings them."""
    tracer = job.tracer()
    if corners is None:
        corners = label_plan(job, lambda c, k: render_config(job, c, k, plan=False)) if plan else {}
    if given is None and drawn_layers(cfg.overlay) != drawn_layers(cfg.overlay.for_layout()):
        if views is None:
            views = trace_views(job, cfg, timings)
        given = text_layouts(job, cfg, index, previous, timings, views, corners)
    overlay = cfg.overlay.in_px(cfg.image.dpi)  # the drawing takes every length in pixels
    if job.ray_range is not None and cfg.overlay.rays.range is None:  # the sweep's colour scale
        overlay = overlay.model_copy(update={"rays": overlay.rays.model_copy(update={"range": job.ray_range})})
    cfg = cfg.model_copy(update={"overlay": overlay})
    use_kernel_threads(tracer.threads)  # every stage keeps to the job's thread budget
    use_writer_threads(tracer.threads)
    cameras = frame_cameras(cfg)
    primary = cameras["primary"]
    background = spaces.srgb_to_linear(cfg.scene.background)
    if views is None:
        views = trace_views(job, cfg, timings)
    clock = Clock(timings)
    with clock("overlay"):
        sampled = any(kind_of(cfg, p).uses_samples for p in cfg.panels) and cfg.overlay.rays.show
        samples = sample_rays(job, cfg, primary) if sampled else None  # traced: before the wait below
        warm.ready()  # the drawing kernels, if a process of their own compiles them (``drawing.warm``)
        before = (previous.cameras["primary"].camera(cfg.image.width, cfg.image.height).clip_from_eye
                  if previous is not None else None)
        ctx = FrameContext(
            job=job, cfg=cfg, cameras=cameras, views=views,
            samples=samples,
            primary_image=views["primary"].over(background), background=background,
            size=text_size_px(cfg.image.height, cfg.overlay.labels.size, cfg.overlay.labels.min_text),
            bounds=job.bounds,
            far_depth=far_depth(primary, cfg.overlay.view_volume.far, job.bounds),
            matrix=(primary.clip_from_eye, before), matrix_panel=matrix_panel(cfg), plan=corners, given=given or {})
        pictures, vectors, layouts = {}, [], {}
        record = record or bool(cfg.output.vector)
        for name in cfg.panels:
            rec = Recorder() if record else None
            with recording(rec) if rec is not None else nullcontext():
                img, layouts[name] = kind_of(cfg, name).draw(ctx, name)
            if rec is not None:
                rec.finish(img)
                vectors.append(rec)
            pictures[name] = img
        origins, size = arrange.panel_origins(len(cfg.panels), cfg.layout, pictures[cfg.panels[0]].shape[:2])
        parts = [(x, y, pictures[p]) for (x, y), p in zip(origins, cfg.panels)]
        below = None
        if strip and any(p.strip for p in corners.values()):
            colours = theme_colours(cfg.theme)
            taken = {kind for p in corners.values() for kind in p.strip}
            fits = strip_fits(taken, size[1], ctx.size, colours, cfg.overlay.rays.color_by)
            contents = _strip_contents(ctx, corners)
            if fits:
                rec = Recorder() if record else None
                height = strip_height(fits, ctx.size, colours, size[1], cfg.overlay.rays.color_by)
                shown = [c if kind in fits else None for kind, c in zip(("matrix", "legend"), contents)]
                with recording(rec) if rec is not None else nullcontext():
                    picture, layouts["strip"] = label_strip(size[1], height, *shown, ctx.size, colours,
                                                            background)
                parts.append((0, size[0], picture))
                size = (size[0] + picture.shape[0], size[1])
                below = (rec, picture.shape[0])
            lost = [kind for kind, c in zip(("matrix", "legend"), contents) if c is not None and kind not in fits]
            if lost:  # a frame narrower than the label: no strip for it, and said so
                layout = layouts.setdefault("strip", PanelLayout())
                layout.dropped += [{"text": STRIP_TEXT[kind], "kind": kind,
                                    "reason": "no room: the frame is narrower than the label"} for kind in lost]
    return Frame(index, parts, size, pictures, views, cameras, ctx.samples, vectors if record else None, layouts,
                 below, ctx.extensions)


def text_layouts(job: Job, cfg: Config, index: int, previous: Config | None = None, timings: dict | None = None,
                 views: dict[str, View] | None = None, corners: dict | None = None) -> dict:
    """Panel -> PanelLayout: where the text of frame ``cfg`` goes, its
    backdrops and colours, as laid out on the frame drawn with every layer
    (``OverlayConfig.for_layout``); what ``render_config``'s ``given`` takes."""
    lesson = cfg.model_copy(update={"overlay": cfg.overlay.for_layout()})
    return render_config(job, lesson, index, previous, timings, views=views, strip=False, corners=corners).layout


#: What a dropped strip label is called in ``dropped_labels`` (as the panels call it).
STRIP_TEXT = {"matrix": "P(O) matrix", "legend": "colour legend"}


def _strip_contents(ctx: FrameContext, corners: dict) -> tuple:
    """(matrix or None, legend or None) the label strip shows: what the plan
    took out of the panels, when this frame's config draws it."""
    labels, rays = ctx.cfg.overlay.labels, ctx.cfg.overlay.rays
    taken = {kind for p in corners.values() for kind in p.strip}
    matrix = ctx.matrix if "matrix" in taken and labels.show and labels.matrix else None
    legend = None
    if "legend" in taken and rays.show and rays.legend and rays.color_by != "none" and ctx.samples is not None:
        lo, hi = rays.range or value_range(ctx.primary, ctx.bounds[0], ctx.bounds[1], rays.color_by)
        legend = (rays.colormap, lo, hi, rays.color_by)
    return matrix, legend


def encode_frame(frame: Frame, bit_depth: int = 8) -> np.ndarray:
    """The frame's picture in sRGB, (height, width, 3) uint8 (``bit_depth`` 8)
    or uint16 (16). At 8 bits each part is laid into the encoded frame by the
    pass that encodes it and checks it for NaN and inf (``encode_parts``): no
    composed float image, no separate check. Raises NonFiniteColour naming
    the frame and the first part (panel, or the label strip) that has any."""
    encoded, bad = encode_parts(frame.parts, frame.size, bit_depth)
    if bad:
        i = bad[0]
        what = f"panel {list(frame.panels)[i]}" if i < len(frame.panels) else "label strip"  # the parts' order
        raise NonFiniteColour(f"frame {frame.index}, {what}: {nonfinite_pixels(frame.parts[i][2])} non-finite "
                              f"pixels (NaN or inf) in the colour buffer")
    return encoded


def panel_pixels(frame: Frame, encoded: np.ndarray, name: str) -> np.ndarray:
    """Panel ``name``'s pixels in ``encode_frame``'s picture (a view): the
    panel encoded, bit for bit, since every pixel is encoded on its own."""
    x, y, part = frame.parts[list(frame.panels).index(name)]
    return encoded[y:y + part.shape[0], x:x + part.shape[1]]
