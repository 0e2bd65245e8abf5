"""pwdsim import at a spreadsheet's edges: a stray percentage, tabs, Excel's empty columns,
messages in the table's unit, the written file's comments, the cognition's case, waivers, and
native .xlsx/.ods workbooks (written here by openpyxl and odfpy, not by hand)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from pwdsim.data.spreadsheet import import_table
from pwdsim.errors import DependencyError, ProfileError
from pwdsim.profiles.check import check_file
from test_import import COMMA, SEMICOLON

ROWS = [["engagement", "difficulty", "relevant", "irrelevant"],
        *[line.split(",")[:2] + [float(x) for x in line.split(",")[2:]]
          for line in COMMA.splitlines()[1:]]]


@pytest.fixture
def table(tmp_path):
    def make(text: str, name: str = "t.csv") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path
    return make


def _errors(path: Path, **kwargs) -> list[str]:
    with pytest.raises(ProfileError) as caught:
        import_table(path, "k", "moderate", **kwargs)
    return [line.split("/")[-1] for line in caught.value.lines()]


def test_one_stray_percentage_in_a_table_of_fractions_is_one_error_at_its_cell(table):
    assert _errors(table(COMMA.replace("0.63,0.22", "95%,0.22"))) == [
        "t.csv:3:3: error: relevant: 95% looks like a percentage, but the table's other numbers "
        "are fractions; write 0.95 here (or every number as a percentage) (cell C3)"]


def test_one_stray_fraction_in_a_table_of_percentages_is_one_error_at_its_cell(table):
    assert _errors(table(SEMICOLON.replace("63;22;15", "0,63;22;15"))) == [
        "t.csv:3:3: error: relevant: 0,63 looks like a fraction, but the table's other numbers "
        "are percentages; write every number the same way (cell C3)"]


def test_a_tab_separated_table_is_read_as_the_comma_one(table):
    tabs = import_table(table(COMMA.replace(",", "\t"), "t.tsv"), "k", "moderate")
    assert tabs.profile.responses == import_table(table(COMMA), "k", "moderate").profile.responses


def test_a_header_of_one_cell_names_the_separator_it_was_read_with(table):
    lines = _errors(table("engagement difficulty relevant irrelevant\nhigh easy 0.7 0.2\n"))
    assert "the cells are separated by ',' here, and the header row is one cell" in lines[-1]


def test_excels_empty_trailing_columns_are_no_columns(table):
    padded = "\n".join(line + ",," for line in COMMA.splitlines()) + "\n,,,,,\n"
    assert import_table(table(padded), "k", "moderate").profile.responses == \
        import_table(table(COMMA, "c.csv"), "k", "moderate").profile.responses


def test_an_empty_heading_between_columns_is_named(table):
    lines = _errors(table(COMMA.replace("difficulty,", "difficulty,,", 1).replace(
        "easy,", "easy,,").replace("moderate,", "moderate,,").replace("difficult,", "difficult,,")))
    assert lines[0].startswith("t.csv:1:3: error: this column has no heading"), lines


def test_a_percentage_tables_rule_messages_are_in_percent(table):
    assert _errors(table(SEMICOLON.replace("63;22;15", "75;10;15"))) == [
        "t.csv:3:3: error: responses.high.moderate.relevant: relevant rate 75% is higher than "
        "70% for easy questions; a harder question should not be answered relevantly more often "
        "[rule difficulty-order; if this is intended, waive it under 'waivers:' with the reason]"]


def test_the_written_file_names_the_table_and_the_file_it_is_written_to(table):
    text = import_table(table(COMMA, "mrs-k.csv"), "mrs-k", "moderate", out="out/k-v2.yaml").text
    assert "# A pwdsim user profile, imported from mrs-k.csv." in text
    assert "#     pwdsim validate k-v2.yaml" in text and "mrs-k.yaml" not in text


def test_the_cognition_is_read_in_any_case_as_the_tables_words_are(table, run, tmp_path):
    assert import_table(table(COMMA), "k", " Moderate").profile.cognition == "moderate"
    result = run("import", str(table(COMMA)), "--name", "k", "--cognition", "SEVERE", "--out",
                 str(tmp_path / "k.yaml"))
    assert result.exit_code == 0, result.output
    assert "cognition: severe" in (tmp_path / "k.yaml").read_text()


BACKWARDS = COMMA.replace("high,easy,0.7,0.2", "high,easy,0.6,0.2").replace(
    "high,moderate,0.63,0.22", "high,moderate,0.65,0.2")  # answers harder questions better
REASON = "She answers the harder questions more readily: they interest her"


def test_a_waiver_given_to_import_is_kept_in_the_file_with_its_comment(table, run, tmp_path):
    assert any("difficulty-order" in line for line in _errors(table(BACKWARDS)))
    out = tmp_path / "k.yaml"
    result = run("import", str(table(BACKWARDS)), "--name", "k", "--cognition", "moderate",
                 "--out", str(out), "--waive", f"difficulty-order: {REASON}")
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert f'waivers:\n  difficulty-order: "{REASON}"' in text
    assert "# Rules this person knowingly breaks, each with the reason" in text
    report = check_file(out)
    assert report.errors == [] and [d.severity for d in report.diagnostics] == ["waived"]
    assert REASON in report.diagnostics[0].message


@pytest.mark.parametrize("waive, message", [
    ("difficulty-ordr: she answers harder ones", "'difficulty-ordr' is not a rule (did you mean "
     "'difficulty-order'?)"),
    ("difficulty-order", "has no reason"),
    ("difficulty-order: yes", "in at least 10 characters"),
])
def test_a_bad_waiver_is_told_in_one_line(table, run, tmp_path, waive, message):
    result = run("import", str(table(BACKWARDS)), "--name", "k", "--cognition", "moderate",
                 "--out", str(tmp_path / "k.yaml"), "--waive", waive)
    assert result.exit_code == 1 and message in result.output, result.output
    assert not (tmp_path / "k.yaml").exists()


def _xlsx(path: Path, percent: bool = False) -> Path:
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    sheet = book.active
    for row in ROWS:
        sheet.append(row)
    if percent:  # a cell formatted as 70% holds 0.7
        for cells in sheet.iter_rows(min_row=2, min_col=3):
            for cell in cells:
                cell.number_format = "0%"
    sheet.cell(row=1, column=7, value=None)
    book.save(path)
    return path


def _ods(path: Path) -> Path:
    pytest.importorskip("odf")
    from odf.opendocument import OpenDocumentSpreadsheet
    from odf.table import Table, TableCell, TableRow
    from odf.text import P

    document = OpenDocumentSpreadsheet()
    sheet = Table(name="Mrs K")
    for row in ROWS:
        line = TableRow()
        for value in row:
            if isinstance(value, float):
                cell = TableCell(valuetype="float", value=value)
            else:
                cell = TableCell(valuetype="string")
            cell.addElement(P(text=str(value)))
            line.addElement(cell)
        sheet.addElement(line)
    document.spreadsheet.addElement(sheet)
    document.save(str(path))
    return path


@pytest.mark.parametrize("write, suffix", [(_xlsx, ".xlsx"), (lambda p: _xlsx(p, True), ".xlsx"),
                                           (_ods, ".ods")])
def test_xlsx_and_ods_workbooks_import_to_the_csvs_profile(tmp_path, write, suffix):
    pytest.importorskip("python_calamine")
    book = write(tmp_path / f"mrs-k{suffix}")
    csv = tmp_path / "mrs-k.csv"
    csv.write_text(COMMA)
    a = import_table(book, "mrs-k", "moderate")
    b = import_table(csv, "mrs-k", "moderate")
    assert a.profile.responses == b.profile.responses
    assert a.text == b.text.replace("mrs-k.csv", book.name)


def test_a_workbook_without_the_reader_says_which_extra_to_install(tmp_path, monkeypatch):
    book = tmp_path / "mrs-k.xlsx"
    book.write_bytes(b"PK")  # never read: the reader is missing
    monkeypatch.setitem(sys.modules, "python_calamine", None)
    with pytest.raises(DependencyError) as caught:
        import_table(book, "k", "moderate")
    assert "needs python-calamine" in str(caught.value) and "[spreadsheet]" in str(caught.value)
    assert "\n" not in str(caught.value)


def test_a_file_that_is_not_a_workbook_is_told_so(tmp_path):
    pytest.importorskip("python_calamine")
    book = tmp_path / "mrs-k.xlsx"
    book.write_text("engagement,difficulty\n")
    (line,) = _errors(book)
    assert line.startswith("mrs-k.xlsx: error: cannot be read as a .xlsx workbook")


@pytest.mark.parametrize("block, rows, notes", [
    ("relevant\tirrelevant\n0,55\t0,2\n", [["0.55", "0.2"]], ["read decimal commas"]),
    ("55%\t20%\r\n40\t35\r\n", [["0.55", "0.2"], ["0.4", "0.35"]], ["read the numbers as perc"]),
    ("60..80\t10..20\n", [["0.6..0.8", "0.1..0.2"]], ["read the numbers as perc"]),
    ("0.5\t0.3\n95%\tabc\n", [["0.5", "0.3"], ["95%", "abc"]], ["left 95% as copied"]),
])
def test_a_pasted_block_is_read_as_import_reads_a_table(block, rows, notes):
    from pwdsim.data.spreadsheet import pasted_block

    got, said = pasted_block(block)
    assert got == rows
    assert [n[:len(p)] for n, p in zip(said, notes, strict=False)] == notes and len(said) == len(notes)
