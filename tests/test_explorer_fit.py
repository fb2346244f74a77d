"""The explorer on a projector (issue 21): ``#fit=1`` and the f key scale the
frame to the window, keeping its aspect, with the controls out of the way.

Debian's Chromium (headless) is driven over the DevTools protocol on a pipe
(``--remote-debugging-pipe``: no port, no network, no extra package): the
window is resized for real and keys go through the browser's input path, as
a user's would. A screenshot (conftest's ``chromium``) checks the pixels.
"""

import fcntl
import json
import os
import select
import signal
import subprocess
import time

import numpy as np
import pytest

from conftest import CHROMIUM, chromium

import projrender
from projrender.output import images

from test_explorer import CONFIG

#: Seconds any one step (a reply, a page load, a relayout) may take.
STEP_SECONDS = 30
#: The page's size as the frame's, within this many CSS pixels (sizes may be fractional).
PX = 0.75
#: Screenshot: the scaled frame sampled at its pixels' centres is the PNG within this (smooth scaling).
SAMPLE_TOLERANCE = 48


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit") / "out"
    projrender.render(dict(CONFIG, sweep=dict(CONFIG["sweep"], frames=2)), out)
    return out


class DevTools:
    """Headless Chromium on a DevTools pipe (fd 3 commands in, fd 4 replies out,
    each message JSON ending in NUL), with one page attached."""

    def __init__(self, profile, width: int, height: int):
        to_browser, self._write = os.pipe()
        self._read, from_browser = os.pipe()

        def child_fds():  # fds 3 and 4 of the browser, whatever numbers the pipes got here
            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_browser, from_browser)]
            os.dup2(high[0], 3)
            os.dup2(high[1], 4)

        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", "--remote-debugging-pipe", "--hide-scrollbars",
             "--force-color-profile=srgb", f"--window-size={width},{height}", "about:blank"],
            pass_fds=(3, 4), preexec_fn=child_fds, start_new_session=True,
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_browser)
        os.close(from_browser)
        self._buffer, self._id = b"", 0
        page = next(t for t in self.send("Target.getTargets")["targetInfos"] if t["type"] == "page")
        self.target = page["targetId"]
        self.session = self.send("Target.attachToTarget", targetId=self.target, flatten=True)["sessionId"]
        self.window = self.send("Browser.getWindowForTarget", targetId=self.target)["windowId"]

    def send(self, method: str, session: str | None = None, **params) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + STEP_SECONDS
        while True:  # events come in between: skip to this command's reply
            while b"\0" not in self._buffer:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([self._read], [], [], left)[0]:
                    raise TimeoutError(f"no reply to {method}")
                chunk = os.read(self._read, 1 << 16)
                if not chunk:
                    raise EOFError(f"the browser ended during {method}")
                self._buffer += chunk
            raw, self._buffer = self._buffer.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def page(self, method: str, **params) -> dict:
        return self.send(method, self.session, **params)

    def evaluate(self, expression: str):
        result = self.page("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def until(self, expression: str, what: str):
        """Evaluate ``expression`` until it is truthy (at most STEP_SECONDS); its last value."""
        deadline = time.monotonic() + STEP_SECONDS
        while True:
            value = self.evaluate(expression)
            if value or time.monotonic() > deadline:
                return value
            time.sleep(0.05)

    def press(self, key: str, code: str, keycode: int) -> None:
        """A key down and up, as the keyboard sends it (a printable key with its text)."""
        for kind in ("keyDown", "keyUp"):
            text = {"text": key} if kind == "keyDown" and len(key) == 1 else {}
            self.page("Input.dispatchKeyEvent", type=kind, key=key, code=code, windowsVirtualKeyCode=keycode, **text)

    def resize(self, width: int, height: int) -> None:
        self.send("Browser.setWindowBounds", windowId=self.window, bounds={"width": width, "height": height})

    def close(self) -> None:
        try:
            self.send("Browser.close")
            self.proc.wait(timeout=STEP_SECONDS)
        except Exception:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)  # the group this started (start_new_session)
                self.proc.wait()
        finally:
            os.close(self._write)
            os.close(self._read)


