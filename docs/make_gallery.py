"""Make docs/gallery.md: one frame and the figure sheet of every example config, light and dark.

    python3 docs/make_gallery.py            # every configs/*.yaml, both themes, into docs/
    python3 docs/make_gallery.py --config configs/ndc.yaml --theme light --size 160x90 --out /tmp/g
    python3 docs/make_gallery.py --check    # renders nothing: is docs/ current with the configs? (exit 1 if not)

For each config and theme the script renders, through projrender's public API
only, the middle frame of the sweep with small panels (``projrender.frame``)
and, for a config with a ``figure`` section, its figure sheet at a small width
(``projrender.render(..., figure_only=True)``). The theme is set with the
top-level ``theme`` key on a copy of the config, whose ``scene.background`` is
dropped so that the theme's background applies. It writes

    OUT/gallery.md                          per config: its opening comment, its images (light | dark)
    OUT/gallery/NAME-THEME.png              the frame
    OUT/gallery/NAME-THEME-figure.png       the figure sheet
    OUT/gallery/lecture-slide.png           configs/lecture.yaml's sheet in docs/lecture/slide.tex (pdflatex)
    OUT/gallery/index.json                  per config and theme: the config's sha256, the settings, the files

OUT/gallery/ is this script's: it is replaced as a whole, so no stale image
stays. Nothing is written when a config is bad (``error: ...``, exit status 2).
tests/test_gallery.py runs the check, so a config edited without running this
script again fails CI.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import yaml

import projrender
from projrender.errors import ConfigError

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lecture_slide  # noqa: E402  (docs/lecture_slide.py, beside this script)

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
DOCS = ROOT / "docs"
#: Light first: the gallery's table reads light | dark.
THEMES = ("light", "dark")
#: Panel size of a gallery frame: text still legible, a two-panel frame 960 px wide.
PANEL_SIZE = (480, 270)
#: Width of a gallery figure sheet: the width of a two-panel frame, so sheets stay small.
FIGURE_WIDTH_PX = 960
#: The gallery's sheets are for a web page: a pixel is a CSS pixel (96 per inch).
WEB_DPI = 96
#: zlib level of the gallery's PNGs: they are checked in, so size matters more than speed.
PNG_COMPRESSION = 9
#: The lecture slide is drawn at this many pixels per inch (a 16 cm slide: 945 px).
SLIDE_DPI = 150
#: What gallery.md and index.json say made them.
COMMAND = "python3 docs/make_gallery.py"


def shown_path(path: Path) -> str:
    """``path`` relative to the repository when it is inside it (as index.json records it)."""
    path = Path(path).resolve()
    return path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else path.as_posix()


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def opening_comment(text: str) -> list[str]:
    """The paragraphs of a config's opening comment block (its leading ``#`` lines)."""
    paragraphs, lines = [], []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words = line[1:].strip()
        if words:
            lines.append(words)
        elif lines:
            paragraphs.append(" ".join(lines))
            lines = []
    if lines:
        paragraphs.append(" ".join(lines))
    return paragraphs


def themed(raw: dict, theme: str, size: tuple[int, int], figure_width: int, config_dir: Path) -> dict:
    """A copy of the config mapping ``raw`` in ``theme`` with panels of ``size``
    (width, height) and a figure sheet ``figure_width`` px wide at WEB_DPI; mesh paths made
    absolute (a mapping's mesh paths start at the working directory)."""
    cfg = copy.deepcopy(raw)
    given = cfg.get("theme")
    cfg["theme"] = {**given, "name": theme} if isinstance(given, dict) else theme
    scene = cfg.setdefault("scene", {})
    scene.pop("background", None)
    for obj in scene.get("objects") or []:
        if isinstance(obj, dict) and "mesh" in obj and not Path(obj["mesh"]).is_absolute():
            obj["mesh"] = str(config_dir / obj["mesh"])
    cfg["image"] = {**(cfg.get("image") or {}), "width": size[0], "height": size[1]}
    if cfg.get("figure") is not None:  # a sheet for a web page: a pixel is a CSS pixel
        cfg["figure"] = {**cfg["figure"], "width": f"{figure_width}px", "dpi": WEB_DPI}
    return cfg


