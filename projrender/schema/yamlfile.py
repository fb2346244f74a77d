"""Reading a config's YAML, refusing what would crash or mislead later stages
(docs/design.md, "Bad input"): text that is not UTF-8, nesting deeper than
MAX_YAML_DEPTH, integers longer than MAX_INT_DIGITS, a key twice in one
mapping, and aliases expanding to more than MAX_YAML_VALUES values. Every
problem is one ConfigError line with its line and column.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..errors import ConfigError
from .types import MAX_EXCERPT, path_name_problem, quoted

#: Deepest nesting of YAML lists and mappings: a config needs about six; the
#: parser recurses per level, and Python's stack ends near a thousand.
MAX_YAML_DEPTH = 64
#: Most values a config may hold once its aliases are expanded: vary lists
#: with one value per frame at limits.frames stay far below it; an alias
#: bomb (a few hundred bytes naming each other) does not.
MAX_YAML_VALUES = 2_000_000
#: Longest integer literal: Python refuses to convert 4300 digits or more,
#: and no key of a config needs more than a handful.
MAX_INT_DIGITS = 100






class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing what would crash or mislead later:
    duplicate keys (PyYAML keeps the last silently), nesting deeper than
    MAX_YAML_DEPTH and integer literals longer than MAX_INT_DIGITS."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    line = key_node.start_mark.line + 1
                    if key_node.value in seen:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"key {quoted(key_node.value)} is given twice (lines {seen[key_node.value]} "
                                        f"and {line}); keep one", key_node.start_mark)
                    seen[key_node.value] = line
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):
        digits = sum(ch.isdigit() for ch in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (at most {MAX_INT_DIGITS})", node.start_mark)
        return super().construct_yaml_int(node)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def _expanded_size(data, limit: int) -> int:
    """How many values ``data`` holds with every alias expanded (shared
    objects counted each time they are reached), stopping past ``limit``.
    Linear in the number of distinct objects: sizes are memoised by identity."""
    sizes: dict[int, int] = {}

    def size(node) -> int:
        if not isinstance(node, (dict, list)):
            return 1
        key = id(node)
        if key not in sizes:
            sizes[key] = limit + 1  # a cycle (impossible with the safe loader) counts as too big
            children = node.items() if isinstance(node, dict) else ((None, v) for v in node)
            total = 1
            for k, v in children:
                total += size(k) + size(v) if k is not None else size(v)
                if total > limit:
                    break
            sizes[key] = total
        return sizes[key]

    return size(data)


def parse_yaml(text: str | bytes, source: str = "") -> dict:
    """The mapping a config text holds, or ConfigError (one line, with line
    and column where the parser knows them). bytes must be UTF-8."""
    where = f"{source}: " if source else ""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = text[:exc.start].count(b"\n") + 1
            column = exc.start - (text.rfind(b"\n", 0, exc.start) + 1) + 1
            raise ConfigError(f"{where}not UTF-8 text: byte 0x{text[exc.start]:02x} at line {line}, "
                              f"column {column}") from None
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        if mark is None and hasattr(exc, "position"):  # a reader error: a character YAML does not allow
            line = text[:exc.position].count("\n")
            mark = yaml.Mark("", exc.position, line, exc.position - (text.rfind("\n", 0, exc.position) + 1),
                             None, None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or str(exc)
        problem = " ".join(str(problem).split())[:2 * MAX_EXCERPT]
        kind = "YAML syntax error" if isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError)) \
            else "YAML error"
        raise ConfigError(f"{where}{kind}{at}: {problem}") from None
    except RecursionError:
        raise ConfigError(f"{where}YAML error: nested too deeply (at most {MAX_YAML_DEPTH} levels)") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}the top level must be a mapping of keys, got {type(data).__name__}")
    if _expanded_size(data, MAX_YAML_VALUES) > MAX_YAML_VALUES:
        raise ConfigError(f"{where}the YAML expands to more than {MAX_YAML_VALUES} values "
                          f"(aliases repeating aliases?); a config needs far fewer")
    return data


def read_yaml(path: Path) -> dict:
    """The YAML mapping of a config file, or ConfigError naming the file."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read config ({exc.strerror or exc})") from None
    data = parse_yaml(text, str(path))
    if "name" not in data:
        problem = path_name_problem(path.stem)
        if problem:
            raise ConfigError(f"{path}: name: the file's name {problem}: rename the file or give the config a "
                              f"`name:` key")
        data["name"] = path.stem
    return data
