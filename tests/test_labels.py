"""Panel text: one layout solver (no overlaps, nothing lost), WCAG contrast
measured on the final pixels, themes, and the legend's ticks."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import ROOT, scene_dict
from projrender import errors
from projrender.batch import sweep as batch_sweep
from projrender.drawing import labels, text
from projrender.maths import spaces
from projrender.output import images
from projrender.pipeline import jobs, renderer
from projrender.schema import config as schema, theme

CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
SIZES = [(320, 180), (640, 360), (1920, 1080)]


def example_job(path: Path, width: int, height: int, tmp_path, frames: int = 2):
    raw = yaml.safe_load(path.read_text())
    raw["image"] = {**raw.get("image", {}), "width": width, "height": height, "samples": 1}
    raw.setdefault("sweep", {})["frames"] = frames
    raw.pop("figure", None)
    return jobs.job_from_dict(raw, tmp_path / "out", base_dir=ROOT, source=path.name)


def check_layout(frame: renderer.Frame, width: int, height: int) -> int:
    """Assert the layout records of every panel of ``frame``: boxes inside the
    panel, no two overlapping, none on an obstacle (the virtual-eye marker or
    arrow) or on the marker a placed label names, every glyph inside its
    box, no two backdrops of one label overlapping. Returns the number of
    boxes checked."""
    count = 0
    for name, layout in frame.layout.items():
        boxes = [tuple(r["box"]) for r in layout.records]
        assert boxes == layout.boxes(), name  # every placed label was drawn where it was placed
        # the label strip spans the frame under the panels, at its own height
        w, h = (frame.image.shape[1], frame.strip[1]) if name == "strip" else (width, height)
        for i, a in enumerate(boxes):
            assert 0 <= a[0] < a[2] <= w and 0 <= a[1] < a[3] <= h, (name, a)
            for b in boxes[i + 1:]:
                assert not labels.overlaps(a, b), (name, a, b)
            for b in layout.obstacles:
                assert not labels.overlaps(a, b), (name, "obstacle", a, b)
            for p in layout.placed:
                for keep in p.label.keep_out:
                    assert not labels.overlaps(a, keep), (name, "covers a marker", a, keep)
        for r in layout.records:
            backdrops = sorted({tuple(t["backdrop"]) for t in r["texts"]})
            for i, a in enumerate(backdrops):  # texts on their own backdrops (legend ticks) keep apart too
                assert all(not labels.overlaps(a, b) for b in backdrops[i + 1:]), (name, r["kind"], backdrops)
            for t in r["texts"]:
                x0, y0, x1, y1 = text.text_extent(t["text"], t["size"], t["font"])
                ox, oy = t["origin"]
                box = r["box"]
                assert box[0] <= ox + x0 and ox + x1 <= box[2] and box[1] <= oy + y0 and oy + y1 <= box[3]
        count += len(boxes)
    return count


@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_no_two_text_boxes_overlap_in_any_example_config(path, size, tmp_path):
    """First and last frame of a two-frame sweep (at 1920x1080 only the last,
    where O is largest), from the renderer's own layout records."""
    w, h = size
    job = example_job(path, w, h, tmp_path)
    frames = (1,) if w >= 1920 else (0, 1)
    checked = sum(check_layout(renderer.render_frame(job, k), w, h) for k in frames)
    if job.config.overlay.labels.titles:
        assert checked >= len(frames)  # at least the titles were placed


OBJECTS = [
    {"shape": "sphere", "radius": 1.0, "center": [0, 0.5, 0], "color": [0.9, 0.4, 0.2]},
    {"shape": "box", "size": 1.0, "center": [1.8, 0.5, -2.5], "color": [0.2, 0.5, 0.9]},
    {"shape": "plane", "size": [20, 20], "center": [0, -0.5, -2], "color": [0.5, 0.5, 0.5]},
]
CAMERAS = {"primary": {"eye": [0, 1.0, 6], "target": [0, 0.5, 0], "fov_y": 40, "near": 1.0, "far": 20, "O": 0.4},
           "observer": {"eye": [9, 5, 8], "target": [0, 0.5, 1], "fov_y": 50, "near": 0.5, "far": 60}}


