"""Observers that frame the lesson by themselves (``framing``): what must be
in view is, in the observer's own camera, for random primary cameras; the
poses move smoothly over a sweep; hand-placed observers that see nothing
are named."""

from __future__ import annotations

import copy
import logging
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from projrender.errors import ConfigError
from projrender.pipeline.jobs import job_from_dict
from projrender.pipeline.records import frame_cameras

#: Written out here, not taken from the code: the share of each half-side kept free, the least share filled.
MARGIN, FILL = 0.08, 0.6
#: ndc of the eight corners of the view volume (OpenGL: z from -1 at the near plane to 1 at the far).
CUBE = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])

SCENE = {"objects": [
    {"shape": "sphere", "radius": 1.0, "center": [0.0, 0.0, 0.0], "color": [0.8, 0.3, 0.2]},
    {"shape": "box", "size": [6.0, 0.2, 4.0], "center": [0.0, -1.2, 0.0], "color": [0.6, 0.6, 0.6]},
]}


def config(primary: dict, observer: dict | None = None, frames: int = 1, vary: dict | None = None) -> dict:
    return {"image": {"width": 160, "height": 90}, "panels": ["primary", "observer"], "scene": SCENE,
            "cameras": {"primary": primary, "observer": observer or {"framing": "auto"}},
            "sweep": {"frames": frames, **({"vary": vary} if vary else {})}}


def corners(camera) -> np.ndarray:
    """The primary's view volume corners, world: the inverse of clip_from_world on the ndc cube."""
    h = CUBE @ np.linalg.inv(camera.clip_from_world).T
    return h[:, :3] / h[:, 3:]


def cop(primary_cfg: dict) -> np.ndarray | None:
    """The centre of projection of an unsheared symmetric primary: d O / (1 - O) behind the eye along its axis."""
    O = primary_cfg.get("O", 0.0)
    if O >= 1.0:
        return None
    eye, target = np.array(primary_cfg["eye"], float), np.array(primary_cfg.get("target", [0, 0, 0]), float)
    d = np.linalg.norm(target - eye)
    return eye - (target - eye) / d * d * O / (1.0 - O)


def observer_ndc(job, k: int, points: np.ndarray) -> np.ndarray:
    cam = frame_cameras(job.frames[k])["observer"]
    clip = np.c_[points, np.ones(len(points))] @ cam.clip_from_world.T
    assert (clip[:, 3] > 0).all(), "a fitted point is behind the observer"
    return clip[:, :2] / clip[:, 3:]


primaries = st.fixed_dictionaries({
    "azimuth": st.floats(0, 2 * math.pi), "height": st.floats(-0.6, 0.9), "distance": st.floats(4.0, 9.0),
    "O": st.floats(0.0, 1.0), "far": st.floats(8.0, 30.0), "fov_y": st.floats(25.0, 70.0),
    "kind": st.sampled_from(["symmetric", "oblique", "off-axis"]),
    "observer": st.tuples(st.floats(-180, 180), st.floats(-80, 80)),
})


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(primaries)
def test_what_the_lesson_needs_is_inside_the_observers_panel_and_fills_it(p):
    eye = [p["distance"] * math.cos(p["azimuth"]), p["distance"] * p["height"], p["distance"] * math.sin(p["azimuth"])]
    primary = {"eye": eye, "target": [0.1, -0.2, 0.3], "O": p["O"], "far": p["far"]}
    if p["kind"] == "off-axis":
        primary["frustum"] = [-0.02, 0.06, -0.03, 0.05]
    else:
        primary["fov_y"] = p["fov_y"]
    if p["kind"] == "oblique":
        primary["projection"] = {"oblique": "cavalier"}
    az, el = p["observer"]
    job = job_from_dict(config(primary, {"framing": {"margin": MARGIN}, "azimuth": az, "elevation": el}), "/tmp/x")
    record = job.framing[0]["observer"]
    points = corners(frame_cameras(job.frames[0])["primary"])
    centre = cop(primary) if p["kind"] == "symmetric" else None
    if "virtual_eye" in record["fitted"] and centre is not None:
        points = np.vstack([points, centre])
    ndc = observer_ndc(job, 0, points)
    assert np.abs(ndc).max() <= 1 - MARGIN + 1e-9
    span = (ndc.max(axis=0) - ndc.min(axis=0)) / 2
    assert span.max() >= FILL
    near, far = job.frames[0].cameras["observer"].near, job.frames[0].cameras["observer"].far
    cam = frame_cameras(job.frames[0])["observer"]
    depth = -(np.c_[points, np.ones(len(points))] @ cam.eye_from_world.T)[:, 2]
    assert near < depth.min() and depth.max() < far  # nothing fitted is clipped


