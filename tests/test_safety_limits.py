"""A short config cannot ask for unbounded work: every input whose cost grows
with a number in it (formatted text, triangles, samples, rays) is checked
against ``limits:`` before the work is done, with the key to change."""

import subprocess
import sys

import numpy as np
import pytest
import yaml
from hypothesis import given, settings, strategies as st

from conftest import scene_dict
from projrender.errors import ConfigError
from projrender.geometry.scene import shape_mesh, shape_triangles
from projrender.pipeline.jobs import job_from_dict
from projrender.schema.config import validate
from projrender.schema.limits import LimitsConfig, check_caption
from projrender.schema.shapes import SHAPES

DEFAULT_TEXT = LimitsConfig().text
DEFAULT_TRIANGLES = LimitsConfig().triangles


class NeverFormatted(str):
    """A caption whose formatting fails the test: the bound must come first."""

    def format(self, *args, **kwargs):
        raise AssertionError("the caption was formatted before its size was bounded")


@pytest.mark.parametrize("caption", ["{O:>3000000}", "{O:>1500000000}", "{u:.100000f}", "{frame:0>99999}",
                                     "O = " + "x" * (DEFAULT_TEXT + 1)])
def test_a_caption_too_long_to_format_is_refused_before_formatting(caption):
    with pytest.raises(ValueError, match=rf"^figure\.caption: formats to up to \d+ characters .* more than "
                                         rf"limits\.text \({DEFAULT_TEXT}\); shorten it or raise limits\.text$"):
        check_caption(NeverFormatted(caption), [0.0, 1.0], 10, DEFAULT_TEXT)


def test_validate_of_a_huge_width_stays_small(tmp_path):
    """The command itself: one error line, and the process never grows to
    the 1.6 GB the format would allocate (measured by its parent)."""
    raw = scene_dict(figure={"O": [0, 1], "caption": "{O:>1500000000}"})
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(raw))
    probe = ("import resource, subprocess, sys; "
             "r = subprocess.run([sys.executable, '-m', 'projrender', 'validate', sys.argv[1]], capture_output=True, "
             "text=True); print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); "
             "sys.stderr.write(r.stderr)")
    r = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "c.yaml")], capture_output=True, text=True,
                       timeout=120)
    code, peak_kib = map(int, r.stdout.split())
    assert code == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "figure.caption: formats to up to 1500000000 characters" in r.stderr
    assert peak_kib * 1024 < 400 * 2 ** 20, f"validate grew to {peak_kib / 1024:.0f} MiB"


def test_raising_limits_text_allows_a_wide_caption():
    raw = scene_dict(figure={"O": [0, 1], "caption": "{O:>300.2f}"})
    with pytest.raises(ConfigError, match="limits.text"):
        validate(raw)
    raw["limits"] = {"text": 400}
    assert validate(raw).figure.caption == "{O:>300.2f}"


@pytest.mark.parametrize("caption, rule", [
    ("{O:d}", "cannot format '{O:d}' (Unknown format code 'd'"),
    ("{x}", "{x} is not a field it can show"),
    ("{O.real}", "{O.real} is not a field it can show"),
    ("{O:{u}}", "{O:{u}} is not a format spec of a number"),
    ("{O", "cannot format"),
])
def test_a_caption_that_cannot_format_names_the_rule(caption, rule):
    with pytest.raises(ConfigError) as caught:
        validate(scene_dict(figure={"O": [0, 1], "caption": caption}))
    assert f"figure.caption: {rule}" in str(caught.value)


# ------------------------------------------------------------------ triangles


MAGNIFIED = {"eye": [0, 0, 5], "target": [0, 0, 0], "fov_y": 0.01, "near": 0.5, "far": 30}  # every curve at the cap


def test_a_tessellation_beyond_the_limit_is_refused_before_it_is_built(monkeypatch):
    objects = [{"shape": "sphere", "radius": 1.0, "center": [0, 0, 0]},
               {"shape": "torus", "radii": [2.0, 0.5], "center": [0, 0, 0]}]
    from projrender.geometry import scene

    def build(*args):
        raise AssertionError("a shape was built before its triangles were counted")
    monkeypatch.setattr(scene, "_placed_shape", build)
    with pytest.raises(ConfigError) as caught:
        job_from_dict(scene_dict(objects, camera=MAGNIFIED))
    # the closed forms at the cap (1024 segments): sphere 1024 x 512 x 2 - 2 x 1024 (the poles' fans), torus 1024 x 1024 x 2
    sphere, torus = 1024 * 512 * 2 - 2 * 1024, 1024 * 1024 * 2
    assert str(caught.value) == (
        f"scene.objects: the shapes' tessellation needs {sphere + torus:,} triangles (objects[1] (torus) {torus:,}, "
        f"objects[0] (sphere) {sphere:,}), more than limits.triangles ({DEFAULT_TRIANGLES:,}): a view magnifies "
        f"them (a narrow fov_y, a camera close by); raise limits.triangles if you mean it")


@pytest.mark.slow
def test_raising_limits_triangles_builds_what_was_counted():
    objects = [{"shape": "sphere", "radius": 1.0, "center": [0, 0, 0]},
               {"shape": "sphere", "radius": 1.0, "center": [3, 0, 0]}]
    raw = scene_dict(objects, camera=MAGNIFIED, limits={"triangles": 2_100_000})
    job = job_from_dict(raw)
    assert job.geometry().triangle_count == 2 * (1024 * 512 * 2 - 2 * 1024)


#: Tessellations built by the property test (the finest take 0.1 s each).
COUNT_EXAMPLES = 60
SHAPE_PARAMS = {"sphere": {"radius": 1.0}, "torus": {"radii": (1.0, 0.3)}, "cylinder": {"radius": 0.7, "height": 2.0},
                "cone": {"radius": 0.7, "height": 2.0}, "capsule": {"radius": 0.5, "height": 2.0},
                "box": {"size": (1.0, 2.0, 3.0)}, "plane": {"size": (2.0, 3.0)}}


def test_every_shape_is_covered():
    assert set(SHAPE_PARAMS) == set(SHAPES.names())


@settings(max_examples=COUNT_EXAMPLES)
@given(shape=st.sampled_from(sorted(SHAPE_PARAMS)), exponent=st.floats(-7.0, 1.0))
def test_counting_a_tessellation_gives_the_triangles_it_builds(shape, exponent):
    tolerance = 10.0 ** exponent
    mesh, _ = shape_mesh(shape, SHAPE_PARAMS[shape], tolerance)
    assert shape_triangles(shape, SHAPE_PARAMS[shape], tolerance) == len(np.asarray(mesh.faces))
