"""From live to batch: a page's keyframes as a sweep, its state as a figure.

A saved sweep holds each keyframe for HOLD_FRAMES frames and moves from one
to the next in BETWEEN_FRAMES frames, every key that differs between
keyframes interpolated linearly (a ``vary`` list, one value per frame) and
every other key, the pins included, given once. The last frame of each
hold is the keyframe as the page showed it: the same config, and (the
frame before it being the same state) no matrix entry highlighted as
changed, as a lone state shows none. A figure is the state rendered by
``projrender.render`` itself, as a one-frame sweep with its PDF.

Everything is written under the live folder (``live_folder``: the
config's output folder with ``-live`` appended), each file under a new
number, never over an existing one; mesh paths are rewritten to point from
there to the same files.
"""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Sequence

from ..batch.sweep import render_sweep
from ..errors import ConfigError
from ..output.atomic import temporary_name
from ..pipeline.jobs import job_from_dict
from ..schema.config import Config
from ..schema.schedule import set_path
from . import state as live_state

#: Frames each keyframe is held, and frames of motion between two keyframes (at 24 fps: 0.5 s and 1 s).
HOLD_FRAMES = 12
BETWEEN_FRAMES = 24
#: The most keyframes a sweep is saved from, and files of one kind a live folder numbers.
MAX_KEYFRAMES = 64
MAX_NUMBERED = 9999
#: Top-level keys a saved sweep or figure does not take from the loaded config
#: (its figure picks frames of another sweep; its folder is the saved file's own).
DROPPED = ("sweep", "figure")


def live_folder(cfg: Config) -> Path:
    """Where a page's saves go: the config's output folder, ``-live`` appended."""
    return Path(f"{cfg.output.dir or f'outputs/{cfg.name}'}-live")


def config_value(cfg: Config, key: str):
    """The value of dotted ``key`` in a validated config (defaults included),
    as YAML holds it (tuples as lists)."""
    node = cfg
    for part in key.split("."):
        node = node[part] if isinstance(node, dict) else node[int(part)] if isinstance(node, list) \
            else getattr(node, part)
    return list(node) if isinstance(node, tuple) else node


def _unset(session, cfg: Config, key: str):
    """A key's value in a keyframe that did not set it: the config's (as
    written, for the top-level keys a page sets: a theme is its name)."""
    if key in live_state.TOP_KEYS:
        return session.raw.get(key, cfg.theme.name if key == "theme" else config_value(cfg, key))
    return config_value(cfg, key)


def _numeric(value) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    return isinstance(value, list) and bool(value) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                          for v in value)


def _lerp(a, b, t: float):
    if isinstance(a, list):
        return [float(x + t * (y - x)) for x, y in zip(a, b)]
    return float(a + t * (b - a))


def sweep_from_keyframes(session, keyframes: Sequence, hold: int = HOLD_FRAMES,
                         between: int = BETWEEN_FRAMES) -> tuple[dict, list[int]]:
    """(the saved sweep's config mapping, the frame of each keyframe).
    ConfigError for no keyframe, a bad one, or keyframes that differ in a
    key no sweep can vary (a layer's switch, the theme)."""
    if not isinstance(keyframes, list) or not 1 <= len(keyframes) <= MAX_KEYFRAMES:
        raise ConfigError(f"keyframes: 1 to {MAX_KEYFRAMES} states")
    states = []  # per keyframe: its flat values and its validated config
    for i, state in enumerate(keyframes):
        try:
            values, _, cfg = session.resolve(state)
        except ConfigError as exc:
            raise ConfigError(f"keyframes[{i}]: {exc}") from None
        states.append((values, cfg))
    keys = list(dict.fromkeys(key for flat, _ in states for key in flat))
    values = {key: [flat[key] if key in flat else _unset(session, cfg, key) for flat, cfg in states] for key in keys}
    frames, at = [], []
    for i in range(len(states)):
        if i:
            frames += [("lerp", i, j / (between + 1)) for j in range(1, between + 1)]
        frames += [("key", i, 0.0)] * hold
        at.append(len(frames) - 1)
    data = copy.deepcopy(session.raw)
    for key in DROPPED:
        data.pop(key, None)
    vary = {}
    for key, seq in values.items():
        if all(v == seq[0] for v in seq):
            set_path(data, key, copy.deepcopy(seq[0]))
        elif all(_numeric(v) for v in seq):
            vary[key] = [seq[i] if kind == "key" else _lerp(seq[i - 1], seq[i], t) for kind, i, t in frames]
        else:
            raise ConfigError(f"keyframes: they differ in {key} ({', '.join(map(repr, dict.fromkeys(map(str, seq))))})"
                              f", which a sweep cannot vary; give every keyframe the same")
    for key, value in session.pins.items():
        set_path(data, key, copy.deepcopy(value))
    data["sweep"] = {"frames": len(frames), **({"vary": vary} if vary else {})}
    return data, at


