"""The depth panel: z_n against eye depth under P(O), drawn with matplotlib,
and a depth buffer's resolution (the smallest depth step it can tell apart);
the numbers behind the chart go into the frame's sidecar."""

from __future__ import annotations

import math

import numpy as np

from ..drawing.labels import PanelLayout, luminance
from ..maths import depthbuffer, spaces
from ..maths.camera import Camera
from ..overlay.rays import RaySamples
from ..overlay import volume
from .base import FrameContext, PanelKind, register


#: Points along [n, f] where the depth panel evaluates its curves.
DEPTH_CHART_POINTS = 400


def depth_chart(camera: Camera, fmt: str, far_depth: float, samples: RaySamples | None = None,
                points: int = DEPTH_CHART_POINTS) -> dict:
    """What the depth panel plots: eye depths from near to ``far_depth``
    (points,), z_n under the camera's P(O) (and, for reference, under P(0)
    and P(1) of the same frustum), the stored value and the smallest
    distinguishable depth step of a ``fmt`` buffer at each depth, the sampled
    hits (k, 2) as (depth, z_n), and the log axis range of the steps.

    ``shown`` (points,) bool: the steps drawn; a float format's stored 0 (the
    far end reversed, the near end otherwise) is bounded by FLT_MIN alone and
    left out, so the axis does not stretch over 30 decades for one sample.
    ``resolution_axis``: (lo, hi) whole decades around the shown steps."""
    n = camera.frustum.near
    depth = np.linspace(n, far_depth, points)
    z_n = depthbuffer.ndc_depth(camera.clip_from_eye, depth)
    stored = depthbuffer.stored_depth(z_n, fmt)
    resolution = depthbuffer.depth_resolution(camera.clip_from_eye, depth, fmt)
    # a step of FLT_MIN alone (a float format's stored 0) is not a precision to chart
    shown = np.isfinite(resolution) & (depthbuffer.depth_step(stored, fmt) > depthbuffer.FLOAT32_SMALLEST_STORED)
    out = {"format": fmt, "convention": depthbuffer.DEPTH_CONVENTIONS[fmt], "depth": depth, "z_n": z_n,
           "stored": stored, "resolution": resolution, "shown": shown,
           "resolution_axis": _decades(resolution[shown])}
    for label, O in (("z_n_perspective", 0.0), ("z_n_orthographic", 1.0)):
        out[label] = depthbuffer.ndc_depth(camera.with_(O=O).clip_from_eye, depth)
    if samples is not None:
        m = samples.mask
        out["hits"] = np.column_stack([samples.depth[m], depthbuffer.ndc_depth(camera.clip_from_eye, samples.depth[m])])
    return out


def _decades(values: np.ndarray) -> tuple[float, float]:
    """(10^floor(log10 min), 10^ceil(log10 max)) of positive values, at least one decade apart."""
    if len(values) == 0:
        return 1e-9, 1.0
    lo = math.floor(math.log10(float(values.min())))
    hi = max(math.ceil(math.log10(float(values.max()))), lo + 1)
    return 10.0 ** lo, 10.0 ** hi


def depth_chart_record(data: dict) -> dict:
    """The numbers behind the depth chart, JSON-ready (for the frame's sidecar)."""
    out = {}
    for key, value in data.items():
        out[key] = value.tolist() if isinstance(value, np.ndarray) else value
    out["resolution_axis"] = list(data["resolution_axis"])
    return out


#: How the depth panel names a format on its axis (the convention, briefly).
DEPTH_FORMAT_LABELS = {"float32-reversed": "float32 reversed [0, 1] (clip control)",
                       "float32-reversed-gl": "float32 reversed, GL [-1, 1]"}


#: The depth chart's text, axes, current curve and resolution curve (sRGB),
#: on dark and on light backgrounds (a background of relative luminance
#: above CHART_LIGHT_BACKGROUND is light): each reads at WCAG 4.5 : 1 or more
#: on black, respectively white.
CHART_INK_ON_DARK = ("#e8e8e8", "#8a8a8a", "#ffb347", "#7fb3ff")
CHART_INK_ON_LIGHT = ("#1a1a1a", "#5a5a5a", "#a34500", "#1f56b0")
CHART_LIGHT_BACKGROUND = 0.18