def labelled_raw(background=None, theme=None, width=320, height=180, frames=1, **over):
    raw = scene_dict(OBJECTS, width=width, height=height, panels=["primary", "observer"], frames=frames,
                     vary={"cameras.primary.O": [0.4, 1.0]} if frames > 1 else None)
    raw["cameras"] = CAMERAS
    if background is None:
        raw["scene"].pop("background")
    else:
        raw["scene"]["background"] = background
    if theme is not None:
        raw["theme"] = theme
    raw["overlay"] = {"rays": {"grid": [5, 3], "labels": True, "color_by": "distance"} | over}
    return raw


def final_linear(panel: np.ndarray) -> np.ndarray:
    """A panel as written (8-bit sRGB, per pixel as in the frame), decoded back to linear light."""
    return spaces.srgb_to_linear(images.encode_srgb(panel, 8) / 255.0)


#: Glyph pixels within this coverage of the peak count as the text's own colour.
CORE_COVERAGE = 0.02


def measured_contrasts(frame: renderer.Frame):
    """(text, ratio, required) for every text of every panel.

    Measured on the final 8-bit pixels: the text's luminance is the median
    relative luminance (WCAG 2, linear sRGB) of the pixels its glyphs cover
    most (coverage within CORE_COVERAGE of the text's peak coverage: small
    sizes never cover a pixel fully, so these pixels are still partly
    background, which only lowers the ratio measured); what is behind it is every pixel of its
    backdrop box (the glyphs' box grown by the padding, the box the renderer
    composites under the text, clipped to the panel) that no glyph of that
    box touches, grown by one pixel; the ratio is the smallest WCAG ratio of
    the text against any of those pixels."""
    out = []
    for name, pixels in frame.panels.items():
        panel = final_linear(pixels)
        h, w = panel.shape[:2]
        for record in frame.layout[name].records:
            for bx in {tuple(t["backdrop"]) for t in record["texts"]}:
                x0, y0, x1, y1 = max(0, bx[0]), max(0, bx[1]), min(w, bx[2]), min(h, bx[3])
                ink = np.zeros((h, w), bool)
                group = [t for t in record["texts"] if tuple(t["backdrop"]) == bx]
                cores = []
                for t in group:
                    mask, dx, dy = text.text_mask(t["text"], t["size"], t["font"])
                    gx, gy = t["origin"][0] + dx, t["origin"][1] + dy
                    ys, xs = np.nonzero(mask > 0)
                    for oy in (-1, 0, 1):
                        for ox in (-1, 0, 1):
                            ink[np.clip(ys + gy + oy, 0, h - 1), np.clip(xs + gx + ox, 0, w - 1)] = True
                    cy, cx = np.nonzero(mask >= mask.max() - CORE_COVERAGE)
                    cores.append(labels.luminance(panel[cy + gy, cx + gx]))
                behind = labels.luminance(panel[y0:y1, x0:x1][~ink[y0:y1, x0:x1]])
                for t, core in zip(group, cores):
                    ratio = float(labels.contrast(np.median(core), behind).min())
                    out.append((t["text"], ratio, labels.required_contrast(t["size"], t["bold"])))
    return out


@pytest.mark.parametrize("theme", ["dark", "light"])
@pytest.mark.parametrize("background", [[1.0, 1.0, 1.0], [0.55, 0.55, 0.55], [0.02, 0.02, 0.03], None],
                         ids=["white", "grey", "black", "theme"])
def test_every_text_meets_the_wcag_ratio_on_the_final_pixels(make_job, background, theme):
    frame = renderer.render_frame(make_job(raw=labelled_raw(background, theme, width=480, height=270)), 0)
    found = measured_contrasts(frame)
    kinds = {r["kind"] for layout in frame.layout.values() for r in layout.records}
    assert {"title", "matrix", "legend", "virtual_eye", "ray"} <= kinds
    bad = [(text, round(ratio, 2), need) for text, ratio, need in found if ratio < need]
    assert not bad, bad


