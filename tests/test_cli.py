"""The CLI as a user meets it: bad input exits 2 with one clear message, no traceback, nothing written."""

import json
import re
import subprocess
import textwrap

import numpy as np
import pytest
from click.testing import CliRunner

from projrender.apps import api, cli
from projrender.maths import projection

CAMERA = "cameras:\n  primary: {eye: [0, 0, 5], fov_y: 40, near: 0.5, far: 30}\n"
SPHERE = "scene: {objects: [{shape: sphere, radius: 1}]}\n"

BAD_CONFIGS = {
    "misspelt key": ("cameras:\n  primary: {eye: [0, 0, 5], fov: 40}\n",
                     "cameras.primary: unknown key 'fov'; did you mean 'fov_y'?"),
    "O above one": ("cameras:\n  primary: {eye: [0, 0, 5], O: 1.5}\n", "cameras.primary.O: must be in [0, 1], got 1.5"),
    "near zero": ("cameras:\n  primary: {eye: [0, 0, 5], near: 0}\n", "cameras.primary.near: must be > 0"),
    "far below near": ("cameras:\n  primary: {eye: [0, 0, 5], near: 2, far: 1}\n",
                       "cameras.primary: far (1.0) must be greater than near (2.0)"),
    "singular pose": ("cameras:\n  primary: {eye: [0, 5, 0], up: [0, 1, 0]}\n", "cameras.primary: eye/target/up: up is parallel"),
    "unknown shape": (CAMERA + "scene: {objects: [{shape: sphear}]}\n", "did you mean 'sphere'?"),
    "negative radius": (CAMERA + "scene: {objects: [{shape: sphere, radius: -1}]}\n",
                        "scene.objects[0].radius: must be > 0, got -1.0"),
    "missing mesh": (CAMERA + "scene: {objects: [{mesh: models/none.obj}]}\n",
                     "scene.objects[0].mesh: file not found"),
    "unreadable mesh": (CAMERA + "scene: {objects: [{mesh: garbage.obj}]}\n", "garbage.obj"),
    "vary beyond range": (CAMERA + "sweep: {frames: 10, vary: {cameras.primary.O: {from: 0, to: 1.5}}}\n",
                          "sweep.vary.cameras.primary.O.to: must be in [0, 1], got 1.5"),
    "vary unknown key": (CAMERA + "sweep: {frames: 4, vary: {cameras.primary.Oh: {from: 0, to: 1}}}\n",
                         "sweep.vary.cameras.primary.Oh: unknown key 'Oh'; did you mean 'O'?"),
    "vary list length": (CAMERA + "sweep: {frames: 3, vary: {cameras.primary.O: [0, 1]}}\n",
                         "sweep.vary.cameras.primary.O: a list needs one value per frame (3), got 2"),
    "vary breaks a rule midway": (
        "cameras:\n  primary: {eye: [0, 0, 5], near: 0.5, far: 10}\n"
        "sweep: {frames: 5, vary: {cameras.primary.near: {from: 1, to: 20}}}\n",
        "sweep.vary.cameras.primary.near.to: far (10.0) must be greater than near (20.0)"),
    "yaml syntax": ("cameras: [primary: {eye\n", "YAML syntax error at line"),
    "no primary": ("cameras:\n  top: {eye: [0, 5, 0.1]}\n", "cameras: a 'primary' camera is required"),
    "unknown panel": (CAMERA + "panels: [primary, side]\n", "panels[1]: no camera or panel kind named 'side'"),
    "colour out of range": (CAMERA + "scene: {objects: [{shape: box, color: [1, 2, 0]}]}\n",
                            "scene.objects[0].color[1]: must be in [0, 1], got 2.0"),
    "top-level typo": (CAMERA + "scenes: {}\n", "unknown key 'scenes'; did you mean 'scene'?"),
    "not a mapping": ("- a\n- b\n", "the top level must be a mapping"),
    # what a careless or adversarial user tried (each crashed or hung before)
    "not UTF-8": (b"name: t\xff\n" + CAMERA.encode(), "not UTF-8 text: byte 0xff at line 1, column 8"),
    "4301-digit integer": (CAMERA + "sweep: {frames: " + "9" * 4301 + "}\n",
                           "YAML error at line 3, column 17: an integer of 4301 digits (at most 100)"),
    "1000 nested lists": (CAMERA + "x: " + "[" * 1000 + "]" * 1000 + "\n", "nested deeper than 64 levels"),
    "frames 2**64 + 1": (CAMERA + f"sweep: {{frames: {2 ** 64 + 1}}}\n",
                         f"sweep.frames: {2 ** 64 + 1} frames exceed limits.frames (10000)"),
    "subnormal near": ("cameras:\n  primary: {eye: [0, 0, 5], near: 5e-324}\n",
                       "cameras.primary: these keys give no usable projection"),
    "eye at 1e308": ("cameras:\n  primary: {eye: [0, 0, 1e308]}\n",
                     "cameras.primary.eye[2]: must be within ±1e+15, got 1e+308"),
    "far 1e308": ("cameras:\n  primary: {eye: [0, 0, 5], far: 1e308}\n", "cameras.primary.far: must be within"),
    "oblique factor 1e308": ("cameras:\n  primary: {eye: [0, 0, 5], projection: {oblique: {factor: 1e308}}}\n",
                             "cameras.primary.projection.oblique.factor: must be within"),
    "unknown colormap": (CAMERA + "overlay: {rays: {colormap: viridls}}\n",
                         "overlay.rays.colormap: unknown colormap 'viridls'; did you mean 'viridis'?"),
    "caption attribute": (CAMERA + "figure: {O: [0, 1], caption: '{O.x}'}\n", "figure.caption: {O.x} is not a field it can show"),
    "huge image": (CAMERA + "image: {width: 100000, height: 100000}\n",
                   "image: a frame of 1 panel(s) of 100000x100000 pixels needs about 894 GiB "
                   "(limits.memory_gib: 8); lower image.width and image.height"),
    "huge ray grid": (CAMERA + "overlay: {rays: {grid: [100000, 100000]}}\n",
                      "overlay.rays.grid: 10000000000 sampled rays exceed limits.rays (100000)"),
    "duplicate key": (CAMERA + "image: {width: 8}\nimage: {height: 8}\n",
                      "key 'image' is given twice (lines 3 and 4); keep one"),
    "alias bomb": (CAMERA + "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
                   + "".join(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 8))
                   + "panels: *a7\n", "the YAML expands to more than 2000000 values"),
}


