"""Labels that keep still and never hide the lesson.

The corner plan is checked on masks drawn by hand (where the answer can be
read off), then on whole sweeps rendered as the batch renders them: every
frame, each label's corner counted (at most one move over the sweep), and
each frame rendered again without its labels to measure what they hide.
"""

import logging
import re
from xml.etree import ElementTree

import numpy as np
import pytest

from conftest import scene_dict
from projrender.drawing import labelplan
from projrender.maths import spaces
from projrender.pipeline import renderer
from projrender.pipeline.jobs import job_from_dict
from projrender.products import figure as figure_mod

#: A label may hide at most this share of its panel's lesson (the issue's 5 %).
MAX_HIDDEN = 0.05
#: Over a whole sweep a label may change place at most this often.
MAX_MOVES = 1
#: A pixel changed, or is lesson, when it differs by more than this (linear).
DELTA = 1e-3
PANEL = (200, 100)
MARGIN = 4


def mask(*boxes) -> np.ndarray:
    """A (100, 200) lesson mask with the given (x0, y0, x1, y1) boxes set."""
    m = np.zeros(PANEL[::-1], bool)
    for x0, y0, x1, y1 in boxes:
        m[y0:y1, x0:x1] = True
    return m


def test_an_empty_panel_gives_each_label_its_first_choice():
    plan = labelplan.plan_panel([mask()], PANEL, {"matrix": (60, 30), "legend": (50, 20), "title": (40, 12)}, MARGIN)
    assert plan.corners == {"matrix": "lb", "legend": "rb", "title": "lt"} and plan.strip == ()
    assert plan.hidden == {"matrix": 0.0, "legend": 0.0, "title": 0.0}


def test_the_matrix_leaves_the_corner_where_the_geometry_is():
    plan = labelplan.plan_panel([mask((0, 50, 100, 100))], PANEL, {"matrix": (60, 30), "title": (40, 12)}, MARGIN)
    assert plan.corners["matrix"] == "rb" and plan.hidden["matrix"] == 0.0


def test_the_worst_sampled_frame_decides():
    # frame A has geometry bottom-left, frame B bottom-right: only the top corners are free in both
    masks = [mask((0, 50, 100, 100)), mask((100, 50, 200, 100))]
    plan = labelplan.plan_panel(masks, PANEL, {"matrix": (60, 30), "title": (40, 12)}, MARGIN)
    assert plan.corners == {"matrix": "rt", "title": "lt"}


def test_a_matrix_that_hides_more_than_5_percent_everywhere_goes_to_the_strip():
    full = mask((0, 0, 200, 100))
    plan = labelplan.plan_panel([full], PANEL, {"matrix": (60, 30), "title": (40, 12)}, MARGIN)
    assert plan.strip == ("matrix",)
    assert plan.hidden["matrix"] == pytest.approx(60 * 30 / (200 * 100))  # 9 %: over the limit
    assert plan.corners == {"title": "lt"}  # the title names the panel: it stays, whatever it covers
    small = labelplan.plan_panel([full], PANEL, {"matrix": (40, 20)}, MARGIN)  # 4 %: under it
    assert small.strip == () and small.corners == {"matrix": "lb"}


def railway(O=(0.0, 1.0), frames=24, width=320, height=180):
    """The lecturer's lesson: a railway between two colonnades, the primary
    camera down the track, an observer from the side, rays coloured by distance."""
    objects = [{"shape": "box", "size": [0.1, 0.1, 12], "center": [x, -0.95, -4], "color": [0.6, 0.6, 0.65]}
               for x in (-0.5, 0.5)]
    objects.append({"shape": "box", "size": [6, 0.1, 14], "center": [0, -1.05, -4], "color": [0.35, 0.45, 0.3]})
    objects += [{"shape": "cylinder", "radius": 0.15, "height": 2.2, "center": [x, 0.1, z], "color": [0.85, 0.8, 0.7]}
                for x in (-1.6, 1.6) for z in (0, -3, -6, -9)]
    raw = scene_dict(objects, {"eye": [0, 0, 3], "target": [0, -0.3, -4], "fov_y": 50, "near": 0.8, "far": 16},
                     width=width, height=height, frames=frames, vary={"cameras.primary.O": {"from": O[0], "to": O[1]}},
                     panels=["primary", "observer"], overlay={"rays": {"grid": [5, 3], "color_by": "distance"}})
    raw["cameras"]["observer"] = {"eye": [9, 5, 2], "target": [0, 0, -4], "fov_y": 55}
    raw["scene"]["background"] = [0.95, 0.95, 0.95]
    raw["theme"] = "light"
    return raw


