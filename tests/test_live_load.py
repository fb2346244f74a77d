"""``projrender serve`` under load: five Chromium pages, each with a state
of its own, driven for a minute against one server process on 127.0.0.1;
then a page that leaves while its picture renders."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import projrender
from live_helpers import CONFIG, make_driver, serving, settle, shown_pixels, with_overrides, write_config

pytestmark = [pytest.mark.slow, pytest.mark.browser]

PAGES = 5
DRIVE_S = 60.0
#: The most the server's resident memory may grow over the minute.
MAX_GROWTH_BYTES = 100 << 20
#: Between two checks of every page's picture against projrender.frame.
CHECK_EVERY_S = 15.0


def resident_bytes(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS")


def set_state(driver, page: int, t: float) -> None:
    """Page ``page``'s own state at time t: its O and its observer's eye on
    circles of their own (each page a different phase and speed)."""
    O = 0.5 + 0.5 * math.sin(0.7 * t + page)
    angle = 0.4 * t * (1 + 0.3 * page) + page
    eye = [8.0 * math.cos(angle), 2.0 + page, 8.0 * math.sin(angle)]
    driver.execute_script("const l = window.projrenderLive; l.state.u['cameras.primary.O'] = arguments[0];"
                          "l.state.set['cameras.observer.eye'] = arguments[1]; l.send(true);", O, eye)


def check(driver) -> None:
    header = settle(driver, 1)
    overrides = yaml.safe_load(header["overrides"])
    assert np.array_equal(shown_pixels(driver), np.asarray(projrender.frame(with_overrides(CONFIG, overrides), 0)))


def test_five_pages_for_a_minute(tmp_path):
    path = write_config(tmp_path)
    with serving(path) as server:
        drivers = [make_driver() for _ in range(PAGES)]
        try:
            for d in drivers:
                d.get(server.url)
            for d in drivers:
                settle(d, 1)
            before = resident_bytes(server.process.pid)
            start = time.monotonic()
            next_check, checks, moves = start + CHECK_EVERY_S, 0, 0
            while time.monotonic() - start < DRIVE_S:
                t = time.monotonic() - start
                for i, d in enumerate(drivers):
                    set_state(d, i, t)
                    moves += 1
                if time.monotonic() >= next_check:
                    for d in drivers:
                        check(d)
                    checks += 1
                    next_check = time.monotonic() + CHECK_EVERY_S
                time.sleep(0.05)
            for d in drivers:  # every page's own state, exactly
                check(d)
                assert d.execute_script("return window.projrenderLive.errors.length;") == 0
            states = [d.execute_script("return window.projrenderLive.exact.cameras.observer.eye;") for d in drivers]
            assert len({tuple(s) for s in states}) == PAGES  # each page has its own
            grown = resident_bytes(server.process.pid) - before
            print(f"{PAGES} pages, {moves} states sent in {DRIVE_S:g} s; the server grew by {grown / 2 ** 20:.1f} MB")
            assert grown <= MAX_GROWTH_BYTES, f"the server grew by {grown / 2 ** 20:.0f} MB"
            assert checks >= 3 and moves > 100 * PAGES
            # a page that leaves while its picture renders: the others are served as before
            set_state(drivers[0], 0, 1e3)
            drivers[0].quit()
            drivers = drivers[1:]
            t0 = time.monotonic()
            for i, d in enumerate(drivers, 1):
                set_state(d, i, 2e3)
                check(d)
            assert time.monotonic() - t0 < 30
        finally:
            for d in drivers:
                d.quit()
        assert server.process.poll() is None  # still serving
