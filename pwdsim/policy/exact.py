"""A policy file's expected session return on a profile, computed exactly (no simulation).

The person is the profile's session model (``pwdsim.sim.model.session``, session ``number``
of a declining person); the robot is the policy file, seeing what its kind conditions on: the
turn, the last outcome (which the robot observes), the engagement level (engagement kinds: a
perfect sensor, the true level), or its own belief (belief kind: the file's filter, which may
differ from the person's model: a policy from a fitted profile valued on the true one).
Exploration and stochastic rules are included exactly.

- **constant, last-outcome, engagement, turn-engagement**: the policy is a function of the
  turn and the true state (level, last outcome), so backward induction over the true states
  values it exactly: ``V_t(s) = sum_a pi_t(a | s) (r(s, a) + gamma sum_s' P(s' | s, a)
  V_{t+1}(s'))``, ``V_T = 0``, value ``start @ V_0``. (T × S × A operations.)
- **belief**: the robot's belief is a function of the history, so the value is a sum over
  histories, grouped where the robot's belief is bit for bit the same (its future choices are
  then the same): for each group the joint mass over the true level ``m`` (E,), each turn
  ``value += sum_a pi(a | b) m @ r[:, a]`` and ``m' = pi(a | b) m @ K[:, a, o, :]`` for each
  outcome. Exact, and feasible while the groups stay few (about 4^t of them for a
  deterministic policy: up to ``MAX_GROUPS``, a session of about 8 turns). For longer sessions,
  when the file's filter is the person's own model, without exploration, the value is
  certified to an interval instead: at least the alpha-vectors' value at the start belief
  (each alpha-vector is the value of a conditional plan built from the next turn's vectors,
  so acting greedily on them earns at least as much: by induction over the turns,
  ``V^pi_t(b) >= r(b, a*) + sum_o P(o) V_Gamma_{t+1}(tau) >= alpha* . b``), and at most the
  optimum's certified upper bound (``pwdsim.sim.exact.belief.FreudenthalBound``). Otherwise
  ``SettingsError`` says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pwdsim.errors import SettingsError
from pwdsim.policy.format import OUTCOMES, TURN_OUTCOMES, Policy

#: The most belief groups a turn may hold in the exact sum over histories.
MAX_GROUPS = 30_000


@dataclass(frozen=True)
class PolicyValue:
    """A policy's expected session return from the start: ``value`` (exact when ``exact``;
    else the lower end of the certified interval ``[lower, upper]``), and ``method``."""

    value: float
    lower: float
    upper: float
    exact: bool
    method: str

    def __float__(self) -> float:
        return self.value


def policy_settings(policy: Policy, settings=None):
    """The settings a policy is valued under: ``settings``, else those it was exported with
    (its provenance), else the defaults; ``SettingsError`` when their action set is not the
    policy's."""
    from pwdsim.sim.model.mdp import action_pairs
    from pwdsim.sim.settings import Settings

    if settings is None:
        prov = policy.provenance if isinstance(policy.provenance, dict) else {}
        recorded = prov.get("settings")
        settings = Settings(**recorded) if isinstance(recorded, dict) else Settings()
    actions = tuple((float(r), d) for r, d in action_pairs(settings))
    same = len(actions) == len(policy.actions) and all(
        abs(r - r2) <= 1e-9 and d == d2
        for (r, d), (r2, d2) in zip(actions, policy.actions, strict=True))
    if not same:
        raise SettingsError(f"policy {policy.id!r} has {len(policy.actions)} actions that are not "
                            "the settings' action set; give the settings it was made with")
    return settings


def exact_value(policy: Policy, profile, settings=None, number: int = 0) -> PolicyValue:
    """The expected return of a session (session ``number`` of a declining person) of
    ``profile`` (a path, a built-in name or a ``Profile``) played by ``policy``, from the
    start distribution; see the module docstring for how each kind is valued."""
    from pwdsim.profiles.check import load_profile
    from pwdsim.sim.model.session import compile_session, progression_target

    from pwdsim.policy.playable import check_playable

    profile = profile if hasattr(profile, "dynamics") else load_profile(profile)
    check_playable(profile, "value it")
    settings = policy_settings(policy, settings)
    session = compile_session(profile, settings, target=progression_target(profile))
    if tuple(session.levels) != policy.levels:
        raise SettingsError(f"policy {policy.id!r} has the levels {', '.join(policy.levels)}; "
                            f"profile {profile.name!r} has {', '.join(session.levels)}")
    if policy.kind == "belief":
        return _belief_value(policy, session, number, _true_readings(policy, profile))
    value = _markov_value(policy, session, number)
    return PolicyValue(value, value, value, True, "backward induction over the true states")


