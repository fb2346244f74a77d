"""``projrender serve`` as a real process on 127.0.0.1: the token and the
origin, the protocol (exact pictures, drafts, errors on a connection that
stays open, superseded states dropped), the watched config, Ctrl-C and a
port in use."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import yaml
from websockets.exceptions import InvalidStatus

import projrender
from live_helpers import (CONFIG, Server, exact_picture, receive, render_request, serving, with_overrides,
                          write_config)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    path = write_config(tmp_path_factory.mktemp("live"))
    with serving(path) as running:
        running.path = path
        yield running


def status_of(url: str) -> int:
    try:
        return urllib.request.urlopen(url, timeout=30).status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_the_page_needs_its_token(server):
    assert server.host.startswith("127.0.0.1:")  # loopback unless --host says otherwise
    assert status_of(server.url) == 200
    base = server.url.split("?")[0]
    assert status_of(base) == 403
    assert status_of(base + "?token=" + "x" * len(server.token)) == 403
    from websockets.sync.client import connect

    with pytest.raises(InvalidStatus) as refused:
        connect(server.ws_url(token="wrong"), origin=f"http://{server.host}", open_timeout=30)
    assert refused.value.response.status_code == 403


def test_a_socket_from_another_origin_is_refused(server):
    with pytest.raises(InvalidStatus) as refused:
        server.connect(origin="http://evil.example")
    assert refused.value.response.status_code == 403
    with server.connect() as ws:  # the page's own origin
        assert receive(ws)["type"] == "config"
    with server.connect(origin=None) as ws:  # a program, not a browser: no Origin header
        assert receive(ws)["type"] == "config"


def test_an_exact_picture_is_frame_of_the_config_with_the_pages_overrides(server):
    """The state: O at 0.4 (u = 0.4 on a linear 0 -> 1 sweep), the observer
    moved, the view volume off. Expected: the config file as written, with
    the overrides YAML the server sends merged in by the test, rendered by
    projrender.frame; and the state's config holds the values set by hand."""
    with server.connect() as ws:
        assert receive(ws)["type"] == "config"
        state = {"u": {"cameras.primary.O": 0.4},
                 "set": {"cameras.observer.eye": [6.0, 4.0, -7.0], "overlay.view_volume.show": False}}
        render_request(ws, 1, state)
        header, pixels, _ = exact_picture(ws, 1)
    overrides = yaml.safe_load(header["overrides"])
    assert overrides["sweep"] is None and overrides["cameras"]["primary"]["O"] == 0.4
    assert overrides["cameras"]["observer"]["eye"] == [6.0, 4.0, -7.0]
    assert overrides["overlay"]["view_volume"] == {"show": False}
    expected = projrender.frame(with_overrides(CONFIG, overrides), 0)
    assert pixels.shape[1] == 480  # two 240 x 135 panels in a row (and a label strip under them, this small)
    assert np.array_equal(pixels, np.asarray(expected))
    assert [(p["name"], p["x"], p["y"], p["w"], p["h"]) for p in header["panels"]] == [
        ("primary", 0, 0, 240, 135), ("observer", 240, 0, 240, 135)]
    assert header["cameras"]["observer"]["eye"] == [6.0, 4.0, -7.0]


def test_a_draft_is_followed_by_the_exact_picture(server):
    with server.connect() as ws:
        receive(ws)
        render_request(ws, 7, {"u": {"cameras.primary.O": 0.9}}, draft=True)
        first = receive(ws)
        header, _, _ = exact_picture(ws, 7)
    assert first[0]["draft"] and first[0]["id"] == 7 and first[1].shape[1] == 240  # half of each side
    assert [p["h"] for p in first[0]["panels"]] == [68, 68]
    assert not header["draft"] and header["width"] == 480


