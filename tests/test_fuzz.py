"""Fuzzing ``pwdsim validate``: whatever a file holds, the command exits 0 or 1 with one
``FILE:LINE:COL: severity: ...`` line per problem, and never a traceback, a hang or a
``RecursionError``.

Inputs are random bytes, random text built from YAML's punctuation and the format's own
keys and numbers, and valid profiles with random edits: cuts and insertions of characters, and
the edits a person makes by hand (a number replaced, a line deleted or repeated, a key
renamed, an indentation changed), which keep most files YAML, so that the parser, the schema
and the rules are reached (random bytes mostly stop at the UTF-8 check). Then a few hostile
files by hand.
"""

from __future__ import annotations

import random
import re
import time
from collections import Counter

import pytest
from conftest import ROOT, examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pwdsim.cli import app
from pwdsim.errors import ProfileError
from pwdsim.profiles import yamlio
from pwdsim.profiles.check import check_data, check_file, load_profile

SETTINGS = settings(max_examples=examples(100), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

GOOD = """\
# yaml-language-server: $schema=profile.schema.json
name: fuzz
cognition: moderate
description: A profile to break
waivers:
  difficulty-order: Finds yes/no questions patronising and ignores them
clinical: {mmse: 18, cdr: 1, notes: "lives alone"}
responses:
  high:
    easy:      {relevant: 0.70, irrelevant: 0.20}
    moderate:  {relevant: 0.63, irrelevant: 0.22}
    difficult: {relevant: 0.50, irrelevant: 0.23, none: 0.27}
  low:
    easy:
      relevant: 0.35
      irrelevant: 1.5e-1
    moderate: {relevant: 0.36, irrelevant: 0.13}
    difficult: {relevant: 8e-2, irrelevant: 0.1, none: 0.82}
"""

TOKENS = [
    # YAML punctuation and structure
    ":", ": ", " ", "  ", "    ", "\n", "\r\n", "\r", "\t", "-", "- ", "[", "]", "{", "}", ",",
    "?", "? ", "|", "|-", ">", ">+", "'", '"', "#", "# c", "---", "...", "\\", "%YAML 1.2\n",
    "%TAG ! tag:x,2000:\n", "\ufeff", "\x85", "\u2028", "\x00", "\x07", "\x7f", "é", "😀",
    # anchors, aliases, tags
    "&a ", "*a", "&a [x, x]", "[*a, *a]", "!!str ", "!!int ", "!!float ", "!!binary ", "!!map ",
    "!!set ", "!!python/object:os.system ", "!local ", "!<tag:yaml.org,2002:str> ",
    # the format's keys
    "name", "cognition", "responses", "description", "source", "clinical", "waivers", "mmse",
    "moca", "cdr", "notes", "high", "medium", "low", "easy", "moderate", "difficult",
    "relevant", "irrelevant", "none", "difficulty-order", "engagement-order", "mci", "severe",
    "unimpaired",
    # numbers and words that YAML 1.1 and 1.2 read differently
    "0", "1", "0.5", ".5", "1e-1", "1E+2", "70", "-0.1", "1.0000000001", "0x1F", "0o17", "1_000",
    ".nan", ".inf", "-.inf", "1e400", "9" * 30, "yes", "no", "on", "off", "true", "False", "null",
    "~", "=", "<<",
]

YAMLISH = st.lists(
    st.one_of(
        st.sampled_from(TOKENS),
        st.integers(1, 300).map(lambda n: "[" * n),
        st.integers(1, 300).map(lambda n: "{a: " * n),
        st.integers(1, 50).map(lambda n: "- " * n),
        st.text(max_size=8),
    ),
    max_size=80,
).map("".join)


@st.composite
def edited_profiles(draw) -> str:
    """The good profile with a few random cuts, insertions and replacements."""
    text = GOOD
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(text)))
        end = min(len(text), at + draw(st.integers(0, 12)))
        text = text[:at] + draw(st.sampled_from(TOKENS) | st.just("")) + text[end:]
    return text


#: The valid profiles edited by hand below: this file's own, and the four built-in users.
SEEDS = [GOOD, *(p.read_text(encoding="utf-8") for p in sorted((ROOT / "users").glob("*.yaml")))]

