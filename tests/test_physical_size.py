"""Physical units end to end: vector pages have the size the config states,
pdftoppm at the stated dpi reproduces the PNG's pixel grid, and lengths in pt
are that size on paper. Every expectation is worked out here from the config
(72 pt to the inch, 2.54 cm to the inch), not with the code's converters."""

import json
import logging
import re
import subprocess
from xml.etree import ElementTree

import imageio.v3 as iio
import pytest

from conftest import scene_dict
from projrender.batch import sweep as batch_sweep
from projrender.pipeline import renderer

SVG = "{http://www.w3.org/2000/svg}"
#: pdfinfo prints the page size to 0.01 pt; fpdf2 writes it to 0.01 pt.
PAGE_PT_TOLERANCE = 0.011
#: Recorded widths are floats worked out from a length: equal to this.
WIDTH_TOLERANCE = 1e-9


def svg_size(path) -> tuple[float, float, list[int]]:
    root = ElementTree.parse(path).getroot()
    w, h = (float(re.fullmatch(r"([\d.]+)pt", root.get(k)).group(1)) for k in ("width", "height"))
    return w, h, [int(v) for v in root.get("viewBox").split()]


def pdf_page_pt(path) -> tuple[float, float]:
    out = subprocess.run(["pdfinfo", str(path)], check=True, capture_output=True, text=True, timeout=60).stdout
    w, h = re.search(r"Page size:\s+([\d.]+) x ([\d.]+) pts", out).groups()
    return float(w), float(h)


def pdftoppm_shape(path, dpi: int, tmp) -> tuple[int, int]:
    out = tmp / f"{path.stem}-ppm"
    subprocess.run(["pdftoppm", "-r", str(dpi), "-png", "-singlefile", str(path), str(out)],
                   check=True, capture_output=True, timeout=120)
    return iio.imread(f"{out}.png").shape[:2]


def font_sizes(svg_path) -> list[float]:
    """The font-size (viewBox px) of every text of an SVG."""
    return [float(t.get("font-size")) for t in ElementTree.parse(svg_path).getroot().iter(f"{SVG}text")]


def stroke_widths(svg_path) -> set[float]:
    return {float(e.get("stroke-width")) for e in ElementTree.parse(svg_path).getroot().iter(f"{SVG}line")}


@pytest.mark.parametrize("dpi", [None, 144])
def test_frame_pages_are_image_size_at_its_dpi(make_job, tmp_path, dpi):
    image = {"width": 240, "height": 136, "samples": 1} | ({"dpi": dpi} if dpi else {})
    raw = scene_dict(output={"vector": ["svg", "pdf"]}, overlay={"labels": {"matrix": False}})  # no label strip
    raw["image"] = image
    job = make_job(raw=raw)
    batch_sweep.render_sweep(job)
    frames = job.out_dir / "vector"  # the frames' pages
    at = dpi or 96  # the default: a pixel is a CSS pixel
    w, h, box = svg_size(frames / "frame_0000.svg")
    assert box == [0, 0, 240, 136]
    assert w == pytest.approx(240 * 72 / at) and h == pytest.approx(136 * 72 / at)
    pw, ph = pdf_page_pt(frames / "frame_0000.pdf")
    assert abs(pw - 240 * 72 / at) <= PAGE_PT_TOLERANCE and abs(ph - 136 * 72 / at) <= PAGE_PT_TOLERANCE
    assert pdftoppm_shape(frames / "frame_0000.pdf", at, tmp_path) == (136, 240)  # the PNG's grid


def test_a_figure_of_14_cm_at_300_dpi_is_14_cm_and_its_text_is_in_points(make_job, tmp_path):
    raw = scene_dict(width=160, height=90, figure={"O": [0.0, 0.5, 1.0, 0.25], "width": "14cm", "dpi": 300,
                                                   "caption_size": "11pt", "vector": ["svg", "pdf"]})
    job = make_job(raw=raw)
    batch_sweep.render_sweep(job)
    png = iio.imread(job.out_dir / "figure.png")
    width_px = round(14 / 2.54 * 300)  # 1654 px
    assert png.shape[1] == width_px
    w, h, box = svg_size(job.out_dir / "figure.svg")
    assert box[2:] == [png.shape[1], png.shape[0]]
    assert w == pytest.approx(width_px * 72 / 300) and abs(w - 14 / 2.54 * 72) < 72 / 300  # 14 cm, to a pixel
    pw, ph = pdf_page_pt(job.out_dir / "figure.pdf")
    assert abs(pw - w) <= PAGE_PT_TOLERANCE and abs(ph - h) <= PAGE_PT_TOLERANCE
    assert pdftoppm_shape(job.out_dir / "figure.pdf", 300, tmp_path) == png.shape[:2]
    captions = [float(t.get("font-size")) for t in ElementTree.parse(job.out_dir / "figure.svg").getroot()
                .iter(f"{SVG}text") if t.text and t.text.startswith("O = ")]
    assert captions and set(captions) == {round(11 * 300 / 72)}  # 11 pt at 300 dpi: 45.8 -> 46 px


