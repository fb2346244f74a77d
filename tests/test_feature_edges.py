"""Feature edges (overlay.edges): a box seen from a corner shows nine edges
whole and three hidden, each on its analytic picture; a tessellated
cylinder's side seams are never drawn, only its rims and outline."""

import itertools
import math

import numpy as np
import pytest

from conftest import scene_dict
from projrender.pipeline import renderer, write

#: A drawn line lies on its edge's picture to this (px), and covers it to this share.
ON_EDGE_PX = 0.5
COVERED = 0.9


def drawn_lines(make_job, camera, objects, **edges):
    raw = scene_dict(objects, camera, width=320, height=240, overlay={
        "edges": {"hidden": "dashed", **edges}, "labels": False, "rays": False})
    job = make_job(raw=raw)
    frame = renderer.render_config(job, job.frames[0], 0, record=True)
    record = write.frame_record(job, frame)
    lines = [m for rec in frame.vectors for m in rec.marks if type(m).__name__ == "Line"]
    cam = record["cameras"]["primary"]
    return lines, np.array(cam["clip_from_eye"]) @ np.array(cam["eye_from_world"])


def pixel(m, p):
    c = m @ np.append(p, 1.0)
    return np.array([(c[0] / c[3] + 1) * 160, (1 - c[1] / c[3]) * 120])


def coverage(lines, a, b, dashed: bool) -> float:
    """The share of segment a-b (px) that drawn lines of that kind lie on."""
    u = (b - a) / np.linalg.norm(b - a)
    spans = []
    for m in lines:
        if (m.dash[0] > 0) != dashed:
            continue
        p, q = np.array([m.x0, m.y0]), np.array([m.x1, m.y1])
        off = [abs((x - a) @ np.array([-u[1], u[0]])) for x in (p, q)]
        if max(off) > ON_EDGE_PX:
            continue
        s0, s1 = sorted(((p - a) @ u, (q - a) @ u))
        spans.append((max(0.0, s0), min(np.linalg.norm(b - a), s1)))
    total, end = 0.0, 0.0
    for s0, s1 in sorted(spans):  # the union of the spans
        if s1 > max(s0, end):
            total += s1 - max(s0, end)
            end = s1
    return total / np.linalg.norm(b - a)


def test_a_box_seen_from_a_corner_has_nine_edges_visible_and_three_hidden(make_job):
    size = np.array([1.0, 0.8, 1.2])
    lines, m = drawn_lines(make_job, {"eye": [3, 2.5, 3.5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5,
                                      "far": 30},
                           [{"shape": "box", "size": size.tolist(), "center": [0, 0, 0], "color": [0.7, 0.5, 0.3]}])
    corners = [np.array(s) * size / 2 for s in itertools.product((-1, 1), repeat=3)]
    edges = [(p, q) for p, q in itertools.combinations(corners, 2) if np.count_nonzero(p != q) == 1]
    assert len(edges) == 12
    far_corner = -np.sign([3, 2.5, 3.5]) * size / 2  # the corner turned away from the eye
    visible = hidden = 0
    for p, q in edges:
        a, b = pixel(m, p), pixel(m, q)
        solid, dashed = coverage(lines, a, b, False), coverage(lines, a, b, True)
        meets_far = np.allclose(p, far_corner) or np.allclose(q, far_corner)
        if meets_far:
            assert dashed >= COVERED and solid < 0.1, (p, q, solid, dashed)
            hidden += 1
        else:
            assert solid >= COVERED and dashed < 0.1, (p, q, solid, dashed)
            visible += 1
    assert (visible, hidden) == (9, 3)
    on_an_edge = [any(coverage([ln], pixel(m, p), pixel(m, q), ln.dash[0] > 0) > 0 for p, q in edges) for ln in lines]
    assert all(on_an_edge)  # nothing else: no face diagonal of the tessellation


def test_a_cylinder_shows_rims_and_outline_never_its_seams(make_job):
    lines, m = drawn_lines(make_job, {"eye": [0, 2.0, 4], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30},
                           [{"shape": "cylinder", "radius": 0.6, "height": 1.2, "center": [0, 0, 0],
                             "color": [0.4, 0.6, 0.8]}], hidden=False)
    solid = [ln for ln in lines if ln.dash[0] == 0]
    assert solid
    # the lines are the rims and the outline: across the middle of the side's picture, between the
    # rims' front points, there is nothing (a seam of the tessellation would run there)
    centre = pixel(m, np.zeros(3))
    left, right = pixel(m, np.array([-0.6, 0, 0]))[0], pixel(m, np.array([0.6, 0, 0]))[0]
    top, bottom = pixel(m, np.array([0, 0.6, 0.6]))[1], pixel(m, np.array([0, -0.6, 0.6]))[1]
    band = (left + 0.3 * (right - left), right - 0.3 * (right - left))  # the middle of the side, off the outline
    inner = [ln for ln in solid for f in (0.25, 0.5, 0.75)
             if band[0] < ln.x0 + f * (ln.x1 - ln.x0) < band[1] and top + 4 < ln.y0 + f * (ln.y1 - ln.y0) < bottom - 4]
    assert not inner, inner[:3]
    for side in (left, right):  # the outline: a long vertical line near each side (the tangent from the eye)
        assert any(abs(ln.x0 - side) < 4 and abs(ln.x1 - side) < 4 and abs(ln.y1 - ln.y0) > 0.5 * (bottom - top)
                   for ln in solid), side
    assert centre[0] == pytest.approx(160, abs=1)


def test_the_ndc_panel_draws_the_edges_warped_with_the_scene(make_job):
    from projrender.panels.ndc import ndc_viewer

    raw = scene_dict([{"shape": "box", "size": [1, 1, 1], "center": [0, 0, 0], "color": [0.7, 0.5, 0.3]}],
                     {"eye": [3, 2.5, 3.5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30},
                     width=320, height=240, panels=["primary", "ndc"],
                     overlay={"edges": {"hidden": "dashed"}, "labels": False, "rays": False})
    job = make_job(raw=raw)
    frame = renderer.render_config(job, job.frames[0], 0, record=True)
    lines = [m for m in frame.vectors[1].marks if type(m).__name__ == "Line"]
    m = frame.cameras["primary"].clip_from_eye @ frame.cameras["primary"].eye_from_world
    viewer = ndc_viewer(job.frames[0])
    corners = []
    for s in itertools.product((-0.5, 0.5), repeat=3):  # each corner in ndc (x_n, y_n, -z_n), then on the panel
        c = m @ np.append(s, 1.0)
        corners.append(viewer.project(np.array([[c[0] / c[3], c[1] / c[3], -c[2] / c[3]]]))[0])
    ends = [np.array(p) for ln in lines for p in ((ln.x0, ln.y0), (ln.x1, ln.y1))]
    assert len(lines) >= 12
    for corner in corners:  # every corner of the warped box is an end of a drawn edge
        assert min(np.linalg.norm(e - corner) for e in ends) <= ON_EDGE_PX