#: What a number may become: other numbers in and out of range, percentages, YAML's specials,
#: and things that are not numbers.
NUMBERS = ["0", "1", "0.5", ".25", "1e-1", "2.5E-1", "70", "-0.1", "1.5", "0.999999999",
           "1.0000000001", ".nan", "-.inf", "1_0", "0x1", "yes", "null", "~", "''", "[]", "{}",
           "0.3.1", "1,5"]
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")
KEY = re.compile(r"[A-Za-z][\w-]*(?=:)")
KEYS = ["name", "cognition", "responses", "description", "source", "clinical", "waivers",
        "high", "medium", "low", "easy", "moderate", "difficult", "relevant", "irrelevant",
        "none", "difficulty-order", "engagement-order", "mmse", "hgih", "relevent"]
INDENTS = ["", " ", "  ", "   ", "    ", "      ", "\t"]
#: The edits, each as often as it is listed: the ones that keep a file YAML more often.
EDITS = ("number", "number", "numbers swapped", "numbers swapped", "delete", "repeat", "indent",
         "key", "key", "lines swapped", "character")


def edit_by_hand(text: str, choose, integer) -> str:
    """``text`` after one to four (mostly one) of the edits a person makes in an editor, each
    at a line chosen with ``choose(sequence)`` and ``integer(low, high)`` (hypothesis's draws,
    or a ``random.Random``'s): a number replaced, two numbers of a line swapped (relevant for
    irrelevant: the sums stay, the rules may break), a line deleted, a line repeated (its key
    twice), an indentation changed, a key renamed, two lines of one indentation swapped (two
    cells, or two levels' headers), a character replaced."""
    lines = text.split("\n")
    for _ in range(choose((1, 1, 1, 2, 2, 3, 4))):  # mostly one edit: each layer is reached
        if not lines:
            break
        i = integer(0, len(lines) - 1)
        kind, line = choose(EDITS), lines[i]
        if kind == "delete":
            del lines[i]
            continue
        if kind == "repeat":
            lines.insert(i, line)
            continue
        if kind == "lines swapped":
            indent = len(line) - len(line.lstrip(" "))
            j = choose([k for k, other in enumerate(lines)
                        if len(other) - len(other.lstrip(" ")) == indent])
            lines[i], lines[j] = lines[j], lines[i]
            continue
        if kind == "number" and (found := list(NUMBER.finditer(line))):
            m = choose(found)
            line = line[:m.start()] + choose(NUMBERS) + line[m.end():]
        elif kind == "numbers swapped" and len(found := list(NUMBER.finditer(line))) > 1:
            a, b = sorted(choose([(x, y) for x in found for y in found if x.start() < y.start()]),
                          key=lambda m: m.start())
            line = (line[:a.start()] + b.group() + line[a.end():b.start()] + a.group()
                    + line[b.end():])
        elif kind == "key" and (found := list(KEY.finditer(line))):
            m = choose(found)
            line = line[:m.start()] + choose(KEYS) + line[m.end():]
        elif kind == "indent":
            line = choose(INDENTS) + line.lstrip(" ")
        elif kind == "character" and line:
            at = integer(0, len(line) - 1)
            line = (line[:at] + choose([":", " ", "#", "{", "}", ",", "'", "-", "é", "\t", "0"])
                    + line[at + 1:])
        lines[i] = line
    return "\n".join(lines)


@st.composite
def profiles_edited_by_hand(draw) -> str:
    """A valid profile after ``edit_by_hand``."""
    return edit_by_hand(draw(st.sampled_from(SEEDS)),
                        lambda seq: draw(st.sampled_from(list(seq))),
                        lambda low, high: draw(st.integers(low, high)))


#: ``FILE:LINE:COL: SEVERITY: MESSAGE``, or ``FILE: SEVERITY: MESSAGE`` for the whole file.
LINE = re.compile(r"^(?P<file>.+?)(?::(?P<line>[1-9]\d*):(?P<col>[1-9]\d*))?: "
                  r"(?P<severity>error|warning|waived): (?P<message>\S.*)$")