@pytest.mark.parametrize("theme", ["dark", "light"])
@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_every_text_meets_the_wcag_ratio_in_the_examples(path, theme, tmp_path):
    """Each example config's last frame at 320x180, its background the theme's."""
    raw = yaml.safe_load(path.read_text())
    raw["image"] = {"width": 320, "height": 180, "samples": 1}
    raw.setdefault("sweep", {})["frames"] = 2
    raw["scene"].pop("background", None)
    raw["theme"] = theme
    frame = renderer.render_frame(jobs.job_from_dict(raw, tmp_path / "out", base_dir=ROOT), 1)
    found = measured_contrasts(frame)
    assert found
    bad = [(text, round(ratio, 2), need) for text, ratio, need in found if ratio < need]
    assert not bad, bad


def test_the_matrix_backdrop_is_dark_on_a_white_scene(make_job):
    """The dark theme's matrix box over white: 0.55 opacity blended in linear
    light used to leave it light grey (sRGB 0.70); now at least the theme's
    matrix opacity, and whatever the contrast needs beyond it."""
    raw = labelled_raw([1.0, 1.0, 1.0], "dark", width=960, height=540)  # room for it in its panel
    frame = renderer.render_frame(make_job(raw=raw), 0)
    record = next(r for r in frame.layout["observer"].records if r["kind"] == "matrix")
    x0, y0, x1, y1 = record["box"]
    corner = images.encode_srgb(frame.panels["observer"], 8)[y0 + 1, x0 + 1]  # padding: no glyph there
    assert corner.max() < 0.45 * 255
    assert record["texts"][0]["opacity"] >= theme.THEMES["dark"]["matrix_opacity"]


def test_the_matrix_takes_the_corner_that_hides_the_least():
    cost = np.ones((100, 200))
    cost[60:, 150:] = 0.0  # only the bottom-right corner is empty
    label = labels.Label("matrix", "m", 40, 30, [], [(0, 0, 40, 30)], labels.corners(200, 100, 40, 30, 2),
                         by_cost=True)
    placed = labels.solve([label], 200, 100, cost=cost).placed
    assert placed[0].box == (158, 68, 198, 98)
    cost[:] = 0.0  # a tie: the first corner in the given order
    assert labels.solve([label], 200, 100, cost=cost).placed[0].box == (2, 2, 42, 32)
    cost[3:5, 3:5] = 1.0  # 4 of its 1200 pixels: within COST_TIE_SHARE, still a tie
    assert labels.solve([label], 200, 100, cost=cost).placed[0].box == (2, 2, 42, 32)
    cost[3:13, 3:13] = 1.0  # 100 pixels: it moves
    assert labels.solve([label], 200, 100, cost=cost).placed[0].box == (158, 2, 198, 32)


def test_the_main_labels_are_placed_together_not_first_come_first_served():
    """The small label's first place is the only place of the big one that
    follows it: taking it first-fit would drop the big one; the search moves
    the small one to its second place and places both."""
    small = labels.Label("virtual_eye", "v", 20, 10, [], [(0, 0, 20, 10)], [(0, 0), (0, 80)])
    big = labels.Label("matrix", "m", 100, 50, [], [(0, 0, 100, 50)], [(0, 0)])
    layout = labels.solve([small, big], 200, 100)
    assert not layout.dropped
    assert [p.box for p in layout.placed] == [(0, 80, 20, 90), (0, 0, 100, 50)]
    crowded = labels.solve([small, big, labels.Label("legend", "l", 30, 30, [], [(0, 0, 30, 30)], [(0, 0)])],
                           200, 100)
    assert crowded.dropped == [{"text": "l", "kind": "legend", "reason": "no free position"}]


