"""Session logs: the format read and written, every bad log's error with its line and column,
a log of a million rows read in bounded memory, and logs simulated from a profile."""

from __future__ import annotations

import json
import tracemalloc

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pwdsim.data.counts import count_rows
from pwdsim.data.logs import COLUMNS, LogError, LogRow, log_text, read_log
from pwdsim.data.simulate import simulate_log, simulated_log
from pwdsim.profiles.check import load_profile
from pwdsim.sim.settings import Settings

RATES = Settings().rates
HEADER = ",".join(COLUMNS)
GOOD = [
    "ann,1,1,high,1.0,easy,true,relevant",
    "ann,1,2,medium,0.4,difficult,false,",
    "ann,1,3,medium,1.0,moderate,true,none",
    "ann,2,1,,0.7,easy,true,irrelevant",
]


def rows_of(path):
    return list(read_log(path, RATES).rows())


def error_of(path) -> str:
    with pytest.raises(LogError) as caught:
        rows_of(path)
    return caught.value.lines()[0]


def test_a_good_log_is_read_row_by_row(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([HEADER, *GOOD]) + "\n")
    rows = rows_of(path)
    assert rows[0] == LogRow("ann", "1", 1, "high", 1.0, "easy", True, "relevant", 2)
    assert rows[1].response is None and not rows[1].followed_up and rows[1].rate == 0.4
    assert rows[3].engagement is None and rows[3].session == "2" and rows[3].line == 5


@pytest.mark.parametrize(("row", "line_col", "words"), [
    ("ann,1,3,high,1.0,easy,true,yes", ":4:8:", "unknown response 'yes'"),
    ("ann,1,3,high,0.5,easy,true,none", ":4:5:", "rate 0.5 is not in the action set"),
    ("ann,1,4,high,1.0,easy,true,none", ":4:3:", "turn 4 out of order: turn 3 was expected"),
    ("ann,1,2,high,1.0,easy,true,none", ":4:3:", "turn 2 out of order: turn 3 was expected"),
    ("ann,1,3,hihg,1.0,easy,true,none", ":4:4:", "did you mean 'high'?"),
    ("ann,1,3,high,1.0,hard,true,none", ":4:6:", "unknown difficulty 'hard'"),
    ("ann,1,3,high,1.0,easy,maybe,none", ":4:7:", "not true or false"),
    ("ann,1,3,high,1.0,easy,true,", ":4:8:", "followed up but no response"),
    ("ann,1,3,high,1.0,easy,false,none", ":4:8:", "after no follow-up"),
    ("ann,1,x,high,1.0,easy,true,none", ":4:3:", "not a turn number"),
    ("ann,1,3,high,fast,easy,true,none", ":4:5:", "not a follow-up rate"),
    ("ann,1,3,high", ":4:5:", "the row has 4 fields"),
    ("ann,1,3,high,1.0,easy,true", ":4:8:", "the row has 7 fields, the header 8"),
    ("ann,2,0,high,1.0,easy,true,none", ":4:3:", "turn 0: number a session's turns from 1"),
    ("ann,2,2,high,1.0,easy,true,none", ":4:3:", "turn 1 was expected at a session's first"),
])
def test_every_bad_row_names_its_line_and_column(tmp_path, row, line_col, words):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([HEADER, *GOOD[:2], row]) + "\n")
    message = error_of(path)
    assert message.startswith(f"{path}{line_col} error: ") and words in message, message


def test_a_session_split_apart_is_a_turn_out_of_order(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([HEADER, GOOD[0], "bob,1,1,high,1.0,easy,true,none",
                               "ann,1,2,high,1.0,easy,true,none"]) + "\n")
    assert ":4:3: error: turn: turn 2 out of order" in error_of(path)