def sweep_job(mode: str = "auto", frames: int = 120) -> dict:
    data = config({"eye": [0.0, 0.8, 6.0], "far": 14.0},
                  {"framing": {"mode": mode, "margin": MARGIN}, "azimuth": 35, "elevation": 25}, frames,
                  {"cameras.primary.O": {"from": 0.0, "to": 1.0}, "cameras.primary.eye": {"from": [0.0, 0.8, 6.0],
                                                                                           "to": [3.0, 1.5, 5.0]}})
    return job_from_dict(data, "/tmp/x")


def test_a_framed_sweep_moves_smoothly_and_keeps_the_volume_in_view():
    job = sweep_job()
    eyes = np.array([job.frames[k].cameras["observer"].eye for k in range(120)])
    targets = np.array([job.frames[k].cameras["observer"].target for k in range(120)])
    distance = np.linalg.norm(eyes - targets, axis=1)
    log_d = np.log(distance)
    assert np.abs(np.diff(log_d)).max() <= 0.05 + 1e-12  # at most 5% a frame
    assert np.abs(np.diff(log_d, 2)).max() <= 0.10 + 1e-12
    step = np.linalg.norm(np.diff(eyes, axis=0), axis=1) / distance[1:]
    assert step.max() < 0.1  # the eye moves by less than a tenth of its distance a frame
    for k in range(0, 120, 7):
        ndc = observer_ndc(job, k, corners(frame_cameras(job.frames[k])["primary"]))
        assert np.abs(ndc).max() <= 1 - MARGIN + 1e-9
        assert ((ndc.max(axis=0) - ndc.min(axis=0)) / 2).max() >= FILL


def test_fixed_framing_is_one_pose_that_fits_every_frame():
    job = sweep_job("fixed", 30)
    poses = {(job.frames[k].cameras["observer"].eye, job.frames[k].cameras["observer"].target) for k in range(30)}
    assert len(poses) == 1
    for k in range(30):
        assert np.abs(observer_ndc(job, k, corners(frame_cameras(job.frames[k])["primary"]))).max() <= 1 - MARGIN + 1e-9


def test_framing_with_a_pose_or_on_the_primary_is_refused():
    with pytest.raises(ConfigError) as err:
        job_from_dict(config({"eye": [0, 0, 5]}, {"framing": "auto", "eye": [1, 2, 3]}), "/tmp/x")
    assert "cameras.observer: framing: the framing chooses the pose and the clip range; do not give eye" in str(err.value)
    with pytest.raises(ConfigError) as err:
        job_from_dict(config({"framing": "auto"}), "/tmp/x")
    assert "cameras.primary.framing: the primary camera is what observers frame" in str(err.value)


def test_an_observer_placed_by_hand_that_sees_nothing_is_named(caplog):
    data = config({"eye": [0.0, 0.8, 6.0]}, {"eye": [0.0, 0.0, 30.0], "target": [0.0, 0.0, 60.0]}, 3)
    with caplog.at_level(logging.WARNING, logger="projrender"):
        job_from_dict(data, "/tmp/x")
    lines = [r.getMessage() for r in caplog.records]
    assert "cameras.observer: sees none of the scene in 3 of 3 frames (0-2): the panel shows the background " \
           "only; turn it towards the scene, or give it framing: auto" in lines


def test_a_far_plane_that_cuts_the_volume_is_named(caplog):
    data = config({"eye": [0.0, 0.8, 6.0], "far": 20}, {"eye": [9.0, 4.0, 9.0], "far": 8}, 2)
    with caplog.at_level(logging.WARNING, logger="projrender"):
        job_from_dict(data, "/tmp/x")
    assert any(r.getMessage().startswith("cameras.observer.far: 8 cuts the primary camera's view volume (or the "
                                         "scene) in 2 of 2 frames (0-1)") for r in caplog.records)


