"""The explorer (output.explorer, projrender explore) in the real Chromium.

One small render (output: {explorer: true}) is built once; Chromium (headless)
takes screenshots of its page at deep links and runs the page's ?selftest,
which presses keys and moves the slider and reports the state it reached.
"""

import html
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import chromium

import projrender
from projrender.output import images
from projrender.pipeline import jobs, renderer
from projrender.products import explorer

#: The page stacks the PNGs at 1:1 in sRGB; decoded screenshot pixels may differ by this much (8-bit levels).
SCREENSHOT_TOLERANCE = 0
#: Headless Chromium's window is larger than its page area: screenshot this and crop the frame.
WINDOW = (800, 500)
FRAMES = 3
CONFIG = {
    "name": "tiny",
    "output": {"explorer": True},
    "image": {"width": 240, "height": 135, "samples": 1},
    "scene": {"objects": [
        {"shape": "plane", "size": [30, 60], "center": [0, 0, -10], "color": [0.42, 0.44, 0.46]},
        {"shape": "sphere", "radius": 0.8, "center": [0, 0.8, 0], "color": [0.9, 0.5, 0.3]},
        {"shape": "box", "size": 0.9, "center": [1.0, 0.45, -2], "color": [0.35, 0.75, 0.4]}]},
    "cameras": {"primary": {"eye": [0, 2.2, 7], "target": [0, 0.8, 0], "fov_y": 40, "near": 1.5, "far": 40},
                "observer": {"eye": [7, 4.5, 13], "target": [0, 1.2, 3], "fov_y": 50, "near": 0.5, "far": 120}},
    "sweep": {"frames": FRAMES, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}},
    "panels": ["primary", "observer"],
    "overlay": {"rays": {"grid": [3, 2]}},
}


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("explorer") / "out"
    result = projrender.render(CONFIG, out)
    assert result.summary.explorer == out / "explorer" / "index.html"
    return out


def run_page(args: list[str], tmp: Path, log: list | None = None) -> str:
    """Chromium's stdout for a page; with ``log``, its console messages (one per line) are appended to it."""
    run = chromium(["--enable-logging=stderr", "--v=0", "--force-color-profile=srgb", "--hide-scrollbars",
                    "--virtual-time-budget=5000", *args], tmp / "profile")
    if log is not None:
        log.extend(line for line in run.stderr.splitlines() if ":CONSOLE" in line)
    return run.stdout


def screenshot(site: Path, fragment: str, tmp: Path) -> np.ndarray:
    shot = tmp / "shot.png"
    run_page([f"--screenshot={shot}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
              (site / "explorer" / "index.html").as_uri() + fragment], tmp)
    pixels, _ = images.read_image(shot)
    return pixels[..., :3].astype(int)


@pytest.mark.browser
def test_every_layer_on_is_the_frame(site, tmp_path):
    frame, _ = images.read_image(site / "frames" / "frame_0001.png")
    shot = screenshot(site, "#frame=1&chrome=0", tmp_path)
    h, w = frame.shape[:2]
    assert np.abs(shot[:h, :w] - frame).max() <= SCREENSHOT_TOLERANCE
    assert (shot[h:, :] == shot[h, 0]).all() and (shot[:, w:] == shot[0, w]).all()  # nothing but the frame


@pytest.mark.browser
def test_rays_off_is_the_render_without_rays(site, tmp_path):
    no_rays = json.loads(json.dumps(CONFIG))
    no_rays["overlay"]["rays"]["show"] = False
    expected = np.asarray(projrender.frame(no_rays, 1)).astype(int)
    frame, _ = images.read_image(site / "frames" / "frame_0001.png")
    assert (expected != frame).any()  # the rays are there to be switched off
    shot = screenshot(site, "#frame=1&hide=rays&chrome=0", tmp_path)
    h, w = expected.shape[:2]
    assert np.abs(shot[:h, :w] - expected).max() <= SCREENSHOT_TOLERANCE


@pytest.mark.browser
def test_each_toggle_changes_exactly_its_layer(site, tmp_path):
    """In the browser, each layer off (and rays with markers off) is the render without that overlay."""
    frame, _ = images.read_image(site / "frames" / "frame_0002.png")
    h, w = frame.shape[:2]
    cases = [[layer] for layer in explorer.present_layers(config_data(site))] + [["rays", "markers"]]
    render = jobs.job_from_dict(CONFIG)
    for hidden in cases:
        off = CONFIG
        for layer in hidden:
            off = explorer.config_without(off, layer)
        job = jobs.job_from_dict(off, scene_of=render)  # its labels where the render's plan puts them
        expected = images.encode_srgb(renderer.render_frame(job, 2).image).astype(int)
        shot = screenshot(site, f"#frame=2&hide={','.join(hidden)}&chrome=0", tmp_path)
        assert np.abs(shot[:h, :w] - expected).max() <= SCREENSHOT_TOLERANCE, hidden


