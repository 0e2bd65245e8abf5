"""Every exact reference of a profile's safety limits, for ``pwdsim solve``.

- **oracle**: the constrained optimum with engagement visible (``constrained``, an LP), its
  multipliers, and the least low turns such a robot can have;
- **hidden**: the certified interval of the constrained optimum with engagement hidden
  (``constrained_hidden``), the lambda of its bound, and, when no blind robot found keeps the
  limits, the interval of the least low turns a blind robot has;
- **sensed** (a profile with sensors): the same interval for the robot that reads all the
  profile's sensors (``constrained_sensing``), and its optimum without the limits;
- **unconstrained**: both optima without the limits, with the low turns and calls they make;
- **rules**: "call the caregiver after k unanswered follow-ups in a row" (k = 1, 2, 3) on
  the best robot on the last outcome without a caregiver (``call_rule``), each valued
  exactly, beside the constrained optima at the rule's own low turns (how many calls the
  optimum needs there) and the fewest calls any robot that sees engagement needs there.
"""

from __future__ import annotations

from dataclasses import dataclass

from pwdsim.sim.exact.call_rule import RuleValue, value_rule
from pwdsim.sim.exact.constrained import (
    ConstrainedPlan,
    constrained_plan,
    least,
    level_model,
    safety_limits,
)
from pwdsim.sim.exact.constrained_hidden import (
    HiddenConstrained,
    LagrangianSolver,
    Plan,
    solve_constrained_hidden,
)

#: The rules compared: call after this many unanswered follow-ups in a row.
RULE_KS = (1, 2, 3)


@dataclass(frozen=True, eq=False)
class RuleComparison:
    """A rule (``rule``), the constrained optima at its low turns (``visible``, ``hidden``)
    and the fewest calls a robot that sees engagement needs to keep them (``fewest_calls``)."""

    rule: RuleValue
    visible: ConstrainedPlan
    hidden: HiddenConstrained
    fewest_calls: float


@dataclass(frozen=True, eq=False)
class SensedSafety:
    """The robot with the sensors ``names`` (engagement hidden, the readings seen): its
    constrained optimum ``hidden`` (reads per session in ``hidden.reads``), and without the
    limits its plan ``free`` (multipliers 0) with ``free_interval`` the certified interval of
    that optimum (``free.value`` and the upper bound at multipliers 0)."""

    names: tuple[str, ...]
    hidden: HiddenConstrained
    free: Plan
    free_interval: tuple[float, float]


@dataclass(frozen=True, eq=False)
class SafetyReferences:
    """The limits (``limits``), ``oracle`` and ``hidden`` constrained optima, the
    unconstrained ones (``free_visible``; ``free_hidden``: the blind plan without limits, its
    value ``free_interval`` certified), ``least_visible`` low turns, the ``rules``, and
    whether there is a ``caregiver`` to call; ``sensed`` the same with the profile's sensors
    (None without sensors)."""

    limits: dict[str, float]
    oracle: ConstrainedPlan
    hidden: HiddenConstrained
    free_visible: ConstrainedPlan
    free_hidden: Plan
    free_interval: tuple[float, float]
    least_visible: float
    rules: list[RuleComparison]
    caregiver: bool = True
    sensed: SensedSafety | None = None


def safety_references(profile, settings, session, hidden_solution) -> SafetyReferences:
    """The references of ``profile.safety`` on ``session`` (its ``SessionModel`` compiled
    under ``settings``, with the caregiver when the profile has one); ``hidden_solution`` the unconstrained
    ``BeliefSolution`` of its POMDP. ``SettingsError`` when no robot that sees engagement keeps
    the limits with the experiment's actions."""
    from pwdsim.sim.model.caregiver import has_call
    from pwdsim.sim.model.pomdp import from_session

    limits = safety_limits(profile)
    model = level_model(session)
    oracle = constrained_plan(model, limits)
    pomdp = from_session(session)
    solver = LagrangianSolver(pomdp, list(limits))
    pool: list[Plan] = []
    hidden = solve_constrained_hidden(pomdp, limits, oracle.multipliers, solver, pool)
    free_hidden = pool[0]  # the plan of multipliers 0: the blind optimum without limits
    rules = []
    if has_call(session):
        base = _base_policy(profile, settings)
        low_only = solver.with_limits(["low_turns"])
        for k in RULE_KS:
            rule = value_rule(session, base, k)
            at = {"low_turns": rule.low_turns}
            visible = constrained_plan(model, at)
            blind = solve_constrained_hidden(pomdp, at, visible.multipliers, low_only, pool)
            rules.append(RuleComparison(rule, visible, blind, least(model, "calls", at)))
    sensed = (sensed_safety(profile, pomdp, limits, oracle.multipliers) if profile.sensors
              else None)
    return SafetyReferences(limits, oracle, hidden, constrained_plan(model, {}), free_hidden,
                            (hidden_solution.lower, hidden_solution.upper),
                            least(model, "low_turns", {k: v for k, v in limits.items()
                                                       if k != "low_turns"}), rules,
                            has_call(session), sensed)


def sensed_safety(profile, pomdp, limits: dict[str, float],
                  start_multipliers: dict[str, float] | None = None) -> SensedSafety:
    """The constrained optimum of ``pomdp`` (the profile's hidden-engagement POMDP, its
    caregiver included) with all of ``profile``'s sensors read, and its optimum without the
    limits, both certified."""
    import numpy as np

    from pwdsim.sim.exact.constrained_sensing import SensingLagrangianSolver
    from pwdsim.sim.model.sensing import sensor_specs, with_sensors

    specs = sensor_specs(profile)
    solver = SensingLagrangianSolver(with_sensors(pomdp, specs), list(limits))
    pool: list[Plan] = []
    hidden = solve_constrained_hidden(pomdp, limits, start_multipliers, solver, pool)
    free = pool[0]  # the plan of multipliers 0
    upper = solver.upper(np.zeros(len(limits)))
    return SensedSafety(tuple(s.name for s in specs), hidden, free,
                        (free.value, max(upper, free.value)))


def _base_policy(profile, settings):
    """The best memoryless robot on the last outcome of ``profile`` without its caregiver
    (``pwdsim.sim.exact.memoryless``), its actions after Q, NF, RR, IR, NR."""
    from pwdsim.sim.exact.memoryless import best_memoryless
    from pwdsim.sim.model.session import compile_session

    plain = profile.model_copy(update={"caregiver": None, "safety": None})
    return best_memoryless(compile_session(plain, settings, target=profile.target)).policy
