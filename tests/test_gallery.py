"""docs/gallery.md is current with configs/*.yaml, and docs/make_gallery.py makes it."""

import importlib.util
import json
import re
import shutil

import numpy as np

import pytest

from conftest import ROOT


def gallery_script():
    spec = importlib.util.spec_from_file_location("make_gallery", ROOT / "docs" / "make_gallery.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gallery = gallery_script()
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
#: The script's own test: panels small enough to render in a few seconds, a sheet just wide enough for 5 frames.
TINY_PANELS = (64, 36)
TINY_SHEET_PX = 320
#: The themes' backgrounds in 8-bit sRGB (schema/theme.py: [0.98, 0.98, 0.97] and [0.05, 0.05, 0.07]).
THEME_BACKGROUNDS = {"light": np.array([250, 250, 247]), "dark": np.array([13, 13, 18])}


def test_the_checked_in_gallery_is_current_with_the_configs():
    """Every config and theme is in gallery.md and index.json with the config's
    current sha256 and the script's settings; every linked image exists and is
    the one recorded. Fails (saying to run the script) after a config is edited."""
    assert CONFIGS
    assert gallery.check(ROOT / "docs", CONFIGS) == []


@pytest.mark.slow
def test_the_checked_in_gallery_images_are_what_the_code_renders(tmp_path):
    """The gallery's check compares config hashes; a change to the renderer
    needs the images made again too (renders are deterministic: pixels equal)."""
    out = tmp_path / "docs"
    assert gallery.main(["--out", str(out), "--threads", "2"]) == 0
    made = sorted(p.name for p in (out / "gallery").glob("*.png"))
    assert made == sorted(p.name for p in (ROOT / "docs" / "gallery").glob("*.png"))
    stale = [name for name in made if not np.array_equal(gallery.read_png(out / "gallery" / name),
                                                        gallery.read_png(ROOT / "docs" / "gallery" / name))]
    assert stale == [], f"{stale}: the renderer changed since; run `python3 docs/make_gallery.py`"


def test_the_checked_in_gallery_shows_every_config_in_both_themes():
    text = (ROOT / "docs" / "gallery.md").read_text()
    links = set(re.findall(r"\]\((gallery/[^)]+\.png)\)", text))
    for config in CONFIGS:
        assert f"## {config.stem}\n" in text
        for theme in ("light", "dark"):
            assert f"gallery/{config.stem}-{theme}.png" in links
            has_figure = "\nfigure:" in "\n" + config.read_text()
            assert (f"gallery/{config.stem}-{theme}-figure.png" in links) == has_figure, config.name


@pytest.mark.slow
def test_the_script_renders_a_config_in_both_themes(tmp_path):
    config = tmp_path / "configs" / "transition.yaml"
    config.parent.mkdir()
    shutil.copy(ROOT / "configs" / "transition.yaml", config)
    out = tmp_path / "docs"
    args = ["--config", str(config), "--size", "x".join(map(str, TINY_PANELS)),
            "--figure-width", str(TINY_SHEET_PX), "--out", str(out), "--threads", "1"]
    assert gallery.main(args) == 0
    assert gallery.check(out, [config], size=TINY_PANELS, figure_width=TINY_SHEET_PX) == []
    assert gallery.main(args + ["--check"]) == 0

    text = (out / "gallery.md").read_text()
    assert "The main job: the perspective-to-orthographic transition" in text  # the config's opening comment
    index = json.loads((out / "gallery" / "index.json").read_text())
    assert [(e["theme"], e["settings"]["frame"]) for e in index["entries"]] == [("light", 59), ("dark", 59)]
    frames = {t: gallery.read_png(out / "gallery" / f"transition-{t}.png") for t in ("light", "dark")}
    for image in frames.values():
        assert image.shape == (TINY_PANELS[1], 2 * TINY_PANELS[0], 3)  # primary and observer in a row
    for theme, image in frames.items():  # the theme's background, not the config's [0.06, 0.07, 0.09]:
        sky = image[0, TINY_PANELS[0] - 2]  # the primary panel's top-right corner, above the horizon
        assert np.abs(sky.astype(int) - THEME_BACKGROUNDS[theme]).max() <= 1, theme
    sheet = gallery.read_png(out / "gallery" / "transition-light-figure.png")
    assert sheet.shape[1] == TINY_SHEET_PX

    config.write_text(config.read_text() + "\n# edited\n")
    problems = gallery.check(out, [config], size=TINY_PANELS, figure_width=TINY_SHEET_PX)
    assert len(problems) == 1 and "changed" in problems[0] and "run `python3 docs/make_gallery.py`" in problems[0]
    assert gallery.main(args + ["--check"]) == 1
    assert gallery.check(out, [config]) != []  # made with other settings than the script's


def test_a_bad_config_writes_nothing(tmp_path, capsys):
    config = tmp_path / "bad.yaml"
    text = (ROOT / "configs" / "ndc.yaml").read_text()
    config.write_text(text.replace("image: {width: 640, height: 360}", "image: {width: 640, height: 360, samples: 0}"))
    out = tmp_path / "docs"
    assert gallery.main(["--config", str(config), "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "image.samples" in err[0] and "light" in err[0]
    assert not out.exists()
