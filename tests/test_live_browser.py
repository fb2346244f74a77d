"""``projrender serve`` driven in a real Chromium (Debian's chromium and
chromium-driver, through selenium): the picture a page shows, read back
from the screen, against ``projrender.frame`` of the config with the
overrides the page reports merged in by the test."""

from __future__ import annotations

import copy
import io
import shutil
import time

import numpy as np
import pytest
import yaml

import projrender
from live_helpers import CONFIG, serving, with_overrides, write_config

pytestmark = pytest.mark.browser

CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: Seconds a page may take to show the exact picture of a state.
SETTLE_S = 60
#: What switches each layer off, written out (not taken from the code under test).
LAYER_OFF = {
    "rays": {"rays": {"show": False}},
    "markers": {"rays": {"markers": False}},
    "view_volume": {"view_volume": {"show": False}},
    "image_plane": {"image_plane": {"show": False}},
    "virtual_eye": {"virtual_eye": {"show": False}},
    "labels": {"labels": {"titles": False}},
    "matrix": {"labels": {"matrix": False}},
}


@pytest.fixture(scope="module")
def driver():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--force-device-scale-factor=1", "--force-color-profile=srgb", "--window-size=1400,900",
                 "--hide-scrollbars", "--disable-background-networking", "--disable-component-update"):
        options.add_argument(flag)
    browser = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield browser
    browser.quit()


@pytest.fixture(scope="module")
def page(driver, tmp_path_factory):
    path = write_config(tmp_path_factory.mktemp("live_browser"))
    with serving(path) as server:
        driver.get(server.url)
        settle(driver, 1)
        yield driver, server, path


def live(driver, expression: str):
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
    import OpenImageIO as oiio
    from selenium.webdriver.common.by import By

    png = driver.find_element(By.ID, "frame").screenshot_as_png
    buf = oiio.ImageBuf(oiio.ImageSpec(1, 1, 3, "uint8"))
    path = io.BytesIO(png)
    import tempfile
    with tempfile.NamedTemporaryFile(suffix=".png") as fh:
        fh.write(path.getvalue())
        fh.flush()
        buf = oiio.ImageBuf(fh.name)
        pixels = buf.get_pixels(oiio.UINT8)
    return np.ascontiguousarray(pixels[..., :3])


def expected(header: dict, config: dict = CONFIG) -> np.ndarray:
    return np.asarray(projrender.frame(with_overrides(config, yaml.safe_load(header["overrides"])), 0))


def test_the_o_slider_dragged_shows_frame_at_that_o(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver, _, _ = page
    slider = driver.find_element(By.CSS_SELECTOR, "input[data-key='cameras.primary.O']")
    sent = live(driver, "sent")
    width = slider.size["width"]
    ActionChains(driver).click_and_hold(slider).move_by_offset(width // 8, 0).move_by_offset(width // 8, 0) \
        .release().perform()  # from the middle to about three quarters
    header = settle(driver, sent + 1)
    O = header["cameras"]["primary"]["O"]
    assert 0.6 < O < 0.9 and float(slider.get_attribute("value")) == pytest.approx(O)
    assert yaml.safe_load(header["overrides"])["cameras"]["primary"]["O"] == O
    assert live(driver, "pictures") > live(driver, "exactPictures") - 1  # drafts came while it moved
    assert np.array_equal(shown_pixels(driver), expected(header))


def test_an_observer_orbited_by_dragging_shows_frame_at_the_pose_the_page_reports(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver, _, _ = page
    canvas = driver.find_element(By.ID, "frame")
    before = live(driver, "exact")["cameras"]["observer"]
    sent = live(driver, "sent")
    observer = next(p for p in live(driver, "exact")["panels"] if p["name"] == "observer")
    # from the observer panel's centre (offsets are from the canvas's centre)
    start_x = observer["x"] + observer["w"] // 2 - canvas.size["width"] // 2
    start_y = observer["y"] + observer["h"] // 2 - canvas.size["height"] // 2
    ActionChains(driver).move_to_element_with_offset(canvas, start_x, start_y).click_and_hold() \
        .move_by_offset(20, 5).move_by_offset(20, 5).move_by_offset(20, 0).release().perform()
    header = settle(driver, sent + 1)
    pose = header["cameras"]["observer"]
    assert pose["target"] == before["target"] and pose["eye"] != before["eye"]
    radius = np.linalg.norm(np.subtract(before["eye"], before["target"]))
    assert np.linalg.norm(np.subtract(pose["eye"], pose["target"])) == pytest.approx(radius, rel=1e-9)  # an orbit
    overrides = yaml.safe_load(header["overrides"])
    assert overrides["cameras"]["observer"]["eye"] == pose["eye"]
    assert np.array_equal(shown_pixels(driver), expected(header))


def test_every_layer_switched_off_is_the_config_with_it_off(page):
    """Each layer's box unticked alone: the screen equals the config with
    that layer's key set off by hand (LAYER_OFF) and the page's other
    overrides; ticked again, the picture comes back."""
    from selenium.webdriver.common.by import By

    driver, _, _ = page
    reference = settle(driver, 0)
    for layer, off in LAYER_OFF.items():
        box = driver.find_element(By.ID, f"layer-{layer}")
        assert box.is_selected(), layer
        sent = live(driver, "sent")
        box.click()
        header = settle(driver, sent + 1)
        overrides = yaml.safe_load(header["overrides"])
        by_hand = with_overrides(with_overrides(CONFIG, {k: v for k, v in overrides.items() if k != "overlay"}),
                                 {"overlay": off})
        shown = shown_pixels(driver)
        assert np.array_equal(shown, np.asarray(projrender.frame(by_hand, 0))), layer
        sent = live(driver, "sent")
        box.click()
        settle(driver, sent + 1)
    assert reference["cameras"] == live(driver, "exact")["cameras"]


def test_saving_the_yaml_changes_the_page_and_breaking_it_shows_the_error(page):
    driver, _, path = page
    shown = live(driver, "exactPictures")
    changed = copy.deepcopy(CONFIG)
    changed["scene"]["objects"][0]["color"] = [0.2, 0.3, 0.9]
    path.write_text(yaml.safe_dump(changed, sort_keys=False))
    end = time.monotonic() + SETTLE_S
    while live(driver, "exactPictures") == shown and time.monotonic() < end:
        time.sleep(0.05)
    header = settle(driver, 0)
    assert np.array_equal(shown_pixels(driver), expected(header, changed))
    broken = copy.deepcopy(changed)
    broken["cameras"]["primary"]["near"] = -1
    path.write_text(yaml.safe_dump(broken, sort_keys=False))
    from selenium.webdriver.common.by import By

    end = time.monotonic() + SETTLE_S
    while not live(driver, "errors.length") and time.monotonic() < end:
        time.sleep(0.05)
    box = driver.find_element(By.ID, "errors")
    assert box.is_displayed() and box.text.startswith(f"error: {path}: cameras.primary.near: ")
    assert np.array_equal(shown_pixels(driver), expected(header, changed))  # the last good picture stays
    path.write_text(yaml.safe_dump(CONFIG, sort_keys=False))
    end = time.monotonic() + SETTLE_S
    while live(driver, "errors.length") and time.monotonic() < end:
        time.sleep(0.05)
    assert not box.is_displayed()
