"""Slides and print: figure sheets at a target aspect, physical sizes, readable text."""

import json
import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import scene_dict
from projrender import errors
from projrender.batch import sweep as batch_sweep
from projrender.drawing import arrange, text
from projrender.maths import spaces
from projrender.output import images
from projrender.overlay import colours as colours_mod, rays as rays_mod, volume
from projrender.pipeline import jobs, records as frame_records, renderer, write as frame_write
from projrender.products import figure as figure_mod
from projrender.schema import config as schema, figure as schema_figure

OBJECTS = [{"shape": "sphere", "radius": 1.0, "center": [0, 0.3, 0], "color": [0.9, 0.5, 0.3]},
           {"shape": "plane", "size": [12, 12], "center": [0, -0.7, -1], "color": [0.5, 0.5, 0.5]}]
PRIMARY = {"eye": [0, 0.5, 4], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30}
OBSERVER = {"eye": [7, 4, 7], "target": [0, 0, 1], "fov_y": 40}


def figure_raw(figure, width=96, height=54, panels=("primary", "observer"), layout="row"):
    raw = scene_dict(OBJECTS, PRIMARY, width=width, height=height, frames=3,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}}, panels=list(panels), layout=layout,
                     figure=figure)
    raw["cameras"]["observer"] = OBSERVER
    raw["overlay"] = {"rays": {"grid": [3, 2]}}
    return raw


def plan_of(figure, **kw):
    return arrange.figure_plan(schema.validate(figure_raw(figure, **kw)))


#: Frames of every shape the examples have: a 2-panel row (32:9), one 16:9
#: panel, a 2x2 grid, and the main job's 1920x540 row.
FRAMES = [dict(width=96, height=54), dict(width=160, height=90, panels=("primary",)),
          dict(width=64, height=36, panels=("primary", "observer", "ndc", "depth"), layout="grid"),
          dict(width=960, height=540)]


@pytest.mark.parametrize("frame", range(len(FRAMES)))
@pytest.mark.parametrize("width", [None, "13.33in"])
def test_sheet_fits_16_9_for_2_to_12_cells(frame, width):
    for n in range(2, 13):
        fig = {"O": [i / (n - 1) for i in range(n)], "width": width, "dpi": 150}
        layout = plan_of(fig, **FRAMES[frame]).layout
        # exactly 16:9 up to the rounding of one pixel
        assert abs(layout.width / layout.height - 16 / 9) <= 16 / 9 / layout.height, (n, layout)
        if width is not None:
            assert (layout.width, layout.height) == (2000, 1125)
        h, w = layout.cell
        boxes = [(x, y, x + w, y + h + layout.label_strip + layout.strip) for x, y in layout.origins]
        for i, (x0, y0, x1, y1) in enumerate(boxes):
            assert 0 <= x0 and 0 <= y0 and x1 <= layout.width and y1 <= layout.height, (n, i, layout)
            for b in boxes[:i]:
                assert not (x0 < b[2] and b[0] < x1 and y0 < b[3] and b[1] < y1), (n, i)
        # the frames fill the sheet: no 3858x386 strip padded with black
        filled = n * w * (h + layout.label_strip + layout.strip) / (layout.width * layout.height)
        assert filled > 0.3, (n, layout)


def assert_sound(layout, aspect):
    """The sheet has the aspect to a pixel, and its cells (with their caption
    strips) lie inside it without overlapping."""
    assert abs(layout.width / layout.height - aspect) <= aspect / layout.height + 1 / layout.height
    h, w = layout.cell
    boxes = [(x, y, x + w, y + h + layout.label_strip + layout.strip) for x, y in layout.origins]
    for i, (x0, y0, x1, y1) in enumerate(boxes):
        assert 0 <= x0 and 0 <= y0 and x1 <= layout.width and y1 <= layout.height, (i, layout)
        for b in boxes[:i]:
            assert not (x0 < b[2] and b[0] < x1 and y0 < b[3] and b[1] < y1), i


