"""pwdsim import and show --csv: spreadsheet tables in and out, every bad cell at its row and column."""

from __future__ import annotations

from pathlib import Path

import pytest

from pwdsim.data.spreadsheet import import_table, table_csv
from pwdsim.errors import ProfileError, SettingsError
from pwdsim.profiles.builtin import builtin_profiles
from pwdsim.profiles.check import check_file, load_profile

SEMICOLON = ("\ufeffEngagement;Difficulty;Relevant;Irrelevant;None\n"
             "high;easy;70%;20%;10%\nhigh;moderate;63;22;15\nhigh;difficult;50;23;27\n"
             "low;easy;35;15;50\nlow;moderate;20;13;67\nlow;difficult;8;10;82\n")
DECIMAL_COMMA = ("engagement;difficulty;relevant;irrelevant\n"
                 "high;easy;0,7;0,2\nhigh;moderate;0,63;0,22\nhigh;difficult;0,5;0,23\n"
                 "low;easy;0,35;0,15\nlow;moderate;0,2;0,13\nlow;difficult;0,08;0,1\n")
COMMA = ("engagement,difficulty,relevant,irrelevant\n"
         "high,easy,0.7,0.2\nhigh,moderate,0.63,0.22\nhigh,difficult,0.5,0.23\n"
         "low,easy,0.35,0.15\nlow,moderate,0.2,0.13\nlow,difficult,0.08,0.1\n")


@pytest.fixture
def table(tmp_path):
    def make(text: str | bytes, name: str = "t.csv") -> Path:
        path = tmp_path / name
        path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
        return path
    return make


def test_semicolon_decimal_comma_percentage_and_comma_exports_give_one_profile(table):
    a = import_table(table(SEMICOLON, "a.csv"), "k", "moderate")
    b = import_table(table(DECIMAL_COMMA, "b.csv"), "k", "moderate")
    c = import_table(table(COMMA, "c.csv"), "k", "moderate")
    assert a.profile.responses == b.profile.responses == c.profile.responses
    assert a.text.replace("a.csv", "c.csv") == c.text
    assert a.notes == ["read the numbers as percentages and divided them by 100 (85 -> 0.85)"]
    assert b.notes == ["read decimal commas (0,7) as decimal points (0.7)"]
    assert c.notes == []
    moderate = load_profile("moderate")
    for level in ("high", "low"):
        assert c.profile.table(level) == moderate.table(level)


def _errors(path: Path) -> list[str]:
    with pytest.raises(ProfileError) as caught:
        import_table(path, "k", "moderate")
    return caught.value.lines()


@pytest.mark.parametrize("text, expected", [
    (COMMA.replace("high,moderate", "hihg,moderate"),
     "t.csv:3:1: error: engagement: 'hihg' is not an engagement (did you mean 'high'?); use one "
     "of high, medium, low (cell A3)"),
    (COMMA.replace("high,moderate", "high,hard"),
     "t.csv:3:2: error: difficulty: 'hard' is not a difficulty; use one of easy, moderate, "
     "difficult (cell B3)"),
    (COMMA.replace("0.63", "abc"),
     "t.csv:3:3: error: relevant: 'abc' is not a number nor a range such as 0.6..0.8 (cell C3)"),
    (COMMA.replace("0.63", "1.5"),
     "t.csv:3:3: error: relevant: 1.5 is out of range: a probability is from 0 to 1 (the "
     "table's other numbers are fractions; write them all as percentages or all as fractions) "
     "(cell C3)"),
    (SEMICOLON.replace(";63;", ";0,63;"),
     "t.csv:3:3: error: relevant: 0,63 looks like a fraction, but the table's other numbers are "
     "percentages; write every number the same way (cell C3)"),
    (SEMICOLON.replace("70%", "170%"),
     "t.csv:2:3: error: relevant: 170% is out of range: a probability is from 0 to 100% (cell C2)"),
    (COMMA.replace("high,moderate,0.63,0.22", "high,moderate,,0.22"),
     "t.csv:3:3: error: relevant: the relevant rate is missing (cell C3)"),
    (COMMA.replace("low,difficult", "low,moderate"),
     "t.csv:7:2: error: difficulty: low engagement, moderate is also row 6; give each cell once "
     "(cell B7)"),
    (COMMA.replace("0.63,0.22", "0,63,0.22"),
     "t.csv:3:5: error: this row has 5 cells but the header 4; with ',' between cells a decimal "
     "comma splits a number: use a decimal point, or ';' between cells (cell E3)"),
    (COMMA.replace("irrelevant\n", "irelevant\n"),
     "t.csv:1:4: error: unknown column 'irelevant' (did you mean 'irrelevant'?); the columns "
     "are engagement, difficulty, relevant, irrelevant and optionally none (cell D1)"),
    (COMMA.replace("high,difficult,0.5,0.23\n", ""),
     "t.csv:3:2: error: difficulty: high engagement has no row for difficult; give all three "
     "difficulties of each level (cell B3)"),
    (COMMA.replace("0.63", "0.75"),
     "t.csv:3:3: error: responses.high.moderate.relevant: relevant rate 0.75 is higher than 0.7 "
     "for easy questions"),
    (SEMICOLON.replace("63;22;15", "63;22;25"),
     "t.csv:3:1: error: responses.high.moderate: relevant + irrelevant + none is 110%, not 100%; "
     "none should be 15% (or leave the none cell empty and it is computed)"),  # in the table's unit
    (COMMA.replace("0.63,0.22", "0.63..0.5,0.22"),
     "t.csv:3:3: error: responses.high.moderate.relevant: the range 0.63..0.5 is reversed"),
    ("", "t.csv:1:1: error: the table is empty"),
    (b"engagement,difficulty,relevant,irrelevant\nhigh,easy,0.7,0.2\n\xff\n", "t.csv:3:1: error: "
     "is not UTF-8 text; save it as 'CSV UTF-8' from the spreadsheet"),
])
def test_every_bad_input_is_told_at_its_row_and_column(table, text, expected):
    lines = _errors(table(text))
    assert any(line.split("/")[-1].startswith(expected) for line in lines), lines