def config_data(site: Path) -> dict:
    return json.loads((site / "manifest.json").read_text())["config_data"]


def test_the_page_needs_nothing_outside_its_folder(site):
    root = site / "explorer"
    texts = {p: p.read_text() for p in root.rglob("*") if p.suffix in (".html", ".js", ".css")}
    assert set(p.name for p in texts) == {"index.html", "explorer.js", "explorer.css", "data.js"}
    for path, text in texts.items():
        assert "http" not in text and not re.search(r"""["'(]\s*//""", text), path
    refs = re.findall(r"""(?:src|href)="([^"]+)\"""", texts[root / "index.html"])
    data = json.loads(texts[root / "data.js"].split("=", 1)[1].rstrip(";\n"))
    refs += [f["file"] for f in data["frames"]] + [p[0] for f in data["frames"] for p in f["patches"].values()]
    assert len(refs) > FRAMES
    for ref in refs:
        target = (root / ref).resolve()
        assert target.is_file() and root.resolve() in target.parents, ref


def test_each_layer_off_is_the_render_without_it(site):
    """Frame + a layer's patch = the frame rendered with that overlay off, for every layer, its labels
    where the render's plan puts them (switching an overlay off moves no label); the patch covers only
    the pixels that differ."""
    data = json.loads((site / "explorer" / "data.js").read_text().split("=", 1)[1].rstrip(";\n"))
    assert {"rays", "markers", "view_volume", "image_plane", "virtual_eye", "labels", "matrix"} == set(data["layers"])
    frame, _ = images.read_image(site / "frames" / "frame_0002.png")
    render = jobs.job_from_dict(CONFIG)
    for layer in data["layers"]:
        off = jobs.job_from_dict(explorer.config_without(CONFIG, layer), scene_of=render)
        expected = images.encode_srgb(renderer.render_frame(off, 2).image).astype(int)
        composed = frame.astype(int).copy()
        patch = data["frames"][2]["patches"].get(layer)
        if patch is None:
            assert (composed == expected).all(), layer
            continue
        file, x, y, w, h = patch
        rgba, _ = images.read_image(site / "explorer" / file)
        assert set(np.unique(rgba[..., 3])) == {0, 255}, layer
        on = rgba[..., 3] == 255
        region = composed[y:y + h, x:x + w]
        assert (region[on] != rgba[..., :3][on]).any(axis=1).all(), layer  # only pixels that change
        region[on] = rgba[..., :3][on]
        assert (composed == expected).all(), layer


def dom(site: Path, url_tail: str, tmp: Path, log: list | None = None) -> str:
    return run_page(["--dump-dom", (site / "explorer" / "index.html").as_uri() + url_tail], tmp, log)


@pytest.mark.browser
def test_deep_links_restore_the_state(site, tmp_path):
    page = dom(site, "#frame=2&hide=rays,matrix,nonsense&chrome=0", tmp_path)
    body = re.search(r"<body[^>]*>", page).group(0)
    assert 'data-frame="2"' in body and 'data-hidden="rays,matrix"' in body and "bare" in body
    assert "frame 2 of 2: O = 1.0000, u = 1.0000" in page
    page = dom(site, "#frame=99", tmp_path)  # clamped to the last frame
    assert 'data-frame="2"' in re.search(r"<body[^>]*>", page).group(0)
    assert "theme-dark" in body and "--bg:rgb(26,26,28)" in body  # the dark theme's figure_background


@pytest.mark.browser
def test_view_shows_one_panel(site, tmp_path):
    frame, _ = images.read_image(site / "frames" / "frame_0000.png")
    shot = screenshot(site, "#frame=0&view=observer&chrome=0", tmp_path)
    w, h = CONFIG["image"]["width"], CONFIG["image"]["height"]
    assert np.abs(shot[:h, :w] - frame[:h, w:2 * w]).max() <= SCREENSHOT_TOLERANCE  # the panel, not the strip
    assert (shot[h:, :] == shot[h, 0]).all() and (shot[:, w:] == shot[0, w]).all()


def test_light_theme(tmp_path):
    light = dict(CONFIG, theme="light", sweep={"frames": 1}, overlay={"rays": False}, output={})
    projrender.render(light, tmp_path / "out")
    assert not (tmp_path / "out" / "explorer").exists()
    light["output"] = {"explorer": True}
    again = projrender.render(light, tmp_path / "out")
    assert again.summary.rendered == 0  # output.explorer is not in the digest: the frame stays
    body = re.search(r"<body[^>]*>", (tmp_path / "out" / "explorer" / "index.html").read_text()).group(0)
    assert "theme-light" in body and "--bg:rgb(255,255,255)" in body


