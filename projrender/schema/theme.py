"""``theme``: dark (the default) or light, or either with any colour set;
its colours fill in the scene background and overlay colours a config does
not give."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from .types import Color, Strict, Unit

#: Named themes, sRGB: dark (the default) for screens, light for white slides
#: and printed notes. ``background`` is the scene's default background;
#: ``view_volume``, ``rays`` and ``virtual_eye`` the overlays' default colours;
#: ``backdrop`` is what label backdrops blend towards, at least
#: ``backdrop_opacity`` (``matrix_opacity`` for the matrix box) and as much
#: more as each text needs to reach its WCAG contrast.
THEMES = {
    "dark": {"background": (0.05, 0.05, 0.07), "text": (0.965, 0.965, 0.965), "dim": (0.87, 0.87, 0.87),
             "highlight": (1.0, 0.77, 0.25), "backdrop": (0.0, 0.0, 0.0), "backdrop_opacity": 0.45,
             "matrix_opacity": 0.85, "view_volume": (0.55, 0.8, 1.0), "rays": (1.0, 0.82, 0.3),
             "virtual_eye": (1.0, 0.4, 0.4), "screen": (0.95, 0.95, 0.98), "figure_background": (0.1, 0.1, 0.11)},
    "light": {"background": (0.98, 0.98, 0.97), "text": (0.08, 0.08, 0.1), "dim": (0.3, 0.3, 0.33),
              "highlight": (0.72, 0.28, 0.0), "backdrop": (1.0, 1.0, 1.0), "backdrop_opacity": 0.6,
              "matrix_opacity": 0.85, "view_volume": (0.1, 0.35, 0.8), "rays": (0.85, 0.4, 0.0),
              "virtual_eye": (0.8, 0.1, 0.15), "screen": (0.25, 0.25, 0.3), "figure_background": (1.0, 1.0, 1.0)},
}
#: Overlay colours a theme sets when the config does not: (overlay key, theme key).
THEMED_OVERLAY_COLOURS = (("view_volume", "view_volume"), ("rays", "rays"), ("virtual_eye", "virtual_eye"))


class ThemeConfig(Strict):
    """``theme: dark`` (the default, for screens) or ``theme: light`` (white
    slides, printed notes), or a mapping that names one and sets any of its
    colours, e.g. ``theme: {name: light, text: [0, 0, 0]}``; what the mapping
    does not set comes from ``name``. Colours are sRGB. The defaults shown are
    the dark theme's; the light theme's are listed below. The depth panel
    (drawn with matplotlib) takes dark ink on a light background and light
    ink on a dark one.

    Contrast: each text's backdrop (the glyphs' box, padded) is blended
    towards ``backdrop`` just enough that the text has the WCAG 2 contrast
    ratio, 4.5 : 1 (3 : 1 for large text: 24 px, or 18.67 px bold, counting a
    pixel as 1/96 in), against every pixel under the box, with an 8% margin
    for 8-bit rounding, and never less than the theme's least opacity. A text
    colour that cannot reach the ratio on the theme's backdrop gets a black
    or a white backdrop instead; a colour no backdrop can carry (mid-grey) is
    replaced by the theme's ``text``. Blending is in linear light, which is
    why the old fixed 0.55 matrix backdrop came out light grey (sRGB 0.70)
    over white."""

    name: Literal[tuple(THEMES)] = Field("dark", description="The theme the other keys start from: `dark` or "
                                                             "`light`.")
    background: Annotated[Color, Field(description="The scene's background when the config sets no "
                                                   "`scene.background`.")]
    text: Annotated[Color, Field(description="Panel text and figure captions.")]
    dim: Annotated[Color, Field(description="Secondary text: the matrix heading, the legend's unit.")]
    highlight: Annotated[Color, Field(description="Matrix entries that changed since the previous frame.")]
    backdrop: Annotated[Color, Field(description="What the backdrops behind text are blended towards.")]
    backdrop_opacity: Annotated[Unit, Field(description="Least opacity of a text backdrop, in [0, 1] (titles: "
                                                        "0).")]
    matrix_opacity: Annotated[Unit, Field(description="Least opacity of the matrix box's backdrop, in [0, 1].")]
    view_volume: Annotated[Color, Field(description="The default of `overlay.view_volume.color`.")]
    rays: Annotated[Color, Field(description="The default of `overlay.rays.color`.")]
    virtual_eye: Annotated[Color, Field(description="The default of `overlay.virtual_eye.color`.")]
    screen: Annotated[Color, Field(description="An off-axis camera's physical screen.")]
    figure_background: Annotated[Color, Field(description="The background of figure sheets.")]

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data: Any) -> Any:
        if isinstance(data, str):
            data = {"name": data}
        if isinstance(data, dict):  # an unknown name is reported on its own, over the dark theme
            name = data.get("name", "dark")
            data = {**THEMES[name if isinstance(name, str) and name in THEMES else "dark"], **data}
        return data


#: The reference page's defaults are the dark theme's; the light theme's are
#: appended to the docstring from THEMES, so that they are stated once.
ThemeConfig.__doc__ += "\n\n    The light theme: " + ", ".join(
    f"``{key}`` {list(value) if isinstance(value, tuple) else value}" for key, value in THEMES["light"].items()) + "."


def theme_value(theme: Any, key: str):
    """What ``theme`` (raw YAML) gives for ``key``, or the dark theme's when it
    is not a valid theme (its own error is reported by ThemeConfig)."""
    name = theme if isinstance(theme, str) else theme.get("name", "dark") if isinstance(theme, dict) else "dark"
    preset = THEMES.get(name, THEMES["dark"]) if isinstance(name, str) else THEMES["dark"]
    value = theme.get(key) if isinstance(theme, dict) else None
    ok = isinstance(value, (list, tuple)) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1 for v in value)
    return list(value) if ok else list(preset[key])


def themed_defaults(data: dict) -> dict:
    """The raw config with the theme's scene background and overlay colours
    filled in where the config does not set them."""
    theme = data.get("theme")
    if theme is None:
        return data
    data = dict(data)
    scene = data.get("scene", {})
    if isinstance(scene, dict) and "background" not in scene:
        data["scene"] = {**scene, "background": theme_value(theme, "background")}
    overlay = data.get("overlay", {})
    if isinstance(overlay, dict):
        overlay = dict(overlay)
        for key, colour in THEMED_OVERLAY_COLOURS:
            sub = overlay.get(key, {})
            sub = {"show": True} if sub is True else sub
            if isinstance(sub, dict) and "color" not in sub:
                overlay[key] = {**sub, "color": theme_value(theme, colour)}
        data["overlay"] = overlay
    return data
