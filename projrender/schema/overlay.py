"""``overlay``: every element drawn over the panels (the view volume, the image
plane, the sampled rays, the virtual eye, the panel text), each switched off
with ``false`` or tuned. Colours left out come from the theme."""

from __future__ import annotations

import difflib
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, model_validator

from .types import (POINTS_PER_INCH, Color, Finite, Length, Positive, PositiveInt, Strict, Unit, Vec3, excerpt,
                    length_pt)

class Toggle(Strict):
    """An overlay element; ``false`` (or ``true``) stands for {show: false}."""

    show: bool = Field(True, description="Draw the element; `false` or `true` in place of the whole mapping is "
                                         "short for this key alone.")

    @model_validator(mode="before")
    @classmethod
    def _bool_shorthand(cls, data: Any) -> Any:
        return {"show": data} if isinstance(data, bool) else data


class ViewVolumeOverlay(Toggle):
    """The primary camera's view volume, as the observers see it: its edges and
    its translucent faces."""

    edges: bool = Field(True, description="Draw the edges.")
    faces: bool = Field(True, description="Draw the faces.")
    color: Color = Field((0.55, 0.8, 1.0), description="Colour of the edges and faces.")
    opacity: Unit = Field(0.12, description="Opacity of the faces, in [0, 1].")
    width: Length = Field(1.5, description="Width of the edges: px, or a length (`1pt`).")
    far: Positive | None = Field(None, description="Eye depth at which to draw the far face, for a camera with "
                                                   "`far: .inf`. Null: the camera's far plane, or just beyond "
                                                   "the scene when that is at infinity.")


class ImagePlaneOverlay(Toggle):
    """The primary camera's near plane, textured with its picture."""

    opacity: Unit = Field(0.95, description="Opacity of the textured plane, in [0, 1].")


COLOR_BY = ("none", "distance", "depth", "ndc-depth")


