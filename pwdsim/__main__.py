"""``python -m pwdsim``: the same as the ``pwdsim`` command."""

from pwdsim.cli import main

main()
