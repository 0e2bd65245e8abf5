"""Shared fixtures: a CLI runner, and a helper that writes a file and validates it; and
the hypothesis profiles (docs/testing.md)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings
from typer.testing import CliRunner

from pwdsim.cli import app

ROOT = Path(__file__).resolve().parent.parent

# "ci", the default: the same examples on every run (derandomize), so that a failure CI once
# saw is seen again on any machine. "dev" (HYPOTHESIS_PROFILE=dev): fresh random examples on
# each run, ten times as many, with failures remembered in .hypothesis/ and replayed first.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", max_examples=1000, deadline=None, print_blob=True)
HYPOTHESIS_PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(HYPOTHESIS_PROFILE)

#: How many times its ci examples a test asking ``examples(n)`` draws, per profile.
EXAMPLE_SCALE = {"ci": 1, "dev": 10}


def examples(n: int) -> int:
    """``n`` examples under the ci profile, ten times as many under dev. A test that sets its
    own ``max_examples`` overrides the profile's, so the tests whose count matters ask here."""
    return n * EXAMPLE_SCALE.get(HYPOTHESIS_PROFILE, 1)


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
