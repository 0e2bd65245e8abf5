"""Property-based tests of the profile format: valid profiles pass and round-trip; each kind of
mistake gets the right diagnostic (severity, dotted path, line, message).

Profiles are generated as Python dicts that satisfy every modelling rule, then written out by a
small YAML emitter of our own that records the line and column of every key and value, so a
test knows exactly where each diagnostic must point. Block and flow style, comment headers,
key order and number spellings (``0.7``, ``.7``, ``7.0000000000000000e-01``, ``+0.7``, ``1``)
all vary.
"""

from __future__ import annotations

import copy
import math
import re
import string
from dataclasses import dataclass, field
from decimal import Decimal
from typing import Any, Callable

import pytest
from conftest import examples
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from pwdsim.errors import ProfileError
from pwdsim.profiles.check import Report, check_data, check_file, load_profile
from pwdsim.profiles.diagnostics import Diagnostic, dotted
from pwdsim.profiles.model import SUM_TOLERANCE
from pwdsim.profiles.yamlio import parse_yaml
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, ENGAGEMENT_LEVELS

SETTINGS = settings(max_examples=examples(100), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
FILE = "profile.yaml"
RULE_NAMES = ("difficulty-order", "engagement-order")
REASON = "Finds yes/no questions patronising and ignores them"


# --- a YAML emitter that knows where it put everything -----------------------------------------


class Raw(str):
    """Text written verbatim where a scalar goes (``yes``, ``1e-1``, ``70``)."""


@dataclass
class Emitted:
    """YAML text and the 1-based (line, col) of each key and value, by path tuple. For a
    block mapping the value's position is its key's (that is where pwdsim points)."""

    text: str
    keys: dict[tuple, tuple[int, int]] = field(default_factory=dict)
    values: dict[tuple, tuple[int, int]] = field(default_factory=dict)

    def line(self, *path: str) -> int:
        return self.keys[path][0]


_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
_YAML_LINE_BREAKS = "\x85\u2028\u2029\ufeff"


def _quoted(text: str) -> str:
    out = []
    for c in text:
        if c in '"\\':
            out.append("\\" + c)
        elif " " <= c <= "~" or (ord(c) >= 0xA0 and c.isprintable() and c not in _YAML_LINE_BREAKS):
            out.append(c)
        else:
            out.append(f"\\U{ord(c):08x}")
    return '"' + "".join(out) + '"'


def _scalar(value: Any, number: Callable[[float], str]) -> str:
    if isinstance(value, Raw):
        return str(value)
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return number(value)
    if _PLAIN.fullmatch(value) and value.lower() not in ("true", "false", "null"):
        return value
    return _quoted(value)


def emit(doc: dict, *, flow_cells: bool = False, number: Callable[[float], str] = repr,
         header: tuple[str, ...] = (), blank_lines: bool = False) -> Emitted:
    """``doc`` as block YAML; with ``flow_cells`` each rates cell on one line, as users/ do."""
    lines = list(header)
    out = Emitted("")

    def block(mapping: dict, path: tuple, indent: int) -> None:
        for key, value in mapping.items():
            here = (*path, key)
            prefix = " " * indent + f"{key}:"
            out.keys[here] = (len(lines) + 1, indent + 1)
            is_cell = len(here) == 3 and here[0] == "responses"
            if isinstance(value, dict) and value and not (flow_cells and is_cell):
                out.values[here] = out.keys[here]
                lines.append(prefix)
                block(value, here, indent + 2)
            elif isinstance(value, dict) and value:
                text = prefix + " " * max(1, 1 + len("difficult") - len(str(key))) + "{"
                out.values[here] = (len(lines) + 1, len(text))
                for n, (inner, inner_value) in enumerate(value.items()):
                    text += ", " if n else ""
                    out.keys[(*here, inner)] = (len(lines) + 1, len(text) + 1)
                    text += f"{inner}: "
                    out.values[(*here, inner)] = (len(lines) + 1, len(text) + 1)
                    text += _scalar(inner_value, number)
                lines.append(text + "}")
            else:
                rendered = "{}" if isinstance(value, dict) else _scalar(value, number)
                out.values[here] = (len(lines) + 1, len(prefix) + 2)
                lines.append(f"{prefix} {rendered}")
            if blank_lines and not path:
                lines.append("")

    block(doc, (), 0)
    out.text = "\n".join(lines) + "\n"
    return out


# --- valid profiles -----------------------------------------------------------------------------

UNIT = st.floats(0, 1)

NUMBER_STYLES: dict[str, Callable[[float], str]] = {
    "repr": repr,
    "exponent": lambda x: format(x, ".16e"),
    "EXPONENT": lambda x: format(x, ".16E"),
    "leading dot": lambda x: repr(x)[1:] if repr(x).startswith("0.") else repr(x),
    "plus sign": lambda x: repr(x) if x < 0 else "+" + repr(x),
    "whole numbers bare": lambda x: str(int(x)) if x in (0.0, 1.0) else repr(x),
}

CHARACTERS = st.characters(codec="utf-8", exclude_categories=("Cs",))
TEXT = st.text(CHARACTERS, max_size=40)
ALNUM = string.ascii_letters + string.digits
NAMES = st.tuples(st.sampled_from(ALNUM), st.text(ALNUM + "_.-", max_size=15)).map("".join)
REASONS = st.text(CHARACTERS, min_size=10, max_size=40) | st.just(REASON)


@dataclass
class Generated:
    doc: dict
    #: engagement level -> rows (easy, moderate, difficult) of (relevant, irrelevant, none)
    #: with ``none`` filled in.
    tables: dict[str, tuple[tuple[float, float, float], ...]]


def filled_none(relevant: float, irrelevant: float) -> float:
    return max(0.0, 1.0 - math.fsum((relevant, irrelevant)))


@st.composite
def valid_profiles(draw, min_levels: int = 1) -> Generated:
    """A profile dict that passes the schema and both single-profile rules."""
    levels = draw(st.lists(st.sampled_from(ENGAGEMENT_LEVELS), min_size=min_levels, max_size=3,
                           unique=True))
    # Numbers as a clinician writes them (0.83), or as finely as floats go (subnormals too).
    digits = draw(st.sampled_from([2, 3, None]))

    def unit(count: int) -> list[float]:
        drawn = draw(st.lists(UNIT, min_size=count, max_size=count))
        return drawn if digits is None else [round(x, digits) for x in drawn]

    # Response rates s = relevant + irrelevant on a 3x3 grid (engagement x difficulty), made
    # non-increasing along both axes: sort each row, then each column (which keeps rows sorted).
    grid = [sorted(unit(3), reverse=True) for _ in range(3)]
    for col in range(3):
        column = sorted((grid[row][col] for row in range(3)), reverse=True)
        for row in range(3):
            grid[row][col] = column[row]
    responses: dict[str, dict] = {}
    tables = {}
    for level in levels:
        s = grid[ENGAGEMENT_LEVELS.index(level)]
        cells, rows, cap = {}, [], 1.0
        for d, (difficulty, wanted) in enumerate(zip(DIFFICULTIES, unit(3))):
            relevant = min(wanted, s[d], cap)  # relevant never rises with difficulty
            cap = relevant
            irrelevant = s[d] - relevant
            cell: dict[str, Any] = {"relevant": relevant, "irrelevant": irrelevant}
            none = filled_none(relevant, irrelevant)
            if draw(st.booleans()):
                cell["none"] = none
            cells[difficulty] = cell
            rows.append((relevant, irrelevant, none))
        responses[level] = cells
        tables[level] = tuple(rows)
    top: dict[str, Any] = {
        "name": draw(NAMES),
        "cognition": draw(st.sampled_from(COGNITION_LEVELS)),
        "responses": responses,
    }
    if draw(st.booleans()):
        top["description"] = draw(TEXT)
    if draw(st.booleans()):
        top["source"] = draw(TEXT)
    if draw(st.booleans()):
        clinical = {}
        for key, strategy in (("mmse", st.integers(0, 30)), ("moca", st.integers(0, 30)),
                              ("cdr", st.sampled_from([0, 0.5, 1, 2, 3])), ("notes", TEXT)):
            if draw(st.booleans()):
                clinical[key] = draw(strategy)
        top["clinical"] = clinical
    if draw(st.booleans()):
        rules = draw(st.lists(st.sampled_from(RULE_NAMES), unique=True))
        top["waivers"] = {rule: draw(REASONS) for rule in rules}
    order = draw(st.permutations(list(top)))
    return Generated({key: top[key] for key in order}, tables)


@st.composite
def layouts(draw) -> dict[str, Any]:
    """How to write a document out: style, numbers, comments."""
    header = draw(st.lists(st.sampled_from([
        "# yaml-language-server: $schema=profile.schema.json",
        "# a comment: with a colon",
        "",
    ]), max_size=3))
    return {
        "flow_cells": draw(st.booleans()),
        "number": NUMBER_STYLES[draw(st.sampled_from(sorted(NUMBER_STYLES)))],
        "header": (*header, *draw(st.sampled_from([(), ("---",)]))),
        "blank_lines": draw(st.booleans()),
    }


def check_text(text: str) -> Report:
    """What ``pwdsim validate`` finds in ``text``: the reader's errors, or the checker's."""
    try:
        data, positions = parse_yaml(text, FILE)
    except ProfileError as exc:
        return Report(FILE, diagnostics=exc.diagnostics)
    return check_data(data, positions, FILE)


def describe(report: Report, emitted: Emitted) -> str:
    return emitted.text + "\n" + "\n".join(d.format() for d in report.diagnostics)


def the_error(report: Report, emitted: Emitted, where: str) -> Diagnostic:
    found = [d for d in report.diagnostics if d.severity == "error" and d.where == where]
    assert found, f"no error at {where}:\n{describe(report, emitted)}"
    return found[0]


def cells(doc: dict):
    """(level, difficulty, cell dict) for every cell of a profile dict."""
    for level, rows in doc["responses"].items():
        for difficulty, cell in rows.items():
            yield level, difficulty, cell


def renamed(mapping: dict, old: str, new: str) -> dict:
    return {(new if k == old else k): v for k, v in mapping.items()}


# --- valid profiles pass and round-trip -------------------------------------------------------


@settings(SETTINGS, max_examples=examples(200))
@given(valid_profiles(), layouts())
def test_valid_profiles_pass_and_round_trip(generated, layout):
    emitted = emit(generated.doc, **layout)
    report = check_text(emitted.text)
    assert report.diagnostics == [], describe(report, emitted)
    profile = report.profile
    assert profile.levels == tuple(l for l in ENGAGEMENT_LEVELS if l in generated.tables)
    for level, rows in generated.tables.items():
        table = profile.table(level)
        for (r, i, n), (got_r, got_i, got_n), difficulty in zip(rows, table, DIFFICULTIES):
            assert (got_r, got_i) == (r, i)
            given_none = generated.doc["responses"][level][difficulty].get("none")
            if given_none is not None:
                assert got_n == given_none
            else:
                assert got_n == pytest.approx(n, abs=1e-12)
            assert math.fsum((got_r, got_i, got_n)) == pytest.approx(1, abs=SUM_TOLERANCE)
    assert profile.name == generated.doc["name"]
    assert profile.description == generated.doc.get("description")
    assert profile.source == generated.doc.get("source")
    clinical = profile.clinical.model_dump(exclude_none=True) if profile.clinical else None
    assert clinical == generated.doc.get("clinical")
    assert dict(profile.waivers) == generated.doc.get("waivers", {})


@settings(max_examples=examples(30), deadline=None)
@given(valid_profiles(), layouts())
def test_check_file_and_load_profile_agree_with_check_data(tmp_path_factory, generated, layout):
    path = tmp_path_factory.mktemp("p") / "p.yaml"
    emitted = emit(generated.doc, **layout)
    path.write_text(emitted.text, encoding="utf-8")
    assert check_file(path).diagnostics == []
    assert load_profile(path) == check_text(emitted.text).profile


@pytest.mark.parametrize(("none", "ok"), [
    ("0.1", True), ("0.1000000005", True), ("0.0999999995", True),
    ("0.100000002", False), ("0.099999998", False), ("0.09999999999999998", True),
])
def test_none_must_match_within_the_tolerance(none, ok):
    text = emit({"name": "x", "cognition": "mci", "responses": {"high": {
        d: {"relevant": Raw("0.7"), "irrelevant": Raw("0.2"), "none": Raw(none)} for d in DIFFICULTIES
    }}}).text
    report = check_text(text)
    assert (report.errors == []) is ok, report.diagnostics


# --- mutations: each mistake gets the right diagnostic ----------------------------------------


def pick_cell(data, doc: dict, *, fields=("relevant", "irrelevant", "none")):
    choices = [(lvl, d, f) for lvl, d, cell in cells(doc) for f in fields if f in cell]
    return data.draw(st.sampled_from(choices))


@SETTINGS
@given(valid_profiles(), layouts(), st.data(), st.one_of(
    st.floats(min_value=1, max_value=1e300, exclude_min=True),
    st.floats(min_value=-1e300, max_value=-1e-300),
    st.integers(2, 10**6), st.integers(-10**6, -1),
))
def test_a_value_outside_0_1_is_out_of_range(generated, layout, data, value):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, name = pick_cell(data, doc)
    doc["responses"][level][difficulty][name] = value
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    path = ("responses", level, difficulty, name)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, dotted(path))
    assert (error.line, error.col) == emitted.values[path]
    assert "is out of range" in error.message
    assert ("must be at most 1" if value > 1 else "must be at least 0") in error.message
    assert ("looks like a percentage" in error.message) == (2 <= value <= 100)


