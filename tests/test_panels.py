"""Panel kinds and shapes are registries: a new one is one class plus its registration."""

from typing import Literal

import numpy as np
import pytest
import trimesh

from conftest import scene_dict
from projrender import errors, panels
from projrender.drawing import labels
from projrender.geometry import scene
from projrender.panels import base as panel_base
from projrender.pipeline import records as frame_records, renderer
from projrender.schema import config as schema, panels as schema_panels, shapes

OBSERVER = {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50, "near": 0.1, "far": 50}
#: The swatch panel's colour (linear): nothing the renderer draws is this colour by chance.
SWATCH = (0.25, 0.5, 0.75)


class Swatch(panels.PanelKind):
    """A test panel kind: one colour, its own file, the live matrix when nothing else takes it."""

    name = "swatch"
    matrix_priority = 3
    uses_samples = False

    def files(self, cfg, name, number):
        return {"swatch": f"swatch/{number}.txt"}

    def draw(self, ctx, name):
        img = np.empty((ctx.cfg.image.height, ctx.cfg.image.width, 3), np.float32)
        img[:] = SWATCH
        layout = labels.PanelLayout()
        layout.dropped.append({"text": "matrix shown" if ctx.matrix_in(name) else "no matrix", "kind": "test",
                               "reason": "test"})
        return img, layout


@pytest.fixture
def swatch(monkeypatch):
    """Register Swatch for one test (and forget it afterwards)."""
    monkeypatch.setattr(schema_panels, "PANEL_KINDS", list(schema_panels.PANEL_KINDS))
    kind = panels.register(Swatch())
    yield kind
    panel_base.PANELS.unregister(kind.name)


def test_a_registered_panel_kind_is_drawn_laid_out_and_listed(make_job, swatch):
    job = make_job(raw=scene_dict(panels=["primary", "swatch"]))
    frame = renderer.render_frame(job, 0)
    np.testing.assert_array_equal(frame.panels["swatch"], np.broadcast_to(np.float32(SWATCH), (48, 64, 3)))
    np.testing.assert_array_equal(frame.image[:, 64:], frame.panels["swatch"])  # second in the row
    assert frame_records.frame_files(job.config, len(job.frames), 0)["swatch"] == "swatch/0000.txt"
    assert "sidecar" not in frame_records.frame_files(job.config, len(job.frames), 0)  # it samples no rays


def test_the_live_matrix_goes_by_priority_then_by_order(make_job, swatch):
    def shown(panel_list):
        cfg = schema.validate(scene_dict(panels=panel_list, cameras={"primary": scene_dict()["cameras"]["primary"],
                                                                    "side": OBSERVER, "top": OBSERVER}))
        return panels.matrix_panel(cfg)

    assert shown(["primary", "ndc", "top", "side"]) == "top"  # observers first, the first listed
    assert shown(["depth", "primary", "ndc"]) == "ndc"
    assert shown(["swatch", "primary"]) == "primary"
    assert shown(["depth", "swatch"]) == "swatch"
    assert shown(["depth"]) is None
    job = make_job(raw=scene_dict(panels=["depth", "swatch"]))
    assert renderer.render_frame(job, 0).layout["swatch"].dropped[0]["text"] == "matrix shown"


def test_a_panel_kind_must_be_new_and_draw(swatch):
    with pytest.raises(ValueError, match="new name"):
        panels.register(Swatch())

    class Blank(panels.PanelKind):
        name = "blank"

    with pytest.raises(TypeError, match="draw"):
        panels.register(Blank())


def test_unregistered_panel_names_are_still_config_errors():
    with pytest.raises(errors.ConfigError, match="no camera or panel kind named 'swatch'"):
        schema.validate(scene_dict(panels=["primary", "swatch"]))


def test_the_frame_context_is_frozen(make_job):
    job = make_job(raw=scene_dict(panels=["primary", "depth"]))
    ctx = panels.FrameContext(job, job.config, {}, {}, None, np.zeros((1, 1, 3)), np.zeros(3), 12, job.bounds,
                              1.0, (np.eye(4), None), None)
    with pytest.raises(AttributeError):
        ctx.size = 3


@pytest.mark.parametrize("name", sorted(shapes.SHAPES))
def test_every_shape_encloses_its_mesh_in_its_bounding_radius(name):
    params = shapes.SHAPES[name].model_validate({"shape": name}).model_dump()
    mesh, _ = scene.shape_mesh(name, params, 1e-2)
    radius = scene.bounding_radius(name, params)
    reach = np.linalg.norm(np.asarray(mesh.vertices), axis=1).max()
    assert reach <= radius * (1 + 1e-12) and reach >= 0.5 * radius


def test_a_shape_without_bounds_is_refused_and_unknown_shapes_have_none():
    class Wedge(shapes.Placement):
        shape: Literal["wedge"]

        @staticmethod
        def tessellate(p, tolerance, segments=None):
            return trimesh.creation.box(), None

    with pytest.raises(TypeError, match="bounding_radius"):
        shapes.register_shape(Wedge)
    assert "wedge" not in shapes.SHAPES
    with pytest.raises(ValueError, match="unknown shape 'wedge'"):
        scene.bounding_radius("wedge", {"radius": 1.0, "height": 2.0})  # no silent hypot(radius, height / 2)
    with pytest.raises(ValueError, match="unknown shape 'wedge'"):
        scene.shape_mesh("wedge", {}, 0.1)
