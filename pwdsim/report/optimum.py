"""``pwdsim solve``'s report: each level's ``Q*`` (``report.runs``) and, for a profile with
sessions, its references (``report.sessions``) and safety limits (``report.caregiver``), from a ``pwdsim.sim.exact.optimum.Optimum``."""

from __future__ import annotations

from typing import Any

from rich.console import Group

from pwdsim.report.runs import solution_json, solution_table


def optimum_view(optimum: Any, settings: Any) -> Group:
    """``pwdsim solve``'s tables: each level's ``Q*`` and, for sessions, the references
    (``optimum``: a ``pwdsim.sim.exact.optimum.Optimum``)."""
    parts: list[Any] = [solution_table(optimum.profile, s, settings) for s in optimum.solutions]
    if optimum.session is not None:
        from pwdsim.report.sessions import session_view

        parts.append(session_view(optimum.profile, optimum.session, optimum.references,
                                  optimum.hidden))
    if optimum.safety is not None:
        from pwdsim.report.caregiver import safety_view

        parts.append(safety_view(optimum.profile, optimum.session, optimum.safety))
    if optimum.worth is not None:
        from pwdsim.report.sensing import worth_view

        parts.append(worth_view(optimum.profile, optimum.worth))
    return Group(*parts)


def optimum_json(optimum: Any) -> dict[str, Any]:
    """``solution_json`` of the levels, with ``"session"`` (``session_json``) for sessions."""
    document = solution_json(optimum.profile, optimum.solutions)
    if optimum.session is not None:
        from pwdsim.report.sessions import session_json

        document["session"] = session_json(optimum.session, optimum.references, optimum.hidden)
    if optimum.safety is not None:
        from pwdsim.report.caregiver import safety_json

        document["safety"] = safety_json(optimum.session, optimum.safety)
    if optimum.worth is not None:
        from pwdsim.report.sensing import worth_json

        document["sensing"] = worth_json(optimum.worth)
    return document
