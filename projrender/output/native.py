"""What C libraries print: libpng (inside OpenImageIO) writes its errors to
file descriptor 2 itself (``libpng error: ...``), past Python's sys.stderr,
so they would reach the terminal as stray lines. ``library_messages``
catches them around a call so that the caller puts them into its own one
``error:`` or ``warning:`` line.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
from contextlib import contextmanager

#: How the lines the libraries print begin; other lines written to fd 2
#: meanwhile (another thread's) are passed on to the real stderr.
LIBRARY_PREFIXES = ("libpng error: ", "libpng warning: ")

_LOCK = threading.Lock()  # fd 2 is the process's: one capture at a time
_state = threading.local()  # .lines: the list of this thread's capture, if one is open


@contextmanager
def library_messages():
    """Capture what is written to fd 2 during the block; yields a list that,
    when the block ends, holds the libraries' messages (their prefix cut,
    each once, in order). Nested captures share the outer one's list."""
    if getattr(_state, "lines", None) is not None:  # nested in this thread: the outer capture has it
        yield _state.lines
        return
    lines: list[str] = []
    with _LOCK, tempfile.TemporaryFile() as sink:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        _state.lines = lines
        try:
            yield lines
        finally:
            _state.lines = None
            sys.stderr.flush()
            if _same_file(2, sink.fileno()):  # not if fd 2 was pointed elsewhere meanwhile (a worker told to stop)
                os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            _sort(sink.read().decode("utf-8", "replace"), lines)



def _same_file(a: int, b: int) -> bool:
    sa, sb = os.fstat(a), os.fstat(b)
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def _sort(text: str, lines: list[str]) -> None:
    """The libraries' lines into ``lines``; anything else back to stderr."""
    other = []
    for line in text.splitlines():
        prefix = next((p for p in LIBRARY_PREFIXES if line.startswith(p)), None)
        if prefix is None:
            other.append(line)
        elif line[len(prefix):].strip() not in lines:
            lines.append(line[len(prefix):].strip())
    if other:
        sys.stderr.write("\n".join(other) + "\n")
        sys.stderr.flush()


def reason(*parts: str) -> str:
    """One line from a library's error text and the captured messages: each
    distinct line once, joined by "; " (OpenImageIO's errors span lines and
    repeat what libpng said); "no reason given" when there is none."""
    seen: list[str] = []
    for part in parts:
        for line in str(part or "").splitlines():
            line = line.strip()
            for prefix in LIBRARY_PREFIXES + ("error: ",):
                line = line[len(prefix):] if line.startswith(prefix) else line
            if line and not any(line in s for s in seen):
                seen = [s for s in seen if s not in line] + [line]
    return "; ".join(seen) or "no reason given"
