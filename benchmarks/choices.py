"""The choices of backend and file format, each measured so its default is
read off a chart: the tracer backends, the PNG zlib level, the EXR formats,
x264's presets and the MP4's colour pipeline, and the tracer's throughput
(see ``bench.py``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from benchmarks.harness import bench_job, best_time, Point, sphere_camera, trace_camera, w_camera, w_scene

from projrender.geometry import scene
from projrender.output import images
from projrender.output.formats import mp4 as mp4_format
from projrender.output.ffmpeg import even as ffmpeg_even
from projrender.pipeline import jobs, renderer, write as frame_write
from projrender.tracing import make_tracer
def tracers(quick: bool) -> list[Point]:
    """The backends on the W scene (see the module docstring): s per Mray against max relative t error."""
    w, h = (640, 360) if quick else (1920, 1080)
    cam = w_camera(w, h)
    meshes = w_scene()
    truth_rows = (h // 2 - h // 16, h // 2 + h // 16)  # the reference is slow: a strip across the sphere
    built = {b: make_tracer(b, meshes) for b in ("reference", "packets", "embree")}  # the truth first
    origin = built["packets"].origin
    assert all(np.array_equal(t.origin, origin) for t in built.values())
    points, truth = [], None
    strip = slice(truth_rows[0] * w, truth_rows[1] * w)
    for backend, tracer in built.items():
        rows = truth_rows if backend == "reference" else None
        trace_camera(tracer, cam, (0, 1))  # compile and commit outside the clock
        seconds, traced = best_time(lambda: trace_camera(tracer, cam, rows), 1 if backend == "reference" else 5)
        n = (rows[1] - rows[0]) * w if rows else w * h
        t, geom, prim = traced if rows else (a[strip] for a in traced)
        if truth is None:
            truth = t, geom, prim
        same = (geom == truth[1]) & (prim == truth[2]) & (geom >= 0)
        error = float(np.max(np.abs(t[same] - truth[0][same]) / truth[0][same])) if same.any() else 0.0
        points.append(Point("tracer", backend, seconds / n * 1e6, error, "s per million rays",
                            "max relative t error (before refinement)", default=backend == "packets",
                            extra={"mrays_per_s": n / seconds / 1e6, "threads": tracer.threads, "rays": n,
                                   "triangles": sum(len(f) for _, f in meshes),
                                   "other_triangle": float(((geom != truth[1]) | (prim != truth[2])).mean())}))
        tracer.close()
    return points


# ------------------------------------------------------------------ png


#: zlib levels the png category measures (PNG allows 0-9).
PNG_LEVELS = tuple(range(10))


def png_levels(quick: bool, out: Path) -> list[Point]:
    """Encode + atomic write of a rendered frame at every zlib level: the
    file size (KiB) against the time, best of a few."""
    w, h = (640, 360) if quick else (1920, 1080)
    job = bench_job(w, h, out)
    pixels = images.encode_srgb(renderer.render_frame(job, 0).image)
    path = Path(out) / "level.png"
    points = []
    for level in PNG_LEVELS:
        t, _ = best_time(lambda: images.write_png(path, pixels, level=level), 3 if quick else 5)
        points.append(Point("png", f"level {level}", t, path.stat().st_size / 1024, "s per frame (encode + write)",
                            "KiB per frame", default=level == images.PNG_COMPRESSION, extra={"resolution": [w, h]}))
    return points


# ------------------------------------------------------------------ exr


def exr_formats(quick: bool, out: Path) -> list[Point]:
    """The AOV EXR of a rendered frame (colour, coverage, depth) in float and
    half colour, with each lossless compression: the file size (KiB)
    against the time of the atomic write, best of a few."""
    from projrender.schema.output import OutputConfig

    w, h = (640, 360) if quick else (960, 540)
    job = bench_job(w, h, out, output={"aovs": ["depth"]})
    view = renderer.render_frame(job, 0).views["primary"]
    path = Path(out) / "aov.exr"
    default = OutputConfig().exr
    points = []
    for fmt in ("float", "half"):
        channels, half = frame_write.aov_channels(view, fmt == "half")
        for compression in images.EXR_COMPRESSIONS:
            t, _ = best_time(lambda: images.write_exr(path, channels, half=half, compression=compression),
                             3 if quick else 5)
            points.append(Point("exr", f"{fmt} {compression}", t, path.stat().st_size / 1024,
                                "s per file (write)", "KiB per file",
                                default=fmt == default and compression == "zip",
                                extra={"resolution": [w, h], "channels": list(channels)}))
    return points


# ------------------------------------------------------------------ mp4


def mp4_presets(quick: bool, out: Path) -> list[Point]:
    """x264's presets (at CRF output.formats.mp4.CRF) on the frames of a short sweep (O
    from 0 to 1): the file size (KiB) against the encode's wall time, best of
    a few; the RMS error of the decoded frames against the frames (8-bit
    levels, in the label) and the encoder's CPU time in ``extra``."""
    import resource

    import imageio_ffmpeg

    w, h, n = (320, 180, 12) if quick else (960, 540, 48)
    job = bench_job(w, h, out, sweep={"frames": n, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0}}})
    frames = [images.encode_srgb8(renderer.render_frame(job, k).image)[..., :3] for k in range(n)]
    path = Path(out) / "sweep.mp4"
    points = []
    for preset in mp4_format.PRESETS:
        def encode():
            used = resource.getrusage(resource.RUSAGE_CHILDREN)
            mp4_format.encode(path, frames, 24, preset)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return after.ru_utime + after.ru_stime - used.ru_utime - used.ru_stime
        t, cpu = best_time(encode, 1 if quick else 2)
        reader = imageio_ffmpeg.read_frames(str(path))
        size = next(reader)["size"]
        squares, count = 0, 0  # frame by frame, in integers: the whole sweep in float64 would be gigabytes
        fh, fw = frames[0].shape[:2]  # the panels and, under them, the label strip
        for frame, data in zip(frames, reader):
            decoded = np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[:fh, :fw]
            squares += int(((decoded.astype(np.int32) - frame) ** 2).sum())
            count += 1
        if count != n:
            raise RuntimeError(f"the {preset} MP4 decodes to {count} frames, not {n}")
        rms = math.sqrt(squares / (n * fh * fw * 3))
        points.append(Point("mp4", f"{preset} (RMS {rms:.2f})", t, path.stat().st_size / 1024,
                            "s per animation (encode)", "KiB per animation", default=preset == mp4_format.PRESET,
                            extra={"preset": preset, "rms_8bit": rms, "cpu_s": cpu, "frames": n,
                                   "resolution": [w, h], "crf": mp4_format.CRF}))
    return points