def oblique_sweep():
    """A cabinet aside: O = 1 and the oblique factor swept from cavalier to cabinet."""
    raw = railway(frames=12)
    raw["cameras"]["primary"]["O"] = 1.0
    raw["cameras"]["primary"]["projection"] = {"oblique": {"angle": 45, "factor": 1.0}}
    raw["sweep"]["vary"] = {"cameras.primary.projection.oblique.factor": {"from": 1.0, "to": 0.5}}
    return raw


def unlabelled(cfg):
    """The frame's config with no text and no legend: the lesson alone."""
    labels = cfg.overlay.labels.model_copy(update={"show": False})
    rays = cfg.overlay.rays.model_copy(update={"legend": False})
    return cfg.model_copy(update={"overlay": cfg.overlay.model_copy(update={"labels": labels, "rays": rays})})


def side(box, anchor) -> str:
    """Which side of the ``anchor`` box the label ``box`` is on: l/c/r and a/m/b."""
    cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    ax, ay = (anchor[0] + anchor[2]) / 2, (anchor[1] + anchor[3]) / 2
    return ("l" if cx < ax - 2 else "r" if cx > ax + 2 else "c") + ("a" if cy < ay - 2 else "b" if cy > ay + 2 else "m")


def place_of(placed, name, layout, width, height) -> str:
    if name == "strip":
        return "strip"
    if placed.label.kind == "virtual_eye":  # beside its marker or arrow (the panel's one obstacle): which side
        return ("leader " if placed.leader else "") + side(placed.box, layout.obstacles[0])
    return side(placed.box, (0, 0, width, height)).replace("c", "l").replace("m", "t")  # the corner


def railway_large():
    """The railway at 640x360: room for the labels in the panels, at corners
    that are not their first choice (the geometry is there)."""
    return railway(frames=12, width=640, height=360)


@pytest.mark.parametrize("make", [railway, railway_large, oblique_sweep], ids=["railway", "large", "oblique"])
def test_over_a_whole_sweep_labels_move_at_most_once_and_hide_at_most_5_percent(tmp_path, make):
    job = job_from_dict(make(), tmp_path / "out")
    history, worst = {}, {}
    for k in range(len(job.frames)):
        frame = renderer.render_frame(job, k)
        bare = renderer.render_config(job, unlabelled(job.frames[k]), k)
        cfg = job.frames[k]
        background = spaces.srgb_to_linear(cfg.scene.background)
        for name, layout in frame.layout.items():
            for p in layout.placed:
                if p.label.kind in ("title", "matrix", "legend", "virtual_eye"):
                    history.setdefault((p.label.kind, name if name == "strip" else name), []).append(
                        (k, place_of(p, name, layout, cfg.image.width, cfg.image.height)))
            if name == "strip":
                continue
            lesson = np.abs(bare.panels[name] - background).max(axis=-1) > DELTA
            changed = np.abs(frame.panels[name] - bare.panels[name]).max(axis=-1) > DELTA
            hidden = lesson & changed
            for p in layout.placed:
                if p.label.kind in ("title", "ray"):
                    continue
                x0, y0, x1, y1 = (max(0, int(v)) for v in p.box)
                share = hidden[y0:y1, x0:x1].sum() / hidden.size
                worst[(name, p.label.kind)] = max(worst.get((name, p.label.kind), 0.0), share)
    kinds = {kind for kind, _ in history}
    assert {"title", "matrix", "legend"} <= kinds, history.keys()
    for key, seen in history.items():
        places = [place for _, place in seen]
        moves = sum(a != b for a, b in zip(places, places[1:]))
        assert moves <= MAX_MOVES, (key, places)
        if key[0] != "virtual_eye":  # a corner label is on every frame (or the strip is)
            assert len(seen) == len(job.frames), (key, len(seen))
    assert worst and max(worst.values()) <= MAX_HIDDEN, worst


def test_a_label_strip_keeps_the_matrix_off_a_small_panel(tmp_path):
    raw = railway(frames=3, width=200, height=112)  # a wall behind the track: geometry in every corner
    raw["scene"]["objects"].append({"shape": "box", "size": [60, 40, 0.2], "center": [0, 0, -12], "color": [0.5, 0.3, 0.2]})
    job = job_from_dict(raw, tmp_path / "out")
    frame = renderer.render_frame(job, 1)
    assert frame.strip is not None and "strip" in frame.layout
    assert {p.label.kind for p in frame.layout["strip"].placed} >= {"matrix"}
    assert "matrix" not in {p.label.kind for name, lay in frame.layout.items() if name != "strip" for p in lay.placed}
    assert frame.image.shape[0] > 112  # the strip is under the panels


