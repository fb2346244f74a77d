"""Make docs/reference/yaml.md, the YAML config's reference, from the schema itself.

    python3 docs/make_reference.py            # write docs/reference/yaml.md
    python3 docs/make_reference.py --check    # write nothing: exit 1 if the page is not what it would write

Every key's meaning is its pydantic field's ``description`` and every
section's prose its model's docstring (``projrender/schema/``), so the page
cannot drift from the code: tests/test_reference.py fails when the page is not
what this script writes now, or when a field has no description. The walk
starts at the root ``Config`` and follows each field's type, in field order,
into the section models it holds: mappings of names (``cameras.<name>``),
optional sections, and the list of scene objects (``scene.objects[]``: the
keys they share, then one section per kind, the shapes as in ``SHAPES`` and
the mesh file). A section is its key path, its docstring and a table of its
keys with their defaults as YAML (``required`` if none, ``–`` for null).
"""

from __future__ import annotations

import argparse
import inspect
import re
import sys
import typing
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError
from pydantic_core import to_jsonable_python

from projrender.schema.config import Config
from projrender.schema.shapes import Placement

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reference" / "yaml.md"
#: The example at the top of the page: the main job, read when the page is made.
EXAMPLE = ROOT / "configs" / "transition.yaml"
COMMAND = "python3 docs/make_reference.py"
#: What stands for the names of a mapping's entries in its key paths (default ``<key>``).
PLACEHOLDERS = {"cameras": "<name>"}
ROOT_HEADING = "The top level"


def section_models(annotation) -> list[tuple[type, str]]:
    """(model, key suffix) of each section model in a field's type, in order:
    suffix ``[]`` inside a list, ``.<key>`` inside a mapping, else ``""``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [(annotation, "")]
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    args = args[:1] if origin is typing.Annotated else args[1:] if origin is dict else args
    suffix = {list: "[]", dict: ".<key>"}.get(origin, "")
    return [(model, suffix + inner) for arg in args for model, inner in section_models(arg)]


def kind(model: type) -> str:
    """How a scene object says what it is: ``shape: sphere``, or ``mesh``."""
    shape = model.model_fields.get("shape")
    return f"shape: {typing.get_args(shape.annotation)[0]}" if shape else "mesh"


def sections(model: type = Config, path: str = ""):
    """(heading, key path, model, keys) of every section, depth first in field order."""
    yield path or ROOT_HEADING, path, model, list(model.model_fields)
    for name, field in model.model_fields.items():
        key = f"{path}.{field.alias or name}" if path else field.alias or name
        found = [(m, suffix.replace("<key>", PLACEHOLDERS.get(key, "<key>")))
                 for m, suffix in section_models(field.annotation)]
        if found and all(issubclass(m, Placement) for m, _ in found):  # the scene objects
            prefix = key + found[0][1]
            yield prefix, prefix, Placement, list(Placement.model_fields)
            for m, _ in found:  # its own keys, ``shape`` first
                own = sorted((k for k in m.model_fields if k not in Placement.model_fields), key=lambda k: k != "shape")
                yield f"{prefix} {kind(m)}", prefix, m, own
            continue
        for m, suffix in found:
            yield from sections(m, key + suffix)


def as_yaml(value) -> str:
    """A default as inline YAML; a section left to its own defaults is ``{}``."""
    if isinstance(value, BaseModel):
        value = {} if value == type(value)() else value.model_dump(mode="json", by_alias=True)
    text = yaml.safe_dump(to_jsonable_python(value), default_flow_style=True, width=float("inf"), allow_unicode=True)
    return f"`{text.removesuffix('...' + chr(10)).strip()}`"


def default(model: type, name: str) -> str:
    """A key's default: the model's, or for a section that fills in its own keys (a theme), what they become."""
    try:
        value = getattr(model(), name)
    except ValidationError:  # a section with required keys: the field's own default
        field = model.model_fields[name]
        if field.is_required():
            return "required"
        value = field.get_default(call_default_factory=True)
    return "–" if value is None else as_yaml(value)


def cell(text: str) -> str:
    return text.replace("|", "\\|")  # a | in a table cell ends the cell


def section(heading: str, path: str, model: type, keys: list[str], links: dict[str, str]) -> str:
    lines = [f"### {heading if heading == ROOT_HEADING else f'`{heading}`'}", "", inspect.cleandoc(model.__doc__ or ""),
             "", "| key | default | meaning |", "|---|---|---|"]
    for name in keys:
        field = model.model_fields[name]
        key = f"{path}.{field.alias or name}" if path else field.alias or name
        shown = f"[`{key}`](#{links[key]})" if key in links else f"`{key}`"
        lines.append(f"| {cell(shown)} | {cell(default(model, name))} | {cell(field.description or '')} |")
    return "\n".join(lines) + "\n"


def render() -> str:
    """The whole page."""
    found = list(sections())
    links = {}  # a key whose value is a section links to it (a mapping's or a list's: to the first)
    for heading, path, _, _ in found:
        anchor = re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")  # GitHub's, of the heading
        links.setdefault(re.sub(r"(\.<\w+>|\[\])$", "", path), anchor)
    head = f"""# YAML reference

Generated by `docs/make_reference.py` from the schema's descriptions (the
fields and docstrings of the models in `projrender/schema/`): do not edit
this page by hand. Change the schema and run `{COMMAND}`;
`tests/test_reference.py` fails while the page is out of date.

## Example

`{EXAMPLE.relative_to(ROOT)}`, the main job:

```yaml
{EXAMPLE.read_text().strip()}
```

## Sections

One per mapping of the config, in the order of the keys. A key is shown by its full path (`<name>`
is a camera's name, `<key>` a swept key, `[]` any item of a list); its default is the value it takes
when left out: `required` when it must be given, `–` for null.
"""
    return "\n".join([head] + [section(*s, links) for s in found])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="make_reference.py", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if the page is out of date")
    args = parser.parse_args(argv)
    text, shown = render(), PAGE.relative_to(ROOT) if PAGE.is_relative_to(ROOT) else PAGE
    if args.check:
        stale = not PAGE.is_file() or PAGE.read_text() != text
        print(f"error: {shown} is not what the schema gives; run `{COMMAND}`" if stale else f"{shown} is up to date",
              file=sys.stderr if stale else sys.stdout)
        return int(stale)
    PAGE.parent.mkdir(parents=True, exist_ok=True)
    PAGE.write_text(text)
    print(f"wrote {shown} ({text.count(chr(10))} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
