"""Off-policy evaluation and safe improvement from logged sessions (docs/evaluate.md).

A stage after ``data``: it reads logs (``pwdsim.data.logs``), fits models (``pwdsim.data``) and
values policies exactly on the simulator's model (``pwdsim.sim``). The estimators themselves
(``estimators``, ``bounds``) are pure functions on arrays of logged turns.
"""