def run_in_process(args, cwd, monkeypatch):
    """The click command in this process (fast); SystemExit codes as a shell sees them."""
    monkeypatch.chdir(cwd)
    return CliRunner().invoke(cli.main, args)


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
@pytest.mark.parametrize("command", ["render", "validate"])
def test_bad_config_exits_2_naming_the_key(tmp_path, monkeypatch, case, command):
    text, expected = BAD_CONFIGS[case]
    (tmp_path / "garbage.obj").write_bytes(b"\x00\xff not a mesh \x00" * 10)
    (tmp_path / "bad.yaml").write_bytes(text if isinstance(text, bytes) else text.encode())
    args = [command, "bad.yaml"] + (["--out", "out"] if command == "render" else [])
    r = run_in_process(args, tmp_path, monkeypatch)
    assert r.exit_code == 2, r.output
    assert isinstance(r.exception, SystemExit)  # a clean exit, not an uncaught error
    assert r.stderr.startswith("error: bad.yaml: ") and expected in r.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "outputs").exists()  # nothing written


def test_several_errors_are_several_error_lines(tmp_path, monkeypatch):
    (tmp_path / "bad.yaml").write_text("cameras:\n  primary: {eye: [0, 0, 5], O: 2, fov_y: 400}\n"
                                       "image: {width: 0}\n")
    r = run_in_process(["validate", "bad.yaml"], tmp_path, monkeypatch)
    assert r.exit_code == 2
    lines = r.stderr.splitlines()
    assert len(lines) == 3 and all(line.startswith("error: bad.yaml: ") for line in lines), r.stderr
    assert {line.split(": ")[2] for line in lines} == {"image.width", "cameras.primary.fov_y", "cameras.primary.O"}


def test_an_alias_bomb_gives_a_short_message_in_bounded_time(tmp_path, monkeypatch):
    """458 bytes that expand to 9^7 strings: the message quotes, it does not expand."""
    bomb = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
        f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 6))
    (tmp_path / "bad.yaml").write_text(bomb + CAMERA + "image: {width: *a5}\n")  # 59049 strings, not a width
    r = run_in_process(["validate", "bad.yaml"], tmp_path, monkeypatch)
    assert r.exit_code == 2 and len(r.stderr) < 600, r.stderr[:2000]


