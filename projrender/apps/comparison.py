"""Golden-image comparison on decoded pixels, with the thresholds render test suites use.

Two images, or two folders matched by relative path, are compared channel by
channel on their decoded values (never their bytes) with OpenImageIO's
``ImageBufAlgo.compare``. A pixel *fails* where any channel differs by more
than ``fail`` and *warns* above ``warn``; the comparison fails when

* the sizes, channel counts or formats differ (read from the headers, before
  any pixel is decoded);
* any pixel or channel is NaN or infinite, in either image (idiff would let
  some of these pass);
* any pixel differs by more than ``hardfail``;
* more pixels fail than ``allow`` plus ``failpercent`` percent of them.

It warns (and passes) when more than ``warnpercent`` percent of the pixels
warn. The defaults pass 1-LSB noise of 8-bit images (a difference of 1/255)
and fail a one-pixel line moved by one pixel.

Nothing is written into the compared folders: difference images and reports
go to a folder of their own. Updating makes the reference set equal to the
result set (added, updated, removed), never from a result with NaN or inf.

Exit statuses of the command: 0 pass (warnings printed), 1 fail, 2 bad
usage or an unreadable file.
"""

from __future__ import annotations

import html
import math
import os
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from .. import options
from ..drawing.pixelops import nonfinite_pixels as count_nonfinite
from ..maths import spaces
from ..output.atomic import TMP_MARKER, atomic_path, check_writable, write_text
from ..output.images import decode_problem, read_attributes, read_image, write_png
from ..output.jsonfile import write_json
from ..output.staging import rebuild_folder

#: One 8-bit level, and a little more, so that 1-LSB noise passes.
LSB8 = 1.0 / 255.0
DEFAULT_FAIL = 1.01 * LSB8
DEFAULT_WARN = 0.5 * LSB8
IMAGE_SUFFIXES = (".png", ".exr", ".tif", ".tiff", ".jpg", ".jpeg", ".hdr")
#: Images with more pixels than this (a 4K square) get no preview in a report:
#: decoding them would take gigabytes for a picture the browser shrinks anyway.
PREVIEW_MAX_PIXELS = 4096 * 4096
#: Colour map of depth previews (near dark, far bright), and the colour of
#: their NaN or infinite pixels (green: magma has none).
DEPTH_COLORMAP = "magma"
DEPTH_BAD_RGB = (0.0, 1.0, 0.0)


@dataclass
class Thresholds:
    """When an image fails or warns; every value is checked when it is made
    (NaN would compare false and pass every image): TypeError for a value
    that is not a number, ConfigError for one out of range."""

    fail: float = DEFAULT_FAIL  # per-channel difference that makes a pixel fail
    failpercent: float = 0.0  # share of failing pixels tolerated, percent
    hardfail: float = math.inf  # any pixel above this fails, whatever the share (inf: none)
    warn: float = DEFAULT_WARN
    warnpercent: float = 0.0
    allow: int = 0  # failing pixels tolerated on top of failpercent

    def __post_init__(self):
        for name in ("fail", "warn"):
            setattr(self, name, options.number(getattr(self, name), name, 0.0, math.inf))
        for name in ("failpercent", "warnpercent"):
            setattr(self, name, options.number(getattr(self, name), name, 0.0, 100.0))
        self.hardfail = options.number(self.hardfail, "hardfail", 0.0, math.inf, inf=True)
        self.allow = options.whole(self.allow, "allow", 0, 2 ** 62)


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


class CannotUpdate(OSError):
    """The reference set cannot be replaced (a read-only folder); nothing was changed (exit status 2)."""


class BadOutputFolder(ValueError):
    """A folder for reports or difference images that cannot be used (exit status 2)."""


@dataclass(frozen=True)
class Header:
    """What an image's header says, without its pixels."""

    width: int
    height: int
    channels: tuple[str, ...]  # channel names, e.g. ("R", "G", "B", "A", "Z", "N.X")
    format: str  # pixel type, e.g. "uint8", "half", "float"

    @property
    def is_float(self) -> bool:
        return self.format in ("half", "float", "double")

    @property
    def depth_channel(self) -> int | None:
        """The channel shown as depth: Z, or the only channel of a float image."""
        if "Z" in self.channels:
            return self.channels.index("Z")
        return 0 if len(self.channels) == 1 and self.is_float else None


