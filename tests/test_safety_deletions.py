"""projrender deletes only files it can prove it made (listed with their
sha256 in its own records, or carrying its mark), never follows a symbolic
link out of the output folder (a linked frame folder is refused before
anything is written) and says what it removed and what it left."""

import os
import re

import numpy as np
import OpenImageIO as oiio
import pytest
import yaml
from click.testing import CliRunner

from conftest import scene_dict, tree_state
from projrender.apps import cli

FRAMES = 3


def config(tmp_path, frames=FRAMES, name="c.yaml", **output) -> str:
    raw = scene_dict(width=24, height=16, frames=frames, vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     panels=["primary", "observer"], output=output)
    raw["cameras"]["observer"] = {"eye": [5, 3, 5], "target": [0, 0, 0], "fov_y": 50, "near": 0.3, "far": 60}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def render(cfg, out, *args):
    return CliRunner().invoke(cli.main, ["render", cfg, "--out", str(out), *args])


def plain_png(path):
    """A PNG projrender did not write: no digest or record in its header."""
    path.parent.mkdir(parents=True, exist_ok=True)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), oiio.ImageSpec(4, 4, 3, oiio.UINT8))
    out.write_image(np.full((4, 4, 3), 200, np.uint8))
    out.close()


def outside_of(tmp_path, out):
    """tree_state of tmp_path without the output folder (and the config files)."""
    name = out.relative_to(tmp_path).as_posix()
    return {k: v for k, v in tree_state(tmp_path).items()
            if k != name and not k.startswith(name + "/") and not k.endswith(".yaml")}


@pytest.mark.parametrize("linked", ["aov", "frames", "panels/primary", "explorer"])
def test_a_linked_frame_folder_is_refused_before_anything_is_written(tmp_path, linked):
    other_disk = tmp_path / "other_disk"
    other_disk.mkdir()
    (other_disk / "thesis.txt").write_text("four years of work")
    (other_disk / "primary_0099.exr").write_bytes(b"not ours either")
    out = tmp_path / "out"
    (out / linked).parent.mkdir(parents=True)
    os.symlink(other_disk, out / linked)
    before_out, before = tree_state(out), outside_of(tmp_path, out)
    r = render(config(tmp_path, aovs=["depth"], panels="separate"), out, "--quiet")
    assert r.exit_code == 2, r.output
    assert r.stderr == (f"error: --out {out}: {linked} is a symbolic link to {other_disk}; projrender writes and "
                        f"deletes only inside its output folder: replace the link by a folder\n"), r.stderr
    assert outside_of(tmp_path, out) == before
    assert tree_state(out) == before_out, "something was written into the output folder"


def test_files_it_did_not_make_are_left_and_named(tmp_path):
    out = tmp_path / "out"
    assert render(config(tmp_path, frames=5, aovs=["depth"]), out, "--quiet").exit_code == 0
    (out / "aov" / "thesis.txt").write_text("not a frame")
    plain_png(out / "frames" / "frame_0042.png")  # numbered past the sweep's end, but not ours
    elsewhere = tmp_path / "elsewhere.png"
    plain_png(elsewhere)
    os.symlink(elsewhere, out / "frames" / "frame_0043.png")  # a link: never followed, never removed
    before = outside_of(tmp_path, out)
    r = render(config(tmp_path, frames=FRAMES), out)  # shorter, and no AOVs
    assert r.exit_code == 0, r.output
    warnings = [line for line in r.stderr.splitlines() if line.startswith("warning: ")]
    # before rendering: frames 3 and 4 (frame PNG, 2 AOVs, sidecar each) past the end; after: the
    # AOVs of frames 0-2, which this config does not make; the unproven ones are named once
    assert warnings == ["warning: removed 8 files past the sweep's last frame (aov/ 4, frames/ 2, rays/ 2)",
                        "warning: removed 6 files of an earlier config (aov/ 6)",
                        "warning: left 3 files that projrender did not make or cannot prove it made "
                        "(aov/thesis.txt, frames/frame_0042.png, frames/frame_0043.png); move them away"], r.stderr
    assert (out / "aov" / "thesis.txt").read_text() == "not a frame"
    assert (out / "frames" / "frame_0042.png").is_file() and (out / "frames" / "frame_0043.png").is_symlink()
    assert sorted(p.name for p in (out / "aov").iterdir()) == ["thesis.txt"]
    assert outside_of(tmp_path, out) == before


def test_every_removal_is_counted(tmp_path):
    """What the warnings count is what left the folder, file for file."""
    out = tmp_path / "out"
    assert render(config(tmp_path, frames=5, aovs=["depth", "normal"], panels="separate", vector=["svg"]),
                  out, "--quiet").exit_code == 0
    before = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    r = render(config(tmp_path, frames=2), out)
    assert r.exit_code == 0, r.output
    after = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    counted = sum(int(n) for n in re.findall(r"^warning: removed (\d+) files", r.stderr, re.M))
    gone = before - after
    assert counted == len(gone) > 0, (r.stderr, sorted(gone))


def test_a_figure_of_an_earlier_config_is_removed_and_a_foreign_one_left(tmp_path):
    out = tmp_path / "out"
    raw = yaml.safe_load(open(config(tmp_path, frames=2)))
    raw["figure"] = {"O": [0, 1], "width": 400}
    (tmp_path / "fig.yaml").write_text(yaml.safe_dump(raw))
    assert render(str(tmp_path / "fig.yaml"), out, "--quiet").exit_code == 0
    assert (out / "figure.png").is_file()
    r = render(config(tmp_path, frames=2), out)
    assert r.exit_code == 0, r.output
    assert not (out / "figure.png").exists()
    assert "figure.png" in re.search(r"^warning: removed 1 file of an earlier config \((.*)\)$", r.stderr, re.M)[1]
    plain_png(out / "figure.png")
    r = render(config(tmp_path, frames=2), out)
    assert (out / "figure.png").is_file()
    assert "left 1 file that projrender did not make or cannot prove it made (figure.png); move it away" in r.stderr
