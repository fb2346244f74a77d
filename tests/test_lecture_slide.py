"""The lecture slide of docs/gallery.md: configs/lecture.yaml's 4-up sheet in
a 16:9 Beamer frame (docs/lecture/slide.tex), compiled with Debian's pdflatex
and read back with poppler. Expectations come from the config (14 cm at
300 dpi, 7 pt text) and from Beamer (a 16:9 frame is 160 x 90 mm), the
measurements from TeX's log and poppler's word boxes."""

import importlib.util
import re
import subprocess
from xml.etree import ElementTree

import pytest

from conftest import ROOT

pytestmark = pytest.mark.browser

#: TeX points per inch, and \hfuzz: a box this much too wide is not reported.
TEX_PT_PER_IN = 72.27
HFUZZ_PT = 0.1
#: Word boxes are printed to 1e-6 pt; the same word at scale 1 matches to this.
WORD_PT_TOLERANCE = 0.01
SHEET_CM, SHEET_DPI, MIN_TEXT_PT = 14.0, 300, 7.0


def slide_module():
    spec = importlib.util.spec_from_file_location("lecture_slide", ROOT / "docs" / "lecture_slide.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def words(pdf) -> list[tuple[str, float, float, float, float]]:
    """(text, xMin, yMin, xMax, yMax) pt of every word poppler finds on page 1."""
    out = subprocess.run(["pdftotext", "-bbox", "-f", "1", "-l", "1", str(pdf), "-"], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    found = re.findall(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" yMax="([\d.]+)">([^<]*)</word>', out)
    return [(t, float(a), float(b), float(c), float(d)) for a, b, c, d, t in found]


@pytest.fixture(scope="module")
def slide(tmp_path_factory):
    work = tmp_path_factory.mktemp("slide")
    return slide_module().build_slide(work, threads=2), work


def test_the_slide_is_a_16_9_beamer_frame_and_the_sheet_fits_its_text_width(slide):
    sizes, work = slide
    log = (work / "slide.log").read_text(encoding="latin-1").replace("\n", "")
    fig_w, fig_h, text_w, paper_w, paper_h = (float(v) for v in re.search(
        r"figure ([\d.]+)pt x ([\d.]+)pt,\s*text width ([\d.]+)pt,\s*paper ([\d.]+)pt x ([\d.]+)pt", log).groups())
    mm = 25.4 / TEX_PT_PER_IN
    assert (paper_w * mm, paper_h * mm) == (pytest.approx(160, abs=0.05), pytest.approx(90, abs=0.05))
    one_px = TEX_PT_PER_IN / SHEET_DPI
    assert abs(fig_w - SHEET_CM / 2.54 * TEX_PT_PER_IN) <= one_px  # the sheet at its natural size: 14 cm
    assert fig_w <= text_w + HFUZZ_PT and "Overfull" not in log
    assert sizes["slide"]["overfull"] == 0


def test_the_slide_shows_the_sheet_at_scale_1_inside_the_page(slide):
    _, work = slide
    sheet, page = words(work / "figure.pdf"), words(work / "slide.pdf")
    captions = [w for w in sheet if re.fullmatch(r"\d\.\d\d", w[0])]
    assert {"0.00", "0.33", "0.67", "1.00"} <= {w[0] for w in captions}  # the captions (and O in the matrices)
    assert [w[0] for w in captions].count("0.00") == 1
    out = subprocess.run(["pdfinfo", str(work / "slide.pdf")], check=True, capture_output=True, text=True).stdout
    page_w, page_h = (float(v) for v in re.search(r"Page size:\s+([\d.]+) x ([\d.]+) pts", out).groups())
    first, own = next(w for w in page if w[0] == "0.00"), next(w for w in sheet if w[0] == "0.00")
    dx, dy = first[1] - own[1], first[2] - own[2]  # where the sheet's origin lies on the page
    assert dx >= 0 and dy >= 0
    for text, x0, y0, x1, y1 in captions + [w for w in sheet if w[0] == "P(O)"]:
        twins = [w for w in page if w[0] == text and all(
            abs(a - b) <= WORD_PT_TOLERANCE for a, b in zip(w[1:], (x0 + dx, y0 + dy, x1 + dx, y1 + dy)))]
        assert twins, text  # the same word, the same size, at one translation: drawn at scale 1
        assert twins[0][3] <= page_w and twins[0][4] <= page_h, text  # inside the page


def test_no_text_on_the_lecture_sheet_is_below_7pt(slide):
    _, work = slide
    svg = next((work / "out").rglob("figure.svg"))
    sizes = [float(t.get("font-size")) * 72 / SHEET_DPI
             for t in ElementTree.parse(svg).getroot().iter("{http://www.w3.org/2000/svg}text")]
    assert sizes and min(sizes) >= MIN_TEXT_PT, sorted(set(sizes))
