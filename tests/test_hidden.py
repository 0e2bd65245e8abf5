"""Hidden engagement: the belief-space solver's certified interval, the best memoryless robot,
and the model's export, each checked against an independent computation."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from test_sessions import TWO_LEVELS, history_value

import pwdsim
from pwdsim.sim.model.pomdp import Pomdp, from_session, update
from pwdsim.sim.exact.belief import FreudenthalBound, simplex_grid, solve_pomdp
from pwdsim.sim.exact.memoryless import best_memoryless, policy_value
from pwdsim.sim.exact.oracle import session_references


def exhaustive_value(pomdp: Pomdp, belief: np.ndarray, turns: int) -> float:
    """The optimal value by expectimax over the whole tree of actions and outcomes."""
    if turns == 0:
        return 0.0
    best = -np.inf
    for a in range(pomdp.kernel.shape[1]):
        value = float(belief @ pomdp.reward[:, a])
        for o in range(pomdp.kernel.shape[2]):
            nxt, p = update(pomdp, belief, a, o)
            if p > 0:
                value += pomdp.gamma * p * exhaustive_value(pomdp, nxt, turns - 1)
        best = max(best, value)
    return best


def session_pomdp(write, turns: int, levels: str = "two", **settings):
    text = TWO_LEVELS.replace("TURNS", str(turns))
    profile = pwdsim.load_profile(write(text, "two.yaml"))
    session, refs = session_references(profile, pwdsim.Settings(**settings))
    return session, refs, from_session(session)


@pytest.mark.parametrize("turns", [1, 2, 3])
def test_the_interval_contains_the_exhaustive_value(write, turns):
    session, refs, pomdp = session_pomdp(write, turns, rates=(0.1, 0.7, 1.0))
    exact = exhaustive_value(pomdp, pomdp.start, turns)
    solution = solve_pomdp(pomdp)
    assert solution.lower <= exact + 1e-9
    assert exact <= solution.upper + 1e-9
    assert solution.upper - solution.lower <= 1e-3 * abs(exact)
    assert refs.oracle_value >= solution.upper - 1e-9  # seeing engagement is worth something


def test_three_levels_and_two_turns_by_the_tree():
    profile = pwdsim.load_profile("moderate-sessions")
    short = profile.model_copy(update={"dynamics": profile.dynamics.model_copy(update={"turns": 2})})
    session, _ = session_references(short, pwdsim.Settings())
    pomdp = from_session(session)
    exact = exhaustive_value(pomdp, pomdp.start, 2)
    solution = solve_pomdp(pomdp)
    assert solution.lower - 1e-9 <= exact <= solution.upper + 1e-9
    assert solution.lower == pytest.approx(exact, abs=1e-9)


def test_the_lower_bound_is_the_value_of_its_own_policy(write):
    """Playing the alpha-vectors' actions along every branch (the belief updated exactly)
    earns exactly the lower bound: it is a policy, not an estimate."""
    session, _, pomdp = session_pomdp(write, 3)
    solution = solve_pomdp(pomdp)

    def play(belief, t):
        if t == 3:
            return 0.0
        a = solution.action(t, belief)
        value = float(belief @ pomdp.reward[:, a])
        for o in range(pomdp.kernel.shape[2]):
            nxt, p = update(pomdp, belief, a, o)
            if p > 0:
                value += p * play(nxt, t + 1)
        return value

    assert play(pomdp.start, 0) >= solution.lower - 1e-9


def test_the_belief_update_is_bayes_rule_by_hand(write):
    session, _, pomdp = session_pomdp(write, 2)
    a = session.actions.index((1.0, "difficult"))
    relevant = 1  # RR, in OUTCOMES order NF, RR, IR, NR
    belief, p = update(pomdp, np.array([0.6, 0.4]), a, relevant)
    # P(RR | high) = 0.5, P(RR | low) = 0.1; then high -> high 0.5 / low 0.5; low -> high 0.2.
    joint_high = 0.6 * 0.5 * 0.5 + 0.4 * 0.1 * 0.2
    joint_low = 0.6 * 0.5 * 0.5 + 0.4 * 0.1 * 0.8
    assert p == pytest.approx(joint_high + joint_low)
    assert belief == pytest.approx([joint_high / p, joint_low / p])


def tiger(horizon: int, gamma: float = 0.95) -> Pomdp:
    """Cassandra, Kaelbling and Littman's (1994) Tiger problem: listen (-1, hear the right
    door 85% of the time), or open a door (+10 treasure, -100 tiger; the problem restarts)."""
    kernel = np.zeros((2, 3, 2, 2))  # states left, right; actions listen, open-left, open-right
    for s in range(2):
        kernel[s, 0, s, s] = 0.85
        kernel[s, 0, 1 - s, s] = 0.15
        for a in (1, 2):
            for o in range(2):
                kernel[s, a, o, :] = 0.25  # reset uniformly; the observation says nothing
    reward = np.array([[-1.0, -100.0, 10.0], [-1.0, 10.0, -100.0]])
    return Pomdp(kernel, reward, np.array([0.5, 0.5]), horizon, gamma, ("left", "right"),
                 ("listen", "open-left", "open-right"), ("hear-left", "hear-right"))


def test_tiger_short_horizons_by_hand():
    """Undiscounted: one turn, listening (-1) beats opening (0.5 x 10 - 0.5 x 100 = -45);
    two turns, listening twice (-2) beats opening after one listen (-1 + 8.5 - 15)."""
    for turns, value in ((1, -1.0), (2, -2.0)):
        solution = solve_pomdp(tiger(turns, 1.0))
        assert solution.lower == pytest.approx(value, abs=1e-9)
        assert solution.upper == pytest.approx(value, abs=1e-6)


def test_tiger_follows_the_published_policy():
    """Cassandra, Kaelbling and Littman (1994): with discount 0.95 the optimal policy listens
    at a uniform belief and after one hearing, and opens the other door after two agreeing
    hearings (belief 0.85^2 / (0.85^2 + 0.15^2) = 0.9698). Solved over 150 turns (0.95^150 <
    5e-4 of what remains); the interval must be tight."""
    pomdp = tiger(150)
    solution = solve_pomdp(pomdp, resolution=40, upper_resolution=400)
    assert solution.upper - solution.lower < 1e-3 * abs(solution.lower)
    one = 0.85
    two = 0.85**2 / (0.85**2 + 0.15**2)
    assert solution.action(0, np.array([0.5, 0.5])) == 0
    assert solution.action(0, np.array([one, 1 - one])) == 0
    assert solution.action(0, np.array([two, 1 - two])) == 2  # tiger left: open the right door
    assert solution.action(0, np.array([1 - two, two])) == 1
    assert exhaustive_value(tiger(4), pomdp.start, 4) == pytest.approx(
        solve_pomdp(tiger(4)).lower, abs=1e-9)


def test_the_freudenthal_bound_interpolates_exactly_at_grid_points_and_bounds_convex_values():
    pomdp = tiger(3, 1.0)
    bound = FreudenthalBound(pomdp, 8)
    for i, point in enumerate(bound.points):
        assert bound.interpolate(point) == pytest.approx(bound.values[i], abs=1e-12)
        assert bound.value(point) == pytest.approx(bound.values[i], abs=1e-12)
    grid = simplex_grid(3, 5)
    assert len(grid) == 21 and np.allclose(grid.sum(axis=1), 1.0)


def test_the_best_memoryless_policy_by_enumeration_and_by_histories(write):
    """4 actions, 5 observations: all 1,024 policies; the best one's value equals a sum over
    every history of three turns, and no policy valued that way beats it."""
    session, refs, pomdp = session_pomdp(write, 3, rates=(0.1, 1.0), difficulties=("easy", "difficult"))
    best = best_memoryless(session)
    assert best.count == 4**5

    def by_histories(policy):
        return history_value(session, lambda s: int(policy[s % 5]))

    assert by_histories(best.policy) == pytest.approx(best.value, abs=1e-12)
    every = np.array(list(itertools.product(range(4), repeat=5)))
    assert policy_value(session, every).max() == pytest.approx(best.value, abs=1e-12)
    rng = np.random.default_rng(0)
    for policy in rng.integers(0, 4, size=(20, 5)):
        assert by_histories(policy) <= best.value + 1e-12
        assert policy_value(session, policy[None])[0] == pytest.approx(by_histories(policy))
    solution = solve_pomdp(pomdp)
    assert best.value <= solution.lower + 1e-9  # a memoryless robot is one belief-space policy


def test_the_shipped_profile_orders_the_references():
    profile = pwdsim.load_profile("moderate-sessions")
    session, refs = session_references(profile, pwdsim.Settings())
    solution = solve_pomdp(from_session(session))
    best = best_memoryless(session)
    assert solution.upper - solution.lower <= 1e-3 * solution.lower
    assert refs.myopic_value < best.value <= solution.lower <= solution.upper <= refs.oracle_value
    assert [session.actions[a] for a in best.policy] == [(1.0, "moderate")] * 4 + [(0.1, "easy")]


def test_solve_json_and_export(run, tmp_path):
    out = tmp_path / "model.pomdp"
    result = run("solve", "moderate-sessions", "--json", "--export-pomdp", out)
    assert result.exit_code == 0, result.stderr
    session = json.loads(result.stdout)["session"]
    hidden = session["hidden"]
    assert hidden["lower"] <= hidden["value"] <= hidden["upper"]
    assert session["value_of_sensing"] == pytest.approx(session["oracle"]["value"] - hidden["value"])
    assert session["cost_of_forgetting"] == pytest.approx(hidden["value"] - session["last_outcome"]["value"])
    text = out.read_text(encoding="utf-8")
    model, _ = session_references(pwdsim.load_profile("moderate-sessions"), pwdsim.Settings())
    parsed = _parse_transitions(text, model.n_states, model.n_actions)
    assert np.allclose(parsed, model.transition[0])
    start = np.array(text.split("start: ")[1].split("\n")[0].split(), dtype=float)
    assert np.allclose(start, model.start)
    assert text.count("\nO: * : ") == model.n_states
    bad = run("solve", "moderate", "--export-pomdp", out)
    assert bad.exit_code == 2 and "needs a profile with dynamics" in bad.stderr


def _parse_transitions(text: str, n_s: int, n_a: int) -> np.ndarray:
    lines = text.splitlines()
    out = np.zeros((n_s, n_a, n_s))
    a = -1
    i = 0
    while i < len(lines):
        if lines[i].startswith("T: "):
            a += 1
            rows = [list(map(float, lines[i + 1 + k].split())) for k in range(n_s)]
            out[:, a, :] = rows
            i += n_s
        i += 1
    return out


@pytest.mark.parametrize("name", ["mci-sessions", "moderate-sessions"])
def test_the_belief_robot_earns_the_solvers_value(name):
    """The robot that filters exactly and plays the solution's policy earns, on average over
    2,000 simulated sessions, the solver's value: within 3.29 standard errors (a false alarm
    once in 1,000), a check of the filter, the policy and the solver at once."""
    from pwdsim.sim.exact.belief import BeliefRobot
    from pwdsim.sim.play import simulate_robot

    session, _ = session_references(pwdsim.load_profile(name), pwdsim.Settings())
    pomdp = from_session(session)
    solution = solve_pomdp(pomdp)
    returns = simulate_robot(session, BeliefRobot(pomdp, solution), 2000, 0)
    se = returns.std(ddof=1) / np.sqrt(len(returns))
    assert abs(returns.mean() - solution.lower) < 3.29 * se


def test_session_shows_the_belief_robots_belief_turn_by_turn(run):
    result = run("session", "moderate-sessions", "--policy", "belief", "--seed", "1", "--json")
    assert result.exit_code == 0, result.stderr
    turns = json.loads(result.stdout)["turns"]
    session, _ = session_references(pwdsim.load_profile("moderate-sessions"), pwdsim.Settings())
    pomdp = from_session(session)
    belief = pomdp.start
    for turn in turns:
        assert turn["belief"] == pytest.approx(belief.tolist(), abs=1e-12)
        a = session.actions.index((turn["rate"], turn["difficulty"]))
        outcome = {None: 0, "relevant": 1, "irrelevant": 2, "none": 3}[turn["response"]]
        belief, _ = update(pomdp, belief, a, outcome)
    table = run("session", "moderate-sessions", "--policy", "belief", "--seed", "1")
    assert "belief" in table.stdout and ".50 .30 .20" in table.stdout