def write_png(path: Path, pixels: np.ndarray) -> None:
    """Write (H, W, 3) uint8 or uint16 sRGB pixels as a small PNG."""
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.UINT16 if pixels.dtype == np.uint16 else oiio.UINT8)
    spec.attribute("png:compressionLevel", PNG_COMPRESSION)
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec) or not out.write_image(np.ascontiguousarray(pixels)):
        raise OSError(f"{path}: cannot write PNG ({oiio.geterror()})")
    out.close()


def read_png(path: Path) -> np.ndarray:
    """The (H, W, C) pixels of a PNG, in its own type."""
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise OSError(f"{path}: cannot read PNG ({oiio.geterror()})")
    try:
        return image.read_image(format=image.spec().format)
    finally:
        image.close()


def render_case(config: Path, theme: str, size: tuple[int, int], figure_width: int, images: Path,
                threads: int | None = None) -> dict:
    """Render one config in one theme into the folder ``images``; its index.json record."""
    try:
        raw = yaml.safe_load(config.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f" (line {where.line + 1})" if where is not None else ""
        raise ConfigError(f"{shown_path(config)}: not valid YAML{line}; `projrender render` says more") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"{shown_path(config)}: the file does not hold a mapping")
    raw.setdefault("name", config.stem)
    cfg = themed(raw, theme, size, figure_width, config.resolve().parent)
    count = len(projrender.load(cfg, threads=threads).frames)
    k = (count - 1) // 2  # the middle of the sweep
    files = {"frame": images / f"{config.stem}-{theme}.png"}
    write_png(files["frame"], np.asarray(projrender.frame(cfg, k, threads=threads)))
    if cfg.get("figure") is not None:
        files["figure"] = images / f"{config.stem}-{theme}-figure.png"
        with tempfile.TemporaryDirectory(prefix="gallery-") as tmp:
            rendered = projrender.render(cfg, out=tmp, figure_only=True, threads=threads)
            write_png(files["figure"], read_png(rendered.figure))
    return {
        "config": shown_path(config),
        "theme": theme,
        "sha256": sha256(config),
        "settings": {"frame": k, "frames": count, "panel_size": list(size),
                     "figure_width_px": figure_width if "figure" in files else None},
        "files": {kind: {"path": f"{images.name}/{p.name}", "sha256": sha256(p)} for kind, p in files.items()},
    }


def render_slide(images: Path, threads: int | None = None) -> dict:
    """The lecture slide (docs/lecture_slide.py) drawn into ``images``; its index.json record."""
    with tempfile.TemporaryDirectory(prefix="slide-") as tmp:
        sizes = lecture_slide.build_slide(Path(tmp), threads=threads)
        png = lecture_slide.slide_png(sizes.pop("pdf"), Path(tmp) / "slide.png", SLIDE_DPI)
        path = images / "lecture-slide.png"
        write_png(path, read_png(png)[..., :3])
    return {"config": shown_path(lecture_slide.LECTURE_CONFIG), "theme": "slide",
            "sha256": sha256(lecture_slide.LECTURE_CONFIG), "slide_sha256": sha256(lecture_slide.SLIDE_TEX),
            "settings": {**sizes, "slide_dpi": SLIDE_DPI},
            "files": {"slide": {"path": f"{images.name}/{path.name}", "sha256": sha256(path)}}}


#: The framing's before and after (issue 26): the main job's observer as it was placed by hand, its eye
#: swept back as the virtual eye receded, against the same config with ``framing: auto``.
FRAMING_CONFIG = CONFIGS / "transition.yaml"
HAND_PLACED = {"eye": [7, 4.5, 13], "target": [0, 1.2, 3], "fov_y": 50, "near": 0.5, "far": 120}
HAND_SWEEP = {"cameras.observer.eye": {"from": [7, 4.5, 13], "to": [26, 8, 9], "ease": "smoothstep"},
              "cameras.observer.target": {"from": [0, 1.2, 3], "to": [0, 1.5, 3], "ease": "smoothstep"}}