def test_every_sheet_cell_has_its_matrix_in_the_strip_and_none_over_its_panels(tmp_path):
    raw = railway(frames=5)
    raw["figure"] = {"O": [0.0, 0.5, 1.0], "width": "16cm", "dpi": 150, "vector": "svg"}
    job = job_from_dict(raw, tmp_path / "out")
    result = figure_mod.render_figure(job)
    root = ElementTree.parse(result.path.with_suffix(".svg")).getroot()
    texts = list(root.iter("{http://www.w3.org/2000/svg}text"))
    assert sum(t.text == "P(O) =" for t in texts) == 3  # O = 0 included: none silently missing
    assert result.record["dropped"] == [] and all("dropped_labels" in c for c in result.record["cells"])
    plan = figure_mod.arrange.figure_plan(job.config)
    panels = [(x, y, x + plan.panel[0] * 2, y + plan.panel[1])
              for x, y in (figure_mod.arrange.figure_cell_origin(i, plan.layout) for i in range(3))]
    for g in root.findall("{http://www.w3.org/2000/svg}g"):
        ox, oy = (float(v) for v in re.fullmatch(r"translate\((\S+) (\S+)\)", g.get("transform")).groups())
        if any(abs(ox - (x0 + j * plan.panel[0])) < 0.5 and abs(oy - y0) < 0.5 for x0, y0, _, _ in panels
               for j in (0, 1)):
            own = [t.text for t in g.iter("{http://www.w3.org/2000/svg}text")]
            assert "P(O) =" not in own and not any(re.fullmatch(r"-?[\d.]+", t) for t in own), own
            continue  # a panel's own group: its title and anchored labels, no matrix or legend
        for t in g.iter("{http://www.w3.org/2000/svg}text"):
            x, y = ox + float(t.get("x")), oy + float(t.get("y"))
            assert not any(x0 <= x < x1 and y0 <= y < y1 for x0, y0, x1, y1 in panels), (t.text, x, y)


def test_a_sheet_without_room_for_the_matrix_records_and_says_so(tmp_path, caplog):
    raw = railway(frames=3)  # three 2-panel frames on a 600-px sheet: cells about 190 px wide
    raw["figure"] = {"O": [0.0, 0.5, 1.0], "width": 600, "dpi": 96}
    job = job_from_dict(raw, tmp_path / "out")
    with caplog.at_level(logging.WARNING, logger="projrender"):
        record = figure_mod.render_figure(job).record
    for cell in record["cells"]:  # O = 0 too: no matrix silently missing
        assert [d["kind"] for d in cell["dropped_labels"]["sheet"]] == ["matrix"], cell
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("figure: no room for the matrix")]
    assert len(lines) == 1 and "cells 0, 1, 2" in lines[0], lines


def test_a_sheet_without_room_for_the_legend_records_it_in_dropped(tmp_path, caplog):
    raw = railway(frames=3)
    raw["figure"] = {"O": [0.0, 1.0], "width": 240, "dpi": 96, "columns": 1, "aspect": "1:2"}
    job = job_from_dict(raw, tmp_path / "out")
    with caplog.at_level(logging.WARNING, logger="projrender"):
        record = figure_mod.render_figure(job).record
    assert "legend" in record["dropped"], record
    assert any(r.getMessage().startswith("figure: no room for the legend") for r in caplog.records)


def test_larger_text_leaves_the_virtual_eye_arrow_where_it_was_and_keeps_its_label(tmp_path):
    # the arrow's size and place come from virtual_eye.radius and the geometry, never from the text size
    def observer(size):
        raw = railway(frames=1, width=480, height=270)
        raw["cameras"]["primary"]["O"] = 1.0
        raw["sweep"]["vary"] = {}  # O = 1: the eye at infinity, an arrow at the panel's edge
        raw["overlay"]["labels"] = {"size": size}
        job = job_from_dict(raw, tmp_path / f"out{size}")
        frame = renderer.render_config(job, job.frames[0], 0)
        arrow = frame.layout["observer"].obstacles  # the box the arrow covers: no label may go there
        return arrow, {p.label.kind for p in frame.layout["observer"].placed}, frame.dropped_labels

    small, large = observer(11), observer(22)
    assert len(small[0]) == 1 and small[0] == large[0]  # the same arrow, in the same place
    for arrow, kinds, dropped in (small, large):
        assert "virtual_eye" in kinds, dropped