def read_header(path: Path) -> Header:
    """The header of an image file (no pixel is decoded); Unreadable if not an image."""
    head = read_attributes(path)
    if head is None:
        raise Unreadable(f"{path}: cannot read image ({decode_problem(path)})")
    return Header(head["width"], head["height"], head["channelnames"], head["format"])


def _read(path: Path) -> np.ndarray:
    """Decoded pixels (H, W, C) as float32 (8-bit 255 -> 1.0); Unreadable if not."""
    try:
        return read_image(path, as_float=True)[0]
    except OSError as exc:
        raise Unreadable(str(exc)) from None


def _buf(pixels: np.ndarray) -> oiio.ImageBuf:
    h, w, c = pixels.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), np.ascontiguousarray(pixels))
    return buf


def _mismatch(ref: Header, res: Header) -> str | None:
    if (ref.width, ref.height) != (res.width, res.height):
        return f"size differs: reference {ref.width}x{ref.height}, result {res.width}x{res.height}"
    if ref.channels != res.channels:
        return (f"channels differ: reference {len(ref.channels)} ({','.join(ref.channels)}), "
                f"result {len(res.channels)} ({','.join(res.channels)})")
    if ref.format != res.format:
        return f"format differs: reference {ref.format}, result {res.format}"
    return None


def nonfinite_pixels(path: Path) -> int:
    """How many pixels of an image have a NaN or infinite channel (0 for
    integer formats, which cannot hold one, without decoding them)."""
    if not read_header(path).is_float:
        return 0
    return count_nonfinite(_read(path))


def compare_images(reference: Path, result: Path, t: Thresholds | None = None, name: str | None = None) -> Result:
    """Compare two image files. Raises Unreadable for an input that does not decode.
    Headers are compared first: a size, channel or format mismatch fails
    without decoding either image."""
    t = t or Thresholds()
    name = name or Path(result).name
    ref_head, res_head = read_header(reference), read_header(result)
    base = dict(name=name, reference=str(reference), result=str(result))
    mismatch = _mismatch(ref_head, res_head)
    if mismatch:
        return Result(status="fail", message=mismatch, **base)
    names = ref_head.channels
    ref, res = _read(reference), _read(result)
    ref_bad, res_bad = ~np.isfinite(ref), ~np.isfinite(res)
    bad = (ref_bad | res_bad).any(axis=2)
    npix = ref.shape[0] * ref.shape[1]
    if bad.any():
        y, x = np.argwhere(bad)[0]
        which, where = ("result", res_bad) if res_bad[y, x].any() else ("reference", ref_bad)
        channel = names[int(np.argmax(where[y, x]))]
        return Result(status="fail", message=f"{int(bad.sum())} non-finite (NaN or infinite) pixels, the first "
                                             f"in the {which} at ({x}, {y}), channel {channel}",
                      metrics={"nonfinite": int(bad.sum()), "nonfinite_reference": int(ref_bad.any(axis=2).sum()),
                               "nonfinite_result": int(res_bad.any(axis=2).sum())}, **base)
    cr = oiio.ImageBufAlgo.compare(_buf(ref), _buf(res), t.fail, t.warn)
    diff = np.abs(ref - res).max(axis=2)
    nfail = int((diff > t.fail).sum())
    nwarn = int((diff > t.warn).sum())
    psnr = math.inf if cr.rms_error == 0 else float(cr.PSNR)  # identical images: infinite PSNR
    metrics = {
        "mean_error": cr.meanerror, "rms_error": cr.rms_error, "psnr": psnr,
        "max_error": cr.maxerror, "max_pixel": [cr.maxx, cr.maxy], "max_channel": names[cr.maxc],
        "fail_pixels": nfail, "fail_percent": 100.0 * nfail / npix,
        "warn_pixels": nwarn, "warn_percent": 100.0 * nwarn / npix,
    }
    worst = f"max error {cr.maxerror:.4g} at ({cr.maxx}, {cr.maxy}) channel {names[cr.maxc]}"
    stats = f"mean {cr.meanerror:.4g}, rms {cr.rms_error:.4g}, psnr {psnr:.4g}"
    if cr.maxerror > t.hardfail:
        return Result(status="fail", message=f"{worst} > hardfail {t.hardfail:g}; {stats}", metrics=metrics, **base)
    if nfail > t.allow + t.failpercent / 100.0 * npix:
        return Result(status="fail", message=f"{nfail} pixels ({metrics['fail_percent']:.3g}%) differ by more "
                                             f"than {t.fail:.4g}; {worst}; {stats}", metrics=metrics, **base)
    if nwarn > t.warnpercent / 100.0 * npix:
        return Result(status="warn", message=f"{nwarn} pixels ({metrics['warn_percent']:.3g}%) differ by more "
                                             f"than {t.warn:.4g}; {worst}; {stats}", metrics=metrics, **base)
    return Result(status="pass", message=f"{'identical' if cr.maxerror == 0 else worst}; {stats}",
                  metrics=metrics, **base)


