"""projrender compare: thresholds, NaNs, mismatches, updates, reports."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import scene_dict, tree_state

from projrender.apps import cli, comparison as cmp
from projrender.batch import local
from projrender.output import atomic, images

H, W = 48, 64


def scene_like(seed=0) -> np.ndarray:
    """An 8-bit image with gradients and edges, like a render."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:H, 0:W]
    img = np.stack([x * 3, y * 4, (x + y) * 2], axis=-1).astype(np.int32) + rng.integers(0, 20, (H, W, 1))
    return np.clip(img, 5, 250).astype(np.uint8)  # room for +-1 noise


def png(path: Path, pixels) -> Path:
    images.write_png(path, np.asarray(pixels))
    return path


def files(folder: Path) -> list[str]:
    """Every file under folder, as relative paths."""
    return sorted(p.relative_to(folder).as_posix() for p in Path(folder).rglob("*") if p.is_file())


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
    a, b = png(tmp_path / "a.png", a_img), png(tmp_path / "b.png", b_img)
    code, out = run(a, b, "--report", tmp_path / "report")
    assert code == 1 and "FAIL b.png: 110 pixels" in out
    diff = tmp_path / "report" / "diff"
    assert (diff / "b.diff.png").is_file() and (diff / "b.mask.png").is_file()
    mask, _ = images.read_image(diff / "b.mask.png")
    assert (mask[..., 0] == 255).sum() == 110


def test_a_single_nan_pixel_fails_even_with_loose_thresholds(tmp_path):
    ref = np.random.default_rng(2).random((H, W, 3)).astype(np.float32)
    res = ref.copy()
    res[7, 9, 1] = np.nan
    images.write_exr(tmp_path / "a.exr", {"R": ref[..., 0], "G": ref[..., 1], "B": ref[..., 2]})
    images.write_exr(tmp_path / "b.exr", {"R": res[..., 0], "G": res[..., 1], "B": res[..., 2]})
    code, out = run(tmp_path / "a.exr", tmp_path / "b.exr", "--fail", "1e9", "--failpercent", "100",
                    "--allow", "100000", "--warn", "1e9")
    assert code == 1 and "1 non-finite (NaN or infinite) pixels, the first in the result at (9, 7)" in out
    res[7, 9, 1] = np.inf
    images.write_exr(tmp_path / "c.exr", {"R": res[..., 0], "G": res[..., 1], "B": res[..., 2]})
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


def test_update_makes_the_references_equal_to_the_results(tmp_path):
    ref, res = make_folders(tmp_path)
    png(ref / "frames" / "cut" / "gone.png", scene_like(4))  # a frame the sweep no longer renders
    same_before = (ref / "frames" / "same.png").stat().st_mtime_ns
    code, out = run(ref, res, "--update")
    assert code == 0
    changed = [line for line in out.splitlines() if line.startswith(("added", "updated", "removed"))]
    assert len(changed) == 3
    assert any(c.startswith("added: ") and "new.png" in c for c in changed)
    assert any(c.startswith("updated: ") and "moved.png" in c for c in changed)
    assert any(c.startswith("removed: ") and "gone.png" in c for c in changed)
    assert (ref / "frames" / "same.png").stat().st_mtime_ns == same_before
    assert not (ref / "frames" / "cut").exists()  # the folder it left empty went too
    assert files(ref) == files(res)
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


# ------------------------------------------------ nothing lands in the compared folders


def test_without_report_nothing_is_written(tmp_path):
    ref, res = make_folders(tmp_path)
    before = files(tmp_path)
    code, out = run(ref, res)
    assert code == 1 and "FAIL frames/moved.png" in out and "diff:" not in out
    assert files(tmp_path) == before
    # so a second comparison sees the same images, and an update copies no artefact
    assert run(ref, res)[1] == out
    run(ref, res, "--update")
    assert files(ref) == files(res)


