"""The explorer exact for any set of hidden layers, in the real Chromium.

For two renders (the tiny one of test_explorer, and a lesson with every
layer there is: far-plane probes, the vanishing points, feature edges, the
real camera, ray labels, an ndc panel), in every frame, every pair of
layers and all of them off: the page at ``#hide=A,B`` equals ``projrender.frame`` of the
config with those overlays switched off, written out here key by key.

Chromium shows each state in an iframe of one page, all in one screenshot.
"""

import copy
import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from conftest import chromium
from test_explorer import CONFIG

import projrender
from projrender.output import images

#: What each layer's switch is in a config, written out (not the explorer's own map).
OFF = {
    "rays": ("rays", "show"), "markers": ("rays", "markers"), "probes": ("rays", "probes"),
    "view_volume": ("view_volume", "show"), "image_plane": ("image_plane", "show"),
    "virtual_eye": ("virtual_eye", "show"), "vanishing": ("vanishing", "show"), "edges": ("edges", "show"),
    "labels": ("labels", "titles"), "matrix": ("labels", "matrix"),
}
#: The issue's measure: at most this share of pixels off by more than 2/255,
#: none by more than 24/255 outside label text (measured: none past 2).
OFF_SHARE = 0.001
SMALL, LARGE = 2, 24

LESSON = copy.deepcopy(CONFIG)
LESSON.update(name="lesson", panels=["primary", "observer", "ndc"], layout="row",
              image={"width": 200, "height": 130, "samples": 1},
              sweep={"frames": 2, "vary": {"cameras.primary.O": {"from": 0.2, "to": 0.9}}},
              overlay={"rays": {"grid": [3, 2], "sampling": "far-plane", "labels": True},
                       "virtual_eye": {"camera": True}, "vanishing": {"directions": "auto"},
                       "edges": {"hidden": "dashed"}})


def without(config: dict, hidden) -> dict:
    """``config`` with the overlays of ``hidden`` switched off, by hand."""
    out = copy.deepcopy(config)
    for layer in hidden:
        section, key = OFF[layer]
        value = out.setdefault("overlay", {}).setdefault(section, {})
        if value is False or value is True:
            value = out["overlay"][section] = {}
        value[key] = False
    return out


def page_states(site: Path, fragments: list[str], width: int, height: int, tmp: Path) -> list[np.ndarray]:
    """The explorer of ``site`` at each fragment, side by side in iframes of
    one page, as Chromium shows it: one (height, width, 3) array per fragment."""
    columns = max(1, 1600 // width)
    rows = -(-len(fragments) // columns)
    frames = "".join(
        f'<iframe src="{(site / "explorer" / "index.html").as_uri()}{frag}" style="position:absolute;border:0;'
        f'left:{(i % columns) * width}px;top:{(i // columns) * height}px;width:{width}px;height:{height}px" '
        f'scrolling="no"></iframe>' for i, frag in enumerate(fragments))
    grid = tmp / "grid.html"
    grid.write_text(f"<!DOCTYPE html><html><body style='margin:0;background:#fff'>{frames}</body></html>")
    shot = tmp / "grid.png"
    chromium(["--force-color-profile=srgb", "--hide-scrollbars", "--virtual-time-budget=20000",
              f"--screenshot={shot}", f"--window-size={columns * width},{rows * height + 100}", grid.as_uri()],
             tmp / "profile", timeout=300)
    pixels = images.read_image(shot)[0][..., :3].astype(int)
    return [pixels[(i // columns) * height:(i // columns + 1) * height, (i % columns) * width:(i % columns + 1) * width]
            for i in range(len(fragments))]


def text_pixels(config: dict, k: int) -> np.ndarray:
    """(H, W) bool: label text (the frame's pixels that differ from it with every label off, and the
    label strip)."""
    bare = copy.deepcopy(config)
    bare.setdefault("overlay", {})["labels"] = {"show": False}
    if isinstance(bare["overlay"].get("rays"), dict):
        bare["overlay"]["rays"] = dict(bare["overlay"]["rays"], labels=False, legend=False)
    full, plain = np.asarray(projrender.frame(config, k)), np.asarray(projrender.frame(bare, k))
    text = np.ones(full.shape[:2], bool)  # the label strip under the panels (none without labels) is all text
    h = min(full.shape[0], plain.shape[0])
    text[:h] = np.any(full[:h] != plain[:h], axis=-1)
    return text


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.parametrize("name", ["tiny", "lesson"])
def test_every_pair_of_layers_and_all_off_are_the_render_without_them(name, tmp_path):
    config = CONFIG if name == "tiny" else LESSON
    site = tmp_path / "out"
    projrender.render(config, site)
    data = json.loads((site / "explorer" / "data.js").read_text().split("=", 1)[1].rstrip(";\n"))
    layers = data["layers"]
    expected_layers = ["rays", "markers", "view_volume", "image_plane", "virtual_eye", "labels", "matrix"]
    if name == "lesson":
        expected_layers = ["rays", "markers", "probes", "view_volume", "image_plane", "virtual_eye", "vanishing",
                           "edges", "labels", "matrix"]
    assert layers == expected_layers
    cases = [(f["index"], list(pair)) for f in data["frames"] for pair in itertools.combinations(layers, 2)]
    cases += [(f["index"], layers) for f in data["frames"]]
    shots = page_states(site, [f"#frame={k}&hide={','.join(c)}&chrome=0" for k, c in cases], data["width"],
                        data["height"], tmp_path)
    text = {f["index"]: text_pixels(config, f["index"]) for f in data["frames"]}
    for (k, hidden), shot in zip(cases, shots):
        expected = np.asarray(projrender.frame(without(config, hidden), k)).astype(int)
        assert shot.shape == expected.shape
        err = np.abs(shot - expected).max(axis=-1)
        assert (err > SMALL).mean() <= OFF_SHARE and err[~text[k]].max() <= LARGE, (k, hidden, (err > SMALL).mean(),
                                                                                    err.max())
