"""Files an earlier config left in the output folder: numbered frame files past
the end of the sweep, files in the frame folders this config does not make,
animations of an earlier name or format, and a figure this config has none of.

projrender removes only what it can prove it made: a file whose sha256 a
frame record lists (in a frame PNG's header or the manifest) under its path,
or one carrying projrender's mark (the config digest in a PNG's or EXR's
header, a sidecar's or vector file's digest). It never follows a symbolic
link; what it cannot prove is left in place and named. Both are logged.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

from ..output.atomic import sha256_file
from ..output.folder import frame_folder_files
from ..output.formats import VECTORS
from ..output.images import read_attributes
from ..pipeline.jobs import Job
from ..pipeline.records import DIGEST_KEY, RECORD_KEY, frame_files
from ..products.animation import file_name
from ..products.figure import FIGURE, FIGURE_KEY
from .resume import read_record

log = logging.getLogger("projrender")

FIGURE_STEM = Path(FIGURE)
#: How many paths a message names before it counts the rest.
NAMED_PATHS = 5


@dataclass
class Sweep:
    """What a sweep of the output folder removed and left (paths relative to it)."""

    removed: list[str] = field(default_factory=list)
    left: list[str] = field(default_factory=list)

    def log(self, what: str, left: bool = True) -> None:
        """Warn of what was removed (counted by folder) and, with ``left``, name what was left."""
        if self.removed:
            log.warning(f"removed {_count(self.removed)} {what} ({_folders(sorted(self.removed))})")
        if self.left and left:
            log.warning(f"left {_count(self.left)} that projrender did not make or cannot prove it made "
                        f"({_names(self.left)}); move {'it' if len(self.left) == 1 else 'them'} away")


def _count(paths: list[str]) -> str:
    return f"{len(paths)} file{'s' if len(paths) != 1 else ''}"


def _folders(paths: list[str]) -> str:
    """"aov/ 4, panels/ 2, old.gif": files counted by their top folder."""
    counts: dict[str, int] = {}
    for rel in paths:
        top = rel.split("/", 1)[0] + "/" if "/" in rel else rel
        counts[top] = counts.get(top, 0) + 1
    return ", ".join(f"{top} {n}" if top.endswith("/") else top for top, n in counts.items())


def _names(paths: list[str]) -> str:
    paths = sorted(paths)
    named = ", ".join(paths[:NAMED_PATHS])
    return named + (f" and {len(paths) - NAMED_PATHS} more" if len(paths) > NAMED_PATHS else "")


def recorded_files(out_dir: Path, manifests=()) -> dict[str, str]:
    """{path relative to out_dir: sha256} of every file a frame record lists:
    the records in the frame PNGs' headers and in ``manifests`` (dicts or None)."""
    records = []
    for folder, path, kind in frame_folder_files(out_dir):
        if folder == "frames" and kind == "file" and path.suffix == ".png":
            head = read_attributes(path)
            record = read_record(head) if head is not None and RECORD_KEY in head else None
            if record is not None:
                records.append(record)
    for m in manifests:
        frames = m.get("frames") if isinstance(m, dict) else None
        records += [e for e in frames if isinstance(e, dict)] if isinstance(frames, list) else []
    out = {}
    for record in records:
        files, sums = record.get("files"), record.get("sha256")
        if isinstance(files, dict) and isinstance(sums, dict):
            out.update({rel: sums[key] for key, rel in files.items()
                        if isinstance(rel, str) and isinstance(sums.get(key), str)})
    return out


def carries_mark(path: Path) -> bool:
    """Whether the file carries what projrender writes into each of its files:
    the digest key in a PNG's or EXR's header (a frame PNG's record too), a
    sidecar's digest and frame, a vector file's digest."""
    suffix = path.suffix.lower()
    if suffix in (".png", ".exr"):
        head = read_attributes(path)
        return head is not None and (DIGEST_KEY in head or FIGURE_KEY in head)
    if suffix == ".json":
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return False
        return isinstance(data, dict) and isinstance(data.get("digest"), str) and "frame" in data
    vector = next((fmt for _, fmt in VECTORS.items() if fmt.suffix == suffix), None)
    return vector is not None and vector.digest(path) is not None


def _ours(path: Path, rel: str, recorded: dict[str, str]) -> bool:
    try:
        if rel in recorded and sha256_file(path) == recorded[rel]:
            return True
    except OSError:
        return False
    return carries_mark(path)


def _remove(out_dir: Path, doomed, recorded: dict[str, str]) -> Sweep:
    """Remove each file of the frame folders for which doomed(rel) holds and
    that is provably ours; a link or anything unproven is left."""
    sweep = Sweep()
    for _, path, kind in frame_folder_files(out_dir):
        rel = path.relative_to(out_dir).as_posix()
        if not doomed(rel):
            continue
        if kind == "file" and _ours(path, rel, recorded):
            path.unlink()
            sweep.removed.append(rel)
        else:
            sweep.left.append(rel)
    return sweep


def _frame_number(rel: str) -> int | None:
    stem = Path(rel).stem.rsplit("_", 1)[-1]
    return int(stem) if stem.isdigit() else None


def remove_stale_frames(job: Job, recorded: dict[str, str]) -> Sweep:
    """Before a render: remove numbered frame files past the end of the sweep
    (left by a longer, older config: they can never belong to this one);
    ``recorded``: recorded_files of the folder before the render."""
    n = len(job.frames)
    sweep = _remove(job.out_dir, lambda rel: (_frame_number(rel) or 0) >= n, recorded)
    sweep.log("past the sweep's last frame", left=False)  # what is left is named once, after the render
    return sweep


def remove_stale_outputs(job: Job, old_animations: set[str], recorded: dict[str, str]) -> Sweep:
    """After a complete render: remove the files in FRAME_FOLDERS that the
    config does not make (AOVs, separate panels or SVGs turned off, another
    frame count), the animations an earlier manifest recorded that this
    config does not make (another name or format), and a figure.png of ours
    when the config has no figure. ``recorded``: recorded_files of the
    folder before the render (the records of an earlier config's frames)."""
    keep = {rel for k in range(len(job.frames)) for rel in frame_files(job.config, len(job.frames), k).values()}
    out = job.out_dir
    sweep = _remove(out, lambda rel: rel not in keep, recorded)
    current = {file_name(job.config.name, fmt) for fmt in job.config.output.animation}
    for name in sorted(old_animations - current):  # named by our manifest, in the folder itself
        path = out / name
        if Path(name).name == name and path.is_file() and not path.is_symlink():
            path.unlink()
            sweep.removed.append(name)
    if job.config.figure is None:  # a figure sheet of an earlier config
        for path in [out / FIGURE] + [out / FIGURE_STEM.with_suffix(fmt.suffix) for _, fmt in VECTORS.items()]:
            if path.is_symlink() or not path.is_file():
                sweep.left += [path.name] if path.is_symlink() else []
            elif carries_mark(path):
                path.unlink()
                sweep.removed.append(path.name)
            else:
                sweep.left.append(path.name)
    sweep.log("of an earlier config")
    return sweep