@pytest.fixture
def browser(tmp_path):
    tools = DevTools(tmp_path / "profile", 800, 800)  # square: not the shape of any frame of the site
    yield tools
    tools.close()


#: What the test reads of the page: the window, the frame's box, the controls that can be seen, the address.
MEASURE = """JSON.stringify((() => {
  const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; };
  const controls = "#chrome button, #chrome input, #chrome select, #chrome label, #chrome pre";
  const seen = [...document.querySelectorAll(controls)]
    .filter((el) => { const [x, y, w, h] = box(el);
      return w > 0 && h > 0 && x < innerWidth && y < innerHeight && x + w > 0 && y + h > 0; })
    .map((el) => el.id || el.tagName);
  const page = document.scrollingElement;
  return { window: [innerWidth, innerHeight], frame: box(document.getElementById("viewport")), controls: seen,
           hash: location.hash, scroll: [page.scrollWidth, page.scrollHeight] };
})())"""


def measure(tools: DevTools) -> dict:
    return json.loads(tools.evaluate(MEASURE))


def fits(m: dict, frame: tuple[int, int]) -> bool:
    """The frame's box is inside the window, as large as it holds (one side
    fills it), with the frame's aspect, centred; nothing scrolls."""
    (W, H), (x, y, w, h) = m["window"], m["frame"]
    scale = min(W / frame[0], H / frame[1])
    return (abs(w - frame[0] * scale) <= PX and abs(h - frame[1] * scale) <= PX
            and abs(w / h - frame[0] / frame[1]) < 1e-3 * frame[0] / frame[1]
            and -PX <= x and x + w <= W + PX and -PX <= y and y + h <= H + PX
            and abs(x - (W - w) / 2) <= PX and abs(y - (H - h) / 2) <= PX
            and m["scroll"][0] <= W and m["scroll"][1] <= H)


def frame_size(site) -> tuple[int, int]:
    pixels, _ = images.read_image(site / "frames" / "frame_0001.png")
    return pixels.shape[1], pixels.shape[0]


def open_page(tools: DevTools, site, fragment: str) -> dict:
    tools.page("Page.navigate", url=(site / "explorer" / "index.html").as_uri() + fragment)
    assert tools.until("document.readyState === 'complete' && document.body.dataset.frame !== undefined",
                       "the page")
    return measure(tools)


@pytest.mark.browser
def test_fit_in_the_address_scales_the_frame_to_the_window(site, browser):
    frame = frame_size(site)
    m = open_page(browser, site, "#frame=1&fit=1")
    W, H = m["window"]
    assert abs(W / H - frame[0] / frame[1]) > 0.2 and (W, H) != frame  # the window's shape is not the frame's
    assert fits(m, frame), m
    assert m["frame"][2] > frame[0]  # scaled up, not 1:1
    assert m["controls"] == [], m  # nothing of the controls in the window
    assert m["hash"] == "#frame=1&fit=1"
    for width, height in ((1200, 400), (420, 700)):  # limited by the height, then by the width
        before = m["window"]
        browser.resize(width, height)
        browser.until(f"innerWidth !== {before[0]} || innerHeight !== {before[1]}", "the resize")
        deadline = time.monotonic() + STEP_SECONDS
        while not fits(m := measure(browser), frame) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert m["window"] != before and fits(m, frame), m
        assert m["controls"] == [], m
    assert m["frame"][2] < frame[0] and m["frame"][2] == pytest.approx(m["window"][0], abs=PX)  # scaled down


