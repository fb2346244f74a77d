"""Names that become path parts (the job's, a camera's, an object's, a panel
kind's) cannot make projrender write anywhere but its output folder: they are
plain names, checked when the config is validated, and a bad one is one
error line, exit status 2, nothing written anywhere."""

import pytest
import yaml
from click.testing import CliRunner

from conftest import scene_dict, tree_state
from projrender.apps import cli
from projrender.errors import ConfigError
from projrender.panels import PanelKind, register
from projrender.pipeline.jobs import job_from_dict
from projrender.schema.types import MAX_NAME_LENGTH

#: Names that must be refused: climbing out, absolute, empty, a dot file, a
#: NUL byte, a separator, too long, a dotted key's separator, not ASCII, spaces.
BAD = ["../../../x", "/tmp/x", "", ".", "..", "a\x00b", "a/b", "a\\b", "x" * (MAX_NAME_LENGTH + 1), "top.view",
       "über", "lecture 3", "-rf"]
GOOD = ["observer_2", "side-view", "A+B", "x" * MAX_NAME_LENGTH, "3d"]


def render(tmp_path, raw):
    """``projrender render`` of ``raw`` (written to job/c.yaml) into job/out, as the CLI runs it."""
    config = tmp_path / "job" / "c.yaml"
    config.parent.mkdir(exist_ok=True)
    config.write_text(yaml.safe_dump(raw, allow_unicode=True))
    return CliRunner().invoke(cli.main, ["render", str(config), "--out", str(tmp_path / "job" / "out"), "--quiet"])


def with_camera(name: str) -> dict:
    raw = scene_dict(width=32, height=24)
    raw["cameras"][name] = {"eye": [4, 1, 4]}
    raw["panels"] = ["primary", name]
    return raw


@pytest.mark.parametrize("name", BAD, ids=[repr(n)[:20] for n in BAD])
def test_a_bad_camera_name_is_one_error_line_and_nothing_is_written(tmp_path, name):
    before = tree_state(tmp_path)
    r = render(tmp_path, with_camera(name))
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1, r.stderr
    assert "cameras: a camera's name must be a plain name" in r.stderr, r.stderr
    after = tree_state(tmp_path)
    assert {k: v for k, v in after.items() if k != "job/c.yaml" and k != "job"} == \
           {k: v for k, v in before.items()}, "something was written"


@pytest.mark.parametrize("key", ["name", "object"])
@pytest.mark.parametrize("name", BAD, ids=[repr(n)[:20] for n in BAD])
def test_a_bad_job_or_object_name_is_refused_naming_the_key(key, name):
    raw = scene_dict()
    if key == "name":
        raw["name"] = name
    else:
        raw["scene"]["objects"][0]["name"] = name
    with pytest.raises(ConfigError, match=r"(^|\n)(name|scene\.objects\[0\]\.name): must be a plain name"):
        job_from_dict(raw)


@pytest.mark.parametrize("name", GOOD)
def test_plain_names_render(tmp_path, name):
    raw = with_camera(name)
    raw["name"] = name
    raw["scene"]["objects"][0]["name"] = name
    raw["output"] = {"aovs": ["depth"], "panels": "separate"}
    job = job_from_dict(raw, tmp_path / "out")
    assert job.config.name == name
    r = render(tmp_path, raw)
    assert r.exit_code == 0, r.output
    out = tmp_path / "job" / "out"
    assert (out / "aov" / f"{name}_0000.exr").is_file() and (out / "panels" / name / "frame_0000.png").is_file()


def test_a_config_file_whose_name_cannot_name_the_outputs_says_what_to_do(tmp_path):
    config = tmp_path / "my lesson.yaml"
    raw = scene_dict()
    del raw["name"]
    config.write_text(yaml.safe_dump(raw))
    r = CliRunner().invoke(cli.main, ["validate", str(config)])
    assert r.exit_code == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "my lesson.yaml: name: the file's name must be a plain name" in r.stderr
    assert "rename the file or give the config a `name:` key" in r.stderr


def test_a_panel_kind_with_a_bad_name_cannot_be_registered():
    class Dots(PanelKind):
        name = "../dots"

        def draw(self, ctx, name):
            raise AssertionError("never drawn")

    with pytest.raises(ValueError, match="panel kind: the name must be a plain name"):
        register(Dots())
