"""Faults: dead workers, Ctrl-C, orphaned workers, concurrent renders, full
disks, stale and tampered files, unreadable manifests, bad output folders."""

import contextlib
import errno
import hashlib
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from conftest import scene_dict
from projrender.batch import local, resume, sweep as batch_sweep
from projrender.errors import ConfigError
from projrender.output import atomic, folder, images, jsonfile
from projrender.output.formats import gif as gif_format, mp4 as mp4_format
from projrender.pipeline import jobs, records as frame_records

#: The fault-injection hook's variable (faults.ENV, spelled out as docs/reference/cli.md documents it).
FAULT_ENV = "PROJRENDER_FAULT"
#: A PNG's closing IEND chunk (length, type, CRC).
IEND = b"\x00\x00\x00\x00IEND\xaeB`\x82"
#: Frames of the small sweep most tests render.
FRAMES = 6
#: Seconds a process may take to react (exit, reach EOF) on a loaded 2-core machine.
REACT_SECONDS = 15.0
#: Seconds a test waits for a render to reach a state (workers started) before failing.
START_SECONDS = 120.0


def small_config(frames=FRAMES, **top):
    raw = scene_dict([{"shape": "sphere", "radius": 1.0, "center": [0, 0.5, 0], "color": [0.9, 0.4, 0.2]},
                      {"shape": "plane", "size": [8, 8], "center": [0, -0.5, 0], "color": [0.5, 0.5, 0.5]}],
                     width=48, height=27, frames=frames,
                     vary={"cameras.primary.O": {"from": 0.0, "to": 1.0}},
                     panels=["primary", "observer"], output={"aovs": ["depth"]}, **top)
    raw["cameras"] = {"primary": {"eye": [0, 1, 5], "target": [0, 0.3, 0], "fov_y": 40, "near": 1.0, "far": 20},
                      "observer": {"eye": [6, 4, 6], "target": [0, 0.5, 0], "fov_y": 50, "near": 0.3, "far": 60}}
    raw["overlay"] = {"rays": {"grid": [3, 2]}}
    return raw


def write_config(folder: Path, raw: dict, name="sweep.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(raw))
    return path


def snapshot(out: Path) -> dict:
    """Every frame file's bytes (not the manifest, lock or animations)."""
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.parent != out}


def done_frames(out: Path, raw: dict) -> list[int]:
    job = jobs.job_from_dict(raw, out)
    return [k for k in range(len(job.frames))
            if resume.verify_frame(out, frame_records.frame_files(job.config, len(job.frames), k), job.digest) is not None]


def temporaries(out: Path) -> list[Path]:
    return list(out.rglob(f"*{atomic.TMP_MARKER}"))


def cli(*args, fault=None, **kw):
    env = dict(os.environ)
    env.pop(FAULT_ENV, None)
    env.pop("PROJRENDER_THREADS", None)
    if fault:
        env[FAULT_ENV] = fault
    return subprocess.run([sys.executable, "-m", "projrender", *map(str, args)], capture_output=True, text=True,
                          env=env, preexec_fn=_default_sigint, **kw)


