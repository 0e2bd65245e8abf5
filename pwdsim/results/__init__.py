"""Stage 3, results: what a run leaves on disk, and its replay.

``tables`` writes ``metrics.csv`` and ``policy.csv``, ``record`` the ``run.json`` record
(and reads it back strictly), ``folder`` a whole results folder, ``atomic`` the safe writes
under all of them, and ``rerun`` replays a record and compares the numbers.
"""
