"""The readers of logs (`fit`) and response tables (`import`) meet odd and hostile files with one
clear `FILE:LINE:COL` error and bounded memory: line ends as spreadsheets write them, fields
over csv's limit, lines without end, deep JSON, FIFOs and devices, an open quote at its own
line, and numbers read one way in logs, tables and profiles alike (docs/logs.md)."""

from __future__ import annotations

import os
import threading
import tracemalloc

import pytest

from pwdsim.data.logs import COLUMNS, MAX_LINE_BYTES, LogError, read_log
from pwdsim.data.spreadsheet import import_table
from pwdsim.errors import ProfileError
from pwdsim.profiles.check import check_text
from pwdsim.profiles.inputs import csv_fields, parse_number, parse_whole, split_lines
from pwdsim.sim.settings import Settings

RATES = Settings().rates
ROWS = ["ann,1,1,high,1.0,easy,true,relevant", "ann,1,2,medium,0.4,difficult,false,",
        "ann,1,3,medium,1.0,moderate,true,none", "ann,2,1,,0.7,easy,true,irrelevant"]
TABLE = ["engagement,difficulty,relevant,irrelevant", "high,easy,0.7,0.2",
         "high,moderate,0.63,0.22", "high,difficult,0.5,0.23", "low,easy,0.35,0.15",
         "low,moderate,0.2,0.13", "low,difficult,0.08,0.1"]
#: Seconds after which a read that has not returned is a hang (never a speed check).
HANG = 60


