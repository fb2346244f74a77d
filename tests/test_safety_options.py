"""Every option and API argument has a stated range (projrender/options.py),
checked before any folder is created: a usage error, exit status 2, on the
command line; a ConfigError (TypeError for a wrong type) from the API."""

import math

import pytest
import yaml
from click.testing import CliRunner

import projrender
from conftest import scene_dict, tree_state
from projrender.apps import cli
from projrender.apps.comparison import Thresholds
from projrender.errors import ConfigError


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(scene_dict(width=32, height=24, frames=2)))
    return path


def cli_run(*args):
    return CliRunner().invoke(cli.main, [str(a) for a in args])


@pytest.mark.parametrize("args", [
    ["--threads", "100000"], ["--threads", "0"], ["--threads", "-1"], ["--workers", "0"], ["--workers", "2000"],
    ["--executor", "ray"], ["--frames", "1.5"], ["--shard", "1/0"], ["--shard", "3/2"],
])
def test_bad_render_options_are_usage_errors_and_nothing_is_made(tmp_path, config, args):
    before = tree_state(tmp_path)
    r = cli_run("render", config, "--out", tmp_path / "out", "--quiet", *args)
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert tree_state(tmp_path) == before


@pytest.mark.parametrize("value", ["nan", "inf", "1e308", "-1", "0"])
def test_assemble_fps_must_be_a_number_of_frames_per_second(tmp_path, value):
    r = cli_run("assemble", tmp_path, "--fps", value)
    assert r.exit_code == 2 and "--fps" in r.output and "must be a number in (0, 1000]" in r.output, r.output


@pytest.mark.parametrize("option", ["--fail", "--failpercent", "--warn", "--warnpercent", "--hardfail"])
def test_compare_thresholds_cannot_be_nan(tmp_path, option):
    """NaN compares false with everything: --fail nan would pass images that differ everywhere."""
    (tmp_path / "a").mkdir()
    r = cli_run("compare", tmp_path / "a", tmp_path / "a", option, "nan", "--report", tmp_path / "report")
    assert r.exit_code == 2 and option in r.output, r.output
    assert not (tmp_path / "report").exists()


def test_percentages_are_in_0_to_100(tmp_path):
    (tmp_path / "a").mkdir()
    assert cli_run("compare", tmp_path / "a", tmp_path / "a", "--failpercent", "101").exit_code == 2


@pytest.mark.parametrize("kwargs, error", [
    ({"workers": "2"}, TypeError), ({"workers": 0}, ConfigError), ({"workers": 2.0}, TypeError),
    ({"threads": -1}, ConfigError), ({"threads": True}, TypeError), ({"shard": (1, 0)}, ConfigError),
    ({"shard": (2, 1)}, ConfigError), ({"shard": "1of2"}, ConfigError), ({"shard": 1}, TypeError),
    ({"frames": 1.5}, TypeError), ({"frames": True}, TypeError), ({"frames": [0, "1"]}, TypeError),
    ({"frames": 9}, ConfigError), ({"executor": "ray"}, ConfigError), ({"executor": 1}, TypeError),
    ({"scheduler": ""}, ConfigError), ({"scheduler": 7}, TypeError), ({"force": "yes"}, TypeError),
    ({"out": 3}, TypeError),
])
def test_bad_api_arguments_fail_before_any_folder_is_made(tmp_path, config, kwargs, error):
    kwargs = {"out": tmp_path / "out", **kwargs}
    before = tree_state(tmp_path)
    with pytest.raises(error):
        projrender.render(config, **kwargs)
    assert tree_state(tmp_path) == before


@pytest.mark.parametrize("k, error", [(1.5, TypeError), (True, TypeError), ("0", TypeError), (5, ConfigError),
                                      (-1, ConfigError)])
def test_frame_takes_a_frame_number(config, k, error):
    with pytest.raises(error):
        projrender.frame(config, k)


def test_frame_panel_must_be_a_name(config):
    with pytest.raises(TypeError):
        projrender.frame(config, 0, panel=3)


@pytest.mark.parametrize("value", ["abc", "0", "-2", "100000", "1.5"])
def test_the_threads_variable_is_checked_too(tmp_path, config, monkeypatch, value):
    monkeypatch.setenv("PROJRENDER_THREADS", value)
    r = cli_run("render", config, "--out", tmp_path / "out", "--quiet")
    assert r.exit_code == 2 and r.stderr.startswith("error: PROJRENDER_THREADS: must be a whole number"), r.output


@pytest.mark.parametrize("kwargs", [{"fail": math.nan}, {"warn": -1.0}, {"failpercent": math.nan},
                                    {"warnpercent": 100.5}, {"hardfail": math.nan}, {"allow": -1}])
def test_the_plugins_thresholds_are_checked(kwargs):
    with pytest.raises(ConfigError):
        Thresholds(**kwargs)


def test_good_values_pass(tmp_path, config):
    result = projrender.render(config, tmp_path / "out", frames=[1], workers=1, threads=1, shard=(1, 1))
    assert [p.name for p in result.frames] == ["frame_0001.png"]
    assert Thresholds(fail=0.1, hardfail=math.inf, allow=3).allow == 3