@pytest.mark.browser
def test_the_f_key_toggles_fit_and_the_address_keeps_it(site, browser):
    frame = frame_size(site)
    m = open_page(browser, site, "#frame=1")
    assert m["frame"][2:] == list(frame) and "slider" in m["controls"] and "play" in m["controls"]  # 1:1, controls
    browser.press("f", "KeyF", 70)
    m = browser.until(f"location.hash === '#frame=1&fit=1' && {MEASURE}", "fit on")
    assert m, "f did not put fit=1 in the address"
    m = json.loads(m)
    assert fits(m, frame) and m["controls"] == [], m
    browser.press("ArrowLeft", "ArrowLeft", 37)  # the keys still work in fit mode; fit stays in the address
    assert browser.until("location.hash === '#frame=0&fit=1'", "a frame back")
    browser.press("f", "KeyF", 70)
    m = browser.until(f"location.hash === '#frame=0' && {MEASURE}", "fit off")
    assert m, "f again did not take fit=1 out of the address"
    m = json.loads(m)
    assert m["frame"][2:] == list(frame) and "slider" in m["controls"], m
    m = open_page(browser, site, "#frame=0&fit=0")  # fit=0 is the 1:1 page
    assert m["frame"][2:] == list(frame) and m["hash"] == "#frame=0"


@pytest.mark.browser
def test_fit_shows_the_frame_scaled_and_nothing_else(site, tmp_path):
    """The screenshot of #fit=1 at 800x500: the frame scaled into the centred
    box the window holds, its background everywhere else (no controls)."""
    frame, _ = images.read_image(site / "frames" / "frame_0001.png")
    frame = frame[..., :3].astype(int)
    shot_path = tmp_path / "shot.png"
    chromium(["--force-color-profile=srgb", "--hide-scrollbars", "--virtual-time-budget=5000",
              f"--screenshot={shot_path}", "--window-size=800,500",
              (site / "explorer" / "index.html").as_uri() + "#frame=1&fit=1"], tmp_path / "profile")
    shot, _ = images.read_image(shot_path)
    shot = shot[..., :3].astype(int)
    (H, W), (h, w) = shot.shape[:2], frame.shape[:2]
    scale = min(W / w, H / h)
    top, left = (H - h * scale) / 2, (W - w * scale) / 2
    rows, cols = np.arange(H), np.arange(W)
    outside = ((rows[:, None] < np.floor(top)) | (rows[:, None] >= np.ceil(top + h * scale))
               | (cols[None, :] < np.floor(left)) | (cols[None, :] >= np.ceil(left + w * scale)))
    background = shot[0, 0]
    assert (shot[outside] == background).all()  # nothing drawn outside the frame's box
    ys = np.floor(top + (np.arange(h) + 0.5) * scale).astype(int)
    xs = np.floor(left + (np.arange(w) + 0.5) * scale).astype(int)
    sampled = shot[ys[:, None], xs[None, :]]
    assert np.percentile(np.abs(sampled - frame).max(axis=-1), 99) <= SAMPLE_TOLERANCE


@pytest.mark.browser
def test_hovering_a_ray_works_in_fit_mode(site, browser):
    """The pointer's place is read in frame pixels: the fit mode's scale is undone."""
    m = open_page(browser, site, "#frame=1&fit=1")
    scale = m["frame"][2] / frame_size(site)[0]
    assert scale > 1.5
    ray = next(r for r in json.loads((site / "rays" / "frame_0001.json").read_text())["rays"] if r["hit"] is not None)
    primary = browser.evaluate("window.PROJRENDER_EXPLORER.panels.primary")
    x = m["frame"][0] + (primary[0] + ray["pixel"][0]) * scale
    y = m["frame"][1] + (primary[1] + ray["pixel"][1]) * scale
    browser.page("Input.dispatchMouseEvent", type="mouseMoved", x=x, y=y)
    shown = browser.until("document.getElementById('ray').textContent.includes('distance') && "
                          "document.getElementById('ray').textContent", "the ray's record")
    assert shown and f"distance {ray['distance']:.6g}" in shown, shown
