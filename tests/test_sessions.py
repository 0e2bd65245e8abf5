"""Sessions: the dynamics format, the compiled model, the exact references and learners on them.

The references are checked against independent computations: two-turn cases solved by hand,
a brute-force enumeration of every deterministic policy of a small model, and the myopic
value by direct enumeration of histories.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.sim.model.mdp import (
    NO_FOLLOW_UP,
    NO_RESPONSE,
    QUESTION,
    RELEVANT,
)
from pwdsim.sim.exact.oracle import (
    greedy_value,
    policy_values,
    references,
    session_references,
)
from pwdsim.sim.engine.replicas import run_chunk, run_replica
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.model.session import compile_session, state_index

SESSIONS = ROOT / "users" / "sessions"
MODERATE = (ROOT / "users" / "moderate.yaml").read_text(encoding="utf-8")

#: Dynamics of two levels where rest restores and a follow-up tires, for hand-solved cases.
TWO_LEVELS = """name: two
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.8, irrelevant: 0.1, none: 0.1}
    moderate:  {relevant: 0.6, irrelevant: 0.2, none: 0.2}
    difficult: {relevant: 0.5, irrelevant: 0.2, none: 0.3}
  low:
    easy:      {relevant: 0.3, irrelevant: 0.1, none: 0.6}
    moderate:  {relevant: 0.2, irrelevant: 0.1, none: 0.7}
    difficult: {relevant: 0.1, irrelevant: 0.1, none: 0.8}
dynamics:
  turns: TURNS
  start: {high: 0.6, low: 0.4}
  engagement:
    high:
      no_follow_up: {high: 1}
      relevant:
        easy: {high: 0.9, low: 0.1}
        moderate: {high: 0.8, low: 0.2}
        difficult: {high: 0.5, low: 0.5}
      irrelevant: {high: 0.5, low: 0.5}
      none: {low: 1}
    low:
      no_follow_up: {high: 0.7, low: 0.3}
      relevant: {high: 0.2, low: 0.8}
      irrelevant: {low: 1}
      none: {low: 1}
"""


def two_levels(write, turns: int = 2, settings=None):
    profile = pwdsim.load_profile(write(TWO_LEVELS.replace("TURNS", str(turns)), "two.yaml"))
    return profile, compile_session(profile, settings or pwdsim.Settings())


def history_value(session, act) -> float:
    """A session's expected return under ``act(true state) -> action``, by summing over every
    sequence of (level, outcome) of its turns with its probability: no backward pass."""
    p, r = session.transition[0], session.reward
    total = 0.0

    def walk(s, t, prob, ret):
        nonlocal total
        if t == session.turns:
            total += prob * ret
            return
        a = act(s)
        for s2 in np.flatnonzero(p[s, a] > 0):
            walk(int(s2), t + 1, prob * p[s, a, s2], ret + r[s, a, s2])

    for s0 in np.flatnonzero(session.start > 0):
        walk(int(s0), 0, session.start[s0], 0.0)
    return total


# ---- the format -----------------------------------------------------------------------------


def test_shipped_session_profiles_validate_strictly_and_say_where_their_numbers_come_from(run):
    files = sorted(SESSIONS.glob("*.yaml"))
    assert {p.stem for p in files} >= {"unimpaired-sessions", "mci-sessions", "moderate-sessions",
                                       "severe-sessions", "moderate-declining"}
    for path in files:
        profile = pwdsim.load_profile(path)
        assert profile.dynamics is not None and "illustrative" in profile.dynamics.source
        result = run("validate", path)
        assert result.exit_code == 0, result.stderr
    declining = pwdsim.load_profile(SESSIONS / "moderate-declining.yaml")
    assert declining.dynamics.progression.toward == "severe"


def test_a_profile_without_dynamics_is_the_papers_model(run):
    assert pwdsim.load_profile("moderate").dynamics is None


def _with_dynamics(text: str) -> str:
    return MODERATE + text


GOOD = """dynamics:
  turns: 3
  start: {high: 1}
  engagement:
    high:
      no_follow_up: {high: 1}
      relevant: {high: 1}
      irrelevant: {high: 0.5, medium: 0.5}
      none: {medium: 1}
    medium:
      no_follow_up: {high: 1}
      relevant: {high: 1}
      irrelevant: {high: 0.5, medium: 0.5}
      none: {medium: 1}
    low:
      no_follow_up: {high: 1}
      relevant: {high: 1}
      irrelevant: {high: 0.5, medium: 0.5}
      none: {medium: 1}
