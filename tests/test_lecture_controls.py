"""The controls a lecturer needs: panel titles, sheets by frame, captions
that do not repeat the panel, warnings for empty panels and short far
planes, and overlay ink that reads on both themes."""

import logging
from xml.etree import ElementTree

import numpy as np
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.drawing import raster
from projrender.errors import ConfigError
from projrender.pipeline import renderer
from projrender.pipeline.jobs import job_from_dict
from projrender.products import figure as figure_mod

SVG_TEXT = "{http://www.w3.org/2000/svg}text"
#: WCAG 2.1 non-text contrast (1.4.11): graphical objects at least 3:1.
NON_TEXT_CONTRAST = 3.0


def with_observer(raw, **observer):
    raw["panels"] = ["primary", "observer"]
    raw["cameras"]["observer"] = {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50, **observer}
    return raw


def placed_texts(frame) -> dict[str, list[str]]:
    return {name: [p.label.text for p in layout.placed] for name, layout in frame.layout.items()}


def test_a_camera_title_names_its_panel(make_job):
    raw = with_observer(scene_dict(width=320, height=180), title="the class's view")
    raw["cameras"]["primary"]["title"] = "camera"
    job = make_job(raw=raw)
    texts = placed_texts(renderer.render_frame(job, 0))
    assert any(t.startswith("camera") for t in texts["primary"]), texts
    assert any(t.startswith("the class's view") for t in texts["observer"]), texts
    assert not any(t.startswith("observer") for t in texts["observer"]), texts


@pytest.mark.parametrize("title", ["", "two\nlines", "x" * 81])
def test_a_title_is_one_line_of_printable_text(make_job, title):
    raw = with_observer(scene_dict(), title=title)
    with pytest.raises(ConfigError, match=r"cameras\.observer\.title"):
        make_job(raw=raw)


def oblique_factor_sweep(**figure):
    """O = 1 throughout, the oblique factor swept 1 -> 0: only figure.frames tells the frames apart."""
    raw = scene_dict(objects=[{"shape": "box", "size": [1, 1, 1], "center": [0, 0, 0], "color": [0.8, 0.3, 0.2]}],
                     camera={"eye": [0, 0, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30, "O": 1.0,
                             "projection": {"oblique": {"angle": 45, "factor": 1.0}}},
                     width=96, height=64, frames=5,
                     vary={"cameras.primary.projection.oblique.factor": {"from": 1.0, "to": 0.0}},
                     figure={"caption": "frame {frame}", **figure})
    return raw


def test_figure_frames_shows_the_frames_asked_for(tmp_path):
    job = job_from_dict(oblique_factor_sweep(frames=[0, 2, 4]), tmp_path / "out")
    cells = [c for c, _, _ in figure_mod.figure_configs(job)]
    factors = [c.cameras["primary"].projection.oblique.factor for c in cells]
    assert factors == pytest.approx([1.0, 0.5, 0.0])  # the sweep's frames 0, 2 and 4
    record = figure_mod.render_figure(job).record
    assert [c["frame"] for c in record["cells"]] == [0, 2, 4]
    assert [c["u"] for c in record["cells"]] == pytest.approx([0.0, 0.5, 1.0])


@pytest.mark.parametrize("figure, key", [({"frames": [0, 5]}, "figure.frames"),
                                         ({"frames": [0], "O": [0.5]}, "figure"),
                                         ({}, "figure")])
def test_figure_frames_must_be_in_the_sweep_and_exclusive_with_O(tmp_path, figure, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        job_from_dict(oblique_factor_sweep(**figure), tmp_path / "out")


def sheet_texts(tmp_path, caption) -> list[str]:
    raw = scene_dict(width=160, height=90, figure={"O": [0.25, 0.75], "caption": caption, "vector": "svg",
                                                   "width": 800, "dpi": 96})
    job = job_from_dict(raw, tmp_path / caption.replace(" ", "_").replace("{", "").replace("}", ""))
    path = figure_mod.render_figure(job).path.with_suffix(".svg")
    return [t.text for t in ElementTree.parse(path).getroot().iter(SVG_TEXT)]


def test_a_caption_that_shows_O_takes_it_out_of_the_panels(tmp_path):
    texts = sheet_texts(tmp_path, "O = {O:.2f}")
    assert texts.count("O = 0.25") == 1 and texts.count("O = 0.75") == 1  # the captions, once each
    assert not any(t.startswith("O = 0.250") or t.startswith("O = 0.750") for t in texts)  # no panel repeats it
    texts = sheet_texts(tmp_path, "frame {frame}")
    assert "O = 0.250" in texts and "O = 0.750" in texts  # the caption does not show O: the panels do


def test_an_observer_whose_far_plane_cuts_the_view_volume_is_a_warning(make_job, caplog):
    raw = with_observer(scene_dict(), far=6)  # the primary's volume reaches 30 along its axis, 9 from the observer
    with caplog.at_level(logging.WARNING, logger="projrender"):
        make_job(raw=raw)
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("cameras.observer.far: 6 cuts")]
    assert len(lines) == 1 and "in 1 of 1 frames (0)" in lines[0], [r.getMessage() for r in caplog.records]
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="projrender"):
        make_job(raw=with_observer(scene_dict(), far=200))
    assert not [r for r in caplog.records if "cuts" in r.getMessage()]


