"""End to end, as whole processes: ``projrender render`` of 16 primary-only 1080p frames against a minimal embreex loop.

* projrender: ``python -m projrender render CONFIG --out DIR -q`` of the
  main job's scene (configs/transition.yaml) at 1920x1080, primary panel
  only, 16 frames of the O sweep, no AOVs, no animations, no figure: the
  wall time of the whole process (interpreter start, imports, the config,
  the scene, numba's cached kernels, the label plan, the frames, the
  manifest), numba's cache warm (what every render after the first meets).
* baseline: ``python -m benchmarks.bench_process --baseline SCENE.npz DIR``,
  a minimal loop a user could write with embreex alone: the same vertices
  and per-frame camera (exported before the clock starts), numpy rays
  from the camera's affine unprojection, embreex's one-ray API on two
  threads over 64 K-ray chunks, Lambert with a headlight, 8-bit
  quantisation (``benchmarks.minimal``, as bench_spine's baseline) and a PNG
  per frame through OpenImageIO at projrender's zlib level and row filter:
  its whole process too (interpreter start and imports included).

Rounds interleave the two (this kind of machine drifts); the ratio is the
median of the per-round ratios. Goal (issue 24): projrender at most 0.5x.

    python3 -m benchmarks.bench_process [--rounds R] [--frames N] [--out benchmarks/results/process.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOAL_RATIO = 0.5
WIDTH, HEIGHT = 1920, 1080


def config(frames: int) -> dict:
    """The main job at 1080p, primary panel only, nothing but the frames."""
    from projrender.schema.yamlfile import read_yaml

    raw = copy.deepcopy(read_yaml(ROOT / "configs" / "transition.yaml"))
    raw["image"] = {"width": WIDTH, "height": HEIGHT, "samples": 1}
    raw["output"] = {"aovs": [], "animation": []}
    raw["panels"] = ["primary"]
    raw["workers"] = 1
    raw.pop("figure", None)
    raw["sweep"] = {"frames": frames, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}}
    for obj in raw["scene"]["objects"]:  # meshes by absolute path: the config is written elsewhere
        if "path" in obj:
            obj["path"] = str((ROOT / "configs" / obj["path"]).resolve())
    return raw


def export_scene(raw: dict, path: Path) -> None:
    """What the baseline needs, from projrender's own job: rebased float32
    vertices and faces per object, their linear colours, and per frame the
    primary camera's ray bases and the pixel centres' ndc (1-D)."""
    import numpy as np

    from projrender.pipeline import jobs, records

    job = jobs.job_from_dict(raw, path.parent / "unused", base_dir=ROOT / "configs")
    geometry, tracer = job.scene()
    arrays = {"colors": np.array([o.color for o in geometry.objects], np.float32)}
    for i, o in enumerate(geometry.objects):
        arrays[f"v{i}"] = (o.vertices - tracer.origin).astype(np.float32)
        arrays[f"f{i}"] = o.faces.astype(np.int32)
    cams = [records.frame_cameras(cfg)["primary"] for cfg in job.frames]
    arrays["bases"] = np.stack([c.ray_bases(tracer.origin, np.float32) for c in cams])
    x_n, y_n = cams[0].sample_ndc((0, HEIGHT), None, np.float32)  # a (1, W) row and an (H, 1) column
    arrays["x"], arrays["y"] = x_n.ravel(), y_n.ravel()
    np.savez(path, **arrays)


def baseline(scene: Path, out: Path, level: int, row_filter: int) -> None:
    """The minimal loop (``benchmarks.minimal``), run as its own process; PNGs
    at projrender's zlib ``level`` and ``row_filter``."""
    from concurrent.futures import ThreadPoolExecutor

    import numpy as np
    import OpenImageIO as oiio

    from benchmarks import minimal

    data = np.load(scene)
    count = sum(1 for key in data.files if key.startswith("v"))
    emb = minimal.embree_scene([(data[f"v{k}"], data[f"f{k}"]) for k in range(count)])
    pool = ThreadPoolExecutor(2)
    x = np.tile(data["x"], HEIGHT)[:, None]
    y = np.repeat(data["y"], WIDTH)[:, None]
    out.mkdir(parents=True, exist_ok=True)
    for f, b in enumerate(data["bases"]):
        o = (b[0] + x * b[1] + y * b[2]).astype(np.float32)
        d = (b[3] + x * b[4] + y * b[5]).astype(np.float32)
        png = minimal.shade(emb, pool, o, d, data["colors"], (WIDTH, HEIGHT))
        path = str(out / f"frame_{f:04d}.png")
        spec = oiio.ImageSpec(WIDTH, HEIGHT, 3, "uint8")
        spec.attribute("png:compressionLevel", level)
        spec.attribute("png:filter", row_filter)
        image = oiio.ImageOutput.create(path)
        image.open(path, spec)
        image.write_image(png)
        image.close()
    pool.shutdown()