def depth_panel(width: int, height: int, camera: Camera, samples, fmt: str, far_depth: float, size: int,
                background, title: str | None = None) -> np.ndarray:
    """The depth panel, drawn with matplotlib: z_n against eye depth for the
    current O (P(0) and P(1) dashed), the sampled hits, and on a log axis the
    depth resolution of a ``fmt`` buffer. Returns (H, W, 3) float32 linear."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    data = depth_chart(camera, fmt, far_depth, samples)
    bg = tuple(spaces.linear_to_srgb(np.asarray(background, np.float64)))
    light = float(luminance(np.asarray(background, np.float64)[None])[0]) > CHART_LIGHT_BACKGROUND
    fg, dim, accent, res_colour = CHART_INK_ON_LIGHT if light else CHART_INK_ON_DARK
    dpi = 100.0
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor=bg)
    FigureCanvasAgg(fig)
    fs = max(6.0, size * 0.75 * 72 / dpi)
    ax = fig.add_axes((0.11, 0.16, 0.72, 0.68), facecolor=bg)
    ax.plot(data["depth"], data["z_n_perspective"], "--", color=dim, lw=0.9, label="O = 0")
    ax.plot(data["depth"], data["z_n_orthographic"], ":", color=dim, lw=0.9, label="O = 1")
    ax.plot(data["depth"], data["z_n"], color=accent, lw=1.8, label=f"O = {camera.O:.2f}")
    if "hits" in data and len(data["hits"]):
        ax.plot(data["hits"][:, 0], data["hits"][:, 1], "o", ms=max(2.0, size / 5), color=accent,
                markeredgecolor="black", markeredgewidth=0.5, label="sampled hits")
    ax.set_xlim(data["depth"][0], data["depth"][-1])
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("eye depth  -z_e", color=fg, fontsize=fs)
    ax.set_ylabel("z_n", color=accent, fontsize=fs)
    ax2 = ax.twinx()
    shown = data["shown"]
    ax2.semilogy(data["depth"][shown], data["resolution"][shown], color=res_colour, lw=1.2)
    ax2.set_ylim(*data["resolution_axis"])
    ax2.yaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels would run off the panel
    ax2.set_ylabel(f"smallest Δz, {DEPTH_FORMAT_LABELS.get(fmt, fmt)}", color=res_colour, fontsize=fs)
    for a in (ax, ax2):
        a.tick_params(colors=fg, labelsize=fs * 0.9)
        for spine in a.spines.values():
            spine.set_color(dim)
    ax.legend(loc="lower right", fontsize=fs * 0.85, facecolor=bg, edgecolor=dim, labelcolor=fg)
    ax.set_title(title or f"depth: z_n against eye depth, O = {camera.O:.3f}", color=fg, fontsize=fs * 1.1)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())[:height, :width, :3]
    return spaces.srgb_to_linear(rgba / 255.0).astype(np.float32)


class DepthPanel(PanelKind):
    name = "depth"
    config_key = "depth_panel"

    def writes_sidecar(self, cfg) -> bool:
        return True  # the numbers it plots

    def sidecar(self, job, cfg, primary: Camera, samples) -> dict:
        far = volume.far_depth(primary, cfg.overlay.view_volume.far, job.bounds)
        return {"depth_chart": depth_chart_record(depth_chart(primary, cfg.depth_panel.format, far, samples))}

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, PanelLayout]:
        cfg = ctx.cfg
        img = depth_panel(cfg.image.width, cfg.image.height, ctx.primary, ctx.samples,
                          cfg.depth_panel.format, ctx.far_depth, ctx.size, ctx.background, cfg.depth_panel.title)
        return img, PanelLayout()


DEPTH = register(DepthPanel())