def test_difference_images_go_under_the_report_only(tmp_path):
    ref, res = make_folders(tmp_path)
    ref_files, res_files = files(ref), files(res)
    code, out = run(ref, res, "--report", tmp_path / "report")
    assert code == 1 and files(ref) == ref_files and files(res) == res_files
    assert "frames__moved.diff.png" in files(tmp_path / "report" / "diff")


@pytest.mark.parametrize("inside", ["res", "ref"])
def test_report_inside_a_compared_folder_is_refused(tmp_path, inside):
    ref, res = make_folders(tmp_path)
    before = files(tmp_path)
    code, out = run(ref, res, "--report", tmp_path / inside / "report")
    assert code == 2 and out.startswith(f"error: --report {tmp_path / inside / 'report'}: is inside the compared")
    assert files(tmp_path) == before


# ------------------------------------------------ updates never take NaN


def exr(path: Path, rgb: np.ndarray, **more) -> Path:
    images.write_exr(path, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2], **more})
    return path


def test_update_refuses_a_result_with_nan(tmp_path):
    rgb = np.random.default_rng(5).random((H, W, 3)).astype(np.float32)
    (tmp_path / "ref").mkdir()
    (tmp_path / "res").mkdir()
    exr(tmp_path / "ref" / "a.exr", rgb)
    bad = rgb.copy()
    bad[1, 2, 0] = np.nan
    bad[3, 4, 2] = np.inf
    exr(tmp_path / "res" / "a.exr", bad)
    exr(tmp_path / "res" / "b.exr", bad)  # no reference yet: not added either
    ref_bytes = (tmp_path / "ref" / "a.exr").read_bytes()
    code, out = run(tmp_path / "ref", tmp_path / "res", "--update")
    assert code == 1
    assert "FAIL a.exr: result has 2 non-finite pixels; not used as a reference" in out
    assert "FAIL b.exr: result has 2 non-finite pixels; not used as a reference" in out
    assert (tmp_path / "ref" / "a.exr").read_bytes() == ref_bytes
    assert files(tmp_path / "ref") == ["a.exr"]
    # a NaN reference is replaced by a finite result
    exr(tmp_path / "res" / "a.exr", rgb)
    exr(tmp_path / "ref" / "a.exr", bad)
    (tmp_path / "res" / "b.exr").unlink()
    assert run(tmp_path / "ref", tmp_path / "res", "--update")[0] == 0
    assert run(tmp_path / "ref", tmp_path / "res")[0] == 0


# ------------------------------------------------ atomic writes


def failing_rename(monkeypatch, names):
    """Make os.replace fail (as a crash between write and rename would) for these file names."""
    real = os.replace

    def replace(src, dst):
        if Path(dst).name in names:
            raise OSError("simulated crash before the rename")
        real(src, dst)
    monkeypatch.setattr(os, "replace", replace)


def test_reference_update_is_atomic(tmp_path, monkeypatch):
    """A failure while the new set is put in place leaves the old set, whole,
    and no temporary beside it."""
    from projrender.output import staging

    ref, res = make_folders(tmp_path)
    before = tree_state(ref)

    def crash(new, final):
        raise OSError(5, "simulated crash before the swap")
    monkeypatch.setattr(staging, "swap_in", crash)
    with pytest.raises(cmp.CannotUpdate, match="simulated crash before the swap.*nothing was changed"):
        cmp.compare_paths(ref, res, update=True)
    assert tree_state(ref) == before
    assert not [p for p in ref.parent.iterdir() if atomic.TMP_MARKER in p.name]


def test_report_files_are_written_atomically(tmp_path, monkeypatch):
    ref, res = make_folders(tmp_path)
    report = cmp.compare_paths(ref, res)
    folder = tmp_path / "report"
    folder.mkdir()
    for name in ("index.html", "summary.json"):
        (folder / name).write_text("the previous report")
    failing_rename(monkeypatch, {"index.html", "summary.json"})
    with pytest.raises(OSError, match="simulated"):
        cmp.write_report(report, folder, cmp.Thresholds())
    assert (folder / "index.html").read_text() == "the previous report"
    assert (folder / "summary.json").read_text() == "the previous report"
    assert not [f for f in files(folder) if atomic.TMP_MARKER in f]


