"""The comparison metrics on cases solvable by hand, and ``pwdsim compare`` end to end."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import ROOT
from scipy import stats as scipy_stats

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.profiles.model import Profile
from pwdsim.report.compare import compare_json
from pwdsim.sim.compare import compare, parse_agents
from pwdsim.sim.experiment import train
from pwdsim.sim.learners import LEARNER_NAMES
from pwdsim.sim.engine.metrics import (
    cumulative_regret,
    median_epoch,
    optimal_from_epoch,
    policy_regret,
    return_regret,
    wilson_interval,
)
from pwdsim.sim.settings import Settings

FALSE_ALARM = 1e-4
Z = scipy_stats.norm.ppf(1 - FALSE_ALARM / 2)

SMALL = ("--seeds", "6", "--epochs", "4", "--episodes-per-epoch", "20", "--quiet")


def test_optimal_from_epoch_by_hand():
    correct = np.array([
        [True, True, True, True],     # optimal throughout: 1
        [False, True, False, True],   # stays optimal from epoch 4
        [False, False, True, True],   # from 3
        [True, True, True, False],    # not optimal at the end: never
    ])
    assert optimal_from_epoch(correct).tolist() == [1, 4, 3, math.inf]
    assert median_epoch(np.array([1, 4, 3, math.inf])) == 3.5
    assert median_epoch(np.array([1, math.inf, math.inf])) == math.inf


def test_cumulative_regret_by_hand():
    np.testing.assert_allclose(cumulative_regret(np.array([[0.5, 0.25, 0.0]]), 4), [[2, 3, 3]])


def test_return_and_policy_regret_by_hand():
    """V* - return, negative for an epoch luckier than the optimum's mean; and the best
    action's value minus the chosen one's."""
    np.testing.assert_allclose(return_regret(2.0, np.array([0.5, 2.0, 2.5])), [1.5, 0.0, -0.5])
    q_star = np.array([1.0, 3.0, 2.5, -1.0])
    assert policy_regret(q_star, np.array([1, 2, 3, 0])).tolist() == [0.0, 0.5, 4.0, 2.0]


def test_wilson_interval_at_the_ends():
    low, high = wilson_interval(np.array([1000, 0, 500]), 1000, 1.959963984540054)
    assert high[0] == 1 and low[0] == pytest.approx(0.99617, abs=1e-5)
    assert low[1] == 0 and high[1] == pytest.approx(1 - 0.99617, abs=1e-5)
    assert low[2] < 0.5 < high[2]


def _greedy_trap() -> Profile:
    """A person who always answers easy questions irrelevantly (+0.5) and difficult ones
    relevantly (+3), without fail."""
    rows = {"easy": {"relevant": 0, "irrelevant": 1}, "moderate": {"relevant": 0, "irrelevant": 1},
            "difficult": {"relevant": 1, "irrelevant": 0}}
    return Profile.model_validate({"name": "trap", "cognition": "mci", "responses": {"high": rows}})


def test_regret_and_correct_policy_on_a_case_solved_by_hand():
    """Rate 1.0 only, easy or difficult: Q* = (0.5, 3), outcomes certain. Greedy Q-learning
    (epsilon 0) with alpha 1 starts with a tie at 0, broken by a fair coin: if it asks the
    difficult question it learns Q = 3 and keeps it (optimal from epoch 1, no regret); if it
    asks the easy one it learns Q = 0.5 > 0 and never tries the other: regret 2.5 an episode,
    so 2.5 x 10 x e after epoch e, never optimal. The share of replicas in the first case is
    binomial(N, 1/2): within Z sd of 1/2."""
    settings = Settings(rates=(1.0,), difficulties=("easy", "difficult"), epsilon=0.0, alpha=1.0,
                        seeds=400, epochs=5, episodes_per_epoch=10)
    level = train(_greedy_trap(), settings, "high", keep_curves=True).levels[0]
    lucky = level.final_action == 1
    assert level.solution.optimal == [1]
    epochs = np.arange(1, 6)
    np.testing.assert_allclose(level.per_replica["cumulative_regret"][lucky], 0.0)
    np.testing.assert_allclose(level.per_replica["cumulative_regret"][~lucky],
                               np.broadcast_to(2.5 * 10 * epochs, ((~lucky).sum(), 5)))
    assert (level.optimal_epoch[lucky] == 1).all() and np.isinf(level.optimal_epoch[~lucky]).all()
    share = lucky.mean()
    assert abs(share - 0.5) < Z * math.sqrt(0.25 / settings.seeds)
    assert level.correct_rate() == share
    np.testing.assert_allclose(level.curves["correct_policy"].mean, share)
    np.testing.assert_allclose(level.curves["cumulative_regret"].mean, (1 - share) * 25 * epochs)
    assert level.median_optimal_epoch() == (1.0 if share > 0.5 else math.inf)


def test_choice_regret_of_the_random_learner_is_the_mean_gap():
    """Uniform actions: each episode's choice regret is the gap of a uniform action, of mean
    mean(gap) and variance var(gap) over the 12 actions; the mean over N x E x K episodes is
    within Z of its standard errors. Its expectation equals that of the realised regret
    V* - return (the regret decomposition), which is the noisier of the two."""
    import pwdsim

    settings = Settings(agent="random", seeds=30, epochs=10)
    level = train(pwdsim.load_profile("moderate"), settings, "low").levels[0]
    gaps = level.solution.v_star - level.solution.q
    n = settings.seeds * settings.epochs * settings.episodes_per_epoch
    per_episode = level.curves["choice_regret"].mean.mean()
    assert abs(per_episode - gaps.mean()) < Z * gaps.std() / math.sqrt(n)


def test_compare_library_and_json_shape():
    import pwdsim

    settings = Settings(seeds=4, epochs=3, episodes_per_epoch=20)
    comparison = compare([pwdsim.load_profile("mci")], settings, ("q-learning", "ucb1"), "low")
    doc = compare_json(comparison)
    assert doc["seeds"] == 4
    (row,) = doc["rows"]
    assert (row["profile"], row["engagement"]) == ("mci", "low")
    assert row["optimal"] == [{"rate": 1.0, "difficulty": "difficult", "value": pytest.approx(1.398)}]
    assert [entry["agent"] for entry in row["learners"]] == ["q-learning", "ucb1"]
    for entry in row["learners"]:
        assert set(entry) == {"agent", "correct_rate", "regret_mean", "regret_ci", "last_return",
                              "median_epoch_optimal"}
        # The replicas' own cumulative regrets at the end, and scipy's Student t interval of
        # their mean: what the summary must report.
        alone = train(pwdsim.load_profile("mci"),
                      settings.model_copy(update={"agent": entry["agent"]}), "low",
                      keep_curves=True).levels[0]
        final = alone.per_replica["cumulative_regret"][:, -1]
        assert final.std() > 0  # an interval of some width
        expected = scipy_stats.t.interval(0.95, len(final) - 1, loc=final.mean(),
                                          scale=scipy_stats.sem(final))
        assert entry["regret_mean"] == pytest.approx(final.mean(), rel=1e-12)
        assert entry["regret_ci"] == pytest.approx(list(expected), rel=1e-9)


def test_parse_agents():
    assert parse_agents(None) == LEARNER_NAMES
    assert parse_agents(" ucb1, thompson ,ucb1") == ("ucb1", "thompson")
    assert parse_agents(["ucb1,thompson", "sarsa", "ucb1"]) == ("ucb1", "thompson", "sarsa")
    assert parse_agents([], default=("random",)) == ("random",)
    with pytest.raises(SettingsError, match="--agent: 'ucb' is not a learner \\(did you mean 'ucb1'"):
        parse_agents("ucb1,ucb")
    with pytest.raises(SettingsError, match="--agent: no learner given"):
        parse_agents([","])


def test_compare_cli_json(run):
    result = run("compare", "severe", "-e", "medium", "--agents", "q-learning,thompson-structured",
                 *SMALL, "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["seeds"] == 6 and len(doc["rows"]) == 1
    assert [e["agent"] for e in doc["rows"][0]["learners"]] == ["q-learning", "thompson-structured"]


def test_compare_cli_table_marks_the_best(run):
    result = run("compare", "unimpaired", "-e", "high", "--agents", "random,thompson-structured",
                 *SMALL)
    assert result.exit_code == 0, result.stderr
    lines = [line for line in result.stdout.splitlines() if "thompson-structured" in line]
    assert lines and lines[0].count("*") >= 2  # fewer regret and a better return than random
    assert "the best in its column" in result.stdout


def test_compare_all_profiles_gives_twelve_rows(run):
    result = run("compare", "--all", "--agents", "q-learning", "--seeds", "2", "--epochs", "2",
                 "--episodes-per-epoch", "5", "--quiet", "--json")
    assert result.exit_code == 0, result.stderr
    rows = json.loads(result.stdout)["rows"]
    assert len(rows) == 12 and [r["profile"] for r in rows[::3]] == ["unimpaired", "mci", "moderate", "severe"]


@pytest.mark.parametrize("args, fragment", [
    (("--agents", "q-learning,dqn"), "--agent: 'dqn' is not a learner"),
    (("--agent", "q-learning", "--agent", "dqn"), "--agent: 'dqn' is not a learner"),
    (("--seeds", "0"), "--seeds"),
    (("-e", "hgh"), "unknown engagement level"),
])
def test_compare_cli_bad_input_is_exit_1(run, args, fragment):
    result = run("compare", "moderate", *args, "--quiet")
    assert result.exit_code == 1, result.output
    assert isinstance(result.exception, SystemExit), repr(result.exception)  # not a crash
    assert fragment in result.stderr and result.stderr.count("\n") == 1, result.stderr


def test_compare_without_profiles_is_a_usage_error(run):
    assert run("compare").exit_code == 2


def test_compare_out_writes_a_results_folder(run, tmp_path):
    out = tmp_path / "cmp"
    result = run("compare", "mci", "-e", "high", "--agents", "q-learning,thompson", *SMALL, "--out", out)
    assert result.exit_code == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert [e["agent"] for e in summary["rows"][0]["learners"]] == ["q-learning", "thompson"]
    assert run("rerun", out, "--quiet").exit_code == 0


def test_plot_compare_draws_one_line_per_learner(run, tmp_path):
    pytest.importorskip("matplotlib")
    target = tmp_path / "cmp.svg"
    result = run("plot", "moderate", "-e", "high", "--compare", "--agent", "q-learning",
                 "--agent", "thompson-structured", *SMALL, "--out", target)
    assert result.exit_code == 0, result.stderr
    svg = target.read_text()
    for agent in ("q-learning", "thompson-structured"):
        assert svg.count(f'id="curve:{agent}') == 2  # regret and correct-policy panels


def test_a_run_of_one_epoch_works(run):
    """One epoch: the convergence and optimal-from epochs are 1 or never, not a traceback."""
    result = run("compare", "mci", "-e", "high", "--agents", "q-learning,ucb1", "--epochs", "1",
                 "--seeds", "3", "--episodes-per-epoch", "10", "--quiet", "--json")
    assert result.exit_code == 0, result.output
    assert run("train", "mci", "-e", "high", "--epochs", "1", "--seeds", "2", "--quiet").exit_code == 0


def test_the_library_compare_refuses_two_profiles_of_one_name(tmp_path):
    copy = tmp_path / "copy.yaml"
    copy.write_text((ROOT / "users" / "moderate.yaml").read_text(encoding="utf-8"))
    settings = pwdsim.Settings(seeds=1, epochs=1, episodes_per_epoch=2)
    with pytest.raises(pwdsim.ProfileError, match="moderate"):
        pwdsim.compare(["moderate", copy], settings, ["q-learning"], "high")


def test_an_interval_with_a_negative_bound_is_not_read_as_minus():
    from pwdsim.report.compare import _span

    assert _span(1174.4, 1783.0) == "1174-1783"
    assert _span(-488.2, 1427.0) == "-488 to 1427"
