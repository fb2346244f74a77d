"""projrender compare: thresholds, NaNs, mismatches, updates, reports."""

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from projrender import cli, io
from projrender import compare as cmp

H, W = 48, 64


def scene_like(seed=0) -> np.ndarray:
    """An 8-bit image with gradients and edges, like a render."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:H, 0:W]
    img = np.stack([x * 3, y * 4, (x + y) * 2], axis=-1).astype(np.int32) + rng.integers(0, 20, (H, W, 1))
    return np.clip(img, 5, 250).astype(np.uint8)  # room for +-1 noise


def png(path: Path, pixels) -> Path:
    io.write_png(path, np.asarray(pixels))
    return path


def run(*args):
    r = CliRunner().invoke(cli.main, ["compare", *map(str, args)])
    return r.exit_code, r.output


def test_identical_images_pass(tmp_path):
    a = png(tmp_path / "a.png", scene_like())
    b = png(tmp_path / "b.png", scene_like())
    code, out = run(a, b)
    assert code == 0 and "PASS b.png: identical" in out


def test_one_lsb_noise_passes_with_a_warning(tmp_path):
    ref = scene_like()
    noise = np.random.default_rng(1).integers(-1, 2, ref.shape)
    a = png(tmp_path / "a.png", ref)
    b = png(tmp_path / "b.png", (ref.astype(int) + noise).astype(np.uint8))
    code, out = run(a, b)
    assert code == 0 and out.startswith("WARN b.png")
    r = cmp.compare_images(a, b)
    assert r.metrics["max_error"] == pytest.approx(1 / 255, rel=1e-4) and r.metrics["fail_pixels"] == 0


def test_a_one_pixel_line_moved_by_one_pixel_fails(tmp_path):
    a_img, b_img = np.zeros((H, W, 3), np.uint8), np.zeros((H, W, 3), np.uint8)
    a_img[20, 5:60] = 255
    b_img[21, 5:60] = 255
    code, out = run(png(tmp_path / "a.png", a_img), png(tmp_path / "b.png", b_img))
    assert code == 1 and "FAIL b.png: 110 pixels" in out
    assert (tmp_path / "b.diff.png").is_file() and (tmp_path / "b.mask.png").is_file()
    mask, _ = io.read_image(tmp_path / "b.mask.png")
    assert (mask[..., 0] == 255).sum() == 110


def test_a_single_nan_pixel_fails_even_with_loose_thresholds(tmp_path):
    ref = np.random.default_rng(2).random((H, W, 3)).astype(np.float32)
    res = ref.copy()
    res[7, 9, 1] = np.nan
    io.write_exr(tmp_path / "a.exr", {"R": ref[..., 0], "G": ref[..., 1], "B": ref[..., 2]})
    io.write_exr(tmp_path / "b.exr", {"R": res[..., 0], "G": res[..., 1], "B": res[..., 2]})
    code, out = run(tmp_path / "a.exr", tmp_path / "b.exr", "--fail", "1e9", "--failpercent", "100",
                    "--allow", "100000", "--warn", "1e9")
    assert code == 1 and "1 non-finite (NaN or infinite) pixels, the first in the result at (9, 7)" in out
    res[7, 9, 1] = np.inf
    io.write_exr(tmp_path / "c.exr", {"R": res[..., 0], "G": res[..., 1], "B": res[..., 2]})
    assert run(tmp_path / "c.exr", tmp_path / "a.exr", "--fail", "1e9", "--failpercent", "100")[0] == 1


@pytest.mark.parametrize("other,message", [
    (np.zeros((H + 1, W, 3), np.uint8), "size differs: reference 64x48, result 64x49"),
    (np.zeros((H, W, 4), np.uint8), "channels differ: reference 3 (R,G,B), result 4 (R,G,B,A)"),
    (np.zeros((H, W, 3), np.uint16), "format differs: reference uint8, result uint16"),
])
def test_mismatches_are_named_and_fail(tmp_path, other, message):
    code, out = run(png(tmp_path / "a.png", scene_like()), png(tmp_path / "b.png", other))
    assert code == 1 and message in out


def test_unreadable_input_is_status_2(tmp_path):
    (tmp_path / "b.png").write_bytes(b"\x89PNG not really")
    code, out = run(png(tmp_path / "a.png", scene_like()), tmp_path / "b.png")
    assert code == 2 and "b.png: cannot" in out and "Traceback" not in out


def test_hardfail_and_allow(tmp_path):
    ref = scene_like()
    res = ref.copy()
    res[3, 3, 0] += 128  # one pixel far off
    res[4, 4, 1] += 3
    res[5, 5, 2] += 3
    a, b = png(tmp_path / "a.png", ref), png(tmp_path / "b.png", res)
    assert run(a, b)[0] == 1
    assert run(a, b, "--allow", "3")[0] == 0
    assert run(a, b, "--allow", "2")[0] == 1
    assert run(a, b, "--failpercent", "100")[0] == 0
    assert run(a, b, "--failpercent", "100", "--hardfail", "0.4")[0] == 1


def make_folders(tmp_path):
    ref, res = tmp_path / "ref", tmp_path / "res"
    for sub in (ref / "frames", res / "frames"):
        sub.mkdir(parents=True)
    for name in ("same.png", "moved.png"):
        png(ref / "frames" / name, scene_like())
    png(res / "frames" / "same.png", scene_like())
    moved = scene_like()
    moved[10:12] = 255
    png(res / "frames" / "moved.png", moved)
    png(res / "frames" / "new.png", scene_like(3))  # no reference yet
    return ref, res


def test_folders_missing_references_fail(tmp_path):
    ref, res = make_folders(tmp_path)
    code, out = run(ref, res)
    assert code == 1
    assert "FAIL frames/new.png: missing reference" in out and "FAIL frames/moved.png" in out
    assert "PASS frames/same.png" in out
    (res / "frames" / "same.png").unlink()
    code, out = run(ref, res)
    assert "FAIL frames/same.png: missing result" in out


def test_update_rewrites_only_what_failed(tmp_path):
    ref, res = make_folders(tmp_path)
    same_before = (ref / "frames" / "same.png").stat().st_mtime_ns
    code, out = run(ref, res, "--update")
    assert code == 0
    changed = [line for line in out.splitlines() if line.startswith(("added", "updated"))]
    assert len(changed) == 2
    assert any("added" in c and "new.png" in c for c in changed)
    assert any("updated" in c and "moved.png" in c for c in changed)
    assert (ref / "frames" / "same.png").stat().st_mtime_ns == same_before
    assert run(ref, res)[0] == 0


def test_report_lists_failures_first(tmp_path):
    ref, res = make_folders(tmp_path)
    code, out = run(ref, res, "--report", tmp_path / "report")
    assert code == 1
    page = (tmp_path / "report" / "index.html").read_text()
    assert page.index("moved.png") < page.index("same.png") and page.index("new.png") < page.index("same.png")
    assert "difference" in page and (tmp_path / "report" / "diff" / "frames__moved.diff.png").is_file()
    summary = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert summary["failed"] and summary["counts"] == {"fail": 2, "pass": 1}
    statuses = {r["name"]: r["status"] for r in summary["results"]}
    assert statuses == {"frames/moved.png": "fail", "frames/new.png": "fail", "frames/same.png": "pass"}
    # the images the page shows exist
    for src in __import__("re").findall(r"src='(img/[^']+)'", page):
        assert (tmp_path / "report" / src).is_file()