def _default_sigint() -> None:
    """The render gets Ctrl-C as a terminal would give it: a test suite started
    in the background (``pytest &``) inherits SIGINT ignored, and Python then
    keeps ignoring it (the Ctrl-C tests would see a render that never stops)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """An uninterrupted render of small_config: its frame files."""
    out = tmp_path_factory.mktemp("clean")
    batch_sweep.render_sweep(jobs.job_from_dict(small_config(), out))
    return snapshot(out)


# ------------------------------------------------------------------ process faults


@pytest.mark.slow
def test_a_dead_worker_is_named_and_a_rerun_finishes(tmp_path, clean):
    cfg, out = write_config(tmp_path, small_config()), tmp_path / "out"
    r = cli("render", cfg, "--out", out, "--workers", "2", "--threads", "1", "--quiet", fault="kill-at:2")
    assert r.returncode == 1, r.stderr
    m = re.fullmatch(r"error: worker rendering frame 2 died \(SIGKILL\); (\d) of 6 frames are done; "
                     r"run again to finish\n", r.stderr)
    assert m, r.stderr
    done = done_frames(out, small_config())
    assert 2 in done and int(m.group(1)) == len(done) < FRAMES
    manifest = json.loads((out / "manifest.json").read_text())
    assert [f["index"] for f in manifest["frames"]] == done and not manifest["complete"]
    assert not temporaries(out)
    r = cli("render", cfg, "--out", out, "--workers", "2", "--threads", "1", "--quiet")
    assert r.returncode == 0, r.stderr
    assert snapshot(out) == clean
    assert_complete_manifest(out)


def assert_complete_manifest(out: Path) -> None:
    """After the rerun the manifest is whole again: complete, every frame once in
    order, each record's files present with the sha256 it lists."""
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] and [f["index"] for f in manifest["frames"]] == list(range(FRAMES))
    for record in manifest["frames"]:
        for key, digest in record["sha256"].items():
            assert hashlib.sha256((out / record["files"][key]).read_bytes()).hexdigest() == digest


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_cleanly_and_a_rerun_finishes(tmp_path, clean, workers):
    """SIGINT to the render's process group (what Ctrl-C does) once 2 frames are done."""
    cfg, out = write_config(tmp_path, small_config()), tmp_path / "out"
    args = ["render", cfg, "--out", out, "--workers", workers, "--threads", "1", "--quiet"]
    r = cli(*args, fault="interrupt-after:2", start_new_session=True)
    assert r.returncode == 130, r.stderr
    m = re.fullmatch(r"interrupted after (\d) of 6 frames; run again to finish\n", r.stderr)
    assert m, r.stderr
    done = done_frames(out, small_config())
    # 2 reported, and what was in flight written before stopping: one frame per
    # worker process; in one process, the frames queued for the writer
    in_flight = local.WRITE_AHEAD + 1 if workers == 1 else workers
    assert int(m.group(1)) == len(done) and 2 <= len(done) <= 2 + in_flight
    if workers == 1:
        assert done == list(range(len(done)))  # the writer goes in frame order: nothing rendered is lost
    assert not temporaries(out)
    assert cli(*args).returncode == 0
    assert snapshot(out) == clean


def _children(pid: int) -> set[int]:
    """Processes whose parent is pid (from /proc)."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
def test_workers_exit_when_the_main_process_is_killed(tmp_path):
    cfg = write_config(tmp_path, small_config(frames=400))
    proc = subprocess.Popen([sys.executable, "-m", "projrender", "render", str(cfg), "--out", str(tmp_path / "o"),
                             "--workers", "2", "--threads", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + START_SECONDS
        helpers = set()
        while time.monotonic() < deadline and not (tmp_path / "o" / "frames").is_dir():
            helpers |= _children(proc.pid)
            time.sleep(0.05)
        helpers |= _children(proc.pid)
        assert len(helpers) >= 2, "the workers never started"  # two workers (and the resource tracker)
        eof = threading.Event()
        threading.Thread(target=lambda: (proc.stdout.read(), eof.set()), daemon=True).start()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + REACT_SECONDS
        while time.monotonic() < deadline and any(_alive(p) for p in helpers):
            time.sleep(0.05)
        assert not [p for p in helpers if _alive(p)], "helpers outlived the main process"
        assert eof.wait(REACT_SECONDS), "stdout is still held open"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)


def blocked_on_a_lock(pid: int, seconds: float) -> bool:
    """Wait until process ``pid`` is blocked in flock: the kernel lists its
    request as a waiter (``->``) in /proc/locks. True when it is, False after ``seconds``."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for line in Path("/proc/locks").read_text().splitlines():
            fields = line.split()
            if "->" in fields and len(fields) > 5 and fields[fields.index("->") + 1] == "FLOCK" \
                    and fields[fields.index("->") + 4] == str(pid):
                return True
        time.sleep(0.02)
    return False