def test_the_views_configs_observers_frame_the_lesson_orthographic_ones_too():
    """configs/views.yaml: an observer from the side and above, a top view and
    a side view, both orthographic (O: 1), all framed."""
    from pathlib import Path

    from projrender.pipeline.jobs import load_job

    job = load_job(Path(__file__).resolve().parents[1] / "configs" / "views.yaml", Path("/tmp/x"))
    margin = 0.08  # the framing's default, written out
    for k in (0, 29, 59):
        cams = frame_cameras(job.frames[k])
        points = corners(cams["primary"])
        for name in ("observer", "top", "side"):
            clip = np.c_[points, np.ones(8)] @ cams[name].clip_from_world.T
            ndc = clip[:, :2] / clip[:, 3:]
            assert np.abs(ndc).max() <= 1 - margin + 1e-9, (name, k)
        assert cams["top"].O == 1.0 and cams["side"].O == 1.0
        up = job.frames[k].cameras["primary"].up
        top_axis = np.subtract(job.frames[k].cameras["top"].eye, job.frames[k].cameras["top"].target)
        assert np.dot(top_axis / np.linalg.norm(top_axis), up) > 0.9  # from above


def test_the_manifest_records_each_frames_framing(tmp_path):
    import json

    import projrender

    data = config({"eye": [0.0, 0.8, 6.0], "far": 14.0}, {"framing": "auto"}, 2,
                  {"cameras.primary.O": {"from": 0.0, "to": 1.0}})
    data["output"] = {"animation": []}
    result = projrender.render(data, tmp_path / "out")
    frames = json.loads((tmp_path / "out" / "manifest.json").read_text())["frames"]
    for k, entry in enumerate(frames):
        record = entry["framing"]["observer"]
        assert set(record) == {"eye", "target", "up", "fov_y", "near", "far", "fitted", "virtual_eye", "fill"}
        eye_from_world = np.array(entry["cameras"]["observer"]["eye_from_world"])
        assert np.abs(eye_from_world @ np.append(record["eye"], 1.0))[:3].max() < 1e-9  # the camera stands there
        assert record["virtual_eye"] in ("marker", "arrow") and "view_volume" in record["fitted"]
    assert result.frames


def test_what_a_camera_sees_is_inside_its_near_far_and_sides():
    from projrender.maths.camera import Camera
    from projrender.geometry.frame32 import visible

    def sees(camera, points, far_depth=None):
        return visible(camera, points, far_depth)[0]

    cam = Camera.look_at([0, 0, 0], [0, 0, -1], width=100, height=100, fov_y=90, near=1.0, far=10.0)
    points = np.array([[0, 0, -5], [0, 0, -10.5], [0, 0, -0.5], [4.9, 0, -5], [5.1, 0, -5], [0, 0, 5]], float)
    assert sees(cam, points).tolist() == [True, False, False, True, False, False]  # tan 45 = 1: |x| <= depth
    infinite = Camera.look_at([0, 0, 0], [0, 0, -1], width=100, height=100, fov_y=90, near=1.0, far=math.inf)
    assert sees(infinite, points, far_depth=6.0).tolist() == [True, False, False, True, False, False]


def test_a_growing_lesson_only_pushes_the_observer_back():
    """The primary's far plane moves out from 8 to 20 over 60 frames (the view
    volume only grows, the fitted set stays the same): the framed observer's
    distance never turns back."""
    data = config({"eye": [0.0, 0.8, 6.0], "far": 8.0}, {"framing": {"fit": ["view_volume"]}}, 60,
                  {"cameras.primary.far": {"from": 8.0, "to": 20.0}})
    job = job_from_dict(data, "/tmp/x")
    distance = [np.linalg.norm(np.subtract(f.cameras["observer"].eye, f.cameras["observer"].target))
                for f in job.frames]
    assert (np.diff(distance) >= -1e-9).all()
    assert distance[-1] > 1.5 * distance[0]


def test_the_record_says_whether_the_virtual_eye_is_in_view():
    """O from 0 to 1: the centre of projection recedes from the camera to
    infinity; the record says "marker" while it projects inside the
    observer's panel (computed here from the camera: d O / (1 - O) behind the
    eye) and "arrow" after."""
    job = sweep_job(frames=40)
    seen = []
    for k, frame in enumerate(job.frames):
        primary_cfg = {"eye": list(frame.cameras["primary"].eye), "target": [0, 0, 0], "O": frame.cameras["primary"].O}
        centre = cop(primary_cfg)
        if centre is None:
            inside = False
        else:
            clip = np.append(centre, 1.0) @ frame_cameras(frame)["observer"].clip_from_world.T
            inside = clip[3] > 0 and abs(clip[0]) <= clip[3] and abs(clip[1]) <= clip[3]
        assert job.framing[k]["observer"]["virtual_eye"] == ("marker" if inside else "arrow"), k
        seen.append(inside)
    assert seen[0] and not seen[-1]
