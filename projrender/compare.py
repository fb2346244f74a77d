"""Golden-image comparison on decoded pixels, with the thresholds render test suites use.

Two images, or two folders matched by relative path, are compared channel by
channel on their decoded values (never their bytes) with OpenImageIO's
``ImageBufAlgo.compare``. A pixel *fails* where any channel differs by more
than ``fail`` and *warns* above ``warn``; the comparison fails when

* any pixel or channel is NaN or infinite, in either image (idiff would let
  some of these pass), or the sizes, channel counts or formats differ;
* any pixel differs by more than ``hardfail``;
* more pixels fail than ``allow`` plus ``failpercent`` percent of them.

It warns (and passes) when more than ``warnpercent`` percent of the pixels
warn. The defaults pass 1-LSB noise of 8-bit images (a difference of 1/255)
and fail a one-pixel line moved by one pixel.

Exit statuses of the command: 0 pass (warnings printed), 1 fail, 2 bad
usage or an unreadable file.
"""

from __future__ import annotations

import html
import json
import math
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from . import io, spaces

#: One 8-bit level, and a little more, so that 1-LSB noise passes.
LSB8 = 1.0 / 255.0
DEFAULT_FAIL = 1.01 * LSB8
DEFAULT_WARN = 0.5 * LSB8
IMAGE_SUFFIXES = (".png", ".exr", ".tif", ".tiff", ".jpg", ".jpeg", ".hdr")


@dataclass
class Thresholds:
    fail: float = DEFAULT_FAIL  # per-channel difference that makes a pixel fail
    failpercent: float = 0.0  # share of failing pixels tolerated, percent
    hardfail: float = math.inf  # any pixel above this fails, whatever the share
    warn: float = DEFAULT_WARN
    warnpercent: float = 0.0
    allow: int = 0  # failing pixels tolerated on top of failpercent


@dataclass
class Result:
    """The comparison of one image pair (``name`` is the relative path)."""

    name: str
    status: str  # pass | warn | fail | error
    message: str
    metrics: dict = field(default_factory=dict)
    reference: str | None = None
    result: str | None = None
    diff: str | None = None
    mask: str | None = None

    @property
    def failed(self) -> bool:
        return self.status in ("fail", "error")


class Unreadable(OSError):
    """An input that cannot be decoded (exit status 2)."""


def _read(path: Path) -> tuple[np.ndarray, oiio.ImageSpec]:
    """Decoded pixels as float32 (8-bit 255 -> 1.0) and the spec; Unreadable if not."""
    try:
        return io.read_image(path, as_float=True)
    except OSError as exc:
        raise Unreadable(str(exc)) from None


def _buf(pixels: np.ndarray) -> oiio.ImageBuf:
    h, w, c = pixels.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), np.ascontiguousarray(pixels))
    return buf