def _rebased_meshes(data: dict, base_dir: Path, folder: Path) -> dict:
    """``data`` with each mesh path relative to ``folder`` instead of ``base_dir``."""
    for obj in (data.get("scene") or {}).get("objects") or []:
        if isinstance(obj, dict) and obj.get("mesh"):
            obj["mesh"] = os.path.relpath((Path(base_dir) / obj["mesh"]).resolve(), Path(folder).resolve())
    return data


def _claim(folder: Path, stem: str, suffix: str, make) -> Path:
    """The first ``stem-NNNN`` + ``suffix`` in ``folder`` that ``make(path)``
    creates (it returns False where something already is): never over a file."""
    for n in range(1, MAX_NUMBERED + 1):
        path = folder / f"{stem}-{n:04d}{suffix}"
        if not os.path.lexists(path) and make(path):
            return path
    raise ConfigError(f"{folder}: {MAX_NUMBERED} {stem} files already; move some away")


def _write_new(path: Path, text: str) -> bool:
    """Write ``text`` to ``path`` whole, only if no file is there (a hard link
    of a finished temporary: whole or absent, never over another file)."""
    temp = temporary_name(path)
    temp.write_text(text, encoding="utf-8")
    try:
        os.link(temp, path)
        return True
    except FileExistsError:
        return False
    finally:
        temp.unlink()


def _new_folder(path: Path) -> bool:
    try:
        path.mkdir()
        return True
    except FileExistsError:
        return False


def save_sweep(session, keyframes: Sequence) -> dict:
    """Write the keyframes' sweep as a new YAML file; what was written:
    {path, frames, keyframe_frames}."""
    data, at = sweep_from_keyframes(session, keyframes)
    folder = live_folder(session.base)
    folder.mkdir(parents=True, exist_ok=True)
    head = (f"# Saved by projrender serve from {session.path}: {len(at)} keyframes, at frames "
            f"{', '.join(map(str, at))}.\n")

    def write(path: Path) -> bool:  # the name and the mesh paths are the file's own
        named = copy.deepcopy(data)
        named["name"] = f"{session.base.name}-live-{path.stem.rsplit('-', 1)[1]}"
        named.setdefault("output", {}).pop("dir", None)
        return _write_new(path, head + live_state.dump_yaml(_rebased_meshes(named, session.job.base_dir, folder)))

    path = _claim(folder, "sweep", ".yaml", write)
    return {"path": str(path), "frames": data["sweep"]["frames"], "keyframe_frames": at}


def save_figure(session, state) -> dict:
    """Render the state as a one-frame sweep, as ``projrender render`` does
    (``render_sweep``: its PNG frame and its PDF, the batch's code), into a
    new folder; {folder, files}."""
    raw, _ = session.state_config(state)
    data = copy.deepcopy(raw)
    for key in DROPPED:
        data.pop(key, None)
    base = live_folder(session.base)
    base.mkdir(parents=True, exist_ok=True)
    out = _claim(base, "figure", "", _new_folder)
    data["name"] = f"{session.base.name}-{out.name}"
    data["output"] = {**(data.get("output") or {}), "vector": ["pdf"], "animation": [], "aovs": [],
                      "explorer": False, "panels": "combined"}
    data["output"].pop("dir", None)
    data.update(executor="local", workers=1)  # here, whatever the config schedules its sweeps on
    data.pop("scheduler", None)
    job = job_from_dict(data, out, session.job.base_dir, f"{session.path} (figure)", session.job.threads)
    summary = render_sweep(job, threads=session.job.threads, out_label="live folder")
    record = json.loads(summary.manifest.read_text())["frames"][0]["files"]
    return {"folder": str(out), "files": [str(out / record["frame"]), str(out / record["vector_pdf"])]}
