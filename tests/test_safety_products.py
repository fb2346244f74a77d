"""Every multi-file product (the explorer, the figure, the animations, a
reference set) is, after any failure, either the old one or the whole new
one; the manifest is checked the same way by every reader (render,
assemble, explore); a changed config's leftovers are reported."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from conftest import damage_pixels, read_only, scene_dict, tree_state
from projrender.apps.cli import main
from projrender.output.atomic import TMP_MARKER
from projrender.output.folder import LOCK_FILE

#: How long a command may take before the test gives up on it.
COMMAND_SECONDS = 300


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "projrender", *map(str, args)], capture_output=True, text=True,
                          timeout=COMMAND_SECONDS, cwd=cwd)


def one_error(r, status=2) -> str:
    """The one ``error:`` line of a failed command (no library's stray line, no traceback)."""
    assert r.returncode == status, (r.returncode, r.stderr)
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
    assert "Traceback" not in r.stderr and "libpng" not in r.stderr
    return r.stderr


def render_into(folder: Path, frames: int) -> Path:
    """folder/c.yaml (a small sweep with the explorer) rendered into folder/out."""
    raw = scene_dict(width=32, height=24, frames=frames, vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     output={"explorer": True}, panels=["primary", "observer"])
    raw["cameras"]["observer"] = {"eye": [5, 3, 5], "target": [0, 0, 0], "fov_y": 50, "near": 0.3, "far": 60}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "c.yaml").write_text(yaml.safe_dump(raw))
    r = cli("render", folder / "c.yaml", "--out", folder / "out", "--quiet")
    assert r.returncode == 0, r.stderr
    return folder / "out"


@pytest.fixture(scope="module")
def three_frames(tmp_path_factory) -> Path:
    return render_into(tmp_path_factory.mktemp("made"), 3).parent


def rendered(tmp_path, made: Path) -> Path:
    """A copy of the render in ``made`` (c.yaml and out/) in tmp_path; returns its out/."""
    shutil.copy(made / "c.yaml", tmp_path / "c.yaml")
    shutil.copytree(made / "out", tmp_path / "out", symlinks=True)
    return tmp_path / "out"


def state(folder: Path) -> dict:
    """tree_state without the output folder's lock file (it names its last holder: not an output)."""
    return {k: v for k, v in tree_state(folder).items() if not k.endswith(LOCK_FILE)}


def edit_manifest(out: Path, change) -> None:
    m = json.loads((out / "manifest.json").read_text())
    change(m)
    (out / "manifest.json").write_text(json.dumps(m))


# ------------------------------------------------------------------ explore


