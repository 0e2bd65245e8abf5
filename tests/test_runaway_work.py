"""Runaway work: `train`, `table`, `plot`, `compare` and `session` estimate their turns before
starting and refuse, with the estimate, a run over ``WORK_LIMIT`` unless `--yes` or the
experiment file's ``large_run: true`` says so, as `sweep` does above 1,000 cells."""

from __future__ import annotations

import pytest

import pwdsim.sim.work as work
from pwdsim.profiles.builtin import session_profiles
from pwdsim.sim.defaults import WORK_LIMIT
from pwdsim.sim.work import Work

HUGE = ("--seeds", "10000000", "--epochs", "10000", "--episodes-per-epoch", "100000")
TINY = ("--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "5", "--quiet")


def test_the_estimate_is_the_product_of_its_factors():
    w = Work(replicas=100, epochs=100, episodes=150, turns_per_episode=1, levels=3)
    assert w.turns == 4_500_000
    assert w.text() == ("100 replicas x 100 epochs x 150 episodes x 1 turn x 3 levels x "
                        "1 learner = 4,500,000 turns")
    assert w.turns < WORK_LIMIT  # the paper's experiment runs without asking


@pytest.mark.parametrize("command", ["train", "table", "compare"])
def test_a_huge_run_is_refused_with_its_estimate(run, command):
    args = [command, "moderate", *(HUGE if command != "table" else HUGE[:2])]
    result = run(*args)
    assert result.exit_code == 1, result.output
    assert "this run would compute 10,000,000 replicas x" in result.stderr
    assert f"more than {WORK_LIMIT:,}" in result.stderr and "--yes" in result.stderr


def test_a_session_profile_of_ten_thousand_turns_is_refused(run, tmp_path):
    text = session_profiles()["moderate-sessions"].read_text().replace("turns: 20",
                                                                       "turns: 10000")
    (tmp_path / "long.yaml").write_text(text)
    result = run("train", tmp_path / "long.yaml")
    assert result.exit_code == 1, result.output
    assert "x 10,000 turns x 1 level x 1 learner = 15,000,000,000 turns" in result.stderr
    played = run("session", tmp_path / "long.yaml", "--trained-for", "1000000")
    assert played.exit_code == 1 and "1 replica x 1,000,000 epochs" in played.stderr


@pytest.fixture
def low_limit(monkeypatch):
    """A limit of 10 turns, so that a tiny run (2 x 2 x 5 x 3 = 60 turns) is over it."""
    monkeypatch.setattr(work, "WORK_LIMIT", 10)


def test_a_run_over_the_limit_is_refused_then_runs_with_yes(run, low_limit):
    refused = run("train", "moderate", *TINY)
    assert refused.exit_code == 1 and "= 60 turns, more than 10" in refused.stderr
    assert run("train", "moderate", *TINY, "--yes").exit_code == 0


def test_an_experiment_file_can_consent(run, low_limit, tmp_path):
    (tmp_path / "big.yaml").write_text("epochs: 2\nlarge_run: true\n")
    assert run("train", "moderate", *TINY, "--experiment", tmp_path / "big.yaml").exit_code == 0
    (tmp_path / "no.yaml").write_text("epochs: 2\nlarge_run: false\n")
    assert run("train", "moderate", *TINY, "--experiment", tmp_path / "no.yaml").exit_code == 1
    (tmp_path / "odd.yaml").write_text("epochs: 2\nlarge_run: 3\n")
    odd = run("train", "moderate", *TINY, "--experiment", tmp_path / "odd.yaml")
    assert odd.exit_code == 1 and f"{tmp_path / 'odd.yaml'}:2:12: error: large_run" in odd.stderr


def test_compare_and_session_ask_too(run, low_limit):
    refused = run("compare", "moderate", "--agent", "q-learning,random", *TINY)
    assert refused.exit_code == 1 and "x 2 learners = 120 turns" in refused.stderr
    played = run("session", "moderate-sessions", "--trained-for", "2")
    assert played.exit_code == 1 and "1 replica x 2 epochs" in played.stderr
    assert run("session", "moderate-sessions", "--policy", "oracle").exit_code == 0  # no training
