"""Nothing is lost: every file is written atomically (docs/design.md, "Frames, files and determinism").

A file is written under a temporary name in its final folder, fsync'ed, then
renamed over the final name (``os.replace`` is atomic on POSIX), and the
folder is fsync'ed, so an interrupted batch leaves each file whole or absent.
Temporaries carry TMP_MARKER and the writer's host and process, so the next
run can remove those whose writer is gone. Every write and close is
checked; a failure raises ``WriteError`` naming the final file.
"""

from __future__ import annotations

import errno
import hashlib
import os
import socket
import stat
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

from ..errors import WriteError

#: Temporary files carry this marker, so leftovers of a killed run are easy to
#: find; their names also say which host and process wrote them.
TMP_MARKER = ".projrender-tmp"
HOST = socket.gethostname().replace(".", "_")


def fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


#: Text of the tools' messages (OpenImageIO, ffmpeg) for a full device.
NO_SPACE_TEXT = "No space left on device"


def write_error(final: Path, exc: OSError | None = None, reason: str = "") -> WriteError:
    """A WriteError for ``final``: the errno of ``exc``, or ENOSPC when the
    reason says so or the folder's device has no free block left (some
    writers lose a failed write silently)."""
    code = exc.errno if exc is not None and exc.errno else None
    reason = reason or (exc.strerror if exc is not None and exc.strerror else str(exc or "write failed"))
    if code is None and (NO_SPACE_TEXT in reason or _device_full(final.parent)):
        code = errno.ENOSPC
    return WriteError(code or errno.EIO, reason, str(final))


def _device_full(folder: Path) -> bool:
    try:
        return os.statvfs(folder).f_bavail == 0
    except OSError:
        return False


@contextmanager
def atomic_path(final: Path):
    """Yield a temporary path beside ``final``; on success it replaces ``final``.
    Any failure (of the writer, fsync or rename) removes the temporary, leaves
    ``final`` as it was and raises WriteError naming ``final``."""
    final = Path(final)
    tmp = temporary_name(final)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, final)
        fsync_dir(final.parent)
    except WriteError:
        raise
    except OSError as exc:
        raise write_error(final, exc) from None
    finally:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass


def check_writable(folder: Path) -> None:
    """Create and remove a temporary file in ``folder``; raises OSError if it cannot."""
    probe = Path(folder) / f".probe.{HOST}.{os.getpid()}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"
    fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    os.close(fd)
    probe.unlink()


#: A temporary file from another host is left alone this long (its writer may
#: still be running; on this host we can ask whether the writer is alive).
FOREIGN_TMP_SECONDS = 3600.0


def remove_stale_temporaries(folder: Path) -> int:
    """Delete temporary files under ``folder`` whose writer is gone (a killed
    render): on this host, when their process no longer exists; from other
    hosts, when older than FOREIGN_TMP_SECONDS. Only regular files whose
    name carries TMP_MARKER go; symbolic links are never followed.
    Returns how many went."""
    removed = 0
    temporaries = [Path(top) / name for top, _, names in os.walk(folder)  # os.walk descends into no link
                   for name in names if name.endswith(TMP_MARKER)]
    for tmp in sorted(temporaries):
        try:
            st = tmp.lstat()
        except FileNotFoundError:  # its writer finished meanwhile
            continue
        if not stat.S_ISREG(st.st_mode):
            continue
        if writer_gone(tmp.name, st.st_mtime):
            tmp.unlink(missing_ok=True)
            removed += 1
    return removed


def temporary_name(final: Path) -> Path:
    """A hidden name beside ``final`` carrying this host and process and TMP_MARKER."""
    return final.parent / f".{final.name}.{HOST}.{os.getpid()}.{uuid.uuid4().hex[:8]}{TMP_MARKER}"


def writer_gone(name: str, mtime: float) -> bool:
    """Whether the process that made the temporary ``name`` (temporary_name's
    form) is gone: on this host, when it no longer exists; from another
    host, when the file is older than FOREIGN_TMP_SECONDS."""
    parts = name[: -len(TMP_MARKER)].split(".")
    host, pid = (parts[-3], parts[-2]) if len(parts) >= 3 else ("", "")
    if host == HOST and pid.isdigit():
        return not (int(pid) == os.getpid() or _alive(int(pid)))
    return time.time() - mtime >= FOREIGN_TMP_SECONDS


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_text(path: Path, text: str) -> None:
    """Write a text file (SVG, JSON), atomically; every write and the close
    are checked (a failure raises WriteError)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def write_bytes(path: Path, data: bytes) -> None:
    """Write a binary file (PDF, say), atomically; a failure raises WriteError."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
