"""The rules of a profile's ``caregiver`` and ``safety`` sections against the rest of it.

The pydantic models (``pwdsim.profiles.model.Caregiver``, ``Safety``) check each number alone.
These rules need the whole profile: both sections need sessions (``dynamics``); the levels a
visit or an unanswered call leads to must be levels the profile has; a profile whose
``no_follow_up`` row depends on the difficulty must say (``otherwise``) what follows a call
nobody answers, since a call asks no question; a ``calls`` limit needs a caregiver to call;
and ``low_turns`` must be achievable at all.

The last is checked against the least expected number of low turns any robot achieves that
sees engagement, whatever follow-up rates it may use: the chain of levels is linear in the
rate, so the least is reached with rates 0 and 1 (rest, or ask), and with the call. With a
``calls`` limit it is the least under that limit too, from the Lagrangian dual of the
constrained problem (strong duality holds for a finite constrained MDP, a linear program):
``max over mu >= 0 of (least of low turns + mu * calls) - mu * limit``, a concave function of
``mu`` maximised by a ternary search. ``pwdsim solve`` checks again with the experiment's own
actions (``pwdsim.sim.exact.constrained``).
"""

from __future__ import annotations

from typing import Any

from pwdsim.profiles.diagnostics import Diagnostic, Positions, dotted
from pwdsim.vocab import DIFFICULTIES

#: The outcome rows of a level that follow a follow-up question, and their response index.
_ANSWERS = (("relevant", 0), ("irrelevant", 1), ("none", 2))

#: Steps of the ternary search over the calls' multiplier, and its widest multiplier.
_SEARCH_STEPS = 200
_MU_MAX = 1e4


def caregiver_rules(profile: Any, positions: Positions, file: str) -> list[Diagnostic]:
    """Every problem of ``profile.caregiver`` and ``profile.safety`` against the rest of
    ``profile`` (none without either section)."""
    caregiver, safety = profile.caregiver, profile.safety
    if caregiver is None and safety is None:
        return []
    found: list[Diagnostic] = []

    def error(path: tuple, message: str) -> None:
        found.append(Diagnostic(file, *positions.of_key(path), "error", dotted(path), message))

    if profile.dynamics is None:
        for key, section in (("caregiver", caregiver), ("safety", safety)):
            if section is not None:
                error((key,), f"a {key} section needs sessions: add a dynamics section "
                      "(docs/sessions.md), or remove this one")
        return found
    have = set(profile.levels)
    levels_text = ", ".join(profile.levels)
    if caregiver is not None:
        for key in ("after", "otherwise"):
            dist = getattr(caregiver, key)
            for level, p in ({} if dist is None else dist.given()).items():
                if p > 0 and level not in have:
                    error(("caregiver", key, level),
                          f"leads to {level} engagement, which the profile has no responses for "
                          f"(it has {levels_text}); set it to 0 or add responses.{level}")
        if caregiver.otherwise is None:
            by_difficulty = [lvl for lvl in profile.levels
                             if (rows := getattr(profile.dynamics.engagement, lvl)) is not None
                             and rows.no_follow_up.easy is not None]
            if by_difficulty:
                error(("caregiver",), f"the no_follow_up row of {', '.join(by_difficulty)} "
                      "depends on the difficulty, and a call asks no question: add otherwise: "
                      "{...}, the engagement after a call nobody answers")
    if safety is not None and safety.calls is not None and caregiver is None:
        error(("safety", "calls"), "there is no caregiver to call: add a caregiver section, or "
              "remove calls")
    if safety is not None and not found and _dynamics_complete(profile):
        least = least_low_turns(profile)
        if safety.low_turns < least - 1e-9:
            under = "" if safety.calls is None else f" and at most {safety.calls:g} calls"
            error(("safety", "low_turns"),
                  f"at most {safety.low_turns:g} low turns a session cannot be kept: even a robot "
                  f"that sees engagement has at least {least:.3f} in expectation{under} "
                  "(whatever it asks or rests, calling the caregiver when that helps); raise "
                  f"low_turns to at least {least:.3f}" + ("" if safety.calls is None else
                                                          ", or allow more calls"))
    return found