@SETTINGS
@given(valid_profiles(), layouts(), st.data(),
       st.one_of(st.integers(2, 100), st.floats(2, 100).map(lambda x: round(x, 1))))
def test_a_percentage_gets_the_percentage_hint(generated, layout, data, value):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, name = pick_cell(data, doc)
    doc["responses"][level][difficulty][name] = value
    emitted = emit(doc, **layout)
    error = the_error(check_text(emitted.text), emitted, f"responses.{level}.{difficulty}.{name}")
    assert error.line == emitted.line("responses", level, difficulty, name)
    assert f"it looks like a percentage: write {value / 100:g} for {value:g}%" in error.message


@SETTINGS
@given(valid_profiles(), layouts(), st.data(), st.floats(0.01, 1), st.floats(1e-6, 1))
def test_relevant_plus_irrelevant_over_1(generated, layout, data, relevant, excess):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, _ = pick_cell(data, doc, fields=("relevant",))
    irrelevant = min(1.0, 1 - relevant + excess)
    assume(relevant + irrelevant > 1 + 1e-8)
    doc["responses"][level][difficulty] = {"relevant": relevant, "irrelevant": irrelevant}
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, f"responses.{level}.{difficulty}")
    assert error.line == emitted.line("responses", level, difficulty)
    assert "relevant + irrelevant is" in error.message and "more than 1" in error.message