"""


@pytest.mark.parametrize("edit, where, fragment", [
    (("turns: 3", "turns: 0"), ":21:10:", "it must be at least 1"),
    (("turns: 3", "turns: 2.5"), ":21:10:", "expected a whole number"),
    (("start: {high: 1}", "start: {high: 0.5, low: 0.4}"), ":22:10:", "sum to 0.9, not 1"),
    (("start: {high: 1}", "start: {high: 1, huge: 0}"), ":22:20:", "unknown key 'huge'"),
    (("none: {medium: 1}", "none: {medium: -1, high: 2}"), ":28:22:", "it must be at least 0"),
    (("      none: {medium: 1}\n", ""), ":24:5:", "missing required key 'none'"),
    (("relevant: {high: 1}", "relevant: {high: 1, easy: {high: 1}}"), ":26:17:", "not both"),
    (("relevant: {high: 1}", "relevant: {easy: {high: 1}, moderate: {high: 1}}"), ":26:17:",
     "add difficult"),
    (("      irrelevant:", "      unknown: {high: 1}\n      irrelevant:"), ":27:7:",
     "unknown key 'unknown'"),
])
def test_every_dynamics_mistake_is_an_error_at_its_line(run, write, edit, where, fragment):
    text = _with_dynamics(GOOD).replace(*edit, 1)
    path = write(text, "bad.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    lines = [line for line in result.stderr.splitlines() if ": error: " in line]
    assert any(line.startswith(f"{path}{where}") and fragment in line for line in lines), lines


def test_a_level_the_dynamics_reach_must_have_responses(run, write):
    text = TWO_LEVELS.replace("TURNS", "2").replace("none: {low: 1}\n    low:",
                                                    "none: {medium: 1}\n    low:")
    path = write(text, "reach.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    assert f"{path}:23:14: error: dynamics.engagement.high.none.medium: leads to medium" in result.stderr


def test_every_level_needs_its_rows_and_rows_need_responses(run, write):
    text = TWO_LEVELS.replace("TURNS", "2")
    low_rows = text.index("    low:\n      no_follow_up")
    missing = write(text[:low_rows], "missing.yaml")
    result = run("validate", missing)
    assert result.exit_code == 1
    assert "dynamics.engagement: missing the rows of the low level" in result.stderr
    extra = write(text.replace("  start: {high: 0.6, low: 0.4}",
                               "  start: {high: 0.6, low: 0.2, medium: 0.2}"), "extra.yaml")
    result = run("validate", extra)
    assert "dynamics.start.medium: a session cannot start at medium engagement" in result.stderr


def test_a_progression_target_must_exist_and_share_the_levels(run, write, tmp_path):
    text = TWO_LEVELS.replace("TURNS", "2") + "  progression:\n    toward: TARGET\n    sessions: 5\n"
    result = run("validate", write(text.replace("TARGET", "nosuch"), "a.yaml"))
    assert result.exit_code == 1 and "is not usable" in result.stderr
    result = run("validate", write(text.replace("TARGET", "severe"), "b.yaml"))
    assert result.exit_code == 0, result.stderr  # severe has both of its levels
    high_only = MODERATE[:MODERATE.index("  medium:")].replace("name: moderate", "name: high-only")
    (tmp_path / "high-only.yaml").write_text(high_only.replace("cognition: moderate",
                                                               "cognition: severe"))
    result = run("validate", write(text.replace("TARGET", "high-only.yaml"), "c.yaml"))
    assert result.exit_code == 1 and "'high-only' lacks the low engagement level" in result.stderr
    (tmp_path / "higher.yaml").write_text(MODERATE.replace("cognition: moderate", "cognition: mci")
                                          .replace("name: moderate", "name: higher"))
    result = run("validate", write(text.replace("TARGET", "higher.yaml"), "d.yaml"))
    assert result.exit_code == 0
    assert "warning: dynamics.progression.toward" in result.stderr and "improvement" in result.stderr


# ---- the compiled model ---------------------------------------------------------------------


def test_the_session_model_is_a_distribution_per_row_and_matches_the_profile(write):
    profile, session = two_levels(write)
    p = session.transition[0]
    assert np.allclose(p.sum(axis=2), 1.0, atol=1e-12)
    a = session.actions.index((0.7, "moderate"))
    high = state_index(0, QUESTION)
    # From high, [0.7, M]: relevant with 0.7 * 0.6, then high 0.8 / low 0.2.
    assert p[high, a, state_index(0, RELEVANT)] == pytest.approx(0.7 * 0.6 * 0.8)
    assert p[high, a, state_index(1, RELEVANT)] == pytest.approx(0.7 * 0.6 * 0.2)
    assert p[high, a, state_index(0, NO_FOLLOW_UP)] == pytest.approx(0.3)
    assert p[high, a, state_index(1, NO_RESPONSE)] == pytest.approx(0.7 * 0.2)
    # The last outcome does not change the future: every row of a level is the same.
    for e in range(2):
        rows = p[e * 5:(e + 1) * 5]
        assert (rows == rows[0]).all()
    assert session.start[state_index(0, QUESTION)] == 0.6
    assert session.start[state_index(1, QUESTION)] == 0.4
    # The state whose greedy action is reported: the most likely start, and of two equally
    # likely ones the more engaged (the first).
    assert session.model.start_state == state_index(0, QUESTION)
    even = pwdsim.load_profile(write(TWO_LEVELS.replace("TURNS", "2").replace(
        "start: {high: 0.6, low: 0.4}", "start: {high: 0.5, low: 0.5}"), "even.yaml"))
    assert compile_session(even, pwdsim.Settings()).model.start_state == state_index(0, QUESTION)


# ---- exact references -----------------------------------------------------------------------


def _one_step_reward(profile, level, action, settings):
    rate, difficulty = action
    value = settings.difficulty_values[difficulty]
    relevant, irrelevant, none = profile.level(level).rates(difficulty).triple()
    return rate * (relevant * value + irrelevant * 0.5 - none * 0.2 * value)


def test_one_turn_oracle_is_the_one_step_optimum_at_each_level(write):
    profile, session = two_levels(write, turns=1)
    refs = references(session)
    settings = pwdsim.Settings()
    expected = 0.0
    for e, level in enumerate(("high", "low")):
        rewards = [_one_step_reward(profile, level, a, settings) for a in session.actions]
        assert refs.oracle_level_values[0, e] == pytest.approx(max(rewards), abs=1e-12)
        assert refs.oracle_policy[0, e] == int(np.argmax(rewards))
        expected += session.start[state_index(e, QUESTION)] * max(rewards)
    assert refs.oracle_value == pytest.approx(expected, abs=1e-12)
    assert refs.myopic_value == pytest.approx(expected, abs=1e-12)


def test_two_turn_oracle_by_hand(write):
    """V_1(e) is the one-step optimum at e; V_0(e) = max_a [r(e, a) + sum_e' P(e' | e, a) V_1(e')]
    with P from the responses and the dynamics rows, computed here without the compiled arrays."""
    profile, session = two_levels(write, turns=2)
    settings = pwdsim.Settings()
    refs = references(session)
    levels = ("high", "low")
    dyn = profile.dynamics.engagement
    v1 = {lvl: max(_one_step_reward(profile, lvl, a, settings) for a in session.actions)
          for lvl in levels}
    for e, lvl in enumerate(levels):
        values = []
        for rate, difficulty in session.actions:
            rr, ir, nr = profile.level(lvl).rates(difficulty).triple()
            rows = getattr(dyn, lvl)
            future = 0.0
            for p, row in ((1 - rate, rows.no_follow_up), (rate * rr, rows.relevant),
                           (rate * ir, rows.irrelevant), (rate * nr, rows.none)):
                dist = row.after(difficulty).vector(levels)
                future += p * sum(q * v1[l2] for q, l2 in zip(dist, levels))
            values.append(_one_step_reward(profile, lvl, (rate, difficulty), settings) + future)
        assert refs.oracle_level_values[0, e] == pytest.approx(max(values), abs=1e-12)
        assert refs.oracle_policy[0, e] == int(np.argmax(values))


def test_the_oracle_beats_every_deterministic_policy_by_enumeration(write):
    """On three turns and two levels (with four actions), every policy of (turn, level) is
    evaluated exactly; the best of them is the oracle's value, and the oracle's own policy
    reaches it."""
    settings = pwdsim.Settings(rates=(0.1, 1.0), difficulties=("easy", "difficult"))
    profile, session = two_levels(write, turns=3, settings=settings)
    refs = references(session)
    n_a, n_s = session.n_actions, session.n_states
    best = -math.inf
    for choice in itertools.product(range(n_a), repeat=3 * 2):
        table = np.array(choice).reshape(3, 2)
        policy = np.repeat(table, 5, axis=1)  # the same action whatever the last outcome
        value = session.start @ policy_values(session.transition[0], session.reward, 3,
                                              session.gamma, policy)[0]
        best = max(best, value)
    assert best == pytest.approx(refs.oracle_value, abs=1e-12)
    oracle = np.repeat(refs.oracle_policy, 5, axis=1)
    assert (session.start @ policy_values(session.transition[0], session.reward, 3,
                                          session.gamma, oracle)[0]
            == pytest.approx(refs.oracle_value, abs=1e-12))
    assert n_s == 10


def test_the_myopic_value_by_enumerating_histories(write):
    """The myopic robot's value, by summing over every sequence of (level, outcome) of three
    turns with its probability: independent of the backward pass."""
    settings = pwdsim.Settings()
    profile, session = two_levels(write, turns=3, settings=settings)
    refs = references(session)
    total = history_value(session, lambda s: int(refs.myopic_policy[s // 5]))
    assert refs.myopic_value == pytest.approx(total, abs=1e-12)
    levels = ("high", "low")
    for e, lvl in enumerate(levels):
        rewards = [_one_step_reward(profile, lvl, a, settings) for a in session.actions]
        assert refs.myopic_policy[e] == int(np.argmax(rewards))


def test_the_shipped_moderate_session_profile_makes_a_low_rate_right():
    """The case docs/sessions.md tells: the one-step policy loses to a plan that rests
    (asks at rate 0.1) at low engagement."""
    profile = pwdsim.load_profile("moderate-sessions")
    session, refs = session_references(profile, pwdsim.Settings())
    low = session.levels.index("low")
    assert session.actions[refs.oracle_policy[0, low]] == (0.1, "easy")
    assert session.actions[refs.myopic_policy[low]][0] == 1.0
    assert refs.oracle_value > refs.myopic_value + 2
    assert refs.myopic_value > refs.constant_values.max()


def test_progression_mixes_the_tables_and_each_session_has_its_oracle():
    profile = pwdsim.load_profile("moderate-declining")
    session, refs = session_references(profile, pwdsim.Settings())
    n = profile.dynamics.progression.sessions
    assert session.n_sessions == n + 1
    severe_session, severe_refs = session_references(
        pwdsim.load_profile("moderate-sessions").model_copy(update={
            "responses": pwdsim.load_profile("severe").responses}), pwdsim.Settings())
    assert np.allclose(session.transition[-1], severe_session.transition[0], atol=1e-15)
    assert refs.session_oracle_values[-1] == pytest.approx(severe_refs.oracle_value, abs=1e-12)
    assert refs.session_oracle_values[0] == pytest.approx(refs.oracle_value)
    mid = n // 2
    assert np.allclose(session.transition[mid],
                       0.5 * session.transition[0] + 0.5 * session.transition[-1], atol=1e-12)


# ---- learners on sessions -------------------------------------------------------------------


def test_one_step_profiles_train_as_before_bit_for_bit():
    """The generalised kernel (observations, sessions, time-indexed gaps) gives the one-step
    model's numbers unchanged: equal to the values recorded before sessions existed."""
    result = pwdsim.train(pwdsim.load_profile("moderate"),
                          pwdsim.Settings(seeds=3, epochs=4, episodes_per_epoch=20), "high")
    level = result.levels[0]
    assert level.curves["average_return"].mean.tolist() == RECORDED_RETURN
    assert level.final_action.tolist() == RECORDED_ACTIONS
    assert level.curves["choice_regret"].mean.tolist() == RECORDED_CHOICE_REGRET


#: ``pwdsim.train(moderate, Settings(seeds=3, epochs=4, episodes_per_epoch=20), "high")`` before
#: the kernel learned sessions (commit c25cfa0).
RECORDED_RETURN = [0.7183333333333334, 0.8099999999999999, 0.7849999999999998, 0.965]
RECORDED_ACTIONS = [3, 9, 11]
RECORDED_CHOICE_REGRET = [0.6595399999999999, 0.6057366666666665, 0.6107066666666666,
                          0.6022149999999998]


def test_session_training_is_prefix_stable_and_regret_is_the_oracles():
    profile = pwdsim.load_profile("moderate-sessions")
    settings = pwdsim.Settings(seeds=4, epochs=3, episodes_per_epoch=10)
    session, refs = session_references(profile, settings)
    job = make_job(session, settings)
    whole = run_chunk(job, 0, 4)
    part = run_chunk(job, 2, 4)
    for m in whole.curves:
        assert (whole.curves[m][2:] == part.curves[m]).all()
    result = pwdsim.train(profile, settings)
    assert result.levels[0].engagement == "session"
    assert result.levels[0].solution.best_return == pytest.approx(refs.oracle_value)
    regret = result.levels[0].curves["regret"].mean
    returns = result.levels[0].curves["average_return"].mean
    assert np.allclose(regret, refs.oracle_value - returns)


def test_the_choice_regret_is_unbiased_for_the_oracle_gap():
    """E[sum_t gap(s_t, a_t)] = V*(start) - E[return]: for a fixed (random) policy, the mean of
    the kernel's choice regret over many sessions is within a 5-sigma band of the exact
    difference."""
    profile = pwdsim.load_profile("moderate-sessions")
    settings = pwdsim.Settings(agent="random", seeds=1, epochs=1, episodes_per_epoch=20_000)
    session, refs = session_references(profile, settings)
    run = run_replica(make_job(session, settings), replica_generator(0, 0))
    uniform = np.full((session.turns, session.n_states, session.n_actions), 1 / session.n_actions)
    # The random learner's exact value: average the action values of a uniform policy.
    v = np.zeros(session.n_states)
    er = (session.transition[0] * session.reward).sum(axis=2)
    for t in range(session.turns - 1, -1, -1):
        v = (uniform[t] * (er + session.transition[0] @ v)).sum(axis=1)
    exact = refs.oracle_value - session.start @ v
    sd_bound = 40.0  # a session's regret is at most 20 turns x 2 per turn of gap
    assert abs(run.curves["choice_regret"][0] - exact) < 5 * sd_bound / math.sqrt(20_000)
    assert abs(run.curves["average_return"][0] - session.start @ v) < 5 * sd_bound / math.sqrt(20_000)


def test_a_learner_that_sees_engagement_approaches_the_oracle():
    """Q-learning told the turn and the level is, for once, learning an MDP (60 observations x
    12 actions, 20 steps deep), so its greedy policy's exact value climbs toward the oracle's.
    Measured (a constant-step, epsilon-greedy learner has no exact limit to derive): after 300
    epochs the greedy value is above the myopic robot's and 85% of the oracle's (docs/sessions.md
    has the curve). The derived part is the next test's."""
    profile = pwdsim.load_profile("moderate-sessions")
    settings = pwdsim.Settings(agent="q-learning", observe="engagement", epochs=300,
                               alpha=0.05, epsilon=0.3, seeds=1)
    session, refs = session_references(profile, settings, "engagement")
    values = [greedy_value(session, run_replica(make_job(session, settings),
                                                replica_generator(0, k)).q) for k in range(2)]
    assert np.mean(values) > refs.myopic_value
    assert np.mean(values) > 0.85 * refs.oracle_value


@pytest.mark.parametrize("alpha", [0.1, 0.02])
def test_the_off_policy_learner_seeing_engagement_converges_to_the_oracle_q(alpha):
    """Derived: at a session's last turn the target of the random learner's update (uniform
    behaviour, the Q-learning step, nothing to bootstrap) is the reward alone, drawn afresh at
    each visit of (level, a), so Q is an exponentially weighted mean of i.i.d. rewards: after n
    visits its mean is (1 - (1 - alpha)^n) Q* and its variance alpha / (2 - alpha) (1 - (1 -
    alpha)^(2n)) Var(r). The expected visits follow exactly from the uniform policy's state
    distribution; every entry visited at least 10 / alpha times in expectation must lie within
    5 sd of Q* (Bonferroni over the 36 entries: a false alarm below 2e-5)."""
    profile = pwdsim.load_profile("moderate-sessions")
    settings = pwdsim.Settings(agent="random", observe="engagement", epochs=200, alpha=alpha,
                               seeds=1)
    session, refs = session_references(profile, settings, "engagement")
    q = run_replica(make_job(session, settings), replica_generator(0, 3)).q
    learned = q.reshape(session.turns, len(session.levels), -1)[-1]  # (levels, A)
    p, r = session.transition[0], session.reward
    mean_r = (p * r).sum(axis=2)
    var_r = (p * r**2).sum(axis=2) - mean_r**2  # (S, A)
    d = session.start.copy()
    for _ in range(session.turns - 1):
        d = d @ p.mean(axis=1)
    first = [state_index(k, 0) for k in range(len(session.levels))]  # the reward ignores the
    star, var = mean_r[first], var_r[first]                          # last outcome
    assert np.allclose(star, refs.oracle_q[-1][first])
    visits = settings.epochs * settings.episodes_per_epoch / session.n_actions * np.array(
        [d[[state_index(k, o) for o in range(5)]].sum() for k in range(len(session.levels))])
    n = visits[:, None] * np.ones_like(star)
    mean = (1 - (1 - alpha) ** n) * star
    sd = np.sqrt(alpha / (2 - alpha) * (1 - (1 - alpha) ** (2 * n)) * var)
    checked = n >= 10 / alpha
    assert checked.sum() >= 24  # the rarely reached low level may be left out
    assert np.all(np.abs(learned - mean)[checked] <= 5 * sd[checked] + 1e-12), (
        np.abs(learned - mean) / np.maximum(sd, 1e-12))


def test_model_based_learners_are_refused_on_sessions_with_the_reason():
    profile = pwdsim.load_profile("moderate-sessions")
    for agent in ("thompson", "thompson-structured", "thompson-ordered"):
        with pytest.raises(pwdsim.SettingsError, match="session"):
            pwdsim.train(profile, pwdsim.Settings(agent=agent, seeds=1, epochs=1))


# ---- commands -------------------------------------------------------------------------------


def test_solve_json_adds_the_session_references(run):
    result = run("solve", "moderate-sessions", "--json")
    assert result.exit_code == 0, result.stderr
    session = json.loads(result.stdout)["session"]
    assert session["turns"] == 20
    assert session["oracle"]["value"] > session["myopic"]["value"] > session["constant"]["value"]
    first = [row for row in session["oracle"]["policy"] if row["turn"] == 1]
    assert {row["engagement"] for row in first} == {"high", "medium", "low"}
    assert {"rate", "difficulty", "value"} <= set(first[0])
    assert len(session["oracle"]["policy"]) == 20 * 3


def test_session_command_is_reproducible_and_refuses_a_one_step_profile(run):
    a = run("session", "moderate-sessions", "--policy", "oracle", "--seed", "5", "--json")
    b = run("session", "moderate-sessions", "--policy", "oracle", "--seed", "5", "--json")
    assert a.exit_code == 0, a.stderr
    assert a.stdout == b.stdout
    doc = json.loads(a.stdout)
    assert len(doc["turns"]) == 20
    assert doc["return"] == pytest.approx(sum(t["reward"] for t in doc["turns"]))
    assert all((t["response"] is None) == (not t["followed_up"]) for t in doc["turns"])
    c = run("session", "moderate-sessions", "--policy", "oracle", "--seed", "6", "--json")
    assert c.stdout != a.stdout
    bad = run("session", "moderate", "--policy", "oracle")
    assert bad.exit_code == 1 and "no dynamics" in bad.stderr
    bad = run("session", "moderate-sessions", "--policy", "[2.0, M]")
    assert bad.exit_code == 1 and "is not oracle, myopic, belief or an action" in bad.stderr


def test_train_and_rerun_a_session_profile(run, tmp_path):
    out = tmp_path / "run"
    result = run("train", "moderate-sessions", "--seeds", "2", "--epochs", "2",
                 "--episodes-per-epoch", "5", "--quiet", "--out", out)
    assert result.exit_code == 0, result.stderr
    again = run("rerun", out, "--quiet")
    assert again.exit_code == 0, again.stderr + again.stdout
    bad = run("train", "moderate-sessions", "--engagement", "high", "--seeds", "1", "--quiet")
    assert bad.exit_code == 1 and "without --engagement" in bad.stderr


def test_a_declining_profile_reruns_from_its_record_alone(run, tmp_path, monkeypatch):
    """The target a profile declines toward is found beside the profile (not in the working
    folder), recorded with it, and replayed from the record: editing or deleting its file
    afterwards changes nothing; a version-2 record (no target) reads the file again."""
    folder = tmp_path / "people"
    folder.mkdir()
    text = (ROOT / "users" / "sessions" / "moderate-declining.yaml").read_text(encoding="utf-8")
    (folder / "declining.yaml").write_text(text.replace("toward: severe ", "toward: later.yaml"),
                                           encoding="utf-8")
    (folder / "later.yaml").write_text((ROOT / "users" / "severe.yaml").read_text(encoding="utf-8"),
                                       encoding="utf-8")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    out = tmp_path / "run"
    result = run("train", folder / "declining.yaml", "--seeds", "2", "--epochs", "3",
                 "--episodes-per-epoch", "40", "--quiet", "--out", out)
    assert result.exit_code == 0, result.stderr
    record = json.loads((out / "run.json").read_text())
    target = record["profiles"][0]["target"]
    assert target["spec"] == "later.yaml" and target["name"] == "severe"
    assert target["path"] == str((folder / "later.yaml").resolve())
    later = folder / "later.yaml"
    edited = later.read_text().replace("relevant: 0.04, irrelevant: 0.08, none: 0.88",
                                       "relevant: 0.4, irrelevant: 0.08, none: 0.52")
    assert edited != later.read_text()
    later.write_text(edited)
    assert run("rerun", out, "--quiet").exit_code == 0
    version_3 = (out / "run.json").read_text()
    del record["profiles"][0]["target"]
    record["format_version"] = 2
    (out / "run.json").write_text(json.dumps(record, indent=2))
    changed = run("rerun", out, "--quiet")  # version 2 reads the edited file: other numbers
    assert changed.exit_code == 1 and "identical: all" not in changed.stdout
    later.unlink()
    gone = run("rerun", out, "--quiet")
    assert gone.exit_code == 1 and "later.yaml" in gone.stderr
    (out / "run.json").write_text(version_3)
    again = run("rerun", out, "--quiet")
    assert again.exit_code == 0 and "identical: all" in again.stdout, again.stderr + again.stdout


def test_new_from_a_session_profile_keeps_its_sessions(run, tmp_path):
    out = tmp_path / "someone.yaml"
    assert run("new", "someone", "--from", "mci-sessions", "--out", out).exit_code == 0
    made, base = pwdsim.load_profile(out).dynamics, pwdsim.load_profile("mci-sessions").dynamics
    assert made.model_copy(update={"source": base.source}) == base  # the source asks for one
    plain = tmp_path / "plain.yaml"
    assert run("new", "plain", "--from", "mci", "--out", plain).exit_code == 0
    assert pwdsim.load_profile(plain).dynamics is None


def test_new_with_dynamics_writes_a_commented_section_that_validates(run, tmp_path):
    for base in ("moderate", "moderate-sessions", "unimpaired"):
        out = tmp_path / f"{base}-new.yaml"
        result = run("new", "someone", "--from", base, "--dynamics", "--out", out)
        assert result.exit_code == 0, result.stderr
        text = out.read_text(encoding="utf-8")
        assert "dynamics:" in text and "# After each turn" in text
        checked = run("validate", out)
        assert checked.exit_code == 0, checked.stderr
        profile = pwdsim.load_profile(out)
        assert profile.dynamics.turns == 20
    copied = pwdsim.load_profile(tmp_path / "moderate-sessions-new.yaml")
    assert copied.dynamics.engagement == pwdsim.load_profile("moderate-sessions").dynamics.engagement


def test_show_prints_the_dynamics_as_tables_and_json(run):
    result = run("show", "moderate-sessions")
    assert result.exit_code == 0
    assert "after a turn at high: next engagement" in result.stdout
    assert "relevant, difficult" in result.stdout
    doc = json.loads(run("show", "moderate-declining", "--json").stdout)
    assert doc["dynamics"]["turns"] == 20
    assert doc["dynamics"]["progression"] == {"toward": "severe", "sessions": 200}


def test_a_declining_person_is_measured_against_each_sessions_oracle():
    """The regret curve compares each epoch's return with the mean oracle value of that
    epoch's sessions; the recommended first question is judged against the person as they are
    at the end (the severe user, who is best left mostly alone)."""
    from pwdsim.sim.experiment import session_model

    profile = pwdsim.load_profile("moderate-declining")
    settings = pwdsim.Settings(seeds=2, epochs=30, episodes_per_epoch=10)
    session, solution = session_model(profile, settings)
    _, refs = session_references(profile, settings)
    assert solution.epoch_values.shape == (30,)
    assert solution.epoch_values[0] == pytest.approx(refs.session_oracle_values[:10].mean())
    assert solution.epoch_values[-1] == pytest.approx(refs.session_oracle_values[-1])
    assert solution.best_return == pytest.approx(refs.session_oracle_values[-1])
    assert [session.actions[a] for a in solution.optimal] == [(0.1, "easy")]
    result = pwdsim.train(profile, settings)
    level = result.levels[0]
    assert np.allclose(level.curves["regret"].mean,
                       solution.epoch_values - level.curves["average_return"].mean)


def test_plot_and_table_run_a_session_profile(run, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig.png"
    result = run("plot", "moderate-sessions", "--seeds", "2", "--epochs", "2",
                 "--episodes-per-epoch", "5", "--quiet", "--out", out)
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = run("table", "moderate-sessions", "moderate", "--seeds", "2", "--quiet", "--json")
    assert table.exit_code == 0, table.stderr
    rows = json.loads(table.stdout)["rows"]
    assert {(r["profile"], r["engagement"]) for r in rows} >= {("moderate-sessions", "session"),
                                                              ("moderate", "high")}


def test_ties_go_to_the_lowest_action_index():
    """The myopic robot and the oracle take the lowest action index among exact ties (within
    the solver's tolerance), as the paper's one-step solve does."""
    from pwdsim.sim.exact.oracle import TIE_TOLERANCE, first_best

    assert first_best(np.array([1.0, 3.0, 3.0, 2.0])) == 1
    assert first_best(np.array([3.0 - TIE_TOLERANCE / 2, 3.0])) == 0
    assert first_best(np.array([3.0 - 10 * TIE_TOLERANCE, 3.0])) == 1
    assert first_best(np.array([[0.0, 5.0, 5.0], [2.0, 2.0, 1.0]])).tolist() == [1, 0]
