"""``projrender matrix --digits N`` governs every number it prints (issue 21):
the entries, O, d, the centre of projection, the oblique shear and the
numbers of the notes; N decimals in LaTeX, N significant digits in text;
JSON keeps every digit. Without --digits the output is as it was.

The expected outputs are written out by hand. The matrix is P(O) = (1 - O)
P_p / d + O P_o of the frustum l, r, b, t = -1, 1, -1, 1, near 1, far 3
(near-scale none): P_p has 1, 1, -(f + n)/(f - n) = -2, -2fn/(f - n) = -3
and -1; P_o has 1, 1, -2/(f - n) = -1, -(f + n)/(f - n) = -2 and 1. At O
= 0.3, d = 2.5, (1 - O)/d = 0.28: 0.28 + 0.3 = 0.58, -0.56 - 0.3 = -0.86,
-0.84 - 0.6 = -1.44, -0.28 and 0.3; the centre of projection is at
z = d O / (1 - O) = 0.75 / 0.7 = 1.0714285...
"""

import json

import pytest
from click.testing import CliRunner

from projrender.apps import cli

FRUSTUM = ["--O", "0.3", "--frustum", "-1,1,-1,1", "--near", "1", "--far", "3", "--focus", "2.5",
           "--near-scale", "none"]

LATEX_3 = r"""% focus d = 2.500 (--focus)
\[
P(O = 0.300) = \begin{bmatrix}
            0.580 & 0\phantom{.000} & \phantom{-}0\phantom{.000} & \phantom{-}0\phantom{.000} \\
  0\phantom{.000} &           0.580 & \phantom{-}0\phantom{.000} & \phantom{-}0\phantom{.000} \\
  0\phantom{.000} & 0\phantom{.000} &                     -0.860 &                     -1.440 \\
  0\phantom{.000} & 0\phantom{.000} &                     -0.280 &           \phantom{-}0.300
\end{bmatrix}, \quad d = 2.500
\]
"""

TEXT_2 = """P(O = 0.3), d = 2.5, near_scale = none
focus d = 2.5 (--focus)
  [ 0.58      0      0      0 ]
  [    0   0.58      0      0 ]
  [    0      0  -0.86   -1.4 ]
  [    0      0  -0.28    0.3 ]
centre of projection (eye): (0, 0, 1.1)
"""

#: Without --digits: entries to 6 significant digits, O as 0.30 (exact to two decimals), d and the centre as :g.
TEXT_DEFAULT = """P(O = 0.30), d = 2.5, near_scale = none
focus d = 2.5 (--focus)
  [ 0.58      0      0      0 ]
  [    0   0.58      0      0 ]
  [    0      0  -0.86  -1.44 ]
  [    0      0  -0.28    0.3 ]
centre of projection (eye): (0, 0, 1.07143)
"""

#: Without --digits: entries to 4 decimals, O and d as 0.30 and 2.50, the note's d as :g.
LATEX_DEFAULT = r"""% focus d = 2.5 (--focus)
\[
P(O = 0.30) = \begin{bmatrix}
            0.5800 & 0\phantom{.0000} & \phantom{-}0\phantom{.0000} & \phantom{-}0\phantom{.0000} \\
  0\phantom{.0000} &           0.5800 & \phantom{-}0\phantom{.0000} & \phantom{-}0\phantom{.0000} \\
  0\phantom{.0000} & 0\phantom{.0000} &                     -0.8600 &                     -1.4400 \\
  0\phantom{.0000} & 0\phantom{.0000} &                     -0.2800 &           \phantom{-}0.3000
\end{bmatrix}, \quad d = 2.50
\]
"""


def matrix(*args) -> str:
    r = CliRunner().invoke(cli.main, ["matrix", *args])
    assert r.exit_code == 0, r.output
    return r.stdout


def test_latex_digits_reach_O_and_d():
    assert matrix(*FRUSTUM, "--format", "latex", "--digits", "3") == LATEX_3


def test_text_digits_reach_every_number():
    assert matrix(*FRUSTUM, "--digits", "2") == TEXT_2


def test_without_digits_the_output_is_as_before():
    assert matrix(*FRUSTUM) == TEXT_DEFAULT
    assert matrix(*FRUSTUM, "--format", "latex") == LATEX_DEFAULT


