"""The ndc panel: the scene as P(O) maps it, seen in display space, with the
primary camera's overlays mapped the same way."""

from __future__ import annotations

import numpy as np

from ..drawing import raster
from ..drawing.labels import PanelLayout
from ..maths import clipspace
from ..maths.camera import Camera
from ..overlay import draw, edgelines, vanishing
from ..overlay.colours import theme_colours
from ..views.view import render_view
from ..schema.config import Config
from ..tracing import make_tracer
from .base import FrameContext, PanelKind, register

#: The ndc viewer's depth range: display space is a few units across.
NDC_VIEWER_NEAR, NDC_VIEWER_FAR = 0.01, 1000.0


def ndc_viewer(cfg: Config) -> Camera:
    """The camera that looks at the ndc panel's display space."""
    o = cfg.ndc_panel
    return Camera.look_at(o.eye, o.target, o.up, width=cfg.image.width, height=cfg.image.height, fov_y=o.fov_y,
                          near=NDC_VIEWER_NEAR, far=NDC_VIEWER_FAR)


class NdcPanel(PanelKind):
    name = "ndc"
    config_key = "ndc_panel"
    matrix_priority = 1  # when no observer shows it
    corner_labels = True

    def trace(self, job, cfg: Config, cameras: dict[str, Camera], options: dict):
        """The scene warped by P(O) (``clipspace.warp_meshes``) into display space,
        traced by the ndc viewer (a fresh scene of the job's backend per
        frame: P(O) changes), with depth for the overlays' depth test."""
        geometry, world = job.scene()
        warped = clipspace.warp_meshes([(o.vertices, o.faces) for o in geometry.objects],
                                 cameras["primary"].clip_from_world, cfg.ndc_panel.divide)
        keep = [i for i, (_, f) in enumerate(warped) if len(f)]
        tracer = make_tracer(cfg.trace.backend, [warped[i] for i in keep], threads=world.threads)
        try:
            return render_view(tracer, ndc_viewer(cfg), job.palette()[keep], aovs={"depth"},
                               **{**options, "refine": False, "object_index": None})
        finally:
            tracer.close()

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, PanelLayout]:
        """The warped scene (``trace``'s view) with the primary camera's overlays mapped the same way."""
        cfg, view = ctx.cfg, ctx.views[name]
        img = view.over(ctx.background)
        shown = cfg.overlay.vanishing.show and cfg.ndc_panel.divide == 1.0
        before = (lambda target: _lesson_lines(target, ctx)) if shown or cfg.overlay.edges.show else None
        layout = draw.ndc_panel(img, view.depth, ndc_viewer(cfg), ctx.primary, ctx.primary_image, ctx.samples,
                                cfg.overlay, ctx.bounds, ctx.size, cfg.ndc_panel.divide, ctx.matrix_in(name),
                                cfg.theme, ctx.plan.get(name), cfg.ndc_panel.title, ctx.background, before,
                                ctx.given.get(name))
        return img, layout


def _lesson_lines(target, ctx: FrameContext) -> None:
    """The feature edges as the primary camera sees them, warped with the
    scene (``overlay.edges``), and in ndc the vanishing points."""
    cfg = ctx.cfg
    if cfg.overlay.edges.show:
        colours = theme_colours(cfg.theme)
        divide = cfg.ndc_panel.divide
        edgelines.draw(target, ctx.job.edge_sets, ctx.primary, cfg.overlay.edges, colours.text, colours.dim,
                       space=lambda p: clipspace.display_from_world(p, ctx.primary.clip_from_world, divide))
    if cfg.overlay.vanishing.show and cfg.ndc_panel.divide == 1.0:
        _vanishing_in_ndc(target, ctx)


def _vanishing_in_ndc(target, ctx: FrameContext) -> None:
    """The finite vanishing points, as discs at their ndc places (beyond the
    far face: z_n of an infinite depth), and the horizon through them."""
    cfg = ctx.cfg
    points, horizon = vanishing.ndc_marks(ctx.primary.clip_from_world, ctx.job.vanishing_directions(cfg),
                                          cfg.overlay.vanishing.horizon_normal)
    if horizon is not None:
        raster.draw_segments(target, horizon[:1], horizon[1:], np.append(theme_colours(cfg.theme).dim, 1.0),
                             width=float(cfg.overlay.vanishing.width), depth_test=False)
    for i, p in points:
        raster.draw_discs(target, p[None], np.append(vanishing.family_colour(i), 1.0), 4.0, depth_test=False)


NDC = register(NdcPanel())
