"""The spine at 1920x1080: projrender's primary-only sweep against a minimal embreex loop.

Both run in this process, on the same machine, in the same run:

* projrender: ``render_sweep`` of the main job's scene at 1920x1080, primary
  panel only, no AOVs (rays, trace, shade, PNG write; writes overlap the next
  frame's tracing), time per frame and the split by stage;
* baseline: a minimal hand-written loop over the *same* rays (generated
  before the clock starts, so the baseline pays nothing for them): the same
  Embree scene, two threads over 64 K-ray chunks, numpy Lambert with a
  headlight, a plain 8-bit quantisation (no sRGB curve) and a PNG write with
  the same writer and compression level.

Both get warm-up frames first (the first frames of a process pay for
Embree's BVH commit and for first-touch page faults of the big arrays).

Goals: projrender's frame costs at most 0.5x the baseline's (issue 14; it
was 1.5x in issue 2), and a 1080p frame at most 120 ms (median of rounds).

The machine's speed drifts by 2-3x over seconds (a shared VM), so the two
run in interleaved rounds and the ratio is the median of the per-round ratios.

    python3 -m benchmarks.bench_spine [--frames N] [--rounds R] [--out benchmarks/results/spine.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks import minimal
from projrender.batch import sweep as batch_sweep
from projrender.output import images
from projrender.pipeline import jobs, records as frame_records, renderer
from projrender.schema.yamlfile import read_yaml

ROOT = Path(__file__).resolve().parents[1]
GOAL_RATIO = 0.5
GOAL_FRAME_S = 0.120


def job_at_1080p(frames: int, out: Path) -> jobs.Job:
    raw = read_yaml(ROOT / "configs" / "transition.yaml")
    raw = copy.deepcopy(raw)
    raw["image"] = {"width": 1920, "height": 1080, "samples": 1}
    raw["output"] = {"aovs": []}
    raw["panels"] = ["primary"]
    raw["workers"] = 1  # one process, its two tracing threads: the baseline's setting
    raw.pop("figure", None)
    raw["sweep"] = {"frames": frames, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}}
    return jobs.job_from_dict(raw, out, base_dir=ROOT / "configs")


class Baseline:
    """The minimal loop (``benchmarks.minimal``): its own Embree scene over the same rebased vertices."""

    def __init__(self, job: jobs.Job, out: Path):
        geometry, tracer = job.scene()
        self.scene = minimal.embree_scene([((o.vertices - tracer.origin).astype(np.float32), o.faces.astype(np.int32))
                                           for o in geometry.objects])
        self.colors = np.array([o.color for o in geometry.objects], np.float32)
        self.size = job.config.image.width, job.config.image.height
        self.pool = ThreadPoolExecutor(2)
        self.out = out

    def frame(self, k: int, o: np.ndarray, d: np.ndarray) -> None:
        png = minimal.shade(self.scene, self.pool, o, d, self.colors, self.size)
        images.write_png(self.out / f"base_{k:04d}.png", png)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=16, help="frames per round")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "spine.json")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        job = job_at_1080p(args.frames, tmp / "sweep")
        t_build = time.perf_counter()
        geometry, tracer = job.scene()
        build_s = time.perf_counter() - t_build
        rays = [frame_records.frame_cameras(cfg)["primary"].pixel_rays(tracer.origin) for cfg in job.frames]
        base = Baseline(job, tmp)
        for _ in range(2):  # warm-up both: BVH commit, first-touch page faults
            renderer.render_frame(job, 0)
            base.frame(0, *rays[0])
        ours, theirs, splits = [], [], []
        for _ in range(args.rounds):  # interleaved rounds: both see the same machine noise
            summary = batch_sweep.render_sweep(job, force=True)
            ours.append(summary.seconds / summary.frames)
            splits.append({k: v / summary.frames for k, v in summary.timings.items()})
            t0 = time.perf_counter()
            for k, (o, d) in enumerate(rays):
                base.frame(k, o, d)
            theirs.append((time.perf_counter() - t0) / len(rays))
        base.pool.shutdown()
    ratios = [a / b for a, b in zip(ours, theirs)]
    best = int(np.argmin(ours))
    result = {
        "resolution": [1920, 1080],
        "frames_per_round": args.frames,
        "rounds": args.rounds,
        "threads": tracer.threads,
        "cores": os.cpu_count(),
        "triangles": geometry.triangle_count,
        "scene_build_s": build_s,
        "projrender_s_per_frame": ours,
        "baseline_s_per_frame": theirs,
        "ratio_per_round": ratios,
        "ratio_median": float(np.median(ratios)),
        "goal_ratio": GOAL_RATIO,
        "projrender_s_per_frame_median": float(np.median(ours)),
        "goal_s_per_frame": GOAL_FRAME_S,
        "backend": type(tracer).__name__,
        "projrender_split_s_per_frame_best_round": splits[best],
        "note": "split times are summed over the tracing threads; the write runs beside the next frame",
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"projrender {min(ours) * 1e3:.0f} ms/frame best, {np.median(ours) * 1e3:.0f} median "
          f"(goal <= {GOAL_FRAME_S * 1e3:.0f}) "
          f"(best round: " + ", ".join(f"{k} {v * 1e3:.0f}" for k, v in splits[best].items()) + " ms)")
    print(f"baseline   {min(theirs) * 1e3:.0f} ms/frame best, {np.median(theirs) * 1e3:.0f} median")
    print(f"ratio      {np.median(ratios):.2f}x median of {args.rounds} interleaved rounds "
          f"(range {min(ratios):.2f}-{max(ratios):.2f}; goal <= {GOAL_RATIO}x)")


if __name__ == "__main__":
    main()
