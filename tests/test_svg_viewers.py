"""The SVG outside browsers: librsvg's ``rsvg-convert`` and Inkscape, the
tools an author opens a figure with, against the PNG.

Neither reads the embedded @font-face: text is set in the first installed
family of the fallback list (docs/reference/outputs.md). With the bundled
Droid fonts installed (a fontconfig file naming OpenImageIO's font folder)
they draw what Chromium draws; with only the system's fonts the raster
layers, lines and discs are still the PNG's, titles stay bold and labels
keep inside their backdrops.
"""

import os
import shutil
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import imageio.v3 as iio
import numpy as np
import pytest

from projrender.output import document
from test_vector import (DIFF_LEVEL, OUTSIDE_TEXT_MEAN, OUTSIDE_TEXT_SHARE, SVG_NS, WHOLE_SHARE, agreement,
                         grid, png_pixels, text_boxes, within)  # noqa: F401 (grid: a fixture)

RSVG = shutil.which("rsvg-convert") or "/usr/bin/rsvg-convert"
INKSCAPE = shutil.which("inkscape") or "/usr/bin/inkscape"
#: With the bundled fonts installed the whole picture, text included, is
#: within this share of pixels past DIFF_LEVEL of the PNG (measured 2.1 %
#: for both on the grid; Chromium 1.9 %): glyph antialiasing is all that
#: differs.
INSTALLED_WHOLE_SHARE = 0.025
#: A title's ink (its box's summed difference from the backdrop) in a
#: viewer, as a share of the PNG's: measured 0.74-0.85 bold with the
#: system's fallback face (lighter: the viewers blend glyph edges in sRGB),
#: 0.51-0.69 with a regular face (the bug: no font-weight).
BOLD_INK_SHARE = 0.7
#: A text's ink ends within this many em of where the PNG's ends (measured
#: on the grid: Inkscape, which holds textLength, 0.09 em; librsvg, which
#: does not, 0.36 em over the longest label in Liberation Sans, the system's
#: Arial; in DejaVu Sans, the generic sans-serif, 1.09 em).
TEXT_END_EM = 0.5


def fonts_conf(tmp: Path) -> Path:
    """A fontconfig file: the system's fonts and OpenImageIO's bundled ones (Droid Sans)."""
    folder = document.font_file(document.FONT).parent
    conf = tmp / "fonts.conf"
    conf.write_text('<?xml version="1.0"?>\n<!DOCTYPE fontconfig SYSTEM "fonts.dtd">\n<fontconfig>\n'
                    '<include ignore_missing="yes">/etc/fonts/fonts.conf</include>\n'
                    f"<dir>{folder}</dir>\n<cachedir>{tmp / 'fontcache'}</cachedir>\n</fontconfig>\n")
    return conf


def viewer_env(tmp: Path, installed: bool) -> dict:
    """The environment a viewer runs in: its own home (Inkscape writes its
    preferences there), and the bundled fonts when ``installed``."""
    home = tmp / "home"
    home.mkdir(exist_ok=True)
    env = {**os.environ, "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config"),
           "XDG_CACHE_HOME": str(home / ".cache")}
    if installed:
        env["FONTCONFIG_FILE"] = str(fonts_conf(tmp))
    return env


def drawn_by(tool: str, svg: Path, width: int, height: int, tmp: Path, installed: bool) -> np.ndarray:
    """The SVG drawn by ``tool`` ("rsvg" or "inkscape") at ``width`` x
    ``height`` px (its viewBox) on white, (height, width, 3) int."""
    out = tmp / f"{svg.stem}.{tool}.{'fonts' if installed else 'system'}.png"
    if tool == "rsvg":
        cmd = [RSVG, "-w", str(width), "-h", str(height), "-b", "white", "-o", str(out), str(svg)]
    else:
        cmd = [INKSCAPE, str(svg), "--export-type=png", f"--export-filename={out}", f"--export-width={width}",
               f"--export-height={height}", "--export-background=white", "--export-background-opacity=1"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=180, env=viewer_env(tmp, installed))
    pixels = iio.imread(out)[..., :3].astype(int)
    assert pixels.shape[:2] == (height, width)
    return pixels


