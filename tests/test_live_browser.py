"""``projrender serve`` driven in a real Chromium (Debian's chromium and
chromium-driver, through selenium): the picture a page shows, read back
from the screen, against ``projrender.frame`` of the config with the
overrides the page reports merged in by the test."""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest
import yaml

import projrender
from live_helpers import (CONFIG, SETTLE_S, live, make_driver, serving, settle, shown_pixels, with_overrides,
                          write_config)

pytestmark = pytest.mark.browser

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
    browser = make_driver()
    yield browser
    browser.quit()


@pytest.fixture(scope="module")
def page(driver, tmp_path_factory):
    path = write_config(tmp_path_factory.mktemp("live_browser"))
    with serving(path) as server:
        driver.get(server.url)
        settle(driver, 1)
        yield driver, server, path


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


def test_keyframes_saved_as_a_sweep_render_in_the_batch_as_the_page_showed_them(page, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver, server, path = page
    shown = []
    slider = driver.find_element(By.CSS_SELECTOR, "input[data-key='cameras.primary.O']")
    sent = live(driver, "sent")
    ActionChains(driver).click_and_hold(slider).move_by_offset(-slider.size["width"] // 4, 0).release().perform()
    settle(driver, sent + 1)
    shown.append(shown_pixels(driver))
    driver.find_element(By.ID, "add-keyframe").click()
    canvas = driver.find_element(By.ID, "frame")
    observer = next(p for p in live(driver, "exact")["panels"] if p["name"] == "observer")
    sent = live(driver, "sent")
    ActionChains(driver).move_to_element_with_offset(
        canvas, observer["x"] + observer["w"] // 2 - canvas.size["width"] // 2,
        observer["y"] + observer["h"] // 2 - canvas.size["height"] // 2).click_and_hold() \
        .move_by_offset(-30, -10).move_by_offset(-30, 0).release().perform()
    settle(driver, sent + 1)
    shown.append(shown_pixels(driver))
    driver.find_element(By.ID, "add-keyframe").click()
    driver.find_element(By.ID, "save-sweep").click()
    end = time.monotonic() + SETTLE_S
    while not live(driver, "saved.length") and time.monotonic() < end:
        time.sleep(0.05)
    saved = live(driver, "saved")[0]
    assert saved["kind"] == "sweep" and driver.find_element(By.ID, "saved").text.startswith("sweep: ")
    result = projrender.render(path.parent / saved["path"], tmp_path / "batch", frames=saved["keyframe_frames"])
    from projrender.output.images import read_image

    assert len(result.frames) == len(shown) == 2
    for frame, picture in zip(result.frames, shown):
        assert np.array_equal(read_image(frame)[0], picture)


def test_the_sampled_ray_under_the_pointer_is_reported(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver, _, _ = page
    header = settle(driver, 0)
    primary = next(p for p in header["panels"] if p["name"] == "primary")
    ray = next(r for r in header["rays"] if r["hit"] is not None)
    canvas = driver.find_element(By.ID, "frame")
    ActionChains(driver).move_to_element_with_offset(
        canvas, round(primary["x"] + ray["pixel"][0] - canvas.size["width"] / 2) + 1,
        round(primary["y"] + ray["pixel"][1] - canvas.size["height"] / 2)).perform()
    shown = live(driver, "ray")
    assert shown is not None and shown["pixel"] == ray["pixel"] and shown["object"] == ray["object"]
    text = driver.find_element(By.ID, "ray").text
    assert text.splitlines()[0].startswith("pixel") and ray["object"] in text
    eye = header["cameras"]["primary"]["eye"]
    assert shown["distance"] == pytest.approx(float(np.linalg.norm(np.subtract(shown["hit"], eye))), rel=1e-9)


def other_overrides(header: dict, *drop: str) -> dict:
    overrides = yaml.safe_load(header["overrides"])
    for key in drop:
        overrides.pop(key, None)
    return overrides


def test_the_wheel_dollies_r_resets_and_shift_orbits_the_primary(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.actions.wheel_input import ScrollOrigin
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    driver, _, _ = page
    canvas = driver.find_element(By.ID, "frame")
    header = settle(driver, 0)
    observer = next(p for p in header["panels"] if p["name"] == "observer")
    at = (observer["x"] + observer["w"] // 2 - canvas.size["width"] // 2,
          observer["y"] + observer["h"] // 2 - canvas.size["height"] // 2)
    before = header["cameras"]["observer"]
    sent = live(driver, "sent")
    ActionChains(driver).scroll_from_origin(ScrollOrigin.from_element(canvas, *at), 0, 200).perform()
    header = settle(driver, sent + 1)
    after = header["cameras"]["observer"]
    v0, v1 = np.subtract(before["eye"], before["target"]), np.subtract(after["eye"], after["target"])
    assert np.linalg.norm(v1) > 1.2 * np.linalg.norm(v0)  # out, along the same line
    assert np.allclose(v1 / np.linalg.norm(v1), v0 / np.linalg.norm(v0), rtol=0, atol=1e-12)
    assert np.array_equal(shown_pixels(driver), expected(header))
    sent = live(driver, "sent")
    ActionChains(driver).move_to_element_with_offset(canvas, *at).send_keys_to_element(canvas, "r").perform()
    header = settle(driver, sent + 1)
    assert header["cameras"]["observer"]["eye"] == CONFIG["cameras"]["observer"]["eye"]  # as configured
    assert "eye" not in (yaml.safe_load(header["overrides"])["cameras"].get("observer") or {})
    primary_eye = header["cameras"]["primary"]["eye"]
    sent = live(driver, "sent")
    ActionChains(driver).move_to_element_with_offset(canvas, *at).key_down(Keys.SHIFT).click_and_hold() \
        .move_by_offset(25, 0).move_by_offset(25, 0).release().key_up(Keys.SHIFT).perform()
    header = settle(driver, sent + 1)
    assert header["cameras"]["primary"]["eye"] != primary_eye
    assert header["cameras"]["observer"]["eye"] == CONFIG["cameras"]["observer"]["eye"]
    assert np.array_equal(shown_pixels(driver), expected(header))


def test_the_theme_layout_and_opt_in_layers_chosen_are_the_config_with_them(page):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    driver, _, _ = page
    chosen = [("theme", "light", {"theme": "light"}), ("layout", "column", {"layout": "column"})]
    for select_id, value, by_hand in chosen:
        sent = live(driver, "sent")
        Select(driver.find_element(By.ID, select_id)).select_by_value(value)
        header = settle(driver, sent + 1)
        config = with_overrides(with_overrides(CONFIG, other_overrides(header, select_id)), by_hand)
        assert np.array_equal(shown_pixels(driver), np.asarray(projrender.frame(config, 0))), select_id
    assert header["width"] == 240 and [p["y"] for p in header["panels"]] == [0, 135]  # a column
    for layer in ("vanishing", "edges"):  # off unless asked for: ticked, each is the config with it shown
        box = driver.find_element(By.ID, f"layer-{layer}")
        assert not box.is_selected()
        sent = live(driver, "sent")
        box.click()
        header = settle(driver, sent + 1)
        overrides = other_overrides(header)
        assert overrides["overlay"][layer] == {"show": True}
        by_hand = with_overrides(with_overrides(CONFIG, other_overrides(header, "overlay")),
                                 {"overlay": {layer: {"show": True}}})
        assert np.array_equal(shown_pixels(driver), np.asarray(projrender.frame(by_hand, 0))), layer
        sent = live(driver, "sent")
        box.click()
        settle(driver, sent + 1)
    for select_id, _, _ in chosen:
        sent = live(driver, "sent")
        Select(driver.find_element(By.ID, select_id)).select_by_value("")
        settle(driver, sent + 1)
