"""Every kind of bad input named in the format's issue: a clear line on stderr, exit status 1.

Each case checks the exit status and the line (and column where it is meaningful) reported.
"""

from __future__ import annotations

import builtins
import io
import json
import os
import re
from pathlib import Path

import pytest

from pwdsim.profiles import yamlio

GOOD = """\
name: test
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.70, irrelevant: 0.20}
    moderate:  {relevant: 0.63, irrelevant: 0.22}
    difficult: {relevant: 0.50, irrelevant: 0.23, none: 0.27}
"""

LINE = re.compile(r"^(?P<file>.+?)(?::(?P<line>\d+):(?P<col>\d+))?: (?P<sev>error|warning|waived): "
                  r"(?P<rest>.*)$")


def problems(result):
    """The diagnostics a run printed on stderr, parsed: [(line, col, rest)]; line and col are
    None for a problem of the whole file (``FILE: error: ...``), which has no line."""
    out = []
    for text in result.stderr.splitlines():
        match = LINE.match(text)
        assert match, f"not a diagnostic line: {text!r}"
        line, col = (int(match["line"]), int(match["col"])) if match["line"] else (None, None)
        out.append((line, col, match["rest"]))
    return out


def only_problem(run, path):
    result = run("validate", path)
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    found = problems(result)
    assert len(found) == 1, found
    return found[0]


def test_the_good_file_is_good(run, write):
    result = run("validate", write(GOOD))
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""


def test_yaml_syntax_error_names_its_line(run, write):
    line, _, message = only_problem(run, write(GOOD.replace("{relevant: 0.63,", "{relevant: 0.63")))
    assert line in (6, 7) and "YAML syntax error" in message


def test_tab_indentation(run, write):
    line, col, message = only_problem(run, write(GOOD.replace("  high:\n    easy", "  high:\n\teasy")))
    assert (line, col) == (5, 1)
    assert "tab character" in message and "spaces" in message


def test_duplicate_key_names_both_lines(run, write):
    text = GOOD + "  high:\n    easy: {relevant: 0.1, irrelevant: 0.1}\n"
    line, col, message = only_problem(run, write(text))
    assert (line, col) == (8, 3)
    assert "duplicate key 'high'" in message and "line 4" in message


def test_anchors_and_aliases_are_refused_without_expanding(run, write):
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n"
        for i in range(9)
    )
    line, col, message = only_problem(run, write(bomb))
    assert (line, col) == (1, 4) and "anchors" in message and "aliases" in message


@pytest.mark.parametrize("word", ["yes", "no", "on", "off", "Yes", "NO", "y", "n"])
def test_yaml_1_1_booleans_never_become_probabilities(run, write, word):
    line, col, message = only_problem(run, write(GOOD.replace("relevant: 0.63", f"relevant: {word}")))
    assert (line, col) == (6, 27)
    assert f"found the text '{word}'" in message


@pytest.mark.parametrize("text, value", [("1e-1", 0.1), ("8e-2", 0.08), ("5E-1", 0.5), ("+.5", 0.5)])
def test_exponent_numbers_are_numbers(text, value):
    data, _ = yamlio.parse_yaml(f"x: {text}\n", "f.yaml")
    assert data["x"] == value and isinstance(data["x"], float)


def test_python_tags_are_never_executed(run, write, tmp_path):
    marker = tmp_path / "executed"
    text = GOOD.replace("name: test", f"name: !!python/object/apply:os.system ['touch {marker}']")
    line, col, message = only_problem(run, write(text))
    assert (line, col) == (1, 7) and "tag" in message
    assert not marker.exists()


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", ".NaN"])
def test_nan_and_infinity(run, write, value):
    line, col, message = only_problem(run, write(GOOD.replace("relevant: 0.63", f"relevant: {value}")))
    assert (line, col) == (6, 27)
    assert "finite number" in message or "out of range" in message


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n"])
def test_empty_file(run, write, text):
    line, col, message = only_problem(run, write(text))
    assert (line, col) == (1, 1) and "empty" in message


@pytest.mark.parametrize("text, kind", [("- a\n- b\n", "a list"), ("42\n", "a single value"),
                                        ("just text\n", "a single value")])
def test_top_level_must_be_a_mapping(run, write, text, kind):
    line, _, message = only_problem(run, write(text))
    assert line == 1 and kind in message and "mapping" in message


def test_non_utf8_names_the_line(run, write):
    raw = GOOD.encode().replace(b"difficult: {", b"difficult: {\xff")
    line, col, message = only_problem(run, write(raw))
    assert (line, col) == (7, 17) and "UTF-8" in message


