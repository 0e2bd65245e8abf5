"""A policy file's exact value (pwdsim.policy.exact) against independent computations: the
references ``pwdsim solve`` computes by its own code, a brute-force sum over every history of
a short session, and, for the certified interval of a long belief policy, simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.policy.exact import exact_value
from pwdsim.policy.export import export_policy
from pwdsim.policy.format import TURN_OUTCOMES, parse_policy, policy_text
from pwdsim.sim.exact.oracle import hidden_references, session_references
from pwdsim.sim.model.session import compile_session


def loaded(profile, kind, **kw):
    return parse_policy(policy_text(export_policy(profile, pwdsim.Settings(), kind, **kw)).encode())


def short(name: str, turns: int):
    profile = pwdsim.load_profile(name)
    return profile.model_copy(update={"dynamics": profile.dynamics.model_copy(
        update={"turns": turns})})


@pytest.mark.parametrize("name", ["moderate-sessions", "mci-sessions"])
def test_the_references_values_are_solves(name):
    settings = pwdsim.Settings()
    profile = pwdsim.load_profile(name)
    session, refs = session_references(profile, settings)
    assert exact_value(loaded(name, "oracle"), profile).value == pytest.approx(
        refs.oracle_value, abs=1e-9)
    assert exact_value(loaded(name, "myopic"), profile).value == pytest.approx(
        refs.myopic_value, abs=1e-9)
    assert exact_value(loaded(name, "last-outcome"), profile).value == pytest.approx(
        hidden_references(session).memoryless.value, abs=1e-9)
    for label, a in (("[0.1, E]", 0), ("[0.7, M]", 7), ("[1.0, D]", 11)):
        assert exact_value(loaded(name, label), profile).value == pytest.approx(
            refs.constant_values[a], abs=1e-9)


def brute_force(policy, profile) -> float:
    """Every history of a session, each branch's probability and reward multiplied out: the
    true state (level, last outcome) moves by the compiled session model's transition; the
    robot is a fresh tracker replaying the history each time."""
    session = compile_session(profile, pwdsim.Settings())
    p, r = session.transition[0].tolist(), session.reward.tolist()
    after = [[[s2 for s2, x in enumerate(row) if x > 0] for row in rows] for rows in p]

    def tracker_after(history):
        t = policy.tracker()
        for s_level, a, o in history:
            t.see({"engagement": session.levels[s_level]})
            t.advance(a, o)
        return t

    seen: dict = {}

    def probabilities(history: tuple, level: int):
        """The robot's probabilities after ``history`` at ``level`` (each history replayed
        once: the same replay a robot would make)."""
        key = (history, level)
        if key not in seen:
            tracker = tracker_after(history)
            tracker.see({"engagement": session.levels[level]})
            seen[key] = tracker.probabilities()
        return seen[key]

    def value(s: int, history: tuple, turn: int) -> float:
        if turn == session.turns:
            return 0.0
        total = 0.0
        for a, pa in enumerate(probabilities(history, s // 5)):
            if pa == 0:
                continue
            for s2 in after[s][a]:
                outcome = TURN_OUTCOMES[s2 % 5 - 1]
                total += pa * p[s][a][s2] * (r[s][a][s2] + value(
                    s2, (*history, (s // 5, a, outcome)), turn + 1))
        return total

    return sum(session.start[s] * value(s, (), 0) for s in np.flatnonzero(session.start))


@pytest.mark.parametrize("kind", ["oracle", "myopic", "belief", "last-outcome", "[0.4, M]"])
def test_every_kind_with_exploration_is_the_sum_over_every_history(kind):
    profile = short("moderate-sessions", 3)
    policy = loaded(profile, kind, explore=0.1)
    value = exact_value(policy, profile)
    assert value.exact
    assert value.value == pytest.approx(brute_force(policy, profile), abs=1e-10)


def test_a_stochastic_rule_is_valued_exactly():
    profile = short("severe-sessions", 2)
    doc = export_policy(profile, pwdsim.Settings(), "last-outcome")
    doc["rule"]["Q"] = [0.25] + [0.0] * 10 + [0.75]
    policy = parse_policy(policy_text(doc).encode())
    assert exact_value(policy, profile).value == pytest.approx(brute_force(policy, profile),
                                                               abs=1e-12)


def test_a_long_belief_policy_is_certified_and_simulation_agrees():
    """The interval [alpha-vectors' value, the optimum's upper bound] holds the policy's true
    value, so the mean of n simulated sessions is within z standard errors of it but for a
    probability 2 (1 - Phi(z)): z = 4 leaves 6e-5."""
    from pwdsim.data.simulate import simulate_policy

    profile = pwdsim.load_profile("moderate-sessions")
    policy = loaded("moderate-sessions", "belief")
    value = exact_value(policy, profile)
    assert not value.exact and value.upper - value.lower < 1e-3
    settings = pwdsim.Settings(seed=2)
    rewards = {("RR", "easy"): 1, ("RR", "moderate"): 2, ("RR", "difficult"): 3}
    returns: dict[str, float] = {}
    for row in simulate_policy(policy, profile, settings, 1500):
        if not row.followed_up:
            reward = 0.0
        elif row.response == "relevant":
            reward = rewards[("RR", row.difficulty)]
        elif row.response == "irrelevant":
            reward = 0.5
        else:
            reward = -0.2 * {"easy": 1, "moderate": 2, "difficult": 3}[row.difficulty]
        returns[row.session] = returns.get(row.session, 0.0) + reward
    x = np.array(list(returns.values()))
    se = x.std(ddof=1) / math.sqrt(len(x))
    assert value.lower - 4 * se <= x.mean() <= value.upper + 4 * se


def test_a_belief_policy_on_another_person_over_long_sessions_is_refused():
    policy = loaded("mci-sessions", "belief")
    with pytest.raises(SettingsError, match="simulate it|estimate it by simulation"):
        exact_value(policy, "moderate-sessions")
    short_policy = loaded(short("mci-sessions", 4), "belief")
    assert exact_value(short_policy, short("moderate-sessions", 4)).exact


@pytest.mark.parametrize("agent", ["q-learning", "sarsa"])
def test_train_reports_each_replicas_greedy_policys_exact_value(agent):
    """Each replica's ``greedy_value`` is the exact value of the greedy policy of its own final
    ``q`` (replayed alone with ``run_replica``), and replica 0's is the exported learner's."""
    from pwdsim.sim.engine.replicas import run_replica
    from pwdsim.sim.engine.seeding import replica_generator
    from pwdsim.sim.exact.oracle import greedy_value
    from pwdsim.sim.experiment import train
    from pwdsim.sim.jobs import make_job

    settings = pwdsim.Settings(agent=agent, seeds=3, epochs=4, seed=9)
    profile = pwdsim.load_profile("moderate-sessions")
    level = train(profile, settings, workers=1).levels[0]
    session, _ = session_references(profile, settings)
    job = make_job(session, settings)
    for k in range(3):
        q = run_replica(job, replica_generator(9, k)).q
        assert level.greedy_values[k] == greedy_value(session, q)
    exported = loaded_agent(settings, agent)
    assert exact_value(exported, profile).value == pytest.approx(level.greedy_values[0],
                                                                 abs=1e-9)


def loaded_agent(settings, agent):
    return parse_policy(policy_text(export_policy("moderate-sessions", settings,
                                                  agent=agent)).encode())


def test_compare_json_carries_the_greedy_values(run):
    import json

    result = run("compare", "moderate-sessions", "--agent", "q-learning", "--agent", "belief",
                 "--seeds", "2", "--epochs", "2", "--quiet", "--json")
    assert result.exit_code == 0, result.stderr
    learners = json.loads(result.stdout)["rows"][0]["learners"]
    q, belief = learners
    assert len(q["greedy_value"]["per_replica"]) == 2
    assert q["greedy_value"]["min"] <= q["greedy_value"]["mean"] <= q["greedy_value"]["max"]
    assert "greedy_value" not in belief  # it acts on its belief, not on a q
