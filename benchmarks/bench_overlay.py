"""The observer view's costs: the line rasteriser, and overlays against a plain frame.

1. 10,000 antialiased segments, 2 px wide and 60 px long, random positions and
   directions, depth-tested against a full 1920x1080 depth buffer. Goal:
   at most 50 ms (best of several runs; the depth buffer's bias map is built
   once per panel and reported separately).
2. The main job's two-panel frame (960x540 per panel) with 500 sampled rays
   and every overlay, against the same frame with every overlay switched
   off, both rendered and written; interleaved rounds, median ratio. Goal:
   at most 1.3x.
3. The lesson overlays (vanishing points and horizon, feature edges visible
   and hidden, the real camera) on configs/vanishing.yaml against the same
   frames without them; interleaved rounds, median ratio. Goal: at most 1.5x.
4. The sweep's label plan (8 frames at a quarter size) against the sweep's
   frames, on configs/transition.yaml (120 frames). Goal: at most 5 %.

    python3 -m benchmarks.bench_overlay [--rounds R] [--out benchmarks/results/overlay.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from projrender.drawing import raster, target as target_mod
from projrender.maths.camera import Camera
from projrender.pipeline import jobs, renderer, write as frame_write
from projrender.schema.yamlfile import read_yaml

ROOT = Path(__file__).resolve().parents[1]
SEGMENTS, SEGMENT_PX, WIDTH_PX = 10_000, 60.0, 2.0
GOAL_RASTER_S, GOAL_RATIO = 0.050, 1.3


def best_of(fn, runs: int) -> tuple[float, float]:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def bench_raster(runs: int) -> dict:
    cam = Camera.look_at([0, 0, 5], [0, 0, 0], width=1920, height=1080, fov_y=40, near=0.5, far=50)
    rng = np.random.default_rng(0)
    ppu = cam.pixels_per_unit(5.0) / cam.max_off_axis_secant  # pixels per unit on the z = 0 plane, centre
    centre = rng.uniform([-3.2, -1.8, -0.2], [3.2, 1.8, 0.2], (SEGMENTS, 3))
    angle = rng.uniform(0, 2 * np.pi, SEGMENTS)
    p0 = centre
    p1 = centre + np.column_stack([np.cos(angle), np.sin(angle), np.zeros(SEGMENTS)]) * SEGMENT_PX / ppu
    depth = np.full((1080, 1920), 5.0, np.float32)
    depth[:, :960] = 4.9  # half the segments pass behind a surface just in front
    image = np.zeros((1080, 1920, 3), np.float32)
    target = target_mod.Target(image, depth, cam.clip_from_eye, cam.eye_from_world)
    raster.draw_segments(target, p0[:10], p1[:10], (1, 0.8, 0.3, 1), width=WIDTH_PX)  # compile / load the kernel
    draw = best_of(lambda: raster.draw_segments(target, p0, p1, (1, 0.8, 0.3, 1), width=WIDTH_PX), runs)
    build = best_of(lambda: target_mod.Target(image, depth, cam.clip_from_eye, cam.eye_from_world), runs)
    return {"segments": SEGMENTS, "segment_px": SEGMENT_PX, "width_px": WIDTH_PX, "resolution": [1920, 1080],
            "draw_s_best": draw[0], "draw_s_median": draw[1], "target_bias_s_best": build[0],
            "goal_s": GOAL_RASTER_S}


def main_job(out: Path, overlays: bool) -> jobs.Job:
    raw = copy.deepcopy(read_yaml(ROOT / "configs" / "transition.yaml"))
    raw["output"] = {"aovs": []}
    raw["sweep"] = {"frames": 4, "vary": raw["sweep"]["vary"]}
    if overlays:
        raw["overlay"] = {"rays": {"grid": [25, 20]}}  # 500 rays
    else:
        raw["overlay"] = {k: False for k in ("view_volume", "image_plane", "rays", "virtual_eye", "labels")}
    return jobs.job_from_dict(raw, out, base_dir=ROOT / "configs")


def interleaved(pair: dict, rounds: int) -> tuple[dict, list]:
    """Seconds per frame of each job of ``pair`` ("with", "without"), their
    frames rendered and written in turn for ``rounds`` rounds after a
    warm-up, and the "with" job's overlay stage per frame."""
    for job in pair.values():
        frame_write.write_frame(job, renderer.render_frame(job, 0))  # warm-up
    times = {name: [] for name in pair}
    overlay_s = []
    for _ in range(rounds):
        for name, job in pair.items():
            t0 = time.perf_counter()
            timings = {}
            for k in range(len(job.frames)):
                frame_write.write_frame(job, renderer.render_frame(job, k, timings))
            times[name].append((time.perf_counter() - t0) / len(job.frames))
            if name == "with":
                overlay_s.append(timings["overlay"] / len(job.frames))
    return times, overlay_s


