"""Shared fixtures: a CLI runner, and a helper that writes a file and validates it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from pwdsim.cli import app

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def run():
    """Run the CLI in-process: ``run("validate", path)`` -> click Result (stdout, stderr split)."""
    runner = CliRunner()

    def invoke(*args: str | Path, input: str | None = None):
        return runner.invoke(app, [str(a) for a in args], input=input, catch_exceptions=True)

    return invoke


@pytest.fixture
def write(tmp_path):
    """``write("text")`` -> path of a new profile file holding exactly that text."""
    counter = iter(range(10_000))

    def make(text: str | bytes, name: str | None = None) -> Path:
        path = tmp_path / (name or f"p{next(counter)}.yaml")
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text, encoding="utf-8")
        return path

    return make
