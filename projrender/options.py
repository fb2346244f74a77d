"""The run options: what the Python API's arguments, the command's options and
``PROJRENDER_THREADS`` may be, stated once, and the checks that hold them to
it before anything is created.

A value of the wrong type is a TypeError naming the option (``workers="2"``,
``frame(cfg, True)``); a value outside its range is a ConfigError naming the
option and the range (``workers=0``, ``threads=-1``, ``fps=nan``). The
command's options use the same ranges (``apps/cli.py``), so a bad one is a
usage error, exit status 2.
"""

from __future__ import annotations

import math
import numbers
import os

from .errors import ConfigError

#: More worker processes or tracing threads than any machine has cores is a
#: typo (and past a few thousand threads the EXR writer's pool cannot start).
MAX_WORKERS = 1024
MAX_THREADS = 1024
#: Frames per second of an animation: players show no more.
MAX_FPS = 1000.0
#: Where frames run.
EXECUTORS = ("local", "dask")
#: The environment variable that sets the tracing threads of every process.
THREADS_ENV = "PROJRENDER_THREADS"


def whole(value, name: str, lo: int, hi: int) -> int:
    """``value`` as an int in [lo, hi]: an int (not a bool: True is not 1 here),
    else TypeError; outside the range, ConfigError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: must be a whole number, got {type(value).__name__} {value!r:.40}")
    if not lo <= value <= hi:
        raise ConfigError(f"{name}: must be a whole number from {lo} to {hi}, got {value}")
    return int(value)


def number(value, name: str, lo: float, hi: float, lo_open: bool = False, inf: bool = False) -> float:
    """``value`` as a finite float in [lo, hi] ((lo, hi] with ``lo_open``;
    +inf allowed with ``inf``): a real number, else TypeError; NaN or outside
    the range, ConfigError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: must be a number, got {type(value).__name__} {value!r:.40}")
    v = float(value)
    below = v <= lo if lo_open else v < lo
    if math.isnan(v) or below or (v > hi and not (inf and v == math.inf)) or (v == -math.inf):
        interval = f"{'(' if lo_open else '['}{lo:g}, {'inf' if inf else f'{hi:g}'}]"
        raise ConfigError(f"{name}: must be a number in {interval}, got {v}")
    return v


def workers(value, name: str = "workers") -> int | None:
    """Worker processes (None: the config's)."""
    return None if value is None else whole(value, name, 1, MAX_WORKERS)


def threads(value, name: str = "threads") -> int | None:
    """Tracing threads per process (None: the default)."""
    return None if value is None else whole(value, name, 1, MAX_THREADS)


def fps(value, name: str = "fps") -> float | None:
    """Frames per second of the animations (None: the config's)."""
    return None if value is None else number(value, name, 0.0, MAX_FPS, lo_open=True)


def executor(value, name: str = "executor") -> str | None:
    """Where frames run (None: the config's)."""
    if value is None:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name}: must be a string, got {type(value).__name__}")
    if value not in EXECUTORS:
        raise ConfigError(f"{name}: must be one of {', '.join(EXECUTORS)}, got {value!r:.40}")
    return value


def text(value, name: str) -> str | None:
    """A non-empty string option (a scheduler's address, a panel's name), or None."""
    if value is None:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name}: must be a string, got {type(value).__name__}")
    if not value.strip():
        raise ConfigError(f"{name}: must not be empty")
    return value


def flag(value, name: str) -> bool:
    """A yes/no option: a bool, else TypeError."""
    if not isinstance(value, bool):
        raise TypeError(f"{name}: must be True or False, got {type(value).__name__} {value!r:.40}")
    return value


def env_threads() -> int | None:
    """The tracing threads ``PROJRENDER_THREADS`` asks for, or None when unset
    (or empty); ConfigError naming the variable for anything but a whole
    number in range."""
    raw = os.environ.get(THREADS_ENV, "").strip()
    if not raw:
        return None
    try:
        value = int(raw)
    except ValueError:
        raise ConfigError(f"{THREADS_ENV}: must be a whole number from 1 to {MAX_THREADS}, got {raw!r:.40}") from None
    return whole(value, THREADS_ENV, 1, MAX_THREADS)
