"""The manifest (``manifest.json``, or a shard's part): what a render made.

It holds the config digest and the validated config, the scene's triangle
counts and warnings, the animations, and every frame done with its record
(docs/reference/outputs.md). ``build`` writes its one form; ``read`` and
``check`` are what every reader (resume, assemble, the explorer) trusts of
a manifest on disk, which may be damaged or another config's.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from ..errors import ConfigError
from .folder import FRAME_FOLDERS

MANIFEST = "manifest.json"


def part_name(shard: tuple[int, int] | None) -> str:
    """The manifest's file name: manifest.json, or a shard's part."""
    return MANIFEST if shard is None else f"manifest.shard-{shard[0]}-of-{shard[1]}.json"


def build(*, version: str, name: str, source: str, digest: str, config_data: dict, frame_count: int,
          image: dict, panels: list[str], scene: dict, entries: list[dict], shard: tuple[int, int] | None = None,
          animations: dict | None = None, stale_animations: set[str] = frozenset(),
          figure: dict | None = None) -> dict:
    """The manifest of a render whose frames ``entries`` (their records, in
    frame order) are done; ``stale_animations``: animations of an earlier
    config, removed once the sweep is complete; ``figure``: the figure
    sheet's record (its cells, their dropped labels, its small text)."""
    return {
        "projrender": version,
        "name": name,
        "config": source,
        "config_digest": digest,
        "config_data": config_data,
        "frame_count": frame_count,
        "complete": len(entries) == frame_count,
        "shard": list(shard) if shard else None,
        "image": image,
        "panels": panels,
        "scene": scene,
        "animations": animations or {},
        "stale_animations": sorted(stale_animations),
        **({"figure": figure} if figure is not None else {}),
        "frames": entries,
    }


