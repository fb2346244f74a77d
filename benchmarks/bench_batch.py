"""Batch scaling: the main job's throughput with 1 and 2 worker processes, and memory per worker.

* Throughput: frames per second of the main job (two 960x540 panels, 500-ray
  overlays as configured) rendered and written by a pool of 1 worker and a
  pool of 2 workers, one tracing thread each, after every worker has built
  its scene; interleaved rounds, so both see the same machine. Scaling =
  fps(2) / fps(1), goal >= 1.7. For reference, one worker with two tracing
  threads (what a plain ``projrender render`` does on this machine).
* Memory: peak resident memory of each of 2 workers rendering the main job at
  1920x1080 per panel. Goal: under 1 GiB.

    python3 -m benchmarks.bench_batch [--frames N] [--rounds R] [--out benchmarks/results/batch.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from projrender.batch import processes
from projrender.pipeline import jobs
from projrender.schema.yamlfile import read_yaml

ROOT = Path(__file__).resolve().parents[1]
GOAL_SCALING, GOAL_RSS = 1.7, 1 << 30


def job(out: Path, width: int = 960, height: int = 540) -> jobs.Job:
    raw = copy.deepcopy(read_yaml(ROOT / "configs" / "transition.yaml"))
    raw["image"] = dict(raw["image"], width=width, height=height)
    raw["output"] = dict(raw["output"], animation=[])
    raw.pop("figure", None)
    return jobs.job_from_dict(raw, out, base_dir=ROOT / "configs")


def run(pool, spec, frames) -> tuple[float, int]:
    t0 = time.perf_counter()
    results = [f.result() for f in [pool.submit(processes.render_task, spec, k) for k in frames]]
    return len(frames) / (time.perf_counter() - t0), max(rss for _, rss in results)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=8, help="frames per round and pool")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "batch.json")
    args = ap.parse_args()
    ctx = multiprocessing.get_context("spawn")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        main_job = job(tmp / "main")
        frames = list(np.linspace(0, len(main_job.frames) - 1, args.frames).astype(int))
        configs = {"1 worker x 1 thread": (1, 1), "2 workers x 1 thread": (2, 1), "1 worker x 2 threads": (1, 2)}
        pools = {name: ProcessPoolExecutor(w, mp_context=ctx) for name, (w, _) in configs.items()}
        specs = {name: processes.JobSpec.of(main_job, t) for name, (_, t) in configs.items()}
        for name, pool in pools.items():  # every worker builds its scene before the clock runs
            run(pool, specs[name], frames[:2 * configs[name][0]])
        fps = {name: [] for name in pools}
        for _ in range(args.rounds):
            for name, pool in pools.items():
                fps[name].append(run(pool, specs[name], frames)[0])
        for pool in pools.values():
            pool.shutdown()
        big = job(tmp / "big", 1920, 1080)
        with ProcessPoolExecutor(2, mp_context=ctx) as pool:
            futures = [pool.submit(processes.render_task, processes.JobSpec.of(big, 1), k) for k in frames[:4]]
            rss = [f.result()[1] for f in futures]
    scaling = [a / b for a, b in zip(fps["2 workers x 1 thread"], fps["1 worker x 1 thread"])]
    result = {
        "frames_per_round": args.frames, "rounds": args.rounds, "panel_resolution": [960, 540],
        "fps": fps, "scaling_per_round": scaling, "scaling_median": float(np.median(scaling)),
        "goal_scaling": GOAL_SCALING,
        "peak_rss_per_worker_bytes_at_1080p": max(rss), "goal_rss_bytes": GOAL_RSS,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    for name, values in fps.items():
        print(f"{name:22s} {np.median(values):.2f} frames/s (median of {args.rounds} rounds)")
    print(f"scaling 2 workers / 1 worker: {np.median(scaling):.2f}x (goal >= {GOAL_SCALING}x)")
    print(f"peak memory per worker at 1920x1080 panels: {max(rss) / 2**20:.0f} MiB (goal < 1024 MiB)")


if __name__ == "__main__":
    main()
