"""Strict JSON: every manifest, sidecar and header record parses with any JSON reader.

JSON has no infinity or NaN; they are written as the strings "inf", "-inf"
and "nan" (a far plane at infinity reads "far": "inf"), never as the bare
``Infinity`` that strict parsers reject.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .atomic import write_text

#: How non-finite numbers are written in JSON, which has none: as strings
#: (a far plane at infinity reads "inf"), so every file stays strict JSON.
NONFINITE_JSON = {math.inf: "inf", -math.inf: "-inf"}
NAN_JSON = "nan"


def json_safe(obj):
    """``obj`` with every non-finite float replaced by "inf", "-inf" or "nan"
    (NONFINITE_JSON), and numpy scalars and arrays by Python numbers and lists."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return NAN_JSON if math.isnan(obj) else NONFINITE_JSON[obj]
    return obj


def dumps(obj, **kwargs) -> str:
    """Strict JSON text of ``obj`` (non-finite numbers as strings, json_safe)."""
    return json.dumps(json_safe(obj), allow_nan=False, **kwargs)


def write_json(path: Path, obj) -> None:
    """Write strict JSON (sorted keys, 2-space indent; json_safe), atomically."""
    write_text(path, dumps(obj, indent=2, sort_keys=True) + "\n")