def test_a_damaged_sidecar_leaves_the_old_explorer(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    before = tree_state(out / "explorer")
    (out / "rays" / "frame_0001.json").write_text('{"rays": [')
    err = one_error(cli("explore", out))
    assert "rays/frame_0001.json: not a sidecar of this render" in err
    assert tree_state(out / "explorer") == before


def test_a_damaged_frame_leaves_the_old_explorer_and_names_why(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    before = tree_state(out / "explorer")
    damage_pixels(out / "frames" / "frame_0002.png")
    err = one_error(cli("explore", out))
    assert err.startswith(f"error: {out / 'frames' / 'frame_0002.png'}: cannot decode image (") and "()" not in err
    assert tree_state(out / "explorer") == before
    assert not [p for p in out.iterdir() if TMP_MARKER in p.name], "the staging folder was left"


#: Manifests a reader must refuse, each with the key its message names.
HOSTILE = {
    "index": (lambda m: m["frames"][1].update(index=10 ** 30), "frames[1].index: not a frame of the sweep"),
    "matrix": (lambda m: m["frames"][0]["cameras"]["primary"].update(clip_from_eye="eye"),
               "frames[0].cameras.primary.clip_from_eye: not a 4x4 matrix"),
    "sidecar": (lambda m: m["frames"][0]["files"].update(sidecar="/etc/passwd"),
                "frames[0].files.sidecar: not a relative path in a frame folder"),
    "climb": (lambda m: m["frames"][0]["files"].update(frame="frames/../../secret.png"),
              "frames[0].files.frame: not a relative path in a frame folder"),
    "count": (lambda m: m.update(frame_count=10 ** 30), "frame_count: not the config's sweep.frames"),
    "twice": (lambda m: m["frames"][2].update(index=1), "frames[2].index: frame 1 listed twice"),
    "animation": (lambda m: m.update(animations={"gif": {"file": "../x.gif"}}), "animations.gif.file"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_explore_and_assemble_refuse_a_hostile_manifest(tmp_path, three_frames, case):
    out = rendered(tmp_path, three_frames)
    secret = tmp_path / "secret.png"
    shutil.copyfile(out / "frames" / "frame_0000.png", secret)  # an image outside that must not be published
    change, key = HOSTILE[case]
    edit_manifest(out, change)
    before = state(tmp_path)
    for command in ("explore", "assemble"):  # in this process: nothing here is printed by a C library
        r = CliRunner().invoke(main, [command, str(out)])
        err = one_error(subprocess.CompletedProcess([], r.exit_code, r.stdout, r.stderr))
        assert f"{out / 'manifest.json'}: not a projrender manifest ({key}" in err, err
        assert state(tmp_path) == before


def test_an_absolute_frame_path_is_never_published(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    secret = tmp_path / "private.png"
    shutil.copyfile(out / "frames" / "frame_0000.png", secret)
    edit_manifest(out, lambda m: m["frames"][0]["files"].update(frame=str(secret)))
    one_error(cli("explore", out))
    published = [p for p in (out / "explorer").rglob("*") if p.is_file() and p.stat().st_ino == secret.stat().st_ino]
    assert not published


def test_a_frame_that_is_a_link_out_of_the_folder_is_refused(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    private = tmp_path / "private.png"
    os.replace(out / "frames" / "frame_0001.png", private)
    os.symlink(private, out / "frames" / "frame_0001.png")
    err = one_error(cli("explore", out))
    assert "frames/frame_0001.png: missing, or not a file in the folder" in err


def test_render_does_not_trust_a_hostile_manifest_and_writes_its_own(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    edit_manifest(out, HOSTILE["sidecar"][0])
    outside = {k: v for k, v in tree_state(tmp_path).items() if not k.startswith("out")}
    r = cli("render", tmp_path / "c.yaml", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "manifest.json").read_text())
    assert m["frames"][0]["files"]["sidecar"] == "rays/frame_0000.json"
    assert {k: v for k, v in tree_state(tmp_path).items() if not k.startswith("out")} == outside


@pytest.mark.slow
def test_a_killed_explore_leaves_the_old_explorer_and_the_next_one_cleans_up(tmp_path):
    out = render_into(tmp_path, 40)
    before = tree_state(out / "explorer")
    (out / "explorer" / "data.js").write_text((out / "explorer" / "data.js").read_text() + "\n// the old one\n")
    before = tree_state(out / "explorer")
    proc = subprocess.Popen([sys.executable, "-m", "projrender", "explore", str(out)], stderr=subprocess.PIPE)
    deadline = time.monotonic() + COMMAND_SECONDS
    staging = []
    while time.monotonic() < deadline and not staging and proc.poll() is None:
        staging = [p for p in out.iterdir() if TMP_MARKER in p.name and p.is_dir()
                   and len(list(p.rglob("*.png"))) >= 5]
        time.sleep(0.02)
    assert staging, "explore finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert tree_state(out / "explorer") == before, "a killed build changed the old explorer"
    r = cli("explore", out)
    assert r.returncode == 0, r.stderr
    assert not [p for p in out.iterdir() if TMP_MARKER in p.name], "the killed build's folder was left"
    assert "the old one" not in (out / "explorer" / "data.js").read_text()


# ------------------------------------------------------------------ render products


def test_a_failed_vector_figure_leaves_the_old_figure(tmp_path, monkeypatch):
    from projrender.apps import api
    from projrender.output.formats import VECTORS

    raw = scene_dict(width=32, height=24, frames=2, figure={"O": [0, 1], "width": 1200, "vector": ["svg"]})
    out = tmp_path / "out"
    api.render(raw, out)
    before = {p.name: p.read_bytes() for p in out.glob("figure.*")}
    assert set(before) == {"figure.png", "figure.svg"}
    raw["figure"]["O"] = [0, 0.5, 1]
    svg = VECTORS.get("svg")

    def broken(path, doc):
        raise OSError(28, "No space left on device", str(path))
    monkeypatch.setattr(type(svg), "write", lambda self, path, doc: broken(path, doc))
    with pytest.raises(OSError):
        api.render(raw, out)
    assert {p.name: p.read_bytes() for p in out.glob("figure.*")} == before
    assert not [p for p in out.iterdir() if TMP_MARKER in p.name]


def test_a_failed_animation_leaves_the_old_animations(tmp_path, monkeypatch):
    from projrender.apps import api
    from projrender.errors import WriteError
    from projrender.output.formats import ANIMATIONS

    raw = scene_dict(width=32, height=24, frames=3, vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     output={"animation": ["mp4", "gif"]})
    out = tmp_path / "out"
    api.render(raw, out)
    before = {p.name: p.read_bytes() for p in out.glob("test.*")}
    assert set(before) == {"test.mp4", "test.gif"}
    raw["scene"]["background"] = [0.2, 0.2, 0.2]
    gif = ANIMATIONS.get("gif")

    def broken(self, path, frames, output):
        for _ in frames:
            pass
        raise WriteError(28, "No space left on device", str(path))
    monkeypatch.setattr(type(gif), "write", broken)
    with pytest.raises(WriteError, match=f"writing {out / 'test.gif'}$"):
        api.render(raw, out)
    assert {p.name: p.read_bytes() for p in out.glob("test.*")} == before, "the MP4 was replaced alone"


def test_an_explorer_of_an_earlier_config_is_reported(tmp_path, three_frames):
    out = rendered(tmp_path, three_frames)
    raw = yaml.safe_load((tmp_path / "c.yaml").read_text())
    raw["output"]["explorer"] = False
    raw["scene"]["background"] = [0.3, 0.3, 0.3]
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(raw))
    r = cli("render", tmp_path / "c.yaml", "--out", out)
    assert r.returncode == 0, r.stderr
    assert (f"warning: explorer/ shows an earlier render, not this one; run projrender explore {out} to update "
            f"it, or remove it") in r.stderr.splitlines()


# ------------------------------------------------------------------ compare --update


def reference_set(tmp_path, n=4):
    """refs/frames and res/frames: n small PNGs each, every result differing from its reference."""
    from projrender.output.images import write_png

    for side, value in (("refs", 10), ("res", 200)):
        for i in range(n):
            write_png(tmp_path / side / "frames" / f"f{i}.png", np.full((4, 4, 3), value, np.uint8))
    return tmp_path / "refs" / "frames", tmp_path / "res" / "frames"


def test_update_with_an_unreadable_result_changes_nothing(tmp_path):
    ref, res = reference_set(tmp_path)
    (res / "f3.png").write_bytes((res / "f3.png").read_bytes()[:40])
    before = tree_state(tmp_path / "refs")
    err = one_error(cli("compare", ref, res, "--update"))
    assert "f3.png: cannot read image (" in err and "()" not in err
    assert tree_state(tmp_path / "refs") == before


def test_update_into_a_read_only_folder_is_one_error_line(tmp_path):
    ref, res = reference_set(tmp_path)
    before = tree_state(tmp_path / "refs")
    with read_only(tmp_path / "refs"):
        err = one_error(cli("compare", ref, res, "--update"))
    assert err == (f"error: {ref}: cannot update the references ({tmp_path / 'refs'} is read-only); "
                   f"nothing was changed\n")
    assert tree_state(tmp_path / "refs") == before


def test_update_replaces_the_set_whole(tmp_path):
    ref, res = reference_set(tmp_path)
    (ref / "notes.txt").write_text("kept")  # not an image: the set keeps it
    (ref / "gone.png").write_bytes((ref / "f0.png").read_bytes())  # no result: removed
    r = cli("compare", ref, res, "--update")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in ref.iterdir()) == ["f0.png", "f1.png", "f2.png", "f3.png", "notes.txt"]
    assert all((ref / f"f{i}.png").read_bytes() == (res / f"f{i}.png").read_bytes() for i in range(4))
    assert not [p for p in ref.parent.iterdir() if TMP_MARKER in p.name]