@settings(max_examples=150)
@given(n=st.integers(1, 16), width=st.integers(16, 400), height=st.integers(16, 300), panels=st.integers(1, 4),
       layout=st.sampled_from(["row", "column", "grid"]), aspect=st.sampled_from(["16:9", "4:3", "1:1", "3:4", 2.39]),
       sheet=st.one_of(st.none(), st.integers(100, 3000)), columns=st.one_of(st.none(), st.integers(1, 6)))
def test_any_sheet_is_sound(n, width, height, panels, layout, aspect, sheet, columns):
    raw = figure_raw({"O": [i / max(n - 1, 1) for i in range(n)], "width": sheet, "aspect": aspect,
                      "columns": columns}, width=width, height=height,
                     panels=("primary", "observer", "ndc", "depth")[:panels], layout=layout)
    cfg = schema.validate(raw)
    try:
        plan = arrange.figure_plan(cfg)
    except arrange.FigureTooSmall:
        assert sheet is not None
        return
    assert_sound(plan.layout, cfg.figure.aspect_ratio)
    # unreachable (e.g. 14 rows in a column): the strips alone outgrow 40 captions
    assert plan.layout.caption_px >= plan.readable_px or not plan.reachable
    assert plan.reachable or sheet is None and (plan.layout.rows >= 14 or plan.layout.columns >= 4)
    assert plan.text_px >= text.MIN_TEXT_PX


def test_a_row_of_wide_frames_is_not_a_thin_strip():
    """The issue's case: three 1920x540 frames came out 3858x386."""
    layout = plan_of({"O": [0, 0.5, 1]}, width=960, height=540).layout
    assert layout.rows >= 2 and layout.columns * layout.rows >= 3
    assert layout.width / layout.height == pytest.approx(16 / 9, rel=1e-3)


@pytest.mark.parametrize("length,px", [("13.33in", 2000), ("33.87cm", 2000), ("338.7mm", 2000),
                                       ("960pt", 2000), ("2000px", 2000), (2000, 2000), ("6.5in", 975)])
def test_physical_width_is_inches_times_dpi(length, px):
    assert schema_figure.FigureConfig(O=[0], width=length, dpi=150).width_px == px


@pytest.mark.parametrize("bad", ["13 furlongs", "-3in", "in", True, "0px", "20px"])
def test_bad_widths_are_config_errors(bad):
    with pytest.raises(errors.ConfigError) as err:
        schema.validate(figure_raw({"O": [0], "width": bad}))
    assert "figure.width: " in str(err.value)


@pytest.mark.parametrize("figure", [{"O": [i / 39 for i in range(40)], "width": "100px"},
                                    {"O": [0, 1], "width": "2in", "dpi": 72, "caption_size": "60pt"}])
def test_a_sheet_without_room_for_its_frames_is_a_config_error(figure, tmp_path):
    with pytest.raises(errors.ConfigError, match=r"figure\.width: .* px panels for \d+ frames; give a larger width"):
        jobs.job_from_dict(figure_raw(figure), tmp_path)


def test_rendered_sheet_has_the_width_and_dpi(tmp_path):
    job = jobs.job_from_dict(figure_raw({"O": [0, 1], "width": "4in", "dpi": 64, "caption_size": "9pt"}),
                                 tmp_path)
    sheet, spec = images.read_image(figure_mod.render_figure(job).path)
    assert sheet.shape[1] == 4 * 64 and sheet.shape[0] == 144
    assert spec.getattribute("XResolution") == 64 and spec.getattribute("ResolutionUnit") == "inch"


def ink_rows(coverage: np.ndarray) -> int:
    rows = np.flatnonzero(coverage.max(axis=1) > 0.5)
    return int(rows[-1] - rows[0] + 1) if len(rows) else 0


