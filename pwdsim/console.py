"""The ``pwdsim`` console script and ``python -m pwdsim``: the command line, loaded inside a guard.

Loading ``pwdsim.cli`` imports typer, click and rich (about 0.2 s); a Ctrl-C in that moment
would otherwise end in Python's traceback of whatever was importing. Here it ends as one during
a command does (``pwdsim.cli``): the line "interrupted" and exit status 130. This module
imports nothing of pwdsim at start-up, so the unguarded moment is Python's own start.
"""

from __future__ import annotations

import sys


def main() -> None:
    """Run the command line; a Ctrl-C before a command runs is "interrupted", exit 130."""
    try:
        from pwdsim.cli import main as command_line

        command_line()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
