"""Vector output (SVG, PDF) against the PNG: drawn by a real browser (Chromium)
and by poppler, compared on decoded pixels; structure, fonts, text, resume."""

import re
import subprocess
from xml.etree import ElementTree

import imageio.v3 as iio
import numpy as np
import pytest

from conftest import chromium, scene_dict
from projrender import errors
from projrender.batch import resume, sweep as batch_sweep
from projrender.drawing import marks, raster, target as target_mod, text
from projrender.maths import spaces
from projrender.output import document, images
from projrender.output.formats import pdf as pdf_format, svg as svg_format
from projrender.pipeline import jobs, records as frame_records, renderer, write as frame_write
from projrender.products import figure as figure_mod
from projrender.schema import config as schema

SVG_NS = {"s": "http://www.w3.org/2000/svg"}

#: A pixel "differs" when a channel is off by more than this (of 255).
DIFF_LEVEL = 24
#: Outside text boxes only antialiased edges of vector lines and discs can
#: differ (the rest is the raster's own pixels; the browser blends edge
#: coverage in sRGB): measured on the grid (320x180 panels, many coloured
#: rays) 0.40 % of pixels past DIFF_LEVEL and a mean of 0.14 / 255 for
#: Chromium; with translucency blended in sRGB by the browser 1.1 % and 0.70.
OUTSIDE_TEXT_SHARE = 0.006
OUTSIDE_TEXT_MEAN = 0.2
#: In text boxes the browser's glyph antialiasing (its own hinting, blended in
#: sRGB) differs from FreeType's coverage blended in linear light: measured
#: 18 % of pixels past DIFF_LEVEL and a mean of 14 / 255 (poppler alike).
TEXT_SHARE = 0.3
TEXT_MEAN = 18.0
#: Whole image, text included (the issue's measure): 2.4 % (Chromium) on the grid.
WHOLE_SHARE = 0.035
#: Text boxes grow by this (px) for the measure: antialiasing and the shadow.
TEXT_PAD = 2
#: The PDF is drawn by pdftoppm at its own dpi, as a viewer at 100 % shows
#: it: its images on the PNG's pixel grid (``pdf.image_box``; before, Splash
#: resampled every image a pixel wider: 2.5 % of the grid's pixels outside
#: text past DIFF_LEVEL, now 0.3 %). PDF_SUPERSAMPLE x that dpi, box-filtered
#: down in linear light, is the control that does not depend on it.
PDF_SUPERSAMPLE = 4
#: Chromium's headless window needs room beyond the page; the screenshot is cropped.
WINDOW_SLACK_PX = 200


def grid_config():
    """Four panels at 320x180: the primary camera, two observers (one sees the
    virtual eye, one the arrow towards it, drawn over rays), the ndc panel."""
    objects = [{"shape": "sphere", "radius": 0.8, "center": [0, 0, 0], "color": [0.8, 0.3, 0.2]},
               {"shape": "box", "size": [1.2, 1.2, 1.2], "center": [1.0, -0.2, -0.8], "color": [0.2, 0.6, 0.9]},
               {"shape": "box", "size": [6, 0.2, 4], "center": [0, -1.2, -0.5], "color": [0.7, 0.7, 0.7]}]
    raw = scene_dict(objects, {"eye": [0, 0.5, 4], "target": [0, 0, 0], "O": 0.3, "near": 1, "far": 8},
                     width=320, height=180, panels=["primary", "side", "top", "ndc"], layout="grid",
                     output={"vector": ["svg", "pdf"]},
                     overlay={"rays": {"grid": [6, 4], "color_by": "distance", "labels": True, "misses": True}})
    raw["scene"]["background"] = [0.05, 0.05, 0.06]
    raw["cameras"]["side"] = {"eye": [6, 2.5, 3], "target": [0, 0, 1], "fov_y": 60}
    raw["cameras"]["top"] = {"eye": [3.5, 3, -1.5], "target": [0, 0, -1], "fov_y": 40}
    return raw


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """The grid frame written (PNG, SVG, PDF): (job, frame, record, document)."""
    job = jobs.job_from_dict(grid_config(), tmp_path_factory.mktemp("grid") / "out")
    frame = renderer.render_frame(job, 0)
    record = frame_write.write_frame(job, frame)
    doc = document.frame_document(frame.vectors, (180, 320), job.config.layout, job.digest, strip=frame.strip)
    return job, frame, record, doc