def bench_frame(rounds: int, out: Path) -> dict:
    times, overlay_s = interleaved({"with": main_job(out / "with", True), "without": main_job(out / "without", False)},
                                   rounds)
    ratios = [a / b for a, b in zip(times["with"], times["without"])]
    return {"panels": 2, "panel_resolution": [960, 540], "rays": 500,
            "with_overlays_s_per_frame": times["with"], "without_overlays_s_per_frame": times["without"],
            "overlay_stage_s_per_frame": overlay_s, "ratio_per_round": ratios,
            "ratio_median": float(np.median(ratios)), "goal_ratio": GOAL_RATIO}


GOAL_LESSON_RATIO, GOAL_PLAN_SHARE = 1.5, 0.05


def lesson_job(out: Path, lesson: bool) -> jobs.Job:
    raw = copy.deepcopy(read_yaml(ROOT / "configs" / "vanishing.yaml"))
    raw["output"] = {"aovs": []}
    raw["sweep"] = {"frames": 4, "vary": raw["sweep"]["vary"]}
    if not lesson:
        raw["overlay"].update(vanishing=False, edges=False, virtual_eye={"camera": False})
    return jobs.job_from_dict(raw, out, base_dir=ROOT / "configs")


def bench_lesson(rounds: int, out: Path) -> dict:
    times, _ = interleaved({"with": lesson_job(out / "with", True), "without": lesson_job(out / "without", False)},
                           rounds)
    ratios = [a / b for a, b in zip(times["with"], times["without"])]
    return {"config": "configs/vanishing.yaml", "panel_resolution": [640, 360], "with_s_per_frame": times["with"],
            "without_s_per_frame": times["without"], "ratio_per_round": ratios,
            "ratio_median": float(np.median(ratios)), "goal_ratio": GOAL_LESSON_RATIO}


def bench_plan(rounds: int, out: Path) -> dict:
    from projrender.pipeline.sweepplan import label_plan

    raw = copy.deepcopy(read_yaml(ROOT / "configs" / "transition.yaml"))
    plans, frames = [], []
    for r in range(rounds):
        job = jobs.job_from_dict(raw, out / f"plan{r}", base_dir=ROOT / "configs")
        renderer.render_config(job, job.frames[0], 0, plan=False)  # the scene built, the kernels loaded
        t0 = time.perf_counter()
        label_plan(job, lambda c, k: renderer.render_config(job, c, k, plan=False))
        plans.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for k in (1, 2, 3):
            renderer.render_frame(job, k)
        frames.append((time.perf_counter() - t0) / 3)
    shares = [p / (f * len(job.frames)) for p, f in zip(plans, frames)]
    return {"config": "configs/transition.yaml", "frames": len(job.frames), "plan_s": plans, "frame_s": frames,
            "share_per_round": shares, "share_median": float(np.median(shares)), "goal_share": GOAL_PLAN_SHARE}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "overlay.json")
    args = ap.parse_args()
    r = bench_raster(args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        f = bench_frame(args.rounds, Path(tmp))
        lesson = bench_lesson(args.rounds, Path(tmp))
        plan = bench_plan(args.rounds, Path(tmp))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"raster": r, "frame": f, "lesson": lesson, "plan": plan}, indent=2) + "\n")
    print(f"raster: {SEGMENTS} segments of {SEGMENT_PX:g} px x {WIDTH_PX:g} px at 1920x1080, depth-tested: "
          f"{r['draw_s_best'] * 1e3:.1f} ms best, {r['draw_s_median'] * 1e3:.1f} ms median "
          f"(goal <= {GOAL_RASTER_S * 1e3:.0f} ms); bias map {r['target_bias_s_best'] * 1e3:.1f} ms per panel")
    print(f"frame: two 960x540 panels, 500 rays: {np.median(f['with_overlays_s_per_frame']) * 1e3:.0f} ms with "
          f"overlays (overlay stage {np.median(f['overlay_stage_s_per_frame']) * 1e3:.0f} ms), "
          f"{np.median(f['without_overlays_s_per_frame']) * 1e3:.0f} ms without; ratio {f['ratio_median']:.2f}x "
          f"median of {args.rounds} rounds (goal <= {GOAL_RATIO}x)")
    print(f"lesson overlays (vanishing.yaml, two 640x360 panels): {np.median(lesson['with_s_per_frame']) * 1e3:.0f} ms "
          f"with, {np.median(lesson['without_s_per_frame']) * 1e3:.0f} ms without; ratio {lesson['ratio_median']:.2f}x "
          f"(goal <= {GOAL_LESSON_RATIO}x)")
    print(f"label plan (transition.yaml, {plan['frames']} frames): {np.median(plan['plan_s']) * 1e3:.0f} ms, "
          f"{plan['share_median'] * 100:.1f}% of the sweep's frames (goal <= {GOAL_PLAN_SHARE * 100:.0f}%)")


if __name__ == "__main__":
    main()