def test_a_missing_column_is_named(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("person,session,turn,engagement,rate,dificulty,followed_up,response\n")
    message = error_of(path)
    assert message.startswith(f"{path}:1:1: error: missing column 'difficulty'")
    assert "did you mean 'difficulty'?" in message


def test_a_file_that_is_not_utf8_is_told_where(tmp_path):
    path = tmp_path / "log.csv"
    path.write_bytes(("\n".join([HEADER, *GOOD[:2]]) + "\n").encode()
                     + "ann,1,3,high,1.0,easy,true,none # é\n".encode("latin-1"))
    message = error_of(path)
    assert message.startswith(f"{path}:4:35: error: the file is not UTF-8 text"), message


def test_a_spreadsheet_export_is_read_bom_semicolons_and_all(tmp_path):
    plain, excel = tmp_path / "plain.csv", tmp_path / "excel.csv"
    plain.write_text("\n".join([HEADER, *GOOD]) + "\n")
    lines = [HEADER + ",comment", *(g + ",seen" for g in GOOD)]
    excel.write_bytes(b"\xef\xbb\xbf" + "\r\n".join(x.replace(",", ";") for x in lines).encode())
    reader = read_log(excel, RATES)
    assert [r[:8] for r in reader.rows()] == [r[:8] for r in rows_of(plain)]
    assert reader.notes == ["columns separated by ';' (a spreadsheet's export)",
                            "ignored the columns comment"]


def test_an_empty_log_and_a_missing_file(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert "the log is empty" in error_of(empty)
    assert "no such file" in error_of(tmp_path / "nosuch.csv")


def test_json_lines_are_read_and_checked(tmp_path):
    path = tmp_path / "log.jsonl"
    records = [dict(zip(COLUMNS, g.split(","), strict=True)) for g in GOOD[:2]]
    records[1]["followed_up"] = False
    records[1]["response"] = None
    path.write_text("\n".join(json.dumps(r) for r in records) + "\n")
    assert [r[:8] for r in rows_of(path)] == [
        ("ann", "1", 1, "high", 1.0, "easy", True, "relevant"),
        ("ann", "1", 2, "medium", 0.4, "difficult", False, None)]
    path.write_text(json.dumps(records[0]) + "\n" + json.dumps({**records[1], "turn": 3}) + "\n")
    assert ":2:1: error: turn: turn 3 out of order" in error_of(path)
    path.write_text(json.dumps(records[0]) + "\n{oops\n")
    assert ":2:2: error: not a JSON object" in error_of(path)


def test_the_cli_reports_a_bad_log_in_one_line_and_exits_1(run, tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([HEADER, GOOD[0], "ann,1,2,high,1.0,easy,true,yes"]) + "\n")
    result = run("fit", path, "--name", "k", "--cognition", "moderate", "--out",
                 tmp_path / "k.yaml")
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [
        (f"{path}:3:8: error: response: unknown response 'yes'; use relevant, irrelevant, "
         "none, or leave it blank when there was no follow-up")]
    assert not (tmp_path / "k.yaml").exists()


ROW = st.builds(
    lambda person, engagement, rate, difficulty, response: LogRow(
        person, "s", 1, engagement, rate, difficulty, response is not None, response),
    st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc", "Zs", "Zl", "Zp")),
            min_size=1, max_size=6),
    st.sampled_from([None, "high", "medium", "low"]), st.sampled_from(RATES),
    st.sampled_from(["easy", "moderate", "difficult"]),
    st.sampled_from([None, "relevant", "irrelevant", "none"]))


@given(st.lists(ROW, min_size=1, max_size=5, unique_by=lambda r: r.person),
       st.sampled_from(["csv", "jsonl"]))
def test_the_writer_and_the_reader_agree(tmp_path_factory, rows, fmt):
    path = tmp_path_factory.mktemp("w") / f"log.{fmt}"
    path.write_text(log_text(rows, fmt), encoding="utf-8")
    assert [r[:8] for r in rows_of(path)] == [r[:8] for r in rows]


def _big_log(path, sessions: int, turns: int = 20) -> None:
    responses, difficulties = ("relevant", "irrelevant", "none"), ("easy", "moderate", "difficult")
    with open(path, "w") as out:
        out.write(HEADER + "\n")
        for s in range(sessions):
            out.writelines(f"p,{s},{t},high,1.0,{difficulties[t % 3]},true,"
                           f"{responses[(s + t) % 3]}\n" for t in range(1, turns + 1))


def _peak(path) -> tuple[int, int]:
    tracemalloc.start()
    try:
        counts = count_rows(read_log(path, RATES).rows())
        return tracemalloc.get_traced_memory()[1], counts.rows
    finally:
        tracemalloc.stop()


def test_a_long_log_is_read_in_bounded_memory(tmp_path):
    # The reader holds one row: its peak allocation must not grow with the log. Measured
    # with tracemalloc (not time) at 5,000 and 50,000 rows; a reader that kept the rows
    # would need > 100 bytes a row, i.e. > 4.5 MB more for the larger log. Tracing slows
    # Python about tenfold; the untraced read of a million rows is in docs/data.md.
    small, large = tmp_path / "small.csv", tmp_path / "large.csv"
    _big_log(small, 250)
    _big_log(large, 2_500)
    (peak_small, n_small), (peak_large, n_large) = _peak(small), _peak(large)
    assert (n_small, n_large) == (5_000, 50_000)
    assert peak_large < peak_small + 200_000, (peak_small, peak_large)
    assert peak_large < large.stat().st_size / 10


def test_a_million_rows_are_counted(tmp_path):
    path = tmp_path / "million.csv"
    _big_log(path, 50_000)
    counts = count_rows(read_log(path, RATES).rows())
    assert (counts.rows, counts.sessions, dict(counts.lengths)) == (1_000_000, 50_000, {20: 50_000})
    assert counts.responses.sum() == 1_000_000


# ---- simulated logs ------------------------------------------------------------------------


@pytest.mark.parametrize("profile", ["moderate", "users/sessions/moderate-sessions.yaml"])
def test_a_simulated_log_is_a_valid_log_and_depends_only_on_the_seed(tmp_path, profile):
    loaded = load_profile(profile)
    text, n = simulated_log(loaded, Settings(seed=5), 30)
    assert text == simulated_log(loaded, Settings(seed=5), 30)[0]
    assert text != simulated_log(loaded, Settings(seed=6), 30)[0]
    path = tmp_path / "log.csv"
    path.write_text(text)
    rows = rows_of(path)
    assert len(rows) == n == 30 * (1 if loaded.dynamics is None else loaded.dynamics.turns)
    assert {r.engagement for r in rows} <= set(loaded.levels)
    assert all((r.response is None) == (not r.followed_up) for r in rows)


def test_a_constant_policy_asks_only_its_action():
    rows = list(simulate_log(load_profile("moderate"), Settings(), 200, "[0.4, E]"))
    assert {(r.rate, r.difficulty) for r in rows} == {(0.4, "easy")}
    followed = sum(r.followed_up for r in rows)
    # Binomial(200, 0.4): mean 80, sd 6.9; 5 sd either side.
    assert 45 < followed < 115


def test_the_optimal_policy_asks_the_solved_action_at_each_level():
    from pwdsim.sim.exact.solve import solve

    profile, settings = load_profile("moderate"), Settings()
    best = {s.engagement: s.actions[s.optimal[0]] for s in solve(profile, settings)}
    rows = list(simulate_log(profile, settings, 300, "optimal"))
    assert all((r.rate, r.difficulty) == best[r.engagement] for r in rows)


def test_the_simulate_command_writes_csv_and_json_lines(run, tmp_path):
    for name in ("log.csv", "log.jsonl"):
        result = run("simulate", "moderate", "--sessions", "40", "--seed", "2", "--out",
                     tmp_path / name)
        assert result.exit_code == 0, result.output
        assert "40 rows, 40 sessions of moderate under random" in result.stderr
    assert [r[:8] for r in rows_of(tmp_path / "log.csv")] == [
        r[:8] for r in rows_of(tmp_path / "log.jsonl")]
    again = run("simulate", "moderate", "--sessions", "4", "--out", tmp_path / "log.csv")
    assert again.exit_code == 2 and "already exists" in again.stderr
    bad = run("simulate", "moderate", "--sessions", "4", "--policy", "oracle", "--out",
              tmp_path / "x.csv")
    assert bad.exit_code == 1 and "for profiles with sessions" in bad.stderr


def test_a_trained_agent_simulates_its_greedy_policy(run, tmp_path):
    result = run("simulate", "users/sessions/moderate-sessions.yaml", "--sessions", "3",
                 "--agent", "q-learning", "--trained-for", "2", "--out", tmp_path / "a.csv")
    assert result.exit_code == 0, result.output
    assert len(rows_of(tmp_path / "a.csv")) == 60