def test_a_panel_that_shows_no_geometry_in_some_frames_is_one_warning(make_job, caplog):
    # the observer turns away from the sphere in the last two of four frames
    raw = with_observer(scene_dict(frames=4, vary={"cameras.observer.target": [[0, 0, 0], [0, 0, 0], [12, 3, 6],
                                                                                [12, 3, 6]]}))
    raw["overlay"] = {"view_volume": False, "rays": False, "virtual_eye": False, "image_plane": False}
    job = make_job(raw=raw)
    with caplog.at_level(logging.WARNING, logger="projrender"):
        batch_sweep.render_sweep(job)
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("panel observer shows no geometry")]
    assert lines == ["panel observer shows no geometry in 2 of 4 frames (2-3): the scene is outside its view or "
                     "beyond its far plane"], [r.getMessage() for r in caplog.records]


def luminance(linear_rgb) -> np.ndarray:
    """WCAG 2.1 relative luminance of linear RGB."""
    return np.asarray(linear_rgb, np.float64)[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def contrast(a, b) -> np.ndarray:
    la, lb = luminance(a), luminance(b)
    return (np.maximum(la, lb) + 0.05) / (np.minimum(la, lb) + 0.05)


def srgb_to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


@pytest.mark.parametrize("theme, background", [("light", [0.96, 0.96, 0.96]), ("dark", [0.05, 0.05, 0.06])])
def test_every_line_and_marker_reads_at_3_to_1_on_both_themes(make_job, monkeypatch, theme, background):
    # every stroke and disc the overlay asks the rasteriser for, translucent ones (the dashed extensions,
    # probes and misses) included, composited over the panel's background at full coverage
    drawn = []
    for name in ("draw_segments", "draw_discs"):
        original = getattr(raster, name)

        def spy(target, *args, _original=original, _name=name, **kw):
            colors = args[2] if _name == "draw_segments" else args[1]
            drawn.append((_name, np.atleast_2d(np.asarray(colors, np.float64))))
            return _original(target, *args, **kw)
        monkeypatch.setattr(raster, name, spy)
    raw = with_observer(scene_dict(width=320, height=180, theme=theme, overlay={
        "rays": {"grid": [4, 3], "color_by": "distance", "misses": True, "extend": True}}))
    raw["scene"]["background"] = background
    job = make_job(raw=raw)
    renderer.render_config(job, job.frames[0], 0)
    under = srgb_to_linear(background)
    assert {n for n, _ in drawn} == {"draw_segments", "draw_discs"} and len(drawn) >= 8, [(n, c.shape) for n, c in drawn]
    for name, colors in drawn:
        alpha = colors[:, 3:4] if colors.shape[1] == 4 else np.ones((len(colors), 1))
        seen = alpha * colors[:, :3] + (1 - alpha) * under  # in linear light, as the rasteriser blends
        worst = contrast(seen, under).min()
        assert worst >= NON_TEXT_CONTRAST - 1e-6, (name, colors[np.argmin(contrast(seen, under))], theme)


@pytest.mark.parametrize("theme, background", [("light", [0.96, 0.96, 0.96]), ("dark", [0.05, 0.05, 0.06])])
def test_the_legend_bar_in_the_strip_reads_on_both_themes(make_job, theme, background):
    raw = with_observer(scene_dict(width=200, height=112, theme=theme, overlay={
        "rays": {"grid": [4, 3], "color_by": "distance"}}))
    raw["scene"]["background"] = background
    raw["scene"]["objects"].append({"shape": "box", "size": [40, 40, 0.2], "center": [0, 0, -6],
                                    "color": [0.5, 0.3, 0.2]})  # geometry in every corner: labels to the strip
    job = make_job(raw=raw)
    frame = renderer.render_frame(job, 0)
    placed = {p.label.kind: p for p in frame.layout["strip"].placed}
    assert "legend" in placed, frame.layout["strip"].dropped
    x0, y0, x1, y1 = placed["legend"].box
    strip = frame.image[-frame.strip[1]:]  # (recorder, height): the strip under the panels
    box = strip[y0:y1, x0:x1].reshape(-1, 3)
    ratio = contrast(box, srgb_to_linear(background))
    # the colour bar: at least a third of the box long and six rows high, at 3:1 or more
    assert (ratio >= NON_TEXT_CONTRAST).sum() >= (x1 - x0) * 2, (theme, float(ratio.max()))


def test_the_ndc_and_depth_panels_take_a_title_too(make_job, monkeypatch):
    from matplotlib.axes import Axes

    titles = []
    original = Axes.set_title

    def set_title(ax, text, *args, **kw):
        titles.append(text)
        return original(ax, text, *args, **kw)
    monkeypatch.setattr(Axes, "set_title", set_title)
    raw = scene_dict(width=320, height=180, panels=["primary", "ndc", "depth"],
                     ndc_panel={"title": "the unit cube"}, depth_panel={"title": "where depth goes"})
    job = make_job(raw=raw)
    frame = renderer.render_config(job, job.frames[0], 0)
    assert any(t.startswith("the unit cube") for t in placed_texts(frame)["ndc"]), placed_texts(frame)
    assert titles and set(titles) == {"where depth goes"}  # the chart's own title (matplotlib draws it)