@SETTINGS
@given(valid_profiles(), layouts(), st.data(), UNIT)
def test_a_none_that_does_not_make_the_sum_1(generated, layout, data, none):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, _ = pick_cell(data, doc, fields=("relevant",))
    cell = doc["responses"][level][difficulty]
    correct = 1 - Decimal(repr(cell["relevant"])) - Decimal(repr(cell["irrelevant"]))
    assume(abs(Decimal(repr(none)) - correct) > 1e-8)
    cell["none"] = none
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, f"responses.{level}.{difficulty}")
    assert error.line == emitted.line("responses", level, difficulty)
    assert "relevant + irrelevant + none is" in error.message and "not 1" in error.message
    assert "none should be" in error.message


TYPOS = {  # (where the key lives, key) -> a misspelling; did-you-mean must name the key
    "top": {"name": "nmae", "cognition": "cognitoin", "responses": "responces",
            "description": "descripton", "source": "sorce", "waivers": "waviers",
            "clinical": "clinicle"},
    "level": {"high": "hihg", "medium": "meduim", "low": "lwo"},
    "difficulty": {"easy": "eays", "moderate": "moderat", "difficult": "dificult"},
    "cell": {"relevant": "relevent", "irrelevant": "irrelevent", "none": "nnoe"},
}


