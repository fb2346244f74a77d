"""The exceptions a caller of projrender may catch, each with what it means.

They live here, at the bottom of the module map, so that every layer can
raise them and the API can name them without importing the layer that
raises them. The CLI turns them into exit statuses (docs/reference/cli.md).
"""

from __future__ import annotations

import errno
import signal


class ConfigError(ValueError):
    """Bad input: a message naming the file or key and the rule broken (exit status 2)."""


#: errno values that mean the device (or the user's quota) is full.
NO_SPACE_ERRNOS = (errno.ENOSPC, errno.EDQUOT)


class WriteError(OSError):
    """A file could not be written (its temporary is gone, the final name
    untouched). Built as WriteError(errno, reason, path), so it pickles."""

    def __str__(self) -> str:
        if self.errno in NO_SPACE_ERRNOS:
            return f"no space left on device writing {self.filename}"
        return f"cannot write {self.filename}: {self.strerror}"


class RemoveError(OSError):
    """A file or folder projrender replaces could not be removed. Built as
    RemoveError(errno, reason, path)."""

    def __str__(self) -> str:
        return f"cannot remove {self.filename}: {self.strerror}"


class NonFiniteColour(RuntimeError):
    """A rendered colour buffer holds NaN or inf (the PNG encoder would make it black)."""


class WorkerDied(RuntimeError):
    """A worker process ended (a signal, an exit) while rendering ``frame``."""

    def __init__(self, frame: int, exitcode: int | None):
        self.frame, self.exitcode = frame, exitcode
        self.done = self.total = 0  # set by the sweep: frames of the selection on disk
        super().__init__(frame, exitcode)

    @property
    def cause(self) -> str:
        if self.exitcode is not None and self.exitcode < 0:
            try:
                return signal.Signals(-self.exitcode).name
            except ValueError:
                return f"signal {-self.exitcode}"
        return f"exit status {self.exitcode}"

    def __str__(self) -> str:
        return (f"worker rendering frame {self.frame} died ({self.cause}); {self.done} of {self.total} "
                f"frames are done; run again to finish")


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) stopped a sweep; ``done`` of ``total`` frames are on disk."""

    def __init__(self, done: int, total: int):
        self.done, self.total = done, total
        super().__init__(done, total)

    def __str__(self) -> str:
        return f"interrupted after {self.done} of {self.total} frames; run again to finish"


def error_lines(message) -> list[str]:
    """``message`` (an exception or text) as the CLI prints it: one ``error:`` line per line."""
    return [f"error: {line}" for line in str(message).splitlines() or [""]]
