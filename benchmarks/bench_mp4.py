"""The MP4's colour against the frame PNGs (issue 23): the bench's mp4 colour
category (``choices.mp4_colours``) at full size, with the CPU it ran on.

Issue 23's frames (configs/transition.yaml, two 320x180 panels, 24 frames)
through each colour pipeline of ``output.formats.mp4.COLOURS`` at the
default preset and CRF, decoded as players do (and an untagged stream as
players guess), against the 4:2:0 limit (the default pipeline with x264
lossless, and the float64 round trip alone); each point's RMS error, per
channel RMS and bias (8-bit levels), the stream's tags and the errors on a
colour chart of saturated patches.

    python3 -m benchmarks.bench_mp4 [--out benchmarks/results/mp4_colour.json] [--chart PNG]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from dataclasses import asdict
from pathlib import Path

from benchmarks.choices import mp4_colours
from benchmarks.harness import chart, cpu_record, pareto

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "mp4_colour.json")
    ap.add_argument("--chart", type=Path, default=None, help="also draw the chart (error against time) here")
    ap.add_argument("--quick", action="store_true", help="8 frames, one encode each")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        points = mp4_colours(args.quick, Path(tmp))
    pareto(points)
    if args.chart:
        chart(points, args.chart, "mp4 colour")
    import imageio_ffmpeg

    result = {"cpu": cpu_record(), "ffmpeg": Path(imageio_ffmpeg.get_ffmpeg_exe()).name,
              "imageio_ffmpeg": imageio_ffmpeg.__version__, "quick": args.quick,
              "points": [asdict(p) for p in points]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"{result['cpu']['model']} (AVX-512: {', '.join(result['cpu']['avx512']) or 'none'}), {result['ffmpeg']}")
    for p in points:
        e = p.extra
        rgb = ", ".join(f"{c} {v:.2f}" for c, v in zip("RGB", e["rms_rgb"]))
        bias = ", ".join(f"{v:+.2f}" for v in e["bias_rgb"])
        print(f"  {p.label:55s} {p.time_s:6.3f} s  {rgb}  bias {bias}  chart {e['chart_rms']:.2f}"
              f"{'  *default' if p.default else ''}")
    limit = points[0].extra["yuv420_roundtrip_float64"]
    print(f"  4:2:0 round trip alone (float64): RMS {limit['rms']:.2f}, chart {limit['chart_rms']:.2f}; "
          f"results in {args.out}")


if __name__ == "__main__":
    main()