def timed(argv: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.perf_counter() - t0


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "process.json")
    ap.add_argument("--baseline", nargs=4, metavar=("SCENE", "DIR", "LEVEL", "FILTER"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.baseline:
        scene, out, level, row_filter = args.baseline
        baseline(Path(scene), Path(out), int(level), int(row_filter))
        return {}
    import numpy as np
    import yaml

    from benchmarks.harness import cpu_record, process_env
    from projrender.output import images

    env = process_env(PYTHONPATH=str(ROOT))
    ours, theirs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        raw = config(args.frames)
        cfg = tmp / "process.yaml"
        cfg.write_text(yaml.safe_dump(raw))
        export_scene(raw, tmp / "scene.npz")
        render = [sys.executable, "-m", "projrender", "render", str(cfg), "-q", "--force", "--out"]
        minimal = [sys.executable, "-m", "benchmarks.bench_process", "--baseline", str(tmp / "scene.npz")]
        png = [str(images.PNG_COMPRESSION), str(images.PNG_FILTER_UP)]  # projrender's PNG settings
        timed(render + [str(tmp / "warm")], env)  # numba's cache, the page cache
        timed(minimal + [str(tmp / "warm_base")] + png, env)
        for r in range(args.rounds):
            ours.append(timed(render + [str(tmp / f"ours{r}")], env))
            theirs.append(timed(minimal + [str(tmp / f"base{r}")] + png, env))
        frames = sorted((tmp / "ours0").rglob("frame_*.png"))
        assert len(frames) == args.frames, f"projrender wrote {len(frames)} frames"
        assert len(list((tmp / "base0").glob("frame_*.png"))) == args.frames
    ratios = [a / b for a, b in zip(ours, theirs)]
    result = {"cpu": cpu_record(), "resolution": [WIDTH, HEIGHT], "frames": args.frames, "rounds": args.rounds,
              "projrender_s": ours, "baseline_s": theirs, "ratio_per_round": ratios,
              "ratio_median": float(np.median(ratios)), "goal_ratio": GOAL_RATIO,
              "note": "whole processes, interpreter start included; numba's kernel cache warm"}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    cpu = result["cpu"]
    print(f"CPU {cpu['model']} ({cpu['vector_bits']}-bit vectors, {cpu['cores']} cores), {args.frames} frames "
          f"{WIDTH}x{HEIGHT}, whole processes:")
    print(f"projrender {np.median(ours):.2f} s median ({min(ours):.2f}-{max(ours):.2f}); "
          f"minimal embreex loop {np.median(theirs):.2f} s ({min(theirs):.2f}-{max(theirs):.2f})")
    print(f"ratio {np.median(ratios):.2f}x median of {args.rounds} interleaved rounds "
          f"(range {min(ratios):.2f}-{max(ratios):.2f}; goal <= {GOAL_RATIO}x)")
    return result


if __name__ == "__main__":
    main()
