"""The faults a new user met in a first hour of reading profiles and settings (issue 11).

Each test names the mistake a person makes and checks the exact line they are shown: where it
is (file, line, column, or none for a missing file) and what to write instead.
"""

from __future__ import annotations

import json

import pytest

import pwdsim
from pwdsim.errors import SettingsError

GOOD = """\
name: test
cognition: moderate
responses:
  high:
    easy:      {relevant: 0.7, irrelevant: 0.2}
    moderate:  {relevant: 0.63, irrelevant: 0.22}
    difficult: {relevant: 0.5, irrelevant: 0.23}
"""

TINY = ("--seeds", "2", "--epochs", "3", "--episodes-per-epoch", "5", "--quiet")


def errors(result) -> list[str]:
    """The lines a failed command printed on stderr."""
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    return result.stderr.splitlines()


# ---- a setting out of range is told its range, not that it looks like a percentage ---------


@pytest.mark.parametrize("args, line", [
    (("--epsilon", "2"), "error: --epsilon: 2 is out of range: it must be from 0 to 1"),
    (("--alpha", "5"), "error: --alpha: 5 is out of range: it must be more than 0 and at most 1"),
    (("--epsilon", "50"), "error: --epsilon: 50 is out of range: it must be from 0 to 1"),
])
def test_an_option_out_of_range_names_the_range(run, args, line):
    assert errors(run("train", "moderate", *args, "--quiet")) == [line]


def test_the_python_api_names_the_range():
    with pytest.raises(SettingsError) as caught:
        pwdsim.load_settings(alpha=5, gamma=2.0)
    assert caught.value.lines() == [
        "error: --alpha: 5 is out of range: it must be more than 0 and at most 1",
        "error: --gamma: 2 is out of range: it must be from 0 to 1",
    ]


def test_gymnasium_names_the_range():
    gymnasium = pytest.importorskip("gymnasium")
    import pwdsim.gym

    with pytest.raises(SettingsError) as caught:
        gymnasium.make(pwdsim.gym.ENV_ID, profile="moderate", engagement="high", alpha=5)
    assert caught.value.lines() == [
        "error: setting alpha: 5 is out of range: it must be more than 0 and at most 1"]


def test_an_experiment_file_names_the_range_of_each_setting(run, tmp_path):
    experiment = tmp_path / "exp.yaml"
    experiment.write_text("epsilon: 2\nrates: [0.1, 1.5]\nepochs: 0\n")
    assert errors(run("train", "moderate", "--experiment", experiment, "--quiet")) == [
        f"{experiment}:1:10: error: epsilon: 2 is out of range: it must be from 0 to 1",
        (f"{experiment}:2:14: error: rates[1]: 1.5 is out of range: it must be more than 0 and "
         "at most 1"),
        f"{experiment}:3:9: error: epochs: 0 is out of range: it must be from 1 to 1,000,000",
    ]


def test_a_hand_edited_run_record_names_the_range(run, tmp_path):
    out = tmp_path / "run"
    assert run("train", "moderate", "-e", "high", *TINY, "--out", out).exit_code == 0
    record = out / "run.json"
    text = record.read_text()
    assert '"alpha": 0.03' in text
    record.write_text(text.replace('"alpha": 0.03', '"alpha": 5'))
    assert errors(run("rerun", out, "--quiet")) == [
        f"{record}: error: settings.alpha: 5 is out of range: it must be more than 0 and at most 1"]


def test_a_profile_probability_written_as_a_percentage_keeps_its_hint(run, write):
    path = write(GOOD.replace("relevant: 0.63", "relevant: 63"))
    assert errors(run("validate", path)) == [
        (f"{path}:6:27: error: responses.high.moderate.relevant: 63 is out of range: it must be "
         "at most 1; it looks like a percentage: write 0.63 for 63%")]


# ---- numbers written the way people write them -----------------------------------------------


def test_a_decimal_comma_in_the_one_line_style_pwdsim_new_writes(run, write):
    path = write(GOOD.replace("{relevant: 0.7, irrelevant: 0.2}", "{relevant: 0,7, irrelevant: 0,25}"))
    assert errors(run("validate", path)) == [
        (f"{path}:5:27: error: responses.high.easy.relevant: expected a number, found the text "
         "'0,7'; write 0.7 with a decimal point"),
        (f"{path}:5:44: error: responses.high.easy.irrelevant: expected a number, found the text "
         "'0,25'; write 0.25 with a decimal point"),
    ]


def test_a_decimal_comma_in_the_block_style(run, write):
    text = GOOD.replace("    difficult: {relevant: 0.5, irrelevant: 0.23}\n",
                        "    difficult:\n      relevant: 0,5\n      irrelevant: 0.23\n")
    path = write(text)
    assert errors(run("validate", path)) == [
        (f"{path}:8:17: error: responses.high.difficult.relevant: expected a number, found the "
         "text '0,5'; write 0.5 with a decimal point")]


def test_a_comma_and_a_space_still_separates_entries(run, write):
    """``0, 7`` is two entries, as YAML says: only a comma between digits is a decimal comma."""
    path = write(GOOD.replace("{relevant: 0.7, irrelevant: 0.2}", "{relevant: 0, 7, irrelevant: 0.2}"))
    (line,) = errors(run("validate", path))
    assert "unknown key '7'" in line and "decimal point" not in line