@pytest.mark.browser
def test_keys_and_slider_change_the_frame(site, tmp_path):
    console = []
    page = dom(site, "?selftest#frame=1", tmp_path, console)
    assert console == []  # no errors, no failed loads, nothing logged
    found = re.search(r'<pre id="selftest">(.*?)</pre>', page, re.S)
    assert found, "the page's self-test did not run"
    steps = json.loads(html.unescape(found.group(1)))
    frames = [s[1] for s in steps[:8]]
    assert frames == [0, 1, 2, 1, 2, 2, 0, 0]  # Home, →, →, ←, End, → (at the end), Home, ← (at 0)
    assert steps[1][2] == "#frame=1"  # the address follows
    assert steps[8] == ["slider", 2, "#frame=2"]
    assert steps[9][0].startswith("toggle ") and "&hide=" in steps[9][2]
    assert steps[11] == ["playing", True] and steps[13] == ["playing", False]  # space plays, space pauses
    side = json.loads((site / "rays" / "frame_0002.json").read_text())["rays"]
    hovered = next(r for r in side if r["hit"] is not None)
    assert steps[14][:2] == ["hover", hovered["pixel"]]
    shown = steps[14][2]
    assert f"distance {hovered['distance']:.6g}" in shown
    assert f"depth    {hovered['depth']:.6g}" in shown
    assert steps[15] == ["pinned", shown]  # a click pins the record: moving away keeps it


def test_explore_bad_folder_is_one_error_line(tmp_path):
    run = subprocess.run([sys.executable, "-m", "projrender", "explore", str(tmp_path / "missing")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and run.stderr.startswith("error: ")
    assert not (tmp_path / "missing").exists()
    (tmp_path / "part").mkdir()
    (tmp_path / "part" / "manifest.json").write_text(json.dumps({"config_digest": "0" * 64, "frame_count": 2,
                                                                     "config_data": {"sweep": {"frames": 2}},
                                                                     "frames": [], "complete": False}))
    run = subprocess.run([sys.executable, "-m", "projrender", "explore", str(tmp_path / "part")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "not complete" in run.stderr
    assert not (tmp_path / "part" / "explorer").exists()


def test_far_plane_sampling_has_a_probes_layer(tmp_path):
    far = dict(CONFIG, sweep={"frames": 1}, overlay={"rays": {"grid": [3, 2], "sampling": "far-plane"}})
    projrender.render(far, tmp_path / "out")
    data = json.loads((tmp_path / "out" / "explorer" / "data.js").read_text().split("=", 1)[1].rstrip(";\n"))
    assert "probes" in data["layers"]
    file, x, y, w, h = data["frames"][0]["patches"]["probes"]
    frame, _ = images.read_image(tmp_path / "out" / "frames" / "frame_0000.png")
    rgba, _ = images.read_image(tmp_path / "out" / "explorer" / file)
    on = rgba[..., 3] == 255
    composed = frame.astype(int).copy()
    composed[y:y + h, x:x + w][on] = rgba[..., :3][on]
    assert (composed == np.asarray(projrender.frame(explorer.config_without(far, "probes"), 0))).all()


@pytest.mark.parametrize("layer", ["vanishing", "edges"])
def test_the_vanishing_points_and_the_edges_are_layers_of_their_own(tmp_path, layer):
    lesson = dict(CONFIG, sweep={"frames": 1}, overlay={"rays": False, "vanishing": {"directions": "auto"},
                                                        "edges": {"hidden": "dashed"}})
    projrender.render(lesson, tmp_path / "out")
    data = json.loads((tmp_path / "out" / "explorer" / "data.js").read_text().split("=", 1)[1].rstrip(";\n"))
    assert {"vanishing", "edges"} <= set(data["layers"])
    file, x, y, w, h = data["frames"][0]["patches"][layer]
    frame, _ = images.read_image(tmp_path / "out" / "frames" / "frame_0000.png")
    rgba, _ = images.read_image(tmp_path / "out" / "explorer" / file)
    on = rgba[..., 3] == 255
    composed = frame.astype(int).copy()
    composed[y:y + h, x:x + w][on] = rgba[..., :3][on]
    render = jobs.job_from_dict(lesson)  # the layer keeps the render's label plan
    off = jobs.job_from_dict(explorer.config_without(lesson, layer), scene_of=render)
    assert (composed == images.encode_srgb(renderer.render_frame(off, 0).image).astype(int)).all()
