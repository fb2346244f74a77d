"""Batches: the same frames from any schedule, nothing lost when a job dies."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import imageio.v3 as iio
import imageio_ffmpeg
import OpenEXR
import numpy as np
import pytest
import yaml

from conftest import scene_dict
from projrender import errors
from projrender.batch import assemble, resume, selection, sweep as batch_sweep
from projrender.drawing import arrange
from projrender.errors import ConfigError
from projrender.output import atomic, ffmpeg, images
from projrender.output.formats import gif as gif_format, mp4 as mp4_format
from projrender.overlay import colours as colours_mod
from projrender.pipeline import jobs, records as frame_records, renderer
from projrender.products import figure as figure_mod

OBJECTS = [
    {"shape": "sphere", "radius": 1.0, "center": [0, 0.5, 0], "color": [0.9, 0.4, 0.2]},
    {"shape": "box", "size": 0.8, "center": [1.5, 0.4, -1.5], "color": [0.2, 0.5, 0.9]},
    {"shape": "plane", "size": [12, 12], "center": [0, -0.5, -1], "color": [0.5, 0.5, 0.5]},
]


def batch_config(frames=6, **top):
    raw = scene_dict(OBJECTS, width=96, height=54, frames=frames,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0, "ease": "smoothstep"}},
                     panels=["primary", "observer"], output={"aovs": ["depth", "normal", "object_id"]}, **top)
    raw["cameras"] = {"primary": {"eye": [0, 1, 5], "target": [0, 0.3, 0], "fov_y": 40, "near": 1.0, "far": 20},
                      "observer": {"eye": [6, 4, 6], "target": [0, 0.5, 0], "fov_y": 50, "near": 0.3, "far": 60}}
    raw["overlay"] = {"rays": {"grid": [5, 3]}}
    return raw


def snapshot(out: Path) -> dict:
    """Every frame file's content as decoded pixels (images) or parsed JSON."""
    files = {}
    for path in sorted(out.rglob("*")):
        if not path.is_file() or path.parent == out:
            continue  # manifests, animations and figures differ by design (shard, timings)
        rel = str(path.relative_to(out))
        if path.suffix in (".png", ".exr"):
            pixels, spec = images.read_image(path)
            files[rel] = (pixels.tobytes(), spec.getattribute(frame_records.RECORD_KEY))
        else:
            files[rel] = json.loads(path.read_text())
    return files