def render_framing(images: Path, size: tuple[int, int], threads: int | None = None) -> dict:
    """One frame of FRAMING_CONFIG in the dark theme, before (HAND_PLACED) and after (as the config
    frames it), into ``images``; its index.json record."""
    raw = yaml.safe_load(FRAMING_CONFIG.read_text(encoding="utf-8"))
    after = themed(raw, "dark", size, FIGURE_WIDTH_PX, FRAMING_CONFIG.resolve().parent)
    before = json.loads(json.dumps(after))
    before["cameras"]["observer"] = HAND_PLACED
    before["sweep"]["vary"].update(HAND_SWEEP)
    before["overlay"].pop("view_volume", None)
    k = (before["sweep"]["frames"] - 1) // 2
    files = {}
    for name, cfg in (("before", before), ("after", after)):
        files[name] = images / f"framing-{name}.png"
        write_png(files[name], np.asarray(projrender.frame(cfg, k, threads=threads)))
    return {"config": shown_path(FRAMING_CONFIG), "theme": "framing", "sha256": sha256(FRAMING_CONFIG),
            "settings": {"frame": k, "panel_size": list(size)},
            "files": {kind: {"path": f"{images.name}/{p.name}", "sha256": sha256(p)} for kind, p in files.items()}}


def framing_markdown(record: dict) -> list[str]:
    return ["## Framing: before and after", "",
            f"Frame {record['settings']['frame']} of `{record['config']}`. Before: the observer placed by hand "
            "(`eye: [7, 4.5, 13]`, swept back to `[26, 8, 9]` as the virtual eye recedes): the view volume "
            "runs off the panel's right edge. After: `observer: {framing: auto, azimuth: 35, elevation: 25}` "
            "and `overlay.view_volume.far: 22`: the view volume, the image plane, what the camera sees and "
            "the virtual eye in view, the pose smoothed over the sweep.", "",
            "| before (by hand) | after (`framing: auto`) |", "|---|---|",
            f"| ![before: placed by hand]({record['files']['before']['path']}) | "
            f"![after: framing auto]({record['files']['after']['path']}) |", ""]


def slide_markdown(record: dict) -> list[str]:
    """gallery.md's lecture page: the slide and the sizes it reports."""
    sheet, slide = record["settings"]["sheet"], record["settings"]["slide"]
    return ["## Lecture slide", "",
            f"`{record['config']}` in the Beamer frame `docs/lecture/slide.tex` (16:9), compiled with pdflatex "
            "and drawn by poppler's pdftoppm at "
            f"{record['settings']['slide_dpi']} dpi. The sheet's `figure.pdf` is included at its natural size "
            "(`\\includegraphics{figure.pdf}`, no scaling), so its text is on the slide at the size the config "
            "states; `tests/test_lecture_slide.py` checks these sizes in CI.", "",
            "| | |", "|---|---|",
            f"| sheet | {sheet['px'][0]}×{sheet['px'][1]} px at {sheet['dpi']:g} dpi = "
            f"{sheet['cm'][0]:.2f}×{sheet['cm'][1]:.2f} cm |",
            f"| captions | {sheet['caption_pt']:.1f} pt |",
            f"| smallest text | {sheet['smallest_pt']:.1f} pt (`overlay.labels.min_text`: 7 pt) |",
            f"| slide | {slide['paper_mm'][0]:g}×{slide['paper_mm'][1]:g} mm, text width "
            f"{slide['text_width_cm']:.2f} cm |",
            f"| sheet on the slide | {slide['figure_cm'][0]:.2f}×{slide['figure_cm'][1]:.2f} cm, "
            f"{slide['overfull']} overfull boxes |", "",
            f"![the lecture slide: four values of O on a Beamer frame]({record['files']['slide']['path']})", ""]


