"""The gallery's lecture slide: configs/lecture.yaml's figure sheet in the
16:9 Beamer frame docs/lecture/slide.tex, at its natural size.

``build_slide`` renders the sheet as the config states it (its width and dpi,
through projrender's public API), compiles the frame with pdflatex beside the
sheet's figure.pdf and reads back the sizes: what TeX logged (the figure's
box, the frame's text width and paper), and the text sizes the sheet's SVG
draws. ``slide_png`` draws the slide with poppler's pdftoppm for the page.
docs/make_gallery.py uses both; tests/test_lecture_slide.py checks the sizes.
Needs pdflatex with Beamer (Debian: texlive-latex-recommended and
texlive-pictures) and pdftoppm (poppler-utils).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import projrender

DOCS = Path(__file__).resolve().parent
SLIDE_TEX = DOCS / "lecture" / "slide.tex"
LECTURE_CONFIG = DOCS.parent / "configs" / "lecture.yaml"
#: TeX points per inch (the log's unit), PDF points (bp) per inch, cm per inch.
TEX_PT_PER_IN = 72.27
PT_PER_IN = 72.0
CM_PER_IN = 2.54
#: What slide.tex logs: the figure's box, the frame's text width, the paper.
SLIDE_LOG = re.compile(r"projrender-slide: figure ([\d.]+)pt x ([\d.]+)pt,\s*text width ([\d.]+)pt,\s*"
                       r"paper ([\d.]+)pt x ([\d.]+)pt")
#: pdflatex and pdftoppm each get this long (s).
TOOL_TIMEOUT = 120


class SlideError(RuntimeError):
    """pdflatex or pdftoppm is missing or failed: the message says which and why."""


def tex_cm(pt: float) -> float:
    return pt / TEX_PT_PER_IN * CM_PER_IN


def _run(args: list[str], cwd: Path, what: str) -> subprocess.CompletedProcess:
    if shutil.which(args[0]) is None:
        raise SlideError(f"lecture slide: {args[0]} not found ({what}); on Debian: apt-get install "
                         f"texlive-latex-recommended texlive-pictures poppler-utils")
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=TOOL_TIMEOUT)
    if done.returncode != 0:
        tail = "\n".join(done.stdout.splitlines()[-15:])
        raise SlideError(f"lecture slide: {' '.join(args)} failed (exit {done.returncode}):\n{tail}")
    return done


def sheet_text_pt(svg: Path, dpi: float) -> dict:
    """The caption size and the smallest text size (pt) the sheet's SVG draws."""
    sizes, captions = [], []
    for t in ElementTree.parse(svg).getroot().iter("{http://www.w3.org/2000/svg}text"):
        pt = float(t.get("font-size")) * PT_PER_IN / dpi
        sizes.append(pt)
        if t.text and t.text.startswith("O = "):
            captions.append(pt)
    return {"caption_pt": round(max(captions), 2) if captions else None, "smallest_pt": round(min(sizes), 2)}


def build_slide(work: Path, config: Path = LECTURE_CONFIG, threads: int | None = None) -> dict:
    """Render ``config``'s figure into ``work``, compile slide.tex there and
    return the sizes: {"sheet": px, dpi, cm and text pt; "slide": paper, text
    width and figure box in cm, overfull boxes; "pdf": the slide's path}."""
    work = Path(work)
    summary = projrender.render(str(config), out=str(work / "out"), figure_only=True, threads=threads)
    sheet = Path(summary.figure)
    shutil.copy(sheet.with_suffix(".pdf"), work / "figure.pdf")
    shutil.copy(SLIDE_TEX, work / "slide.tex")
    _run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "slide.tex"], work, "the Beamer frame")
    log = (work / "slide.log").read_text(encoding="latin-1")
    found = SLIDE_LOG.search(log.replace("\n", ""))
    if found is None:
        raise SlideError("lecture slide: slide.log has no projrender-slide line (slide.tex changed?)")
    fig_w, fig_h, text_w, paper_w, paper_h = (float(v) for v in found.groups())
    width_px, height_px, dpi = _png_size(sheet)
    return {
        "sheet": {"px": [width_px, height_px], "dpi": dpi,
                  "cm": [round(width_px / dpi * CM_PER_IN, 2), round(height_px / dpi * CM_PER_IN, 2)],
                  **sheet_text_pt(sheet.with_suffix(".svg"), dpi)},
        "slide": {"paper_mm": [round(tex_cm(paper_w) * 10, 1), round(tex_cm(paper_h) * 10, 1)],
                  "text_width_cm": round(tex_cm(text_w), 2),
                  "figure_cm": [round(tex_cm(fig_w), 2), round(tex_cm(fig_h), 2)],
                  "overfull": len(re.findall(r"^Overfull \\[hv]box", log, re.M))},
        "pdf": work / "slide.pdf",
    }


def _png_size(path: Path) -> tuple[int, int, float]:
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    try:
        spec = image.spec()
        return spec.width, spec.height, float(spec.getattribute("XResolution"))
    finally:
        image.close()


def slide_png(pdf: Path, out: Path, dpi: int) -> Path:
    """The slide drawn by pdftoppm at ``dpi`` as ``out`` (a .png)."""
    _run(["pdftoppm", "-r", str(dpi), "-png", "-singlefile", str(pdf), str(out.with_suffix(""))], out.parent,
         "to draw the slide")
    return out
