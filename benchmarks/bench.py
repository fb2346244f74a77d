"""Speed against accuracy, every method measured in one run: ``python3 -m benchmarks.bench [--quick] [--out DIR]``.

Each category gives points (time, error), one per method or setting, charted
error against time with the Pareto front (no other point is both faster and
more accurate) and projrender's default marked:

tessellation      a sphere cut into N segments against the exact float64
                  ray-sphere intersection: silhouette error (px, found by
                  bisection along radial lines) against BVH build + trace;
                  the automatic N of the chord-error rule is one of the points
samples           1, 4, 16, 64 stratified samples per pixel against 256: RMS
                  error of the linear image against render time
hit precision     Embree float32 in world coordinates, rebased float32,
                  rebased float32 + float64 refinement, float64 numpy
                  (trimesh's ray_triangle): reprojection error of the hit to
                  its pixel centre (px) against seconds per million rays
antialiasing      the rasteriser's box-filter coverage, point sampling and
                  2x2 / 4x4 supersampling, against 16x16 supersampled exact
                  coverage: relative L1 coverage error against time
cost growth       trace time against ray count and against triangle count
                  (log-log, fitted slope), for both Embree backends; their
                  "error" is the accuracy that buys: the pixel footprint on
                  the sphere (scene units) for ray counts, the silhouette
                  error for triangle counts
tracer            the backends (Embree's one-ray API through embreex, its
                  16-ray packets, the float64 reference BVH) on the W scene
                  (an icosphere of 20,480 triangles over a ground quad):
                  seconds per million camera rays (built and traced, every
                  thread) against the largest relative t error before
                  refinement, measured against the float64 reference
png               the frame PNG's zlib level 0-9 on a rendered frame: file
                  size against encode + write time; the default is chosen
                  from this chart (output.images.PNG_COMPRESSION)
exr               a frame's AOV EXR (colour, coverage, depth) in float and
                  half colour with each lossless compression: file size
                  against write time; the default (output.exr) is chosen
                  from this chart
mp4               x264's presets on a short sweep: file size against encode
                  time (the decoded frames' RMS error in the labels, CPU
                  time in the data); the default (output.formats.mp4.PRESET) is chosen
                  from this chart
mp4 colour        the MP4's colour pipelines (output.formats.mp4.COLOURS) on
                  two 320x180 panels of the main job: the decoded frames'
                  RMS error against the frame PNGs (decoded as players do,
                  and as they guess an untagged stream) against encode
                  time, with the 4:2:0 limit (x264 lossless); per channel
                  RMS and bias, the stream's tags and a colour chart's
                  errors in the data; the default (output.formats.mp4.COLOUR)
                  is the pipeline whose stream says how to decode it

Times are the best of a few repeats (this kind of machine drifts); errors are
deterministic. ``--quick`` keeps every category small enough for CI.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict
from pathlib import Path


from benchmarks.accuracy import (cost_growth, growth_chart, hit_precision, line_antialiasing, samples_per_pixel, tessellation)
from benchmarks.choices import exr_formats, mp4_colours, mp4_presets, png_levels, throughput, tracers
from benchmarks.harness import chart, CHARTS, pareto

from projrender.version import __version__
def run(quick: bool, out: Path) -> dict:
    """Every category; writes bench.json, bench.csv and the charts into ``out``."""
    import tempfile

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        points = tessellation(quick) + samples_per_pixel(quick, Path(tmp)) + hit_precision(quick) \
            + line_antialiasing(quick) + tracers(quick) + png_levels(quick, Path(tmp)) \
            + exr_formats(quick, Path(tmp)) + mp4_presets(quick, Path(tmp)) + mp4_colours(quick, Path(tmp))
    growth, slopes = cost_growth(quick)
    categories = {}
    for p in points + growth:
        categories.setdefault(p.category, []).append(p)
    for pts in categories.values():
        pareto(pts)
    for cat, name in CHARTS.items():
        chart(categories[cat], out / name, cat)
    growth_chart(growth, out / "cost_growth.png")
    tp = throughput(quick)
    result = {
        "projrender": __version__, "quick": quick, "seconds": time.perf_counter() - t0,
        "categories": {cat: [asdict(p) for p in pts] for cat, pts in categories.items()},
        "slopes": slopes, "throughput": tp,
        "charts": sorted(list(CHARTS.values()) + ["cost_growth.png"]),
    }
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    with open(out / "bench.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["category", "label", "time_s", "time_unit", "error", "error_unit", "default", "pareto"])
        for p in points + growth:
            writer.writerow([p.category, p.label, f"{p.time_s:.6g}", p.time_unit, f"{p.error:.6g}", p.error_unit,
                             int(p.default), int(p.pareto)])
    return result


def main(argv=None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, every category (under a minute)")
    parser.add_argument("--out", type=Path, default=Path("outputs/bench"), help="where bench.json, bench.csv and the charts go")
    args = parser.parse_args(argv)
    result = run(args.quick, args.out)
    for category, points in result["categories"].items():
        print(category)
        for p in points:
            mark = " *default" if p["default"] else ""
            front = " (front)" if p["pareto"] else ""
            print(f"  {p['label']:42s} {p['time_s']:10.4g} {p['time_unit']:22s} "
                  f"{p['error']:10.4g} {p['error_unit']}{mark}{front}")
    for backend, k in result["slopes"].items():
        print(f"cost growth ({backend}): time ~ rays^{k['rays']:.2f}, ~ triangles^{k['triangles']:.2f}")
    tp = result["throughput"]
    print(f"tracer {tp['projrender_mrays_per_s']:.2f} Mrays/s ({tp['threads']} threads) against one raw "
          f"embreex call {tp['raw_embreex_one_call_mrays_per_s']:.2f} Mrays/s")
    print(f"{result['seconds']:.0f} s; results in {args.out}")


if __name__ == "__main__":
    main()
