"""The exact solver against the paper's Table VI, and on a model with longer episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.model.mdp import DialogueModel
from pwdsim.sim.settings import Settings
from pwdsim.sim.exact.solve import OPTIMAL_TOLERANCE, solution_of, solve, value_iteration

#: Table VI of the paper, "Optimal policy suggested by the Q-learning": user -> level -> the
#: policies it lists (two for the cells it reports as "[1.0, D] or [1.0, M]").
TABLE_VI = {
    "unimpaired": {"high": ["[1.0, D]"], "medium": ["[1.0, D]"], "low": ["[1.0, D]"]},
    "mci": {"high": ["[1.0, D]"], "medium": ["[1.0, D]"], "low": ["[1.0, D]", "[1.0, M]"]},
    "moderate": {"high": ["[1.0, D]", "[1.0, M]"], "medium": ["[1.0, M]"], "low": ["[1.0, E]"]},
    "severe": {"high": ["[0.1, E]"], "medium": ["[0.1, E]"], "low": ["[0.1, E]"]},
}

#: The two "D or M" cells, solved exactly. Q*(1.0, d) = P(RR) d + 0.5 P(IR) - 0.2 d P(NR):
#:   moderate / high: D = 0.5*3 + 0.5*0.23 - 0.6*0.27 = 1.453, M = 0.63*2 + 0.5*0.22 - 0.4*0.15
#:                    = 1.310; D is optimal, by a gap of 0.143.
#:   mci / low:       D = 0.5*3 + 0.5*0.18 - 0.6*0.32 = 1.398, M = 0.65*2 + 0.5*0.16 - 0.4*0.19
#:                    = 1.304; D is optimal, by a gap of 0.094.
#: In both, [1.0, M] is the second-best action, so the gap is D - M. The paper's learner
#: reporting "D or M" fits: with alpha = 0.03 a Q estimate's noise (sd about 0.13, see
#: test_engine) is as large as these gaps, so some runs settle on M.
AMBIGUOUS = {("moderate", "high"): (1.453, 1.310), ("mci", "low"): (1.398, 1.304)}


@pytest.mark.parametrize("user", TABLE_VI)
def test_table_vi(user):
    for sol in solve(pwdsim.load_profile(user), Settings()):
        listed = TABLE_VI[user][sol.engagement]
        assert len(sol.optimal) == 1
        assert sol.labels[sol.optimal[0]] == listed[0]
        assert sol.gap > 1e-3
        if len(listed) == 1:
            continue
        d, m = AMBIGUOUS[(user, sol.engagement)]
        second = sol.labels.index(listed[1])
        assert sol.q[sol.optimal[0]] == pytest.approx(d, abs=1e-12)
        assert sol.q[second] == pytest.approx(m, abs=1e-12)
        assert sol.gap == pytest.approx(d - m, abs=1e-12)


def test_q_star_is_the_expected_reward():
    profile = pwdsim.load_profile("mci")
    (sol,) = solve(profile, Settings(), "medium")
    table = dict(zip(("easy", "moderate", "difficult"), profile.table("medium"), strict=True))
    for a, (rate, difficulty) in enumerate(sol.actions):
        value = {"easy": 1, "moderate": 2, "difficult": 3}[difficulty]
        rr, ir, nr = table[difficulty]
        assert sol.q[a] == pytest.approx(rate * (rr * value + 0.5 * ir - 0.2 * value * nr), abs=1e-14)
    assert sol.regret_of(sol.optimal[0]) == 0.0


def test_optimal_lists_every_action_within_tolerance():
    (sol,) = solve(pwdsim.load_profile("unimpaired"), Settings(rates=(1.0,)), "high")
    # unimpaired/high answers everything relevantly: rewards 1, 2, 3, a clear best.
    assert sol.optimal == [2] and sol.gap == pytest.approx(1.0)
    assert OPTIMAL_TOLERANCE == 1e-12
    (tie,) = solve(pwdsim.load_profile("unimpaired"), Settings(difficulty_values={
        "easy": 1, "moderate": 1, "difficult": 1}, rates=(1.0,)), "high")
    assert tie.optimal == [0, 1, 2] and math.isinf(tie.gap)


def test_value_iteration_on_two_steps():
    """A chain 0 -> 1 -> 2 (terminal), reward 1 each step, one action: Q*(0) = 1 + gamma."""
    p = np.zeros((3, 1, 3))
    p[0, 0, 1] = p[1, 0, 2] = p[2, 0, 2] = 1.0
    r = np.zeros((3, 1, 3))
    r[0, 0, 1] = r[1, 0, 2] = 1.0
    model = DialogueModel(
        states=("a", "b", "end"), actions=((1.0, "easy"),), transition=p, reward=r,
        terminal=np.array([False, False, True]), start=np.array([1.0, 0, 0]), start_state=0,
        max_steps=2, engagement="high", profile_name="chain",
    )
    assert value_iteration(model, 0.5)[:, 0] == pytest.approx([1.5, 1.0, 0.0])


def _one_state_model(rewards, terminal_reward=0.0) -> DialogueModel:
    """A start state whose action ``a`` ends the episode with reward ``rewards[a]``, and a
    terminal state that absorbs with ``terminal_reward`` (0 in every compiled model)."""
    n = len(rewards)
    p = np.zeros((2, n, 2))
    p[0, :, 1] = p[1, :, 1] = 1.0
    r = np.zeros((2, n, 2))
    r[0, :, 1] = rewards
    r[1, :, 1] = terminal_reward
    return DialogueModel(
        states=("start", "end"), actions=tuple((1.0, "easy") for _ in range(n)), transition=p,
        reward=r, terminal=np.array([False, True]), start=np.array([1.0, 0.0]), start_state=0,
        max_steps=1, engagement="high", profile_name="by-hand",
    )


def test_a_terminal_state_is_worth_nothing_whatever_its_row_says():
    """V* = 0 at terminal states, by definition: an episode ends there, so a reward written on
    its absorbing row is never received."""
    q = value_iteration(_one_state_model([1.0, 2.0], terminal_reward=5.0), 0.5)
    assert q.tolist() == [[1.0, 2.0], [0.0, 0.0]]


def test_values_equal_up_to_rounding_are_all_optimal_and_regret_is_by_hand():
    """0.1 + 0.2 and 0.3 differ in the last bit only: both optimal, and no action is left to
    give a gap. Otherwise the regret of an action is V* minus its value, by hand."""
    tie = solution_of(_one_state_model([0.1 + 0.2, 0.3, 0.25]), 1.0)
    assert tie.optimal == [0, 1] and tie.gap == pytest.approx(0.05)
    assert tie.regret_of(2) == pytest.approx(0.3 - 0.25, abs=1e-15)
    solution = solution_of(_one_state_model([1.0, 3.0, -0.5]), 1.0)
    assert solution.optimal == [1] and solution.gap == 2.0 and solution.v_star == 3.0
    assert [solution.regret_of(a) for a in range(3)] == [2.0, 0.0, 3.5]
    every = solution_of(_one_state_model([0.3, 0.1 + 0.2]), 1.0)
    assert every.optimal == [0, 1] and math.isinf(every.gap)


def test_solve_rejects_a_missing_level():
    with pytest.raises(SettingsError, match="no 'medium' engagement level"):
        solve(pwdsim.load_profile("moderate").model_copy(
            update={"responses": pwdsim.load_profile("moderate").responses.model_copy(
                update={"medium": None})}), Settings(), "medium")