def png_pixels(path) -> np.ndarray:
    return iio.imread(path)[..., :3].astype(int)


def chromium_pixels(svg_path, width: int, height: int, tmp) -> np.ndarray:
    """The SVG as Chromium draws it at 100 % (device scale 1, sRGB), placed at
    ``width`` x ``height`` CSS pixels (its viewBox, whatever its physical size), (height, width, 3)."""
    page = tmp / f"{svg_path.stem}.html"
    page.write_text('<!DOCTYPE html><html><head><style>html,body{margin:0;padding:0;overflow:hidden;'
                    f'background:#fff}}</style></head><body><img src="{svg_path.as_uri()}" '
                    f'style="display:block;width:{width}px;height:{height}px"></body></html>')
    shot = tmp / f"{svg_path.stem}.chromium.png"
    chromium(["--hide-scrollbars", "--force-device-scale-factor=1", "--force-color-profile=srgb",
              f"--screenshot={shot}", f"--window-size={width},{height + WINDOW_SLACK_PX}", page.as_uri()],
             tmp / "chromium-profile")
    pixels = iio.imread(shot)[..., :3].astype(int)
    assert pixels.shape[1] == width and pixels.shape[0] >= height
    assert (pixels[height:] == 255).all()  # below the image only the page: no offset, no scrollbar
    return pixels[:height]


def poppler_pixels(pdf_path, width: int, height: int, tmp, dpi: int = 96, k: int = 1) -> np.ndarray:
    """The PDF as poppler's pdftoppm draws it at ``k`` x ``dpi`` (the
    document's), box-filtered to the page's pixel size in linear light when
    ``k`` > 1, (height, width, 3) 8-bit sRGB."""
    out = tmp / f"{pdf_path.stem}.poppler{k}"
    subprocess.run(["pdftoppm", "-r", str(dpi * k), "-png", "-singlefile",
                    str(pdf_path), str(out)], check=True, capture_output=True, timeout=120)
    if k == 1:
        return iio.imread(f"{out}.png")[..., :3].astype(int)
    big = iio.imread(f"{out}.png")[..., :3] / 255.0
    assert big.shape[:2] == (height * k, width * k)
    linear = spaces.srgb_to_linear(big).reshape(height, k, width, k, 3).mean(axis=(1, 3))
    return np.round(spaces.linear_to_srgb(linear) * 255).astype(int)


def text_boxes(svg_path, pad: int = TEXT_PAD) -> np.ndarray:
    """(H, W) bool: the box of every <text> of the SVG (measured with the
    font and size it names), grown by ``pad``."""
    root = ElementTree.parse(svg_path).getroot()
    _, _, width, height = (int(v) for v in root.get("viewBox").split())
    inside = np.zeros((height, width), bool)
    fonts = {family: font for font, family in document.FAMILIES.items()}
    for g in root.findall("s:g", SVG_NS):
        ox, oy = (float(v) for v in re.fullmatch(r"translate\((\S+) (\S+)\)", g.get("transform")).groups())
        for t in g.findall("s:text", SVG_NS):
            x, y = ox + float(t.get("x")), oy + float(t.get("y"))
            family = t.get("font-family").split(",")[0].strip().strip('"')  # the embedded face, then fallbacks
            w, ascent, descent = text.measure(t.text, int(t.get("font-size")), fonts[family])
            inside[max(0, int(y) - ascent - pad):int(y) + descent + pad + 1,
                   max(0, int(x) - pad):int(x) + w + pad + 1] = True
    return inside


