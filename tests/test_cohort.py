"""The rules across profiles: warnings among profiles given together, errors in a declared
cohort (``--cohort``), waivable with a reason; and names that must differ.

"Mrs K" is the realistic individual of docs/profiles.md: a moderate (early-moderate) person
who answers 95% of easy questions relevantly at high engagement, more than the paper's mci
user (90%). She must validate alone and beside the paper's users, and fail only where a
cohort is checked strictly.
"""

from __future__ import annotations

import copy
import json

import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st
from test_bad_input import GOOD, LINE, problems
from test_profile_properties import emit, layouts, valid_profiles

import pwdsim.sim.experiment
from pwdsim.errors import ProfileError
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import (
    check_data,
    check_file,
    check_paths,
    check_together,
    load_profile,
)
from pwdsim.profiles.yamlio import parse_yaml
from pwdsim.sim.run import profile_source, run_experiment
from pwdsim.sim.settings_file import load_settings

MRS_K = """\
# yaml-language-server: $schema=profile.schema.json
name: mrs-k
cognition: moderate
description: Mrs K, 78, early-moderate Alzheimer's dementia, lives at home with her husband
source: Estimate by her day-centre nurse from three weeks of observation
clinical:
  mmse: 19
  cdr: 1
  notes: Answers simple questions readily when engaged; open questions tire her
responses:
  high:
    easy:      {relevant: 0.95, irrelevant: 0.03}
    moderate:  {relevant: 0.8, irrelevant: 0.14}
    difficult: {relevant: 0.6, irrelevant: 0.2}
  medium:
    easy:      {relevant: 0.82, irrelevant: 0.11}
    moderate:  {relevant: 0.66, irrelevant: 0.16}
    difficult: {relevant: 0.45, irrelevant: 0.2}
  low:
    easy:      {relevant: 0.6, irrelevant: 0.15}
    moderate:  {relevant: 0.45, irrelevant: 0.17}
    difficult: {relevant: 0.25, irrelevant: 0.18}
"""
WAIVER = ("Answers yes/no questions more readily than most people at her stage, as her nurse "
          "has seen for weeks")
#: Line 12 is ``high: easy:``; 0.95 starts at column 27, 0.03 at column 45.
HIGH_EASY_RELEVANT, HIGH_EASY_IRRELEVANT = "12:27", "12:45"
COGNITION_RULES = ("cognition-relevant", "cognition-irrelevant")
PAPERS_OWN = {  # the paper's tables break its irrelevant expectation, mci against moderate
    ("moderate", "responses.low.moderate.irrelevant"),
    ("moderate", "responses.low.difficult.irrelevant"),
}


def severities(result) -> list[str]:
    """The severity of each diagnostic line printed (every line on stderr must be one)."""
    problems(result)
    return [LINE.match(text)["sev"] for text in result.stderr.splitlines()]


def lines_of(result, path) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith(f"{path}:")]


@pytest.fixture
def mrs_k(write):
    return write(MRS_K, "mrs-k.yaml")


def test_mrs_k_is_the_example_of_the_docs():
    assert f"```yaml\n{MRS_K}```" in (ROOT / "docs" / "profiles.md").read_text(encoding="utf-8")


def test_mrs_k_keeps_her_own_rules_and_validates_alone(run, mrs_k):
    report = check_file(mrs_k)
    assert report.diagnostics == [] and report.profile.cognition == "moderate"
    assert report.profile.level("high").easy.relevant == 0.95
    for flags in ((), ("--cohort",), ("--strict",), ("--cohort", "--strict")):
        result = run("validate", mrs_k, *flags)
        assert result.exit_code == 0 and result.stderr == "", flags  # no one to compare her with


def test_mrs_k_beside_the_built_in_users_gets_warnings_only(run, mrs_k):
    for args in (("--all",), tuple(builtin_profiles())):
        result = run("validate", mrs_k, *args)
        assert result.exit_code == 0, result.stderr
        assert set(severities(result)) == {"warning"}
        assert lines_of(result, mrs_k) == [
            f"{mrs_k}:{HIGH_EASY_RELEVANT}: warning: responses.high.easy.relevant: relevant rate "
            "0.95 is higher than 0.9 of mci, whose cognition is higher; the paper expects moderate "
            "to respond relevantly no more often [rule cognition-relevant]",
            f"{mrs_k}:{HIGH_EASY_IRRELEVANT}: warning: responses.high.easy.irrelevant: irrelevant "
            "rate 0.03 is lower than 0.1 of mci; the paper expects irrelevant responses to rise as "
            "cognition falls [rule cognition-irrelevant]",
        ]


