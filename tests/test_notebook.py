"""Results in a real notebook: a notebook built with nbformat and executed by
nbclient in an IPython kernel of this interpreter shows a frame and its crops
as pictures, whatever is computed from a frame as text, and a render as a
few lines; no cell prints a formatter's traceback."""

import base64
import json
import os
import re
import sys

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

import projrender
from projrender.apps.api import FrameImage
from projrender.output import images

from conftest import ROOT, scene_dict

#: The kernelspec the notebook runs in, written for each test: this
#: interpreter (the venv's), whatever kernels the machine has installed.
KERNEL_NAME = "projrender-test"
#: Seconds a cell may take (the first imports projrender and renders a frame).
CELL_TIMEOUT = 120
#: At most this many lines in a render result's text repr (the issue: a few
#: lines, not the manifest's 12-18 K characters), and this many characters
#: in its HTML besides the embedded video.
MAX_REPR_LINES = 10
MAX_HTML_TEXT = 1000
#: A tiny sweep of two frames with an MP4, so the render result has a video to show.
CONFIG = scene_dict(width=64, height=36, frames=2, output={"animation": ["mp4"]},
                    vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}})

#: The notebook's cells after the setup cell, by the name the test checks them by.
CELLS = {
    "frame": "image = projrender.frame(config, 1)\nimage",
    "mean": "image.mean()",
    "channel": "image[..., 0]",
    "mean_axis": "image.mean(axis=2)",
    "arithmetic": "image.astype(int) - image + 100",
    "crop": "image[10:20, 10:20]",
    "render": "result = projrender.render(config, out)\nresult",
}


def kernelspec(folder):
    """A Jupyter data folder holding KERNEL_NAME: IPython's kernel on sys.executable."""
    spec = folder / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "projrender tests", "language": "python"}))
    return folder