def matrix_backdrop(doc: document.Document) -> np.ndarray:
    """(H, W) bool: the largest translucent fill of the document (a label's backdrop)."""
    fills = [(p, m) for p in doc.panels for mark in p.rec.marks if isinstance(mark, marks.Patch)
             for m in mark.marks if isinstance(m, marks.Polygon)]
    p, m = max(fills, key=lambda f: np.prod(np.ptp(f[1].points, axis=0)))
    (x0, y0), (x1, y1) = m.points.min(0).astype(int), m.points.max(0).astype(int)
    inside = np.zeros((doc.height, doc.width), bool)
    inside[p.y + y0:p.y + y1, p.x + x0:p.x + x1] = True
    return inside


def agreement(drawn: np.ndarray, png: np.ndarray, text: np.ndarray) -> dict:
    """Share of pixels past DIFF_LEVEL and mean error (/255), outside and inside text, and overall."""
    err = np.abs(drawn - png)
    worst = err.max(axis=-1)
    return {"outside_share": float((worst[~text] > DIFF_LEVEL).mean()), "outside_mean": float(err[~text].mean()),
            "text_share": float((worst[text] > DIFF_LEVEL).mean()), "text_mean": float(err[text].mean()),
            "whole_share": float((worst > DIFF_LEVEL).mean())}


def within(a: dict) -> bool:
    return (a["outside_share"] <= OUTSIDE_TEXT_SHARE and a["outside_mean"] <= OUTSIDE_TEXT_MEAN
            and a["text_share"] <= TEXT_SHARE and a["text_mean"] <= TEXT_MEAN and a["whole_share"] <= WHOLE_SHARE)


# ------------------------------------------------------------------ against the PNG


@pytest.mark.browser
def test_svg_drawn_by_chromium_matches_the_png_and_srgb_blending_does_not(grid, tmp_path):
    job, frame, record, doc = grid
    png = png_pixels(job.out_dir / record["files"]["frame"])
    h, w = png.shape[:2]
    text = text_boxes(job.out_dir / record["files"]["vector"])
    assert 0.05 < text.mean() < 0.3  # the measure sees the texts
    drawn = chromium_pixels(job.out_dir / record["files"]["vector"], w, h, tmp_path)
    ours = agreement(drawn, png, text)
    assert within(ours), ours
    # the largest label backdrop (the issue: the matrix's was 42 in the browser where the PNG has 62),
    # in its margin around the glyphs' boxes
    backdrop = matrix_backdrop(doc) & ~text_boxes(job.out_dir / record["files"]["vector"], pad=0)
    assert backdrop.sum() > 100 and np.abs(drawn - png)[backdrop].max() <= 1
    # controls: the same frame with translucency as SVG opacity (blended by the browser in sRGB), and with
    # the translucent layers drawn first and the vectors over them (the order the SVG had before)
    blended = tmp_path / "blended.svg"
    blended.write_text(svg_format.render(doc, translucency="vector"))
    control_pixels = chromium_pixels(blended, w, h, tmp_path)
    control = agreement(control_pixels, png, text)
    assert not within(control) and control["outside_mean"] > 3 * ours["outside_mean"], control
    reordered = document.Document(doc.width, doc.height, [
        document.Placed(p.x, p.y, p.width, p.height, marks.Recorder(
            p.rec.base, [m for m in p.rec.marks if isinstance(m, marks.Patch)]
            + [m for m in p.rec.marks if not isinstance(m, marks.Patch)])) for p in doc.panels], doc.digest)
    wrong_order = tmp_path / "order.svg"
    wrong_order.write_text(svg_format.render(reordered))
    reordered_pixels = chromium_pixels(wrong_order, w, h, tmp_path)
    # where the order shows (the two drawings differ), ours is the PNG and the other is not
    matters = np.abs(reordered_pixels - drawn).max(axis=-1) > DIFF_LEVEL
    assert matters.sum() > 20
    ours_err = np.abs(drawn - png)[matters].mean()
    theirs_err = np.abs(reordered_pixels - png)[matters].mean()
    assert ours_err < DIFF_LEVEL < theirs_err and theirs_err > 3 * ours_err, (ours_err, theirs_err)