def compare_images(reference: Path, result: Path, t: Thresholds | None = None, name: str | None = None) -> Result:
    """Compare two image files. Raises Unreadable for an input that does not decode."""
    t = t or Thresholds()
    name = name or Path(result).name
    ref, ref_spec = _read(reference)
    res, res_spec = _read(result)
    base = dict(name=name, reference=str(reference), result=str(result))
    if ref.shape[:2] != res.shape[:2]:
        return Result(status="fail", message=f"size differs: reference {ref_spec.width}x{ref_spec.height}, "
                                             f"result {res_spec.width}x{res_spec.height}", **base)
    if ref.shape[2] != res.shape[2]:
        return Result(status="fail", message=f"channels differ: reference {ref.shape[2]} "
                                             f"({','.join(ref_spec.channelnames)}), result {res.shape[2]} "
                                             f"({','.join(res_spec.channelnames)})", **base)
    if str(ref_spec.format) != str(res_spec.format):
        return Result(status="fail", message=f"format differs: reference {ref_spec.format}, "
                                             f"result {res_spec.format}", **base)
    bad = ~(np.isfinite(ref).all(axis=2) & np.isfinite(res).all(axis=2))
    npix = ref.shape[0] * ref.shape[1]
    if bad.any():
        y, x = np.argwhere(bad)[0]
        which = "result" if not np.isfinite(res[y, x]).all() else "reference"
        return Result(status="fail", message=f"{int(bad.sum())} non-finite (NaN or infinite) pixels, the first "
                                             f"in the {which} at ({x}, {y})",
                      metrics={"nonfinite": int(bad.sum())}, **base)
    cr = oiio.ImageBufAlgo.compare(_buf(ref), _buf(res), t.fail, t.warn)
    diff = np.abs(ref - res).max(axis=2)
    nfail = int((diff > t.fail).sum())
    nwarn = int((diff > t.warn).sum())
    metrics = {
        "mean_error": cr.meanerror, "rms_error": cr.rms_error,
        "psnr": None if not math.isfinite(cr.PSNR) else cr.PSNR,
        "max_error": cr.maxerror, "max_pixel": [cr.maxx, cr.maxy], "max_channel": cr.maxc,
        "fail_pixels": nfail, "fail_percent": 100.0 * nfail / npix,
        "warn_pixels": nwarn, "warn_percent": 100.0 * nwarn / npix,
    }
    worst = f"max error {cr.maxerror:.4g} at ({cr.maxx}, {cr.maxy}) channel {cr.maxc}"
    if cr.maxerror > t.hardfail:
        return Result(status="fail", message=f"{worst} > hardfail {t.hardfail:g}", metrics=metrics, **base)
    if nfail > t.allow + t.failpercent / 100.0 * npix:
        return Result(status="fail", message=f"{nfail} pixels ({metrics['fail_percent']:.3g}%) differ by more "
                                             f"than {t.fail:.4g}; {worst}", metrics=metrics, **base)
    if nwarn > t.warnpercent / 100.0 * npix:
        return Result(status="warn", message=f"{nwarn} pixels ({metrics['warn_percent']:.3g}%) differ by more "
                                             f"than {t.warn:.4g}; {worst}", metrics=metrics, **base)
    return Result(status="pass", message="identical" if cr.maxerror == 0 else worst, metrics=metrics, **base)


def write_diff_images(result: Result, folder: Path, t: Thresholds) -> None:
    """For a failed pair: the absolute difference scaled so its maximum is white,
    and an error mask (white: fails, grey: warns), as PNGs in ``folder``."""
    try:
        ref, _ = _read(Path(result.reference))
        res, _ = _read(Path(result.result))
    except Unreadable:
        return
    if ref.shape != res.shape:
        return
    folder.mkdir(parents=True, exist_ok=True)
    stem = result.name.replace("/", "__").rsplit(".", 1)[0]
    d = np.nan_to_num(np.abs(ref - res), nan=1.0, posinf=1.0)[..., :3]
    if d.shape[2] == 1:
        d = np.repeat(d, 3, axis=2)
    scale = d.max()
    diff = (d / scale if scale > 0 else d)
    per_pixel = d.max(axis=2)
    mask = np.where(per_pixel > t.fail, 1.0, np.where(per_pixel > t.warn, 0.35, 0.0)).astype(np.float32)
    result.diff = str(folder / f"{stem}.diff.png")
    result.mask = str(folder / f"{stem}.mask.png")
    io.write_png(Path(result.diff), (np.clip(diff, 0, 1) * 255 + 0.5).astype(np.uint8))
    io.write_png(Path(result.mask), (np.repeat(mask[..., None], 3, axis=2) * 255 + 0.5).astype(np.uint8))


# ------------------------------------------------------------------ folders


@dataclass
class Report:
    results: list[Result]
    updated: list[str] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return any(r.failed for r in self.results)

    @property
    def counts(self) -> dict:
        out = {}
        for r in self.results:
            out[r.status] = out.get(r.status, 0) + 1
        return out


def _images(folder: Path) -> dict[str, Path]:
    return {str(p.relative_to(folder)): p for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES and io.TMP_MARKER not in p.name}