def write_config(tmp_path, raw, name="sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted single-process run."""
    out = tmp_path_factory.mktemp("reference")
    job = jobs.job_from_dict(batch_config(), out)
    summary = batch_sweep.render_sweep(job)
    assert summary.rendered == 6
    return snapshot(out)


def test_two_worker_processes_give_identical_frames(tmp_path, reference):
    job = jobs.job_from_dict(batch_config(), tmp_path)
    summary = batch_sweep.render_sweep(job, workers=2, threads=1)
    assert summary.rendered == 6 and summary.peak_rss > 0
    assert snapshot(tmp_path) == reference


def test_two_shards_merged_give_identical_frames(tmp_path, reference):
    for k in (1, 2):
        job = jobs.job_from_dict(batch_config(), tmp_path)
        s = batch_sweep.render_sweep(job, shard=(k, 2))
        assert s.rendered == 3 and s.manifest.name == f"manifest.shard-{k}-of-2.json"
        part = json.loads(s.manifest.read_text())
        assert [f["index"] for f in part["frames"]] == list(range(k - 1, 6, 2))
    assert not (tmp_path / "manifest.json").exists()
    merged = assemble.assemble(tmp_path, formats=[])
    assert merged.frames == 6
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["complete"] and [f["index"] for f in m["frames"]] == list(range(6))
    assert snapshot(tmp_path) == reference


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_frames(tmp_path, reference):
    job = jobs.job_from_dict(batch_config(), tmp_path)
    summary = batch_sweep.render_sweep(job, executor="dask", workers=2, threads=1)
    assert summary.rendered == 6
    assert snapshot(tmp_path) == reference


def test_rerun_skips_done_frames_and_force_renders_them(tmp_path):
    job = jobs.job_from_dict(batch_config(), tmp_path)
    assert batch_sweep.render_sweep(job).rendered == 6
    again = batch_sweep.render_sweep(jobs.job_from_dict(batch_config(), tmp_path))
    assert (again.rendered, again.skipped) == (0, 6)
    forced = batch_sweep.render_sweep(jobs.job_from_dict(batch_config(), tmp_path), force=True)
    assert (forced.rendered, forced.skipped) == (6, 0)


def test_truncated_or_missing_files_are_detected_and_rendered_again(tmp_path, reference):
    job = jobs.job_from_dict(batch_config(), tmp_path)
    batch_sweep.render_sweep(job)
    frame = tmp_path / "frames" / "frame_0002.png"
    frame.write_bytes(frame.read_bytes()[:-200])  # a truncated PNG
    exr = tmp_path / "aov" / "observer_0004.exr"
    exr.write_bytes(exr.read_bytes()[:300])  # a truncated EXR
    (tmp_path / "rays" / "frame_0005.json").unlink()  # a missing sidecar
    assert not images.decodes(frame)
    summary = batch_sweep.render_sweep(jobs.job_from_dict(batch_config(), tmp_path))
    assert (summary.rendered, summary.skipped) == (3, 3)
    assert snapshot(tmp_path) == reference


@pytest.mark.slow
def test_killed_render_resumes_to_the_same_frames(tmp_path, reference):
    """A real render SIGKILLs itself right after writing frame 2 (the fault
    hook): exactly frames 0 to 2 are done, no temporary is left, and the
    rerun ends with the frames of an uninterrupted run."""
    cfg = write_config(tmp_path, batch_config())
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "projrender", "render", str(cfg), "--out", str(out), "--quiet"]
    env = dict(os.environ, PROJRENDER_FAULT="kill-at:2")  # the fault hook (faults.ENV)
    assert subprocess.run(cmd, env=env).returncode == -signal.SIGKILL
    assert sorted(p.name for p in (out / "frames").iterdir()) == ["frame_0000.png", "frame_0001.png",
                                                                  "frame_0002.png"]
    job = jobs.job_from_dict(batch_config(), out)
    assert [k for k in range(6) if resume.verify_frame(out, frame_records.frame_files(job.config, len(job.frames), k), job.digest)] == [0, 1, 2]
    assert not list(out.rglob(f"*{atomic.TMP_MARKER}")) and not (out / "manifest.json").exists()
    env.pop("PROJRENDER_FAULT")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert not list(out.rglob(f"*{atomic.TMP_MARKER}"))
    assert snapshot(out) == reference
    m = json.loads((out / "manifest.json").read_text())
    assert m["complete"] and len(m["frames"]) == 6


def test_leftover_temporaries_of_dead_writers_are_removed(tmp_path):
    (tmp_path / "frames").mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / "frames" / f".frame_0001.png.{atomic.HOST}.{dead.stdout.strip()}.abcd1234{atomic.TMP_MARKER}"
    mine = tmp_path / "frames" / f".frame_0002.png.{atomic.HOST}.{os.getpid()}.abcd1234{atomic.TMP_MARKER}"
    foreign = tmp_path / "frames" / f".frame_0003.png.otherhost.1.abcd1234{atomic.TMP_MARKER}"
    for p in (stale, mine, foreign):
        p.write_bytes(b"partial")
    assert atomic.remove_stale_temporaries(tmp_path) == 1
    assert not stale.exists() and mine.exists() and foreign.exists()


def test_a_changed_config_never_mixes_old_frames_in(tmp_path):
    batch_sweep.render_sweep(jobs.job_from_dict(batch_config(frames=6), tmp_path))
    changed = batch_config(frames=4)
    changed["scene"]["objects"][0]["color"] = [0.2, 0.9, 0.3]
    job = jobs.job_from_dict(changed, tmp_path)
    summary = batch_sweep.render_sweep(job, frames=[0, 1])
    m = json.loads(summary.manifest.read_text())
    assert m["config_digest"] == job.digest and [f["index"] for f in m["frames"]] == [0, 1]
    assert not m["complete"]
    assert not (tmp_path / "frames" / "frame_0005.png").exists()  # past the new end: removed
    old = images.read_attributes(tmp_path / "frames" / "frame_0002.png")
    assert old[frame_records.DIGEST_KEY] != job.digest  # still there, but never listed
    with pytest.raises(ConfigError, match="2 of 4 frames are missing or damaged"):
        assemble.assemble(tmp_path)