@pytest.mark.browser
def test_pdf_drawn_by_poppler_matches_the_png(grid, tmp_path):
    job, frame, record, doc = grid
    png = png_pixels(job.out_dir / record["files"]["frame"])
    h, w = png.shape[:2]
    text = text_boxes(job.out_dir / record["files"]["vector"])
    pdf = job.out_dir / record["files"]["vector_pdf"]
    # at the page's dpi (a viewer at 100 %), and at 4x box-filtered down: the images on the PNG's grid either way
    for k in (1, PDF_SUPERSAMPLE):
        ours = agreement(poppler_pixels(pdf, w, h, tmp_path, k=k), png, text)
        assert within(ours), (k, ours)


def two_panels(clip: bool = True) -> tuple:
    """Two black 40x30 panels side by side; the right one has a white line
    running 2 px past its left edge (the rasteriser keeps that much), over
    the left panel, which is drawn before it. Returns (document, SVG text)."""
    recs = []
    for i in range(2):
        image = np.zeros((30, 40, 3), np.float32)
        target = target_mod.Target.blank(image, np.eye(4), np.eye(4))
        rec = marks.Recorder()
        with marks.recording(rec):
            marks.record_base(image)
            if i == 1:
                raster.draw_screen_segments(target, [[20.0, 15.0]], [[-20.0, 15.0]], (1, 1, 1, 1), width=3.0)
        recs.append(rec)
    doc = document.frame_document(recs, (30, 40), "row", "d")
    return doc, svg_format.render(doc) if clip else re.sub(r' clip-path="[^"]*"', "", svg_format.render(doc))


@pytest.mark.browser
def test_each_panel_is_clipped_in_the_browser_and_the_pdf(tmp_path):
    doc, text = two_panels()
    assert doc.panels[1].rec.marks[0].x1 == pytest.approx(-2.0)  # the mark itself does spill
    svg, unclipped, pdf = tmp_path / "clip.svg", tmp_path / "noclip.svg", tmp_path / "clip.pdf"
    svg.write_text(text)
    unclipped.write_text(two_panels(clip=False)[1])
    pdf.write_bytes(pdf_format.render(doc))
    for drawn in (chromium_pixels(svg, 80, 30, tmp_path), poppler_pixels(pdf, 80, 30, tmp_path)):
        assert drawn[:, 41, :].max() == 255  # the line reaches the right panel's edge
        assert drawn[:, :40, :].max() == 0  # and not a trace of it past it
    assert chromium_pixels(unclipped, 80, 30, tmp_path)[:, 38:40, :].max() > 200  # the control spills


# ------------------------------------------------------------------ recording


def test_marks_are_recorded_in_one_list_in_drawing_order():
    image = np.zeros((40, 60, 3), np.float32)
    target = target_mod.Target.blank(image, np.eye(4), np.eye(4))
    rec = marks.Recorder()
    with marks.recording(rec):
        marks.record_base(image)
        raster.draw_screen_segments(target, [[5.0, 5.0]], [[50.0, 30.0]], (1, 0, 0, 1))
        raster.draw_screen_polygon(target, [[10, 10], [20, 10], [15, 20]], (0, 1, 0, 1))  # over the line
        raster.draw_screen_discs(target, [[30.0, 20.0]], (0, 0, 1, 1), 4.0)
        text.draw_text(image, 2, 30, "ab", (1, 1, 1), size=11, shadow=False)
    assert [type(m).__name__ for m in rec.marks] == ["Line", "Polygon", "Disc", "Text"]
    root = ElementTree.fromstring(svg_format.render(document.frame_document([rec], (40, 60), "row", "d")))
    drawn = [c.tag.split("}")[1] for c in root.find("s:g", SVG_NS)]
    assert drawn == ["image", "line", "polygon", "circle", "text"]