def test_bad_messages_and_states_are_errors_and_the_connection_stays_open(server):
    with server.connect() as ws:
        receive(ws)
        ws.send("not json")
        assert receive(ws)["lines"][0].startswith("error: message: ")
        ws.send(json.dumps({"type": "render", "id": "one"}))
        assert receive(ws)["lines"] == ["error: message: message.id: a whole number"]
        render_request(ws, 2, {"set": {"cameras.primary.O": 2}})
        reply = receive(ws)
        assert reply["type"] == "error" and reply["id"] == 2
        assert reply["lines"] == ["error: state: cameras.primary.O: must be in [0, 1], got 2.0"]
        render_request(ws, 3, {"set": {"scene.objects.0.mesh": "/etc/passwd"}})  # names a file: not settable
        reply = receive(ws)
        assert reply["id"] == 3 and "state.set.scene.objects.0.mesh: not a key a page may set" in reply["lines"][0]
        render_request(ws, 4, {"u": {"cameras.primary.O": 1.5}})
        assert receive(ws)["lines"] == ["error: state.u.cameras.primary.O: in [0, 1], got 1.5"]
        render_request(ws, 5, {"u": {"cameras.primary.O": 0.25}})
        header, _, _ = exact_picture(ws, 5)  # still served
    assert header["cameras"]["primary"]["O"] == 0.25


def test_superseded_states_are_dropped(server):
    """Twenty drafts sent at once: the server renders the one it is on and
    then only the newest, so far fewer pictures come back than were asked
    for, in order, ending with the newest state's exact picture."""
    with server.connect() as ws:
        receive(ws)
        for i in range(1, 21):
            render_request(ws, i, {"u": {"cameras.primary.O": i / 20}}, draft=True)
        header, _, seen = exact_picture(ws, 20)
    ids = [m[0]["id"] for m in seen if isinstance(m, tuple)]
    assert ids == sorted(ids) and len(ids) <= 6, ids
    assert header["cameras"]["primary"]["O"] == 1.0


def test_a_page_that_leaves_mid_render_costs_nothing(server):
    with server.connect() as ws:
        receive(ws)
        render_request(ws, 1, {"u": {"cameras.primary.O": 0.6}})
    with server.connect() as ws:  # the server still serves, promptly
        receive(ws)
        t0 = time.monotonic()
        render_request(ws, 1, {"u": {"cameras.primary.O": 0.7}})
        exact_picture(ws, 1)
    assert time.monotonic() - t0 < 10


def test_saving_the_config_renders_it_again_and_a_broken_one_shows_its_errors(tmp_path):
    path = write_config(tmp_path)
    with serving(path) as server, server.connect() as ws:
        receive(ws)
        render_request(ws, 1, {"u": {"cameras.primary.O": 0.5}})
        _, before, _ = exact_picture(ws, 1)
        changed = json.loads(json.dumps(CONFIG))
        changed["scene"]["objects"][0]["color"] = [0.1, 0.7, 0.2]
        path.write_text(yaml.safe_dump(changed, sort_keys=False))
        assert receive(ws)["type"] == "config"
        header, after, _ = exact_picture(ws, 1)  # the page's state, again (how soon: benchmarks/bench_live.py)
        assert not np.array_equal(before, after)
        assert np.array_equal(after, np.asarray(projrender.frame(with_overrides(changed,
                                                                                yaml.safe_load(header["overrides"])))))
        broken = json.loads(json.dumps(changed))
        broken["cameras"]["primary"]["fov_y"] = 500
        path.write_text(yaml.safe_dump(broken, sort_keys=False))
        reply = receive(ws)
        assert reply["type"] == "config_error"
        assert reply["lines"][0].startswith(f"error: {path}: cameras.primary.fov_y: ")
        render_request(ws, 2, {"u": {"cameras.primary.O": 0.5}})  # the last good config still renders
        _, kept, _ = exact_picture(ws, 2)
        assert np.array_equal(kept, after)
    assert yaml.safe_load(path.read_text()) == broken  # the server never writes the config


def children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry))
    return out


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_ctrl_c_stops_it_with_status_130_and_leaves_no_process(tmp_path):
    server = Server(write_config(tmp_path))
    with server.connect() as ws:
        receive(ws)
        render_request(ws, 1, {})
        exact_picture(ws, 1)
        kids = children(server.process.pid)
        assert server.stop() == 130
    assert "Traceback" not in server.process.stderr.read()
    assert not [k for k in kids if alive(k)]