@SETTINGS
@given(valid_profiles(), layouts(), st.data())
def test_a_misspelt_key_gets_did_you_mean(generated, layout, data):
    doc = copy.deepcopy(generated.doc)
    choices = [((), k) for k in doc if k in TYPOS["top"]]
    choices += [(("responses",), lvl) for lvl in doc["responses"]]
    for level, difficulty, cell in cells(doc):
        choices.append((("responses", level), difficulty))
        choices += [(("responses", level, difficulty), f) for f in cell]
    parent, key = data.draw(st.sampled_from(choices))
    typo = {0: TYPOS["top"], 1: TYPOS["level"], 2: TYPOS["difficulty"], 3: TYPOS["cell"]}[
        len(parent)][key]
    if parent:
        holder = doc
        for part in parent[:-1]:
            holder = holder[part]
        holder[parent[-1]] = renamed(holder[parent[-1]], key, typo)
    else:
        doc = renamed(doc, key, typo)
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    error = the_error(report, emitted, dotted((*parent, typo)))
    assert (error.line, error.col) == emitted.keys[(*parent, typo)]
    assert f"unknown key '{typo}' (did you mean '{key}'?)" in error.message


@settings(SETTINGS, max_examples=examples(50))
@given(valid_profiles(), layouts(), st.data())
def test_a_removed_difficulty_is_a_missing_required_key(generated, layout, data):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, _ = pick_cell(data, doc, fields=("relevant",))
    del doc["responses"][level][difficulty]
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, f"responses.{level}")
    assert (error.line, error.col) == emitted.keys[("responses", level)]
    assert error.message == f"missing required key '{difficulty}'"


