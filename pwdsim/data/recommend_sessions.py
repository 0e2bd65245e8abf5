"""How settled a session profile's advice is: the first question and the rest rule, per draw.

A profile with ``dynamics:`` (sessions, docs/sessions.md) is not linear in its probabilities,
so ``pwdsim.data.recommend``'s closed form does not apply. Here each profile drawn inside the
ranges (or from a fitted profile's counts; ``pwdsim.data.uncertain.draw_profiles``, the same
draws as the one-step recommendation) is compiled into its session model and solved exactly:

- the **oracle** (engagement visible, ``pwdsim.sim.exact.oracle``): its first question at each
  start level, by finite-horizon backward induction;
- the **best last-outcome policy** (``pwdsim.sim.exact.memoryless``): the deterministic
  memoryless policy of highest session value, by exhaustive enumeration of all 12^5; its
  action after each outcome is the robot's rule (after no response, after a relevant answer,
  ...), a low follow-up rate being a rest.

The share of draws in which each is best follows; the dynamics rows are taken as written (the
profile format has no ranges for them). The hidden-engagement optimum (``sim.exact.belief``,
the robot that cannot see engagement, certified) is solved only for exact numbers, where every
draw is the profile: one solve takes a second or more, too many for hundreds of draws.

Shapes: D draws, E levels, A actions, O = 5 observations.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from pwdsim.data.uncertain import draw_profiles
from pwdsim.errors import SettingsError
from pwdsim.sim.engine.seeding import replica_generator

#: Profiles drawn by default: each needs its best last-outcome policy, about 0.35 s.
SESSION_DRAWS = 100


@dataclass
class SessionRecommendation:
    """``first``: per start level, Counter of the oracle's first action index over the draws;
    ``rules``: Counter of the best memoryless policy (O,) as a tuple; ``rule_after``: per
    observation, Counter of its action; ``actions``, ``observations``, ``levels`` name them;
    ``draws`` (D), ``sampler``, ``seed``; ``point`` the undrawn profile's answers
    (oracle first actions (E,), memoryless policy (O,))."""

    profile: Any
    levels: tuple[str, ...]
    actions: tuple[tuple[float, str], ...]
    observations: tuple[str, ...]
    first: dict[str, Counter]
    rules: Counter
    rule_after: dict[str, Counter]
    draws: int
    sampler: str
    source: str
    seed: int
    oracle_values: np.ndarray
    memoryless_values: np.ndarray
    hidden: dict[str, float] | None = None  # exact numbers only: the belief optimum's first
    # action index ("action") and its certified value interval ("lower", "upper")


def drawn_profile(profile: Any, table: np.ndarray, cells: tuple[tuple[str, str], ...]) -> Any:
    """``profile`` with the responses of one draw ``table`` (K, 3) over ``cells``: each cell a
    point (relevant, irrelevant), none the rest; everything else as written."""
    from pwdsim.profiles.model import Profile

    data = profile.model_dump(mode="python", exclude_none=True)
    data.pop("provenance", None)  # a draw is a point: no counts to draw from again
    for (level, difficulty), (r, i, _) in zip(cells, table, strict=True):
        data["responses"][level][difficulty] = {"relevant": float(r), "irrelevant": float(i)}
    drawn = Profile.model_validate(data)
    drawn.set_folder(getattr(profile, "_folder", None))
    return drawn


def recommend_sessions(profile: Any, settings: Any, *, draws: int = SESSION_DRAWS,
                       seed: int = 0) -> SessionRecommendation:
    """The shares, over ``draws`` profiles drawn with root ``seed``, in which each first
    question (the oracle's, per start level) and each last-outcome rule is best."""
    from pwdsim.sim.exact.memoryless import best_memoryless
    from pwdsim.sim.exact.oracle import references
    from pwdsim.sim.model.mdp import STATES
    from pwdsim.sim.model.session import compile_session, progression_target

    if profile.dynamics is None:
        raise SettingsError(f"profile {profile.name!r} has no sessions (dynamics)")
    if getattr(profile, "caregiver", None) is not None or getattr(profile, "safety", None):
        raise SettingsError(f"profile {profile.name!r} has a caregiver or a safety limit, whose "
                            "calls and limits this recommendation does not draw yet; pwdsim "
                            "solve gives its exact plan (docs/caregiver.md)")
    target = progression_target(profile)
    drawn = draw_profiles(profile, draws, replica_generator(seed, 0))
    first: dict[str, Counter] = {}
    rules: Counter = Counter()
    after: dict[str, Counter] = {o: Counter() for o in STATES}
    oracle_values, memoryless_values = [], []
    session = None
    for table in drawn.tables:
        one = drawn_profile(profile, table, drawn.cells) if drawn.source != "point" else profile
        session = compile_session(one, settings, target=target)
        refs = references(session)
        for e, level in enumerate(session.levels):
            if session.start[e * len(STATES)] > 0:
                first.setdefault(level, Counter())[int(refs.oracle_policy[0, e])] += 1
        best = best_memoryless(session)
        rules[tuple(int(a) for a in best.policy)] += 1
        for o, name in enumerate(STATES):
            after[name][int(best.policy[o])] += 1
        oracle_values.append(refs.oracle_value)
        memoryless_values.append(best.value)
    assert session is not None
    hidden = None
    if drawn.source == "point":
        from pwdsim.sim.exact.oracle import hidden_solution

        pomdp, solution = hidden_solution(session)
        hidden = {"action": int(solution.action(0, pomdp.start)),
                  "lower": float(solution.lower), "upper": float(solution.upper)}
    return SessionRecommendation(profile, session.levels, session.actions, tuple(STATES), first,
                                 rules, after, len(drawn.tables), drawn.sampler, drawn.source,
                                 seed, np.array(oracle_values), np.array(memoryless_values),
                                 hidden)