@pytest.fixture(scope="module")
def target(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz") / "profile.yaml"


def validate(path):
    """Run ``pwdsim validate PATH`` in-process and check everything that must always hold."""
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert result.exit_code in (0, 1), (result.exit_code, result.stderr)
    severities = []
    for line in result.stderr.splitlines():
        match = LINE.match(line)
        assert match, f"not a diagnostic line: {line!r}"
        assert match["file"] == str(path)
        if match["line"] is not None:
            assert int(match["line"]) <= lines_in(path.read_bytes()), line
        severities.append(match["severity"])
    assert ("error" in severities) == (result.exit_code == 1), result.stderr
    return result


def lines_in(data: bytes) -> int:
    """How many lines a file has, counting every line break YAML knows (``\\r\\n``, ``\\r``,
    ``\\n``, NEL, LS, PS), and the empty line after a final break, where an error at the end of
    the file points."""
    text = data.decode("utf-8", errors="replace").replace("\r\n", "\n")
    return 1 + sum(text.count(c) for c in "\r\n\x85\u2028\u2029")


@settings(SETTINGS, max_examples=examples(50))  # most stop at the UTF-8 check: see below
@given(st.binary(max_size=2000))
def test_random_bytes(target, data):
    target.write_bytes(data)
    validate(target)


@SETTINGS
@given(YAMLISH)
def test_random_yaml_ish_text(target, text):
    target.write_text(text, encoding="utf-8")
    validate(target)


@SETTINGS
@given(edited_profiles())
def test_randomly_edited_profiles(target, text):
    target.write_text(text, encoding="utf-8")
    validate(target)


@settings(SETTINGS, max_examples=examples(80))
@given(profiles_edited_by_hand())
def test_profiles_edited_by_hand(target, text):
    """What ``validate`` prints holds (see ``validate``); the library agrees with it and raises
    nothing but its own error: ``check_file`` never raises, and ``load_profile`` refuses
    exactly the files with an error, with those errors."""
    target.write_text(text, encoding="utf-8")
    result = validate(target)
    report = check_file(target)
    assert bool(report.errors) == (result.exit_code == 1)
    try:
        profile = load_profile(target)
    except ProfileError as exc:
        assert [d.format() for d in exc.diagnostics] == [d.format() for d in report.errors]
    else:
        assert not report.errors and profile == report.profile


def test_the_edits_by_hand_reach_the_parser_the_schema_and_the_rules():
    """The fuzzing above is worth its time only if its inputs get past the reader: of 300
    edited files (a fixed seed), most parse as YAML, and many pass the schema so that the
    paper's rules judge them; some break each layer. (Of random bytes, about four in five stop
    at the UTF-8 check.)"""
    rng = random.Random(2024)
    reached = Counter()
    for _ in range(300):
        text = edit_by_hand(rng.choice(SEEDS), rng.choice, rng.randint)
        try:
            data, positions = yamlio.parse_yaml(text, "p.yaml")
        except ProfileError:
            reached["stops at the reader"] += 1
            continue
        report = check_data(data, positions, "p.yaml")
        if report.profile is None:
            reached["stops at the schema"] += 1
        else:
            reached["rules error" if report.errors else "valid"] += 1
    assert reached["stops at the reader"] < 150, reached
    assert reached["stops at the schema"] > 60 and reached["valid"] > 40, reached
    assert reached["rules error"] > 5, reached


def test_the_unedited_profile_is_valid(target):
    target.write_text(GOOD, encoding="utf-8")
    result = validate(target)
    assert result.exit_code == 0
    assert [line.split(": ")[1] for line in result.stderr.splitlines()] == ["waived"]


# --- hostile files by hand ----------------------------------------------------------------------

def only_error(result) -> tuple[int | None, int | None, str]:
    (line,) = result.stderr.splitlines()
    match = LINE.match(line)
    assert match and match["severity"] == "error", line
    if match["line"] is None:  # the file as a whole: it has no line
        return None, None, match["message"]
    return int(match["line"]), int(match["col"]), match["message"]


def test_billion_laughs_is_refused_at_its_first_anchor_without_expanding(tmp_path):
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    bomb = "\n".join(lines) + "\n"
    assert len(bomb.encode()) < 400  # expanded, it would be 9**9 strings: gigabytes
    path = tmp_path / "bomb.yaml"
    path.write_text(bomb)
    started = time.perf_counter()
    result = validate(path)
    assert time.perf_counter() - started < 5  # a generous bound; expanding would never finish
    line, col, message = only_error(result)
    assert (line, col) == (1, 4)
    assert "anchors (&name) and aliases (*name) are not supported" in message


def test_an_alias_alone_is_refused_with_its_line(tmp_path):
    path = tmp_path / "alias.yaml"
    path.write_text("name: x\ncognition: *c\n")
    line, col, message = only_error(validate(path))
    assert (line, col) == (2, 12) and "aliases" in message


@pytest.mark.parametrize("nesting", [
    lambda n: "a: " + "[" * n + "1" + "]" * n,
    lambda n: "a: " + "{a: " * n + "1" + "}" * n,
    lambda n: "- " * n + "1",  # block lists, each inside the one before
    lambda n: "[" * n,  # never closed
], ids=["flow lists", "flow mappings", "block lists", "unclosed"])
def test_ten_thousand_levels_of_nesting_are_a_clear_error(tmp_path, nesting):
    path = tmp_path / "deep.yaml"
    path.write_text(nesting(10_000) + "\n")
    line, col, message = only_error(validate(path))
    assert line == 1 and col > yamlio.MAX_DEPTH
    assert message.startswith(f"nested more than {yamlio.MAX_DEPTH} levels deep")


def test_a_file_just_over_the_size_limit_is_refused_unparsed(tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    # Valid YAML, one byte too many: refused by its size alone, never parsed.
    path.write_text("a: [" + "0," * ((yamlio.MAX_BYTES - 6) // 2) + "0]\n")
    assert path.stat().st_size == yamlio.MAX_BYTES + 1

    def never(*args, **kwargs):
        raise AssertionError("the file was parsed")

    monkeypatch.setattr(yamlio, "parse_yaml", never)
    monkeypatch.setattr(yamlio._Loader, "__init__", never)
    line, col, message = only_error(validate(path))
    assert (line, col) == (None, None)
    assert f"{yamlio.MAX_BYTES:,} bytes" in message


def test_a_file_of_exactly_the_size_limit_is_read(tmp_path):
    path = tmp_path / "limit.yaml"
    body = GOOD + "#"
    path.write_text(body + "x" * (yamlio.MAX_BYTES - len(body.encode()) - 1) + "\n")
    assert path.stat().st_size == yamlio.MAX_BYTES
    assert validate(path).exit_code == 0


def test_a_key_with_a_line_break_is_reported_on_one_line(tmp_path):
    path = tmp_path / "newline.yaml"
    path.write_text('name: x\ncognition: mci\nresponses: {"hi\\ngh": 1, "\\u2028": 2}\n')
    result = validate(path)
    assert result.exit_code == 1
    assert "unknown key 'hi\\ngh' (did you mean 'high'?)" in result.stderr
    assert "unknown key '\\u2028'" in result.stderr


def test_a_huge_key_is_cut_short_in_messages(tmp_path):
    path = tmp_path / "huge-key.yaml"
    path.write_text("name: x\ncognition: mci\nresponses:\n  ? " + "h" * 100_000 + "\n  : 1\n")
    line, col, message = only_error(validate(path))
    assert (line, col) == (4, 5)
    assert message.startswith("responses.hhh") and "...: unknown key 'hhh" in message
    assert len(message) < 300


def test_a_key_like_an_emoji_code_is_printed_as_written(tmp_path):
    path = tmp_path / "emoji.yaml"
    path.write_text('name: x\ncognition: mci\nresponses: {":smile:": 1}\n')
    assert "unknown key ':smile:'" in validate(path).stderr


def test_a_path_that_looks_like_rich_markup_is_no_crash(tmp_path):
    (tmp_path / "[").mkdir()
    path = tmp_path / "[" / "x].yaml"
    path.write_text("name: x\n")
    validate(path)
