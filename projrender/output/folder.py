"""The output folder: checked and created before anything is rendered, locked
while a render or assemble runs (a second one is refused or waits), and
the folders whose numbered files belong to frames."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError
from .atomic import TMP_MARKER, check_writable

#: Subfolders whose numbered files belong to frames (stale ones are removed).
FRAME_FOLDERS = ("frames", "aov", "rays", "panels", "vector")
#: The output folder's lock (not an output: it stays, unlocked, after a run).
LOCK_FILE = ".projrender.lock"


def prepare_output(out_dir: Path, label: str = "output folder") -> None:
    """Create the output folder (and its parents) and check that files can be
    written in it, before anything is rendered. ``label`` names the setting in
    messages (e.g. --out). Raises ConfigError."""
    out = Path(out_dir)
    where = f"{label} {out}"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{where}: is a file, not a folder; give a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot create it ({exc.strerror}); give a writable folder") from None
    for name in FRAME_FOLDERS:
        if (out / name).exists() and not (out / name).is_dir():
            raise ConfigError(f"{where}: {name} is a file, not a folder; move it away")
    link = next(linked_folders(out), None)
    if link is not None:
        raise ConfigError(f"{where}: {link.relative_to(out).as_posix()} is a symbolic link to "
                          f"{os.readlink(link)}; projrender writes and deletes only inside its output folder: "
                          f"replace the link by a folder")
    try:
        check_writable(out)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot write there ({exc.strerror}); give a writable folder") from None


@contextmanager
def output_lock(out_dir: Path, wait: bool = False, shared: bool = False):
    """Hold the output folder's lock (flock on LOCK_FILE, which names the
    holder's pid, host and start time) while the block runs. Another holder
    means ConfigError, or waiting for it with ``wait``. ``shared``: shards of
    a job array may hold it together; a whole render or assemble may not."""
    out = Path(out_dir)
    path = out / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create its lock file {LOCK_FILE} ({exc.strerror})") from None
    try:
        mode = fcntl.LOCK_SH if shared else fcntl.LOCK_EX
        try:
            fcntl.flock(fd, mode if wait else mode | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(f"{out}: locked by {_lock_holder(fd)}; wait for it or use --wait") from None
        holder = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%d %H:%M:%S %Z", time.localtime())}
        if not shared:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(holder) + "\n").encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def _lock_holder(fd: int) -> str:
    try:
        h = json.loads(os.pread(fd, 4096, 0).decode())
        return f"process {int(h['pid'])} on {h['host']} (started {h['started']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


#: Folders of the output folder that projrender writes into (besides FRAME_FOLDERS).
PRODUCT_FOLDERS = ("explorer",)


def linked_folders(out_dir: Path):
    """Each symbolic link where projrender would write a folder: one of
    FRAME_FOLDERS or PRODUCT_FOLDERS, or a folder below one (panels/NAME/),
    linked to anywhere. Links are never followed."""
    for name in FRAME_FOLDERS + PRODUCT_FOLDERS:
        root = Path(out_dir) / name
        if root.is_symlink():
            yield root
        elif root.is_dir():
            yield from (path for path, kind in walk(root) if kind == "link" and path.is_dir())


def inside(out_dir: Path, rel: str) -> Path | None:
    """``out_dir / rel`` when ``rel`` is a relative path (no ``..``) to a
    regular file reached through no symbolic link, else None: a file a
    reader may trust to be the output folder's own."""
    if not isinstance(rel, str) or not rel or rel.startswith("/") or "\0" in rel:
        return None
    path = Path(out_dir)
    for part in rel.split("/"):
        if part in ("", ".", ".."):
            return None
        path = path / part
        if path.is_symlink():
            return None
    return path if path.is_file() else None


def walk(root: Path):
    """(path, kind) of everything below ``root`` in sorted order, kind "file"
    (a regular file), "link" (a symbolic link, to anything: never followed
    nor descended into) or "other"; folders are descended into, not listed."""
    root = Path(root)
    try:
        entries = sorted(os.scandir(root), key=lambda e: e.name)
    except OSError:
        return
    for entry in entries:
        path = root / entry.name
        if entry.is_symlink():
            yield path, "link"
        elif entry.is_dir(follow_symlinks=False):
            yield from walk(path)
        else:
            yield path, "file" if entry.is_file(follow_symlinks=False) else "other"


def frame_folder_files(out_dir: Path):
    """(folder, path, kind) of everything under the FRAME_FOLDERS of
    ``out_dir`` (``walk``'s kinds: links are listed, never followed),
    temporaries aside, in sorted order."""
    for folder in FRAME_FOLDERS:
        root = Path(out_dir) / folder
        if root.is_dir() and not root.is_symlink():
            for path, kind in walk(root):
                if TMP_MARKER not in path.name:
                    yield folder, path, kind