def test_frame_selection():
    assert selection.parse_frames("2:5", 10) == [2, 3, 4]
    assert selection.parse_frames("::3", 10) == [0, 3, 6, 9]
    assert selection.parse_frames("7", 10) == [7]
    assert selection.parse_frames("-2:", 10) == [8, 9]
    assert selection.select(10, None, (2, 3)) == [1, 4, 7]
    assert selection.select(10, [0, 2, 4, 6, 8], (1, 2)) == [0, 4, 8]
    for bad, message in (("12", "not in the sweep"), ("a:b", "expected A:B"), ("5:2", "selects no frame"),
                         ("0:4:0", "S > 0")):
        with pytest.raises(ConfigError, match=message):
            selection.parse_frames(bad, 10)
    for bad in ("0/2", "3/2", "1-2"):
        with pytest.raises(ConfigError, match="--shard"):
            selection.parse_shard(bad)


#: Mean absolute error (8-bit levels) of an MP4 frame against its PNG: CRF 18
#: on these tiny frames, full of 1-pixel overlay lines that yuv420p's
#: half-resolution chroma smears, measured 4.1 to 5.4.
MP4_FRAME_ERROR = 6.5
#: ... and at least this against the frame at the other end of the sweep
#: (O = 0 against O = 1; measured 25).
MP4_OTHER_FRAME_ERROR = 15.0


def test_animations_decode_to_the_right_frame_count_and_size(tmp_path):
    raw = batch_config(frames=5)
    raw["output"].update(animation=["mp4", "gif"], fps=10, gif_width=120)
    raw["image"].update(width=95, height=53)  # odd sizes: H.264 wants even ones
    raw.setdefault("overlay", {})["labels"] = False  # no label strip under such small panels: 53 px high
    summary = batch_sweep.render_sweep(jobs.job_from_dict(raw, tmp_path))
    mp4, gif = tmp_path / "test.mp4", tmp_path / "test.gif"
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = reader.__next__()
    w, h = meta["size"]
    assert (w, h) == (190, 54)  # 190 x 53 padded to an even height
    assert meta["codec"] == "h264"
    decoded = [np.frombuffer(b, np.uint8).reshape(h, w, 3)[:53].astype(float) for b in reader]
    assert len(decoded) == 5
    frames = iio.imread(gif, index=None)
    assert frames.shape[:3] == (5, 34, 120)
    assert summary.animations["gif"]["width"] == 120 and summary.animations["mp4"]["frames"] == 5
    pngs = [images.read_image(tmp_path / "frames" / f"frame_000{k}.png")[0][..., :3].astype(float) for k in range(5)]
    error = np.array([[np.abs(video - png).mean() for png in pngs] for video in decoded])
    # each MP4 frame shows its own PNG (lossy, but close), nearer than any other
    assert list(error.argmin(axis=1)) == list(range(5)) and np.all(np.diag(error) < MP4_FRAME_ERROR)
    assert error[0, 4] > MP4_OTHER_FRAME_ERROR


def test_figure_sheet_has_the_right_grid(tmp_path):
    raw = batch_config(figure={"O": [0.0, 0.25, 0.5, 1.0], "columns": 3, "caption": "O = {O:.2f}", "dpi": 300})
    job = jobs.job_from_dict(raw, tmp_path)
    path = figure_mod.render_figure(job).path
    sheet, spec = images.read_image(path)
    plan = arrange.figure_plan(job.config)
    layout = plan.layout
    assert (layout.rows, layout.columns, layout.cell) == (2, 3, (54, 192))
    assert sheet.shape == (layout.height, layout.width, 3)
    assert spec.getattribute("XResolution") == 300
    cells = figure_mod.figure_configs(job)
    assert [c.cameras["primary"].O for c, _, _ in cells] == [0.0, 0.25, 0.5, 1.0]
    for i, (cfg, O, u) in enumerate(cells):
        x, y = arrange.figure_cell_origin(i, layout)
        expected = images.encode_srgb8(renderer.render_config(job, figure_mod.figure_cell_config(cfg, plan), -1).image)
        np.testing.assert_array_equal(sheet[y:y + 54, x:x + 192], expected)
        top = y + 54 + layout.label_strip  # under the frame and its matrix
        caption = sheet[top:top + layout.strip, x:x + 192]
        assert caption.max() > 150  # the caption's text
    # the last row's one cell is centred; the rest of the sheet is background
    assert arrange.figure_cell_origin(3, layout)[0] == arrange.figure_cell_origin(1, layout)[0]
    background = images.encode_srgb8(colours_mod.theme_colours(job.config.theme).figure_background.astype(np.float32))
    for corner in (sheet[0, 0], sheet[-1, -1], sheet[-1, 0], sheet[0, -1]):
        np.testing.assert_array_equal(corner, background)