def run_notebook(tmp_path, monkeypatch) -> dict:
    """Build the notebook (a setup cell, then CELLS), execute it in a fresh
    kernel with projrender imported from this checkout, and return each named
    cell's outputs ("setup": the kernel's interpreter and projrender's file)."""
    monkeypatch.setenv("JUPYTER_PATH", str(kernelspec(tmp_path / "jupyter")))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")  # jupyter_core's paths of the future, and no warning
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    setup = (f"import sys\nimport projrender\nconfig = {CONFIG!r}\nout = {str(tmp_path / 'out')!r}\n"
             "print(sys.executable, projrender.__file__)")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(setup)] + [nbformat.v4.new_code_cell(src) for src in CELLS.values()]
    nb.metadata["kernelspec"] = {"name": KERNEL_NAME, "display_name": "projrender tests", "language": "python"}
    NotebookClient(nb, kernel_name=KERNEL_NAME, timeout=CELL_TIMEOUT, allow_errors=True,
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    nbformat.validate(nb)
    for cell in nb.cells:
        for output in cell.outputs:  # no cell raised, no formatter printed a traceback
            assert output.output_type != "error", (cell.source, output.ename, output.evalue)
            assert not (output.output_type == "stream" and "Traceback" in output.text), (cell.source, output.text)
    return {name: cell.outputs for name, cell in zip(["setup", *CELLS], nb.cells)}


def shown(outputs) -> dict:
    """The data of a cell's result (its execute_result): mime type -> content."""
    (result,) = [o for o in outputs if o.output_type == "execute_result"]
    return result.data


def decoded_png(data: dict, tmp_path):
    """The pixels of a result's image/png."""
    path = tmp_path / "shown.png"
    path.write_bytes(base64.b64decode(data["image/png"]))
    return images.read_image(path)[0]


@pytest.mark.slow  # a kernel process that imports projrender and renders: about 5 s
def test_a_notebook_shows_frames_as_pictures_and_what_is_computed_from_them_as_text(tmp_path, monkeypatch):
    outputs = run_notebook(tmp_path, monkeypatch)
    (setup,) = outputs["setup"]
    assert setup.text.split() == [sys.executable, str(ROOT / "projrender" / "__init__.py")]
    expected = np.asarray(projrender.frame(CONFIG, 1))
    assert len(np.unique(expected[10:20, 10:20])) > 1  # the crop holds an edge of the sphere, not just background

    frame, crop = shown(outputs["frame"]), shown(outputs["crop"])
    assert np.array_equal(decoded_png(frame, tmp_path), expected)
    assert np.array_equal(decoded_png(crop, tmp_path), expected[10:20, 10:20])  # an (h, w, 3) uint8 crop is a picture

    for name in ("mean", "channel", "mean_axis", "arithmetic"):  # plain numpy results, shown as text
        data = shown(outputs[name])
        assert set(data) == {"text/plain"}, (name, set(data))
        assert not data["text/plain"].startswith("FrameImage"), (name, data["text/plain"][:80])
    for name in ("channel", "mean_axis", "arithmetic"):
        assert shown(outputs[name])["text/plain"].startswith("array("), name

    result = shown(outputs["render"])
    text = result["text/plain"]
    assert len(text.splitlines()) <= MAX_REPR_LINES, text
    assert (tmp_path / "out").as_posix() in text and "2 of 2" in text and "manifest.json" in text, text
    page = result["text/html"]
    assert page.startswith("<video") and "data:video/mp4;base64," in page
    page_text = re.sub(r"base64,[A-Za-z0-9+/=]+", "base64,", page)
    caption = page_text.split("</video>", 1)[1]  # the line under the video
    assert len(page_text) <= MAX_HTML_TEXT and (tmp_path / "out").as_posix() in caption and "2 of 2" in caption, \
        page_text


def a_frame(dtype=np.uint8, shape=(6, 8, 3)) -> FrameImage:
    """A small FrameImage of distinct pixel values, made as frame() makes one."""
    return (np.arange(np.prod(shape)) % 251).astype(dtype).reshape(shape).view(FrameImage)


#: What stays a picture: whole pixels moved or copied, in the frame's dtype.
PICTURES = {
    "a crop": lambda a: a[1:4, 2:6],
    "a flip": lambda a: a[::-1],
    "every other pixel": lambda a: a[::2, ::2],
    "rows and columns swapped": lambda a: a.transpose(1, 0, 2),
    "a copy": lambda a: a.copy(),
    "a quarter turn": lambda a: np.rot90(a),
}
#: What is computed from a frame, or has another shape or dtype: plain numpy.
PLAIN = {
    "the mean": lambda a: a.mean(),
    "the mean of each pixel": lambda a: a.mean(axis=2),
    "the largest of each channel": lambda a: a.max(axis=(0, 1)),
    "a channel": lambda a: a[..., 0],
    "a pixel": lambda a: a[0, 0],
    "an empty crop": lambda a: a[0:0],
    "arithmetic in int": lambda a: a.astype(int) - a + 100,
    "arithmetic in the frame's dtype": lambda a: a // 2,
    "arithmetic in float": lambda a: a * 1.0,
    "a comparison": lambda a: a > 3,
    "a clip": lambda a: np.clip(a, 1, 3),
    "another dtype": lambda a: a.astype(np.uint16 if a.dtype == np.uint8 else np.uint8),
    "another dtype's view": lambda a: a.view(np.int8 if a.dtype == np.uint8 else np.int16),
    "channels first": lambda a: a.T,
    "a list of pixels": lambda a: a.reshape(-1, 3),
    "flat": lambda a: a.ravel(),
    "a stack": lambda a: np.stack([a, a]),
    "channels side by side": lambda a: np.concatenate([a, a], axis=2),
    "a new axis": lambda a: a[None],
    "a channel deleted": lambda a: np.delete(a, 0, axis=2),
    "ones like it in float": lambda a: np.ones_like(a, dtype=float),
}


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_only_what_is_still_the_picture_stays_a_frame_image(tmp_path, dtype):
    image = a_frame(dtype)
    for name, make in PICTURES.items():
        result = make(image)
        assert type(result) is FrameImage and result.dtype == dtype, name
        path = tmp_path / "shown.png"
        path.write_bytes(result._repr_png_())
        assert np.array_equal(images.read_image(path)[0], np.asarray(result)), name
    for name, make in PLAIN.items():
        result = make(image)
        assert type(result) is np.ndarray or isinstance(result, np.generic), (name, type(result))
    same = image
    image += 1  # in place: the same frame, still a picture
    assert image is same and type(image) is FrameImage
    assert np.zeros((6, 8), dtype).view(FrameImage)._repr_png_() is None  # a FrameImage that is no picture: text


def test_a_render_result_is_a_few_lines_and_a_captioned_picture(tmp_path):
    config = scene_dict(width=64, height=36, frames=3, figure={"O": [0, 1]})
    result = projrender.render(config, tmp_path / "out", frames="0:2")
    text = repr(result)
    assert text.splitlines() == [
        f"Rendered({(tmp_path / 'out').as_posix()!r})",
        "  frames: 2 of 3 on disk (frames/frame_0000.png ... frames/frame_0001.png)",
        "  products: manifest.json",
        f"  this run: 2 rendered, 0 already done, in {result.summary.seconds:.1f} s"]
    page = result._repr_html_()
    assert page.startswith("<img src='data:image/png;base64,") and "alt='frame_0000.png'" in page
    assert page.endswith("frames 2 of 3 on disk (frames/frame_0000.png ... frames/frame_0001.png); "
                         "products manifest.json</p>")
    sheet = projrender.render(config, tmp_path / "out", figure_only=True)
    assert repr(sheet).splitlines()[1:] == ["  frames: none (a figure-only run)", "  products: figure.png"]
    assert "alt='figure.png'" in sheet._repr_html_()
