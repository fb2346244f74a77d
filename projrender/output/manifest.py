"""The manifest (``manifest.json``, or a shard's part): what a render made.

It holds the config digest and the validated config, the scene's triangle
counts and warnings, the animations, and every frame done with its record
(docs/reference/outputs.md). ``build`` writes its one form; ``read`` and
``check`` are what every reader (resume, assemble, the explorer) trusts of
a manifest on disk, which may be damaged or another config's.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import ConfigError

MANIFEST = "manifest.json"


def part_name(shard: tuple[int, int] | None) -> str:
    """The manifest's file name: manifest.json, or a shard's part."""
    return MANIFEST if shard is None else f"manifest.shard-{shard[0]}-of-{shard[1]}.json"


def build(*, version: str, name: str, source: str, digest: str, config_data: dict, frame_count: int,
          image: dict, panels: list[str], scene: dict, entries: list[dict], shard: tuple[int, int] | None = None,
          animations: dict | None = None, stale_animations: set[str] = frozenset()) -> dict:
    """The manifest of a render whose frames ``entries`` (their records, in
    frame order) are done; ``stale_animations``: animations of an earlier
    config, removed once the sweep is complete."""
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
        "frames": entries,
    }


#: Keys every manifest (part) has, with their types, for assemble.
MANIFEST_KEYS = {"config_digest": str, "frame_count": int, "config_data": dict}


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
    """A manifest from another config (or one that cannot be read) must not
    outlive a restarted render."""
    m = read(path)
    if path.is_file() and (m is None or m.get("config_digest") != digest):
        path.unlink()


def check(path: Path) -> dict:
    """The manifest at ``path`` if it has every key of MANIFEST_KEYS with its
    type, else ConfigError naming the file and what is wrong."""
    m = read(path)
    bad = "not a JSON object" if m is None else next(
        (f"{k}: missing or not {t.__name__}" for k, t in MANIFEST_KEYS.items() if not isinstance(m.get(k), t)), None)
    if bad:
        raise ConfigError(f"{path}: not a projrender manifest ({bad}); render again to write it")
    return m
