"""The live page under a real drag (issue 25): drafts while a control moves,
the exact picture soon after it stops.

``projrender serve configs/transition.yaml`` (the main job's lesson: two
panels of 960x540, the W scene's sphere, the view volume, rays) as its own
process; Debian's Chromium through selenium opens the page and a scripted
session drags: the observer orbited (DRAGS drags of MOVES pointer moves,
one every MOVE_MS, the real input events chromedriver dispatches), and the
O slider. The page logs when each picture is drawn and when the pointer
went down and up (``window.projrenderLive.log``, performance.now()).

Per drag: drafts drawn per second while the pointer is down (from the
first draft to the release), and the time from the release to the exact
picture of the newest state. Then the authoring loop: the served copy of
the config saved with one colour changed, SAVES times, and the time from
the write to the page's exact picture of the new config. Goals on this
2-core machine: at least 8 drafts a second, the exact picture at most 400
ms after the release (medians over the session), a save shown within 1 s.
The CPU is recorded with the numbers.

    python3 -m benchmarks.bench_live [--drags N] [--out benchmarks/results/live.json]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.harness import cpu_record, process_env

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "transition.yaml"
GOAL_DRAFTS_PER_S, GOAL_SETTLE_MS = 8.0, 400.0
DRAGS, MOVES, MOVE_MS, STEP_PX = 8, 40, 16, 6
SAVES, GOAL_SAVE_MS = 5, 1000.0
SETTLE_S = 60


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    """The server of a copy of CONFIG in ``folder`` (the bench edits the copy)."""
    shutil.copy(CONFIG, folder / CONFIG.name)
    process = subprocess.Popen([sys.executable, "-m", "projrender", "serve", CONFIG.name, "--port", "0"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=folder,
                               env=process_env(PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1"))
    line = process.stdout.readline()
    found = re.search(r"at (http://\S+)", line)
    if not found:
        process.kill()
        raise SystemExit(f"the server printed no URL: {line!r} {process.stderr.read()[-2000:]}")
    return process, found.group(1)


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--force-device-scale-factor=1", "--window-size=2400,1000", "--disable-background-networking"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
                            options=options)


def settled(driver) -> None:
    end = time.monotonic() + SETTLE_S
    while time.monotonic() < end:
        if driver.execute_script("const l = window.projrenderLive; return !!(l && l.exact && l.exact.id === l.sent);"):
            return
        time.sleep(0.02)
    raise SystemExit("the page showed no exact picture")


def drag(driver, element, start: tuple[int, int], step: tuple[int, int]) -> None:
    from selenium.webdriver.common.action_chains import ActionChains

    chain = ActionChains(driver, duration=0).move_to_element_with_offset(element, *start).click_and_hold()
    for _ in range(MOVES):
        chain = chain.move_by_offset(*step).pause(MOVE_MS / 1000)
    chain.release().perform()


def measure(log: list[dict]) -> dict:
    """Drafts per second while down, and release -> the exact picture of the last state asked for (ms)."""
    down = next(e for e in log if e["what"] == "down")
    up = next(e for e in log if e["what"] == "up" and e["t"] >= down["t"])
    drafts = [e for e in log if e["what"] == "draft" and down["t"] <= e["t"] <= up["t"]]
    exact = next((e for e in log if e["what"] == "exact" and e["t"] >= up["t"] and e["id"] >= up["id"]), None)
    span = (up["t"] - drafts[0]["t"]) / 1000 if drafts else 0.0
    return {"drag_s": (up["t"] - down["t"]) / 1000, "drafts": len(drafts),
            "drafts_per_s": (len(drafts) - 1) / span if span > 0 else 0.0,
            "settle_ms": exact["t"] - up["t"] if exact else float("inf")}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drags", type=int, default=DRAGS)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "live.json")
    args = ap.parse_args(argv)
    from selenium.webdriver.common.by import By

    with tempfile.TemporaryDirectory() as tmp:
        process, url = start_server(Path(tmp))
        driver = browser()
        try:
            driver.get(url)
            settled(driver)
            canvas = driver.find_element(By.ID, "frame")
            panels = {p["name"]: p for p in driver.execute_script("return window.projrenderLive.exact.panels;")}
            observer = panels["observer"]
            centre = (observer["x"] + observer["w"] // 2 - canvas.size["width"] // 2,
                      observer["y"] + observer["h"] // 2 - canvas.size["height"] // 2)
            slider = driver.find_element(By.CSS_SELECTOR, "input[data-key='cameras.primary.O']")
            runs = []
            for i in range(args.drags):
                driver.execute_script("window.projrenderLive.log = [];")
                if i % 2 == 0:  # orbit the observer, back and forth
                    drag(driver, canvas, centre, (STEP_PX if i % 4 == 0 else -STEP_PX, 1))
                    kind = "orbit"
                else:  # the O slider, from one end towards the other
                    width = slider.size["width"]
                    drag(driver, slider, (-width // 2 + 2 if i % 4 == 1 else width // 2 - 2, 0),
                         (max(1, width // MOVES) if i % 4 == 1 else -max(1, width // MOVES), 0))
                    kind = "slider"
                settled(driver)
                runs.append({"kind": kind, **measure(driver.execute_script("return window.projrenderLive.log;"))})
                print(f"  {kind:6s} {runs[-1]['drafts']:3d} drafts, {runs[-1]['drafts_per_s']:5.1f}/s, "
                      f"exact {runs[-1]['settle_ms']:6.0f} ms after the release")
            saves = []
            text = (Path(tmp) / CONFIG.name).read_text()
            for i in range(SAVES):
                shown = driver.execute_script("return window.projrenderLive.exactPictures;")
                edited = text.replace("color: [0.9, 0.5, 0.3]", f"color: [0.9, 0.5, {0.3 + 0.1 * (i + 1):.1f}]")
                assert edited != text, "the bench's edit no longer matches the config"
                t0 = time.perf_counter()
                (Path(tmp) / CONFIG.name).write_text(edited)
                while driver.execute_script("return window.projrenderLive.exactPictures;") == shown:
                    if time.perf_counter() - t0 > SETTLE_S:
                        raise SystemExit("a save was not shown")
                    time.sleep(0.005)
                saves.append((time.perf_counter() - t0) * 1000)
                print(f"  save   shown {saves[-1]:6.0f} ms after the write")
                time.sleep(0.3)
        finally:
            driver.quit()
            process.send_signal(signal.SIGINT)
            process.wait(30)
    rates = [r["drafts_per_s"] for r in runs]
    settle = [r["settle_ms"] for r in runs]
    result = {"config": str(CONFIG.relative_to(ROOT)), "panel": [960, 540], "panels": 2, "cpu": cpu_record(),
              "drags": runs, "moves_per_drag": MOVES, "move_ms": MOVE_MS,
              "drafts_per_s_median": float(np.median(rates)), "settle_ms_median": float(np.median(settle)),
              "save_shown_ms": saves, "save_shown_ms_median": float(np.median(saves)),
              "goal_drafts_per_s": GOAL_DRAFTS_PER_S, "goal_settle_ms": GOAL_SETTLE_MS,
              "goal_save_shown_ms": GOAL_SAVE_MS}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    cpu = result["cpu"]
    print(f"CPU {cpu['model']} ({cpu['vector_bits']}-bit vectors, {cpu['cores']} cores); two 960x540 panels: "
          f"{result['drafts_per_s_median']:.1f} drafts/s median while dragging (goal >= {GOAL_DRAFTS_PER_S:g}), "
          f"exact {result['settle_ms_median']:.0f} ms after the release median (goal <= {GOAL_SETTLE_MS:g}); "
          f"a save shown {result['save_shown_ms_median']:.0f} ms after the write median (goal <= {GOAL_SAVE_MS:g})")
    return result


if __name__ == "__main__":
    main()
