"""``projrender render``'s summary (issue 21): every product the run wrote
(the animations, figure.png and its vector files, explorer/index.html, the
manifest), and the time of each step apart: the frames (their rate from
their own time alone), the animations, the figure, the explorer."""

import re
import subprocess
import sys

import pytest
import yaml

import projrender

from conftest import scene_dict

FRAMES = 3
CONFIG = scene_dict(frames=FRAMES, vary={"cameras.primary.O": [0, 0.5, 1]}, name="full",
                    output={"explorer": True, "animation": ["mp4", "gif"]},
                    figure={"O": [0, 1], "vector": ["svg", "pdf"]})
#: name: file, relative to the output folder, in the order the summary lists them.
PRODUCTS = {"mp4": "full.mp4", "gif": "full.gif", "figure": "figure.png", "figure.svg": "figure.svg",
            "figure.pdf": "figure.pdf", "manifest": "manifest.json", "explorer": "explorer/index.html"}
SECONDS = r"\d+\.\d s"


def render(config, out, *args) -> list[str]:
    r = subprocess.run([sys.executable, "-m", "projrender", "render", str(config), "--out", str(out), *args],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "full.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    return path


def product_lines(lines: list[str]) -> dict[str, str]:
    """{name: the rest of its line} of the product lines (``name: PATH ...``)."""
    found = {}
    for line in lines[2:]:
        name, _, rest = line.partition(": ")
        found[name] = rest
    return found


def test_the_summary_names_every_product_and_times_each_step(config, tmp_path):
    out = tmp_path / "out"
    lines = render(config, out)
    assert re.fullmatch(rf"3 frames rendered, 0 already done, in {SECONDS} with .* -> {re.escape(str(out))}",
                        lines[0]), lines[0]
    assert re.fullmatch(rf"time: frames {SECONDS} \(\d+\.\d\d frames/s\), animations {SECONDS}, "
                        rf"figure {SECONDS}, explorer {SECONDS}", lines[1]), lines[1]
    products = product_lines(lines)
    assert list(products) == list(PRODUCTS), lines
    for name, file in PRODUCTS.items():
        path = out / file
        assert products[name].startswith(f"{path}") and path.is_file(), (name, products[name])
        assert "up to date" not in products[name]
    assert "3 frames" in products["mp4"] and "a preview" in products["gif"] and "dpi" in products["figure"]
    again = render(config, out)  # nothing to do: every product is listed, kept
    assert again[0].startswith("0 frames rendered, 3 already done")
    assert re.fullmatch(rf"time: frames {SECONDS} \(none rendered\), animations {SECONDS}, figure {SECONDS}, "
                        rf"explorer {SECONDS}", again[1]), again[1]
    kept = product_lines(again)
    assert list(kept) == list(PRODUCTS)
    assert all(kept[name].endswith("(up to date)") for name in PRODUCTS if name != "manifest"), again
    assert kept["manifest"] == str(out / "manifest.json")


def test_the_frame_rate_is_the_frames_alone(tmp_path):
    result = projrender.render(CONFIG, tmp_path / "out")
    s = result.summary
    assert list(s.steps) == ["frames", "animations", "figure", "explorer"]
    assert sum(s.steps.values()) <= s.seconds  # each step counted once, the products not in the frames' time
    assert s.steps["explorer"] > 0 and s.steps["figure"] > 0
    assert s.frames_per_second == FRAMES / s.steps["frames"]
    assert [p.relative_to(tmp_path / "out").as_posix() for p in s.products] == list(PRODUCTS.values())
    assert all(s.products.values())


def test_a_render_without_products_lists_its_manifest(tmp_path, config):
    """A shard (not the whole sweep) writes its manifest part only; a config
    without animations, figure or explorer, the manifest only."""
    out = tmp_path / "out"
    lines = render(config, out, "--shard", "1/2")
    assert re.fullmatch(rf"time: frames {SECONDS} \(\d+\.\d\d frames/s\)", lines[1]), lines
    assert lines[2:] == [f"manifest: {out / 'manifest.shard-1-of-2.json'}"]
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(scene_dict(frames=2)))
    lines = render(plain, tmp_path / "plain")
    assert re.fullmatch(rf"time: frames {SECONDS} \(\d+\.\d\d frames/s\)", lines[1]), lines
    assert lines[2:] == [f"manifest: {tmp_path / 'plain' / 'manifest.json'}"]


def test_a_figure_only_run_lists_the_vector_files(config, tmp_path):
    out = tmp_path / "out"
    lines = render(config, out, "--figure")
    assert re.fullmatch(rf"figure -> {re.escape(str(out / 'figure.png'))} \(.* dpi.*\) in {SECONDS}", lines[0]), lines
    assert lines[1:] == [f"figure.svg -> {out / 'figure.svg'}", f"figure.pdf -> {out / 'figure.pdf'}"]
    assert (out / "figure.svg").is_file() and (out / "figure.pdf").is_file()