def read(path: Path) -> dict | None:
    """A manifest's JSON object, or None (missing, unreadable, not JSON, not an object)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def animation_files(m: dict | None) -> set[str]:
    """The animation files a manifest records (its own and earlier stale ones)."""
    if m is None:
        return set()
    animations = m.get("animations") if isinstance(m.get("animations"), dict) else {}
    files = {a.get("file") for a in animations.values() if isinstance(a, dict)}
    stale = m.get("stale_animations") if isinstance(m.get("stale_animations"), list) else []
    return {f for f in files | set(stale) if isinstance(f, str)}


def drop_if_stale(path: Path, digest: str) -> None:
    """A manifest from another config (or one that does not pass ``check``)
    must not outlive a restarted render."""
    m = checked(path)
    if path.is_file() and (m is None or m.get("config_digest") != digest):
        path.unlink()


#: Keys every manifest (part) has, with their types.
MANIFEST_KEYS = {"config_digest": str, "frame_count": int, "config_data": dict}
#: A sha256 or config digest: 64 lowercase hexadecimal digits.
HEX_DIGEST = re.compile(r"[0-9a-f]{64}")
#: The camera record's matrices (4x4 lists of finite numbers).
MATRIX_KEYS = ("clip_from_eye", "eye_from_world")


def check(path: Path, complete: bool = False) -> dict:
    """The manifest at ``path`` when every part of it that a reader uses has
    its form (``problem``); with ``complete``, also a complete render's
    (every frame of the sweep listed once). Else ConfigError naming the file,
    the key and the rule. The one check of every reader: resume, assemble,
    the explorer."""
    m = read(path)
    bad = "not a JSON object" if m is None else problem(m)
    if bad:
        raise ConfigError(f"{path}: not a projrender manifest ({bad}); render again to write it")
    listed = len(m.get("frames") or [])
    if complete and (m.get("complete") is not True or listed != m["frame_count"]):
        raise ConfigError(f"{path}: the render is not complete ({listed} of {m['frame_count']} frames; "
                          f"render every frame, or assemble its shards)")
    return m


def checked(path: Path) -> dict | None:
    """The manifest at ``path`` if ``check`` passes, else None (missing or not to be trusted)."""
    try:
        return check(path)
    except ConfigError:
        return None


def problem(m: dict) -> str | None:
    """The first thing wrong with manifest ``m`` as "key: rule", or None."""
    for key, kind in MANIFEST_KEYS.items():
        if not isinstance(m.get(key), kind) or isinstance(m.get(key), bool):
            return f"{key}: missing or not {kind.__name__}"
    if not HEX_DIGEST.fullmatch(m["config_digest"]):
        return "config_digest: not a digest"
    count = m["frame_count"]
    sweep = m["config_data"].get("sweep")
    if count < 1 or not isinstance(sweep, dict) or sweep.get("frames") != count:
        return "frame_count: not the config's sweep.frames"
    for key, kind in (("complete", bool), ("animations", dict), ("stale_animations", list), ("frames", list)):
        if key in m and not isinstance(m[key], kind):
            return f"{key}: not {kind.__name__}"
    for fmt, a in (m.get("animations") or {}).items():
        if not isinstance(a, dict) or not plain_file_name(a.get("file")):
            return f"animations.{fmt}.file: not a file name in the output folder"
    for i, name in enumerate(m.get("stale_animations") or []):
        if not plain_file_name(name):
            return f"stale_animations[{i}]: not a file name in the output folder"
    seen: set[int] = set()
    for i, e in enumerate(m.get("frames") or []):
        bad = entry_problem(e, count)
        if bad is None and e["index"] in seen:
            bad = f"index: frame {e['index']} listed twice"
        if bad:
            return f"frames[{i}].{bad}" if not bad.startswith("not ") else f"frames[{i}]: {bad}"
        seen.add(e["index"])
    return None


def entry_problem(e, count: int) -> str | None:
    """What is wrong with one frame entry (a frame record) of a sweep of
    ``count`` frames, as "key: rule", or None."""
    if not isinstance(e, dict):
        return "not an object"
    k = e.get("index")
    if not isinstance(k, int) or isinstance(k, bool) or not 0 <= k < count:
        return f"index: not a frame of the sweep (0 to {count - 1})"
    files = e.get("files")
    if not isinstance(files, dict) or not isinstance(files.get("frame"), str):
        return "files.frame: missing"
    for key, rel in files.items():
        if not frame_folder_path(rel):
            return f"files.{key}: not a relative path in a frame folder ({', '.join(FRAME_FOLDERS)})"
    sums = e.get("sha256", {})
    if not isinstance(sums, dict) or not all(isinstance(v, str) and HEX_DIGEST.fullmatch(v) for v in sums.values()):
        return "sha256: not a digest per file"
    if "O" in e and not (_finite(e["O"]) or e["O"] is None):
        return "O: not a number"
    cameras = e.get("cameras", {})
    if not isinstance(cameras, dict):
        return "cameras: not an object"
    for name, cam in cameras.items():
        if not isinstance(cam, dict):
            return f"cameras.{name}: not an object"
        for key in MATRIX_KEYS:
            if key in cam and not _matrix(cam[key]):
                return f"cameras.{name}.{key}: not a 4x4 matrix of finite numbers"
    return None


def plain_file_name(name) -> bool:
    """A file directly in the output folder: no separator, not hidden, not empty."""
    return isinstance(name, str) and bool(name) and "/" not in name and "\\" not in name and "\0" not in name \
        and not name.startswith(".")


def frame_folder_path(rel) -> bool:
    """A relative path below one of FRAME_FOLDERS: no absolute path, no
    ``..``, ``.`` or empty part, no backslash or NUL."""
    if not isinstance(rel, str) or "\\" in rel or "\0" in rel or rel.startswith("/"):
        return False
    parts = rel.split("/")
    return len(parts) >= 2 and parts[0] in FRAME_FOLDERS and all(p not in ("", ".", "..") for p in parts)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _matrix(m) -> bool:
    return isinstance(m, list) and len(m) == 4 and all(
        isinstance(row, list) and len(row) == 4 and all(_finite(v) for v in row) for row in m)