def _dynamics_complete(profile: Any) -> bool:
    """Whether every level has its dynamics rows and every row stays among the levels (else
    ``pwdsim.profiles.sessions`` reports it, and nothing here can be computed)."""
    have = set(profile.levels)
    dynamics = profile.dynamics
    for level in profile.levels:
        rows = getattr(dynamics.engagement, level)
        if rows is None:
            return False
        for key in ("no_follow_up", "relevant", "irrelevant", "none"):
            for d in DIFFICULTIES:
                if any(p > 0 and lvl not in have
                       for lvl, p in getattr(rows, key).after(d).given().items()):
                    return False
    return all(p == 0 or lvl in have for lvl, p in dynamics.start.given().items())


def level_chains(profile: Any) -> tuple[Any, Any]:
    """The engagement chain of each extreme choice, with engagement seen: ``chains`` (C, E, E),
    ``P(next level | level)`` of resting before each difficulty (rate 0), asking each
    difficulty (rate 1), and, with a caregiver, calling; ``calls`` (C,) 1 for the call."""
    import numpy as np  # here, not at the top: validating a profile without safety needs none

    levels = profile.levels
    rows = [getattr(profile.dynamics.engagement, lvl) for lvl in levels]
    chains, calls = [], []
    for d_index, d in enumerate(DIFFICULTIES):
        chains.append([row.no_follow_up.after(d).vector(levels) for row in rows])
        asked = []
        for lvl, row in zip(levels, rows, strict=True):
            table = profile.table(lvl)[d_index]
            asked.append(sum(table[i] * np.array(getattr(row, key).after(d).vector(levels))
                             for key, i in _ANSWERS))
        chains.append(asked)
        calls += [0.0, 0.0]
    caregiver = profile.caregiver
    if caregiver is not None:
        after = np.array(caregiver.after.vector(levels))
        call = []
        for row in rows:
            otherwise = (np.array(caregiver.otherwise.vector(levels)) if caregiver.otherwise
                         is not None else np.array(row.no_follow_up.after("easy").vector(levels)))
            call.append(caregiver.comes * after + (1 - caregiver.comes) * otherwise)
        chains.append(call)
        calls.append(1.0)
    return np.array(chains, dtype=np.float64), np.array(calls)


def least_low_turns(profile: Any) -> float:
    """The least expected number of turns a session starts at the lowest level, over every
    robot that sees engagement (and, with ``safety.calls``, keeps that limit); see the
    module's docstring."""
    import numpy as np

    chains, calls = level_chains(profile)
    start = np.array(profile.dynamics.start.vector(profile.levels))
    turns = int(profile.dynamics.turns)
    low = np.zeros(len(profile.levels))
    low[-1] = 1.0
    limit = None if profile.safety is None else profile.safety.calls
    if limit is None or profile.caregiver is None:
        return _least(chains, calls, start, low, turns, 0.0)
    lo, hi = 0.0, _MU_MAX
    for _ in range(_SEARCH_STEPS):  # the dual is concave in mu: a ternary search
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        if (_least(chains, calls, start, low, turns, m1) - m1 * limit
                < _least(chains, calls, start, low, turns, m2) - m2 * limit):
            lo = m1
        else:
            hi = m2
    mu = (lo + hi) / 2
    return max(_least(chains, calls, start, low, turns, mu) - mu * limit,
               _least(chains, calls, start, low, turns, 0.0))


def _least(chains, calls, start, low, turns: int, mu: float) -> float:
    """``min`` over policies of E[low turns + mu * calls]: backward induction over turns.
    ``chains`` (C, E, E), ``calls`` (C,), ``start`` and ``low`` (E,)."""
    v = 0 * start
    for _ in range(turns):
        v = low + (mu * calls[:, None] + chains @ v).min(axis=0)
    return float(start @ v)
