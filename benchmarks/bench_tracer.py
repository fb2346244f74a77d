"""Trace alone on the W scene at 1920x1080: packets, embreex's one-ray API and the native limit.

The W scene (benchmarks.harness.w_scene): an icosphere of 20,480 triangles over
a ground quad; one ray per pixel, every pixel's ray built and traced, two
threads, in the renderer's bands; each band's t and ids are copied into the
frame's arrays (allocated per frame, as render_view allocates its buffers)
and dropped. An earlier harness kept every band's outputs alive until a final
concatenation: 13,000 page faults a frame, a third of the time it measured.
Three tracers in interleaved rounds (this machine's speed drifts by
2-3x over seconds, so ratios are taken within a round):

* packets: projrender's default backend (rays built per lane in numba, Embree's
  rtcIntersect16 through the library embreex ships);
* embree: the one-ray backend (rays built by numpy, embreex's run);
* native: the same scene, rays, tiles and rtcIntersect16 calls from C
  (benchmarks/native/packets16.c, compiled here with gcc against the same
  library; skipped, and said so, where there is no C compiler).

Goal (issue 14): packets >= 45 Mrays/s.

    python3 -m benchmarks.bench_tracer [--rounds R] [--out benchmarks/results/tracer.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks import harness
from projrender.tracing import packets
from projrender.tracing.embree import EmbreeTracer
from projrender.tracing.packets import PacketTracer

ROOT = Path(__file__).resolve().parents[1]
GOAL_MRAYS = 45.0
WIDTH, HEIGHT, THREADS = 1920, 1080, 2
REPEATS = 5  # per round, best taken


def build_native(tmp: Path, tracer: PacketTracer, camera) -> list[str] | None:
    """Compile packets16.c and write its scene file; None without a compiler."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    lib = packets.library().path
    exe = tmp / "packets16"
    subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "benchmarks" / "native" / "packets16.c"),
                    str(lib), f"-Wl,-rpath,{lib.parent}", "-lpthread"], check=True)
    with open(tmp / "scene.bin", "wb") as fh:
        fh.write(np.int32(len(tracer.local_meshes)).tobytes())
        for rebased, faces in tracer.local_meshes:
            fh.write(np.array([len(rebased), len(faces)], np.int32).tobytes())
            fh.write(np.ascontiguousarray(rebased, np.float32).tobytes())
            fh.write(np.ascontiguousarray(faces, np.uint32).tobytes())
        fh.write(camera.ray_bases(tracer.origin, np.float32).tobytes())
        xs, ys = camera.sample_ndc(None, None, np.float32)
        fh.write(np.ascontiguousarray(xs.ravel()).tobytes() + np.ascontiguousarray(ys.ravel()).tobytes())
    return [str(exe), str(tmp / "scene.bin"), str(WIDTH), str(HEIGHT), str(THREADS), str(REPEATS)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "tracer.json")
    args = ap.parse_args()
    meshes, camera = harness.w_scene(), harness.w_camera(WIDTH, HEIGHT)
    tracers = {"packets": PacketTracer(meshes, threads=THREADS)}
    tracers["embree"] = EmbreeTracer(meshes, threads=THREADS, origin=tracers["packets"].origin)
    rays = WIDTH * HEIGHT
    hits = {}
    for name, tracer in tracers.items():  # warm-up: compile, commit
        hits[name] = int((harness.trace_camera(tracer, camera)[1] >= 0).sum())
    assert hits["packets"] == hits["embree"]
    mrays = {name: [] for name in (*tracers, "native")}
    with tempfile.TemporaryDirectory() as tmp:
        native = build_native(Path(tmp), tracers["packets"], camera)
        for _ in range(args.rounds):
            for name, tracer in tracers.items():
                seconds, _ = harness.best_time(lambda: harness.trace_camera(tracer, camera), REPEATS)
                mrays[name].append(rays / seconds / 1e6)
            if native is not None:
                seconds, native_hits = subprocess.run(native, check=True, capture_output=True,
                                                      text=True).stdout.split()
                assert int(native_hits) == hits["packets"], "the C loop traced other rays"
                mrays["native"].append(rays / float(seconds) / 1e6)
    if native is None:
        del mrays["native"]
    median = {k: float(np.median(v)) for k, v in mrays.items()}
    result = {
        "scene": "W: icosphere of 20,480 triangles over a ground quad", "resolution": [WIDTH, HEIGHT],
        "threads": THREADS, "cores": os.cpu_count(), "machine": f"{platform.machine()}, {platform.processor() or ''}"
        .strip(", "), "embree": packets.library().version, "native_ray16": packets.library().native_ray16,
        "rounds": args.rounds, "mrays_per_s": mrays, "mrays_per_s_median": median,
        "hit_fraction": hits["packets"] / rays, "goal_mrays_per_s": GOAL_MRAYS,
        "packets_over_embree": [a / b for a, b in zip(mrays["packets"], mrays["embree"])],
    }
    if "native" in mrays:
        result["packets_over_native"] = [a / b for a, b in zip(mrays["packets"], mrays["native"])]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    for k, v in mrays.items():
        print(f"{k:8s} {median[k]:6.1f} Mrays/s median, {max(v):6.1f} best ({args.rounds} rounds, {THREADS} threads)")
    print(f"packets / embree {np.median(result['packets_over_embree']):.2f}x median"
          + (f"; packets / native {np.median(result['packets_over_native']):.2f} median" if "native" in mrays else
             "; no C compiler: the native limit was not measured")
          + f"; goal >= {GOAL_MRAYS:g} Mrays/s")


if __name__ == "__main__":
    main()
