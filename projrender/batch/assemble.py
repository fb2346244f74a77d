"""``assemble``: merge a render's manifest parts (the shards of a job array,
or an earlier run) into manifest.json, checking every frame on disk, and
finish the sweep from its frames alone (no config file, no scene)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..pipeline.jobs import frame_ranges
from ..pipeline.records import frame_files
from ..output import manifest
from ..output.folder import output_lock
from ..schema.config import Config
from .finish import Products, finish_assembled
from .resume import verify_frame


@dataclass
class Assembled:
    manifest: Path
    frames: int
    animations: dict
    products: Products | None = None  # what was made and how long each step took


def assemble(out_dir: Path, formats: list[str] | None = None, fps: float | None = None,
             wait: bool = False) -> Assembled:
    """Merge the manifest parts in ``out_dir`` (shards, or an earlier run) into
    manifest.json, checking every frame on disk, and build the animations.
    Holds the folder's lock (``wait``: for another holder)."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise ConfigError(f"{out_dir}: not a folder; give a render's output folder")
    with output_lock(out_dir, wait=wait):
        return _assemble(out_dir, formats, fps)


def _assemble(out_dir: Path, formats: list[str] | None, fps: float | None) -> Assembled:
    parts = sorted(out_dir.glob("manifest.shard-*.json"))
    if (out_dir / manifest.MANIFEST).is_file():
        parts.append(out_dir / manifest.MANIFEST)
    if not parts:
        raise ConfigError(f"{out_dir}: no manifest.json or manifest.shard-*.json to assemble")
    loaded = [manifest.check(p) for p in parts]
    digests = {m["config_digest"] for m in loaded}
    if len(digests) > 1:
        names = ", ".join(p.name for p in parts)
        raise ConfigError(f"{out_dir}: manifest parts come from different configs ({names}); "
                          f"render the shards again with one config")
    first = loaded[0]
    digest, count = first["config_digest"], first["frame_count"]
    try:
        cfg = Config.model_validate(first["config_data"])
    except ValueError as exc:
        detail = str(exc).splitlines()[1] if len(str(exc).splitlines()) > 1 else str(exc)
        raise ConfigError(f"{parts[0]}: config_data: not a valid config ({detail}); render again") from None
    entries, missing = [], []
    for k in range(count):
        record = verify_frame(out_dir, frame_files(cfg, count, k), digest, warn=False)  # listed below
        (entries.append(record) if record is not None else missing.append(k))
    if missing:
        raise ConfigError(f"{out_dir}: {len(missing)} of {count} frames are missing or damaged "
                          f"({frame_ranges(missing)}); render them (projrender render CONFIG resumes)")
    products = finish_assembled(out_dir, cfg, first, entries, formats, fps)
    return Assembled(out_dir / manifest.MANIFEST, len(entries), products.animations, products)
