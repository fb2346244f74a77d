"""The documentation agrees with the code it describes: every command and
option of the CLI is in its reference, and every local link resolves."""

import re

import click
import pytest

from conftest import ROOT
from projrender.apps import cli

PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])


def test_the_cli_reference_names_every_command_and_option():
    page = (ROOT / "docs" / "reference" / "cli.md").read_text()
    missing = []
    for name, command in cli.main.commands.items():
        if f"projrender {name}" not in page:
            missing.append(name)
        for param in command.params:
            if isinstance(param, click.Option):
                if not any(opt in page for opt in param.opts):
                    missing.append(f"{name} {param.opts[0]}")
    assert not missing, f"not in docs/reference/cli.md: {missing}"


def test_the_checker_sees_a_missing_option(monkeypatch):
    """An option added to a command and not documented is found."""
    command = cli.main.commands["validate"]
    monkeypatch.setattr(command, "params", command.params + [click.Option(["--undocumented-option"])])
    with pytest.raises(AssertionError, match="undocumented-option"):
        test_the_cli_reference_names_every_command_and_option()


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_local_links_resolve(page):
    text = page.read_text()
    broken = []
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+:", target):
            continue  # http(s):, mailto:, data:
        if not (page.parent / target).exists():
            broken.append(target)
    assert not broken, f"{page.relative_to(ROOT)}: links to missing files {broken}"
