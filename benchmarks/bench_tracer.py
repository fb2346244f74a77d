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
  rtcIntersect4/8/16 at the widest width the CPU traces natively, through the
  library embreex ships);
* embree: the one-ray backend (rays built by numpy, embreex's run);
* native W: the same scene, rays and tiles, rtcIntersectW from C at each
  packet width W (benchmarks/native/packets.c, compiled here with gcc against
  the same library; skipped, and said so, where there is no C compiler),
  intersecting and counting hits only: the library's limit;
* native W work: the same C loop doing the work packets does with each ray
  as well (directions kept, edge ties traced again one ray at a time, t, ids
  and Ng written per band, the band's t and ids copied into frame arrays):
  the limit of the backend's job, so packets over it is what Python and
  numba cost.

Goals: packets >= 45 Mrays/s (issue 14, on an AVX-512 Xeon); packets at
least 0.9 of the fastest native width doing the same work (issue 24). Both
ratios are recorded. The CPU (model, AVX-512 / AVX2, vector width) is
recorded with the numbers.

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
GOAL_OF_NATIVE = 0.9
WIDTH, HEIGHT, THREADS = 1920, 1080, 2
REPEATS = 5  # per round, best taken


def build_native(tmp: Path, tracer: PacketTracer, camera) -> list[str] | None:
    """Compile packets.c and write its scene file; the command without its
    packet width and loop (append 4, 8 or 16, then 0 to intersect only or 1
    for the backend's work, then optionally a file for the frame's hits), or
    None without a compiler."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    lib = packets.library().path
    exe = tmp / "packets"
    subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "benchmarks" / "native" / "packets.c"),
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
    return [str(exe), str(tmp / "scene.bin"), str(camera.width), str(camera.height), str(THREADS), str(REPEATS)]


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
    loops = [(f"native {w}{' work' if work else ''}", w, work) for work in (0, 1) for w in packets.WIDTHS]
    widths = [name for name, _, _ in loops]
    mrays = {name: [] for name in (*tracers, *widths)}
    with tempfile.TemporaryDirectory() as tmp:
        native = build_native(Path(tmp), tracers["packets"], camera)
        for _ in range(args.rounds):
            for name, tracer in tracers.items():
                seconds, _ = harness.best_time(lambda: harness.trace_camera(tracer, camera), REPEATS)
                mrays[name].append(rays / seconds / 1e6)
            for name, w, work in loops if native is not None else ():
                seconds, native_hits = subprocess.run(native + [str(w), str(work)], check=True,
                                                      capture_output=True, text=True).stdout.split()
                assert int(native_hits) == hits["packets"], "the C loop traced other rays"
                mrays[name].append(rays / float(seconds) / 1e6)
    if native is None:
        for name in widths:
            del mrays[name]
    else:  # per round, the fastest native width, of each loop
        for key, work in (("native", 0), ("native work", 1)):
            mrays[key] = [max(mrays[name][r] for name, _, w in loops if w == work) for r in range(args.rounds)]
    median = {k: float(np.median(v)) for k, v in mrays.items()}
    result = {
        "scene": "W: icosphere of 20,480 triangles over a ground quad", "resolution": [WIDTH, HEIGHT],
        "threads": THREADS, "cores": os.cpu_count(), "machine": f"{platform.machine()}, {platform.processor() or ''}"
        .strip(", "), "cpu": harness.cpu_record(), "embree": packets.library().version,
        "native_widths": packets.library().native_widths, "packet_width": tracers["packets"].width,
        "rounds": args.rounds, "mrays_per_s": mrays, "mrays_per_s_median": median,
        "hit_fraction": hits["packets"] / rays, "goal_mrays_per_s": GOAL_MRAYS,
        "packets_over_embree": [a / b for a, b in zip(mrays["packets"], mrays["embree"])],
    }
    if "native" in mrays:
        result["packets_over_native"] = [a / b for a, b in zip(mrays["packets"], mrays["native"])]
        result["packets_over_native_work"] = [a / b for a, b in zip(mrays["packets"], mrays["native work"])]
        result["goal_of_native_work"] = GOAL_OF_NATIVE
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    for k, v in mrays.items():
        print(f"{k:14s} {median[k]:6.1f} Mrays/s median, {max(v):6.1f} best ({args.rounds} rounds, {THREADS} threads)")
    cpu = result["cpu"]
    print(f"CPU {cpu['model']} ({cpu['vector_bits']}-bit vectors, AVX2 {cpu['avx2']}, AVX-512 "
          f"{'yes' if cpu['avx512'] else 'no'}); native packet widths {result['native_widths']}, "
          f"packets traces {result['packet_width']} wide")
    print(f"packets / embree {np.median(result['packets_over_embree']):.2f}x median"
          + (f"; packets / fastest native doing the same work {np.median(result['packets_over_native_work']):.2f}"
             f" median (goal >= {GOAL_OF_NATIVE}); / fastest native intersecting only "
             f"{np.median(result['packets_over_native']):.2f}" if "native" in mrays else
             "; no C compiler: the native limit was not measured")
          + f"; goal >= {GOAL_MRAYS:g} Mrays/s")


if __name__ == "__main__":
    main()