@settings(SETTINGS, max_examples=examples(50))
@given(valid_profiles(), layouts(), st.data(), st.sampled_from(["extreme", "very_low", "none", "always"]))
def test_an_unknown_level(generated, layout, data, unknown):
    doc = copy.deepcopy(generated.doc)
    levels = list(doc["responses"].items())
    at = data.draw(st.integers(0, len(levels)))
    levels.insert(at, (unknown, copy.deepcopy(levels[0][1])))
    doc["responses"] = dict(levels)
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, f"responses.{unknown}")
    assert error.line == emitted.line("responses", unknown)
    assert error.message == f"unknown key '{unknown}'; allowed here: high, medium, low"


def _without_waiver(doc: dict, rule: str) -> dict:
    doc = copy.deepcopy(doc)
    waivers = {k: v for k, v in doc.pop("waivers", {}).items() if k != rule}
    if waivers:
        doc["waivers"] = waivers
    return doc


def _check_waived(doc: dict, layout: dict, rule: str, unwaived: Report) -> None:
    """With a waiver for ``rule``, its errors become one 'waived' diagnostic; others stay."""
    waived_doc = copy.deepcopy(doc)
    waived_doc["waivers"] = {**doc.get("waivers", {}), rule: REASON}
    emitted = emit(waived_doc, **layout)
    report = check_text(emitted.text)
    assert not [d for d in report.diagnostics if d.rule == rule and d.severity == "error"]
    (waived,) = [d for d in report.diagnostics if d.severity == "waived" and d.rule == rule]
    assert waived.where == f"waivers.{rule}" and waived.rule == rule
    assert waived.line == emitted.line("waivers", rule)
    assert waived.message == f"rule waived: {REASON}"
    others = lambda r: sorted((d.where, d.rule) for d in r.errors)  # noqa: E731
    assert others(report) == [x for x in others(unwaived) if x[1] != rule]


@SETTINGS
@given(valid_profiles(), layouts(), st.data())
def test_swapping_relevant_rates_breaks_difficulty_order_and_a_waiver_reports_it(
    generated, layout, data
):
    doc = _without_waiver(generated.doc, "difficulty-order")
    pairs = [
        (level, easier, harder)
        for level, rows in doc["responses"].items()
        for easier, harder in zip(DIFFICULTIES, DIFFICULTIES[1:])
        if rows[easier]["relevant"] > rows[harder]["relevant"] + 1e-6
    ]
    assume(pairs)
    level, easier, harder = data.draw(st.sampled_from(pairs))
    rows = doc["responses"][level]
    a, b = rows[easier], rows[harder]
    s_a, s_b = a["relevant"] + a["irrelevant"], b["relevant"] + b["irrelevant"]
    a["relevant"], b["relevant"] = b["relevant"], a["relevant"]
    a["irrelevant"] = max(0.0, s_a - a["relevant"])  # keep each cell's response rate
    b["irrelevant"] = max(0.0, s_b - b["relevant"])  # (or as close as it can be)
    for cell in (a, b):
        if "none" in cell:
            cell["none"] = filled_none(cell["relevant"], cell["irrelevant"])
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    path = ("responses", level, harder, "relevant")
    error = the_error(report, emitted, dotted(path))
    assert error.rule == "difficulty-order"
    assert (error.line, error.col) == emitted.values[path]
    assert f"relevant rate {b['relevant']:g} is higher than {a['relevant']:g} for {easier}" in error.message
    assert "[rule difficulty-order; if this is intended, waive it" in error.message
    assert all(d.rule in RULE_NAMES for d in report.diagnostics), describe(report, emitted)
    _check_waived(doc, layout, "difficulty-order", report)


