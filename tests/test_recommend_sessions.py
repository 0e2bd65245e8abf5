"""pwdsim recommend on a session profile: each drawn profile solved exactly (the oracle's first
question, the best last-outcome rule), checked draw by draw against `pwdsim solve --json` of
that drawn profile written as a file."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from pwdsim.data.recommend_sessions import drawn_profile, recommend_sessions
from pwdsim.data.uncertain import draw_profiles
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import load_profile
from pwdsim.profiles.template import profile_template
from pwdsim.report.notation import label
from pwdsim.report.recommend import session_recommendation_json
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings_file import load_settings

SESSIONS = builtin_profiles()["mci"].parent / "sessions" / "mci-sessions.yaml"
RANGED = SESSIONS.read_text().replace(
    "difficult: {relevant: 0.5, irrelevant: 0.18, none: 0.32}",
    "difficult: {relevant: 0.2..0.6, irrelevant: 0.18}")


def _solved(run, path):
    result = run("solve", str(path), "--json")
    assert result.exit_code == 0, result.output
    session = json.loads(result.stdout)["session"]
    first = {p["engagement"]: label((p["rate"], p["difficulty"]))
             for p in session["oracle"]["policy"] if p["turn"] == 1}
    rule = tuple(label((p["rate"], p["difficulty"])) for p in session["last_outcome"]["policy"])
    return first, rule, session["oracle"]["value"], session["last_outcome"]["value"]


def test_each_draw_is_what_solve_says_of_that_drawn_profile(run, tmp_path):
    (tmp_path / "k.yaml").write_text(RANGED)
    profile = load_profile(tmp_path / "k.yaml")
    rec = recommend_sessions(profile, load_settings(None), draws=4, seed=3)
    drawn = draw_profiles(profile, 4, replica_generator(3, 0))
    firsts: dict[str, Counter] = {}
    rules: Counter = Counter()
    for d, table in enumerate(drawn.tables):
        one = drawn_profile(profile, table, drawn.cells)
        path = tmp_path / f"draw-{d}.yaml"
        path.write_text(profile_template(f"draw-{d}", one))
        first, rule, oracle, memoryless = _solved(run, path)
        for level, action in first.items():
            firsts.setdefault(level, Counter())[action] += 1
        rules[rule] += 1
        assert rec.oracle_values[d] == pytest.approx(oracle, abs=1e-9)
        assert rec.memoryless_values[d] == pytest.approx(memoryless, abs=1e-9)
    names = [label(a) for a in rec.actions]
    assert {lvl: Counter({names[a]: n for a, n in c.items()}) for lvl, c in rec.first.items()} \
        == firsts
    assert Counter({tuple(names[a] for a in p): n for p, n in rec.rules.items()}) == rules


def test_exact_numbers_give_the_point_in_every_draw(run):
    rec = recommend_sessions(load_profile(SESSIONS), load_settings(None), draws=3)
    first, rule, _, _ = _solved(run, SESSIONS)
    names = [label(a) for a in rec.actions]
    assert rec.source == "point"
    for level, counter in rec.first.items():
        assert counter == Counter({rec.actions.index(_action(first[level])): 3}), level
    assert rec.rules == Counter({tuple(names.index(a) for a in rule): 3})
    document = session_recommendation_json(rec)
    assert document["first_question"]["low"] == [{"action": first["low"], "share": 1.0}]
    solved = json.loads(run("solve", str(SESSIONS), "--json").stdout)["session"]
    assert document["hidden"]["lower"] == pytest.approx(solved["hidden"]["lower"], abs=1e-9)
    assert document["oracle_value_mean"] - document["hidden"]["lower"] == pytest.approx(
        solved["value_of_sensing"], abs=1e-9)
    assert document["hidden"]["first_question"] == [{"action": "[1.0, D]", "share": 1.0}]


def test_the_hidden_optimum_is_solved_on_the_first_draws_only(tmp_path):
    (tmp_path / "k.yaml").write_text(RANGED)
    profile = load_profile(tmp_path / "k.yaml")
    rec = recommend_sessions(profile, load_settings(None), draws=3, hidden_draws=2)
    assert rec.hidden_draws == 2 and len(rec.hidden["lower"]) == 2
    assert session_recommendation_json(rec)["hidden"]["draws"] == 2
    rec = recommend_sessions(profile, load_settings(None), draws=2, hidden_draws=0)
    assert rec.hidden is None and session_recommendation_json(rec)["hidden"] is None


def _action(text):
    rate, letter = text.strip("[]").split(", ")
    return float(rate), {"E": "easy", "M": "moderate", "D": "difficult"}[letter]


def test_the_command_says_it_in_plain_words(run, tmp_path):
    (tmp_path / "k.yaml").write_text(RANGED)
    result = run("recommend", str(tmp_path / "k.yaml"), "--draws", "8")
    assert result.exit_code == 0, result.output
    out = " ".join(result.stdout.split())
    assert "The first question of a session, engagement seen:" in out
    assert "at high engagement: Ask a difficult question after every answer ([1.0, D]): best in " \
        "100% of the draws, settled." in out
    assert "after no response:" in out and "Its whole rule" in out


