"""How settled a session profile's advice is: the first question and the rest rule, per draw.

A profile with ``dynamics:`` (sessions, docs/sessions.md) is not linear in its probabilities,
so ``pwdsim.data.recommend``'s closed form does not apply. Here each profile drawn inside the
ranges of its responses (or from a fitted profile's counts; ``pwdsim.data.uncertain
.draw_profiles``, the same draws as the one-step recommendation, stream 0) and of its dynamics
rows (``pwdsim.data.dynamics_draws``, stream 1) is compiled into its session model and solved
exactly:

- the **oracle** (engagement visible, ``pwdsim.sim.exact.oracle``): its first question at each
  start level, by finite-horizon backward induction; every draw;
- the **best last-outcome policy** (``pwdsim.sim.exact.memoryless``): the deterministic
  memoryless policy of highest session value, by exhaustive enumeration of all 12^5; its
  action after each outcome is the robot's rule (after no response, after a relevant answer,
  ...), a low follow-up rate being a rest; every draw (about 0.1 s each). Not with a
  caregiver, as ``pwdsim solve``: 13^6 rules, seconds a draw;
- the **hidden optimum** (``sim.exact.belief``, the robot that cannot see engagement,
  certified): its first question and the value of sensing, on the first ``HIDDEN_DRAWS``
  draws only (about 0.3 to 0.5 s each, three to four times the last-outcome policy);
- with a **safety limit** (``safety:``, docs/caregiver.md): the constrained optimum with
  engagement visible (``sim.exact.constrained``, a linear program, about 0.01 s): its first
  question, its expected low turns and calls, and the price of the limit (the oracle's value
  minus its own), every draw; and once, on the profile as written (the point of its ranges),
  the library's whole set of safety references (``sim.exact.safety``: the robot that cannot
  see engagement under the limit, certified), from which the plan states the limit's price.
  The constrained optimum with engagement hidden is not drawn: one costs seconds.

Shapes: D draws, E levels, A actions, O observations (5, or 6 with a caregiver).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pwdsim.data.dynamics_draws import draw_dynamics
from pwdsim.data.uncertain import draw_profiles
from pwdsim.errors import SettingsError
from pwdsim.sim.engine.seeding import replica_generator

#: Profiles drawn by default: each needs its best last-outcome policy, about 0.1 s.
SESSION_DRAWS = 100
#: Draws on which the hidden optimum is solved (the first ones): each takes 0.3 to 0.5 s.
HIDDEN_DRAWS = 10


@dataclass
class SafetyDraws:
    """The safety limit over the draws. ``first``: per start level, Counter of the constrained
    oracle's most likely first action; ``values`` (D',) its session value, ``low_turns`` and
    ``calls`` (D',) its expected counts, ``price`` (D',) the oracle's value minus its own, over
    the D' draws in which some robot that sees engagement keeps the limits; ``infeasible``:
    the number of draws in which none does; ``limits`` {name: limit}; ``point``: the
    ``SafetyReferences`` of the profile as written (None when no robot keeps it there);
    ``point_refused``: why, then."""

    limits: dict[str, float]
    first: dict[str, Counter]
    values: np.ndarray
    low_turns: np.ndarray
    calls: np.ndarray
    price: np.ndarray
    infeasible: int
    point: Any = None
    point_refused: str | None = None
    point_session: Any = None


@dataclass
class SessionRecommendation:
    """``first``: per start level, Counter of the oracle's first action index over the draws;
    ``rules``: Counter of the best memoryless policy (O,) as a tuple (empty with a caregiver);
    ``rule_after``: per observation, Counter of its action; ``actions``, ``observations``,
    ``levels`` name them; ``draws`` (D), ``sampler``, ``seed``; ``oracle_values`` (D,),
    ``memoryless_values`` (D,) (empty with a caregiver); ``dynamics_sampler`` how the
    dynamics rows were drawn ("" when they are taken as written); ``hidden``: the hidden
    optimum over its first ``hidden_draws`` draws: ``first`` Counter of its first action,
    ``lower``/``upper`` (H,) certified values, ``sensing`` (H,) the oracle's value minus its
    lower bound; ``safety`` the ``SafetyDraws`` (None without a limit)."""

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
    hidden: dict[str, Any] | None = None
    hidden_draws: int = 0
    dynamics_sampler: str = ""
    safety: SafetyDraws | None = None
    caregiver: bool = False
    notes: list[str] = field(default_factory=list)

    @property
    def exact(self) -> bool:
        """Whether every draw is the profile: no ranges, no counts."""
        return self.source == "point" and not self.dynamics_sampler


def drawn_profile(profile: Any, table: np.ndarray, cells: tuple[tuple[str, str], ...],
                  rows: dict[tuple[str, str, str | None], dict[str, float]] | None = None) -> Any:
    """``profile`` with the responses of one draw ``table`` (K, 3) over ``cells``: each cell a
    point (relevant, irrelevant), none the rest; and the dynamics ``rows`` of that draw
    (``DynamicsDraws.draw``: (level, outcome, difficulty) -> {next level: probability}),
    each a point; everything else as written."""
    from pwdsim.profiles.model import Profile

    data = profile.model_dump(mode="python", exclude_none=True)
    data.pop("provenance", None)  # a draw is a point: no counts to draw from again
    for (level, difficulty), (r, i, _) in zip(cells, table, strict=True):
        data["responses"][level][difficulty] = {"relevant": float(r), "irrelevant": float(i)}
    for (level, outcome, difficulty), row in (rows or {}).items():
        holder = data["dynamics"]["engagement"][level]
        if difficulty is None:
            holder[outcome] = dict(row)
        else:
            holder[outcome][difficulty] = dict(row)
    drawn = Profile.model_validate(data)
    drawn.set_folder(getattr(profile, "_folder", None))
    return drawn


def recommend_sessions(profile: Any, settings: Any, *, draws: int = SESSION_DRAWS,
                       seed: int = 0, hidden_draws: int = HIDDEN_DRAWS) -> SessionRecommendation:
    """The shares, over ``draws`` profiles drawn with root ``seed``, in which each first
    question (the oracle's, per start level) and each last-outcome rule is best; the hidden
    optimum on the first ``hidden_draws`` of them; with a safety limit, the constrained optimum
    per draw and the safety references of the profile as written (see the module)."""
    from pwdsim.sim.exact.constrained import constrained_plan, level_model, safety_limits
    from pwdsim.sim.exact.memoryless import best_memoryless
    from pwdsim.sim.exact.oracle import hidden_solution, references
    from pwdsim.sim.model.caregiver import has_call
    from pwdsim.sim.model.session import compile_session, progression_target

    if profile.dynamics is None:
        raise SettingsError(f"profile {profile.name!r} has no sessions (dynamics)")
    if hidden_draws < 0:
        raise SettingsError(f"the hidden optimum's draws must be 0 or more, not {hidden_draws}")
    target = progression_target(profile)
    drawn = draw_profiles(profile, draws, replica_generator(seed, 0))
    rows = draw_dynamics(profile, draws, replica_generator(seed, 1))
    exact = drawn.source == "point" and not rows.rows
    limits = safety_limits(profile)
    first: dict[str, Counter] = {}
    rules: Counter = Counter()
    after: dict[str, Counter] = {}
    oracle_values, memoryless_values = [], []
    hidden_first: Counter = Counter()
    lower, upper, sensing = [], [], []
    safe_first: dict[str, Counter] = {}
    safe = {"values": [], "low_turns": [], "calls": [], "price": []}
    infeasible = 0
    session = None
    caregiver = False
    for k, table in enumerate(drawn.tables[:1] if exact else drawn.tables):
        one = profile if exact else drawn_profile(profile, table, drawn.cells,
                                                   rows.draw(k) if rows.rows else None)
        session = compile_session(one, settings, target=target)
        caregiver = has_call(session)
        observations = _observations(session)
        refs = references(session)
        for e, level in enumerate(session.levels):
            if _starts(session, e):
                first.setdefault(level, Counter())[int(refs.oracle_policy[0, e])] += 1
        oracle_values.append(refs.oracle_value)
        if not caregiver:  # 13^6 last-outcome rules with a caregiver: not valued (as solve)
            best = best_memoryless(session)
            rules[tuple(int(a) for a in best.policy)] += 1
            for o, name in enumerate(observations):
                after.setdefault(name, Counter())[int(best.policy[o])] += 1
            memoryless_values.append(best.value)
        if k < hidden_draws:
            pomdp, solution = hidden_solution(session)
            hidden_first[int(solution.action(0, pomdp.start))] += 1
            lower.append(float(solution.lower))
            upper.append(float(solution.upper))
            sensing.append(refs.oracle_value - float(solution.lower))
        if limits:
            try:
                plan = constrained_plan(level_model(session), limits)
            except SettingsError:
                infeasible += 1
            else:
                for e, level in enumerate(session.levels):
                    if _starts(session, e):
                        safe_first.setdefault(level, Counter())[
                            int(plan.policy[0, e].argmax())] += 1
                safe["values"].append(plan.value)
                safe["low_turns"].append(plan.expected["low_turns"])
                safe["calls"].append(plan.expected.get("calls", 0.0))
                safe["price"].append(refs.oracle_value - plan.value)
    assert session is not None
    if exact:  # every draw is the profile: the answers of one, counted for each draw
        for counter in (*first.values(), rules, *after.values(), hidden_first,
                        *safe_first.values()):
            for key in counter:
                counter[key] = len(drawn.tables)
        for values in (oracle_values, memoryless_values, *safe.values()):
            values[1:] = values[:1] * (len(drawn.tables) - 1) if values else []
        infeasible *= len(drawn.tables)
    hidden = None
    if lower:
        hidden = {"first": hidden_first, "lower": np.array(lower), "upper": np.array(upper),
                  "sensing": np.array(sensing)}
    safety = None
    if limits:
        safety = SafetyDraws(limits, safe_first, *(np.array(v) for v in safe.values()),
                             infeasible)
        safety.point, safety.point_session, safety.point_refused = _point_safety(
            profile, settings, target)
    return SessionRecommendation(profile, session.levels, session.actions,
                                 _observations(session), first, rules, after,
                                 len(drawn.tables), drawn.sampler, drawn.source, seed,
                                 np.array(oracle_values), np.array(memoryless_values), hidden,
                                 len(drawn.tables) if exact and lower else len(lower),
                                 rows.sampler, safety, caregiver)


def _starts(session: Any, e: int) -> bool:
    """Whether a session can start at level ``e``."""
    per_level = len(session.start) // len(session.levels)  # the outcomes, first Q
    return bool(session.start[e * per_level] > 0)


def _observations(session: Any) -> tuple[str, ...]:
    """The robot's observations (O,): the outcomes of a turn, and the caregiver's visit."""
    from pwdsim.sim.model.caregiver import CAREGIVER_OUTCOMES, has_call
    from pwdsim.sim.model.mdp import STATES

    return CAREGIVER_OUTCOMES if has_call(session) else tuple(STATES)


def _point_safety(profile: Any, settings: Any, target: Any) -> tuple[Any, Any, str | None]:
    """The ``SafetyReferences`` of ``profile`` as written (its ranges' point) and its session
    model, or None and the reason when no robot keeps the limits there."""
    from pwdsim.sim.exact.oracle import hidden_solution
    from pwdsim.sim.exact.safety import safety_references
    from pwdsim.sim.model.session import compile_session

    session = compile_session(profile, settings, target=target)
    try:
        refs = safety_references(profile, settings, session, hidden_solution(session)[1])
    except SettingsError as exc:
        return None, session, str(exc)
    return refs, session, None
