"""A live state: what a ``projrender serve`` page asks for, as a config.

The page holds a state: the sweep parameter of each swept key (its slider,
``u`` in [0, 1]: the key's value at u, as the sweep has it between frames)
and a few keys set outright (``set``: an orbited camera's eye, a layer's
``show``, the theme, the layout, the panels). The state's config is the
loaded config without its sweep, every swept key at its slider's value,
then the ``set`` keys, then the pins (``schema.pinned``: the loaded
sweep's tessellation and label corners, and its rays' colour scale), so
that ``projrender.frame`` of it renders what the page shows, pixel for
pixel, and a sweep of such states renders it again.

What a client may set is a closed list (``settable``): the cameras' pose
and O, the overlay's layers, the theme, the layout and the panels. No key
names a file, and ``limits`` stays the config's.
"""

from __future__ import annotations

import copy
import math
import re
from typing import Any, Mapping

import yaml

from ..errors import ConfigError
from ..schema.overlay import TOGGLES
from ..schema.schedule import set_path, value_at

#: The layers a page switches, each the config key it sets (schema.overlay.TOGGLES).
LAYERS = {name: ("overlay", *path) for name, path in TOGGLES.items()}
#: Camera keys a page sets (orbit, dolly, the O slider of a camera that is not swept).
CAMERA_KEYS = ("eye", "target", "up", "O")
#: Top-level keys a page sets outright.
TOP_KEYS = ("theme", "layout", "panels")
#: A camera key, e.g. cameras.observer.eye.
_CAMERA_KEY = re.compile(r"^cameras\.([A-Za-z0-9_-]+)\.(" + "|".join(CAMERA_KEYS) + r")$")
#: Most entries a state may carry (a page sends a few dozen).
MAX_STATE_KEYS = 256


def settable(key: str, cameras: Mapping) -> bool:
    """Whether a page may set ``key`` (a dotted key) in a config with ``cameras``."""
    m = _CAMERA_KEY.match(key)
    if m:
        return m.group(1) in cameras
    return key in TOP_KEYS or key in {".".join(path) for path in LAYERS.values()}


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: a finite number, got {value!r:.40}")
    return float(value)


def check_state(state: Any, swept: Mapping, cameras: Mapping) -> tuple[dict, dict]:
    """(u, set) of a state a client sent: ``{"u": {key: u}, "set": {key: value}}``,
    u in [0, 1] for swept keys only, set for ``settable`` keys only.
    ConfigError naming the entry and the rule."""
    if not isinstance(state, Mapping):
        raise ConfigError("state: a mapping with 'u' and 'set'")
    unknown = set(state) - {"u", "set"}
    if unknown:
        raise ConfigError(f"state.{sorted(unknown)[0]!s:.40}: unknown key (state has 'u' and 'set')")
    u, given = state.get("u") or {}, state.get("set") or {}
    if not isinstance(u, Mapping) or not isinstance(given, Mapping):
        raise ConfigError("state.u and state.set: mappings of dotted keys")
    if len(u) + len(given) > MAX_STATE_KEYS:
        raise ConfigError(f"state: at most {MAX_STATE_KEYS} entries")
    out_u = {}
    for key, value in u.items():
        if key not in swept:
            raise ConfigError(f"state.u.{key!s:.80}: not a swept key (swept: {', '.join(swept) or 'none'})")
        t = _number(value, f"state.u.{key}")
        if not 0.0 <= t <= 1.0:
            raise ConfigError(f"state.u.{key}: in [0, 1], got {t:g}")
        out_u[key] = t
    for key in given:
        if not isinstance(key, str) or not settable(key, cameras):
            raise ConfigError(f"state.set.{key!s:.80}: not a key a page may set (a camera's "
                              f"{', '.join(CAMERA_KEYS)}; an overlay layer's show; {', '.join(TOP_KEYS)})")
    return out_u, dict(given)


def state_values(sweep, u: Mapping, given: Mapping) -> dict:
    """Every dotted key the state gives a value: each swept key at ``value_at``
    its u (frame 0's value where u is not given), then the ``given`` keys.
    sweep : the loaded config's SweepConfig."""
    values = {key: value_at(spec, u.get(key, 0.0), sweep.frames) for key, spec in sweep.vary.items()}
    values.update(given)
    return values


def state_raw(raw: Mapping, values: Mapping, pins: Mapping) -> dict:
    """The state's config mapping: ``raw`` (the loaded YAML mapping) without
    its sweep, with ``values`` (``state_values``), then ``pins`` (dotted keys:
    ``pinned``, ``overlay.rays.range``, ``output.bit_depth``)."""
    data = copy.deepcopy(dict(raw))
    data.pop("sweep", None)
    for key, value in {**values, **pins}.items():
        set_path(data, key, copy.deepcopy(value))
    return data


def overrides(values: Mapping, pins: Mapping, sweep) -> dict:
    """What the state changes of the loaded config, nested as YAML holds it:
    ``sweep`` removed, the state's values, the pins."""
    nested: dict = {"sweep": None} if sweep.vary or sweep.frames > 1 else {}
    for key, value in {**values, **pins}.items():
        set_path(nested, key, copy.deepcopy(value))
    return nested


class _Plain(yaml.SafeDumper):
    """YAML without anchors: a value written twice is written twice."""

    def ignore_aliases(self, data):
        return True


def dump_yaml(data: Mapping) -> str:
    """A config mapping as YAML text, keys in the order given, short lists inline."""
    return yaml.dump(dict(data), Dumper=_Plain, sort_keys=False, default_flow_style=None, width=100)
