"""The ``pwdsim`` command line: parse, call the library, render, map errors to exit statuses.

The only package that imports typer. Results go to stdout (``--json`` without markup),
diagnostics and progress to stderr. Exit statuses: 0 success, 1 a problem in the user's
input or files (each reported as one plain line), 2 a usage error (typer's), 130 interrupted.
One module per face: ``profiles``, ``runs``, ``data``, ``report``, ``sessions``, ``sensing``, ``robot``,
``offline``, ``sweeps``, ``serve``;
``app`` holds the typer app and what they share. Each command parses, calls one library
function and renders with ``pwdsim.report``.
"""

from __future__ import annotations

# The faces, imported in the order their commands are listed in --help.
from pwdsim.cli import profiles, runs, data, report, sessions, sensing, robot, offline, serve, sweeps  # noqa: F401, I001
from pwdsim.cli.app import app

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point."""
    app()
