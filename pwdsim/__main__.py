"""``python -m pwdsim``: the same as the ``pwdsim`` command."""

from pwdsim.console import main

main()