def test_caption_text_height_is_points_times_dpi_over_72(tmp_path):
    figure = {"O": [0, 1], "width": "8in", "dpi": 96, "caption_size": "30pt", "caption": "O = {O:.2f}"}
    job = jobs.job_from_dict(figure_raw(figure), tmp_path)
    plan = arrange.figure_plan(job.config)
    assert plan.layout.caption_px == 30 * 96 / 72 == 40
    sheet, _ = images.read_image(figure_mod.render_figure(job).path)
    x, y = arrange.figure_cell_origin(0, plan.layout)
    h, w = plan.layout.cell
    top = y + h + plan.layout.label_strip  # under the frame and its matrix
    strip = spaces.srgb_to_linear(sheet[top:top + plan.layout.strip, x:x + w, 1] / 255.0)
    colours = colours_mod.theme_colours(job.config.theme)
    bg, ink = float(colours.figure_background[1]), float(colours.text[1])
    coverage = (strip - bg) / (ink - bg)  # the caption is the theme's text over its background in linear light
    measured = ink_rows(coverage)
    mask, _, _ = text.text_mask("O = 0.00", 40)
    assert abs(measured - ink_rows(mask)) <= 1
    assert abs(measured - ink_rows(text.text_mask("O = 0.00", 30)[0])) > 3  # points were converted
    assert 0.6 * 40 <= measured <= 0.85 * 40  # the cap height of a 40 px font


def test_text_defaults_to_the_readable_minimum():
    """A sheet of a stated width is read at that size: its text defaults to
    min_text (7 pt) at the sheet's dpi; a sheet of frames at their own size
    fills the screen: 1/40 of its height, if that is more."""
    for n in (2, 5, 12):
        plan = plan_of({"O": [i / (n - 1) for i in range(n)], "width": "13.33in", "dpi": 150})
        assert plan.readable_px == plan.least_px == math.ceil(7 * 150 / 72) == 15
        assert plan.layout.caption_px == 15
    plan = plan_of({"O": [0, 1], "width": "13.33in", "dpi": 150, "text_size": "20pt"})
    assert plan.text_px == round(20 * 150 / 72)
    plan = plan_of({"O": [0, 0.5, 1], "dpi": 150}, width=960, height=540)
    assert plan.readable_px == max(15, math.ceil(plan.layout.height * arrange.MIN_TEXT_SHARE)) > 15


def test_text_below_the_readable_minimum_is_a_warning(tmp_path, caplog):
    job = jobs.job_from_dict(figure_raw({"O": [0, 1], "width": "4in", "dpi": 72, "caption_size": "2pt"}),
                                 tmp_path)
    with caplog.at_level(logging.WARNING, logger="projrender"):
        logging.getLogger("projrender").propagate = True
        figure_mod.render_figure(job)
    assert any(r.getMessage().startswith("figure: captions drawn at 2 px (2.0 pt), below the readable 11 px (11.0 pt")
               for r in caplog.records), [r.getMessage() for r in caplog.records]


# ------------------------------------------------------------------ colour range


def coloured_job(tmp_path, frames=4, **rays):
    raw = scene_dict(OBJECTS, PRIMARY, width=96, height=54, frames=frames,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}}, panels=["primary", "observer"])
    raw["cameras"]["observer"] = OBSERVER
    raw["overlay"] = {"rays": dict({"grid": [6, 4], "color_by": "distance", "colormap": "viridis",
                                    "marker_radius": 3}, **rays)}
    return jobs.job_from_dict(raw, tmp_path)