def _markov_value(policy: Policy, session, number: int) -> float:
    k = min(number, session.n_sessions - 1)
    p, n_s, n_o = session.transition[k], session.n_states, len(OUTCOMES)
    er = (p * session.reward).sum(axis=2)  # (S, A)
    v = np.zeros(n_s)
    for t in range(session.turns - 1, -1, -1):
        pi = np.array([policy.probabilities(t + 1, OUTCOMES[s % n_o], session.levels[s // n_o])
                       for s in range(n_s)])  # (S, A)
        v = (pi * (er + session.gamma * p @ v)).sum(axis=1)
    return float(session.start @ v)


def _true_readings(policy: Policy, profile) -> tuple:
    """The sensors a belief policy's filter reads, as the person of ``profile`` gives them:
    ``(name, rows (E, E) P(reading | level), cost)`` each, in the filter's order; empty for a
    filter that reads none. ``SettingsError`` for a sensor the profile does not read every
    turn (a file's robot reads each of its sensors at every turn)."""
    from pwdsim.sim.model.sensing import EVERY_TURN, sensor_specs

    names = list(policy.filter.sensors) if policy.filter is not None else []
    if not names:
        return ()
    specs = {s.name: s for s in sensor_specs(profile) if s.when == EVERY_TURN}
    missing = [n for n in names if n not in specs]
    if missing:
        raise SettingsError(f"policy {policy.id!r} reads the sensor {missing[0]!r} at every "
                            f"turn, and profile {profile.name!r} has no such every-turn sensor; "
                            "value it on the profile it was made for")
    return tuple((n, specs[n].rows, specs[n].cost) for n in names)


def _belief_value(policy: Policy, session, number: int, readings: tuple = ()) -> PolicyValue:
    from pwdsim.sim.model.pomdp import from_session

    pomdp = from_session(session, number)
    f = policy.filter
    own = (f.kernel.shape == pomdp.kernel.shape and np.array_equal(f.kernel, pomdp.kernel)
           and np.array_equal(f.start, pomdp.start) and not f.sensors)
    deterministic = all(max(d) == 1.0 for d in policy.distributions)
    certifiable = own and deterministic and policy.explore == 0 and len(f.alphas) >= pomdp.horizon
    # A deterministic policy's groups at turn t are at most 4^(t-1): try the sum when that
    # fits, or when nothing else can value the policy.
    if not certifiable or len(TURN_OUTCOMES) ** (pomdp.horizon - 1) <= MAX_GROUPS:
        try:
            value = _history_sum(policy, pomdp, readings)
            return PolicyValue(value, value, value, True,
                               "the sum over histories, grouped by the robot's belief")
        except _TooMany:
            pass
    if not certifiable:
        raise SettingsError(
            f"policy {policy.id!r}: a belief policy's exact value over {pomdp.horizon} turns is a "
            f"sum over more than {MAX_GROUPS:,} histories, and it can be certified only on the "
            "person its filter was made from, without exploration; estimate it by simulation "
            "(pwdsim simulate PROFILE --policy POLICY)")
    from pwdsim.sim.exact.belief import FreudenthalBound

    lower = float((f.alphas[0] @ pomdp.start).max())
    upper = max(FreudenthalBound(pomdp, 96).value(pomdp.start), lower)
    return PolicyValue(lower, lower, upper, False,
                       "certified: the alpha-vectors' value below, the optimum's bound above")


class _TooMany(Exception):
    """The sum over histories would hold more than ``MAX_GROUPS`` groups."""


def _history_sum(policy: Policy, pomdp, readings: tuple = ()) -> float:
    """The exact value by the sum over histories grouped by the robot's belief (bytes).
    ``readings`` (``_true_readings``): the sensors the robot reads at the start of every turn,
    each reading drawn from its row at the person's level at that turn, independently given
    the level; each turn pays their costs; the groups are split by the readings first."""
    n_a = len(policy.actions)
    groups = {policy.start_belief().tobytes(): (policy.start_belief(), pomdp.start.copy())}
    total = 0.0
    for t in range(pomdp.horizon):
        discount = pomdp.gamma**t
        if readings:
            groups = _read(policy, groups, readings)
            total -= discount * sum(cost for _, _, cost in readings)
        new: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        for belief, mass in groups.values():
            probs = policy.probabilities(t + 1, belief=belief)
            for a in range(n_a):
                if probs[a] == 0:
                    continue
                total += discount * probs[a] * float(mass @ pomdp.reward[:, a])
                if t == pomdp.horizon - 1:
                    continue
                for o, outcome in enumerate(TURN_OUTCOMES):
                    m2 = probs[a] * (mass @ pomdp.kernel[:, a, o, :])
                    if m2.sum() <= 0:
                        continue
                    b2 = policy.update_belief(belief, a, outcome)
                    key = b2.tobytes()
                    if key in new:
                        new[key] = (new[key][0], new[key][1] + m2)
                    else:
                        new[key] = (b2, m2)
            if len(new) > MAX_GROUPS:
                raise _TooMany
        groups = new
    return total


def _read(policy: Policy, groups: dict, readings: tuple) -> dict:
    """``groups`` (belief bytes -> (belief (E,), mass (E,))) split by the turn's joint reading:
    each mass times the reading's probability at each level, each belief updated by the
    policy's own filter (``Policy.read``), groups whose beliefs agree merged again."""
    out: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    for belief, mass in groups.values():
        joint = [({}, mass)]
        for name, rows, _ in readings:
            joint = [({**seen, name: policy.levels[r]}, m * rows[:, r])
                     for seen, m in joint for r in range(rows.shape[1])]
        for seen, m in joint:
            if m.sum() <= 0:
                continue
            b = policy.read(belief, seen)
            key = b.tobytes()
            out[key] = (b, out[key][1] + m) if key in out else (b, m)
        if len(out) > MAX_GROUPS:
            raise _TooMany
    return out
