"""What the tests of ``projrender serve`` share: a small config written out,
a real server process, the WebSocket protocol read by hand, and the
overrides a page shows applied to the config by the test's own merge."""

from __future__ import annotations

import contextlib
import copy
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

#: A two-panel lesson, small: O swept 0 -> 1 (linear, so a slider's u is O), an observer.
CONFIG = {
    "name": "live",
    "image": {"width": 240, "height": 135},
    "panels": ["primary", "observer"],
    "sweep": {"frames": 5, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}},
    "scene": {"objects": [
        {"shape": "sphere", "radius": 1.0, "center": [0.0, 0.0, 0.0], "color": [0.8, 0.3, 0.2]},
        {"shape": "box", "size": [6.0, 0.2, 4.0], "center": [0.0, -1.2, 0.0], "color": [0.6, 0.6, 0.6]},
    ]},
    "cameras": {"primary": {"eye": [0.0, 0.5, 5.0], "target": [0.0, 0.0, 0.0]},
                "observer": {"eye": [7.0, 3.0, 6.0], "target": [0.0, 0.0, 0.0], "far": 200}},
}

SERVE_START_S = 120  # a cold kernel cache compiles first


def write_config(folder: Path, data: dict | None = None) -> Path:
    path = Path(folder) / "live.yaml"
    path.write_text(yaml.safe_dump(data or CONFIG, sort_keys=False))
    return path


class Server:
    """``projrender serve PATH --port 0`` as a process in PATH's folder; its
    URL parsed from the line it prints."""

    def __init__(self, path: Path, *args: str):
        self.process = subprocess.Popen([sys.executable, "-m", "projrender", "serve", str(path), "--port", "0", *args],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                        env={**os.environ, "PYTHONUNBUFFERED": "1"},
                                        cwd=Path(path).parent)  # its saves go under its working folder
        line = self.process.stdout.readline()
        found = re.search(r"at (http://(\S+?)/\?token=(\S+))", line)
        if not found:
            self.process.kill()
            raise AssertionError(f"no URL printed: {line!r} {self.process.stderr.read()[-2000:]}")
        self.url, self.host, self.token = found.groups()

    def ws_url(self, token: str | None = None) -> str:
        return f"ws://{self.host}/ws?token={self.token if token is None else token}"

    def connect(self, origin: str | None = "same"):
        from websockets.sync.client import connect

        return connect(self.ws_url(), origin=f"http://{self.host}" if origin == "same" else origin,
                       max_size=None, open_timeout=30)

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                return self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                raise
        return self.process.returncode


@contextlib.contextmanager
def serving(path: Path, *args: str):
    server = Server(path, *args)
    try:
        yield server
    finally:
        server.stop()


def receive(ws, timeout: float = 60) -> dict | tuple[dict, np.ndarray]:
    """The next message: a dict (text), or (header, (h, w, 3) uint8 pixels) (a picture)."""
    message = ws.recv(timeout=timeout)
    if isinstance(message, str):
        return json.loads(message)
    n = struct.unpack(">I", message[:4])[0]
    header = json.loads(message[4:4 + n])
    pixels = np.frombuffer(message[4 + n:], np.uint8).reshape(header["height"], header["width"], 3)
    return header, pixels


def exact_picture(ws, request_id: int, timeout: float = 60):
    """Messages until the exact picture of ``request_id``: (header, pixels, everything received)."""
    seen = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = receive(ws, end - time.monotonic())
        seen.append(got)
        if isinstance(got, tuple) and got[0]["id"] == request_id and not got[0]["draft"]:
            return got[0], got[1], seen
        if isinstance(got, dict) and got.get("type") == "error" and got.get("id") == request_id:
            raise AssertionError(got)
    raise AssertionError(f"no exact picture of request {request_id} in {timeout} s: {seen!r:.400}")


def render_request(ws, request_id: int, state: dict, draft: bool = False) -> None:
    ws.send(json.dumps({"type": "render", "id": request_id, "state": state, "draft": draft}))


def with_overrides(config: dict, overrides: dict) -> dict:
    """``config`` with ``overrides`` merged in, as a reader of the page's YAML
    would do it by hand: mappings merged key by key, anything else replaced,
    a null removing the key (``sweep: null``)."""
    out = copy.deepcopy(config)

    def merge(into: dict, new: dict):
        for key, value in new.items():
            if value is None:
                into.pop(key, None)
            elif isinstance(value, dict) and isinstance(into.get(key), dict):
                merge(into[key], value)
            else:
                into[key] = copy.deepcopy(value)
    merge(out, overrides)
    return out


# ------------------------------------------------------------- a page in Chromium

CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: Seconds a page may take to show the exact picture of a state.
SETTLE_S = 60


def make_driver():
    """Debian's Chromium through its chromedriver (selenium; nothing downloaded),
    headless, one CSS pixel a pixel, sRGB: what it shows is what it was sent."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--force-device-scale-factor=1", "--force-color-profile=srgb", "--window-size=1400,900",
                 "--hide-scrollbars", "--disable-background-networking", "--disable-component-update",
                 "--disable-background-timer-throttling", "--disable-renderer-backgrounding"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def live(driver, expression: str):
    """A value of the page's ``window.projrenderLive``."""
    return driver.execute_script(f"return window.projrenderLive && window.projrenderLive.{expression};")


def settle(driver, after: int) -> dict:
    """Wait until the page shows an exact picture of a request sent after
    ``after`` requests, and nothing newer is on its way; its header."""
    end = time.monotonic() + SETTLE_S
    while time.monotonic() < end:
        shown = driver.execute_script("const l = window.projrenderLive; return l && l.exact && "
                                      "{id: l.exact.id, sent: l.sent};")
        if shown and shown["id"] >= after and shown["id"] == shown["sent"]:
            return live(driver, "exact")
        time.sleep(0.05)
    raise AssertionError(f"no exact picture: {live(driver, 'errors')}")


def shown_pixels(driver) -> np.ndarray:
    """The canvas as the screen shows it, (h, w, 3) uint8."""
    import tempfile

    import OpenImageIO as oiio
    from selenium.webdriver.common.by import By

    png = driver.find_element(By.ID, "frame").screenshot_as_png
    with tempfile.NamedTemporaryFile(suffix=".png") as fh:
        fh.write(png)
        fh.flush()
        pixels = oiio.ImageBuf(fh.name).get_pixels(oiio.UINT8)
    return np.ascontiguousarray(pixels[..., :3])