def test_a_displaced_label_gets_a_leader_line_that_crosses_nothing():
    """Walls above, below and right of the marker take every near place; far
    out, the right-hand place is refused (its leader would cross the right
    wall) and the left one is taken, with a leader."""
    anchor, keep = (100.0, 100.0), (97, 97, 103, 103)
    walls = [(70, 86, 130, 96), (70, 104, 130, 114), (104, 96, 130, 104)]
    ray = labels.Label("ray", "1.00", 20, 10, [], [(0, 0, 20, 10)], labels.around(keep, 20, 10, (1, 30)),
                       anchor=anchor, keep_out=[keep], leader_from=8)
    layout = labels.solve([ray], 200, 200, obstacles=walls)
    assert not layout.dropped
    placed = layout.placed[0]
    assert placed.box == (47, 95, 67, 105) and placed.leader == (anchor, (67, 100.0))
    assert not any(labels.segment_crosses(*placed.leader, w) for w in walls)
    without_leaders = labels.Label("ray", "1.00", 20, 10, [], [(0, 0, 20, 10)], labels.around(keep, 20, 10, (1,)),
                                   anchor=anchor, keep_out=[keep])
    assert labels.solve([without_leaders], 200, 200, obstacles=walls).dropped[0]["reason"] == "no free position"


def test_dropped_labels_are_reported_in_the_sidecar_and_the_manifest(make_job):
    """A dense grid of ray labels at 320x180 cannot all be placed: each hit
    ray's label is placed or listed as dropped, with a reason, never lost."""
    job = make_job(raw=labelled_raw(width=320, height=180, frames=2, grid=[12, 8]))
    summary = batch_sweep.render_sweep(job)
    manifest = json.loads(summary.manifest.read_text())
    for entry in manifest["frames"]:
        dropped = entry["dropped_labels"]
        side = json.loads((summary.out_dir / entry["files"]["sidecar"]).read_text())
        assert side["dropped_labels"] == dropped
        rays = [d for d in dropped.get("observer", []) if d["kind"] == "ray"]
        assert rays and all(d["reason"] and d["text"] for d in rays)
        frame = renderer.render_frame(job, entry["index"])
        placed = [r for r in frame.layout["observer"].records if r["kind"] == "ray"]
        hits = sum(r["hit"] is not None for r in side["rays"])
        assert len(placed) + len(rays) == hits


def test_ray_labels_are_taken_in_an_even_spread():
    xs, ys = np.meshgrid(np.arange(9) * 10.0, np.arange(5) * 10.0)
    points = np.column_stack([xs.ravel(), ys.ravel()])
    order = labels.spread_order(np.vstack([points, [[np.nan, 0.0]]]))
    assert sorted(order) == list(range(45))  # every finite point once, the NaN left out
    first = points[order[:5]]
    gaps = [np.hypot(*(a - b)) for i, a in enumerate(first) for b in first[i + 1:]]
    assert min(gaps) >= 40.0  # the centre and the four corners; in index order the first five are 10 apart


@pytest.mark.parametrize("lo,hi,expected", [(2.5, 5.3, [3, 4, 5]), (1.0, 7.7, [2, 4, 6]),
                                            (-1.0, 1.0, [-1, -0.5, 0, 0.5, 1]), (0.12, 0.19, [0.12, 0.14, 0.16, 0.18]),
                                            (100.0, 1000.0, [200, 400, 600, 800, 1000])])
def test_nice_ticks(lo, hi, expected):
    ticks = labels.nice_ticks(lo, hi)
    np.testing.assert_allclose(ticks, expected)
    assert 3 <= len(ticks) <= 5


@pytest.mark.parametrize("color_by,unit", [("distance", "distance (scene units)"), ("ndc-depth", "z_n (no unit)")])
def test_the_legend_shows_ticks_and_the_unit(make_job, color_by, unit):
    raw = labelled_raw(None, None, width=640, height=360, color_by=color_by, labels=False)
    frame = renderer.render_frame(make_job(raw=raw), 0)
    legend = next(r for r in frame.layout["observer"].records if r["kind"] == "legend")
    texts = [t["text"] for t in legend["texts"]]
    assert texts[-1] == unit
    values = [float(t) for t in texts[:-1]]
    assert 3 <= len(values) <= 5
    step = np.diff(values)
    np.testing.assert_allclose(step, step[0])  # evenly spaced round values, bottom up
    assert step[0] > 0
    mantissa = abs(step[0]) / 10 ** np.floor(np.log10(abs(step[0])))
    assert min(abs(mantissa - m) for m in labels.NICE_STEPS) < 1e-9


