"""The depth panel: z_n against eye depth under P(O), and a depth buffer's resolution."""

from __future__ import annotations

import numpy as np

from .. import charts, config, labels, overlay
from ..camera import Camera
from . import FrameContext, PanelKind


def chart_data(cfg: config.Config, primary: Camera, far_depth: float, samples) -> dict:
    """What the depth panel of a frame with config ``cfg`` plots (``charts.depth_chart``)."""
    return charts.depth_chart(primary, cfg.depth_panel.format, far_depth, samples)


class DepthPanel(PanelKind):
    name = "depth"
    config_key = "depth_panel"

    def writes_sidecar(self, cfg) -> bool:
        return True  # the numbers it plots

    def sidecar(self, job, cfg, primary: Camera, samples) -> dict:
        far = overlay.far_depth(primary, cfg.overlay.view_volume.far, job.bounds)
        return {"depth_chart": charts.depth_chart_record(chart_data(cfg, primary, far, samples))}

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, labels.PanelLayout]:
        cfg = ctx.cfg
        img = charts.depth_panel(cfg.image.width, cfg.image.height, ctx.primary, ctx.samples,
                                 cfg.depth_panel.format, ctx.far_depth, ctx.size, ctx.background)
        return img, labels.PanelLayout()


DEPTH = DepthPanel()
