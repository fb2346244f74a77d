"""``overlay``: every element drawn over the panels (the view volume, the image
plane, the sampled rays, the virtual eye, the panel text), each switched off
with ``false`` or tuned. Colours left out come from the theme."""

from __future__ import annotations

import difflib
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, model_validator

from .types import Color, Finite, Positive, PositiveInt, Strict, Unit, excerpt

class Toggle(Strict):
    """An overlay element; ``false`` (or ``true``) stands for {show: false}."""

    show: bool = True

    @model_validator(mode="before")
    @classmethod
    def _bool_shorthand(cls, data: Any) -> Any:
        return {"show": data} if isinstance(data, bool) else data


class ViewVolumeOverlay(Toggle):
    edges: bool = True
    faces: bool = True
    color: Color = (0.55, 0.8, 1.0)
    opacity: Unit = 0.12  # of the faces
    width: Positive = 1.5  # px, of the edges
    far: Positive | None = None  # eye depth of the far face to draw when far = inf


class ImagePlaneOverlay(Toggle):
    opacity: Unit = 0.95


COLOR_BY = ("none", "distance", "depth", "ndc-depth")


def check_colormap(name: str) -> str:
    from matplotlib import colormaps  # the registry the overlays draw from

    if name not in colormaps:
        close = difflib.get_close_matches(name, list(colormaps), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else " (see matplotlib's colormap list)"
        raise ValueError(f"unknown colormap {excerpt(name)}{hint}")
    return name


class RaysOverlay(Toggle):
    grid: tuple[PositiveInt, PositiveInt] = (9, 5)
    sampling: Literal["image", "far-plane"] = "image"
    extend: bool = True  # dashed continuation from the near plane to the centre of projection
    probes: bool = True  # far-plane sampling: draw the probes from the far plane (dashed)
    markers: bool = True  # discs on the hits
    marker_radius: Positive = 3.0
    pixels: bool = True  # mark the sampled pixels on the primary panel
    misses: bool = False  # rays that hit nothing, drawn to the far plane
    width: Positive = 1.5
    color: Color = (1.0, 0.82, 0.3)
    color_by: Literal[COLOR_BY] = "none"
    colormap: Annotated[str, AfterValidator(check_colormap)] = "viridis"  # any matplotlib colormap
    range: tuple[Finite, Finite] | None = None  # of color_by; default from the scene's bounds
    legend: bool = True
    labels: bool = False  # per-ray distance labels, placed so they do not overlap


class VirtualEyeOverlay(Toggle):
    color: Color = (1.0, 0.4, 0.4)
    radius: Positive = 6.0


class LabelsOverlay(Toggle):
    titles: bool = True
    O: bool = True
    matrix: bool = True
    size: Positive | None = None  # px; default height / 30


class OverlayConfig(Strict):
    view_volume: ViewVolumeOverlay = ViewVolumeOverlay()
    image_plane: ImagePlaneOverlay = ImagePlaneOverlay()
    rays: RaysOverlay = RaysOverlay()
    virtual_eye: VirtualEyeOverlay = VirtualEyeOverlay()
    labels: LabelsOverlay = LabelsOverlay()