def test_backdrop_opacity_is_the_least_that_reaches_the_ratio():
    rng = np.random.default_rng(3)
    for _ in range(200):
        under = rng.random(50)
        text, backdrop = (rng.random(), rng.random())
        ratio = rng.uniform(3.0, 5.0)
        a = labels.backdrop_opacity(under, text, backdrop, ratio)
        if not np.isfinite(a):
            assert labels.contrast(text, backdrop) < ratio
            continue
        assert labels.contrast(text, under * (1 - a) + backdrop * a).min() >= ratio * (1 - 1e-9)
        if a > 0.01:
            assert labels.contrast(text, under * (1 - a + 0.01) + backdrop * (a - 0.01)).min() < ratio


def test_themes_set_the_defaults_and_every_colour_stays_settable():
    base = {"cameras": {"primary": {"eye": [0, 0, 5], "target": [0, 0, 0]}}}
    light = schema.validate(base | {"theme": "light"})
    assert light.scene.background == theme.THEMES["light"]["background"]
    assert light.overlay.rays.color == theme.THEMES["light"]["rays"]
    assert light.overlay.view_volume.color == theme.THEMES["light"]["view_volume"]
    dark = schema.validate(base)
    assert dark.theme.name == "dark" and dark.scene.background == theme.THEMES["dark"]["background"]
    own = schema.validate(base | {"theme": {"name": "light", "text": [0.2, 0.0, 0.0]},
                                  "scene": {"background": [0.1, 0.1, 0.1]},
                                  "overlay": {"rays": {"color": [0, 1, 0]}}})
    assert own.theme.text == (0.2, 0.0, 0.0) and own.theme.backdrop == theme.THEMES["light"]["backdrop"]
    assert own.scene.background == (0.1, 0.1, 0.1) and own.overlay.rays.color == (0, 1, 0)
    with pytest.raises(errors.ConfigError, match=r"^theme\.name: .*'pink'$"):
        schema.validate(base | {"theme": "pink"})
    with pytest.raises(errors.ConfigError, match=r"^theme: unknown key 'txt'; did you mean 'text'\?$"):
        schema.validate(base | {"theme": {"txt": [1, 1, 1]}})


def test_the_light_theme_draws_dark_text(make_job):
    frame = renderer.render_frame(make_job(raw=labelled_raw(None, "light")), 0)
    title = next(r for r in frame.layout["primary"].records if r["kind"] == "title")
    assert labels.luminance(title["texts"][0]["color"]) < 0.05
    assert np.allclose(frame.panels["primary"][0, 0], spaces.srgb_to_linear(theme.THEMES["light"]["background"]),
                       atol=1e-6)


@pytest.mark.parametrize("size", [(320, 180), (480, 270)], ids=["320x180", "480x270"])
@pytest.mark.parametrize("name", ["oblique", "views", "transition"])
def test_the_virtual_eye_label_and_the_matrix_both_find_a_place(name, size, tmp_path):
    """What lecturers saw: "virtual eye: at infinity" and its arrow over the
    P(O) matrix in the observer panels at 320x180 and 480x270 (and the
    oblique lesson at O = 1, its last frame). Both are placed, apart, and
    neither on the arrow."""
    job = example_job(ROOT / "configs" / f"{name}.yaml", *size, tmp_path)
    frame = renderer.render_frame(job, 1)
    layout = frame.layout["observer"]
    strip = frame.layout.get("strip")  # where the plan moves a matrix that would hide too much of a panel
    kinds = [r["kind"] for r in layout.records + (strip.records if strip else [])]
    assert "virtual_eye" in kinds and "matrix" in kinds, layout.dropped
    assert not [d for d in layout.dropped + (strip.dropped if strip else []) if d["kind"] != "ray"]
    check_layout(frame, *size)
