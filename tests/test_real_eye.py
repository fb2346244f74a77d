"""The real camera beside the virtual eye in an observer panel: a ring on
the primary camera's eye, a dashed segment to the centre of projection and
a label giving their distance, d O / (1 - O) with d the focus distance."""

import numpy as np
import pytest

from conftest import scene_dict
from projrender.pipeline import renderer
from projrender.pipeline.jobs import job_from_dict


def observer_frame(tmp_path, O, camera=True):
    raw = scene_dict(camera={"eye": [0, 0.5, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30, "O": O},
                     width=480, height=270, panels=["primary", "observer"],
                     overlay={"virtual_eye": {"camera": camera}, "rays": {"grid": [3, 2]}})
    raw["cameras"]["observer"] = {"eye": [14, 4, 12], "target": [0, 0, 4], "fov_y": 50, "near": 0.5, "far": 100}
    job = job_from_dict(raw, tmp_path / f"out{O}{camera}")
    return job, renderer.render_frame(job, 0)


def project(job, frame, name, point):
    cam = frame.cameras[name]
    c = cam.clip_from_eye @ cam.eye_from_world @ np.append(point, 1.0)
    return np.array([(c[0] / c[3] + 1) * cam.width / 2, (1 - c[1] / c[3]) * cam.height / 2])


@pytest.mark.parametrize("O", [0.3, 0.6])
def test_the_ring_sits_on_the_real_eye_and_the_label_gives_d_O_over_1_minus_O(tmp_path, O):
    job, frame = observer_frame(tmp_path, O)
    placed = {p.label.kind: p for p in frame.layout["observer"].placed}
    assert "camera" in placed and "eye_distance" in placed, frame.dropped_labels
    d = float(np.linalg.norm(np.array([0, 0.5, 5.0])))  # the focus distance: |target - eye|
    assert placed["eye_distance"].label.text == f"d O/(1-O) = {d * O / (1 - O):.3g}"
    ring = project(job, frame, "observer", np.array([0, 0.5, 5.0]))
    x0, y0, x1, y1 = placed["camera"].label.keep_out[0]  # the box the ring covers, around the eye's pixel
    assert x0 <= ring[0] <= x1 and y0 <= ring[1] <= y1
    # the ring: between its radii (0.45 and 0.85 of the eye's 6 px) the theme's text colour, inside the backdrop's
    panel = frame.panels["observer"]
    around = [panel[int(ring[1] + 4.0 * np.sin(a)), int(ring[0] + 4.0 * np.cos(a))] for a in np.linspace(0, 6, 8)]
    assert sum(np.abs(np.array(p) - 0.85).max() < 0.2 for p in around) >= 6, around
    assert panel[int(ring[1]), int(ring[0])].max() < 0.2  # the dark centre (the dark theme's backdrop)


def test_at_O1_the_segment_runs_to_infinity_and_no_distance_is_given(tmp_path):
    _, frame = observer_frame(tmp_path, 1.0)
    kinds = {p.label.kind: p.label.text for p in frame.layout["observer"].placed}
    assert "camera" in kinds and kinds.get("eye_distance", "to infinity") == "to infinity"
    assert kinds["virtual_eye"] == "virtual eye: at infinity"


def test_a_key_names_the_two_eyes_and_keeps_its_corner_over_the_sweep(tmp_path):
    raw = scene_dict(camera={"eye": [0, 0.5, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30},
                     width=480, height=270, panels=["primary", "observer"], frames=6,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     overlay={"virtual_eye": {"camera": True}, "rays": {"grid": [3, 2]}})
    raw["cameras"]["observer"] = {"eye": [14, 4, 12], "target": [0, 0, 4], "fov_y": 50, "near": 0.5, "far": 100}
    job = job_from_dict(raw, tmp_path / "out")
    boxes = []
    for k in range(6):
        frame = renderer.render_frame(job, k)
        keys = [p for p in frame.layout["observer"].placed if p.label.kind == "key"]
        assert len(keys) == 1 and [t.text for t in keys[0].label.texts] == [
            "o  camera: the real eye", "\u2022  virtual eye: the centre of projection"]
        boxes.append(keys[0].box)
    assert len(set(boxes)) == 1  # one corner for the whole sweep