def test_ray_colour_range_is_the_sweeps_robust_percentiles(tmp_path):
    job = coloured_job(tmp_path)
    batch_sweep.render_sweep(job)
    sidecars = [json.loads((tmp_path / frame_records.frame_files(job.config, len(job.frames), k)["sidecar"]).read_text()) for k in range(4)]
    pooled = [r["distance"] for s in sidecars for r in s["rays"] if r["distance"] is not None]
    expected = np.percentile(pooled, colours_mod.RANGE_PERCENTILES)
    for s in sidecars:  # one scale for the whole sweep: no flicker
        assert s["color"]["by"] == "distance"
        np.testing.assert_allclose(s["color"]["range"], expected, rtol=1e-12)
    # narrower than the scene's bounds seen from the camera (what it was)
    cam = frame_records.frame_cameras(job.frames[0])["primary"]
    bounds_lo, bounds_hi = colours_mod.value_range(cam, *job.bounds, "distance")
    assert expected[1] - expected[0] < 0.8 * (bounds_hi - bounds_lo)
    # the pixels use it: a sampled pixel on the primary panel shows the colormap at its ray's value
    # (where no text box of the panel covers it)
    frame, _ = images.read_image(tmp_path / frame_records.frame_files(job.config, len(job.frames), 2)["frame"])
    boxes = [r["box"] for r in renderer.render_frame(job, 2).layout["primary"].records]
    # the scale runs over the stretch of viridis that has 3:1 contrast against the (dark) background:
    # found here by scanning matplotlib's viridis with WCAG's formula
    from matplotlib import colormaps
    bg = spaces.srgb_to_linear(np.asarray(job.config.scene.background, float)) @ [0.2126, 0.7152, 0.0722]
    us = np.linspace(0, 1, 256)
    ys = spaces.srgb_to_linear(colormaps["viridis"](us)[:, :3]) @ [0.2126, 0.7152, 0.0722]
    readable = us[(np.maximum(ys, bg) + 0.05) / (np.minimum(ys, bg) + 0.05) >= 3.0]
    a, b = readable.min(), readable.max()  # one stretch: viridis' luminance rises along it
    assert sidecars[2]["color"]["colormap_stretch"] == pytest.approx([a, b])
    shown = 0
    for r in sidecars[2]["rays"]:
        x, y = r["pixel"]
        if r["distance"] is None or any(b[0] <= x <= b[2] and b[1] <= y <= b[3] for b in boxes):
            continue
        shown += 1
        u = np.clip((r["distance"] - expected[0]) / (expected[1] - expected[0]), 0, 1)
        want = spaces.srgb_to_linear(colormaps["viridis"](a + u * (b - a))[:3])
        col, row = (int(v) for v in r["pixel"])
        got = spaces.srgb_to_linear(frame[row, col, :3] / 255.0)
        np.testing.assert_allclose(got, want, atol=0.02)
    assert shown >= 10


def test_a_given_range_is_kept(tmp_path):
    job = coloured_job(tmp_path, frames=2, range=[1.0, 9.0])
    frame_write.write_frame(job, renderer.render_frame(job, 1))
    sidecar = json.loads((tmp_path / frame_records.frame_files(job.config, len(job.frames), 1)["sidecar"]).read_text())
    assert sidecar["color"]["range"] == [1.0, 9.0] and sidecar["color"]["range_from"] == "overlay.rays.range"


def test_sampled_range_edge_cases():
    assert colours_mod.sampled_range(np.array([np.nan, np.inf]), (1.0, 2.0)) == (1.0, 2.0)
    lo, hi = colours_mod.sampled_range(np.full(5, 3.0), (1.0, 2.0))
    assert lo < 3.0 < hi and hi - lo < 1e-4
    values = np.concatenate([np.linspace(2.5, 5.3, 98), [1.0, 7.7]])  # two outliers do not set the scale
    lo, hi = colours_mod.sampled_range(values, (0.0, 1.0))
    assert 2.5 <= lo < 2.6 and 5.2 < hi <= 5.3


# ------------------------------------------------------------------ dashed extensions

SIDE_OBJECTS = [{"shape": "plane", "size": [30, 60], "center": [0, 0, -10], "color": [0.42, 0.44, 0.46]},
                {"shape": "sphere", "radius": 0.8, "center": [0, 0.8, 0], "color": [0.9, 0.5, 0.3]},
                {"shape": "box", "size": 0.9, "center": [1.0, 0.45, -4], "color": [0.35, 0.75, 0.4]}]