def gallery_markdown(configs: list[Path], records: list[dict], themes: tuple[str, ...], size: tuple[int, int],
                     figure_width: int) -> str:
    """The text of gallery.md: per config a heading, its opening comment and a table of images."""
    by_key = {(r["config"], r["theme"]): r for r in records}
    lines = ["# Gallery", "",
             f"Made by `{COMMAND}` from `configs/*.yaml`; do not edit by hand (CI checks that it is",
             "current with the configs). Each config shows the middle frame of its sweep and, when it has a",
             "`figure` section, its figure sheet, in the light and dark themes (`theme:`; the config's",
             "`scene.background` is left out so that the theme's applies), at a small size: panels of",
             f"{size[0]}×{size[1]} px and sheets {figure_width} px wide.", ""]
    slide = by_key.get((shown_path(lecture_slide.LECTURE_CONFIG), "slide"))
    if slide is not None:
        lines += slide_markdown(slide)
    framed = by_key.get((shown_path(FRAMING_CONFIG), "framing"))
    if framed is not None:
        lines += framing_markdown(framed)
    for config in configs:
        shown = shown_path(config)
        cases = [by_key[(shown, t)] for t in themes]
        settings = cases[0]["settings"]
        lines += [f"## {config.stem}", "", f"`{shown}`", ""]
        lines += [p for paragraph in opening_comment(config.read_text(encoding="utf-8")) for p in (paragraph, "")]
        lines += [f"Frame {settings['frame']} (of 0 to {settings['frames'] - 1}: the middle of the sweep)"
                  + (" and the figure sheet." if settings["figure_width_px"] else "; the config has no figure section."),
                  ""]
        lines += ["| " + " | ".join(themes) + " |", "|" + "---|" * len(themes)]
        for kind, what in (("frame", "frame"), ("figure", "figure sheet")):
            if kind in cases[0]["files"]:
                lines.append("| " + " | ".join(
                    f"![{config.stem}, {what}, {c['theme']} theme]({c['files'][kind]['path']})" for c in cases) + " |")
        lines.append("")
    return "\n".join(lines)


