"""A config file cannot choose the cluster its job runs on: ``scheduler:`` in
the YAML is refused (exit status 2, nothing created, no connection made)
unless the user allows it on the command line or in the API call."""

import socket
import threading

import pytest
import yaml
from click.testing import CliRunner

from conftest import scene_dict, tree_state
from projrender.apps import api, cli
from projrender.errors import ConfigError


@pytest.fixture
def listener():
    """A TCP socket on 127.0.0.1 that counts the connections made to it (a
    stand-in for a stranger's scheduler); yields (address, accepted list)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.2)
    accepted, stop = [], threading.Event()

    def serve():
        while not stop.is_set():  # bounded by the stop event and the accept timeout
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            accepted.append(conn.getpeername())
            conn.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}", accepted
    stop.set()
    thread.join(timeout=5)
    server.close()


def write_config(tmp_path, address):
    raw = scene_dict(width=16, height=12, scheduler=address)
    path = tmp_path / "job" / "c.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(raw))
    return path


def test_the_cli_refuses_a_scheduler_named_by_the_config(tmp_path, listener):
    address, accepted = listener
    config = write_config(tmp_path, address)
    before = tree_state(tmp_path)
    r = CliRunner().invoke(cli.main, ["render", str(config), "--out", str(tmp_path / "job" / "out"), "--quiet"])
    assert r.exit_code == 2, r.output
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
    assert "scheduler: a config may not choose the cluster" in r.stderr
    assert "--allow-scheduler-from-config" in r.stderr and "--scheduler" in r.stderr
    assert tree_state(tmp_path) == before, "the refused render created something"
    assert accepted == [], "a connection was made to the config's scheduler"


def test_the_api_refuses_it_too(tmp_path, listener):
    address, accepted = listener
    config = write_config(tmp_path, address)
    with pytest.raises(ConfigError, match="scheduler: a config may not choose"):
        api.render(config, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    assert accepted == []


def test_allowing_it_makes_the_render_connect_there(tmp_path, listener, monkeypatch):
    """With the flag the config's address is the one used: the stand-in gets
    the connection (and, speaking no dask, makes the render fail cleanly, naming it)."""
    address, accepted = listener
    config = write_config(tmp_path, address)
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "2s")
    r = CliRunner().invoke(cli.main, ["render", str(config), "--out", str(tmp_path / "out"), "--quiet",
                                      "--allow-scheduler-from-config"])
    assert accepted, "the allowed scheduler was never contacted"
    assert r.exit_code == 1 and r.stderr.startswith(f"error: scheduler {address}: cannot connect"), r.output


def test_a_scheduler_on_the_command_line_needs_no_permission_and_wins(tmp_path, listener, monkeypatch):
    address, accepted = listener
    config = write_config(tmp_path, "tcp://127.0.0.1:9")  # the discard port: must not be the one used
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "2s")
    r = CliRunner().invoke(cli.main, ["render", str(config), "--out", str(tmp_path / "out"), "--quiet",
                                      "--scheduler", address])
    assert accepted, "the command line's scheduler was not the one contacted"
    assert r.exit_code == 1 and r.stderr.startswith(f"error: scheduler {address}: cannot connect"), r.output