def write_diff_images(result: Result, folder: Path, t: Thresholds) -> None:
    """For a failed pair of same-sized images: the absolute difference scaled
    so its maximum is white, and an error mask (white: fails, grey: warns), as
    PNGs in ``folder`` (the pair's name with / as __, .diff.png and .mask.png)."""
    if result.reference is None or result.result is None:
        return
    try:
        if _mismatch(read_header(Path(result.reference)), read_header(Path(result.result))):
            return
        ref, res = _read(Path(result.reference)), _read(Path(result.result))
    except Unreadable:
        return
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
    write_png(Path(result.diff), (np.clip(diff, 0, 1) * 255 + 0.5).astype(np.uint8))
    write_png(Path(result.mask), (np.repeat(mask[..., None], 3, axis=2) * 255 + 0.5).astype(np.uint8))


def check_output_folder(folder: Path, *compared: Path) -> None:
    """Raise BadOutputFolder unless files can be written under ``folder`` and
    it lies outside the ``compared`` folders. Checked by creating (and at once
    removing) a temporary file in its nearest existing ancestor, so nothing
    is left behind either way."""
    folder = Path(folder)
    target = folder.resolve()
    for c in compared:
        c = Path(c).resolve()
        if not c.is_file() and target.is_relative_to(c):  # a folder, or one --update may create
            raise BadOutputFolder(f"is inside the compared folder {c}; choose a folder outside both")
    if folder.exists() and not folder.is_dir():
        raise BadOutputFolder("is a file, not a folder")
    ancestor = folder.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise BadOutputFolder(f"{ancestor} is a file, not a folder")
    try:
        check_writable(ancestor)
    except OSError as exc:
        raise BadOutputFolder(f"cannot write under {ancestor} ({exc.strerror or exc}); "
                              f"choose a writable folder") from None


# ------------------------------------------------------------------ folders


@dataclass
class Report:
    results: list[Result]
    updated: list[str] = field(default_factory=list)  # "added: PATH (why)", "updated: ...", "removed: PATH"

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
    return {p.relative_to(folder).as_posix(): p for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES and TMP_MARKER not in p.name}


