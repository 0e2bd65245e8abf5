"""The policy file: exported documents load, match the JSON Schema, and every mistake names its
line and column (pwdsim.policy.format)."""

from __future__ import annotations

import json

import jsonschema
import pytest
from conftest import ROOT, examples
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

import pwdsim
from pwdsim.errors import PolicyError
from pwdsim.policy.export import export_policy
from pwdsim.policy.format import OUTCOMES, load_policy, parse_policy, policy_text
from pwdsim.policy.schema import policy_schema, policy_schema_text
from pwdsim.sim.model.mdp import STATES


KINDS = ["oracle", "myopic", "belief", "last-outcome", "[0.7, M]"]


@pytest.fixture(scope="module")
def documents():
    settings = pwdsim.Settings()
    return {p: export_policy("moderate-sessions", settings, p) for p in KINDS}


def test_outcomes_are_the_simulators_states():
    assert OUTCOMES == STATES


def test_schema_file_is_in_sync():
    committed = (ROOT / "docs" / "policy.schema.json").read_text(encoding="utf-8")
    assert committed == policy_schema_text(), "docs/policy.schema.json is stale: pwdsim schema " \
        "--policy > docs/policy.schema.json"


@pytest.mark.parametrize("kind", KINDS)
def test_exported_documents_load_and_match_the_schema(documents, kind, tmp_path):
    document = documents[kind]
    jsonschema.validate(document, policy_schema())
    path = tmp_path / "p.policy.json"
    path.write_text(policy_text(document), encoding="utf-8")
    policy = load_policy(path)
    assert json.loads(path.read_text()) == document  # the text reads back exactly
    assert policy.ref.startswith(document["id"] + "@sha256:") and len(policy.sha256) == 64
    for turn in (1, 5, 20, 25):
        for last in OUTCOMES:
            for level in policy.levels:
                belief = policy.start_belief() if policy.kind == "belief" else None
                p = policy.probabilities(turn, last, level, belief)
                assert len(p) == 12 and abs(sum(p) - 1) < 1e-12 and max(p) == 1.0


def test_exploration_gives_every_action_its_share(documents):
    doc = {**documents["myopic"], "explore": 0.05}
    policy = parse_policy(policy_text(doc).encode())
    p = policy.probabilities(engagement="low")
    assert min(p) == pytest.approx(0.05 / 12) and max(p) == pytest.approx(0.95 + 0.05 / 12)
    assert p.index(max(p)) == documents["myopic"]["rule"]["low"]
    assert sum(p) == pytest.approx(1.0, abs=1e-12)


def test_a_stochastic_rule(documents):
    doc = {**documents["[0.7, M]"], "rule": [0.5, 0.5] + [0.0] * 10}
    assert parse_policy(policy_text(doc).encode()).probabilities() == (0.5, 0.5, *[0.0] * 10)


def test_engagement_policies_say_they_need_a_sensor(documents):
    policy = parse_policy(policy_text(documents["oracle"]).encode())
    assert policy.requires == ("engagement",)
    with pytest.raises(PolicyError, match="sensor"):
        policy.probabilities(1, "Q", None)


def _error(text: str) -> str:
    with pytest.raises(PolicyError) as caught:
        parse_policy(text.encode(), "p.json")
    return "\n".join(caught.value.lines())


def test_errors_name_line_and_column(documents):
    text = policy_text(documents["last-outcome"])
    lines = text.splitlines()
    nr = next(i for i, line in enumerate(lines) if '"NR":' in line)
    bad = text.replace(lines[nr], lines[nr].replace(lines[nr].split(":")[1].strip(), "12"))
    col = lines[nr].index('"NR"') + 7
    assert _error(bad) == (f"p.json:{nr + 1}:{col}: error: rule.NR: action 12 is not in the "
                           "action set (0 to 11)")
    assert _error(text.replace('"kind": "last-outcome"', '"kind": "lastoutcome"')).startswith(
        "p.json:5:11: error: kind: unknown kind 'lastoutcome'")
    assert _error(text[:-3]).startswith("p.json:")  # not valid JSON, with its place
    assert "unknown field" in _error(text.replace('"turns"', '"turn"'))
    missing = json.loads(text)
    del missing["rule"]["Q"]
    assert "no choice for Q" in _error(policy_text(missing))