def test_binary_content(run, write):
    line, _, message = only_problem(run, write(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"))
    assert line == 3 and "binary" in message  # the NUL byte is on the third line


def test_control_character(run, write):
    line, col, message = only_problem(run, write("name: te\x07st\n"))
    assert (line, col) == (1, 9) and "control character" in message


def test_very_deep_nesting_is_an_error_not_a_crash(run, write):
    line, _, message = only_problem(run, write("x: " + "[" * 5000 + "]" * 5000 + "\n"))
    assert line == 1 and "nested more than" in message


def test_files_over_the_size_limit_are_refused_unread(run, write, monkeypatch):
    path = write("# " + "x" * yamlio.MAX_BYTES + "\n")
    opened = []  # every opening of the file, by any of Python's ways to open one

    def watch(real):
        def opening(file, *args, **kwargs):
            if isinstance(file, str | os.PathLike) and Path(file).resolve() == path.resolve():
                opened.append(real.__name__)
            return real(file, *args, **kwargs)
        return opening

    monkeypatch.setattr(io, "open", watch(io.open))  # Path.open calls io.open
    monkeypatch.setattr(builtins, "open", watch(builtins.open))
    monkeypatch.setattr(os, "open", watch(os.open))
    line, _, message = only_problem(run, path)
    assert line is None and "bytes" in message and f"{yamlio.MAX_BYTES:,}" in message
    assert opened == [], "the file was opened although its size alone refuses it"


def test_a_missing_path(run, tmp_path):
    line, _, message = only_problem(run, tmp_path / "nowhere.yaml")
    assert line is None and "no such file" in message


def test_an_unknown_name_lists_the_built_ins(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _, _, message = only_problem(run, "moderat")
    assert "unimpaired, mci, moderate, severe" in message


def test_a_folder_is_validated_file_by_file(run, write, tmp_path):
    write(GOOD, "a.yaml")
    write(GOOD.replace("0.63", "63"), "b.yml")
    write("not a profile: [", "c.yaml")
    (tmp_path / "notes.txt").write_text("ignored")
    result = run("validate", tmp_path, "--json")
    assert result.exit_code == 1
    files = {re.match(r"(.+?):\d", line)[1].rsplit("/", 1)[-1] for line in result.stderr.splitlines()}
    assert files == {"b.yml", "c.yaml"}
    status = {Path(f["file"]).name: f["status"] for f in json.loads(result.stdout)["files"]}
    assert status == {"a.yaml": "ok", "b.yml": "error", "c.yaml": "error"}


def test_a_folder_without_profiles(run, tmp_path):
    result = run("validate", tmp_path)
    assert result.exit_code == 1 and "no *.yaml" in result.stderr


def test_every_problem_in_a_file_is_reported_at_once(run, write):
    text = """\
name: two problems
cognition: moderat
responses:
  hgh:
    easy: {relevant: 0.7, irrelevant: 0.2}
"""
    result = run("validate", write(text))
    assert result.exit_code == 1
    found = problems(result)
    assert [(line, col) for line, col, _ in found] == [(1, 7), (2, 12), (4, 3)]
    assert "did you mean 'moderate'" in found[1][2]
    assert "did you mean 'high'" in found[2][2]


def test_messages_never_render_large_input(run, write):
    huge = "x" * 100_000
    line, _, message = only_problem(run, write(GOOD.replace("relevant: 0.63", f"relevant: {huge}")))
    assert line == 6 and len(message) < 300


def test_a_name_too_long_for_the_system_is_one_line(run):
    line, _, message = only_problem(run, "a" * 300)
    assert line is None and "too long" in message.lower()


class Waited(Exception):
    """Raised by the test's alarm: the code under test waited (on a named pipe's writer)."""


def test_a_named_pipe_is_refused_not_waited_on(run, tmp_path):
    import os
    import signal

    pipe = tmp_path / "pipe.yaml"
    os.mkfifo(pipe)

    def waited(signum, frame):
        raise Waited("validate opened the named pipe and waited for a writer")

    previous = signal.signal(signal.SIGALRM, waited)
    signal.alarm(60)  # a regression fails here instead of hanging: nothing ever writes the pipe
    try:
        line, _, message = only_problem(run, pipe)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert line is None and "not a regular file" in message


def test_an_unforeseen_os_error_is_one_line_exit_1(run, monkeypatch):
    import pwdsim.profiles.schema

    def full(*_):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pwdsim.profiles.schema, "profile_schema_text", full)
    result = run("schema")
    assert result.exit_code == 1 and result.stderr == "error: No space left on device\n"