def test_figure_only_run_needs_no_animation(tmp_path, cli_env):
    raw = batch_config(figure={"O": [0.0, 1.0]})
    raw["output"]["animation"] = ["mp4"]
    cfg = write_config(tmp_path, raw)
    r = subprocess.run([*cli_env, "render", str(cfg), "--out", str(tmp_path / "o"), "--figure"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "figure.png").is_file()
    assert not (tmp_path / "o" / "frames").exists() and not (tmp_path / "o" / "test.mp4").exists()


def test_formats_and_metadata(tmp_path):
    raw = batch_config(frames=2)
    raw["output"].update(bit_depth=16, exr="half", aovs=["depth", "normal", "object_id", "coverage"])
    job = jobs.job_from_dict(raw, tmp_path)
    batch_sweep.render_sweep(job)
    png, spec = images.read_image(tmp_path / "frames" / "frame_0001.png")
    assert png.dtype == np.uint16 and png.max() > 30000
    record = json.loads(spec.getattribute(frame_records.RECORD_KEY))
    assert record["cameras"]["primary"]["O"] == 1.0 and len(record["cameras"]["primary"]["clip_from_eye"]) == 4
    exr, spec = images.read_image(tmp_path / "aov" / "primary_0001.exr")
    names = list(spec.channelnames)  # EXR orders channels its own way
    assert sorted(names) == sorted(["R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "id", "objectid"])
    formats = {n: str(spec.channelformat(i)) for i, n in enumerate(names)}
    assert formats == {n: "float" if n in ("Z", "id") else "uint" if n == "objectid" else "half" for n in names}
    camera = json.loads(spec.getattribute(frame_records.CAMERA_KEY))
    assert camera["O"] == 1.0
    ids = exr[..., names.index("id")]
    assert set(np.unique(ids)) <= {-1.0, 0.0, 1.0, 2.0} and (ids == 0).any()
    covered = exr[..., names.index("A")] > 0
    n = np.stack([exr[..., names.index(c)] for c in ("N.X", "N.Y", "N.Z")], axis=-1)[covered]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=2e-3)
    assert np.all(exr[..., names.index("Z")][~covered] == 0) and np.all(ids[~covered] == -1)


@pytest.mark.parametrize("fmt", ["half", "float"])
def test_exr_channels_hold_the_rendered_values(tmp_path, fmt):
    raw = batch_config(frames=2)
    raw["output"].update(exr=fmt, aovs=["depth"])
    job = jobs.job_from_dict(raw, tmp_path)
    batch_sweep.render_sweep(job)
    view = renderer.render_frame(job, 1).views["primary"]
    exr, spec = images.read_image(tmp_path / "aov" / "primary_0001.exr")
    names = list(spec.channelnames)
    colour = np.float16 if fmt == "half" else np.float32
    assert {n: str(spec.channelformat(i)) for i, n in enumerate(names)} == \
        {n: "float" if n == "Z" or fmt == "float" else "half" for n in names}
    for i, c in enumerate("RGB"):  # exactly the view's numbers, rounded to the file's type
        np.testing.assert_array_equal(exr[..., names.index(c)], view.rgb[..., i].astype(colour).astype(np.float32))
    np.testing.assert_array_equal(exr[..., names.index("A")], view.alpha.astype(colour).astype(np.float32))
    depth = np.where(np.isfinite(view.depth), view.depth, 0)
    np.testing.assert_array_equal(exr[..., names.index("Z")], depth)
    assert spec.getattribute("compression") == "zip" and spec.getattribute("projrender:frame") == 1


def test_half_is_the_default_exr_colour():
    assert jobs.job_from_dict(batch_config(frames=2), Path(".")).config.output.exr == "half"


def _counted(frames, reads):
    for f in frames:
        reads.append(1)
        yield f


def test_encoders_read_the_frames_once_and_write_what_each_writes_alone(tmp_path):
    frames = [np.full((34, 60, 3), 20 * k, np.uint8) for k in range(ffmpeg.ENCODER_QUEUE_FRAMES * 3)]
    reads = []
    made = ffmpeg.encode_together({"mp4": lambda f: mp4_format.encode(tmp_path / "a.mp4", f, 10),
                               "gif": lambda f: gif_format.encode(tmp_path / "a.gif", f, 10, 30)}, _counted(frames, reads))
    assert made == {"mp4": (60, 34), "gif": (30, 16)} and len(reads) == len(frames)
    mp4_format.encode(tmp_path / "b.mp4", frames, 10)
    gif_format.encode(tmp_path / "b.gif", frames, 10, 30)
    assert (tmp_path / "a.mp4").read_bytes() == (tmp_path / "b.mp4").read_bytes()
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()


def _within(seconds, fn):
    """fn() on a thread, which must end within ``seconds`` (a deadlock fails
    the test instead of hanging it); returns its exception, or None."""
    raised = []

    def run():
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            raised.append(exc)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), "encode_together did not return"
    return raised[0] if raised else None


def test_a_frame_that_cannot_be_read_leaves_no_animation(tmp_path):
    def frames():
        for k in range(ffmpeg.ENCODER_QUEUE_FRAMES * 2):
            if k == ffmpeg.ENCODER_QUEUE_FRAMES + 1:
                raise OSError(f"frame {k}: cannot decode")
            yield np.full((16, 16, 3), 10 * k, np.uint8)

    exc = _within(60, lambda: ffmpeg.encode_together({"mp4": lambda f: mp4_format.encode(tmp_path / "a.mp4", f, 10),
                                                  "gif": lambda f: gif_format.encode(tmp_path / "a.gif", f, 10)}, frames()))
    assert isinstance(exc, OSError) and "cannot decode" in str(exc)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # neither file, nor a temporary


def test_an_encoder_that_fails_stalls_neither_the_read_nor_the_other(tmp_path):
    def broken(frames):
        next(frames)
        raise errors.WriteError(28, "No space left on device", str(tmp_path / "a.mp4"))

    frames = [np.full((16, 16, 3), 10 * k, np.uint8) for k in range(ffmpeg.ENCODER_QUEUE_FRAMES * 4)]
    exc = _within(60, lambda: ffmpeg.encode_together({"mp4": broken, "gif": lambda f: gif_format.encode(tmp_path / "a.gif",
                                                                                             f, 10)}, iter(frames)))
    assert isinstance(exc, errors.WriteError) and "no space left" in str(exc)
    assert len(iio.imread(tmp_path / "a.gif", index=None)) == len(frames)


def test_when_every_encoder_has_failed_the_frames_are_no_longer_read(tmp_path):
    reads = []

    def broken(frames):
        next(frames)
        raise errors.WriteError(28, "No space left on device", str(tmp_path / "a.mp4"))

    frames = (np.zeros((16, 16, 3), np.uint8) for _ in range(1000))
    exc = _within(60, lambda: ffmpeg.encode_together({"a": broken, "b": broken}, _counted(frames, reads)))
    assert isinstance(exc, errors.WriteError) and len(reads) < 100


def test_ctrl_c_while_the_encoders_run_leaves_no_partial_animation(tmp_path):
    """Ctrl-C after every frame was handed over, while the encoder still reads
    them: it must stop without its file. The steps wait on each other (no
    timing): the encoder sends the SIGINT once the reader is done, and reads
    on only after the main thread has taken it."""
    frames = [np.full((16, 16, 3), 10 * k, np.uint8) for k in range(ffmpeg.ENCODER_QUEUE_FRAMES * 2)]
    read_all, interrupted, ended = threading.Event(), threading.Event(), threading.Event()

    def on_sigint(signum, frame):
        interrupted.set()
        raise KeyboardInterrupt

    def gif(feed):
        def paced():
            for f in feed:
                yield f
                if read_all.is_set() and not interrupted.is_set():
                    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
                    assert interrupted.wait(30)
                    time.sleep(0.5)  # encode_together's handler runs in these microseconds
        try:
            return gif_format.encode(tmp_path / "a.gif", paced(), 10)
        finally:
            ended.set()

    def source():
        yield from frames
        read_all.set()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        with pytest.raises(KeyboardInterrupt):
            ffmpeg.encode_together({"gif": gif}, source())
    finally:
        signal.signal(signal.SIGINT, previous)
    assert interrupted.is_set() and ended.is_set()  # the encoder had ended when the interrupt was raised ...
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # ... without its file


def _x264_options(path: Path) -> bytes:
    """The settings x264 writes into the stream (its SEI): "options: cabac=1 ref=1 ..."."""
    data = path.read_bytes()
    start = data.index(b"options: ")
    return data[start:data.index(b"\x00", start)]


def test_the_mp4_uses_the_chosen_x264_preset(tmp_path):
    frames = [np.full((16, 16, 3), 10 * k, np.uint8) for k in range(3)]
    mp4_format.encode(tmp_path / "default.mp4", frames, 10)
    for name, preset in (("chosen", mp4_format.PRESET), ("medium", "medium")):
        mp4_format.encode(tmp_path / f"{name}.mp4", frames, 10, preset=preset)
    default = _x264_options(tmp_path / "default.mp4")
    assert default == _x264_options(tmp_path / "chosen.mp4") != _x264_options(tmp_path / "medium.mp4")
    assert b"crf=18.0" in default


def test_exr_bytes_do_not_depend_on_the_thread_count(tmp_path):
    channels = {c: np.random.default_rng(3).random((64, 96), np.float32) for c in "RGBAZ"}
    try:
        for n in (1, 2, 3):
            images.use_threads(n)
            assert OpenEXR.global_thread_count() == (n if n > 1 else 0)
            images.write_exr(tmp_path / f"{n}.exr", channels, {"projrender:frame": 3}, half=tuple("RGBA"))
    finally:
        images.use_threads(1)
    assert (tmp_path / "1.exr").read_bytes() == (tmp_path / "2.exr").read_bytes() == (tmp_path / "3.exr").read_bytes()


def test_an_exr_attribute_of_another_type_is_refused_by_name(tmp_path):
    channels = {"Y": np.zeros((4, 4), np.float32)}
    images.write_exr(tmp_path / "a.exr", channels, {"n": np.int64(3), "x": np.float32(0.5)})  # numpy scalars: numbers
    assert images.read_attributes(tmp_path / "a.exr")["n"] == 3
    with pytest.raises(TypeError, match="'bad': list"):
        images.write_exr(tmp_path / "b.exr", channels, {"bad": [1, 2]})
    assert not (tmp_path / "b.exr").exists()


def test_animations_are_kept_until_their_encoder_settings_change(tmp_path, monkeypatch):
    raw = batch_config(frames=3)
    raw["output"].update(animation=["mp4"])
    batch_sweep.render_sweep(jobs.job_from_dict(raw, tmp_path))
    mp4 = tmp_path / "test.mp4"
    made, options = mp4.stat().st_mtime_ns, _x264_options(mp4)
    batch_sweep.render_sweep(jobs.job_from_dict(raw, tmp_path))  # nothing changed: kept
    assert mp4.stat().st_mtime_ns == made
    monkeypatch.setattr(mp4_format.FORMAT, "settings", {**mp4_format.FORMAT.settings, "preset": "medium"})  # encoded again
    batch_sweep.render_sweep(jobs.job_from_dict(raw, tmp_path))
    assert mp4.stat().st_mtime_ns != made and _x264_options(mp4) != options
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["animations"]["mp4"]["settings"]["mp4"] == {"crf": mp4_format.CRF, "preset": "medium",
                                                                "colour": mp4_format.COLOUR}