def test_belief_filter_errors(documents):
    doc = json.loads(policy_text(documents["belief"]))
    doc["filter"]["kernel"][0][3][1][0] += 0.5
    message = _error(policy_text(doc))
    assert "filter.kernel.0.3: level high, action 3" in message and "sums to 1.5" in message
    doc = json.loads(policy_text(documents["belief"]))
    doc["filter"]["start"] = [0.5, 0.5, 0.5]
    assert "filter.start: a distribution" in _error(policy_text(doc))
    doc = json.loads(policy_text(documents["belief"]))
    doc["rule"]["choices"][3][0] = [0.5, 0.4] + [0.0] * 10
    assert "rule.choices.3.0: the probabilities sum to 0.9" in _error(policy_text(doc))


def test_not_utf8_and_missing_file(tmp_path):
    assert _error('{"a": "\xff"}'.encode("latin-1").decode("latin-1")) .startswith("p.json:")
    with pytest.raises(PolicyError, match="cannot read"):
        load_policy(tmp_path / "nothing.json")


# ---- properties over random policies (hypothesis) ---------------------------------------------

LEVELS = ["high", "medium", "low"]
ACTIONS = [{"rate": r, "difficulty": d} for r in (0.1, 0.4, 0.7, 1.0)
           for d in ("easy", "moderate", "difficult")]


@st.composite
def choices(draw):
    if draw(st.booleans()):
        return draw(st.integers(0, 11))
    weights = draw(st.lists(st.integers(0, 5), min_size=12, max_size=12).filter(any))
    return [w / sum(weights) for w in weights]


@st.composite
def random_documents(draw):
    kind = draw(st.sampled_from(["constant", "last-outcome", "engagement", "turn-engagement"]))
    turns = draw(st.integers(1, 4))
    rule = {"constant": lambda: draw(choices()),
            "last-outcome": lambda: {o: draw(choices()) for o in OUTCOMES},
            "engagement": lambda: {lvl: draw(choices()) for lvl in LEVELS},
            "turn-engagement": lambda: [{lvl: draw(choices()) for lvl in LEVELS}
                                        for _ in range(turns)]}[kind]()
    return {"format": "pwdsim-policy", "version": 1, "id": "p", "kind": kind, "levels": LEVELS,
            "actions": ACTIONS, "turns": turns, "explore": draw(st.sampled_from([0, 0.05, 0.5])),
            "rule": rule}


@hsettings(max_examples=examples(60))
@given(random_documents())
def test_any_valid_policy_round_trips_and_gives_distributions(document):
    jsonschema.validate(document, policy_schema())
    policy = parse_policy(policy_text(document).encode())
    assert json.loads(policy_text(document)) == document
    for turn in range(1, (document["turns"] or 1) + 2):
        for last in OUTCOMES:
            for level in LEVELS:
                p = policy.probabilities(turn, last, level)
                assert abs(sum(p) - 1) < 1e-12 and min(p) >= policy.explore / 12 - 1e-15


@hsettings(max_examples=examples(40))
@given(random_documents(), st.integers(12, 99))
def test_an_action_outside_the_set_is_named_where_it_is(document, bad):
    rule = document["rule"]
    if document["kind"] == "constant":
        document["rule"], where = bad, "rule"
    elif document["kind"] == "turn-engagement":
        rule[-1]["low"], where = bad, f"rule.{len(rule) - 1}.low"
    else:
        key = "NR" if document["kind"] == "last-outcome" else "low"
        rule[key], where = bad, f"rule.{key}"
    message = _error(policy_text(document))
    assert f"error: {where}: action {bad} is not in the action set" in message
    line, col = (int(x) for x in message.split(":")[1:3])
    text_line = policy_text(document).splitlines()[line - 1]
    assert text_line[col - 1:].startswith(str(bad))