@pytest.mark.slow
def test_a_second_render_of_a_locked_folder_fails_or_waits(tmp_path):
    cfg, out = write_config(tmp_path, small_config(frames=1)), tmp_path / "out"
    out.mkdir()
    with folder.output_lock(out):
        for args in (("render", cfg, "--out", out), ("assemble", out)):
            r = cli(*args)
            assert r.returncode == 2, r.stderr
            assert re.fullmatch(rf"error: {re.escape(str(out))}: locked by process {os.getpid()} on "
                                rf"{re.escape(socket.gethostname())} \(started [^)]+\); wait for it or use --wait\n",
                                r.stderr), r.stderr
        assert sorted(p.name for p in out.iterdir()) == [folder.LOCK_FILE]  # nothing written
        waiting = subprocess.Popen([sys.executable, "-m", "projrender", "render", str(cfg), "--out", str(out),
                                    "--wait", "--quiet"], stderr=subprocess.PIPE, text=True)
        assert blocked_on_a_lock(waiting.pid, START_SECONDS), "the --wait render never asked for the lock"
        assert waiting.poll() is None and not (out / "frames").exists()  # it waits, writing nothing
    assert waiting.wait(timeout=START_SECONDS) == 0, waiting.stderr.read()
    assert done_frames(out, small_config(frames=1)) == [0]
    with folder.output_lock(out):  # released; the lock file is no output
        m = json.loads((out / "manifest.json").read_text())
        assert folder.LOCK_FILE not in json.dumps(m["frames"])


def test_threads_option_sets_the_tracers_threads(tmp_path):
    cfg = write_config(tmp_path, small_config(frames=1))
    assert jobs.load_job(cfg, tmp_path / "o", threads=1).scene()[1].threads == 1
    r = cli("render", cfg, "--out", tmp_path / "o", "--threads", "1")
    assert r.returncode == 0, r.stderr
    assert "with 1 tracing thread per process" in r.stdout


@pytest.mark.slow
def test_kill_at_leaves_exactly_the_frames_written(tmp_path, clean):
    cfg, out = write_config(tmp_path, small_config()), tmp_path / "out"
    r = cli("render", cfg, "--out", out, "--quiet", fault="kill-at:2")
    assert r.returncode == -signal.SIGKILL
    assert sorted(p.name for p in (out / "frames").iterdir()) == [f"frame_000{k}.png" for k in range(3)]
    assert done_frames(out, small_config()) == [0, 1, 2]
    assert not temporaries(out) and not (out / "manifest.json").exists()
    assert cli("render", cfg, "--out", out, "--quiet").returncode == 0
    assert snapshot(out) == clean
    assert_complete_manifest(out)


# ------------------------------------------------------------------ full disk


#: tmpfs allocates whole pages.
PAGE = 4096


@contextlib.contextmanager
def tmpfs(folder: Path, size: str):
    """A small tmpfs mounted on folder (the tests run as root)."""
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], check=True)
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def _fill(folder: Path) -> None:
    """Use up every free block of folder's device."""
    with open(folder / "filler", "wb", buffering=0) as f:
        with contextlib.suppress(OSError):
            while f.write(b"\0" * PAGE):
                pass