def test_valid_configs_at_the_edges_render(tmp_path, monkeypatch):
    """far = inf (strict JSON: "inf"), separate files of ndc and depth panels,
    a legend in a panel too small for it (left out), no numpy warning."""
    (tmp_path / "ok.yaml").write_text(
        "cameras:\n  primary: {eye: [0, 0, 5], near: 0.5, far: .inf}\n  observer: {eye: [6, 3, 6]}\n" + SPHERE
        + "image: {width: 24, height: 6}\npanels: [primary, observer, ndc, depth]\n"
          "output: {panels: separate}\noverlay: {rays: {color_by: depth, grid: [2, 2]}}\n")
    r = run_in_process(["render", "ok.yaml", "--out", "out", "-q"], tmp_path, monkeypatch)
    assert r.exit_code == 0 and r.stderr == "", r.output
    text = (tmp_path / "out" / "manifest.json").read_text()
    manifest = json.loads(text, parse_constant=lambda c: pytest.fail(f"manifest has {c}: not strict JSON"))
    assert manifest["config_data"]["cameras"]["primary"]["far"] == "inf"
    for name in ("primary", "observer", "ndc", "depth"):
        assert (tmp_path / "out" / "panels" / name / "frame_0000.png").is_file()


def test_bad_config_in_a_real_process_has_no_traceback(tmp_path, cli_env):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(BAD_CONFIGS["vary beyond range"][0])
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr == f"error: {cfg}: {BAD_CONFIGS['vary beyond range'][1]}\n"
    assert not (tmp_path / "o").exists()


def test_missing_config_file(tmp_path, cli_env):
    r = subprocess.run([*cli_env, "render", str(tmp_path / "nope.yaml")], capture_output=True, text=True)
    assert r.returncode == 2 and "nope.yaml: cannot read config" in r.stderr and "Traceback" not in r.stderr


def test_render_and_validate(tmp_path, cli_env):
    cfg = tmp_path / "ok.yaml"
    cfg.write_text(CAMERA + SPHERE + "image: {width: 32, height: 24}\nsweep: {frames: 2, vary: "
                   "{cameras.primary.O: [0, 1]}}\noutput: {aovs: [depth]}\n")
    r = subprocess.run([*cli_env, "validate", str(cfg)], capture_output=True, text=True)
    assert r.returncode == 0 and "ok (2 frames" in r.stdout
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert [f["O"] for f in m["frames"]] == [0, 1]
    assert (tmp_path / "o" / m["frames"][1]["files"]["aov_primary"]).is_file()