def test_the_issues_example():
    """O = 0.532588 and d = 21.0069 were printed with six digits whatever --digits said."""
    args = ["--O", "0.532588", "--fov-y", "40", "--aspect", "1.5", "--near", "0.5", "--far", "30", "--focus",
            "21.0069"]
    tex = matrix(*args, "--format", "latex", "--digits", "3")
    assert tex.startswith("% focus d = 21.007 (--focus)\n\\[\nP(O = 0.533) = \\begin{bmatrix}\n")
    assert tex.endswith("\\end{bmatrix}, \\quad d = 21.007\n\\]\n")
    assert "0.532588" not in tex and "21.0069" not in tex
    text = matrix(*args, "--digits", "3")
    assert text.startswith("P(O = 0.533), d = 21, near_scale = focus\nfocus d = 21 (--focus)\n")
    assert text.endswith("centre of projection (eye): (0, 0, 23.9)\n")


def test_the_default_focus_note_follows_digits():
    out = matrix("--O", "0.3", "--frustum", "-1,1,-1,1", "--near", "1", "--far", "3", "--format", "latex",
                 "--digits", "1", "--latex-env", "align")
    assert out.startswith("% focus d = 1.0, the report's blend")
    assert out.endswith("\\end{bmatrix}, & d &= 1.0\n\\end{align}\n")
    assert "P(O = 0.3) &= \\begin{bmatrix}" in out


OBLIQUE = """name: ob
image: {width: 24, height: 16}
scene: {objects: [{shape: sphere, radius: 1}]}
cameras:
  primary: {eye: [0, 1, 6], target: [0, 0, 0], fov_y: 40, near: 0.5, far: 30,
            projection: {oblique: {angle: 30, factor: 0.5}}}
sweep: {frames: 3, vary: {cameras.primary.O: {from: 0.1, to: 0.9}}}
"""


@pytest.fixture
def oblique(tmp_path):
    path = tmp_path / "ob.yaml"
    path.write_text(OBLIQUE)
    return path


def test_a_config_frame_with_digits(oblique):
    """Frame 1: O = 0.5; the focus, eye to target, is sqrt(1 + 36) = 6.0827625...; the shear 30 deg x 0.5."""
    tex = matrix("--config", str(oblique), "--frame", "1", "--format", "latex", "--digits", "3")
    assert tex.splitlines()[:4] == [
        f"% frame 1 of {oblique}, camera primary: focus d = 6.083 (eye to target)",
        "% S: the oblique shear (angle 30.000 deg, factor 0.500) about the focus plane",
        "\\[",
        "P(O = 0.500)\\,S = \\begin{bmatrix}"]
    assert tex.endswith("\\end{bmatrix}, \\quad d = 6.083\n\\]\n")
    text = matrix("--config", str(oblique), "--frame", "1", "--digits", "3").splitlines()
    assert text[:2] == ["clip_from_eye = P(O = 0.5) S, d = 6.08, near_scale = focus, oblique shear 30 deg x 0.5",
                        f"frame 1 of {oblique}, camera primary: focus d = 6.08 (eye to target)"]
    assert text[2] == "  [  0.301        0    -0.13   -0.793 ]"
    assert text[-1] == "centre of projection (world): (5.27, 5, 11.5)"


def test_a_config_frame_without_digits_is_as_before(oblique):
    tex = matrix("--config", str(oblique), "--frame", "1", "--format", "latex").splitlines()
    assert tex[0] == f"% frame 1 of {oblique}, camera primary: focus d = 6.08276 (eye to target)"
    assert tex[1] == "% S: the oblique shear (angle 30 deg, factor 0.5) about the focus plane"
    assert tex[3] == "P(O = 0.50)\\,S = \\begin{bmatrix}" and tex[-2] == "\\end{bmatrix}, \\quad d = 6.08276"
    text = matrix("--config", str(oblique), "--frame", "1").splitlines()
    assert text[0] == "clip_from_eye = P(O = 0.50) S, d = 6.08276, near_scale = focus, oblique shear 30 deg x 0.5"
    assert text[-1] == "centre of projection (world): (5.26783, 5, 11.5)"


def test_json_keeps_every_digit():
    out = json.loads(matrix(*FRUSTUM, "--format", "json", "--digits", "1"))
    assert out == json.loads(matrix(*FRUSTUM, "--format", "json"))
    assert out["clip_from_eye"][2] == pytest.approx([0, 0, -0.86, -1.44], abs=1e-15)  # not -0.9, -1.4
    assert out["center_of_projection"][2] == pytest.approx(0.75 / 0.7, abs=1e-15)  # not 1.1
    assert out["focus_note"] == "focus d = 2.5 (--focus)"
    assert list(out)[-2:] == ["focus_note", "frustum"]  # where it was