def test_a_port_in_use_is_an_error_line(tmp_path):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    port = taken.getsockname()[1]
    try:
        done = subprocess.run([sys.executable, "-m", "projrender", "serve", str(write_config(tmp_path)), "--port",
                               str(port)], capture_output=True, text=True, timeout=120)
    finally:
        taken.close()
    assert done.returncode == 2
    assert done.stderr == (f"error: --port {port}: the port is in use on 127.0.0.1 (another server?); "
                           f"give another, or --port 0\n")


def test_a_bad_config_is_the_clis_error_lines(tmp_path):
    bad = json.loads(json.dumps(CONFIG))
    bad["cameras"]["primary"]["O"] = 3
    done = subprocess.run([sys.executable, "-m", "projrender", "serve", str(write_config(tmp_path, bad))],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(f"error: {tmp_path / 'live.yaml'}: cameras.primary.O: ")


def test_keyframes_saved_as_a_sweep_render_as_the_page_showed_them(tmp_path, monkeypatch):
    """Two keyframes (O and the observer moved): the saved YAML, rendered by
    projrender.frame at the keyframes' frames it reports, gives the page's
    exact pictures; it goes under the live folder beside an existing file,
    never over it; the figure is the state's frame PNG and a PDF."""
    monkeypatch.chdir(tmp_path)
    path = write_config(tmp_path)
    folder = tmp_path / "outputs" / "live-live"
    folder.mkdir(parents=True)
    (folder / "sweep-0001.yaml").write_text("someone else's\n")
    keyframes = [{"u": {"cameras.primary.O": 0.2}},
                 {"u": {"cameras.primary.O": 0.9}, "set": {"cameras.observer.eye": [5.0, 5.0, -6.0]}}]
    with serving(path) as server, server.connect() as ws:
        receive(ws)
        pictures = []
        for i, state in enumerate(keyframes, 1):
            render_request(ws, i, state)
            pictures.append(exact_picture(ws, i)[1])
        ws.send(json.dumps({"type": "save_sweep", "id": -1, "keyframes": keyframes}))
        saved = receive(ws)
        ws.send(json.dumps({"type": "save_figure", "id": -2, "state": keyframes[1]}))
        figure = receive(ws, timeout=120)
    assert saved["type"] == "saved" and saved["kind"] == "sweep"
    assert saved["path"] == "outputs/live-live/sweep-0002.yaml"
    assert (folder / "sweep-0001.yaml").read_text() == "someone else's\n"
    sweep = yaml.safe_load((tmp_path / saved["path"]).read_text())
    assert len(saved["keyframe_frames"]) == 2 and sweep["sweep"]["frames"] == saved["frames"]
    for k, picture in zip(saved["keyframe_frames"], pictures):
        assert np.array_equal(np.asarray(projrender.frame(tmp_path / saved["path"], k)), picture)
    assert figure["kind"] == "figure"
    png, pdf = (tmp_path / f for f in figure["files"])
    assert png.parent.parent.parent == folder and pdf.read_bytes().startswith(b"%PDF")
    from projrender.output.images import read_image

    assert np.array_equal(read_image(png)[0], pictures[1])


def test_saving_a_mesh_the_config_reads_renders_it_again(tmp_path):
    mesh = tmp_path / "wedge.obj"
    wedge = "v -1 0 0\nv 1 0 0\nv 0 {top} 0\nv 0 0 1\nf 1 2 3\nf 1 4 2\nf 2 4 3\nf 3 4 1\n"
    mesh.write_text(wedge.format(top=1.5))
    data = json.loads(json.dumps(CONFIG))
    data["scene"]["objects"][0] = {"mesh": "wedge.obj", "center": [0.0, 0.3, 0.0], "color": [0.8, 0.3, 0.2]}
    path = write_config(tmp_path, data)
    with serving(path) as server, server.connect() as ws:
        receive(ws)
        render_request(ws, 1, {"u": {"cameras.primary.O": 0.3}})
        _, before, _ = exact_picture(ws, 1)
        mesh.write_text(wedge.format(top=0.6))
        assert receive(ws)["type"] == "config"
        header, after, _ = exact_picture(ws, 1)
    assert not np.array_equal(before, after)
    state = tmp_path / "state.yaml"  # beside the config: its mesh path holds
    state.write_text(yaml.safe_dump(with_overrides(data, yaml.safe_load(header["overrides"]))))
    assert np.array_equal(after, np.asarray(projrender.frame(state, 0)))
