"""Exact solvers and references, no simulation: the one-step optimum (``solve``), the
session oracle, myopic and constant references (``oracle``), the hidden-engagement POMDP's
certified interval and the robot that plays it (``belief``), the best last-outcome policy
(``memoryless``). Imports ``pwdsim.sim.model``."""
