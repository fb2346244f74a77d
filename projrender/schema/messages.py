"""pydantic's validation errors as one line per problem, ``key.path: rule, got value``.

Locations are written as the YAML has them (``scene.objects[0].radius``):
the union members pydantic names on the way (a shape's model, a number or a
list) are left out, and rules that name a sub-key themselves
(``vary.x: ...``) are joined to their key.
"""

from __future__ import annotations

import difflib

from pydantic import ValidationError

from .shapes import SHAPES
from .types import excerpt

#: union members pydantic names in error locations; they are not YAML keys
_UNION_TAGS = {"number", "list", "range", "shear", "preset"}
#: rules whose message starts with the sub-key it is about ('vary.x: ...')
_SUBKEY_RULES = ("vary_length", "panel", "subkey")


def format_loc(loc) -> str:
    """('scene', 'objects', 0, 'sphere', 'radius') -> 'scene.objects[0].radius'."""
    out, prev = "", None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _UNION_TAGS or "[" in str(part) or str(part).startswith("function-"):
            pass
        elif isinstance(prev, int) and (part in SHAPES or part == "mesh"):
            pass  # the object kind pydantic picked, not a key of the YAML
        else:
            out += ("." if out else "") + str(part)
        prev = part
    return out


def _message(err: dict) -> str:
    kind, ctx = err["type"], err.get("ctx") or {}
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind in ("union_tag_invalid",):
        tag = ctx.get("tag", "")
        close = difflib.get_close_matches(str(tag).strip("'"), list(SHAPES), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"unknown shape {tag}; expected one of {', '.join(SHAPES)} (or a 'mesh' file){hint}"
    if kind == "union_tag_not_found":
        return f"each object needs a 'shape' ({', '.join(SHAPES)}) or a 'mesh' file"
    if kind == "missing":
        return "required key is missing"
    text = err["msg"]
    if "input" in err and kind not in ("unknown_key",) + _SUBKEY_RULES:
        text += f", got {excerpt(err['input'])}"
    return text


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """One line per problem: 'key.path: rule, got value'. Duplicates (one per
    union member tried) are folded."""
    lines = []
    for err in exc.errors():
        where = format_loc(err["loc"])
        msg = _message(err)
        if err["type"] in _SUBKEY_RULES:
            head, msg = msg.split(": ", 1)  # the rule names a sub-key itself
            where = f"{where}.{head}" if where else head
        where = f"{prefix}.{where}" if prefix and where else (prefix or where)
        line = f"{where}: {msg}" if where else msg
        if line not in lines:
            lines.append(line)
    return "\n".join(lines)


def with_source(source: str, text: str) -> str:
    """Prefix every line of an error text with the file (or other source) it is about."""
    if not source:
        return text
    return "\n".join(f"{source}: {line}" for line in text.splitlines())