def compare_paths(reference: Path, result: Path, t: Thresholds | None = None, update: bool = False,
                  diff_dir: Path | None = None) -> Report:
    """Compare two images or two folders. A result without a reference fails,
    and so does a reference without a result.

    With ``update`` the reference set becomes the result set: failing and
    missing references are replaced by the results (and only those), and
    references without a result are deleted; each change is listed in
    ``Report.updated``. Every image is compared first; then the changes are
    made together (``staging.rebuild_folder``: the folder is the old set or
    the whole new one, never a mix). A result with NaN or infinite pixels is
    never copied (it fails). Difference images of failures go to
    ``diff_dir``, and nowhere without it. Raises Unreadable for an input that
    does not decode and CannotUpdate when the references cannot be
    replaced, both before anything changed."""
    t = t or Thresholds()
    reference, result = Path(reference), Path(result)
    if result.is_dir() != reference.is_dir() and reference.exists():
        raise Unreadable(f"{reference} and {result}: compare two images or two folders, not one of each")
    if result.is_dir():
        res_files = _images(result)
        ref_files = _images(reference) if reference.is_dir() else {}
        pairs = [(name, ref_files.get(name), res_files.get(name), reference / name)
                 for name in sorted(set(res_files) | set(ref_files))]
    else:
        if not result.exists():
            raise Unreadable(f"{result}: no such file")
        pairs = [(result.name, reference if reference.exists() else None, result, reference)]
    report = Report([])
    copies: dict[str, Path] = {}
    removals: set[str] = set()
    for name, ref, res, ref_target in pairs:
        if res is None:
            if update:
                removals.add(name)
                report.updated.append(f"removed: {ref} (no result)")
                report.results.append(Result(name, "pass", "reference removed (no result)", reference=None))
            else:
                report.results.append(Result(name, "fail", "missing result (the reference has no counterpart)",
                                             reference=str(ref)))
            continue
        r = Result(name, "fail", "missing reference", result=str(res)) if ref is None else \
            compare_images(ref, res, t, name)
        if r.failed and update:
            bad = nonfinite_pixels(res)
            if bad:
                r = Result(name, "fail", f"result has {bad} non-finite pixels; not used as a reference",
                           r.metrics, r.reference, str(res))
            else:
                copies[name] = res
                verb = "added" if ref is None else "updated"
                report.updated.append(f"{verb}: {ref_target} ({r.message})")
                r = Result(name, "pass", f"reference {verb} ({r.message})", r.metrics, str(ref_target), str(res))
        elif r.failed and ref is not None and diff_dir is not None:
            write_diff_images(r, Path(diff_dir), t)
        report.results.append(r)
    if copies or removals:
        _replace(reference, result.is_dir(), copies, removals)
    return report


def _replace(reference: Path, folders: bool, copies: dict[str, Path], removals: set[str]) -> None:
    """Make the planned changes to the reference set, all or none; a folder
    the user cannot write (read-only, or on a read-only mount) is left alone."""
    needed = [reference.parent] + ([reference] if folders and reference.exists() else [])  # the new set is built beside
    for folder in needed:
        existing = next(p for p in (folder, *folder.parents) if p.exists())
        if not os.access(existing, os.W_OK):
            raise CannotUpdate(f"{reference}: cannot update the references ({existing} is read-only); "
                               f"nothing was changed")
    try:
        if folders:
            rebuild_folder(reference, copies, removals)
        else:
            with atomic_path(reference) as tmp:
                shutil.copyfile(next(iter(copies.values())), tmp)
    except OSError as exc:
        raise CannotUpdate(f"{reference}: cannot update the references ({exc.strerror or exc}); "
                           f"nothing was changed") from None


# ------------------------------------------------------------------ reports


def _to_png8(rgb: np.ndarray) -> np.ndarray:
    return (np.clip(np.nan_to_num(rgb, nan=1.0), 0, 1) * 255 + 0.5).astype(np.uint8)


