"""The main job side by side: configs/transition.yaml as a user runs it, three ways, in one run.

* today: the project at an earlier commit (``--today``, default the commit
  before the packets backend), from a temporary git worktree;
* embree: this checkout with ``trace: {backend: embree}`` (the one-ray API);
* float_exr: this checkout with ``output.exr: float``, the EXR colour of
  today's files (the default became half: under a fifth of the bytes, half the
  write time; see the bench's exr chart);
* packets: this checkout as it is (the default backend).

Each is ``python -m projrender render configs/transition.yaml`` into a fresh
folder (120 two-panel frames with depth EXRs, MP4, GIF, figure), wall time
of the whole command, after a two-frame warm-up run of each (numba's caches,
the page cache). Rounds interleave the three (this machine drifts).

Goal (issue 14): packets at least 2x faster than today.

    python3 -m benchmarks.bench_main [--today REV] [--rounds R] [--out benchmarks/results/main_job.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
TODAY = "bf90313"  # main before issue 14
GOAL_SPEEDUP = 2.0


def run(tree: Path, config: Path, out: Path, frames: str | None = None) -> float:
    cmd = [sys.executable, "-m", "projrender", "render", str(config), "--out", str(out), "--quiet"]
    if frames:
        cmd += ["--frames", frames]
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=tree, env=env)
    return time.perf_counter() - t0


def variant(config: Path, path: Path, section: str, **settings) -> Path:
    """A copy of ``config`` at ``path`` with ``settings`` merged into ``section``."""
    raw = yaml.safe_load(config.read_text())
    raw[section] = {**raw.get(section, {}), **settings}
    path.write_text(yaml.safe_dump(raw))
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--today", default=TODAY, help="the commit to compare with")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "main_job.json")
    args = ap.parse_args()
    config = ROOT / "configs" / "transition.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        today = tmp / "today"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(today), args.today],
                       check=True)
        try:
            variants = {"today": (today, today / "configs" / "transition.yaml"),
                        "embree": (ROOT, variant(config, tmp / "transition_embree.yaml", "trace", backend="embree")),
                        "float_exr": (ROOT, variant(config, tmp / "transition_float.yaml", "output", exr="float")),
                        "packets": (ROOT, config)}
            for name, (tree, cfg) in variants.items():
                run(tree, cfg, tmp / f"warm_{name}", "0:2")
            seconds = {name: [] for name in variants}
            for r in range(args.rounds):
                for name, (tree, cfg) in variants.items():
                    seconds[name].append(run(tree, cfg, tmp / f"{name}_{r}"))
                    print(f"round {r}: {name} {seconds[name][-1]:.1f} s", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(today)], check=False)
    best = {k: min(v) for k, v in seconds.items()}
    result = {"config": "configs/transition.yaml", "today": args.today, "rounds": args.rounds, "cores": os.cpu_count(),
              "seconds": seconds, "speedup_over_today": best["today"] / best["packets"],
              "speedup_over_today_float_exr": best["today"] / best["float_exr"],
              "speedup_over_embree_backend": best["embree"] / best["packets"], "goal_speedup": GOAL_SPEEDUP}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"today {best['today']:.1f} s, embree backend {best['embree']:.1f} s, float EXRs {best['float_exr']:.1f} s, "
          f"packets {best['packets']:.1f} s: {result['speedup_over_today']:.2f}x over today "
          f"({result['speedup_over_today_float_exr']:.2f}x writing float EXRs as today), "
          f"{result['speedup_over_embree_backend']:.2f}x over the embree backend "
          f"(goal >= {GOAL_SPEEDUP:g}x over today)")


if __name__ == "__main__":
    main()
