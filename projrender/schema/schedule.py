"""The frame schedule: ``sweep.vary`` applied to the config, one validated config per frame.

``vary`` maps a dotted key (``cameras.primary.O``, ``scene.objects.0.center``)
to either ``{from, to, ease}`` or a list with one value per frame. With N
frames, frame k has parameter u = k / (N - 1) (u = 0 for a single frame) and
the value from + ease(u) * (to - from). Every frame's config is validated at
load time, so a value that breaks a rule halfway through the sweep is an
error before anything is rendered.
"""

from __future__ import annotations

import copy
import numpy as np

from ..errors import ConfigError
from .config import Config, validate
from .messages import with_source
from .sweep import Range

EASE_FUNCTIONS = {
    "linear": lambda u: u,
    "smoothstep": lambda u: u * u * (3.0 - 2.0 * u),
    "ease-in": lambda u: u * u,
    "ease-out": lambda u: 1.0 - (1.0 - u) ** 2,
}

#: Top-level sections that cannot change from frame to frame.
FIXED_SECTIONS = ("sweep", "image", "output", "name", "panels", "layout", "trace", "figure", "executor",
                  "scheduler", "workers", "limits", "pinned")


def frame_parameter(k: int, frames: int) -> float:
    """u in [0, 1] of frame k: k / (N - 1), or 0 for a single frame."""
    return k / (frames - 1) if frames > 1 else 0.0


def vary_value(spec, k: int, frames: int):
    """The value of one ``vary`` entry at frame k (a float or a list of floats):
    a list's k-th entry, or the range at u = k / (N - 1) (exactly ``to`` on the
    last frame)."""
    if isinstance(spec, Range):
        return value_at(spec, frame_parameter(k, frames), frames)
    v = spec[k]
    return list(v) if isinstance(v, (list, tuple)) else v


def value_at(spec, u: float, frames: int):
    """The value of one ``vary`` entry at a continuous sweep parameter u in [0, 1]
    (a range is exactly ``to`` at u = 1; between frames, lists are
    interpolated linearly between neighbours)."""
    if isinstance(spec, Range):
        w = EASE_FUNCTIONS[spec.ease](u)
        a, b = np.asarray(spec.from_, dtype=np.float64), np.asarray(spec.to, dtype=np.float64)
        return (b if u >= 1.0 else a + w * (b - a)).tolist()
    values = np.asarray(spec, dtype=np.float64)
    p = min(max(u, 0.0), 1.0) * (len(values) - 1)
    i = min(int(np.floor(p)), len(values) - 2) if len(values) > 1 else 0
    f = p - i
    v = values[i] if len(values) == 1 or f == 0 else values[i] + f * (values[i + 1] - values[i])
    return v.tolist()


PRIMARY_O = "cameras.primary.O"


def parameter_for_O(base: Config, target: float) -> float:
    """The sweep parameter u at which the primary camera's O comes closest to
    ``target`` (0 when O is not varied): where a figure of that O is taken."""
    spec = base.sweep.vary.get(PRIMARY_O)
    if spec is None:
        return 0.0
    us = np.linspace(0.0, 1.0, 4097)
    O = np.array([value_at(spec, u, base.sweep.frames) for u in us])
    i = int(np.argmin(np.abs(O - target)))
    lo, hi = us[max(i - 1, 0)], us[min(i + 1, len(us) - 1)]
    for _ in range(60):  # refine inside the bracket (O is monotonic there for every ease)
        mid = 0.5 * (lo + hi)
        if (value_at(spec, lo, base.sweep.frames) - target) * (value_at(spec, mid, base.sweep.frames) - target) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def config_at(raw: dict, base: Config, u: float, overrides: dict | None = None, source: str = "") -> Config:
    """The config between frames at sweep parameter u, with ``overrides``
    (dotted key -> value) applied last; validated."""
    values = {key: value_at(spec, u, base.sweep.frames) for key, spec in base.sweep.vary.items()}
    values.update(overrides or {})
    try:
        cfg = validate(_with_values(raw, values))
    except ConfigError as exc:
        raise ConfigError(with_source(source, str(exc))) from None
    return cfg.model_copy(update={"sweep": base.sweep})