def check(out: Path, configs: list[Path], themes: tuple[str, ...] = THEMES, size: tuple[int, int] = PANEL_SIZE,
          figure_width: int = FIGURE_WIDTH_PX) -> list[str]:
    """Why the gallery in ``out`` is not current with ``configs`` (and these
    settings), one line each; empty when it is. Renders nothing."""
    redo = f"run `{COMMAND}`"
    page, index_path = out / "gallery.md", out / "gallery" / "index.json"
    if not page.is_file() or not index_path.is_file():
        return [f"{shown_path(out)}: no gallery.md or gallery/index.json; {redo}"]
    text = page.read_text(encoding="utf-8")
    entries = json.loads(index_path.read_text())["entries"]
    recorded = {(e["config"], e["theme"]): e for e in entries}
    problems = []
    shown = [shown_path(c) for c in configs]
    for config, name in zip(configs, shown):
        if f"`{name}`" not in text:
            problems.append(f"gallery.md: {name} is not in the gallery; {redo}")
        for theme in themes:
            entry = recorded.get((name, theme))
            if entry is None:
                problems.append(f"gallery/index.json: {name} has no {theme} entry; {redo}")
                continue
            if entry["sha256"] != sha256(config):
                problems.append(f"gallery/index.json: {name} changed since its gallery images were made; {redo}")
            wanted = {"panel_size": list(size), "figure_width_px": figure_width if "figure" in entry["files"] else None}
            made = {key: entry["settings"].get(key) for key in wanted}
            if made != wanted:
                problems.append(f"gallery/index.json: {name} ({theme}) was made with {made}, the script now uses "
                                f"{wanted}; {redo}")
    lecture = shown_path(lecture_slide.LECTURE_CONFIG)
    if lecture in shown:
        entry = recorded.get((lecture, "slide"))
        if entry is None:
            problems.append(f"gallery/index.json: no lecture slide; {redo}")
        elif (entry["sha256"], entry.get("slide_sha256")) != (sha256(lecture_slide.LECTURE_CONFIG),
                                                              sha256(lecture_slide.SLIDE_TEX)):
            problems.append(f"gallery/index.json: {lecture} or docs/lecture/slide.tex changed since the lecture "
                            f"slide was made; {redo}")
    framing = shown_path(FRAMING_CONFIG)
    if framing in shown:
        entry = recorded.get((framing, "framing"))
        if entry is None or entry["sha256"] != sha256(FRAMING_CONFIG):
            problems.append(f"gallery/index.json: the framing's before and after of {framing} is missing or "
                            f"older than the config; {redo}")
    problems += [f"gallery/index.json: {name} is not one of the configs any more; {redo}"
                 for name in sorted({e["config"] for e in entries} - set(shown))]
    files = {f["path"]: f["sha256"] for e in entries for f in e["files"].values()}
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    for link in links:
        if not (out / link).is_file():
            problems.append(f"gallery.md: links {link}, which does not exist; {redo}")
        elif files.get(link) != sha256(out / link):
            problems.append(f"gallery.md: {link} is not the image index.json records; {redo}")
    problems += [f"gallery.md: does not show {path}; {redo}" for path in sorted(set(files) - set(links))]
    return list(dict.fromkeys(problems))  # once per config, not once per theme


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give WIDTHxHEIGHT in pixels, e.g. 480x270") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be at least 1")
    return w, h


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="make_gallery.py", description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, action="append",
                        help="a config to show (repeatable; default: every configs/*.yaml)")
    parser.add_argument("--theme", choices=THEMES, action="append", help="repeatable; default: both")
    parser.add_argument("--size", type=parse_size, default=PANEL_SIZE,
                        help=f"panel size WxH (default {PANEL_SIZE[0]}x{PANEL_SIZE[1]})")
    parser.add_argument("--figure-width", type=int, default=FIGURE_WIDTH_PX,
                        help=f"figure sheet width in px (default {FIGURE_WIDTH_PX})")
    parser.add_argument("--out", type=Path, default=DOCS, help="folder for gallery.md and gallery/ (default docs/)")
    parser.add_argument("--threads", type=int, default=None, help="tracer threads (default: every core)")
    parser.add_argument("--check", action="store_true", help="render nothing; say whether the gallery is current")
    args = parser.parse_args(argv)
    configs = sorted(args.config or CONFIGS.glob("*.yaml"))
    themes = tuple(t for t in THEMES if t in (args.theme or THEMES))
    missing = [c for c in configs if not c.is_file()]
    if missing:
        print(f"error: {missing[0]}: no such config file", file=sys.stderr)
        return 2
    if args.check:
        problems = check(args.out, configs, themes, args.size, args.figure_width)
        for problem in problems:
            print(f"error: {problem}", file=sys.stderr)
        return 1 if problems else 0
    images = args.out / "gallery"
    records = []
    with tempfile.TemporaryDirectory(prefix="gallery-", dir=args.out if args.out.is_dir() else None) as staging:
        staged = Path(staging) / "gallery"
        staged.mkdir()
        for config in configs:
            for theme in themes:
                print(f"{shown_path(config)} ({theme})", flush=True)
                try:
                    records.append(render_case(config, theme, args.size, args.figure_width, staged, args.threads))
                except ConfigError as exc:  # nothing written: the staging folder goes away
                    text = str(exc).replace("<mapping>", f"{shown_path(config)} (theme {theme})", 1)
                    print(f"error: {text}", file=sys.stderr)
                    return 2
        if FRAMING_CONFIG.resolve() in {c.resolve() for c in configs}:
            print("framing, before and after", flush=True)
            records.append(render_framing(staged, args.size, args.threads))
        if lecture_slide.LECTURE_CONFIG.resolve() in {c.resolve() for c in configs}:
            print("lecture slide (pdflatex)", flush=True)
            try:
                records.append(render_slide(staged, args.threads))
            except lecture_slide.SlideError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
        index = {"made_by": COMMAND, "entries": records}
        (staged / "index.json").write_text(json.dumps(index, indent=1) + "\n")
        (Path(staging) / "gallery.md").write_text(gallery_markdown(configs, records, themes, args.size,
                                                                          args.figure_width))
        if images.exists():
            shutil.rmtree(images)  # the folder is this script's: no stale images stay behind
        args.out.mkdir(parents=True, exist_ok=True)
        shutil.move(str(staged), str(images))
        shutil.move(str(Path(staging) / "gallery.md"), str(args.out / "gallery.md"))
    size = sum(p.stat().st_size for p in images.iterdir())
    print(f"wrote {args.out / 'gallery.md'} and {len(records)} cases in {images} ({size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
