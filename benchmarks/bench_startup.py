"""A first render, cold and warm: where the time before the first frame goes (issue 24).

A small two-panel config (primary and an observer, 320x180, 2 frames) is
rendered by ``projrender.render`` in a fresh process, first with an empty
numba cache (``NUMBA_CACHE_DIR``: what a fresh install or a newcomer's Quick
start meets), then again with that cache filled. Each run reports its
import time, the time until the first ray is traced, the whole process, and
(cold) each kernel's compilation, from numba's event API (``numba:compile``,
top-level events only: a kernel's inlined helpers count in its own time).
A cold render starts a process that compiles the drawing kernels beside it
(``projrender.drawing.warm``); the bench also runs it cold without that
process (``PROJRENDER_WARM_KERNELS=0``: every kernel compiles in the render,
which is where the per-kernel times are taken). Rounds interleave the three
runs (this kind of machine drifts); the chart is each kernel's cold compile
time and the three totals.

Goals: cold at most 2.5x warm; at most 0.6 s before the first ray (warm).

    python3 -m benchmarks.bench_startup [--rounds R] [--out benchmarks/results/startup.json] [--chart PNG]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.harness import cpu_record, process_env

ROOT = Path(__file__).resolve().parents[1]
GOAL_COLD_OVER_WARM, GOAL_FIRST_RAY_S = 2.5, 0.6
CONFIG = {"image": {"width": 320, "height": 180, "samples": 1}, "panels": ["primary", "observer"],
          "sweep": {"frames": 2, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}},
          "scene": {"objects": [{"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [0.8, 0.3, 0.2]},
                                {"shape": "box", "size": [6, 0.2, 4], "center": [0, -1.2, 0],
                                 "color": [0.6, 0.6, 0.6]}]},
          "cameras": {"primary": {"eye": [0, 0.5, 5], "target": [0, 0, 0]},
                      "observer": {"eye": [7, 3, 6], "target": [0, 0, 0], "far": 200}}}

#: The measured process: prints one JSON line.
PROBE = r"""
import json, sys, time
start = time.perf_counter()
from numba.core import event
record = event.RecordingListener()
event.register("numba:compile", record)
import projrender
from projrender.tracing import packets
imported = time.perf_counter()
first = []
trace = packets.PacketTracer.trace_pixels
def timed(self, *a, **k):
    if not first:
        first.append(time.perf_counter())
    return trace(self, *a, **k)
packets.PacketTracer.trace_pixels = timed
projrender.render(json.loads(sys.argv[1]), sys.argv[2])
done = time.perf_counter()
open_at, kernels, depth = {}, {}, 0
for at, e in record.buffer:
    fn = getattr(e.data.get("dispatcher"), "py_func", None)
    name = f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__qualname__}" if fn else "?"
    if e.is_start:
        open_at.setdefault(name, []).append((at, depth)); depth += 1
    else:
        depth -= 1
        began, level = open_at[name].pop()
        if level == 0:
            kernels[name] = kernels.get(name, 0.0) + at - began
print(json.dumps({"import_s": imported - start, "first_ray_s": (first[0] if first else done) - start,
                  "total_s": done - start, "kernels": kernels}))
"""


def run(cache: Path, out: Path, helper: bool = True) -> dict:
    env = process_env(NUMBA_CACHE_DIR=str(cache), PROJRENDER_WARM_KERNELS="1" if helper else "0")
    done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(CONFIG), str(out)], env=env, check=True,
                          capture_output=True, text=True, cwd=ROOT)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "startup.json")
    ap.add_argument("--chart", type=Path, default=None)
    args = ap.parse_args(argv)
    cold, alone, warm = [], [], []
    for r in range(args.rounds):
        with tempfile.TemporaryDirectory() as tmp:
            alone.append(run(Path(tmp) / "numba_alone", Path(tmp) / "alone", helper=False))
            cache = Path(tmp) / "numba"
            cold.append(run(cache, Path(tmp) / "cold"))
            warm.append(run(cache, Path(tmp) / "warm"))
    kernels = {k: float(np.median([c["kernels"].get(k, 0.0) for c in alone])) for k in alone[0]["kernels"]}
    median = {f"{phase}_{key}": float(np.median([x[key] for x in runs])) for phase, runs in (("cold", cold),
              ("cold_alone", alone), ("warm", warm)) for key in ("import_s", "first_ray_s", "total_s")}
    result = {"config": CONFIG, "cpu": cpu_record(), "rounds": args.rounds, "cold": cold, "cold_alone": alone,
              "warm": warm, "median": median, "cold_compile_s_per_kernel": kernels,
              "cold_compile_s": float(sum(kernels.values())),
              "cold_alone_over_warm": median["cold_alone_total_s"] / median["warm_total_s"],
              "cold_over_warm": median["cold_total_s"] / median["warm_total_s"],
              "goal_cold_over_warm": GOAL_COLD_OVER_WARM, "goal_first_ray_s": GOAL_FIRST_RAY_S}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    if args.chart is not None:
        chart(result, args.chart)
    cpu = result["cpu"]
    print(f"CPU {cpu['model']} ({cpu['vector_bits']}-bit vectors), {args.rounds} rounds, medians:")
    print(f"cold {median['cold_total_s']:.2f} s (the drawing kernels compiled beside it); without that, "
          f"{median['cold_alone_total_s']:.2f} s (import {median['cold_alone_import_s']:.2f}, first ray at "
          f"{median['cold_alone_first_ray_s']:.2f}, compiling {result['cold_compile_s']:.2f} in {len(kernels)} "
          f"kernels); "
          f"warm {median['warm_total_s']:.2f} s (import {median['warm_import_s']:.2f}, first ray at "
          f"{median['warm_first_ray_s']:.2f})")
    print(f"cold / warm {result['cold_over_warm']:.1f}x (goal <= {GOAL_COLD_OVER_WARM}; without the process "
          f"{result['cold_alone_over_warm']:.1f}x); warm first ray at "
          f"{median['warm_first_ray_s']:.2f} s (goal <= {GOAL_FIRST_RAY_S})")
    for name, seconds in sorted(kernels.items(), key=lambda kv: -kv[1]):
        print(f"  {seconds:6.2f} s  {name}")
    return result


def chart(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kernels = sorted(result["cold_compile_s_per_kernel"].items(), key=lambda kv: kv[1])
    m = result["median"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4.2), dpi=110, gridspec_kw={"width_ratios": [3, 1.3]})
    left.barh([k for k, _ in kernels], [v for _, v in kernels], color="#4c72b0")
    left.set_xlabel("cold compile time, all in one process (s, median); warm: loaded from the cache")
    left.tick_params(axis="y", labelsize=7)
    phases = ["cold_alone", "cold", "warm"]
    imports = [m[f"{p}_import_s"] for p in phases]
    rays = [m[f"{p}_first_ray_s"] - m[f"{p}_import_s"] for p in phases]
    rest = [m[f"{p}_total_s"] - m[f"{p}_first_ray_s"] for p in phases]
    names = ["cold, alone", "cold", "warm"]
    right.bar(names, imports, color="#8172b3", label="imports")
    right.bar(names, rays, bottom=imports, color="#dd8452", label="until the first ray")
    right.bar(names, rest, bottom=np.add(imports, rays), color="#55a868", label="the rest")
    right.tick_params(axis="x", labelsize=7)
    right.set_ylabel("seconds (median)")
    right.legend(fontsize=7)
    fig.suptitle(f"a first render, 2 frames 320x180 ({result['cpu']['model']})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()