def compare_paths(reference: Path, result: Path, t: Thresholds | None = None, update: bool = False,
                  diff_dir: Path | None = None) -> Report:
    """Compare two images or two folders. A result without a reference fails
    (unless updating); a reference without a result fails. With ``update``,
    failing and missing references are replaced by the results (and only
    those). Difference images of failures go to ``diff_dir`` (default: beside
    the result). Raises Unreadable for an input that does not decode."""
    t = t or Thresholds()
    reference, result = Path(reference), Path(result)
    if result.is_dir() != reference.is_dir() and reference.exists():
        raise Unreadable(f"{reference} and {result}: compare two images or two folders, not one of each")
    if result.is_dir():
        pairs = []
        res_files = _images(result)
        ref_files = _images(reference) if reference.is_dir() else {}
        for name in sorted(set(res_files) | set(ref_files)):
            pairs.append((name, ref_files.get(name), res_files.get(name), reference / name))
    else:
        if not result.exists():
            raise Unreadable(f"{result}: no such file")
        pairs = [(result.name, reference if reference.exists() else None, result, reference)]
    report = Report([])
    for name, ref, res, ref_target in pairs:
        if res is None:
            report.results.append(Result(name, "fail", "missing result (the reference has no counterpart)",
                                         reference=str(ref)))
            continue
        if ref is None:
            r = Result(name, "fail", "missing reference", result=str(res))
        else:
            r = compare_images(ref, res, t, name)
        if r.failed and update:
            ref_target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(res, ref_target)
            report.updated.append(f"{'added' if ref is None else 'updated'}: {ref_target} ({r.message})")
            r = Result(name, "pass", f"reference {'added' if ref is None else 'updated'} ({r.message})",
                       r.metrics, str(ref_target), str(res))
        elif r.failed and ref is not None:
            write_diff_images(r, diff_dir or Path(res).parent, t)
        report.results.append(r)
    return report


# ------------------------------------------------------------------ reports


def _preview(src: str, dst: Path) -> str | None:
    """A viewable 8-bit sRGB copy of any image (EXR: linear RGB, clipped)."""
    try:
        pixels, spec = _read(Path(src))
    except Unreadable:
        return None
    rgb = pixels[..., :3] if pixels.shape[2] >= 3 else np.repeat(pixels[..., :1], 3, axis=2)
    if Path(src).suffix.lower() in (".exr", ".hdr"):
        rgb = spaces.linear_to_srgb(np.nan_to_num(rgb, nan=1.0, posinf=1.0, neginf=0.0))
    dst.parent.mkdir(parents=True, exist_ok=True)
    io.write_png(dst, (np.clip(np.nan_to_num(rgb, nan=1.0), 0, 1) * 255 + 0.5).astype(np.uint8))
    return dst.name


def write_report(report: Report, folder: Path, t: Thresholds) -> tuple[Path, Path]:
    """An HTML page (failures first; reference, result and difference side by
    side) and a JSON summary. Returns (index.html, summary.json)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    order = {"error": 0, "fail": 1, "warn": 2, "pass": 3}
    rows = []
    for i, r in enumerate(sorted(report.results, key=lambda r: (order[r.status], r.name))):
        cells = []
        for label, src in (("reference", r.reference), ("result", r.result), ("difference", r.diff),
                           ("error mask", r.mask)):
            img = _preview(src, folder / "img" / f"{i:04d}.{label.replace(' ', '-')}.png") if src else None
            cells.append(f"<figure><img src='img/{img}' alt='{label}'><figcaption>{label}</figcaption></figure>"
                         if img else f"<figure class='none'>{label}: none</figure>")
        metrics = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in r.metrics.items())
        rows.append(f"<section class='{r.status}'><h2>{html.escape(r.name)} <span>{r.status}</span></h2>"
                    f"<p>{html.escape(r.message)}</p><p class='metrics'>{html.escape(metrics)}</p>"
                    f"<div class='row'>{''.join(cells)}</div></section>")
    counts = ", ".join(f"{n} {s}" for s, n in sorted(report.counts.items()))
    page = f"""<!doctype html><html><head><meta charset='utf-8'><title>projrender compare</title><style>
body{{font-family:sans-serif;background:#111;color:#ddd;margin:1em}} h2 span{{font-size:70%;padding:0 .4em}}
.fail h2 span,.error h2 span{{background:#a22}} .warn h2 span{{background:#a72}} .pass h2 span{{background:#272}}
.row{{display:flex;gap:8px;flex-wrap:wrap}} figure{{margin:0}} img{{max-width:420px;image-rendering:pixelated}}
.metrics{{color:#999;font-size:85%}} .none{{color:#666;padding:2em}}</style></head><body>
<h1>projrender compare</h1><p>{html.escape(counts)}; thresholds: {html.escape(json.dumps(asdict(t)))}</p>
{''.join(rows)}</body></html>"""
    index = folder / "index.html"
    index.write_text(page)
    summary = folder / "summary.json"
    summary.write_text(json.dumps({"counts": report.counts, "failed": report.failed, "updated": report.updated,
                                   "thresholds": {k: (None if v == math.inf else v) for k, v in asdict(t).items()},
                                   "results": [asdict(r) for r in report.results]}, indent=2, allow_nan=False))
    return index, summary
