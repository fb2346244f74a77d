"""The Python API: render() writes what the CLI writes, frame() equals the PNG, results show themselves."""

import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import projrender
from projrender.apps import cli
from projrender.errors import ConfigError
from projrender.output import images

from test_batch import batch_config, snapshot


def test_the_api_and_the_cli_write_identical_frames(tmp_path):
    raw = batch_config(frames=3)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(raw))
    result = projrender.render(path, tmp_path / "api")
    r = CliRunner().invoke(cli.main, ["render", str(path), "--out", str(tmp_path / "cli"), "-q"])
    assert r.exit_code == 0, r.output
    assert snapshot(tmp_path / "api") == snapshot(tmp_path / "cli")
    assert result.out_dir == tmp_path / "api" and len(result.frames) == 3
    assert result.manifest == json.loads((tmp_path / "api" / "manifest.json").read_text())
    assert [p.name for p in result.frames] == ["frame_0000.png", "frame_0001.png", "frame_0002.png"]


def test_a_mapping_renders_like_its_yaml_file_and_frames_select(tmp_path):
    raw = batch_config(frames=4)
    result = projrender.render(raw, tmp_path / "m", frames=[1, 3])
    assert sorted(p.name for p in (tmp_path / "m" / "frames").glob("*.png")) == ["frame_0001.png",
                                                                                 "frame_0003.png"]
    assert [e["index"] for e in result.manifest["frames"]] == [1, 3]
    with pytest.raises(ConfigError, match="not a frame of the sweep"):
        projrender.render(raw, tmp_path / "m", frames=[7])


def test_frame_equals_the_decoded_png_and_writes_nothing(tmp_path, monkeypatch):
    raw = batch_config(frames=3)
    raw["output"]["panels"] = "separate"
    monkeypatch.chdir(tmp_path)
    image = projrender.frame(raw, 2)
    panel = projrender.frame(raw, 2, panel="observer")
    assert list(tmp_path.iterdir()) == []  # nothing written
    projrender.render(raw, tmp_path / "out", frames="2")
    png, _ = images.read_image(tmp_path / "out" / "frames" / "frame_0002.png")
    assert image.dtype == np.uint8 and image.shape == png.shape and np.array_equal(image, png)
    panel_png, _ = images.read_image(tmp_path / "out" / "panels" / "observer" / "frame_0002.png")
    assert np.array_equal(panel, panel_png)
    with pytest.raises(ConfigError, match="no panel named 'side'"):
        projrender.frame(raw, 0, panel="side")


def test_results_display_themselves_in_a_notebook(tmp_path):
    raw = batch_config(frames=2)
    raw["output"]["animation"] = ["mp4"]
    image = projrender.frame(raw, 1)
    png = tmp_path / "shown.png"
    png.write_bytes(image._repr_png_())
    assert np.array_equal(images.read_image(png)[0], np.asarray(image))
    html = projrender.render(raw, tmp_path / "out")._repr_html_()
    assert html.startswith("<video") and "data:video/mp4;base64," in html


def test_importing_projrender_stays_light():
    import subprocess
    import sys

    code = "import sys, projrender; print(sorted(m for m in ('numba', 'embreex', 'OpenImageIO') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