def test_translucent_marks_become_a_patch_of_the_rasterisers_linear_pixels():
    image = np.full((40, 60, 3), 0.2, np.float32)
    target = target_mod.Target.blank(image, np.eye(4), np.eye(4))
    rec = marks.Recorder()
    with marks.recording(rec):
        marks.record_base(image)
        raster.draw_screen_segments(target, [[0.0, 20.0]], [[60.0, 20.0]], (1, 1, 1, 1))
        text.fill_rect(image, 10, 10, 30, 30, (0, 0, 0), 0.55)  # a label backdrop over the line
        text.fill_rect(image, 25, 5, 50, 15, (1, 0, 0), 0.3)  # and one just after it: the same patch
    line, patch = rec.marks
    assert isinstance(line, marks.Line) and isinstance(patch, marks.Patch)
    assert (patch.x, patch.y, patch.mask.shape) == (10, 5, (25, 40))
    assert patch.mask[5:25, 0:20].all() and patch.mask[0:10, 15:40].all() and not patch.mask[0:5, 0:15].any()
    np.testing.assert_array_equal(patch.pixels, image[5:30, 10:50])  # exactly what the PNG has there
    assert [type(m).__name__ for m in patch.marks] == ["Polygon", "Polygon"]


# ------------------------------------------------------------------ structure, fonts, text


def test_svg_structure_text_and_embedded_fonts(grid):
    job, frame, record, doc = grid
    source = (job.out_dir / record["files"]["vector"]).read_text()
    root = ElementTree.fromstring(source)
    assert root.get("data-projrender-digest") == job.digest
    # 640 x 360 px of panels (and the label strip under them) at the default 96 dpi: 0.75 pt a pixel
    # on paper, the viewBox in pixels
    height = 360 + (frame.strip[1] if frame.strip else 0)
    assert (root.get("width"), root.get("height"), root.get("viewBox")) == \
           ("480pt", f"{height * 0.75:g}pt", f"0 0 640 {height}")
    clips = {c.get("id"): c.find("s:rect", SVG_NS) for c in root.iter("{http://www.w3.org/2000/svg}clipPath")}
    groups = root.findall("s:g", SVG_NS)
    assert len(groups) == 4 + (frame.strip is not None)
    for g in groups[:4]:
        rect = clips[re.fullmatch(r"url\(#(.+)\)", g.get("clip-path")).group(1)]
        assert [rect.get(k) for k in ("x", "y", "width", "height")] == ["0", "0", "320", "180"]
    texts = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
    assert {"primary", "side", "top", "ndc", "P(O) = clip_from_eye", "virtual eye: 1.73 behind"} <= set(texts)
    # fonts: the raster's own TTFs, as data, subset; nothing refers outside the file
    faces = re.findall(r'@font-face\{font-family:"([^"]+)";font-weight:\w+;src:url\(data:font/ttf;base64,([^)]+)\)',
                       source)
    assert {f for f, _ in faces} == {"projrender-DroidSans", "projrender-DroidSans-Bold", "projrender-DroidSansMono"}
    import base64
    for family, data in faces:
        font = {v: k for k, v in document.FAMILIES.items()}[family]
        assert len(base64.b64decode(data)) < document.font_file(font).stat().st_size / 2
    assert re.findall(r'(?:href|url\()\s*"?([a-z]+):', source) and \
        set(re.findall(r'(?:href="|url\()([a-z]+):', source)) == {"data"}
    assert "http" not in source.replace('xmlns="http://www.w3.org/2000/svg"', "").replace(
        'xmlns:xlink="http://www.w3.org/1999/xlink"', "")


def test_pdf_fonts_are_embedded_and_its_text_is_extractable(grid):
    job, frame, record, doc = grid
    path = job.out_dir / record["files"]["vector_pdf"]
    fonts = subprocess.run(["pdffonts", str(path)], check=True, capture_output=True, text=True).stdout
    rows = fonts.splitlines()[2:]
    assert len(rows) == 3 and all("DroidSans" in r for r in rows)
    assert all(re.search(r"\byes\s+yes\s+(yes|no)\s+\d+\s+\d+\s*$", r) for r in rows), fonts  # emb, sub
    text = subprocess.run(["pdftotext", str(path), "-"], check=True, capture_output=True, text=True).stdout
    for words in ("primary", "P(O) = clip_from_eye", "virtual eye: 1.73 behind", "distance", "0.6816"):
        assert words in text, words
    assert pdf_format.digest(path) == job.digest