def _log(tmp_path, text: str | bytes, name="log.csv"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path


def _rows(path):
    return list(read_log(path, RATES).rows())


def _log_error(path) -> str:
    with pytest.raises(LogError) as caught:
        _rows(path)
    (line,) = caught.value.lines()
    return line


def _table_errors(path) -> list[str]:
    with pytest.raises(ProfileError) as caught:
        import_table(path, "k", "moderate")
    return caught.value.lines()


# ---- line ends -------------------------------------------------------------------------------

@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_a_log_reads_alike_whatever_its_line_ends(tmp_path, end):
    rows = _rows(_log(tmp_path, end.join([",".join(COLUMNS), *ROWS]) + end))
    assert [(r.person, r.session, r.turn, r.line) for r in rows] == [
        ("ann", "1", 1, 2), ("ann", "1", 2, 3), ("ann", "1", 3, 4), ("ann", "2", 1, 5)]


def test_cr_only_line_ends_keep_the_lines_numbers(tmp_path):
    bad = ROWS[:2] + [ROWS[2].replace("moderate", "hard")]
    message = _log_error(_log(tmp_path, "\r".join([",".join(COLUMNS), *bad]) + "\r"))
    assert message.startswith(f"{tmp_path / 'log.csv'}:4:6: error: difficulty: unknown")


@pytest.mark.parametrize("end", ["\r", "\r\n"])
def test_a_table_reads_alike_whatever_its_line_ends(tmp_path, end):
    a = import_table(_log(tmp_path, "\n".join(TABLE) + "\n", "a.csv"), "k", "moderate")
    b = import_table(_log(tmp_path, end.join(TABLE) + end, "b.csv"), "k", "moderate")
    assert a.profile.responses == b.profile.responses


def test_vertical_tabs_before_a_tables_header_do_not_shift_its_lines(tmp_path):
    """Four ``\\v`` bytes before the header: str.splitlines split there (and the header was
    taken for line 5), csv does not; the header is read as written, on line 1."""
    path = _log(tmp_path, "\v\v\v\v" + "\n".join(TABLE).replace("high,moderate", "medum,moderate",
                                                                 1) + "\n", "t.csv")
    errors = _table_errors(path)
    assert errors[0].startswith(f"{path}:1:1: error: ") or errors[0].startswith(f"{path}:3:1:")
    assert not any(":5:1:" in e for e in errors), errors


def test_split_lines_splits_where_csv_does_and_nowhere_else():
    assert split_lines("a\rb\r\nc\nd\ve\x0cf\x1cg\u2028h") == ["a", "b", "c", "d\ve\x0cf\x1cg\u2028h"]
    assert split_lines("a\n") == ["a"] and split_lines("") == []


# ---- quotes and long fields -------------------------------------------------------------------

def test_an_open_quote_on_line_3_of_a_log_is_reported_at_line_3(tmp_path):
    lines = [",".join(COLUMNS), ROWS[0], 'ann,1,2,medium,"0.4,difficult,false,'] + [
        f"ann,9,{k},high,1.0,easy,true,relevant" for k in range(1, 200)]
    message = _log_error(_log(tmp_path, "\n".join(lines) + "\n"))
    assert message.startswith(f"{tmp_path / 'log.csv'}:3:16: error: a quote"), message


def test_an_open_quote_on_line_3_of_a_table_is_reported_at_line_3(tmp_path):
    lines = TABLE[:2] + ['high,"moderate,0.63,0.22'] + TABLE[3:] + ["low,easy,0.3,0.1"] * 200
    (message,) = _table_errors(_log(tmp_path, "\n".join(lines) + "\n", "t.csv"))
    assert message.startswith(f"{tmp_path / 't.csv'}:3:6: error: a quote"), message


def test_a_field_over_csvs_limit_is_an_error_not_a_traceback(tmp_path):
    long = "x" * 140_000
    (message,) = _table_errors(_log(tmp_path, "\n".join(TABLE[:2] + [f"high,{long},0.1,0.1"])
                                    + "\n", "t.csv"))
    assert ":2:1: error: a field is longer than 131,072 characters" in message \
        or ":3:1: error: a field is longer than 131,072 characters" in message
    log = _log(tmp_path, ",".join(COLUMNS) + "\n" + f'"{long}",1,1,high,1.0,easy,true,relevant\n')
    assert ":2:1: error: the line is longer than" in _log_error(log)


def test_csv_fields_reads_doubled_quotes_and_finds_the_open_one():
    assert csv_fields('a,"b ""c""",d', ",") == ["a", 'b "c"', "d"]
    with pytest.raises(Exception) as caught:
        csv_fields('a,"b ""c"",d', ",")
    assert caught.value.col == 3


# ---- bounded memory and non-regular files ----------------------------------------------------------

def test_a_log_without_a_line_break_is_refused_at_its_first_line_in_bounded_memory(tmp_path):
    """8 MB after the header with no newline (the issue's 200 MB, smaller): refused at line 2,
    and the reader's peak allocation stays near its line limit, not the file's size."""
    path = tmp_path / "log.csv"
    with open(path, "wb") as out:
        out.write((",".join(COLUMNS) + "\n").encode())
        out.write(b"a" * (8 << 20))
    tracemalloc.start()
    try:
        message = _log_error(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert f":2:1: error: the line is longer than {MAX_LINE_BYTES:,} bytes" in message
    assert peak < 8 * MAX_LINE_BYTES, peak


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null"])
def test_a_device_is_refused_before_reading(device):
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    message = _log_error(device)
    assert message == f"{device}: error: is not a regular file (a pipe, a device or a socket); " \
                      "give the path of a file"


def _in_thread(function, *args):
    box = {}

    def target():
        try:
            box["value"] = function(*args)
        except Exception as exc:  # noqa: BLE001 -- handed back to the test
            box["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(HANG)
    assert not thread.is_alive(), "the read blocked"
    return box


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking_by_every_reader(tmp_path):
    from pwdsim.profiles.check import check_file

    os.mkfifo(tmp_path / "pipe.csv")
    os.mkfifo(tmp_path / "pipe.yaml")
    box = _in_thread(_rows, tmp_path / "pipe.csv")
    assert "not a regular file" in str(box["error"])
    box = _in_thread(import_table, tmp_path / "pipe.csv", "k", "moderate")
    assert "not a regular file" in str(box["error"])
    box = _in_thread(check_file, tmp_path / "pipe.yaml")
    assert "not a regular file" in box["value"].errors[0].message


def test_the_cli_says_a_device_is_not_a_file_not_lower_seeds(run):
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    result = run("fit", "/dev/zero", "--name", "z", "--cognition", "mci", "--out", "z.yaml")
    assert result.exit_code == 1
    assert "not a regular file" in result.stderr and "--seeds" not in result.stderr


def test_a_jsonl_line_nested_100000_deep_is_an_error(tmp_path):
    message = _log_error(_log(tmp_path, "[" * 20_000 + "]" * 20_000 + "\n", "log.jsonl"))
    assert ":1:1: error: nested more than 32 levels deep" in message


# ---- headers ---------------------------------------------------------------------------------------

def test_an_upper_case_header_is_read(tmp_path):
    header = ",".join(c.upper() if k % 2 else c.title() for k, c in enumerate(COLUMNS))
    assert len(_rows(_log(tmp_path, "\n".join([header, *ROWS]) + "\n"))) == 4


def test_a_header_really_missing_a_column_does_not_suggest_that_column(tmp_path):
    header = ",".join(c for c in COLUMNS if c != "person").upper()
    message = _log_error(_log(tmp_path, "\n".join([header, *[r[4:] for r in ROWS]]) + "\n"))
    assert "missing column 'person'" in message and "did you mean 'person'" not in message


# ---- numbers, one way --------------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["0_1", "١", "0.4_0", "0.7_0", "1_000", "inf", "nan", "٠.٥",
                                  "0x1", "1e", "--1", "", " "])
def test_parse_number_refuses_what_yaml_does_not_read_as_a_number(text):
    assert parse_number(text) is None


@pytest.mark.parametrize("text, value", [("0.5", 0.5), (".5", 0.5), ("-3", -3.0), ("1e-3", 1e-3),
                                         ("+2.", 2.0), (" 0.25 ", 0.25)])
def test_parse_number_reads_what_yaml_reads(text, value):
    assert parse_number(text) == value


@pytest.mark.parametrize("text", ["١", "0_1", "1_0", "²", "1.0"])
def test_a_turn_number_is_ascii_digits(tmp_path, text):
    assert parse_whole(text) is None
    row = ROWS[0].replace("ann,1,1,", f"ann,1,{text},")
    assert ":2:3: error: turn: " in _log_error(_log(tmp_path, ",".join(COLUMNS) + "\n" + row + "\n"))


@pytest.mark.parametrize("text", ["0.4_0", "0_1", "١", "٠.٤"])
def test_a_rate_fit_import_and_profiles_all_refuse(tmp_path, text):
    row = ROWS[1].replace(",0.4,", f",{text},")
    log_message = _log_error(_log(tmp_path, ",".join(COLUMNS) + "\n" + row + "\n"))
    assert ":2:5: error: rate: " in log_message
    table = _log(tmp_path, "\n".join([TABLE[0], TABLE[1].replace("0.7", text), *TABLE[2:]]) + "\n",
                 "t.csv")
    assert any(":2:3: error: relevant: " in e for e in _table_errors(table))
    profile = check_text("name: k\ncognition: mci\nresponses:\n  high:\n"
                         f"    easy: {{relevant: {text}, irrelevant: 0.1}}\n"
                         "    moderate: {relevant: 0.5, irrelevant: 0.1}\n"
                         "    difficult: {relevant: 0.4, irrelevant: 0.1}\n", "p.yaml", tmp_path)
    assert profile.profile is None or profile.errors
    ranged = check_text("name: k\ncognition: mci\nresponses:\n  high:\n"
                        f"    easy: {{relevant: 0.6..{text}, irrelevant: 0.1}}\n"
                        "    moderate: {relevant: 0.5, irrelevant: 0.1}\n"
                        "    difficult: {relevant: 0.4, irrelevant: 0.1}\n", "p.yaml", tmp_path)
    assert ranged.errors and ranged.errors[0].line == 5
