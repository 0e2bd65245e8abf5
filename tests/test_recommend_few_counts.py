"""`pwdsim recommend` on a fitted profile whose posterior rarely keeps the rules says why: the
counts too few (a log of 60 one-turn sessions, drawn from a profile that keeps the rules), or
against the rules (3,000 sessions drawn from a profile that breaks the difficulty order, which
the fit then holds), told apart by a likelihood-ratio test (``pwdsim.data.uncertain.refusal``)."""

from __future__ import annotations

import pytest

from pwdsim.profiles.builtin import builtin_profiles


def _fitted(run, tmp_path, profile, sessions):
    log, fitted = tmp_path / "log.csv", tmp_path / "fitted.yaml"
    assert run("simulate", profile, "--sessions", sessions, "--out", log, "--seed", 0).exit_code == 0
    result = run("fit", log, "--name", "fitted", "--cognition", "moderate", "--out", fitted)
    assert result.exit_code == 0, result.output
    return fitted


def test_a_log_of_60_sessions_is_too_few_not_against_the_rules(run, tmp_path):
    result = run("recommend", _fitted(run, tmp_path, "moderate", 60), "--draws", 200)
    out = " ".join(result.output.split())
    assert result.exit_code == 1
    assert "too few observed responses to say how settled the advice is: the log's 60 " \
        "sessions hold" in out
    assert "They agree with the paper's rules" in out and "log more sessions" in out
    assert "against" not in out and "contradict" not in out
    assert "Traceback" not in result.output


@pytest.fixture
def against(tmp_path):
    text = builtin_profiles()["moderate"].read_text()
    easy = "easy:      {relevant: 0.35, irrelevant: 0.15, none: 0.5}"
    hard = "difficult: {relevant: 0.08, irrelevant: 0.1, none: 0.82}"
    assert easy in text and hard in text
    text = (text.replace("name: moderate\n", "name: against\n")
            .replace(easy, "easy:      {relevant: 0.08, irrelevant: 0.1, none: 0.82}")
            .replace(hard, "difficult: {relevant: 0.35, irrelevant: 0.15, none: 0.5}")
            + "waivers:\n  difficulty-order: a person who answers hard questions better\n")
    path = tmp_path / "against.yaml"
    path.write_text(text)
    return path


def test_a_large_log_against_the_rules_is_said_to_be_against_them(run, tmp_path, against):
    result = run("recommend", _fitted(run, tmp_path, against, 3000), "--draws", 200)
    out = " ".join(result.output.split())
    assert result.exit_code == 1
    assert "the observed responses point against the paper's rules (the log's 3,000 sessions" \
        in out
    assert "too few" not in out
