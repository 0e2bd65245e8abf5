"""A face: the robot runtime, its JSON-lines bridge and the rehearsal in a terminal.

``runtime`` (``Robot.load``, sessions turn by turn, the log), ``logfile`` (the log appended
atomically per turn), ``questions`` (question banks), ``bridge`` (``pwdsim robot``: one JSON
object a line on stdin and stdout), ``talk`` (``pwdsim talk``). None imports numba, scipy or
pwdsim's simulation: a robot's small computer needs numpy and pwdsim's formats only.
"""

from __future__ import annotations


def __getattr__(name: str):
    if name in ("Robot", "Session", "Step"):
        from pwdsim.robot import runtime

        return getattr(runtime, name)
    raise AttributeError(f"module 'pwdsim.robot' has no attribute {name!r}")
