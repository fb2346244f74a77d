"""Files an earlier config left in the output folder: numbered frame files past
the end of the sweep, files in the frame folders this config does not make,
and animations of an earlier name or format."""

from __future__ import annotations

import logging
from pathlib import Path

from ..pipeline.jobs import Job
from ..pipeline.records import frame_files
from ..output.folder import frame_folder_files
from ..products.animation import file_name

log = logging.getLogger("projrender")


def remove_stale_frames(job: Job) -> int:
    """Remove numbered frame files past the end of the sweep (left by a longer,
    older config): they can never belong to this one."""
    n = len(job.frames)
    removed = 0
    for _, path in frame_folder_files(job.out_dir):
        stem = path.stem.rsplit("_", 1)[-1]
        if stem.isdigit() and int(stem) >= n:
            path.unlink()
            removed += 1
    return removed


def remove_stale_outputs(job: Job, old_animations: set[str]) -> int:
    """After a complete render: remove the files in FRAME_FOLDERS that the
    config does not make (AOVs, separate panels or SVGs turned off, another
    frame count), and the animations an earlier manifest recorded that this
    config does not make (another name or format). Logs what went."""
    keep = {rel for k in range(len(job.frames)) for rel in frame_files(job.config, len(job.frames), k).values()}
    current = {file_name(job.config.name, fmt) for fmt in job.config.output.animation}
    gone: dict[str, int] = {}
    for folder, path in frame_folder_files(job.out_dir):
        if path.relative_to(job.out_dir).as_posix() not in keep:
            path.unlink()
            gone[folder + "/"] = gone.get(folder + "/", 0) + 1
    for name in sorted(old_animations - current):
        path = job.out_dir / name
        if Path(name).name == name and path.is_file():
            path.unlink()
            gone[name] = gone.get(name, 0) + 1
    n = sum(gone.values())
    if n:
        log.warning(f"removed {n} stale file{'s' if n > 1 else ''} ({', '.join(gone)})")
    return n