FRAME_PIXELS = np.random.default_rng(1).integers(0, 255, (64, 64, 3), dtype=np.uint8)
WRITERS = {
    "png": lambda p: images.write_png(p / "a.png", FRAME_PIXELS),
    "exr": lambda p: images.write_exr(p / "a.exr", {"R": FRAME_PIXELS[..., 0].astype(np.float32)}),
    "json": lambda p: jsonfile.write_json(p / "a.json", {"x": list(range(5000))}),
    "text": lambda p: atomic.write_text(p / "a.svg", "<svg/>" * 5000),
    "mp4": lambda p: mp4_format.encode(p / "a.mp4", [FRAME_PIXELS] * 3, 10),
    "gif": lambda p: gif_format.encode(p / "a.gif", [FRAME_PIXELS] * 3, 10),
}


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_every_writer_reports_a_full_disk_and_leaves_nothing(tmp_path, fmt):
    with tmpfs(tmp_path / "disk", "256k") as disk:
        _fill(disk)
        with pytest.raises(OSError) as info:
            WRITERS[fmt](disk)
        assert info.value.errno == errno.ENOSPC
        assert str(info.value).startswith("no space left on device writing ")
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_a_render_onto_a_full_disk_stops_and_resumes_once_space_is_freed(tmp_path, clean, workers):
    cfg = write_config(tmp_path, small_config())
    pages = sum(-(-len(data) // PAGE) for data in clean.values())
    with tmpfs(tmp_path / "disk", f"{pages // 2 * PAGE // 1024}k") as disk:  # room for about half the frames
        out = disk / "out"
        r = cli("render", cfg, "--out", out, "--workers", workers, "--threads", "1", "--quiet")
        assert r.returncode == 1, r.stderr
        assert re.fullmatch(rf"error: no space left on device writing {re.escape(str(out))}/\S+\n", r.stderr), \
            r.stderr
        done = done_frames(out, small_config())
        assert len(done) < FRAMES and not temporaries(out)
        for png in out.rglob("*.png"):  # nothing cut short under a final name
            assert png.read_bytes().endswith(IEND) and images.decodes(png), png
        subprocess.run(["mount", "-o", "remount,size=8m", str(disk)], check=True)
        r = cli("render", cfg, "--out", out, "--quiet")
        assert r.returncode == 0, r.stderr
        assert snapshot(out) == clean


def test_a_file_that_cannot_be_put_in_place_stops_the_render(tmp_path):
    cfg, out = write_config(tmp_path, small_config(frames=2)), tmp_path / "out"
    (out / "frames" / "frame_0001.png").mkdir(parents=True)  # a folder where the frame goes
    r = cli("render", cfg, "--out", out, "--quiet")
    assert r.returncode == 1, r.stderr
    assert r.stderr == f"error: cannot write {out}/frames/frame_0001.png: Is a directory\n"
    assert done_frames(out, small_config(frames=2)) == [0] and not temporaries(out)


# ------------------------------------------------------------------ file faults


def test_outputs_the_config_no_longer_makes_are_removed(tmp_path, caplog):
    raw = small_config(frames=2)
    raw["name"] = "old"
    raw["output"].update(panels="separate", vector="svg", animation=["gif"], gif_width=48)
    out = tmp_path / "out"
    batch_sweep.render_sweep(jobs.job_from_dict(raw, out))
    assert (out / "old.gif").is_file() and list((out / "panels").rglob("*.png"))
    plain = small_config(frames=2)
    plain["name"] = "new"
    plain["output"] = {"animation": ["gif"], "gif_width": 48}
    with caplog.at_level("WARNING", logger="projrender"):
        batch_sweep.render_sweep(jobs.job_from_dict(plain, out))
    job = jobs.job_from_dict(plain, out)
    made = {rel for k in range(2) for rel in frame_records.frame_files(job.config, len(job.frames), k).values()}
    left = {p.relative_to(out).as_posix() for d in folder.FRAME_FOLDERS for p in (out / d).rglob("*") if p.is_file()}
    assert left == made
    assert not (out / "old.gif").exists() and (out / "new.gif").is_file()
    # 2 frames x (2 EXRs + 2 panels + 1 SVG) + old.gif
    assert "removed 11 files of an earlier config (aov/ 4, old.gif, panels/ 4, vector/ 2)" in caplog.text


def test_changed_or_cut_files_are_not_done(tmp_path):
    raw = small_config(frames=4)
    raw["output"].update(panels="separate")
    out = tmp_path / "out"
    batch_sweep.render_sweep(jobs.job_from_dict(raw, out))
    before = snapshot(out)
    exr = out / "aov" / "primary_0000.exr"  # new pixels under the old header
    pixels, spec = images.read_image(exr)
    attrs = {a.name: a.value for a in spec.extra_attribs if a.name.startswith("projrender:")}
    images.write_exr(exr, {n: pixels[..., i] * 0.5 for i, n in enumerate(spec.channelnames)}, attrs)
    panel = out / "panels" / "primary" / "frame_0001.png"
    pixels, spec = images.read_image(panel)
    images.write_png(panel, 255 - pixels, {a.name: a.value for a in spec.extra_attribs if a.name.startswith("projrender:")})
    frame = out / "frames" / "frame_0002.png"
    frame.write_bytes(frame.read_bytes()[:-len(IEND)])  # no IEND: decoders still accept it
    assert images.decodes(frame)
    summary = batch_sweep.render_sweep(jobs.job_from_dict(raw, out))
    assert (summary.rendered, summary.skipped) == (3, 1)
    assert snapshot(out) == before
    record = json.loads(images.read_attributes(out / "frames" / "frame_0003.png")[frame_records.RECORD_KEY])
    assert record["sha256"]["aov_primary"] == atomic.sha256_file(out / "aov" / "primary_0003.exr")


def test_an_edited_gltf_buffer_renders_the_frames_again(tmp_path):
    files = trimesh.creation.box(extents=(1, 1, 1)).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    raw = scene_dict([{"mesh": "model.gltf", "color": [0.9, 0.4, 0.2]}], width=32, height=24, frames=2)
    out = tmp_path / "out"
    job = jobs.job_from_dict(raw, out, base_dir=tmp_path)
    assert batch_sweep.render_sweep(job).rendered == 2
    bigger = trimesh.creation.box(extents=(2, 2, 2)).export(file_type="gltf")
    buffers = sorted(n for n in files if n.endswith(".bin"))
    changed = [n for n in buffers if bigger[n] != files[n]]
    assert changed
    for n in changed:  # same gltf, new vertex data in its external buffer
        (tmp_path / n).write_bytes(bigger[n])
    again = jobs.job_from_dict(raw, out, base_dir=tmp_path)
    assert again.digest != job.digest
    assert batch_sweep.render_sweep(again).rendered == 2


@pytest.mark.slow
@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"config_digest": 3}'])
def test_a_malformed_manifest_neither_breaks_a_resume_nor_assemble(tmp_path, text):
    cfg, out = write_config(tmp_path, small_config(frames=2)), tmp_path / "out"
    assert cli("render", cfg, "--out", out, "--quiet").returncode == 0
    (out / "manifest.json").write_text(text)
    r = cli("assemble", out)
    assert r.returncode == 2 and re.fullmatch(r"error: \S+manifest.json: not a projrender manifest \(.+\); "
                                              r"render again to write it\n", r.stderr), r.stderr
    r = cli("render", cfg, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "0 frames rendered, 2 already done" in r.stdout
    assert json.loads((out / "manifest.json").read_text())["complete"]


@pytest.mark.slow
def test_a_frame_with_an_unreadable_record_is_rendered_again(tmp_path):
    raw = small_config(frames=2)
    cfg, out = write_config(tmp_path, raw), tmp_path / "out"
    assert cli("render", cfg, "--out", out, "--quiet").returncode == 0
    frame = out / "frames" / "frame_0001.png"
    pixels, spec = images.read_image(frame)
    images.write_png(frame, pixels, {frame_records.DIGEST_KEY: spec.getattribute(frame_records.DIGEST_KEY),
                                 frame_records.RECORD_KEY: "{not json"})
    r = cli("assemble", out)
    assert r.returncode == 2, r.stderr
    assert re.fullmatch(r"error: \S+: 1 of 2 frames are missing or damaged \(1\); render them [^\n]*\n", r.stderr), \
        r.stderr
    r = cli("render", cfg, "--out", out)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("warning: frame 1: header unreadable; rendering it again\n") == 1, r.stderr
    assert "1 frames rendered, 1 already done" in r.stdout


@pytest.mark.slow
def test_bad_output_folders_are_refused_before_rendering(tmp_path):
    cfg = write_config(tmp_path, small_config(frames=1))
    a_file = tmp_path / "file"
    a_file.write_text("x")
    blocked = tmp_path / "blocked"
    (blocked / "frames").parent.mkdir()
    (blocked / "frames").write_text("x")
    for out, rule in ((a_file, "is a file, not a folder"), (Path("/proc/projrender-out"), "cannot create it"),
                      (blocked, "frames is a file, not a folder")):
        r = cli("render", cfg, "--out", out)
        assert r.returncode == 2, r.stderr
        assert re.fullmatch(rf"error: --out {re.escape(str(out))}: {rule}[^\n]*\n", r.stderr), r.stderr
    assert sorted(p.name for p in blocked.iterdir()) == ["frames"] and a_file.read_text() == "x"
    deep = tmp_path / "a" / "b" / "c"
    assert cli("render", cfg, "--out", deep, "--quiet").returncode == 0
    assert (deep / "frames" / "frame_0000.png").is_file()