# ------------------------------------------------------------------ mp4 colour


#: The frames of issue 23's measurement: configs/transition.yaml with two
#: panels of 320x180 (and its label strip), the first COLOUR_FRAMES of a
#: sweep of that many frames (quick: COLOUR_FRAMES_QUICK).
COLOUR_PANEL = (320, 180)
COLOUR_FRAMES, COLOUR_FRAMES_QUICK = 24, 8
#: BT.709's luma coefficients (Kr, Kb).
BT709_K = (0.2126, 0.0722)
#: 8-bit Y'CbCr in TV (limited) range: black and the span of Y', the centre
#: and span of Cb and Cr.
TV_Y0, TV_Y_SPAN, TV_C0, TV_C_SPAN = 16, 219, 128, 224
#: swscale's flags for decoding as a player does (the stream's matrix and
#: range in exact arithmetic, chroma interpolated to every pixel): ffmpeg's
#: default converter rounds down, about -1.3 levels in R and G on these frames.
PLAYER_FLAGS = "bicubic+accurate_rnd+full_chroma_int"


def transition_frames(n: int, out: Path) -> np.ndarray:
    """The first ``n`` frame PNGs of configs/transition.yaml with two panels of
    COLOUR_PANEL (a sweep of n frames), as rendered and written: (n, H, W, 3) uint8."""
    from projrender.batch import sweep as batch_sweep
    from projrender.schema.yamlfile import read_yaml

    root = Path(__file__).resolve().parents[1]
    raw = read_yaml(root / "configs" / "transition.yaml")
    raw["image"].update(width=COLOUR_PANEL[0], height=COLOUR_PANEL[1])
    raw["sweep"]["frames"] = n
    raw["output"] = {"aovs": [], "animation": []}
    raw.pop("figure", None)
    raw["workers"] = 1
    job = jobs.job_from_dict(raw, Path(out) / "transition", base_dir=root)
    batch_sweep.render_sweep(job)
    return np.stack([images.read_image(job.out_dir / f"frames/frame_{k:04d}.png")[0][..., :3] for k in range(n)])