def text_marks(svg: Path) -> list[tuple[ElementTree.Element, float, float]]:
    """Every <text> of the SVG with its panel's offset."""
    found = []
    for g in ElementTree.parse(svg).getroot().findall("s:g", SVG_NS):
        ox, oy = (float(v) for v in g.get("transform")[len("translate("):-1].split())
        found += [(t, ox, oy) for t in g.findall("s:text", SVG_NS)]
    return found


def written(grid) -> tuple[Path, np.ndarray, int, int]:
    """The grid frame's SVG, its PNG's pixels and their height and width."""
    job, frame, record, doc = grid
    png = png_pixels(job.out_dir / record["files"]["frame"])
    return job.out_dir / record["files"]["vector"], png, png.shape[0], png.shape[1]


@pytest.mark.browser
@pytest.mark.parametrize("tool", ["rsvg", "inkscape"])
def test_svg_viewers_draw_the_png_with_the_fonts_installed(grid, tool, tmp_path):
    svg, png, h, w = written(grid)
    a = agreement(drawn_by(tool, svg, w, h, tmp_path, installed=True), png, text_boxes(svg))
    assert within(a) and a["whole_share"] <= INSTALLED_WHOLE_SHARE, a


@pytest.mark.browser
@pytest.mark.parametrize("tool", ["rsvg", "inkscape"])
def test_svg_viewers_with_system_fonts_keep_the_raster_bold_titles_and_label_widths(grid, tool, tmp_path):
    svg, png, h, w = written(grid)
    drawn = drawn_by(tool, svg, w, h, tmp_path, installed=False)
    a = agreement(drawn, png, text_boxes(svg))
    # every raster layer and vector line is drawn (Inkscape 1.2 read no <image href>: 98.8 % was blank)
    assert a["outside_share"] <= OUTSIDE_TEXT_SHARE and a["outside_mean"] <= OUTSIDE_TEXT_MEAN, a
    assert a["whole_share"] <= WHOLE_SHARE, a
    # titles: bold in the viewer too (summed ink of each title's box, against its backdrop)
    titles = [(t, ox, oy) for t, ox, oy in text_marks(svg) if t.get("font-weight") == "bold"]
    assert len(titles) >= 4
    for t, ox, oy in titles:
        size = int(t.get("font-size"))
        x0, y1 = int(ox + float(t.get("x"))), int(oy + float(t.get("y")))
        box = (slice(max(0, y1 - size), y1 + size // 4), slice(max(0, x0 - 1), x0 + int(float(t.get("textLength"))) + 2))
        back = np.median(png[box].reshape(-1, 3), axis=0)
        ink_png = np.abs(png[box] - back).sum()
        ink_drawn = np.abs(drawn[box] - back).sum()
        assert ink_drawn >= BOLD_INK_SHARE * ink_png, (t.text, ink_drawn / ink_png)
    # labels as wide as the PNG's (their backdrops are sized for it): where each text's ink ends
    ends = []
    for t, ox, oy in text_marks(svg):
        size = int(t.get("font-size"))
        x0, y1 = int(ox + float(t.get("x"))), int(oy + float(t.get("y")))
        rows = slice(max(0, y1 - size), y1 + 1)
        cols = slice(max(0, x0 - 2), min(w, x0 + int(round(float(t.get("textLength")))) + size))
        far = []
        for picture in (png, drawn):
            ink = (np.abs(picture[rows, cols] - picture[rows, cols][:, :1]).max(-1) > DIFF_LEVEL * 3).any(0)
            far.append(np.flatnonzero(ink).max() if ink.any() else -1)
        if min(far) >= 0:
            ends.append((far[1] - far[0]) / size)
    assert len(ends) > 20 and max(np.abs(ends)) <= TEXT_END_EM, sorted(ends)[-5:]
