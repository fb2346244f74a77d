"""What the overlays' colours mean: rays coloured by a value (distance, depth,
z_n) on a colour scale that follows what they show, and a theme's colours in
linear light."""

from __future__ import annotations

import numpy as np

from ..drawing.labelboxes import Colours
from ..drawing.labels import contrast, luminance
from ..maths import depthbuffer, spaces
from ..maths.camera import Camera
from ..maths.tolerances import RANGE_MIN_SPREAD, RANGE_MIN_SPREAD_ABS
from ..schema.theme import ThemeConfig
from .rays import RaySamples

def ray_values(samples: RaySamples, color_by: str, camera: Camera) -> np.ndarray:
    """The quantity rays are coloured by: distance |hit - eye|, eye depth, or
    ndc depth z_n under the camera's P(O). (n,)"""
    if color_by == "distance":
        return samples.distance
    if color_by == "ndc-depth":
        return depthbuffer.ndc_depth(camera.clip_from_eye, samples.depth)
    return samples.depth


def value_range(camera: Camera, centre: np.ndarray, radius: float, color_by: str) -> tuple[float, float]:
    """The distance (or depth) range of the scene's bounding sphere from this
    camera; [-1, 1] for ndc depth. The fallback of ``sampled_range`` when no
    ray hits anything."""
    if color_by == "ndc-depth":
        return -1.0, 1.0
    if color_by == "distance":
        d = float(np.linalg.norm(centre - camera.eye))
    else:
        d = float(-spaces.transform_points(camera.eye_from_world, centre[None])[0, 2])
    lo = max(camera.frustum.near, d - radius)
    return lo, max(d + radius, lo * (1 + RANGE_MIN_SPREAD) + RANGE_MIN_SPREAD_ABS)


#: Percentiles of the sampled values that span a colour scale by default:
#: the scale follows what the rays show, and a few outlying hits (a far
#: floor, a grazing ray) do not squeeze everything else into one colour.
RANGE_PERCENTILES = (2.0, 98.0)


def sampled_range(values: np.ndarray, fallback: tuple[float, float]) -> tuple[float, float]:
    """(lo, hi) of a colour scale: the RANGE_PERCENTILES of the finite
    ``values`` (any shape), or ``fallback`` when there are none."""
    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return float(fallback[0]), float(fallback[1])
    lo, hi = (float(x) for x in np.percentile(v, RANGE_PERCENTILES))
    if not hi > lo:
        spread = max(abs(lo) * RANGE_MIN_SPREAD, RANGE_MIN_SPREAD_ABS)
        lo, hi = lo - spread, hi + spread
    return lo, hi


#: WCAG 2.1's non-text contrast (success criterion 1.4.11): the ink of a
#: graphic that carries meaning needs 3 : 1 against what is next to it.
INK_CONTRAST = 3.0
#: Samples of a colormap scanned for the part that reads on a background.
COLORMAP_SAMPLES = 256


def colormap_rgba(name: str, values: np.ndarray, lo: float, hi: float, against=None) -> np.ndarray:
    """matplotlib colormap ``name`` at (values - lo) / (hi - lo), as linear RGBA (n, 4).
    Colormaps are defined in sRGB, so the RGB is decoded to linear light.
    ``against`` (a linear background, (3,)): the scale runs over the longest
    stretch of the colormap whose every colour has INK_CONTRAST against it
    (viridis' dark end vanishes on a dark panel), the whole map when none does."""
    from matplotlib import colormaps

    u = np.clip((np.asarray(values, np.float64) - lo) / (hi - lo), 0.0, 1.0)
    if against is not None:
        a, b = readable_stretch(name, against)
        u = a + u * (b - a)
    rgba = np.asarray(colormaps[name](np.nan_to_num(u)), np.float64)
    rgba[:, :3] = spaces.srgb_to_linear(rgba[:, :3])
    return rgba


def readable_stretch(name: str, against) -> tuple[float, float]:
    """(a, b) in [0, 1]: the longest run of colormap ``name`` with INK_CONTRAST
    against the linear colour ``against`` ((0, 1) when none reaches it)."""
    from matplotlib import colormaps

    u = np.linspace(0.0, 1.0, COLORMAP_SAMPLES)
    rgb = spaces.srgb_to_linear(np.asarray(colormaps[name](u), np.float64)[:, :3])
    ok = contrast(luminance(rgb), float(luminance(against))) >= INK_CONTRAST
    best, start = (0, -1), None
    for i, good in enumerate(np.append(ok, False)):
        if good and start is None:
            start = i
        elif not good and start is not None:
            best = max(best, (i - start, start))
            start = None
    if best[0] < 2:
        return 0.0, 1.0
    return float(u[best[1]]), float(u[best[1] + best[0] - 1])


def ink_alpha(color, against, alpha: float) -> float:
    """The opacity, at least ``alpha``, at which ink of linear ``color`` over
    linear ``against`` has INK_CONTRAST against it (1 when none does)."""
    yc, yb = float(luminance(color)), float(luminance(against))
    if yc > yb:  # lighter ink: Y >= 3 (yb + 0.05) - 0.05
        need = (INK_CONTRAST * (yb + 0.05) - 0.05 - yb) / (yc - yb)
    elif yc < yb:  # darker ink: Y <= (yb + 0.05) / 3 - 0.05
        need = (yb - ((yb + 0.05) / INK_CONTRAST - 0.05)) / (yb - yc)
    else:
        need = 1.0
    return float(min(1.0, max(alpha, need)))


def linear(color) -> np.ndarray:
    """A config colour (sRGB) in linear light, float64."""
    return spaces.srgb_to_linear(np.asarray(color, np.float64))


def ray_colors(samples: RaySamples, rays, primary: Camera, bounds, against=None) -> tuple[np.ndarray, tuple | None]:
    """Linear RGBA per sampled ray (n, 4), and (lo, hi) of the colour scale if
    any. ``rays``: the config's overlay.rays; bounds: the scene's bounding
    sphere (centre (3,), radius), the scale's fallback; ``against``: the
    panel's background, for a colour scale that reads on it."""
    n = len(samples)
    if rays.color_by == "none":
        return np.tile(np.append(linear(rays.color), 1.0), (n, 1)), None
    lo, hi = rays.range or value_range(primary, bounds[0], bounds[1], rays.color_by)
    return colormap_rgba(rays.colormap, ray_values(samples, rays.color_by, primary), lo, hi, against), (lo, hi)


def theme_colours(theme: ThemeConfig | None = None) -> Colours:
    """The Colours (linear) of a ``ThemeConfig`` (None: the dark theme's)."""
    t = theme if theme is not None else ThemeConfig()
    lin = {k: linear(getattr(t, k)) for k in ("text", "dim", "highlight", "backdrop", "screen", "figure_background")}
    return Colours(backdrop_opacity=t.backdrop_opacity, matrix_opacity=t.matrix_opacity, **lin)