def stream_colour(path: Path) -> dict:
    """The colour tags of an MP4's video stream as ffmpeg reads them (its
    ``-i`` report: ``yuv420p(tv, bt709, progressive)`` when primaries,
    transfer and matrix agree, ``(tv, bt709/bt709/bt709)`` otherwise):
    {"range", "matrix", "primaries", "transfer"}, None where untagged."""
    import re
    import subprocess

    import imageio_ffmpeg

    text = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
                          capture_output=True, text=True).stderr
    line = next(l for l in text.splitlines() if "Video:" in l)
    fields = [f.strip() for f in re.search(r"yuv\w*\(([^)]*)\)", line).group(1).split(",")]
    out = {"range": None, "matrix": None, "primaries": None, "transfer": None}
    for f in fields:
        if f in ("tv", "pc"):
            out["range"] = f
        elif f not in ("progressive", "top first", "bottom first") and not f.startswith(("left", "center", "top")):
            parts = f.split("/")  # matrix/primaries/transfer, or one name for all three
            parts = parts * 3 if len(parts) == 1 else parts
            out.update({k: (v if v != "unknown" else None) for k, v in zip(("matrix", "primaries", "transfer"), parts)})
    return out


def decode_as_player(path: Path, size: tuple[int, int], matrix: str | None = None,
                     flags: str | None = PLAYER_FLAGS) -> np.ndarray:
    """Every frame of an MP4 as rgb24, (N, H, W, 3) uint8 of ``size`` (w, h)
    (the encoded size, cropped by the caller), converted from the stream's
    range (TV when untagged) with ``matrix`` ("bt709", "bt601"; None: the
    stream's, BT.601 when untagged, as ffmpeg and SD players guess) and
    ``flags`` (None: ffmpeg's default converter)."""
    import subprocess

    import imageio_ffmpeg

    w, h = size
    tags = stream_colour(path)
    matrix = matrix or tags["matrix"] or "bt601"
    vf = f"scale=in_color_matrix={matrix}:in_range={tags['range'] or 'tv'}" + (f":flags={flags}" if flags else "")
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-i", str(path), "-vf", vf,
                          "-f", "rawvideo", "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3)


def error_levels(decoded: np.ndarray, frames: np.ndarray) -> dict:
    """RMS error (8-bit levels) of decoded frames against the frames (both
    (N, H, W, 3) uint8; decoded cropped to the frames' size), overall and per
    channel, and each channel's mean error (bias)."""
    n, h, w = frames.shape[:3]
    d = decoded[:n, :h, :w].astype(np.float64) - frames
    return {"rms": float(np.sqrt((d ** 2).mean())), "rms_rgb": np.sqrt((d ** 2).mean(axis=(0, 1, 2))).tolist(),
            "bias_rgb": d.mean(axis=(0, 1, 2)).tolist()}