def test_line_widths_and_markers_given_in_points_are_points_at_the_frame_dpi(make_job):
    def drawn(dpi):
        raw = scene_dict(width=200, height=120, panels=["primary", "observer"],
                         overlay={"rays": {"grid": [3, 2], "width": "1pt", "marker_radius": "2pt"}})
        raw["image"]["dpi"] = dpi
        raw["cameras"]["observer"] = {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50}
        job = make_job(raw=raw)
        frame = renderer.render_config(job, job.frames[0], 0, record=True)
        marks = [m for rec in frame.vectors for m in rec.marks]
        return ({m.width for m in marks if type(m).__name__ == "Line"},
                {m.radius for m in marks if type(m).__name__ == "Disc"})

    for dpi in (96, 192):
        widths, radii = drawn(dpi)
        assert any(abs(w - 1 * dpi / 72) <= WIDTH_TOLERANCE for w in widths), (dpi, sorted(widths))
        assert any(abs(r - 2 * dpi / 72) <= WIDTH_TOLERANCE for r in radii), (dpi, sorted(radii))


def test_figure_cells_keep_the_physical_line_width_of_the_frame(make_job):
    # a width in px is px of a frame at image.dpi (96): 1.5 px = 1.125 pt, which is 4.6875 px at 300 dpi
    raw = scene_dict(width=160, height=90, panels=["primary", "observer"], figure={
        "O": [0.0, 1.0], "width": "12cm", "dpi": 300, "vector": "svg"}, overlay={"view_volume": {"width": 1.5}})
    raw["cameras"]["observer"] = {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50}
    job = make_job(raw=raw)
    batch_sweep.render_sweep(job)
    assert any(abs(w - 1.5 * 300 / 96) < 1e-3 for w in stroke_widths(job.out_dir / "figure.svg"))


def four_up(tmp_path, width):
    """The lecture sheet: four values of O, a primary and an observer panel, rays and labels on."""
    raw = scene_dict(width=480, height=270, panels=["primary", "observer"],
                     objects=[{"shape": "box", "size": [1, 1, 1], "center": [0, 0, 0], "color": [0.8, 0.3, 0.2]},
                              {"shape": "sphere", "radius": 0.5, "center": [1.2, 0, -1], "color": [0.2, 0.6, 0.9]}],
                     figure={"O": [0.0, 0.33, 0.67, 1.0], "width": width, "dpi": 300, "vector": "svg"},
                     overlay={"rays": {"grid": [4, 3]}})
    raw["cameras"]["observer"] = {"eye": [7, 4, 5], "target": [0, 0, -1], "fov_y": 50}
    from projrender.pipeline.jobs import job_from_dict
    return job_from_dict(raw, tmp_path / "out")


def test_a_4up_sheet_14_cm_wide_has_no_text_under_7pt_by_default(tmp_path, caplog):
    job = four_up(tmp_path, "14cm")
    with caplog.at_level(logging.WARNING, logger="projrender"):
        batch_sweep.render_sweep(job)
    assert not [r for r in caplog.records if "below the readable" in r.getMessage()]
    record = json.loads((job.out_dir / "manifest.json").read_text())["figure"]
    assert record["small_text"] == []
    sizes = font_sizes(job.out_dir / "figure.svg")
    assert sizes and min(sizes) * 72 / 300 >= 7  # never below 7 pt


def test_a_16_9_frame_full_screen_has_no_text_under_7pt(make_job):
    # four 960x540 panels in a grid: a 1920x1080 frame, every kind of text (titles, matrix, legend, the
    # virtual eye's label, ray labels)
    raw = scene_dict(width=960, height=540, panels=["primary", "observer", "side", "ndc"], layout="grid",
                     output={"vector": "svg"},
                     overlay={"rays": {"grid": [3, 2], "labels": True, "color_by": "distance"}})
    raw["cameras"]["observer"] = {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50}
    raw["cameras"]["side"] = {"eye": [8, 1, 0], "target": [0, 0, 0], "fov_y": 50}
    job = make_job(raw=raw)
    batch_sweep.render_sweep(job)
    root = ElementTree.parse(job.out_dir / "vector" / "frame_0000.svg").getroot()
    assert [int(v) for v in root.get("viewBox").split()][2:] == [1920, 1080]
    sizes = font_sizes(job.out_dir / "vector" / "frame_0000.svg")
    assert len(sizes) > 20 and min(sizes) * 72 / 96 >= 7


def test_a_sheet_too_small_for_7pt_says_so_once_per_text_and_records_it(tmp_path, caplog):
    job = four_up(tmp_path, "5cm")
    with caplog.at_level(logging.WARNING, logger="projrender"):
        batch_sweep.render_sweep(job)
    lines = [r.getMessage() for r in caplog.records if "below the readable" in r.getMessage()]
    record = json.loads((job.out_dir / "manifest.json").read_text())["figure"]
    assert record["small_text"], record
    assert len(lines) == len(record["small_text"])  # one warning line per text
    for small, line in zip(record["small_text"], lines):
        assert small["pt"] < 7 and small["pt"] == pytest.approx(small["px"] * 72 / 300, abs=0.01)
        assert line.startswith(f"figure: {small['what']} drawn at {small['px']} px ({small['pt']:.1f} pt)")