def _with_values(raw: dict, values: dict) -> dict:
    """A copy of the YAML mapping with each dotted key set to its value (and
    of the sweep only its frame count, which ``figure.frames`` is checked
    against: the frames do not validate the sweep again)."""
    data = copy.deepcopy(raw)
    sweep = data.pop("sweep", None)
    if isinstance(sweep, dict) and "frames" in sweep:
        data["sweep"] = {"frames": sweep["frames"]}
    for key, value in values.items():
        set_path(data, key, value)
    return data


def set_path(data: dict, key: str, value) -> None:
    """data[a][b][0][c] = value for key 'a.b.0.c', creating mappings on the way."""
    parts = key.split(".")
    node = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(f"sweep.vary.{key}: '{part}' is not an index of "
                                  f"{'.'.join(parts[:depth])} (a list of {len(node)})")
            part = int(part)
        elif not isinstance(node, dict):
            raise ConfigError(f"sweep.vary.{key}: {'.'.join(parts[:depth])} is not a mapping")
        if last:
            node[part] = value
        else:
            if isinstance(node, dict) and part not in node:
                if parts[depth + 1].isdigit():
                    raise ConfigError(f"sweep.vary.{key}: {'.'.join(parts[:depth + 1])} has no item {parts[depth + 1]}")
                node[part] = {}
            node = node[part]


def _where(key: str, spec, k: int, frames: int) -> str:
    if not isinstance(spec, Range):
        return f"sweep.vary.{key}[{k}]"
    if k == 0:
        return f"sweep.vary.{key}.from"
    if k == frames - 1:
        return f"sweep.vary.{key}.to"
    return f"sweep.vary.{key} (frame {k})"


def frame_configs(raw: dict, base: Config, source: str = "") -> list[Config]:
    """One validated Config per frame. raw : the YAML mapping; base : it validated."""
    sweep = base.sweep
    for key in sweep.vary:
        if key.split(".")[0] in FIXED_SECTIONS:
            message = f"sweep.vary.{key}: '{key.split('.')[0]}' is the same for every frame and cannot be varied"
            raise ConfigError(with_source(source, message))
    if not sweep.vary:
        return [base] * sweep.frames
    order = [0, sweep.frames - 1] + list(range(1, sweep.frames - 1))  # endpoints first: clearest errors
    configs: list[Config | None] = [None] * sweep.frames
    for k in order:
        if configs[k] is not None:
            continue
        try:
            data = _with_values(raw, {key: vary_value(spec, k, sweep.frames) for key, spec in sweep.vary.items()})
        except ConfigError as exc:
            raise ConfigError(with_source(source, str(exc))) from None
        try:
            cfg = validate(data)
        except ConfigError as exc:
            raise ConfigError(_blame(str(exc), sweep.vary, k, sweep.frames, source)) from None
        configs[k] = cfg.model_copy(update={"sweep": sweep})
    return configs


def _blame(message: str, vary: dict, k: int, frames: int, source: str) -> str:
    """Re-address a per-frame validation error to the vary entry that caused it."""
    lines = []
    for line in message.splitlines():
        loc, _, rule = line.partition(": ")
        dotted = loc.replace("[", ".").replace("]", "")  # scene.objects[0] -> scene.objects.0
        # the varied key itself, a part of it, or a mapping containing it (near < far)
        culprit = next((key for key in vary if key == dotted or key.startswith(dotted + ".")
                        or dotted.startswith(key + ".")), None)
        if culprit is not None and rule.startswith("unknown key"):
            lines.append(f"sweep.vary.{culprit}: {rule}")  # the key is wrong, not a value
        elif culprit is not None:
            lines.append(f"{_where(culprit, vary[culprit], k, frames)}: {rule}")
        else:
            lines.append(f"sweep.vary (frame {k}): {line}")
    return with_source(source, "\n".join(lines))
