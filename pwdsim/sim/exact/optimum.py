"""Everything exact about one profile, as ``pwdsim solve`` shows it: the one-step optimum at
each engagement level and, for a profile with dynamics (sessions), the session references
(oracle, myopic, constant), the certified best plan with engagement hidden, the best
last-outcome robot and, with a ``safety`` section, the constrained optima."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pwdsim.sim.exact.solve import Solution, solve


@dataclass(frozen=True, eq=False)
class Optimum:
    """``solutions``: one per engagement level asked for, most engaged first. For a profile
    with dynamics, ``session`` is its compiled ``SessionModel``, ``references`` its
    ``SessionReferences`` and ``hidden`` its ``HiddenReferences``, and ``safety`` its
    ``SafetyReferences`` when it has a ``safety`` section, and ``worth`` its sensors'
    ``SensingWorth`` when it has sensors; else they are None."""

    profile: Any
    solutions: list[Solution]
    session: Any = None
    references: Any = None
    hidden: Any = None
    safety: Any = None
    worth: Any = None

    def cassandra_text(self) -> str:
        """The session model in Cassandra's ``.pomdp`` format (a profile with dynamics only),
        to cross-check with outside POMDP solvers."""
        from pwdsim.sim.model.pomdp import cassandra_text

        if self.session is None:
            raise ValueError("a profile without dynamics has no session model")
        return cassandra_text(self.session)


def optimum(profile: Any, settings: Any, engagement: str | None = None) -> Optimum:
    """The exact optimum of ``profile`` at ``engagement`` (every level when None) and, if it
    has dynamics, its session references. Raises ``SettingsError`` for a level it lacks."""
    solutions = solve(profile, settings, engagement)
    if profile.dynamics is None:
        return Optimum(profile, solutions)
    from pwdsim.sim.exact.oracle import hidden_references, session_references

    session, references = session_references(profile, settings)
    hidden = hidden_references(session)
    safety = None
    if profile.safety is not None:
        from pwdsim.sim.exact.safety import safety_references

        safety = safety_references(profile, settings, session, hidden.solution)
    worth = None
    if profile.sensors:
        from pwdsim.sim.exact.worth import profile_sensor_worth

        worth = profile_sensor_worth(profile, settings, session, references)
    return Optimum(profile, solutions, session, references, hidden, safety, worth)
