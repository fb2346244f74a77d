"""What C libraries print reaches the user inside projrender's own one line:
libpng's ``libpng error: ...`` (written by the library itself to fd 2)
becomes the reason in the ``error:`` or ``warning:`` line of render,
assemble, compare and explore; a failed removal names its path."""

import subprocess
import sys
import textwrap

import pytest
import yaml

from conftest import damage_pixels, read_only, scene_dict

#: How long a command may take.
COMMAND_SECONDS = 300


def cli(*args):
    return subprocess.run([sys.executable, "-m", "projrender", *map(str, args)], capture_output=True, text=True,
                          timeout=COMMAND_SECONDS)



@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """A render of 2 frames whose frame 1 is damaged, and a copy of its frames as references."""
    root = tmp_path_factory.mktemp("damaged")
    raw = scene_dict(width=32, height=24, frames=2, vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     output={"animation": ["gif"]})
    (root / "c.yaml").write_text(yaml.safe_dump(raw))
    assert cli("render", root / "c.yaml", "--out", root / "out", "--quiet").returncode == 0
    refs = root / "refs"
    refs.mkdir()
    for p in (root / "out" / "frames").iterdir():
        (refs / p.name).write_bytes(p.read_bytes())
    damage_pixels(root / "out" / "frames" / "frame_0001.png")
    return root


def test_the_library_prints_this_damage_itself(damaged):
    """The control: read without projrender's capture, OpenImageIO's libpng
    writes its own line to stderr (what the commands must not let through)."""
    code = textwrap.dedent(f"""
        import OpenImageIO as oiio
        inp = oiio.ImageInput.open({str(damaged / "out" / "frames" / "frame_0001.png")!r})
        inp.read_image(inp.spec().format)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=COMMAND_SECONDS)
    assert "libpng error: IDAT" in r.stderr


@pytest.mark.parametrize("command", ["assemble", "explore", "compare"])
def test_a_damaged_frame_is_one_line_with_its_reason(damaged, command):
    frame = damaged / "out" / "frames" / "frame_0001.png"
    args = {"assemble": [damaged / "out"], "explore": [damaged / "out"],
            "compare": [damaged / "refs", damaged / "out" / "frames"]}[command]
    r = cli(command, *args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: ") and "libpng" not in r.stderr, r.stderr
    if command == "assemble":
        assert "1 of 2 frames are missing or damaged (1)" in r.stderr
    else:
        assert r.stderr.startswith(f"error: {frame}: cannot decode image (IDAT: "), r.stderr
    assert "()" not in r.stderr and "no reason given" not in r.stderr


def test_a_render_over_a_damaged_frame_warns_once_with_the_reason(damaged, tmp_path):
    out = tmp_path / "out"
    subprocess.run(["cp", "-a", str(damaged / "out"), str(out)], check=True)
    cut = out / "frames" / "frame_0000.png"
    cut.write_bytes(cut.read_bytes()[:300])  # its header cut short too
    r = cli("render", damaged / "c.yaml", "--out", out)
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stderr.splitlines() if not line.startswith("rendering ")]
    assert [line for line in lines if "frame_0001" in line] == [
        next(line for line in lines if line.startswith("warning: frame 1: frames/frame_0001.png is damaged (IDAT: "))]
    assert "warning: frame 0: frames/frame_0000.png is damaged (cut short: no IEND chunk); rendering it again" in lines
    assert not [line for line in lines if "libpng" in line]


def test_capture_passes_other_lines_on_and_nests(tmp_path):
    """Lines that are not a library's reach stderr as they were; a capture
    inside another shares the outer one's list."""
    code = textwrap.dedent("""
        import os
        from projrender.output.native import library_messages
        with library_messages() as outer:
            os.write(2, b"libpng error: first\\n")
            with library_messages() as inner:
                os.write(2, b"someone else's line\\nlibpng warning: second\\n")
            assert inner is outer
        print(outer)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=COMMAND_SECONDS)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "['first', 'second']"
    assert r.stderr == "someone else's line\n"


def test_a_tree_that_cannot_be_removed_names_the_path(tmp_path):
    from projrender.errors import RemoveError
    from projrender.output.staging import remove_tree

    (tmp_path / "tree" / "locked").mkdir(parents=True)
    (tmp_path / "tree" / "locked" / "file").write_text("x")
    with read_only(tmp_path / "tree" / "locked"), pytest.raises(RemoveError) as caught:
        remove_tree(tmp_path / "tree")
    assert str(caught.value).startswith(f"cannot remove {tmp_path / 'tree' / 'locked' / 'file'}: ")
