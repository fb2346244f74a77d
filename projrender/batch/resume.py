"""Which frames are done: a frame is done when its PNG (written last, carrying
the frame's record and the config digest in its header) and every other
file of the frame read back cleanly with the digest and the sha256 its
record gives. A rerun renders exactly the frames that are not done."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from ..pipeline.jobs import Job
from ..pipeline.records import DIGEST_KEY, RECORD_KEY, frame_files
from ..output.atomic import sha256_file
from ..output.images import decode_problem, png_complete, read_attributes

log = logging.getLogger("projrender")

#: Keys of a frame record (the frame PNG's projrender:record) that verification reads.
RECORD_KEYS = {"index": int, "files": dict, "sha256": dict, "cameras": dict}


def read_record(head: dict) -> dict | None:
    """The frame record in a frame PNG's header, or None if it is not JSON or
    lacks a key of RECORD_KEYS."""
    try:
        record = json.loads(head[RECORD_KEY])
    except (KeyError, TypeError, ValueError):
        return None
    if not isinstance(record, dict) or not all(isinstance(record.get(k), t) for k, t in RECORD_KEYS.items()):
        return None
    return record


def verify_frame(out_dir: Path, files: dict[str, str], digest: str, warn: bool = True) -> dict | None:
    """The record of a frame that is done, or None. Done: the frame PNG ends
    with IEND, decodes to the last pixel and carries ``digest`` and a record
    naming ``files``; every other file is there with the sha256 the record
    gives. A header that cannot be read is logged (with ``warn``)."""
    out_dir = Path(out_dir)
    frame = out_dir / files["frame"]
    if not frame.is_file():
        return None
    head = read_attributes(frame)
    if head is None or head.get(DIGEST_KEY) != digest:  # another config's frame, or a damaged one
        problem = damage(frame)
        if problem and warn:
            log.warning(f"{frame_label(files)}: {files['frame']} is damaged ({problem}); rendering it again")
        return None
    record = read_record(head)
    if record is None:
        if warn:
            log.warning(f"{frame_label(files)}: header unreadable; rendering it again")
        return None
    if record["files"] != files:
        return None
    for key, rel in files.items():
        if key == "frame":
            continue
        path = out_dir / rel
        try:
            if not path.is_file() or record["sha256"].get(key) != sha256_file(path):
                return None
        except OSError:
            return None
    problem = damage(frame)
    if problem is not None:
        if warn:
            log.warning(f"{frame_label(files)}: {files['frame']} is damaged ({problem}); rendering it again")
        return None
    return record


def damage(frame: Path) -> str | None:
    """Why a frame PNG is damaged (cut short before its IEND chunk, or not
    decoding to the last pixel), in one line; None when it is whole."""
    return "cut short: no IEND chunk" if not png_complete(frame) else decode_problem(frame)


def frame_label(files: dict[str, str]) -> str:
    stem = Path(files["frame"]).stem.rsplit("_", 1)[-1]
    return f"frame {int(stem)}" if stem.isdigit() else files["frame"]


def all_done(job: Job, records: dict[int, dict]) -> list[dict]:
    """The record of every frame of the sweep that is done, in frame order:
    ``records`` (known done), the others verified on disk."""
    out = []
    for k in range(len(job.frames)):
        record = records.get(k) or verify_frame(job.out_dir, frame_files(job.config, len(job.frames), k), job.digest, warn=False)
        if record is not None:
            out.append(record)
    return out
