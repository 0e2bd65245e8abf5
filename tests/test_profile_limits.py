"""The 1 MiB limit of a profile bounds its structure too: a 1 MB list or a file of 75,000 keys is
refused after ``MAX_NODES`` nodes, in `validate` and the page's check alike, with memory that
does not grow with the file; and no command prints more than 20 messages about one input
(docs/profiles.md)."""

from __future__ import annotations

import tracemalloc

import pytest

from pwdsim.errors import PwdsimError
from pwdsim.profiles.check import check_file, check_text
from pwdsim.profiles.inputs import MAX_MESSAGES, capped
from pwdsim.profiles.yamlio import MAX_BYTES, MAX_NODES

#: A list of 349,000 items in just under 1 MiB ("1, " is 3 bytes an item).
BIG_LIST = "name: x\ncognition: mci\nlist: [" + ", ".join(["1"] * 349_000) + "]\n"
#: 75,000 keys of one line each, under 1 MiB.
MANY_KEYS = "".join(f"k{i}: 1\n" for i in range(75_000))


def _peak(function, *args):
    tracemalloc.start()
    try:
        out = function(*args)
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("text", [BIG_LIST, MANY_KEYS], ids=["one long list", "75k keys"])
def test_a_file_of_too_many_nodes_is_refused_by_validate_in_bounded_memory(tmp_path, text):
    """Under the byte limit, over the node limit: one error, where the node past the limit
    starts; the peak allocation is a few MB (it was 458 MB for the list), independent of
    the file's length past the limit."""
    assert len(text.encode()) <= MAX_BYTES
    path = tmp_path / "big.yaml"
    path.write_text(text)
    report, peak = _peak(check_file, path)
    (error,) = report.errors
    assert f"holds more than {MAX_NODES:,} keys" in error.message
    assert error.line >= 1
    assert peak < 40 << 20, f"peak {peak:,} bytes"


def test_the_pages_check_is_bounded_as_validate_is(tmp_path):
    pytest.importorskip("starlette")
    from pwdsim.serve import api

    answer, peak = _peak(api.check, tmp_path, {"path": "big.yaml", "text": BIG_LIST})
    messages = [d["message"] for f in answer["validation"]["files"] for d in f["diagnostics"]]
    assert any(f"holds more than {MAX_NODES:,}" in m for m in messages), messages
    assert answer["form"] is None
    assert peak < 40 << 20, f"peak {peak:,} bytes"


def test_a_profile_just_under_the_node_limit_is_read(tmp_path):
    """The limit refuses nothing honest: the built-in profiles hold under 200 nodes, and a
    file with a list of MAX_NODES - 100 items still parses (its schema error is another)."""
    text = ("name: x\ncognition: mci\nlist: [" + ", ".join(["1"] * (MAX_NODES - 100)) + "]\n")
    report = check_text(text, "near.yaml", tmp_path)
    assert not any("holds more than" in d.message for d in report.errors)


def test_capped_keeps_the_first_twenty_and_counts_the_rest():
    lines = [f"f:{k}:1: error: x" for k in range(75)]
    out = capped(lines)
    assert out[:MAX_MESSAGES] == lines[:MAX_MESSAGES] and len(out) == MAX_MESSAGES + 1
    assert out[-1].startswith("... and 55 more problems")
    assert capped(lines[:20]) == lines[:20]
    assert capped(lines[:21])[-1].startswith("... and 1 more problem ")


def test_validate_prints_at_most_twenty_messages_a_file(run, tmp_path):
    """A file of 300 bad keys (each an unknown key): 20 lines and a count, not 300."""
    text = "name: x\ncognition: mci\n" + "".join(f"bad{k}: 1\n" for k in range(300))
    (tmp_path / "many.yaml").write_text(text)
    result = run("validate", tmp_path / "many.yaml")
    assert result.exit_code == 1
    errors = [line for line in result.stderr.splitlines() if ": error: " in line]
    assert len(errors) == MAX_MESSAGES
    assert "more problems (fix these first" in result.stderr


def test_an_error_of_many_problems_is_capped_at_the_command_line():
    from typer.testing import CliRunner

    from pwdsim.cli.app import _reports_errors

    @_reports_errors
    def command():
        raise PwdsimError(problems=[f"x:{k}:1: error: bad" for k in range(100)])

    import typer

    app = typer.Typer()
    app.command()(command)
    result = CliRunner().invoke(app, [])
    assert result.exit_code == 1
    assert len(result.stderr.splitlines()) == MAX_MESSAGES + 1