def test_mrs_k_fails_only_where_a_cohort_is_checked_strictly(run, mrs_k):
    cohort = run("validate", mrs_k, "--all", "--cohort")
    assert cohort.exit_code == 1
    (error,) = [line for line in cohort.stderr.splitlines() if ": error: " in line]
    assert error.startswith(f"{mrs_k}:{HIGH_EASY_RELEVANT}: error: responses.high.easy.relevant: ")
    assert "[rule cognition-relevant; if this is intended, waive it under 'waivers:'" in error
    strict = run("validate", mrs_k, "--all", "--strict")
    assert strict.exit_code == 1 and ": error: " not in strict.stderr  # warnings, counted as errors
    status = {f["profile"]: f["status"]
              for f in json.loads(run("validate", mrs_k, "--all", "--cohort", "--json").stdout)["files"]}
    assert status == {"mrs-k": "error", "unimpaired": "ok", "mci": "ok", "moderate": "warning",
                      "severe": "ok"}


def test_the_built_in_users_are_a_cohort_with_only_the_papers_own_warnings(run):
    reports = check_paths(builtin_profiles().values(), cohort=True)
    assert not any(r.errors for r in reports)
    assert {(r.profile.name, d.where) for r in reports for d in r.warnings} == PAPERS_OWN
    assert run("validate", "--all", "--cohort").exit_code == 0
    strict = run("validate", "--all", "--cohort", "--strict")  # as before cohorts: those two fail
    assert strict.exit_code == 1 and severities(strict) == ["warning", "warning"]


def test_a_wrong_way_pair_in_a_cohort_is_an_error_at_the_offending_cell(run, write):
    higher = write(GOOD.replace("name: test", "name: ann").replace("moderate\n", "mci\n", 1))
    # ann (mci) answers difficult questions relevantly 50% of the time; bob (moderate) 55%.
    lower = write(GOOD.replace("name: test", "name: bob").replace("relevant: 0.50", "relevant: 0.55")
                  .replace("none: 0.27", "none: 0.22"))
    result = run("validate", higher, lower, "--cohort")
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"{lower}:7:27: error: responses.high.difficult.relevant: relevant rate 0.55 is higher "
        "than 0.5 of ann (mci), whose cognition is higher; the paper expects moderate to respond "
        "relevantly no more often [rule cognition-relevant; if this is intended, waive it under "
        "'waivers:' with the reason]"]
    assert run("validate", higher, lower).exit_code == 0  # given together, not a cohort


def test_waiving_a_cognition_rule_with_a_reason_reports_it_as_waived(run, write):
    waived = write(MRS_K + f"waivers:\n  cognition-relevant: {WAIVER}\n", "mrs-k.yaml")
    result = run("validate", waived, "--all", "--cohort")
    assert result.exit_code == 0, result.stderr
    assert lines_of(result, waived) == [
        f"{waived}:{HIGH_EASY_IRRELEVANT}: warning: responses.high.easy.irrelevant: irrelevant rate "
        "0.03 is lower than 0.1 of mci; the paper expects irrelevant responses to rise as cognition "
        "falls [rule cognition-irrelevant]",
        f"{waived}:24:23: waived: waivers.cognition-relevant: rule waived: {WAIVER}",
    ]
    both = write(MRS_K + f"waivers:\n  cognition-relevant: {WAIVER}\n"
                 f"  cognition-irrelevant: {WAIVER}\n", "both.yaml")
    result = run("validate", both, "--all", "--cohort", "--strict", "--json")
    assert result.exit_code == 1  # the paper's own two warnings, in moderate.yaml, still count
    (mine,) = [f for f in json.loads(result.stdout)["files"] if f["profile"] == "mrs-k"]
    assert mine["status"] == "ok"
    assert [(d["severity"], d["rule"], d["line"]) for d in mine["diagnostics"]] == [
        ("waived", "cognition-relevant", 24), ("waived", "cognition-irrelevant", 25)]
    short = write(MRS_K + "waivers:\n  cognition-relevant: better\n", "short.yaml")
    assert "too short" in run("validate", short).stderr


def _report(text: str, file: str):
    data, positions = parse_yaml(text, file)
    return check_data(data, positions, file)


def test_profiles_of_the_same_cognition_are_never_compared():
    # Mrs K against a moderate whose high engagement has 0.3 fewer relevant answers and 0.3
    # more irrelevant ones: two people at one stage may differ as much as they like.
    other = (MRS_K.replace("name: mrs-k", "name: other")
             .replace("0.95, irrelevant: 0.03", "0.65, irrelevant: 0.33")
             .replace("0.8, irrelevant: 0.14", "0.5, irrelevant: 0.44")
             .replace("0.6, irrelevant: 0.2}", "0.3, irrelevant: 0.5}"))
    assert all(cell in other for cell in ("0.65, irrelevant: 0.33", "0.5, irrelevant: 0.44",
                                          "0.3, irrelevant: 0.5}"))
    pair = [_report(MRS_K, "mrs-k.yaml"), _report(other, "other.yaml")]
    assert all(r.diagnostics == [] for r in pair)
    check_together(pair, cohort=True)
    assert [r.diagnostics for r in pair] == [[], []]