def _depth_rgb(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(H, W) depths -> (H, W, 3) false colour in [0, 1], lo dark, hi bright."""
    from matplotlib import colormaps

    span = hi - lo if hi > lo else 1.0
    norm = np.clip((values - lo) / span, 0.0, 1.0)
    rgb = colormaps[DEPTH_COLORMAP](np.nan_to_num(norm))[..., :3]
    rgb[~np.isfinite(values)] = DEPTH_BAD_RGB
    return rgb


def _load(src: str | None) -> tuple[np.ndarray, Header] | None:
    """Decoded pixels and header for a preview; None if absent, unreadable or too large."""
    if not src:
        return None
    try:
        head = read_header(Path(src))
        if head.width * head.height > PREVIEW_MAX_PIXELS:
            return None
        return _read(Path(src)), head
    except Unreadable:
        return None


def _depth_range(images) -> tuple[float, float] | None:
    """The finite range of the depth channel over the images that have one."""
    los, his = [], []
    for img in images:
        if img is not None and img[1].depth_channel is not None:
            v = img[0][..., img[1].depth_channel]
            v = v[np.isfinite(v)]
            if v.size:
                los.append(float(v.min()))
                his.append(float(v.max()))
    return (min(los), max(his)) if los else None


def _figure(label: str, img: str | None, caption: str | None = None) -> str:
    if img is None:
        return f"<figure class='none'>{html.escape(label)}: none</figure>"
    return (f"<figure><img src='img/{img}' alt='{html.escape(label)}'>"
            f"<figcaption>{html.escape(caption or label)}</figcaption></figure>")


def _cells(r: Result, folder: Path, i: int) -> list[str]:
    """The report's pictures of one pair: reference and result (8-bit sRGB;
    linear EXR/HDR colour converted and clipped), difference, mask, and depth
    (Z, or a single float channel) in false colour over the range of both."""
    images = {"reference": _load(r.reference), "result": _load(r.result)}
    depth = _depth_range(images.values())
    cells, extra = [], []

    def save(label: str, rgb: np.ndarray) -> str:
        dst = folder / "img" / f"{i:04d}.{label.replace(' ', '-')}.png"
        write_png(dst, _to_png8(rgb))
        return dst.name

    for label in ("reference", "result"):
        img = images[label]
        if img is None:
            cells.append(_figure(label, None))
            continue
        pixels, head = img
        c = head.depth_channel
        if c is not None and depth is not None:
            caption = f"{label} {head.channels[c]}: {depth[0]:.4g} to {depth[1]:.4g} ({DEPTH_COLORMAP})"
            depth_cell = _figure(caption, save(f"{label} depth", _depth_rgb(pixels[..., c], *depth)), caption)
            if len(head.channels) == 1:
                cells.append(depth_cell)
                continue
            extra.append(depth_cell)
        rgb = pixels[..., :3] if pixels.shape[2] >= 3 else np.repeat(pixels[..., :1], 3, axis=2)
        if head.is_float:
            rgb = spaces.linear_to_srgb(np.clip(np.nan_to_num(rgb, nan=1.0, posinf=1.0, neginf=0.0), 0, 1))
        cells.append(_figure(label, save(label, rgb)))
    for label, src in (("difference", r.diff), ("error mask", r.mask)):
        img = _load(src)
        cells.append(_figure(label, save(label, img[0][..., :3]) if img is not None else None))
    return cells + extra


def write_report(report: Report, folder: Path, t: Thresholds) -> tuple[Path, Path]:
    """An HTML page (failures first; reference, result and difference side by
    side) and a JSON summary (strict JSON: infinite numbers as "inf"), every
    file written atomically. Returns (index.html, summary.json)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    order = {"error": 0, "fail": 1, "warn": 2, "pass": 3}
    rows = []
    for i, r in enumerate(sorted(report.results, key=lambda r: (order[r.status], r.name))):
        metrics = ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in r.metrics.items())
        rows.append(f"<section class='{r.status}'><h2>{html.escape(r.name)} <span>{r.status}</span></h2>"
                    f"<p>{html.escape(r.message)}</p><p class='metrics'>{html.escape(metrics)}</p>"
                    f"<div class='row'>{''.join(_cells(r, folder, i))}</div></section>")
    counts = ", ".join(f"{n} {s}" for s, n in sorted(report.counts.items()))
    thresholds = ", ".join(f"{k} {v:g}" for k, v in asdict(t).items())
    page = f"""<!doctype html><html><head><meta charset='utf-8'><title>projrender compare</title><style>
body{{font-family:sans-serif;background:#111;color:#ddd;margin:1em}} h2 span{{font-size:70%;padding:0 .4em}}
.fail h2 span,.error h2 span{{background:#a22}} .warn h2 span{{background:#a72}} .pass h2 span{{background:#272}}
.row{{display:flex;gap:8px;flex-wrap:wrap}} figure{{margin:0}} img{{max-width:420px;image-rendering:pixelated}}
.metrics{{color:#999;font-size:85%}} .none{{color:#666;padding:2em}}</style></head><body>
<h1>projrender compare</h1><p>{html.escape(counts)}; thresholds: {html.escape(thresholds)}</p>
{''.join(rows)}</body></html>
"""
    index = folder / "index.html"
    write_text(index, page)
    summary = folder / "summary.json"
    write_json(summary, {"counts": report.counts, "failed": report.failed, "updated": report.updated,
                            "thresholds": asdict(t), "results": [asdict(r) for r in report.results]})
    return index, summary