# ------------------------------------------------------------------ config, resume, figure


def test_output_vector_takes_one_format_a_list_or_null():
    assert schema.validate(scene_dict(output={"vector": "svg"})).output.vector == ["svg"]
    assert schema.validate(scene_dict(output={"vector": ["pdf", "svg", "pdf"]})).output.vector == ["pdf", "svg"]
    assert schema.validate(scene_dict(output={"vector": None})).output.vector == []
    with pytest.raises(errors.ConfigError, match=r"output\.vector"):
        schema.validate(scene_dict(output={"vector": "eps"}))


def test_resume_checks_the_pdf(make_job):
    job = make_job(output={"vector": "pdf"})
    record = frame_write.write_frame(job, renderer.render_frame(job, 0))
    files = frame_records.frame_files(job.config, len(job.frames), 0)
    assert files["vector_pdf"] == "vector/frame_0000.pdf" and "vector" not in files
    assert resume.verify_frame(job.out_dir, files, job.digest) == record
    pdf = job.out_dir / files["vector_pdf"]
    whole = pdf.read_bytes()
    pdf.write_bytes(whole[: len(whole) // 2])  # cut short
    assert resume.verify_frame(job.out_dir, files, job.digest) is None
    pdf.write_bytes(whole.replace(job.digest.encode(), b"0" * len(job.digest)))  # another config's
    assert resume.verify_frame(job.out_dir, files, job.digest) is None


@pytest.mark.browser
def test_figure_sheet_as_svg_and_pdf_matches_its_png(make_job, tmp_path):
    # text of the size the thresholds were measured at (11 px): the glyph advances of a browser and of
    # FreeType's hinted raster part by a pixel or two over a 29-px caption
    raw = scene_dict(width=120, height=68, figure={"O": [0.0, 1.0], "vector": ["svg", "pdf"]},
                     overlay={"labels": {"min_text": "2.6pt"}})
    job = make_job(raw=raw)
    png_path = figure_mod.render_figure(job).path
    png = png_pixels(png_path)
    h, w = png.shape[:2]
    svg_path, pdf_path = png_path.with_suffix(".svg"), png_path.with_suffix(".pdf")
    digest = images.read_attributes(png_path)[figure_mod.FIGURE_KEY]
    assert ElementTree.parse(svg_path).getroot().get("data-projrender-digest") == digest
    assert pdf_format.digest(pdf_path) == digest
    texts = [t.text for t in ElementTree.parse(svg_path).getroot().iter("{http://www.w3.org/2000/svg}text")]
    assert "O = 0.00" in texts and "O = 1.00" in texts  # the captions, as text
    text = text_boxes(svg_path)
    dpi = job.config.figure.dpi  # poppler at the sheet's dpi draws it on the PNG's pixel grid
    for drawn in (chromium_pixels(svg_path, w, h, tmp_path), poppler_pixels(pdf_path, w, h, tmp_path, dpi)):
        a = agreement(drawn, png, text)
        assert a["outside_share"] <= OUTSIDE_TEXT_SHARE and a["outside_mean"] <= OUTSIDE_TEXT_MEAN, a
        assert a["text_share"] <= TEXT_SHARE and a["text_mean"] <= TEXT_MEAN, a


def test_a_missing_or_stale_figure_pdf_is_made_again(make_job):
    job = make_job(raw=scene_dict(width=48, height=32, figure={"O": [0.0, 1.0], "vector": "pdf"}))
    batch_sweep.render_sweep(job)
    pdf = job.out_dir / "figure.pdf"
    made = pdf.stat().st_mtime_ns
    batch_sweep.render_sweep(job)  # current: left alone
    assert pdf.stat().st_mtime_ns == made
    pdf.write_bytes(pdf.read_bytes()[:-20])  # cut short
    batch_sweep.render_sweep(job)
    assert pdf_format.digest(pdf) == images.read_attributes(job.out_dir / "figure.png")[figure_mod.FIGURE_KEY]