# --- every cell, and the rule as the paper states it -----------------------------------------

PAPERS_MODERATE = {  # Table IV, none left out
    "high": {"easy": (0.7, 0.2), "moderate": (0.63, 0.22), "difficult": (0.5, 0.23)},
    "medium": {"easy": (0.6, 0.21), "moderate": (0.5, 0.25), "difficult": (0.3, 0.2)},
    "low": {"easy": (0.35, 0.15), "moderate": (0.2, 0.13), "difficult": (0.08, 0.1)},
}


def _doc(name: str, cognition: str, nudge: tuple[str, str, str, float] | None = None) -> dict:
    responses = {level: {d: {"relevant": r, "irrelevant": i} for d, (r, i) in row.items()}
                 for level, row in PAPERS_MODERATE.items()}
    if nudge is not None:
        level, difficulty, outcome, by = nudge
        responses[level][difficulty][outcome] = round(responses[level][difficulty][outcome] + by, 6)
    return {"name": name, "cognition": cognition, "responses": responses}


@pytest.mark.parametrize("cohort", [False, True], ids=["together", "cohort"])
@pytest.mark.parametrize("outcome", ["relevant", "irrelevant"])
@pytest.mark.parametrize("difficulty", ["easy", "moderate", "difficult"])
@pytest.mark.parametrize("level", ["high", "medium", "low"])
def test_each_rule_is_reached_at_every_level_and_difficulty(level, difficulty, outcome, cohort):
    # Two copies of one valid profile, of cognitions mci and moderate, keep both rules; then
    # the moderate one answers a little more relevantly, or a little less irrelevantly, in one
    # cell. Exactly that cell is reported, with the rule's severity.
    by = 0.005 if outcome == "relevant" else -0.005
    emitted = emit(_doc("lower", "moderate", (level, difficulty, outcome, by)), flow_cells=True)
    higher = _report(emit(_doc("higher", "mci"), flow_cells=True).text, "higher.yaml")
    lower = _report(emitted.text, "lower.yaml")
    assert higher.diagnostics == [] and lower.diagnostics == []
    check_together([higher, lower], cohort=cohort)
    rule = f"cognition-{outcome}"
    severity = "error" if cohort and outcome == "relevant" else "warning"
    path = ("responses", level, difficulty, outcome)
    assert higher.diagnostics == []
    assert [(d.line, d.col, d.severity, d.where, d.rule) for d in lower.diagnostics] == [
        (*emitted.values[path], severity, ".".join(path), rule)]


ORDER = ("unimpaired", "mci", "moderate", "severe")


def paper_says(docs: list[dict], emitted: list, files: list[str], cohort: bool) -> list[tuple]:
    """The diagnostics the paper's rules call for, stated directly from section II.B: "with the
    same engagement level, a person with a lower cognitive capability will show a lower
    relevant response probability", and "a higher irrelevant response probability except the
    most severe PwD". Compared: each profile against each of lower capability (a larger index
    in ORDER; equal cognition is no comparison). A waived rule is one 'waived' line instead."""
    out = []
    for doc, shown, file in zip(docs, emitted, files):
        broken = []
        for other in docs:
            if not ORDER.index(doc["cognition"]) > ORDER.index(other["cognition"]):
                continue
            for level, row in doc["responses"].items():
                if level not in other["responses"]:
                    continue
                for difficulty, mine in row.items():
                    theirs = other["responses"][level][difficulty]
                    if mine["relevant"] > theirs["relevant"] + 1e-9:
                        broken.append(("cognition-relevant", level, difficulty, "relevant"))
                    if doc["cognition"] != "severe" and mine["irrelevant"] < theirs["irrelevant"] - 1e-9:
                        broken.append(("cognition-irrelevant", level, difficulty, "irrelevant"))
        waivers = doc.get("waivers", {})
        for rule, *cell in broken:
            if rule not in waivers:
                severity = "error" if cohort and rule == "cognition-relevant" else "warning"
                path = ("responses", *cell)
                out.append((file, *shown.values[path], severity, ".".join(path), rule))
        for rule in sorted({rule for rule, *_ in broken} & set(waivers)):
            out.append((file, *shown.values[("waivers", rule)], "waived", f"waivers.{rule}", rule))
    return sorted(out)


