"""The package keeps the shape docs/design.md gives it: every module in the
module map, every import pointing up the map (lazy imports and the
registries' loads by name included, so there is no cycle), no module over
the size a reader takes in at once, and a schema that imports no heavy
library."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

PACKAGE = ROOT / "projrender"
#: "about 600 lines": the longest module a newcomer reads in one sitting.
MAX_MODULE_LINES = 650


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_map() -> list[str]:
    """The modules of docs/design.md's map, in order (package lines are headings)."""
    text = (ROOT / "docs" / "design.md").read_text()
    section = re.search(r"^## Module map\n(.*?)^## ", text, re.S | re.M).group(1)
    block = re.search(r"```\n(.*?)```", section, re.S).group(1)
    paths = [line.split()[0] for line in block.splitlines() if line.strip()]
    return [module_name(ROOT / p) for p in paths if p.endswith(".py")]


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def is_docstring_only(path: Path) -> bool:
    body = ast.parse(path.read_text()).body
    return all(isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) for node in body)


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The projrender modules ``name`` imports anywhere in its body (functions
    included), and those it names as "module:attribute" for a registry to load."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()

    def add(target: str) -> None:
        while target and target not in known:  # an attribute of a module: the module
            target = target.rpartition(".")[0]
        if target and target != name:
            found.add(target)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("projrender"):
                    add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([node.module] if node.module else []))
            if not base.startswith("projrender"):
                continue
            for alias in node.names:
                add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            loaded = re.fullmatch(r"(projrender(?:\.\w+)+):\w+", node.value)  # a registry entry
            if loaded:
                add(loaded.group(1))
    return found


def test_every_module_is_in_the_map_and_the_map_names_no_other():
    listed, present = module_map(), modules()
    assert len(listed) == len(set(listed)), "a module is listed twice"
    missing = sorted(m for m, p in present.items() if m not in listed and not is_docstring_only(p))
    assert not missing, f"modules missing from docs/design.md's map: {missing}"
    assert not sorted(set(listed) - set(present)), "the map lists modules that do not exist"


def test_every_import_points_up_the_module_map():
    listed, present = module_map(), modules()
    rank = {m: i for i, m in enumerate(listed)}
    wrong = []
    for name, path in present.items():
        for target in imports(name, path, set(present)):
            if target not in rank and is_docstring_only(present[target]):
                continue  # a package that holds only its docstring
            if name not in rank or target not in rank or rank[target] >= rank[name]:
                wrong.append(f"{name} -> {target}")
    assert not wrong, "imports that point down docs/design.md's map (or a cycle):\n" + "\n".join(sorted(wrong))


def test_the_checker_sees_lazy_imports_and_registry_loads(tmp_path):
    """The checker is what guards the rule: an import inside a function and a
    registry's "module:attribute" both count as edges."""
    known = {"projrender.a", "projrender.b", "projrender.c"}
    source = tmp_path / "a.py"
    source.write_text("def f():\n    from projrender import b\n\nTABLE = {'c': 'projrender.c:Thing'}\n")
    assert imports("projrender.a", source, known) == {"projrender.b", "projrender.c"}


@pytest.mark.parametrize("name", sorted(modules()))
def test_no_module_is_too_long_to_read_at_once(name):
    lines = modules()[name].read_text().count("\n")
    assert lines <= MAX_MODULE_LINES, f"{name}: {lines} lines"


def test_the_schema_imports_neither_trimesh_nor_embree_nor_numba():
    """Validating a config (projrender validate, the explorer's pages, a
    notebook checking a mapping) does not load the renderer's libraries."""
    code = ("import sys; import projrender.schema.schedule, projrender.schema.config; "
            "print(sorted(m for m in ('trimesh', 'embreex', 'numba', 'OpenImageIO') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout


def test_no_subpackage_shadows_a_public_name():
    """``projrender.render`` and ``projrender.frame`` are the API's functions
    even once every module is imported (a subpackage called ``render`` would
    replace the function on the package: it did, once)."""
    code = ("import importlib, pkgutil, projrender\n"
            "for m in pkgutil.walk_packages(projrender.__path__, 'projrender.'):\n"
            "    if not m.name.endswith('__main__'): importlib.import_module(m.name)\n"
            "from projrender.apps import api\n"
            "print(all(getattr(projrender, n) is getattr(api, n) for n in ('render', 'frame', 'load')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "True", out.stdout + out.stderr