def side_view(make_job, extend: bool):
    """The main job's camera at O = 0.35 with dense rays, seen from the side."""
    raw = scene_dict(SIDE_OBJECTS, {"eye": [0, 2.2, 7], "target": [0, 0.8, 0], "fov_y": 40, "near": 1.5,
                                    "far": 40, "O": 0.35}, width=480, height=270, panels=["observer"])
    raw["cameras"]["observer"] = {"eye": [18, 3, 6], "target": [0, 1.5, 6], "fov_y": 50, "near": 0.5, "far": 200}
    raw["overlay"] = {"rays": {"grid": [11, 6], "extend": extend}, "labels": False, "virtual_eye": False}
    return renderer.render_frame(make_job(raw=raw), 0)


def test_dashed_extensions_stay_apart_where_they_converge(make_job):
    with_, without = side_view(make_job, True), side_view(make_job, False)
    ink = np.abs(with_.panels["observer"] - without.panels["observer"]).max(axis=-1)  # what the extensions add
    observer, primary = with_.cameras["observer"], with_.cameras["primary"]
    near_centre = volume.near_plane_quad(primary)[0].mean(axis=0)
    cop, near = observer.project(np.array([primary.center_of_projection(), near_centre]))
    length = np.hypot(*(near - cop))
    rows, cols = np.mgrid[:ink.shape[0], :ink.shape[1]] + 0.5

    def around(point, share):
        return ink[np.hypot(cols - point[0], rows - point[1]) < share * length]

    # near the centre of projection: a few faint lines, not a solid band (it was 0.07, with 11% of it saturated)
    assert around(cop, 0.2).mean() < 0.03 and (around(cop, 0.2) > 0.3).mean() < 0.03
    # but they are there, between the near plane and the centre
    assert around(cop + 0.75 * (near - cop), 0.15).max() > 0.3


@pytest.mark.parametrize("grid,count", [((11, 6), 15), ((16, 9), 15), ((3, 2), 6), ((1, 1), 1), ((40, 1), 5)])
def test_extension_lattice(grid, count):
    nx, ny = grid
    pick = rays_mod.extension_rays(grid).reshape(ny, nx)
    assert pick.sum() == count
    assert pick[0, 0] and pick[0, -1] and pick[-1, 0] and pick[-1, -1]  # the corners frame the cone


# ------------------------------------------------------------------ GIF


def test_the_summary_says_the_gif_is_a_preview_and_its_text_size(tmp_path, cli_env):
    import subprocess

    import yaml

    raw = figure_raw({"O": [0]})
    raw.pop("figure")
    raw["sweep"]["frames"] = 2
    raw["output"] = {"animation": ["gif"], "gif_width": 64}
    path = tmp_path / "gif.yaml"
    path.write_text(yaml.safe_dump(raw))
    r = subprocess.run([*cli_env, "render", str(path), "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    gif_line = next(line for line in r.stdout.splitlines() if line.startswith("gif:"))
    text_px = text.text_size_px(54) * 64 / (2 * 96)  # the frames' text, scaled with them
    assert "(64x" in gif_line and f"a preview: text {text_px:.0f} px high" in gif_line


def test_a_light_theme_sheet_is_white_with_dark_captions(tmp_path):
    raw = figure_raw({"O": [0, 1], "width": "6in", "dpi": 96, "caption": "O = {O:.2f}"})
    raw["theme"] = "light"
    job = jobs.job_from_dict(raw, tmp_path)
    sheet, _ = images.read_image(figure_mod.render_figure(job).path)
    plan = arrange.figure_plan(job.config)
    x, y = arrange.figure_cell_origin(0, plan.layout)
    h, w = plan.layout.cell
    assert (sheet[0, 0, :3] >= 250).all()  # the light theme's figure background
    strip = sheet[y + h:y + h + plan.layout.strip, x:x + w, :3]
    assert strip.min() < 120 and np.median(strip) >= 250  # dark caption ink on white
