"""Multi-file products (the explorer, a reference set) are built beside the
old one and swapped in only when complete: after any failure the folder is
either the old product or the whole new one.

``staged_folder(final)`` yields a fresh hidden folder beside ``final``
(TMP_MARKER, this host and process in its name); when the block ends
cleanly it takes ``final``'s place in one step (Linux's renameat2 with
RENAME_EXCHANGE; elsewhere two renames, with the old one kept until the new
one is in place), and the old content is removed. A folder left by a killed
process is removed by the next run (``remove_stale_staging``).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import stat
from contextlib import contextmanager
from pathlib import Path

from ..errors import RemoveError, WriteError
from .atomic import TMP_MARKER, fsync_dir, sha256_file, temporary_name, writer_gone

#: renameat2 flag: swap two existing paths atomically.
RENAME_EXCHANGE = 2
#: renameat2's "relative to the working folder" file descriptor.
AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` in one step; False when the system cannot (no
    renameat2, or a file system without RENAME_EXCHANGE)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def swap_in(new: Path, final: Path) -> None:
    """Put the folder ``new`` at ``final`` (which may exist: its content goes)."""
    new, final = Path(new), Path(final)
    if not final.exists() and not final.is_symlink():
        os.rename(new, final)
    elif _exchange(new, final):
        remove_tree(new)  # now the old content
    else:
        old = temporary_name(final)
        os.rename(final, old)
        os.rename(new, final)
        remove_tree(old)
    fsync_dir(final.parent)


@contextmanager
def staged_folder(final: Path):
    """Yield a fresh folder beside ``final`` to build the new product in; it
    replaces ``final`` when the block ends without an exception and is
    removed (``final`` untouched) when it raises."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    new = temporary_name(final)
    new.mkdir()
    try:
        yield new
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise
    try:
        swap_in(new, final)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise


@contextmanager
def staged_files(finals):
    """Yield {final path: temporary path beside it} for a product of several
    files (a figure and its vector files, the animations of a sweep): the
    block writes each temporary; when it ends cleanly they are renamed over
    the finals one after another (microseconds apart, each file carrying the
    digest it belongs to), and when it raises they are removed and every
    final is as it was."""
    staged = {Path(f): temporary_name(Path(f)) for f in finals}
    try:
        try:
            yield staged
        except WriteError as exc:  # name the file the user knows, not its temporary
            final = next((f for f, tmp in staged.items() if str(tmp) == exc.filename), None)
            if final is None:
                raise
            raise WriteError(exc.errno, exc.strerror, str(final)) from None
        for final, tmp in staged.items():
            os.replace(tmp, final)
        for folder in {final.parent for final in staged}:
            fsync_dir(folder)
    finally:
        for tmp in staged.values():
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()


def rebuild_folder(final: Path, copies: dict[str, Path], removals: set[str]) -> None:
    """Make the folder ``final`` hold what it holds now, less ``removals`` and
    with ``copies`` ({relative path: source file}) added or replaced, in one
    step: the new content is built beside it (unchanged files hard-linked,
    links kept as links), each copy checked against its source's sha256,
    then swapped in. On any failure ``final`` is as it was; OSError."""
    final = Path(final)
    with staged_folder(final) as new:
        for rel, path, kind in _entries(final):
            if rel in removals or rel in copies:
                continue
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            if kind == "link":
                os.symlink(os.readlink(path), new / rel)
            else:
                try:
                    os.link(path, new / rel, follow_symlinks=False)
                except OSError:
                    shutil.copy2(path, new / rel)
        for rel, src in sorted(copies.items()):
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, new / rel)
            if sha256_file(new / rel) != sha256_file(src):
                raise OSError(errno.EIO, "the copy differs from its source", str(final / rel))


def _entries(folder: Path):
    """(relative path, path, "file" or "link") of what ``folder`` holds, links not followed."""
    if not is_plain_folder(folder):
        return
    for top, dirs, files in os.walk(folder):
        for name in sorted(dirs + files):
            path = Path(top) / name
            if path.is_symlink():
                yield path.relative_to(folder).as_posix(), path, "link"
            elif path.is_file():
                yield path.relative_to(folder).as_posix(), path, "file"


def remove_tree(path: Path) -> None:
    """Remove a folder and everything in it (links are removed, never
    followed); an OSError names the path that could not be removed."""
    def failed(function, name, exc_info):
        exc = exc_info[1]
        raise RemoveError(getattr(exc, "errno", None) or errno.EIO, getattr(exc, "strerror", None) or str(exc),
                          str(name)) from None

    shutil.rmtree(path, onerror=failed)


def remove_stale_staging(folder: Path) -> int:
    """Remove the staging folders directly in ``folder`` whose process is gone
    (``atomic.writer_gone``). Returns how many went."""
    removed = 0
    for entry in sorted(os.scandir(folder), key=lambda e: e.name) if Path(folder).is_dir() else ():
        if entry.name.endswith(TMP_MARKER) and entry.is_dir(follow_symlinks=False):
            if writer_gone(entry.name, entry.stat(follow_symlinks=False).st_mtime):
                remove_tree(Path(entry.path))
                removed += 1
    return removed


def is_plain_folder(path: Path) -> bool:
    """Whether ``path`` is a folder itself (not a link to one)."""
    try:
        return stat.S_ISDIR(os.lstat(path).st_mode)
    except OSError:
        return False
