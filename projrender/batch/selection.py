"""Which frames a render takes: ``--frames`` (a Python slice, or one frame) and
``--shard K/N`` (every N-th of that selection from the K-th, for job arrays)."""

from __future__ import annotations

from ..errors import ConfigError


def parse_frames(text: str, count: int) -> list[int]:
    """Frames 'A:B[:S]' (Python slice: B excluded, any part may be empty) or 'K'."""
    try:
        parts = [int(p) if p.strip() else None for p in text.split(":")]
    except ValueError:
        raise ConfigError(f"--frames: expected A:B[:S] or a frame number, got {text!r}") from None
    if len(parts) == 1:
        if parts[0] is None or not 0 <= parts[0] < count:
            raise ConfigError(f"--frames: frame {text} is not in the sweep (0 to {count - 1})")
        return [parts[0]]
    if len(parts) > 3 or (len(parts) == 3 and parts[2] is not None and parts[2] <= 0):
        raise ConfigError(f"--frames: expected A:B[:S] with S > 0, got {text!r}")
    chosen = list(range(count))[slice(*parts)]
    if not chosen:
        raise ConfigError(f"--frames: {text} selects no frame of the sweep (0 to {count - 1})")
    return chosen


def parse_shard(text: str) -> tuple[int, int]:
    """'K/N' with 1 <= K <= N (K is 1-based)."""
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise ConfigError(f"--shard: expected K/N (e.g. 1/4), got {text!r}") from None
    if not (n >= 1 and 1 <= k <= n):
        raise ConfigError(f"--shard: K/N needs 1 <= K <= N (K is 1-based), got {text!r}")
    return k, n


def select(count: int, frames: list[int] | None = None, shard: tuple[int, int] | None = None) -> list[int]:
    """The frames to render: the selection, then every N-th of it for shard K/N
    (interleaved, so each shard gets frames from all along the sweep)."""
    chosen = list(range(count)) if frames is None else frames
    if shard is not None:
        k, n = shard
        chosen = chosen[k - 1::n]
    return chosen