@pytest.mark.parametrize("written", ['"85%"', "85%", "'85 %'"])
def test_a_percentage_written_as_text_gets_its_fraction(run, write, written):
    path = write(GOOD.replace("relevant: 0.7,", f"relevant: {written},"))
    (line,) = errors(run("validate", path))
    assert line.startswith(f"{path}:5:27: error: responses.high.easy.relevant: expected a number, "
                           "found the text ")
    assert line.endswith("; it looks like a percentage: write 0.85 for " + written.strip("'\""))


# ---- a file indented with tabs: every line in one run ----------------------------------------


def test_every_line_indented_with_a_tab_is_reported_at_once(run, write):
    lines = GOOD.splitlines()
    tabbed = lines[:3] + [line.replace("  ", "\t", 1) for line in lines[3:]]
    path = write("\n".join(tabbed) + "\n")
    found = errors(run("validate", path))
    assert found == [f"{path}:{n}:1: error: a tab character cannot indent YAML; indent with spaces"
                     for n in range(4, 8)]


def test_a_tab_after_spaces_is_reported_at_its_column(run, write):
    path = write(GOOD.replace("    moderate:", " \t  moderate:").replace("    difficult:", "  \tdifficult:"))
    found = errors(run("validate", path))
    assert [line.split(": error")[0] for line in found] == [f"{path}:6:2", f"{path}:7:3"]


# ---- a spreadsheet export is not a profile ---------------------------------------------------


@pytest.mark.parametrize("name, text, cells, line", [
    ("mrs-k.yaml", "engagement;difficulty;relevant;irrelevant\nhigh;easy;0,9;0,1\n", "';'", 1),
    ("mrs-k.csv", "engagement,difficulty,relevant,irrelevant\nhigh,easy,0.9,0.1\n", "','", 1),
    ("mrs-k.csv", 'sep=;\n"engagement";"difficulty";"relevant"\n"high";"easy";0,9\n', "';'", 2),
    ("mrs-k.yaml", "engagement\tdifficulty\trelevant\nhigh\teasy\t0.9\n", "tabs", 1),
    ("mrs-k.yaml", "engagement;difficulty;relevant;irrelevant;;\n", "';'", 1),
])
def test_a_spreadsheet_export_is_recognised(run, write, name, text, cells, line):
    path = write(text, name)
    assert errors(run("validate", path)) == [
        (f"{path}:{line}:1: error: this is a spreadsheet export (a CSV file: rows of cells "
         f"separated by {cells}), not a profile; a profile is a YAML file of 'key: value' lines: "
         "turn a response table into one with `pwdsim import TABLE --name NAME --cognition "
         "LEVEL --out NAME.yaml` (docs/data.md), or start one with `pwdsim new NAME --from "
         "moderate` and copy the numbers in")]


@pytest.mark.parametrize("text", ["42\n", "a, b\n", "just some words\n", "- a;b;c\n"])
def test_other_single_values_are_not_taken_for_spreadsheets(run, write, text):
    (line,) = errors(run("validate", write(text)))
    assert "spreadsheet" not in line and "the top level is" in line


def test_an_experiment_file_is_not_told_about_profiles(run, tmp_path):
    experiment = tmp_path / "exp.csv"
    experiment.write_text("epochs;seeds;alpha\n10;2;0,1\n")
    (line,) = errors(run("train", "moderate", "--experiment", experiment, "--quiet"))
    assert "profile" not in line and "mapping of settings" in line


# ---- a profile named without its file ending -------------------------------------------------


@pytest.mark.parametrize("command", ["validate", "show", "solve", "train"])
def test_a_name_without_yaml_suggests_the_file_beside_it(run, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mrs-k.yaml").write_text(GOOD)
    assert errors(run(command, "mrs-k")) == ["mrs-k: error: no such file; did you mean mrs-k.yaml?"]


@pytest.mark.parametrize("given, existing, meant", [
    ("mrs-k", "users/mrs-k.yaml", "users/mrs-k.yaml"),
    ("mrsk", "mrs-k.yaml", "mrs-k.yaml"),
    ("mrs-k.yaml", "mrs-k.yml", "mrs-k.yml"),
    ("Mrs-K", "mrs-k.yaml", "mrs-k.yaml"),
])
def test_the_file_meant_is_suggested(run, tmp_path, monkeypatch, given, existing, meant):
    monkeypatch.chdir(tmp_path)
    (tmp_path / existing).parent.mkdir(exist_ok=True)
    (tmp_path / existing).write_text(GOOD)
    assert errors(run("validate", given)) == [f"{given}: error: no such file; did you mean {meant}?"]


def test_a_file_and_a_close_built_in_are_both_suggested(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "moderat.yaml").write_text(GOOD)
    assert errors(run("show", "moderat")) == [
        ("moderat: error: no such file; did you mean moderat.yaml, or the built-in profile "
         "'moderate'?")]


def test_a_missing_file_has_no_line(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert errors(run("validate", "nosuch")) == [
        ("nosuch: error: no such file; check the path, or give a built-in profile name: "
         "unimpaired, mci, moderate, severe")]
    assert errors(run("show", "moderat")) == [
        ("moderat: error: no such file; check the path, or give a built-in profile name: "
         "unimpaired, mci, moderate, severe (did you mean 'moderate'?)")]
    result = run("validate", "nosuch", "--json")
    (diagnostic,) = json.loads(result.stdout)["files"][0]["diagnostics"]
    assert (diagnostic["line"], diagnostic["col"]) == (None, None)


def test_a_missing_experiment_file_is_not_told_about_profiles(run, tmp_path):
    missing = tmp_path / "nosuch.yaml"
    assert errors(run("train", "moderate", "--experiment", missing, "--quiet")) == [
        f"{missing}: error: no such file; check the path"]