# ------------------------------------------------ sizes from the headers

#: A decode of the 20000x20000 image needs 400 MB (8-bit) to 1.6 GB (float);
#: reading two headers needs next to nothing.
HEADER_CHECK_MAX_MB = 100
BIG = 20000


def test_a_huge_image_is_rejected_from_its_header(tmp_path):
    import subprocess
    import sys

    import OpenImageIO as oiio

    big = tmp_path / "big.png"
    spec = oiio.ImageSpec(BIG, BIG, 1, oiio.UINT8)
    spec.attribute("png:compressionLevel", 1)
    spec.attribute("png:filter", 8)  # no row filter: fastest on zeros
    out = oiio.ImageOutput.create("png")
    assert out.open(str(big), spec)
    rows = np.zeros((2000, BIG, 1), np.uint8)
    for y in range(0, BIG, len(rows)):
        assert out.write_scanlines(y, y + len(rows), 0, rows)
    out.close()
    small = png(tmp_path / "small.png", np.zeros((18, 32, 1), np.uint8))
    script = (
        "import resource, sys\n"
        "from projrender.apps import comparison as compare\n"
        "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "r = compare.compare_images(sys.argv[1], sys.argv[2])\n"
        "after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "print(r.status, r.message)\n"
        "print((after - before) / 1024)\n")
    for a, b in ((small, big), (big, small)):
        p = subprocess.run([sys.executable, "-c", script, str(a), str(b)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        verdict, grown_mb = p.stdout.splitlines()
        assert verdict.startswith("fail size differs:")
        assert float(grown_mb) < HEADER_CHECK_MAX_MB


# ------------------------------------------------ EXR channels by name, depth previews


def aov_pair(tmp_path):
    rgb = np.full((H, W, 3), 0.25, np.float32)
    z = np.linspace(1.0, 9.0, H * W, dtype=np.float32).reshape(H, W)
    a = np.ones((H, W), np.float32)
    ref = exr(tmp_path / "ref.exr", rgb, A=a, Z=z)
    z2 = z.copy()
    z2[5, 6] = 12.0  # the farthest depth of both
    res = exr(tmp_path / "res.exr", rgb, A=a, Z=z2)
    return ref, res


def test_exr_channels_are_named(tmp_path):
    ref, res = aov_pair(tmp_path)
    r = cmp.compare_images(ref, res)
    assert r.status == "fail" and "at (6, 5) channel Z" in r.message
    assert r.metrics["max_channel"] == "Z"
    bad = np.full((H, W, 3), 0.25, np.float32)
    out = exr(tmp_path / "nan.exr", bad, A=np.ones((H, W), np.float32),
              Z=np.where(np.arange(W) == 3, np.nan, 1.0).astype(np.float32)[None].repeat(H, 0))
    r = cmp.compare_images(ref, out)
    assert "the first in the result at (3, 0), channel Z" in r.message


def test_depth_is_previewed_in_false_colour_with_its_range(tmp_path):
    ref, res = aov_pair(tmp_path)
    code, out = run(ref, res, "--report", tmp_path / "report")
    assert code == 1
    page = (tmp_path / "report" / "index.html").read_text()
    assert "reference Z: 1 to 12 (magma)" in page and "result Z: 1 to 12 (magma)" in page
    depth = sorted((tmp_path / "report" / "img").glob("*.reference-depth.png"))
    assert len(depth) == 1
    pixels, _ = images.read_image(depth[0])
    assert not (pixels[..., 0] == pixels[..., 1]).all()  # a colour map, not grey
    assert pixels[0, 0].sum() < pixels[-1, -1].sum()  # near (1) dark, far (9 of 12) bright
    # a single float channel is shown the same way, in place of a grey picture
    z = np.linspace(0.0, 2.0, H * W, dtype=np.float32).reshape(H, W)
    images.write_exr(tmp_path / "z1.exr", {"Y": z})
    images.write_exr(tmp_path / "z2.exr", {"Y": z + 0.5})
    run(tmp_path / "z1.exr", tmp_path / "z2.exr", "--report", tmp_path / "report1")
    page = (tmp_path / "report1" / "index.html").read_text()
    assert "reference Y: 0 to 2.5 (magma)" in page and "alt='reference'" not in page


# ------------------------------------------------ PSNR and strict JSON


def strict_loads(text: str):
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def test_identical_psnr_is_inf_and_the_summary_is_strict_json(tmp_path):
    a = png(tmp_path / "a.png", scene_like())
    b = png(tmp_path / "b.png", scene_like())
    code, out = run(a, b, "--report", tmp_path / "report")
    assert code == 0 and "psnr inf" in out
    summary = strict_loads((tmp_path / "report" / "summary.json").read_text())
    assert summary["results"][0]["metrics"]["psnr"] == "inf"
    assert summary["thresholds"]["hardfail"] == "inf"
    assert cmp.compare_images(a, b).metrics["psnr"] == float("inf")


# ------------------------------------------------ -q


def test_quiet_prints_failures_only(tmp_path):
    ref, res = make_folders(tmp_path)
    assert run(ref / "frames" / "same.png", res / "frames" / "same.png", "-q") == (0, "")
    code, out = run(ref, res, "-q", "--report", tmp_path / "report")
    assert code == 1
    lines = out.splitlines()
    assert lines[:-1] == [line for line in lines[:-1] if line.startswith("FAIL ")] and len(lines) == 3
    assert lines[-1] == "3 images: 2 fail, 1 pass"


# ------------------------------------------------ --report checked first


@pytest.mark.parametrize("where", ["/proc/projrender-report", "file/report", "file"])
def test_an_unwritable_report_folder_is_refused_before_comparing(tmp_path, where):
    (tmp_path / "file").write_text("not a folder")
    target = Path(where) if where.startswith("/") else tmp_path / where
    before = files(tmp_path)
    # the result does not exist: the report folder is checked before that is found
    code, out = run(png(tmp_path / "a.png", scene_like()), tmp_path / "missing.png", "--report", target)
    assert code == 2 and len(out.splitlines()) == 1 and out.startswith(f"error: --report {target}: ")
    assert "Traceback" not in out and files(tmp_path) == sorted(before + ["a.png"])


# ------------------------------------------------ no NaN frame is written


def test_a_nan_in_a_panel_stops_the_frame_before_any_file(make_job, tmp_path, monkeypatch):
    from projrender import errors
    from projrender.pipeline import renderer
    from projrender.pipeline import write as frame_write

    job = make_job()
    frame = renderer.render_frame(job, 0)
    frame.panels["primary"][3, 4, 1] = np.nan
    frame.panels["primary"][5, 6] = np.inf
    with pytest.raises(errors.NonFiniteColour,
                       match=r"^frame 0, panel primary: 2 non-finite pixels \(NaN or inf\) in the colour buffer$"):
        frame_write.write_frame(job, frame)
    assert not job.out_dir.exists() or files(job.out_dir) == []
    # the command says so in one line, status 1
    monkeypatch.setattr(local, "render_frame", lambda job, k, timings=None: frame)  # what the render loop calls
    (tmp_path / "c.yaml").write_text(json.dumps(scene_dict()))
    r = CliRunner().invoke(cli.main, ["render", str(tmp_path / "c.yaml"), "--out", str(tmp_path / "o"), "-q"])
    assert r.exit_code == 1 and r.output.strip().splitlines()[-1] == (
        "error: frame 0, panel primary: 2 non-finite pixels (NaN or inf) in the colour buffer")
    assert not list((tmp_path / "o").rglob("*.png"))
