"""The docs keep up with the code: every command has help text and is documented."""

from __future__ import annotations

import re

import pytest
import typer
from conftest import ROOT

from pwdsim.cli import app

COMMANDS = sorted(info.name or info.callback.__name__ for info in app.registered_commands)
DOCS = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "docs").glob("*.md"))


def test_the_commands_are_the_ones_documented_here():
    assert COMMANDS == ["compare", "evaluate", "export", "fit", "import", "improve", "new",
                        "plot", "recommend", "report", "rerun", "robot", "schema", "sensors", "serve",
                        "session", "show", "simulate", "solve", "sweep", "table", "talk",
                        "train", "validate"]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(run, command):
    result = run(command, "--help")
    assert result.exit_code == 0
    info = next(i for i in app.registered_commands if (i.name or i.callback.__name__) == command)
    assert info.callback.__doc__ and len(info.callback.__doc__.strip()) > 20


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_appears_in_docs(command):
    assert re.search(rf"`pwdsim {command}\b", DOCS), f"docs/ never shows `pwdsim {command}`"


def test_readme_gives_the_two_set_up_commands():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "pip install . && pwdsim table --all" in readme
    assert "pip install '.[test]' && pytest" in readme
    assert "pytest" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_typer_is_imported_by_the_cli_only():
    cli = ROOT / "pwdsim" / "cli"
    offenders = [p.name for p in (ROOT / "pwdsim").rglob("*.py")
                 if cli not in p.parents and re.search(r"^\s*(import|from) typer", p.read_text(), re.M)]
    assert offenders == [] and typer


def test_no_user_page_names_an_issue():
    """Guides say what is true now; history, issue by issue, is CHANGELOG.md's."""
    pages = [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    found = [f"{p.name}: {m.group(0)}" for p in pages
             for m in re.finditer(r"\b[Ii]ssues? #?\d+|(?<![\w&])#\d{1,4}\b", p.read_text(encoding="utf-8"))]
    assert not found, found
