"""The README's Quick start: exactly two commands, and they work."""

import re
import shlex
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT


def quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = re.search(r"^## Quick start\n(.*?)^## ", text, re.S | re.M).group(1)
    block = re.search(r"```\w*\n(.*?)```", section, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def test_quick_start_has_exactly_two_commands():
    install_and_render, install_and_test = quick_start()
    assert "pip install ." in install_and_render and "render configs/transition.yaml" in install_and_render
    assert 'pip install ".[test]"' in install_and_test and "pytest" in install_and_test


def test_ci_runs_the_readme_test_command():
    _, install_and_test = quick_start()
    assert install_and_test in (ROOT / ".ci" / "run").read_text().splitlines()


@pytest.mark.slow
def test_the_render_command_renders_the_main_job(tmp_path):
    """The render half of the first command, as written, from a copy of the
    repository's configs (the install half is what this environment did)."""
    install, render = quick_start()[0].split(" && ")
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    args = shlex.split(render)
    assert args[:3] == ["python3", "-m", "projrender"]
    r = subprocess.run([sys.executable, *args[1:]], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    frames = sorted((tmp_path / "outputs" / "transition" / "frames").glob("frame_*.png"))
    assert len(frames) == 120
    assert (tmp_path / "outputs" / "transition" / "manifest.json").is_file()


#: "A README a newcomer reads in five minutes": the reference lives in docs/.
MAX_README_LINES = 250


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= MAX_README_LINES


def test_the_readme_example_config_validates_and_renders(tmp_path):
    """The config the README shows is a real one: every frame validates, and
    its first frame renders (at a small size) with both panels."""
    import yaml

    from projrender.pipeline.jobs import job_from_dict
    from projrender.pipeline.renderer import render_frame

    text = (ROOT / "README.md").read_text()
    raw = yaml.safe_load(re.search(r"^## A config\n\n```yaml\n(.*?)```", text, re.S | re.M).group(1))
    raw["image"] = {"width": 96, "height": 54}
    job = job_from_dict(raw, tmp_path)
    assert len(job.frames) == raw["sweep"]["frames"]
    frame = render_frame(job, 0)
    assert set(frame.panels) == {"primary", "observer"} and frame.image.shape == (54, 192, 3)