def yuv420_roundtrip(frames: np.ndarray, k=BT709_K) -> np.ndarray:
    """The 4:2:0 round trip alone, in float64: (N, H, W, 3) uint8 frames of
    even size to 8-bit TV-range Y'CbCr with luma coefficients ``k`` (Kr, Kb),
    each 2x2 block's chroma averaged (sited at the block's centre), and back,
    the chroma interpolated bilinearly. Returns (N, H, W, 3) uint8."""
    kr, kb = k
    kg = 1.0 - kr - kb
    e = frames.astype(np.float64) / 255.0
    y = e @ np.array([kr, kg, kb])
    n, h, w = y.shape
    cb, cr = (e[..., 2] - y) / (2 * (1 - kb)), (e[..., 0] - y) / (2 * (1 - kr))

    def quantise_chroma(c):  # (N, H, W) -> (N, H/2, W/2) 8-bit code values
        return np.round(TV_C0 + TV_C_SPAN * c.reshape(n, h // 2, 2, w // 2, 2).mean(axis=(2, 4)))

    def upsample(c, axis):  # the two samples each chroma sample covers: 3/4 of it and 1/4 of its neighbour
        c = np.moveaxis(c, axis, -1)
        padded = np.concatenate([c[..., :1], c, c[..., -1:]], axis=-1)
        lo = 0.75 * padded[..., 1:-1] + 0.25 * padded[..., :-2]
        hi = 0.75 * padded[..., 1:-1] + 0.25 * padded[..., 2:]
        return np.moveaxis(np.stack([lo, hi], axis=-1).reshape(*c.shape[:-1], -1), -1, axis)

    y8 = (np.round(TV_Y0 + TV_Y_SPAN * y) - TV_Y0) / TV_Y_SPAN
    cb8, cr8 = ((upsample(upsample(quantise_chroma(c), 1), 2) - TV_C0) / TV_C_SPAN for c in (cb, cr))
    r, b = y8 + 2 * (1 - kr) * cr8, y8 + 2 * (1 - kb) * cb8
    g = (y8 - kr * r - kb * b) / kg
    return np.clip(np.round(np.stack([r, g, b], axis=-1) * 255.0), 0, 255).astype(np.uint8)


#: A colour chart: saturated and skin colours as flat patches aligned to the
#: 2x2 chroma blocks, where 4:2:0 loses nothing and a wrong matrix shows
#: most (BT.601 read as BT.709 moves pure red by 22 levels).
CHART_COLOURS = ((255, 0, 0), (0, 255, 0), (0, 0, 255), (0, 255, 255), (255, 0, 255), (255, 255, 0),
                 (255, 128, 0), (224, 172, 138))
CHART_PATCH, CHART_FRAMES = 32, 4
#: The pixels next to a patch edge, where 4:2:0 mixes two patches' chroma
#: (left out of chart_rms).
CHART_EDGE = 2


def colour_chart() -> np.ndarray:
    """CHART_FRAMES frames of CHART_COLOURS side by side: (N, PATCH, 8 PATCH, 3) uint8."""
    row = np.repeat(np.array(CHART_COLOURS, np.uint8), CHART_PATCH, axis=0)  # (8 PATCH, 3)
    return np.broadcast_to(row, (CHART_FRAMES, CHART_PATCH) + row.shape).copy()


def chart_rms(decoded: np.ndarray, chart: np.ndarray) -> float:
    """RMS error (8-bit levels) of a decoded colour chart (cropped to the
    chart's size) inside its patches, CHART_EDGE pixels or more from an edge."""
    n, h, w = chart.shape[:3]
    inside = lambda v: (v % CHART_PATCH >= CHART_EDGE) & (v % CHART_PATCH < CHART_PATCH - CHART_EDGE)  # noqa: E731
    mask = inside(np.arange(h))[:, None] & inside(np.arange(w))[None, :]
    d = decoded[:n, :h, :w].astype(np.float64) - chart
    return float(np.sqrt((d[:, mask] ** 2).mean()))


#: How each colour pipeline is decoded: (label, decode_as_player
#: arguments). The untagged file as ffmpeg and SD players guess (BT.601) and
#: as HD players and browsers guess (BT.709); the tagged one as its tags say,
#: and with ffmpeg's default converter (the issue's measurement).
COLOUR_DECODERS = {
    "bt709": (("tags honoured", {}), ("ffmpeg's default converter", {"flags": None})),
    "untagged": (("decoded as BT.601", {"matrix": "bt601"}), ("decoded as BT.709", {"matrix": "bt709"})),
}


def mp4_colours(quick: bool, out: Path) -> list[Point]:
    """The MP4's colour pipelines (output.formats.mp4.COLOURS) with the default
    preset and CRF, on issue 23's frames (transition_frames): the decoded
    frames' RMS error against the frame PNGs (8-bit levels) against the
    encode's wall time, for each way of decoding them (COLOUR_DECODERS);
    ``extra`` also has each channel's RMS and bias, the stream's tags and the
    RMS error inside a colour chart's patches (colour_chart, chart_rms: where
    4:2:0 loses nothing, so a wrong matrix shows whole; also in the label).
    The 4:2:0 limit: the same frames through the default pipeline and x264
    lossless (CRF 0), and, in ``extra``, the float64 round trip alone
    (yuv420_roundtrip)."""
    frames = transition_frames(COLOUR_FRAMES_QUICK if quick else COLOUR_FRAMES, out)
    chart = colour_chart()
    limit_float64 = {**error_levels(yuv420_roundtrip(np.stack([ffmpeg_even(f) for f in frames])), frames),
                     "chart_rms": chart_rms(yuv420_roundtrip(chart), chart)}
    path, chart_path = Path(out) / "colour.mp4", Path(out) / "chart.mp4"
    points = []
    runs = [(colour, mp4_format.CRF, COLOUR_DECODERS[colour]) for colour in mp4_format.COLOURS]
    runs.append((mp4_format.COLOUR, 0, (("4:2:0 limit: x264 lossless", {}),)))
    for colour, crf, decoders in runs:
        seconds, size = best_time(lambda: mp4_format.encode(path, frames, 24, crf=crf, colour=colour),
                                  1 if quick or crf == 0 else 3)
        chart_size = mp4_format.encode(chart_path, chart, 24, crf=crf, colour=colour)
        for label, how in decoders:
            errors = error_levels(decode_as_player(path, size, **how), frames)
            on_chart = chart_rms(decode_as_player(chart_path, chart_size, **how), chart)
            name = label if crf == 0 else f"{colour}, {label}"
            points.append(Point("mp4 colour", f"{name} (RMS {errors['rms']:.2f}, chart {on_chart:.1f})",
                                seconds, errors["rms"], "s per animation (encode)",
                                "RMS error against the PNGs (8-bit levels)",
                                default=colour == mp4_format.COLOUR and crf == mp4_format.CRF and not how,
                                extra={"colour": colour, "crf": crf, "preset": mp4_format.PRESET,
                                       "decoder": how.get("matrix", "stream's tags") +
                                       (", ffmpeg's default converter" if "flags" in how else
                                        f", flags {PLAYER_FLAGS}"),
                                       "tags": stream_colour(path), **errors, "chart_rms": on_chart,
                                       "frames": len(frames), "panel": list(COLOUR_PANEL),
                                       "kib": path.stat().st_size / 1024,
                                       "yuv420_roundtrip_float64": limit_float64}))
    return points


# ------------------------------------------------------------------ throughput


def throughput(quick: bool) -> dict:
    """Mrays/s of projrender's default tracer (packets, threaded) and of one
    raw embreex call (one thread) on the same rays and scene."""
    from embreex import mesh_construction, rtcore_scene

    cam = sphere_camera(640, 480) if quick else sphere_camera(1920, 1080)
    mesh, _ = scene.shape_mesh("sphere", {"radius": 1.0}, 0.0, segments=128)
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    tracer = make_tracer("packets", [(v, f)])
    o, d = cam.pixel_rays(tracer.origin)
    tracer.intersect(o[:10], d[:10], 1.0)
    t_ours, _ = best_time(lambda: tracer.intersect(o, d, 1.0), 3)
    raw = rtcore_scene.EmbreeScene(robust=True)
    mesh_construction.TriangleMesh(raw, (v - tracer.origin).astype(np.float32), f.astype(np.int32))
    raw.run(o[:10], d[:10], dists=1.0, output=1)
    t_raw, _ = best_time(lambda: raw.run(o, d, dists=1.0, output=1), 3)
    n = len(o)
    return {"rays": n, "threads": tracer.threads, "projrender_mrays_per_s": n / t_ours / 1e6,
            "raw_embreex_one_call_mrays_per_s": n / t_raw / 1e6, "ratio": t_raw / t_ours}
