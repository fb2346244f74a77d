"""docs/design.md's recipes work as written: each example (a tracer backend,
an output format, a panel kind, a shape) is taken from the page, run as the
file it would be, registered at run time, and used the way a user would."""

import re
import types

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from conftest import ROOT, scene_dict
from projrender.apps import cli
from projrender.batch.sweep import render_sweep
from projrender.errors import ConfigError
from projrender.geometry import scene
from projrender.output.formats import ANIMATIONS
from projrender.output.images import read_image
from projrender.panels import base as panel_base
from projrender.pipeline import jobs, renderer
from projrender.schema import panels as schema_panels
from projrender.schema.shapes import SHAPES
from projrender.tracing import BACKENDS


def recipe(name: str) -> types.ModuleType:
    """The code block after ``<!-- recipe: name -->`` in docs/design.md, run as a module."""
    text = (ROOT / "docs" / "design.md").read_text()
    code = re.search(rf"<!-- recipe: {name} -->\n```python\n(.*?)```", text, re.S).group(1)
    module = types.ModuleType(f"recipe_{name}")
    exec(compile(code, f"docs/design.md (recipe {name})", "exec"), module.__dict__)
    return module


@pytest.fixture
def bruteforce():
    BACKENDS.register("bruteforce", recipe("bruteforce").BruteForceTracer)
    yield
    BACKENDS.unregister("bruteforce")


def test_a_backend_is_unknown_until_registered_then_renders_like_the_reference(bruteforce, make_job):
    objects = [{"shape": "box", "size": 1.2, "rotate": [20, 30, 0], "color": [0.9, 0.5, 0.3]},
               {"shape": "plane", "size": [6, 6], "center": [0, -1, 0]}]
    toy = make_job(objects=objects, trace={"backend": "bruteforce"}, output={"aovs": ["depth"]})
    truth = make_job(objects=objects, trace={"backend": "reference"}, output={"aovs": ["depth"]})
    a, b = renderer.render_frame(toy, 0).views["primary"], renderer.render_frame(truth, 0).views["primary"]
    assert type(toy.tracer()).__name__ == "BruteForceTracer"
    same = (a.alpha > 0) == (b.alpha > 0)
    assert same.mean() > 0.999 and (a.alpha > 0).mean() > 0.2  # both see the objects, alike but at edge ties
    both = (a.alpha > 0) & (b.alpha > 0)
    assert np.allclose(a.depth[both], b.depth[both], rtol=1e-6)  # refined against the same planes
    BACKENDS.unregister("bruteforce")
    with pytest.raises(ConfigError, match="unknown tracer backend 'bruteforce'; expected one of packets"):
        make_job(trace={"backend": "bruteforce"})
    BACKENDS.register("bruteforce", "projrender.tracing.packets:PacketTracer")  # for the fixture to remove


@pytest.fixture
def apng():
    ANIMATIONS.register("apng", recipe("apng").FORMAT)
    yield
    ANIMATIONS.unregister("apng")


def test_a_format_is_accepted_by_the_schema_and_the_cli_and_is_lossless(apng, tmp_path):
    """The recipe's animated PNG holds every frame exactly (decoded with Pillow,
    which knows APNG, against the frame PNGs decoded by OpenImageIO)."""
    from PIL import Image, ImageSequence

    raw = scene_dict(frames=3, vary={"cameras.primary.eye": {"from": [0, 0, 5], "to": [1, 0, 5]}},
                     output={"animation": ["apng"], "fps": 6})
    job = jobs.job_from_dict(raw, tmp_path / "out")
    summary = render_sweep(job)
    assert summary.animations["apng"]["file"] == "test.apng" and summary.animations["apng"]["frames"] == 3
    decoded = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(tmp_path / "out" / "test.apng"))]
    frames = [read_image(p)[0][..., :3] for p in sorted((tmp_path / "out" / "frames").glob("*.png"))]
    assert len(decoded) == 3 and all(np.array_equal(d, f) for d, f in zip(decoded, frames))
    (tmp_path / "out" / "test.apng").unlink()
    r = CliRunner().invoke(cli.main, ["assemble", str(tmp_path / "out"), "--animation", "apng", "-q"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "out" / "test.apng").is_file()
    r = CliRunner().invoke(cli.main, ["assemble", str(tmp_path / "out"), "--animation", "apgn"])
    assert r.exit_code == 2 and "unknown animation format 'apgn'" in r.output and "did you mean 'apng'" in r.output


@pytest.fixture
def coverage(monkeypatch):
    monkeypatch.setattr(schema_panels, "PANEL_KINDS", list(schema_panels.PANEL_KINDS))
    kind = recipe("coverage").COVERAGE
    yield kind
    panel_base.PANELS.unregister(kind.name)


def test_a_panel_kind_draws_what_the_recipe_says(coverage, make_job):
    """The coverage panel is the primary camera's coverage: a sphere of radius
    1 seen from 5 units covers pi (f_px / tan-corrected) px^2 ~ its analytic share."""
    job = make_job(panels=["primary", "coverage"], width=96, height=72)
    frame = renderer.render_frame(job, 0)
    grey = frame.panels["coverage"]
    assert np.array_equal(grey[..., 0], frame.views["primary"].alpha)
    cam = job.views()[0]
    f_px = cam.height / 2 * cam.frustum.near / cam.frustum.top
    radius_px = f_px * np.tan(np.arcsin(1 / 5))  # the sphere's silhouette on the axis
    assert grey[..., 0].sum() == pytest.approx(np.pi * radius_px ** 2, rel=0.02)


def test_a_shape_validates_its_keys_and_its_mesh_stays_in_its_bounds():
    prism = recipe("prism").Prism
    try:
        assert SHAPES.get("prism") is prism
        params = prism.model_validate({"shape": "prism", "radius": 0.3}).model_dump()
        mesh, segments = scene.shape_mesh("prism", params, 1e-3)
        reach = np.linalg.norm(mesh.vertices, axis=1).max()
        assert segments is None and len(mesh.faces) == 12  # 3 sides of 2 triangles, 2 caps of 3
        assert reach == pytest.approx(scene.bounding_radius("prism", params))  # the corners are the farthest
        with pytest.raises(ValueError, match="must be > 0"):
            prism.model_validate({"shape": "prism", "radius": -1})
    finally:
        SHAPES.unregister("prism")
