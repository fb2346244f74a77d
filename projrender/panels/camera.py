"""Camera panels: the primary camera's picture, and an observer watching it work."""

from __future__ import annotations

import numpy as np

from ..drawing.labels import PanelLayout
from ..drawing.target import Target
from ..overlay import draw, edgelines, vanishing
from ..overlay.colours import theme_colours
from .base import FrameContext, PanelKind, register_camera


class CameraPanel(PanelKind):
    """A panel that is a camera's own view (its AOVs are written per frame)."""

    corner_labels = True

    def files(self, cfg, name: str, number: str) -> dict[str, str]:
        if not cfg.output.aovs:
            return {}
        return {f"aov_{name}": f"aov/{name}_{number}.exr"}


class PrimaryPanel(CameraPanel):
    """The primary camera's picture with its sampled pixels, title, O and matrix."""

    name = "primary"
    matrix_priority = 2  # only when no observer or ndc panel shows it
    uses_samples = False  # its sampled pixels are drawn only when another panel samples the rays

    def writes_sidecar(self, cfg) -> bool:
        return cfg.overlay.vanishing.show  # the vanishing extensions it draws

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, PanelLayout]:
        cfg = ctx.cfg
        img = ctx.primary_image.copy() if len(cfg.panels) > 1 else ctx.primary_image  # the texture stays clean
        shown = cfg.overlay.vanishing.show or cfg.overlay.edges.show
        extra = (lambda target: self._lesson_lines(ctx, target)) if shown else None
        layout = draw.primary_panel(img, ctx.primary, ctx.samples, cfg.overlay, ctx.bounds, ctx.size,
                                    ctx.matrix_in(name), cfg.theme, ctx.plan.get(name),
                                    cfg.cameras["primary"].title, ctx.background, extra, ctx.given.get(name))
        return img, layout


    @staticmethod
    def _lesson_lines(ctx: FrameContext, target: Target) -> list:
        """The feature edges and vanishing points, drawn before the text is
        placed; returns the vanishing points' labels (their extensions go to
        ``ctx.extensions``)."""
        cfg = ctx.cfg
        seen = Target(target.image, ctx.views["primary"].depth, target.clip_from_eye, target.eye_from_world)
        if cfg.overlay.edges.show:
            _edges(seen, ctx, ctx.primary)
        if not cfg.overlay.vanishing.show:
            return []
        found, drawn = vanishing.draw(seen, ctx.job.edge_sets, ctx.job.vanishing_directions(cfg),
                                      cfg.overlay.vanishing, ctx.size, theme_colours(cfg.theme))
        ctx.extensions[:] = drawn
        return found


class ObserverPanel(CameraPanel):
    """Any camera but the primary: the primary camera at work, seen from outside."""

    name = "observer"
    matrix_priority = 0  # the first observer listed shows the live matrix

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, PanelLayout]:
        cfg, view = ctx.cfg, ctx.views[name]
        img = view.over(ctx.background)
        before = (lambda target: _edges(target, ctx, ctx.cameras[name])) if cfg.overlay.edges.show else None
        layout = draw.observer_panel(img, view.depth, ctx.cameras[name], name, ctx.primary, ctx.primary_image,
                                     ctx.samples, cfg.overlay, ctx.bounds, ctx.size, ctx.matrix_in(name),
                                     cfg.theme, ctx.plan.get(name), cfg.cameras[name].title, ctx.background,
                                     before, ctx.given.get(name))
        return img, layout


def _edges(target: Target, ctx: FrameContext, camera) -> None:
    """The scene's feature edges as ``camera`` sees them (``overlay.edges``)."""
    colours = theme_colours(ctx.cfg.theme)
    edgelines.draw(target, ctx.job.edge_sets, camera, ctx.cfg.overlay.edges, colours.text, colours.dim)


PRIMARY = register_camera("primary", PrimaryPanel())
OBSERVER = register_camera("observer", ObserverPanel())
