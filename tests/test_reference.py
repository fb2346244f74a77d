"""docs/reference/yaml.md is what docs/make_reference.py makes from the schema
now, every key of the schema has a description and every section a docstring,
and the page has a row for every key."""

import importlib.util
import re
import typing

from pydantic import BaseModel

from conftest import ROOT
from projrender.schema.config import Config
from projrender.schema.scene import MeshObject
from projrender.schema.shapes import SHAPES, Placement

PAGE = ROOT / "docs" / "reference" / "yaml.md"


def reference_script():
    spec = importlib.util.spec_from_file_location("make_reference", ROOT / "docs" / "make_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


reference = reference_script()


def reachable(annotation, path: str) -> list[tuple[type, str]]:
    """(model, key path) of every model inside a field's type: a mapping's
    entries are ``.<*>``, a list's items ``[]``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [(annotation, path)]
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is dict:
        return reachable(args[1], path + ".<*>")
    inner = path + "[]" if origin is list else path
    return [found for arg in args for found in reachable(arg, inner)]


def schema_models() -> list[tuple[type, str]]:
    """(model, key path) of every model reachable from Config, walked here
    independently of the script, so that a section it skips is noticed."""
    seen, todo = [], [(Config, "")]
    while todo:
        model, path = todo.pop(0)
        if (model, path) not in seen:
            seen.append((model, path))
            for name, field in model.model_fields.items():
                todo += reachable(field.annotation, f"{path}.{field.alias or name}".lstrip("."))
    return seen


MODELS = schema_models()
#: (heading label, model) of each kind of scene object, as the schema's union was built at import (a shape
#: registered later by a test is in neither).
SCENE_OBJECTS = [(f"shape: {name}", model) for name, model in SHAPES.items()] + [("mesh", MeshObject)]


def page_sections(text: str) -> dict[str, list[str]]:
    """Heading -> the key of each table row under it (``<name>``, ``<key>`` read as ``<*>``)."""
    sections, heading = {}, None
    for line in text.splitlines():
        if line.startswith("### "):
            heading = line[4:].strip("`")
            sections[heading] = []
        elif heading and line.startswith("| ") and not line.startswith(("| key |", "|---")):
            cells = re.split(r"(?<!\\)\|", line)
            assert len(cells) == 5, f"{line!r}: not three cells (an unescaped | in a description?)"
            key = re.search(r"`([^`]+)`", cells[1])
            if key:
                sections[heading].append(re.sub(r"<\w+>", "<*>", key.group(1)))
    return sections


def test_the_checked_in_page_is_what_the_script_makes_now():
    assert PAGE.read_text() == reference.render(), (
        "docs/reference/yaml.md is out of date with the schema: run `python3 docs/make_reference.py`")


def test_the_check_option_fails_on_a_stale_page(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(reference, "PAGE", tmp_path / "docs" / "reference" / "yaml.md")
    assert reference.main(["--check"]) == 1  # no page yet
    assert reference.main([]) == 0
    assert reference.main(["--check"]) == 0
    stale = reference.PAGE.read_text().replace("| `image.width` | `960` |", "| `image.width` | `961` |")
    reference.PAGE.write_text(stale)
    assert reference.main(["--check"]) == 1
    assert "run `python3 docs/make_reference.py`" in capsys.readouterr().err


def test_every_key_has_a_description_and_every_section_a_docstring():
    models = [model for model, _ in MODELS]
    assert all(m in models for _, m in SCENE_OBJECTS), "the scene's union of objects leaves out a shape"
    undescribed = [f"{path or '(top level)'}: {model.__name__}.{name}"
                   for model, path in MODELS + [(Placement, "scene.objects[]")]
                   for name, field in model.model_fields.items() if not (field.description or "").strip()]
    assert undescribed == [], "give these fields a description (pydantic Field(description=...))"
    undocumented = [model.__name__ for model in models + [Placement]
                    if not (model.__dict__.get("__doc__") or "").strip()]
    assert undocumented == [], "give these section models a docstring (the section's prose on the page)"


def test_the_page_has_a_row_for_every_key():
    sections = page_sections(PAGE.read_text())
    rows = {key for keys in sections.values() for key in keys}
    expected = {f"{path}.{field.alias or name}".lstrip(".")
                for model, path in MODELS for name, field in model.model_fields.items()}
    assert sorted(expected - rows) == [], "keys the page does not name"
    for label, model in SCENE_OBJECTS:  # one section per kind of object, with its own keys
        own = sorted(f"scene.objects[].{k}" for k in model.model_fields if k not in Placement.model_fields)
        assert sorted(sections.get(f"scene.objects[] {label}", [])) == own, label
    assert sorted(sections["scene.objects[]"]) == sorted(f"scene.objects[].{k}" for k in Placement.model_fields)


def test_the_limits_the_page_states_are_the_codes():
    """The bad-input limits the root's docstring states (and so the page) are
    the constants the loader and the value types enforce."""
    from projrender.schema import types, yamlfile

    text = " ".join(Config.__doc__.split())
    assert f"|x| ≤ {types.MAX_MAGNITUDE:.0e}".replace("e+", "e") in text
    assert f"nested at most {yamlfile.MAX_YAML_DEPTH} levels" in text
    assert f"integers of at most {yamlfile.MAX_INT_DIGITS} digits" in text
    assert f"at most {yamlfile.MAX_YAML_VALUES:,} values" in text