@SETTINGS
@given(valid_profiles(min_levels=2), layouts(), st.data(), st.floats(0.001, 1))
def test_more_responses_at_lower_engagement_breaks_engagement_order(
    generated, layout, data, fraction
):
    doc = _without_waiver(generated.doc, "engagement-order")
    present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in doc["responses"]]
    at = data.draw(st.integers(0, len(present) - 2))
    more, less = present[at], present[at + 1]
    upper, cell = doc["responses"][more]["easy"], doc["responses"][less]["easy"]
    s_more = upper["relevant"] + upper["irrelevant"]
    room = 1 - s_more
    assume(room * fraction > 1e-6)
    cell["irrelevant"] = s_more + room * fraction - cell["relevant"]
    if "none" in cell:
        cell["none"] = filled_none(cell["relevant"], cell["irrelevant"])
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    error = the_error(report, emitted, f"responses.{less}.easy")
    assert error.rule == "engagement-order"
    assert error.line == emitted.line("responses", less, "easy")
    assert f"at {more} engagement; lower engagement should not bring more responses" in error.message
    _check_waived(doc, layout, "engagement-order", report)


WORDS = {word: f"the text '{word}'" for word in ("yes", "no", "on", "off", "Yes", "NO", "OFF", "y", "n")}
WORDS.update({word: f"the boolean {word.lower()}" for word in ("true", "false", "True", "FALSE")})


@SETTINGS
@given(valid_profiles(), layouts(), st.data(), st.sampled_from(sorted(WORDS)))
def test_yes_no_on_off_are_text_and_true_false_booleans_never_probabilities(
    generated, layout, data, word
):
    doc = copy.deepcopy(generated.doc)
    level, difficulty, name = pick_cell(data, doc)
    doc["responses"][level][difficulty][name] = Raw(word)
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert len(report.errors) == 1, describe(report, emitted)
    path = ("responses", level, difficulty, name)
    error = the_error(report, emitted, dotted(path))
    assert (error.line, error.col) == emitted.values[path]
    assert error.message == f"expected a number, found {WORDS[word]}"


@settings(SETTINGS, max_examples=examples(50))
@given(valid_profiles(), layouts(), st.sampled_from(["yes", "no", "on", "off", "y", "n", "Null"]))
def test_yes_and_no_as_a_name_or_description_are_text(generated, layout, word):
    doc = copy.deepcopy(generated.doc)
    doc["name"] = Raw(word) if word != "Null" else word  # "Null" is quoted by the emitter
    doc["description"] = Raw(word) if word != "Null" else word
    report = check_text(emit(doc, **layout).text)
    assert report.errors == []
    assert report.profile.name == word and report.profile.description == word


@pytest.mark.parametrize(("text", "value"), [
    ("1e-1", 0.1), ("1E-1", 0.1), ("5e-2", 0.05), ("2.5e-1", 0.25), ("1.0e+0", 1.0),
    ("1e0", 1.0), (".5", 0.5), ("+0.5", 0.5), ("0", 0.0), ("1", 1.0), ("7.5e-01", 0.75),
])
def test_exponent_and_other_number_spellings_are_read_as_numbers(text, value):
    rows = {d: {"relevant": Raw(text), "irrelevant": 0.0} for d in DIFFICULTIES}
    report = check_text(emit({"name": "x", "cognition": "mci", "responses": {"low": rows}}).text)
    assert report.diagnostics == []
    for relevant, irrelevant, none in report.profile.table("low"):
        assert (relevant, irrelevant) == (value, 0.0) and none == pytest.approx(1 - value)