def test_output_dir_defaults_to_outputs_name(tmp_path, cli_env):
    cfg = tmp_path / "lesson.yaml"
    cfg.write_text(CAMERA + SPHERE + "image: {width: 16, height: 16}\n")
    r = subprocess.run([*cli_env, "render", str(cfg)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "outputs" / "lesson" / "frames" / "frame_0000.png").is_file()


def run_matrix(cli_env, *args):
    r = CliRunner().invoke(cli.main, ["matrix", *args])
    r.returncode = r.exit_code
    return r


def test_matrix_json_matches_the_library(cli_env):
    r = run_matrix(cli_env, "--O", "0.3", "--fov-y", "40", "--aspect", "1.5", "--near", "0.5", "--far", "30",
                   "--focus", "4", "--format", "json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    expected = projection.blended(projection.Frustum.from_fov(40, 1.5, 0.5, 30), 0.3, 4.0)
    np.testing.assert_allclose(out["clip_from_eye"], expected, rtol=1e-15)
    np.testing.assert_allclose(out["center_of_projection"], [0, 0, 4 * 0.3 / 0.7], rtol=1e-12)


def test_matrix_asymmetric_orthographic_and_latex(cli_env):
    r = run_matrix(cli_env, "--O", "1", "--frustum", "-0.2,0.4,-0.1,0.3", "--near", "0.5", "--far", "inf",
                   "--near-scale", "none", "--format", "json")
    out = json.loads(r.stdout)
    assert out["center_of_projection"] is None and out["frustum"]["far"] is None
    np.testing.assert_allclose(out["clip_from_eye"][3], [0, 0, 0, 1])
    r = run_matrix(cli_env, "--O", "0.5", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10",
                   "--format", "latex")
    assert r.returncode == 0 and "P(O = 0.50) = \\begin{bmatrix}" in r.stdout and r.stdout.count("\\\\") == 3
    r = run_matrix(cli_env, "--O", "0", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10")
    assert "centre of projection (eye): (0, 0, 0)" in r.stdout


@pytest.mark.parametrize("args,expected", [
    (["--O", "1.5", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10"], "O must be in [0, 1]"),
    (["--fov-y", "40", "--aspect", "1", "--near", "0", "--far", "10"], "near must be > 0"),
    (["--fov-y", "40", "--aspect", "1", "--near", "2", "--far", "1"], "far must be > near"),
    (["--near", "1", "--far", "10"], "give either --fov-y"),
    (["--fov-y", "40", "--near", "1", "--far", "10"], "--fov-y needs --aspect"),
    (["--frustum", "1,2,3", "--near", "1", "--far", "10"], "expected four numbers"),
])
def test_matrix_bad_options_exit_2(cli_env, args, expected):
    r = run_matrix(cli_env, *args)
    assert r.returncode == 2 and expected in r.stderr and "Traceback" not in r.stderr


#: A sweep with every kind of camera the matrix depends on: O swept on an
#: oblique primary, a screen (off-axis) camera and a plain observer with a focus.
MATRIX_CONFIG = {
    "name": "matrices",
    "image": {"width": 24, "height": 16},
    "scene": {"objects": [{"shape": "sphere", "radius": 1}]},
    "cameras": {
        "primary": {"eye": [0, 1, 6], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30,
                    "near_scale": "ease5", "projection": {"oblique": {"angle": 30, "factor": 0.5}}},
        "screen": {"eye": [0.3, 0.2, 3], "near": 0.2, "far": 20,
                   "screen": {"lower_left": [-1, -0.6, 0], "lower_right": [1, -0.6, 0], "upper_left": [-1, 0.6, 0]}},
        "observer": {"eye": [6, 3, 6], "fov_y": 50, "focus": 2.5},
    },
    "sweep": {"frames": 3, "vary": {"cameras.primary.O": {"from": 0.1, "to": 0.9},
                                    "cameras.screen.O": {"from": 0.0, "to": 0.5}}},
    "panels": ["primary", "observer"],
    "overlay": {"rays": {"show": False}},
}


@pytest.fixture(scope="module")
def matrix_render(tmp_path_factory):
    """The config on disk and the manifest of its render."""
    import yaml

    from projrender.batch import sweep as batch_sweep
    from projrender.pipeline import jobs

    tmp = tmp_path_factory.mktemp("matrix")
    path = tmp / "matrices.yaml"
    path.write_text(yaml.safe_dump(MATRIX_CONFIG))
    job = jobs.load_job(path, tmp / "out")
    summary = batch_sweep.render_sweep(job)
    return path, json.loads(summary.manifest.read_text())


def test_matrix_of_a_config_frame_is_the_manifests(matrix_render):
    path, manifest = matrix_render
    for entry in manifest["frames"]:
        for name, expected in entry["cameras"].items():
            r = CliRunner().invoke(cli.main, ["matrix", "--config", str(path), "--frame", str(entry["index"]),
                                              "--camera", name, "--format", "json"])
            assert r.exit_code == 0, r.output
            out = json.loads(r.stdout)
            np.testing.assert_allclose(out["clip_from_eye"], expected["clip_from_eye"], rtol=0, atol=1e-12)
            assert out["O"] == expected["O"] and out["focus"] == expected["focus"]
            assert name != "observer" or out["focus"] == 2.5
    # the swept O really changes the matrix between frames (the test can tell frames apart)
    first, last = (np.array(manifest["frames"][k]["cameras"]["primary"]["clip_from_eye"]) for k in (0, 2))
    assert np.abs(first - last).max() > 0.1


def _balanced(tex: str) -> bool:
    depth = 0
    for ch in tex.replace("\\{", "").replace("\\}", ""):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0


@pytest.mark.parametrize("env,opening,closing", [("display", "\\[", "\\]"), ("inline", "$", "$"),
                                                 ("equation", "\\begin{equation}", "\\end{equation}"),
                                                 ("align", "\\begin{align}", "\\end{align}")])
def test_matrix_latex_is_complete_math(matrix_render, env, opening, closing):
    path, manifest = matrix_render
    r = CliRunner().invoke(cli.main, ["matrix", "--config", str(path), "--frame", "1", "--format", "latex",
                                      "--latex-env", env, "--digits", "3"])
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.stdout.splitlines() if not ln.startswith("%")]
    math = "\n".join(lines)
    assert math.startswith(opening) and math.rstrip().endswith(closing) and _balanced(math)
    assert math.count("\\begin{") == math.count("\\end{")
    O = manifest["frames"][1]["cameras"]["primary"]["O"]
    assert f"P(O = {O:.3f})" in math and "d = " in math.replace("&", "")  # --digits 3 reaches O too
    body = math[math.index("matrix}") + len("matrix}"):math.index("\\end{")]
    rows = [row for row in body.split("\\\\")]
    assert len(rows) == 4 and all(row.count("&") == 3 for row in rows)
    m = np.array(manifest["frames"][1]["cameras"]["primary"]["clip_from_eye"])
    for row, values in zip(rows, m):
        for cell, x in zip(row.split("&"), values):
            shown = cell.replace("\\phantom{-}", "").replace(" ", "")
            shown = shown.split("\\phantom")[0] if "\\phantom{." in shown else shown
            shown = shown.replace("\\phantom{0}", "").replace("\\phantom{00}", "").strip()
            if x == 0:
                assert shown == "0"
            else:
                assert re.fullmatch(r"-?\d+\.\d{3}", shown) and float(shown) == pytest.approx(x, abs=5e-4)


def test_matrix_latex_columns_align(cli_env):
    """Every entry of a column has the same width once phantoms count: its
    sign, integer digits and decimals take the same room."""
    r = run_matrix(cli_env, "--O", "0.25", "--frustum", "-0.2,0.4,-0.1,0.3", "--near", "0.5", "--far", "80",
                   "--focus", "3", "--format", "latex", "--digits", "2")
    body = r.stdout[r.stdout.index("{bmatrix}") + 9:r.stdout.index("\\end{bmatrix}")]
    rows = [[c.strip() for c in row.split("&")] for row in body.split("\\\\")]

    def width(cell):  # characters as typeset, phantoms included
        return len(re.sub(r"\\phantom\{([^}]*)\}", r"\1", cell))

    for c in range(4):
        assert len({width(row[c]) for row in rows}) == 1, [row[c] for row in rows]


def test_matrix_without_config_says_which_focus(cli_env):
    r = run_matrix(cli_env, "--O", "0.5", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10")
    assert "focus d = 1" in r.stdout and "eye to target" in r.stdout and "--config" in r.stdout
    r = run_matrix(cli_env, "--O", "0.5", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10",
                   "--format", "json")
    assert "report's blend" in json.loads(r.stdout)["focus_note"]
    r = run_matrix(cli_env, "--O", "0.5", "--fov-y", "40", "--aspect", "1", "--near", "1", "--far", "10",
                   "--focus", "4")
    assert "focus d = 4 (--focus)" in r.stdout


@pytest.mark.parametrize("args,expected", [
    (["--frame", "3"], "--frame: frame 3 is not in the sweep"),
    (["--camera", "nobody"], "no camera 'nobody'"),
    (["--O", "0.5"], "--config gives the camera; do not give --O"),
])
def test_matrix_config_bad_options_exit_2(matrix_render, args, expected):
    path, _ = matrix_render
    r = CliRunner().invoke(cli.main, ["matrix", "--config", str(path), *args])
    assert r.exit_code == 2 and r.stderr.startswith("error: ") and expected in r.stderr
    assert r.stderr.count("\n") == 1


def test_warnings_go_to_stderr_and_do_not_fail(tmp_path, cli_env):
    (tmp_path / "nan.obj").write_text(textwrap.dedent("""\
        v 0 0 0
        v 1 0 0
        v 0 1 0
        v nan 0 0
        f 1 2 3
        f 1 2 4
        """))
    cfg = tmp_path / "w.yaml"
    cfg.write_text(CAMERA + "scene: {objects: [{mesh: nan.obj}]}\nimage: {width: 16, height: 16}\n")
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "warning: " in r.stderr and "dropped 1 of 2 faces (non-finite vertex)" in r.stderr


@pytest.mark.slow
def test_progress_lines_summary_and_quiet(tmp_path, cli_env):
    cfg = tmp_path / "p.yaml"
    cfg.write_text(CAMERA + SPHERE + "image: {width: 16, height: 16}\n"
                   "sweep: {frames: 3, vary: {cameras.primary.O: [0, 0.5, 1]}}\n")
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()  # not a terminal: plain log lines, no carriage returns
    assert lines[-1].startswith("rendering p: 3/3 frames,") and "frames/s" in lines[-1] and "\r" not in r.stderr
    assert "3 frames rendered, 0 already done" in r.stdout and str(tmp_path / "o") in r.stdout
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o"), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o"), "--frames", "9"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--frames: frame 9 is not in the sweep" in r.stderr


def test_progress_bar_on_a_terminal():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    progress = api.Progress("rendering t", stream=out)
    for done in range(0, 5):
        progress(done, 4)
    text = out.getvalue()
    assert text.count("\r") == 5 and text.endswith("\n") and "[" + "#" * 30 + "]" in text and "ETA" in text
