"""The simulation commands end to end: solve, train, table; their JSON and their errors."""

from __future__ import annotations

import json

import pytest
from test_bad_input import GOOD

SMALL = ("--seeds", "4", "--epochs", "5", "--episodes-per-epoch", "20", "--quiet")


def test_solve_json_lists_every_action_and_the_optimum(run):
    result = run("solve", "moderate", "--engagement", "high", "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["profile"] == "moderate"
    (level,) = doc["levels"]
    assert level["engagement"] == "high" and len(level["actions"]) == 12
    # Q*(1.0, D) = 1.0 * (0.50 * 3 + 0.23 * 0.5 + 0.27 * -0.6), worked by hand
    assert level["optimal"] == [{"rate": 1.0, "difficulty": "difficult", "value": pytest.approx(1.453)}]
    assert level["gap"] == pytest.approx(1.453 - 1.31)


def test_solve_prints_a_table_per_level_with_the_optimum(run):
    result = run("solve", "severe")
    assert result.exit_code == 0
    assert result.stdout.count("Q*(Question, a)") == 3
    assert "optimal: [0.1, E]" in result.stdout


def test_train_json_has_the_documented_shape(run):
    result = run("train", "mci", "--engagement", "low", *SMALL, "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert (doc["profile"], doc["agent"], doc["seeds"]) == ("mci", "q-learning", 4)
    assert doc["settings"]["epochs"] == 5
    (level,) = doc["levels"]
    assert set(level) == {"engagement", "optimal", "learned", "curves", "replicas"}
    assert sum(p["share"] for p in level["learned"]) == pytest.approx(1)
    assert set(level["curves"]) >= {"average_return", "v_question", "sum_updates", "sum_abs_updates"}
    for curve in level["curves"].values():
        assert all(len(curve[k]) == 5 for k in ("mean", "low", "high"))
    assert [r["replica"] for r in level["replicas"]] == [0, 1, 2, 3]
    assert all(1 <= r["converged_epoch"] <= 5 for r in level["replicas"])


def test_train_is_reproducible_and_replicas_are_prefix_stable(run):
    three = json.loads(run("train", "moderate", "-e", "medium", *SMALL[2:], "--seeds", "3", "--json").stdout)
    six = json.loads(run("train", "moderate", "-e", "medium", *SMALL[2:], "--seeds", "6", "--json").stdout)
    again = json.loads(run("train", "moderate", "-e", "medium", *SMALL[2:], "--seeds", "3", "--json").stdout)
    assert three == again
    assert three["levels"][0]["replicas"] == six["levels"][0]["replicas"][:3]
    other = json.loads(run("train", "moderate", "-e", "medium", *SMALL[2:], "--seeds", "3", "--seed", "1",
                           "--json").stdout)
    assert other["levels"][0]["replicas"] != three["levels"][0]["replicas"]


def test_train_renders_every_level(run):
    result = run("train", "unimpaired", *SMALL)
    assert result.exit_code == 0
    for level in ("high", "medium", "low"):
        assert f"unimpaired, {level} engagement" in result.stdout
    assert "exact optimum [1.0, D]" in result.stdout


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--epsilon", "1.5"), "--epsilon: 1.5 is out of range: it must be from 0 to 1\n"),
        (("--epsilon", "-0.1"), "--epsilon"),
        (("--alpha", "0"), "--alpha: 0 is out of range: it must be more than 0 and at most 1\n"),
        (("--alpha", "1.5"), "--alpha"),
        (("--seeds", "0"), "--seeds: 0 is out of range: it must be from 1 to 10,000,000\n"),
        (("--epochs", "0"), "--epochs"),
        (("--episodes-per-epoch", "0"), "--episodes-per-epoch"),
        (("--agent", "q-lerning"), "--agent: 'q-lerning' is not a learner (did you mean 'q-learning'?)"),
        (("--engagement", "hgh"), "unknown engagement level"),
    ],
)
def test_bad_settings_are_exit_1_with_a_plain_message(run, args, fragment):
    result = run("train", "moderate", *args, "--quiet")
    assert result.exit_code == 1, result.output
    # A handled error ends in SystemExit; a crash would leave its own exception here (CliRunner
    # keeps a traceback out of the output either way, so the output cannot show one).
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert fragment in result.stderr
    assert result.stderr.count("\n") == 1, result.stderr  # one plain line


def test_a_level_the_profile_lacks(run, write):
    result = run("train", write(GOOD), "--engagement", "low", "--quiet")
    assert result.exit_code == 1
    assert "has no 'low' engagement level" in result.stderr


def test_an_experiment_file_with_mistakes_names_file_and_line(run, tmp_path):
    experiment = tmp_path / "exp.yaml"
    experiment.write_text("epochs: 5\nepsilonn: 0.2\nalpha: yes\n")
    result = run("train", "moderate", "--experiment", experiment, "--quiet")
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"{experiment}:2:1: error: epsilonn: unknown key 'epsilonn' (did you mean 'epsilon'?)")
    assert lines[1].startswith(f"{experiment}:3:8: error: alpha: expected a number, found the text 'yes'")


def test_an_experiment_file_sets_and_options_override(run, tmp_path):
    experiment = tmp_path / "exp.yaml"
    experiment.write_text("epochs: 3\nepisodes_per_epoch: 10\nseeds: 2\n")
    doc = json.loads(run("train", "severe", "-e", "low", "--experiment", experiment, "--seeds", "3",
                         "--quiet", "--json").stdout)
    assert doc["settings"]["epochs"] == 3 and doc["seeds"] == 3


def test_table_all_has_twelve_cells_in_cognition_order(run):
    result = run("table", "--all", "--seeds", "2", "--quiet", "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["seeds"] == 2 and len(doc["rows"]) == 12
    assert [r["profile"] for r in doc["rows"][::3]] == ["unimpaired", "mci", "moderate", "severe"]
    assert all(set(r) == {"profile", "cognition", "engagement", "optimal", "learned"} for r in doc["rows"])


def test_table_renders_the_papers_notation(run):
    result = run("table", "severe", "moderate", "--seeds", "2", "--quiet")
    assert result.exit_code == 0
    header = result.stdout.splitlines()[2]
    assert header.index("moderate") < header.index("severe"), "columns are in cognition order"
    assert "[0.1, E]" in result.stdout
    assert "[rate, difficulty]" in result.stdout


def test_table_without_profiles_is_a_usage_error(run):
    result = run("table")
    assert result.exit_code == 2 and "--all" in result.output