# --- every single-profile rule at every cell, against the rule stated directly ----------------
#
# The mutation tests above change one cell in a chosen way. Here the cells are free: each of
# relevant, irrelevant and none takes any value at any level and difficulty, so every half of
# every rule is broken somewhere (and kept elsewhere), and the checker's verdict is compared
# with the paper's rules written out over every pair of cells. Rates are whole twentieths, so
# "higher" and "equal" are exact in the statement of the rule (the checker compares floats,
# some written out and some computed, within its tolerance).

STEPS = 20


@dataclass
class Grid:
    """A profile's cells in twentieths: (level, difficulty) -> (relevant, irrelevant)."""

    cells: dict[tuple[str, str], tuple[int, int]]

    @property
    def levels(self) -> list[str]:
        return [lvl for lvl in ENGAGEMENT_LEVELS if (lvl, "easy") in self.cells]

    def relevant(self, level: str, difficulty: str) -> int:
        return self.cells[level, difficulty][0]

    def responses(self, level: str, difficulty: str) -> int:
        return sum(self.cells[level, difficulty])

    def none(self, level: str, difficulty: str) -> int:
        return STEPS - self.responses(level, difficulty)


def _obeying(cells: dict[tuple[str, str], tuple[int, int]], levels: list[str]):
    """``cells`` changed to keep both rules: the response rates sorted down each level's row
    (harder: fewer responses, so no fewer non-responses) and then down each difficulty's column
    (lower engagement: fewer responses), which keeps the rows sorted; relevant rates capped so
    that they never rise with difficulty."""
    present = [lvl for lvl in ENGAGEMENT_LEVELS if lvl in levels]
    rows = {lvl: sorted((sum(cells[lvl, d]) for d in DIFFICULTIES), reverse=True)
            for lvl in present}
    for col in range(len(DIFFICULTIES)):
        column = sorted((rows[lvl][col] for lvl in present), reverse=True)
        for lvl, value in zip(present, column):
            rows[lvl][col] = value
    out = {}
    for lvl in present:
        cap = STEPS
        for d, s in zip(DIFFICULTIES, rows[lvl]):
            relevant = min(cells[lvl, d][0], s, cap)
            cap = relevant
            out[lvl, d] = (relevant, s - relevant)
    return out


@st.composite
def rule_grids(draw) -> Grid:
    """Any non-empty set of levels, and cells whose relevant, irrelevant and none are drawn
    freely; half the time first made to keep both rules and then 0 to 3 cells drawn again, so
    that profiles one or two cells from valid, the finest judgements, are common."""
    levels = draw(st.lists(st.sampled_from(ENGAGEMENT_LEVELS), min_size=1, max_size=3,
                           unique=True))

    def cell() -> tuple[int, int]:
        none = draw(st.integers(0, STEPS))
        relevant = draw(st.integers(0, STEPS - none))
        return relevant, STEPS - none - relevant

    cells = {(lvl, d): cell() for lvl in levels for d in DIFFICULTIES}
    if draw(st.booleans()):
        cells = _obeying(cells, levels)
        for _ in range(draw(st.integers(0, 3))):
            cells[draw(st.sampled_from(sorted(cells)))] = cell()
    return Grid(cells)


def broken_by(grid: Grid) -> set[tuple[str, str]]:
    """The paper's rules a and b stated directly, over every pair of cells: ``(part, where)``
    for each part a profile breaks, where is a level for the two halves of difficulty-order
    and a difficulty for engagement-order."""
    found = set()
    for level in grid.levels:
        for i, easier in enumerate(DIFFICULTIES):
            for harder in DIFFICULTIES[i + 1:]:
                if grid.relevant(level, harder) > grid.relevant(level, easier):
                    found.add(("difficulty-order relevant", level))
                if grid.none(level, harder) < grid.none(level, easier):
                    found.add(("difficulty-order none", level))
    for difficulty in DIFFICULTIES:
        for i, more in enumerate(grid.levels):
            for less in grid.levels[i + 1:]:
                if grid.responses(less, difficulty) > grid.responses(more, difficulty):
                    found.add(("engagement-order", difficulty))
    return found


def worse_than_an_earlier_cell(grid: Grid, part: str, level: str, difficulty: str) -> bool:
    """Whether the cell an error points at is the harder (or less engaged) cell of a pair
    that breaks ``part``: an error belongs at the cell that needs fixing, not its partner."""
    if part == "engagement-order":
        earlier = grid.levels[:grid.levels.index(level)]
        return any(grid.responses(level, difficulty) > grid.responses(m, difficulty)
                   for m in earlier)
    easier = DIFFICULTIES[:DIFFICULTIES.index(difficulty)]
    if part == "difficulty-order relevant":
        return any(grid.relevant(level, difficulty) > grid.relevant(level, e) for e in easier)
    return any(grid.none(level, difficulty) < grid.none(level, e) for e in easier)