def test_a_missing_file_is_told_so(tmp_path):
    with pytest.raises(ProfileError) as caught:
        import_table(tmp_path / "nosuch.csv", "k", "moderate")
    assert caught.value.lines()[0].endswith("nosuch.csv: error: no such file; check the path")


def test_a_header_without_the_columns_is_told_which(table):
    lines = _errors(table("engagement,difficulty\nhigh,easy\n"))
    assert lines[0].endswith("t.csv:1:1: error: the header lacks the columns relevant, irrelevant")


def test_a_bad_name_or_cognition_is_told_by_option(table):
    path = table(COMMA)
    with pytest.raises(SettingsError, match="--name: 'a b' is not a valid profile name"):
        import_table(path, "a b", "moderate")
    with pytest.raises(SettingsError, match="--cognition: 'moderat' is not a cognition level "
                       r"\(did you mean 'moderate'\?\)"):
        import_table(path, "k", "moderat")


@pytest.mark.parametrize("name", [*builtin_profiles(), "ranges"])
def test_show_csv_round_trips_through_import(run, tmp_path, name, write):
    if name == "ranges":
        name = str(write("name: r\ncognition: mci\nresponses:\n  high:\n"
                         "    easy: {relevant: 0.7..0.8, irrelevant: 0.1}\n"
                         "    moderate: {relevant: 0.6..0.7, irrelevant: 0.1..0.15}\n"
                         "    difficult: {relevant: 0.5, irrelevant: 0.1}\n"))
    shown = run("show", name, "--csv")
    assert shown.exit_code == 0, shown.stderr
    csv_path = tmp_path / "table.csv"
    csv_path.write_text(shown.stdout, encoding="utf-8")
    out = tmp_path / "back.yaml"
    result = run("import", csv_path, "--name", "back", "--cognition", "mci", "--out", out)
    assert result.exit_code == 0, result.stderr
    original, back = load_profile(name), load_profile(out)
    for level in original.levels:
        assert back.table(level) == original.table(level)
        for d in ("easy", "moderate", "difficult"):
            a, b = original.level(level).rates(d), back.level(level).rates(d)
            assert (a.relevant_range, a.irrelevant_range) == (b.relevant_range, b.irrelevant_range)
    assert not check_file(out).errors
    assert "Imported from table.csv" in out.read_text()


def test_import_refuses_to_overwrite_without_force_and_writes_nothing_on_error(run, table):
    path = table(COMMA)
    out = path.parent / "k.yaml"
    out.write_text("keep me")
    result = run("import", path, "--name", "k", "--cognition", "moderate", "--out", out)
    assert result.exit_code == 1 and "already exists" in result.stderr
    assert out.read_text() == "keep me"
    bad = table(COMMA.replace("0.63", "abc"), "bad.csv")
    fresh = path.parent / "fresh.yaml"
    result = run("import", bad, "--name", "k", "--cognition", "moderate", "--out", fresh)
    assert result.exit_code == 1 and "(cell C3)" in result.stderr and not fresh.exists()
    assert run("import", path, "--name", "k", "--cognition", "moderate", "--out", out,
               "--force").exit_code == 0
    assert not check_file(out).errors


def test_table_csv_writes_ranges_as_text_and_leaves_their_none_blank(write):
    profile = load_profile(write("name: r\ncognition: mci\nresponses:\n  low:\n"
                                 "    easy: {relevant: 0.3..0.4, irrelevant: 0.1}\n"
                                 "    moderate: {relevant: 0.2, irrelevant: 0.1}\n"
                                 "    difficult: {relevant: 0.1, irrelevant: 0.1}\n"))
    assert table_csv(profile).splitlines()[1:3] == ["low,easy,0.3..0.4,0.1,",
                                                    "low,moderate,0.2,0.1,0.7"]