def check_colormap(name: str) -> str:
    from matplotlib import colormaps  # the registry the overlays draw from

    if name not in colormaps:
        close = difflib.get_close_matches(name, list(colormaps), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else " (see matplotlib's colormap list)"
        raise ValueError(f"unknown colormap {excerpt(name)}{hint}")
    return name


class RaysOverlay(Toggle):
    """Projection rays sampled on a grid across the primary camera's image,
    from the surface hits to the screen and on to the centre of projection,
    drawn in every panel.

    Colour ranges: without ``range``, the scale of ``color_by`` spans the 2nd
    to the 98th percentile of the sampled values (the hits' distances, depths
    or z_n) over the whole sweep, sampling up to 64 frames evenly spread. So
    one scale serves every frame, and an animation does not flicker, and it
    follows what the rays show: rays spanning 2.5–5.3 are no longer one
    colour on the scene's 1–7.7. Without any hit it falls back to the scene's
    bounding sphere seen from the camera ([−1, 1] for ndc depth). The
    sidecar's ``color`` records the value, the colormap, the range and where
    the range came from."""

    grid: tuple[PositiveInt, PositiveInt] = Field((9, 5), description="Rays across x and across y of the image.")
    sampling: Literal["image", "far-plane"] = Field(
        "image", description="`image`: exact rays through pixel centres; `far-plane`: the report's probes, cast "
                             "from the far plane.")
    extend: bool = Field(True, description="Continue rays, dashed, from the near plane to the centre of "
                                           "projection, for a 5×3 lattice of the grid (corners included), fading "
                                           "out towards the centre.")
    probes: bool = Field(True, description="With `far-plane` sampling, draw the probes from the far plane "
                                           "(dashed).")
    markers: bool = Field(True, description="Draw discs on the hits.")
    marker_radius: Length = Field(3.0, description="Radius of the discs: px, or a length (`2pt`).")
    pixels: bool = Field(True, description="Mark the sampled pixels on the primary panel.")
    misses: bool = Field(False, description="Draw the rays that hit nothing, to the far plane.")
    width: Length = Field(1.5, description="Width of the rays: px, or a length (`1pt`).")
    color: Color = Field((1.0, 0.82, 0.3), description="Colour of the rays when `color_by` is `none`.")
    color_by: Literal[COLOR_BY] = Field(
        "none", description="Colour each ray by a value of its hit: `none`, `distance` "
                            "(|hit − eye|), `depth` (−z_eye) or `ndc-depth` (z_n).")
    colormap: Annotated[str, AfterValidator(check_colormap)] = Field(
        "viridis", description="The colormap of `color_by`: any matplotlib colormap's name.")
    range: tuple[Finite, Finite] | None = Field(
        None, description="[lo, hi] of the `color_by` value across the colormap; null: chosen from the sweep's "
                          "hits (above).")
    legend: bool = Field(True, description="With `color_by`, draw a colour bar with 3 to 5 round ticks and the "
                                           "unit.")
    labels: bool = Field(False, description="Label each ray with its distance (see `overlay.labels`).")


class VirtualEyeOverlay(Toggle):
    """The centre of projection of P(O), the virtual eye, in the observer
    panels: a marker where it is in view, or an arrow at the panel's edge
    pointing towards it. It recedes to infinity as O goes to 1."""

    color: Color = Field((1.0, 0.4, 0.4), description="Colour of the marker or arrow.")
    radius: Length = Field(6.0, description="Radius of the marker: px, or a length (`4pt`).")
    camera: bool = Field(False, description="Also mark the primary camera's real eye (a ring: the frustum's apex "
                                           "at O = 0) and join it to the virtual eye with a dashed segment "
                                           "labelled with their distance d O / (1 - O) (at O = 1 running on to "
                                           "infinity along the direction of projection).")


def check_direction(v):
    if not any(abs(c) > 0 for c in v):
        raise ValueError("must be a direction: not (0, 0, 0)")
    return v


Direction = Annotated[Vec3, AfterValidator(check_direction)]
#: The most vanishing directions a panel shows (a family each).
MAX_VANISHING_DIRECTIONS = 6


class HorizonSpec(Strict):
    """The planes whose vanishing line is drawn: those with this normal."""

    normal: Direction = Field((0.0, 1.0, 0.0), description="World normal of the planes (default: up).")


class OptIn(Toggle):
    """An overlay element that is off unless asked for: ``true``, or a
    mapping with any of its keys, turns it on."""

    @model_validator(mode="before")
    @classmethod
    def _on_when_given(cls, data: Any) -> Any:
        if isinstance(data, dict) and data and "show" not in data:
            return {**data, "show": True}  # a mapping with keys asks for it
        return data


class VanishingOverlay(OptIn):
    """Vanishing points in the primary panel: for each family of parallel
    scene edges of world direction d, the image of its point at infinity
    v = clip_from_world @ (d, 0), exact under P(O); the dashed extensions of
    the family's edges meet there. A point off the panel gets an arrow at the
    border with its distance in panel widths; a point at infinity (every one
    at O = 1) says so, and its extensions stay parallel. The horizon is the
    vanishing line of the planes with the given normal. Off by default."""

    show: bool = Field(False, description="Draw the vanishing points (`true` or a mapping turns them on).")
    directions: Literal["auto"] | Annotated[list[Direction], Field(min_length=1,
                                                                   max_length=MAX_VANISHING_DIRECTIONS)] = Field(
        "auto", description="World directions, or `auto`: the scene's dominant edge directions (length-weighted "
                            "clusters of its crease edges, at most three), listed in the manifest.")
    horizon: bool | HorizonSpec = Field(True, description="Draw the horizon: `true` (the planes normal to the "
                                                          "world's up axis), `{normal: [x, y, z]}`, or `false`.")
    width: Length = Field(1.0, description="Width of the extensions and the horizon: px, or a length.")

    @property
    def horizon_normal(self) -> tuple | None:
        if self.horizon is False:
            return None
        return (0.0, 1.0, 0.0) if self.horizon is True else self.horizon.normal


class EdgesOverlay(OptIn):
    """Feature edges in every camera panel, as an engineering drawing draws
    them: the scene's crease edges (faces meeting at more than
    ``crease_angle``, and boundaries) and each camera's silhouette, visible
    parts solid, hidden parts dashed, decided against the traced depth.
    Tessellation edges of smooth surfaces are not drawn. Off by default."""

    show: bool = Field(False, description="Draw the edges (`true` or a mapping turns them on).")
    visible: bool = Field(True, description="Draw the visible parts (solid).")
    hidden: Literal["dashed"] | Literal[False] = Field("dashed", description="`dashed`: draw the hidden parts "
                                                                             "dashed; `false`: leave them out.")
    crease_angle: Annotated[float, Field(gt=0, lt=180)] = Field(30.0, description="Faces meeting at more than "
                                                                                  "this (degrees) make an edge.")
    width: Length = Field(1.0, description="Width of the lines: px, or a length.")


class LabelsOverlay(Toggle):
    """The panel text. One solver (``projrender/drawing/labels.py``) places
    every text box of a panel, in priority order: the title block (name, O),
    the virtual eye's label, the matrix, the legend, the off-axis screen's
    label, the ray labels. Titles go in a corner, top-left first; the matrix
    in the free corner that hides the fewest overlay pixels (within 2% of its
    area is a tie; ties go bottom-left, bottom-right, top-right, top-left);
    the legend in a right-hand corner, else a left one; a label that names a
    marker or an arrow goes beside it, or farther out with a leader line that
    crosses no other box.

    The main labels (title, virtual eye, matrix, legend) are placed together:
    a bounded search takes the first layout that places them all, else the one
    that keeps the most important, so a title leaves its corner only when that
    lets everything fit. Ray and screen labels then take their first free
    place, ray labels in an even spread (the one nearest the middle first,
    then each time the one farthest from those taken). No two boxes overlap,
    none covers the virtual eye's marker or arrow, and no label covers the
    marker it names or (ray and screen labels) another ray's marker. A label
    that finds no place is listed with the reason in the frame's sidecar and
    manifest record (``dropped_labels``: per panel, ``{text, kind, reason}``);
    ``Frame.layout`` holds every placed box and text."""

    titles: bool = Field(True, description="Show each panel's title block: its name, and in the primary panel O.")
    O: bool = Field(True, description="Show O in the primary panel's title block.")
    matrix: bool = Field(True, description="Show the live matrix P(O), the entries that changed since the previous "
                                           "frame highlighted, in the first observer panel (in the primary panel "
                                           "when there is none).")
    size: Length | None = Field(None, description="Text size: px, or a length (`12pt`); null: 1/30 of the panel "
                                                  "height. Never below 11 px nor `min_text`.")
    min_text: Length = Field("7pt", description="The smallest text at the frame's (or figure sheet's) physical "
                                                "size (`image.dpi`, `figure.dpi`): px, or a length; never under "
                                                "11 px. A frame's text is never smaller; text a figure sheet "
                                                "cannot hold at this size is drawn smaller with a `warning:` "
                                                "line naming it, and recorded in the manifest's "
                                                "`figure.small_text`.")


class OverlayConfig(Strict):
    """What is drawn over the panels: the primary camera's view volume, its
    image plane, the sampled projection rays, the virtual eye and the panel
    text. Observer panels show the primary camera's overlays. Every element
    can be switched off (``view_volume: false``) or tuned. Colours are sRGB,
    and those a config leaves out come from the theme (the defaults shown are
    the dark theme's)."""

    view_volume: ViewVolumeOverlay = Field(ViewVolumeOverlay(), description="The primary camera's view volume.")
    image_plane: ImagePlaneOverlay = Field(ImagePlaneOverlay(), description="The primary camera's near plane and "
                                                                            "picture.")
    rays: RaysOverlay = Field(RaysOverlay(), description="The sampled projection rays.")
    virtual_eye: VirtualEyeOverlay = Field(VirtualEyeOverlay(), description="The centre of projection.")
    vanishing: VanishingOverlay = Field(VanishingOverlay(), description="Vanishing points and the horizon.")
    edges: EdgesOverlay = Field(EdgesOverlay(), description="Feature edges: creases and silhouettes.")
    labels: LabelsOverlay = Field(LabelsOverlay(), description="The panel text.")

    def for_layout(self) -> "OverlayConfig":
        """The overlay the panels' text is laid out for (``drawing.labels``):
        every layer of LAYERS drawn (the opt-in ones, OPT_IN, as they are), so
        that where a label goes, its backdrop and its colour do not depend on
        which of them are shown: switching one off (a slide build, the
        explorer) moves no other label."""
        data = {}
        for section, key in LAYERS.values():
            data[section] = data.get(section, getattr(self, section)).model_copy(update={key: True})
        return self.model_copy(update=data)

    def in_px(self, dpi: float, frame_dpi: float | None = None) -> "OverlayConfig":
        """A copy with every length (LENGTHS) in pixels at ``dpi``: a physical
        length converted, a number (pixels of a frame at ``frame_dpi``, by
        default ``dpi``) scaled to keep its physical size."""
        frame_dpi = frame_dpi or dpi
        sections = {}
        for section, key in LENGTHS:
            value = getattr(getattr(self, section), key)
            if value is not None:
                px = length_pt(value, frame_dpi) * dpi / POINTS_PER_INCH
                sections.setdefault(section, {})[key] = px
        return self.model_copy(update={name: getattr(self, name).model_copy(update=changes)
                                       for name, changes in sections.items()})


#: The overlay's lengths, as (section, key): pixels or physical lengths.
LENGTHS = (("view_volume", "width"), ("rays", "marker_radius"), ("rays", "width"), ("virtual_eye", "radius"),
           ("labels", "size"), ("labels", "min_text"), ("vanishing", "width"),
           ("edges", "width"))


#: The overlay's layers, each switched on and off by one setting
#: (section, key): what the explorer toggles, and what the panels' text is
#: laid out as if drawn (``OverlayConfig.for_layout``). "labels" is the
#: titles (with O); markers and probes are drawn only with the rays, probes
#: only with far-plane sampling.
LAYERS = {
    "rays": ("rays", "show"),
    "markers": ("rays", "markers"),
    "probes": ("rays", "probes"),
    "view_volume": ("view_volume", "show"),
    "image_plane": ("image_plane", "show"),
    "virtual_eye": ("virtual_eye", "show"),
    "labels": ("labels", "titles"),
    "matrix": ("labels", "matrix"),
}
#: Layers drawn only with another one (markers and probes only with the rays).
DRAWN_WITH = {"markers": "rays", "probes": "rays"}
#: Overlays off unless asked for (``OptIn``): also switched by the explorer;
#: what they draw is part of the text's layout when they are shown (their
#: lines under a label need its backdrop), so switching one moves labels.
OPT_IN = ("vanishing", "edges")
#: Every layer a page switches (the explorer's, the live server's), in the
#: order it lists them, each the dotted config key under ``overlay`` that
#: switches it ("labels": the titles; "matrix": the live matrix).
TOGGLES = {name: (*LAYERS[name],) if name in LAYERS else (name, "show")
           for name in ("rays", "markers", "probes", "view_volume", "image_plane", "virtual_eye", *OPT_IN,
                        "labels", "matrix")}


def drawn_layers(overlay: OverlayConfig) -> frozenset[str]:
    """The layers (LAYERS, OPT_IN) ``overlay`` draws."""
    rays, labels = overlay.rays, overlay.labels
    found = set()
    for name, (section, key) in LAYERS.items():
        if not getattr(getattr(overlay, section), key):
            continue
        if name in DRAWN_WITH and not getattr(getattr(overlay, LAYERS[DRAWN_WITH[name]][0]),
                                             LAYERS[DRAWN_WITH[name]][1]):
            continue
        if name == "probes" and rays.sampling != "far-plane":
            continue
        if name in ("labels", "matrix") and not labels.show:
            continue
        found.add(name)
    return frozenset(found | {name for name in OPT_IN if getattr(overlay, name).show})