@settings(max_examples=150, deadline=None)
@given(st.lists(valid_profiles(), min_size=2, max_size=3), st.data(), st.booleans())
def test_check_together_is_the_papers_rule_on_every_cell(generated, data, cohort):
    docs, emitted, reports, files = [], [], [], []
    for k, one in enumerate(generated):
        doc = copy.deepcopy(one.doc)
        doc["name"] = f"p{k}"  # names must differ; that has its own tests
        waived = data.draw(st.lists(st.sampled_from(COGNITION_RULES), unique=True))
        if waived:
            doc["waivers"] = {**doc.get("waivers", {}), **{rule: WAIVER for rule in waived}}
        shown = emit(doc, **data.draw(layouts()))
        file = f"p{k}.yaml"
        report = _report(shown.text, file)
        assert report.diagnostics == [], shown.text
        docs.append(doc)
        emitted.append(shown)
        reports.append(report)
        files.append(file)
    check_together(reports, cohort=cohort)
    got = sorted((d.file, d.line, d.col, d.severity, d.where, d.rule)
                 for r in reports for d in r.diagnostics)
    assert got == paper_says(docs, emitted, files, cohort)


# --- the commands that simulate take Mrs K as she is -------------------------------------------


def test_commands_that_simulate_do_not_refuse_mrs_k(run, mrs_k):
    table = run("table", mrs_k, "mci", "--seeds", "2", "--quiet", "--json")
    assert table.exit_code == 0, table.stderr
    assert {row["profile"] for row in json.loads(table.stdout)["rows"]} == {"mrs-k", "mci"}
    small = ("--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "5", "--quiet")
    train = run("train", mrs_k, "-e", "high", *small, "--json")
    assert train.exit_code == 0 and json.loads(train.stdout)["profile"] == "mrs-k"
    compare = run("compare", mrs_k, "mci", "-e", "high", "--agents", "q-learning", *small, "--json")
    assert compare.exit_code == 0, compare.stderr


# --- two profiles of one name ---------------------------------------------------------------


@pytest.fixture
def twins(write):
    """Two files of one name, ``test`` (its ``name:`` on line 1, the value at column 7)."""
    return write(GOOD, "a.yaml"), write(GOOD, "b.yaml")


@pytest.fixture
def trained(monkeypatch):
    """The profiles the learners were trained on, if any."""
    calls = []
    real = pwdsim.sim.experiment.train
    monkeypatch.setattr(pwdsim.sim.experiment, "train",
                        lambda profile, *a, **k: calls.append(profile.name) or real(profile, *a, **k))
    return calls


def _refused(result, twins) -> None:
    a, b = twins
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr.splitlines() == [
        f"{b}:1:7: error: name: 'test' is also the name of {a} (line 1); give each profile its "
        "own name, or their results cannot be told apart"]


SMALL = ("--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "5", "--quiet")


@pytest.mark.parametrize("command", [
    ("table", "--seeds", "2", "--quiet"),
    ("compare", "--agents", "q-learning,random", *SMALL),
    ("compare", "--json", *SMALL),
])
def test_table_and_compare_refuse_two_profiles_of_one_name(run, twins, trained, command):
    _refused(run(command[0], *twins, *command[1:]), twins)
    assert trained == []


def test_plot_refuses_two_profiles_of_one_name(run, twins, trained, tmp_path):
    pytest.importorskip("matplotlib")
    for out in (tmp_path / "figure.png", tmp_path / "folder"):
        _refused(run("plot", *twins, "--out", out, *SMALL), twins)
        assert not out.exists() and trained == []


def test_validate_refuses_two_profiles_of_one_name(run, twins, write, tmp_path):
    a, b = twins
    result = run("validate", a, b)
    assert result.exit_code == 1
    assert lines_of(result, b) == [
        f"{b}:1:7: error: name: 'test' is also the name of {a} (line 1); give each profile its "
        "own name, or their results cannot be told apart"]
    assert lines_of(result, a) == []
    assert run("validate", tmp_path).exit_code == 1  # a folder holding both: the same
    assert run("validate", a).exit_code == 0 and run("validate", a, a).exit_code == 0  # one file


def test_one_profile_given_twice_is_refused(run, trained):
    result = run("table", "mci", "mci", "--seeds", "2", "--quiet")
    assert result.exit_code == 1 and trained == []
    assert result.stderr.endswith("error: name: the profile 'mci' is given twice; give each "
                                  "profile once\n")


def test_run_experiment_refuses_two_profiles_of_one_name(trained):
    one = load_profile("mci")
    other = one.model_copy(update={"cognition": "moderate"})
    with pytest.raises(ProfileError) as caught:
        run_experiment([profile_source(one), profile_source(other)], load_settings(None, seeds=2))
    (line,) = caught.value.lines()
    assert line.startswith("profile 2 (made in Python):")
    assert "'mci' is also the name of profile 1 (made in Python)" in line
    assert trained == []