def _part(diagnostic: Diagnostic) -> tuple[str, str, str]:
    """(part of the rule, level, difficulty) of a rule error at ``responses.LEVEL.DIFF[.x]``."""
    _, level, difficulty, *field = diagnostic.where.split(".")
    if diagnostic.rule == "engagement-order":
        return "engagement-order", level, difficulty
    assert diagnostic.rule == "difficulty-order", diagnostic
    return ("difficulty-order relevant" if field == ["relevant"] else "difficulty-order none",
            level, difficulty)


@settings(SETTINGS, max_examples=examples(150))
@given(rule_grids(), layouts(), st.data())
def test_the_rules_verdict_is_the_rules_statement_at_every_cell(tmp_path_factory, grid, layout,
                                                                data):
    write_none = data.draw(st.sets(st.sampled_from(sorted(grid.cells))), label="none written")
    waived = data.draw(st.sets(st.sampled_from(RULE_NAMES)), label="waived")
    responses: dict[str, dict] = {}
    for (level, difficulty), (relevant, irrelevant) in grid.cells.items():
        cell = {"relevant": relevant / STEPS, "irrelevant": irrelevant / STEPS}
        if (level, difficulty) in write_none:
            cell["none"] = grid.none(level, difficulty) / STEPS
        responses.setdefault(level, {})[difficulty] = cell
    doc: dict[str, Any] = {"name": "grid", "cognition": "mci", "responses": responses}
    if waived:
        doc["waivers"] = {rule: REASON for rule in sorted(waived)}
    emitted = emit(doc, **layout)
    report = check_text(emitted.text)
    assert report.profile is not None, describe(report, emitted)

    expected = broken_by(grid)

    def rule_of(part: str) -> str:
        return part.split(" ")[0]

    parts = [_part(d) for d in report.errors]
    assert {(p, where) for p, level, difficulty in parts
            for where in [difficulty if p == "engagement-order" else level]} == {
        (p, where) for p, where in expected if rule_of(p) not in waived
    }, describe(report, emitted)
    for diagnostic, (p, level, difficulty) in zip(report.errors, parts):
        assert worse_than_an_earlier_cell(grid, p, level, difficulty), diagnostic.format()
        path = ("responses", level, difficulty, *(["relevant"] if p.endswith("relevant") else []))
        assert (diagnostic.line, diagnostic.col) == emitted.values[path], diagnostic.format()
    # A waived rule is reported once, as waived, exactly when the profile breaks it.
    for rule in RULE_NAMES:
        lines = [d for d in report.diagnostics if d.severity == "waived" and d.rule == rule]
        assert len(lines) == (rule in waived and any(rule_of(p) == rule for p, _ in expected))
    # load_profile refuses exactly the profiles with an error, with the same errors.
    path = tmp_path_factory.mktemp("grid") / "grid.yaml"
    path.write_text(emitted.text, encoding="utf-8")
    if report.errors:
        with pytest.raises(ProfileError) as info:
            load_profile(path)
        assert [(d.where, d.rule) for d in info.value.diagnostics] == [
            (d.where, d.rule) for d in report.errors]
    else:
        assert load_profile(path) == report.profile


def test_strict_status_counts_warnings_as_errors():
    warning = Diagnostic(FILE, 3, 1, "warning", "responses.high.easy", "a warning")
    error = Diagnostic(FILE, 4, 1, "error", "responses.high.easy", "an error")
    waived = Diagnostic(FILE, 5, 1, "waived", "waivers.x", "rule waived: reason")
    assert Report(FILE, diagnostics=[warning]).status() == "warning"
    assert Report(FILE, diagnostics=[warning]).status(strict=True) == "error"
    assert Report(FILE, diagnostics=[waived]).status(strict=True) == "ok"
    assert Report(FILE, diagnostics=[warning, error]).status() == "error"
    assert Report(FILE, diagnostics=[]).status(strict=True) == "ok"
