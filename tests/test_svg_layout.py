"""No two texts overlap in the SVG either, measured from the browser's own layout.

The renderer's layout records say where it put each text (tests/test_labels.py);
this checks what a reader of the SVG gets: every example config's last frame,
written as SVG, is laid out by the real Chromium, which reports the box of
every <text> (getBoundingClientRect, after its own font shaping); within a
panel no two boxes may overlap by more than BROWSER_SLACK_PX.
"""

import html
import json
import re
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, chromium
from projrender.pipeline import jobs, renderer, write as frame_write

CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
SIZES = [(320, 180), (640, 360), (1920, 1080)]
#: Chromium's text boxes are the font's line boxes (ascent to descent of the
#: whole font), which reach past the glyphs the renderer measures; boxes may
#: touch or overlap by this much (px) without a visible collision.
BROWSER_SLACK_PX = 2.0

#: The page's script: each panel group's <text> boxes, in page pixels, as JSON in <pre id="boxes">.
SCRIPT = """<script>
const out = [...document.querySelectorAll('g.panel')].map(g =>
  [...g.querySelectorAll('text')].map(t => { const r = t.getBoundingClientRect();
    return [t.textContent, r.left, r.top, r.right, r.bottom]; }));
const pre = document.createElement('pre'); pre.id = 'boxes'; pre.textContent = JSON.stringify(out);
document.body.appendChild(pre);
</script>"""


def browser_boxes(svg: Path, tmp: Path) -> list:
    """Per panel, [text, left, top, right, bottom] of every <text>, as Chromium lays them out."""
    page = tmp / "layout.html"
    page.write_text("<!DOCTYPE html><html><head><style>html,body{margin:0}</style></head><body>"
                    + re.sub(r"^<\?xml[^>]*>", "", svg.read_text()) + SCRIPT + "</body></html>")
    dom = chromium(["--dump-dom", page.as_uri()], tmp / "profile").stdout
    found = re.search(r'<pre id="boxes">(.*?)</pre>', dom, re.S)
    assert found, "the page's script did not run"
    return json.loads(html.unescape(found.group(1)))


def overlap(a, b) -> float:
    """The smaller of the two overlaps (x, y) of boxes a and b, in px (<= 0: apart)."""
    return min(min(a[3], b[3]) - max(a[1], b[1]), min(a[4], b[4]) - max(a[2], b[2]))


@pytest.mark.browser
@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_no_two_texts_overlap_in_the_browsers_layout_of_the_svg(path, size, tmp_path):
    w, h = size
    raw = yaml.safe_load(path.read_text())
    raw["image"] = {"width": w, "height": h, "samples": 1}
    raw.setdefault("sweep", {})["frames"] = 2
    raw.setdefault("output", {}).update(vector=["svg"], aovs=[], animation=[])
    raw.pop("figure", None)
    job = jobs.job_from_dict(raw, tmp_path / "out", base_dir=ROOT)
    frame = renderer.render_frame(job, 1)
    record = frame_write.write_frame(job, frame)
    panels = browser_boxes(job.out_dir / record["files"]["vector"], tmp_path)
    # a group per panel, and one for the label strip under them when the plan made one
    assert len(panels) == len(job.config.panels) + (frame.strip is not None) and any(panels)
    for boxes in panels:
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                assert overlap(a, b) <= BROWSER_SLACK_PX, f"{path.stem} at {w}x{h}: {a[0]!r} and {b[0]!r} overlap"


@pytest.mark.browser
def test_the_browser_measure_sees_an_overlap(tmp_path):
    """Control: two texts drawn 4 px apart in one panel are caught."""
    svg = tmp_path / "two.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="200" height="60"><g class="panel">'
                   '<text x="10" y="30" font-size="16">overlapping</text>'
                   '<text x="14" y="34" font-size="16">labels</text></g></svg>')
    (boxes,) = browser_boxes(svg, tmp_path)
    assert len(boxes) == 2 and overlap(*boxes) > BROWSER_SLACK_PX
