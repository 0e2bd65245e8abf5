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

import copy
import sys
from typing import Any

# The faces, imported in the order their commands are listed in --help.
from pwdsim.cli import profiles, runs, data, report, sessions, sensing, robot, offline, serve, sweeps  # noqa: F401, I001
from pwdsim.cli.app import app

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point. ``pwdsim COMMAND ...`` builds the parser of that command
    alone: typer builds every registered command's parser from its signature before it reads
    the command line, 2 to 4 ms each on this project's machine, which every command's
    start-up paid for all 24. Anything else (``pwdsim -h``, ``--version``, a mistyped command) builds
    them all, so the full help and typer's suggestions are as before."""
    (_only(sys.argv[1]) if len(sys.argv) > 1 else app)()


def _only(name: str) -> Any:
    """A copy of ``app`` with the one command called ``name``, or ``app`` if none is."""
    from typer.main import get_command_name

    chosen = [c for c in app.registered_commands
              if (c.name or get_command_name(c.callback.__name__)) == name]
    if not chosen:
        return app
    one = copy.copy(app)  # the same settings and callback (--version); app itself unchanged
    one.registered_commands = chosen
    return one
