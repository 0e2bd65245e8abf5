"""Result files, safe writes and replays: metrics.csv, policy.csv, run.json, pwdsim rerun."""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.errors import ResultsError
from pwdsim.results import atomic
from pwdsim.results.folder import write_results
from pwdsim.results.record import read_record
from pwdsim.results.rerun import compare_metrics
from pwdsim.results.tables import METRICS_KEYS, POLICY_COLUMNS, metrics_csv, policy_csv
from pwdsim.sim.experiment import METRICS
from pwdsim.sim.run import profile_source, run_experiment

TINY = ("--seeds", "2", "--epochs", "3", "--episodes-per-epoch", "5", "--quiet")


@pytest.fixture
def tiny_table(tmp_path):
    """``pwdsim table`` options for a tiny run (it takes epochs from an experiment file)."""
    experiment = tmp_path / "tiny.yaml"
    experiment.write_text("epochs: 3\nepisodes_per_epoch: 5\n")
    return ("--seeds", "2", "--experiment", str(experiment), "--quiet")


@pytest.fixture
def profile_file(tmp_path):
    """A copy of the built-in 'moderate' profile, to change and move."""
    path = tmp_path / "alice.yaml"
    shutil.copy(ROOT / "users" / "moderate.yaml", path)
    return path


@pytest.fixture
def tiny_run():
    settings = pwdsim.Settings(seeds=3, epochs=4, episodes_per_epoch=6)
    sources = [profile_source("mci"), profile_source("severe")]
    return run_experiment(sources, settings, agents=["q-learning", "random"], engagement="low",
                          keep_curves=True)


# ---- the CSV files ---------------------------------------------------------------------------


def test_metrics_csv_is_tidy_and_its_numbers_read_back_bit_for_bit(tiny_run):
    lines = metrics_csv(tiny_run).splitlines()
    header = lines[0].split(",")
    assert header == [*METRICS_KEYS, *METRICS]
    rows = [line.split(",") for line in lines[1:]]
    # 2 profiles x 2 agents x 1 level x 3 replicas x 4 epochs
    assert len(rows) == 2 * 2 * 3 * 4
    keys = [tuple(r[:5]) for r in rows]
    assert len(set(keys)) == len(keys), "one row per (profile, engagement, agent, replica, epoch)"
    assert {r[0] for r in rows} == {"mci", "severe"} and {r[1] for r in rows} == {"low"}
    assert {int(r[3]) for r in rows} == {0, 1, 2} and {int(r[4]) for r in rows} == {1, 2, 3, 4}
    level = tiny_run.result("severe", "random").levels[0]
    for row in rows:
        if row[0] == "severe" and row[2] == "random":
            k, e = int(row[3]), int(row[4]) - 1
            for metric, text in zip(METRICS, row[5:]):
                assert float(text) == level.per_replica[metric][k, e]  # exact: repr round-trips


def test_policy_csv_has_every_action_shares_summing_to_one_and_the_optimum(tiny_run):
    lines = policy_csv(tiny_run).splitlines()
    assert lines[0].split(",") == list(POLICY_COLUMNS)
    rows = [dict(zip(POLICY_COLUMNS, line.split(","))) for line in lines[1:]]
    assert len(rows) == 2 * 2 * 12
    for profile in ("mci", "severe"):
        for agent in ("q-learning", "random"):
            group = [r for r in rows if r["profile"] == profile and r["agent"] == agent]
            level = tiny_run.result(profile, agent).levels[0]
            assert sum(int(r["replicas"]) for r in group) == 3
            assert sum(float(r["share"]) for r in group) == pytest.approx(1)
            assert [int(r["action"]) for r in group if r["optimal"] == "true"] == level.solution.optimal
            assert min(float(r["regret"]) for r in group) == 0.0
    severe = [r for r in rows if r["profile"] == "severe" and r["optimal"] == "true"]
    assert {(r["rate"], r["difficulty"]) for r in severe} == {("0.1", "easy")}


def test_compare_metrics_finds_each_changed_number():
    text = "profile,engagement,agent,replica,epoch,a,b\np,high,x,0,1,0.5,1.0\np,high,x,0,2,0.25,2.0\n"
    assert compare_metrics(text, text) == (4, 0, [])
    changed = text.replace("0.25", "0.26")
    compared, different, diffs = compare_metrics(changed, text)
    assert (compared, different) == (4, 1)
    (diff,) = diffs
    assert (diff.line, diff.column, diff.recorded, diff.replayed) == (3, "a", "0.26", "0.25")
    assert diff.key == ("p", "high", "x", "0", "2")
    _, missing, _ = compare_metrics(text.splitlines()[0] + "\n" + text.splitlines()[1] + "\n", text)
    assert missing == 2, "a missing row counts each of its numbers"


# ---- safe writes -----------------------------------------------------------------------------


def _interrupt_on(monkeypatch, function: str, nth: int) -> dict[str, int]:
    """Make ``os.<function>`` in pwdsim.results.atomic (``shutil.rmtree`` for "rmtree") raise
    KeyboardInterrupt on its nth call; returns the count of calls, ``{"n": ...}``."""
    module = shutil if function == "rmtree" else atomic.os
    real = getattr(module, function)
    calls = {"n": 0}

    def fake(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == nth:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(module, function, fake)
    return calls


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_an_interrupted_write_leaves_the_earlier_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "f.txt"
    atomic.write_atomic(path, "the earlier content\n")
    _interrupt_on(monkeypatch, "fsync", 1)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_atomic(path, "new content, half written\n", overwrite=True)
    assert path.read_text() == "the earlier content\n"
    assert _leftovers(tmp_path) == []


def test_a_new_folder_interrupted_midway_does_not_appear(tmp_path, monkeypatch):
    folder = tmp_path / "results"
    _interrupt_on(monkeypatch, "fsync", 2)  # while writing the second file
    with pytest.raises(KeyboardInterrupt):
        atomic.write_folder(folder, {"a.csv": b"1\n", "b.csv": b"2\n", "run.json": b"{}\n"},
                            last="run.json")
    assert not folder.exists()
    assert _leftovers(tmp_path) == []


def test_an_existing_folder_interrupted_midway_keeps_every_old_file(tmp_path, monkeypatch):
    folder = tmp_path / "results"
    old = {"a.csv": b"old a\n", "b.csv": b"old b\n", "run.json": b"old record\n"}
    atomic.write_folder(folder, old, last="run.json")
    _interrupt_on(monkeypatch, "fsync", 3)  # the third file, before any is renamed
    with pytest.raises(KeyboardInterrupt):
        atomic.write_folder(folder, {k: b"new\n" for k in old}, overwrite=True, last="run.json")
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == old


def _run_files(tag: str, names: list[str]) -> dict[str, bytes]:
    """A results folder's files: ``names`` and a ``run.json`` giving each one's sha256."""
    files = {name: f"{tag} {name}\n".encode() for name in names}
    record = {"run": tag, "files": {name: hashlib.sha256(data).hexdigest() for name, data in files.items()}}
    return {**files, "run.json": json.dumps(record).encode()}


OLD_RUN = _run_files("old", ["a.csv", "b.csv", "gone.csv"])
NEW_RUN = _run_files("new", ["a.csv", "b.csv", "c.csv"])
MINE = {"notes.txt": b"the user's own file\n"}


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()} if folder.exists() else {}


@pytest.mark.parametrize("function", ["replace", "rename", "unlink", "rmtree", "fsync"])
@pytest.mark.parametrize("existing", [True, False], ids=["existing", "new"])
def test_a_write_interrupted_at_any_step_leaves_the_old_run_or_the_new(tmp_path, monkeypatch,
                                                                        function, existing):
    old = {**OLD_RUN, **MINE} if existing else {}
    new = {**NEW_RUN, **(MINE if existing else {})}  # the old run's gone.csv goes with it
    interrupted = 0
    for nth in itertools.count(1):
        folder = tmp_path / f"results{nth}"
        if existing:
            write_results(folder, old)
        calls = _interrupt_on(monkeypatch, function, nth)
        try:
            write_results(folder, NEW_RUN, force=existing)
        except KeyboardInterrupt:
            interrupted += 1
            state = {n: d for n, d in _files(folder).items() if not n.startswith(".")}
            assert state in (old, new), f"interrupted at {function} call {nth}: {sorted(state)}"
            if state == old:  # undone entirely (a later step may leave a deleted file's copy)
                assert _leftovers(tmp_path) == [] and (not existing or _leftovers(folder) == [])
        finally:
            monkeypatch.undo()
        if calls["n"] < nth:  # the write ran to its end without reaching call nth
            assert _files(folder) == new
            break
    # the calls a write makes: os.replace to stage (new folder) or to move 4 old files aside
    # and place 4 new ones; the one rename of a new folder; fsync of 4 files and the folder;
    # os.unlink of the 4 old files once the new ones are in place
    steps = {("replace", True): 4 + 4, ("fsync", True): 5, ("unlink", True): 4,
             ("replace", False): 4, ("rename", False): 1, ("fsync", False): 5}
    assert interrupted == steps.get((function, existing), 0)


#: Crashes (the process ends at once, no clean-up) at the nth ``os.replace`` of a folder write.
CRASH = """
import json, os, sys
from pathlib import Path
nth, folder = int(sys.argv[1]), Path(sys.argv[2])
from pwdsim.results.folder import write_results
files = {name: bytes.fromhex(data) for name, data in json.load(sys.stdin).items()}
calls, replace = [0], os.replace
def crash(*args, **kwargs):
    calls[0] += 1
    if calls[0] == nth:
        os._exit(3)
    return replace(*args, **kwargs)
os.replace = crash
write_results(folder, files, force=True)
"""


def test_a_crash_at_any_step_never_leaves_a_record_beside_files_it_does_not_describe(tmp_path):
    new = json.dumps({name: data.hex() for name, data in NEW_RUN.items()})
    for nth in itertools.count(1):
        folder = tmp_path / f"results{nth}"
        write_results(folder, {**OLD_RUN, **MINE})
        done = subprocess.run([sys.executable, "-c", CRASH, str(nth), str(folder)], input=new,
                              capture_output=True, text=True, timeout=120, check=False)
        assert done.returncode in (0, 3), done.stderr
        visible = {n: d for n, d in _files(folder).items() if not n.startswith(".")}
        for name, data in visible.items():
            assert data in (OLD_RUN.get(name), NEW_RUN.get(name), MINE.get(name)), name
        if "run.json" in visible:
            record = json.loads(visible["run.json"])
            for name, digest in record["files"].items():
                assert hashlib.sha256(visible.get(name, b"")).hexdigest() == digest, (
                    f"crash at os.replace call {nth}: run.json beside a {name} it does not describe")
        if done.returncode == 0:
            assert visible == {**NEW_RUN, **MINE}
            break
    assert nth == 4 + 4 + 1, "a crash at each rename of the swap (4 files aside, 4 placed)"


def test_a_refused_write_leaves_the_old_files_untouched(tmp_path):
    folder = tmp_path / "results"
    atomic.write_folder(folder, {"a.csv": b"old\n", "notes.txt": b"mine\n"})
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in folder.iterdir()}
    with pytest.raises(ResultsError, match="--force"):
        atomic.write_folder(folder, {"a.csv": b"new\n"})
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in folder.iterdir()} == before
    atomic.write_folder(folder, {"a.csv": b"new\n"}, overwrite=True)
    assert (folder / "a.csv").read_bytes() == b"new\n"
    assert (folder / "notes.txt").read_bytes() == b"mine\n", "files not written are left alone"


def test_a_file_where_the_folder_should_be_is_refused(tmp_path):
    (tmp_path / "x").write_text("")
    with pytest.raises(ResultsError, match="is a file, not a folder"):
        atomic.write_folder(tmp_path / "x", {"a": b""}, overwrite=True)


def test_results_get_the_mode_of_any_new_file(tmp_path):
    """Written through temporary files, which mkstemp makes private (0600), result files and
    folders still get the mode of any new one (0666 or 0777 less the umask), so that a
    colleague can read a shared run: in a new folder, in an existing one, and alone."""
    mask = os.umask(0o022)
    try:
        folder = tmp_path / "run"
        atomic.write_folder(folder, {"a.csv": "1\n", "run.json": "{}"}, last="run.json")
        atomic.write_folder(folder, {"b.csv": "2\n", "run.json": "{}"}, overwrite=True,
                            last="run.json")
        atomic.write_atomic(tmp_path / "alone.txt", "x")
        written = [*folder.iterdir(), tmp_path / "alone.txt"]
        modes = {p.name: p.stat().st_mode & 0o777 for p in written}
        assert modes == {"a.csv": 0o644, "b.csv": 0o644, "run.json": 0o644, "alone.txt": 0o644}
        assert folder.stat().st_mode & 0o777 == 0o755
    finally:
        os.umask(mask)


# ---- the commands ----------------------------------------------------------------------------


def test_train_out_writes_the_four_files_and_a_complete_record(run, tmp_path, profile_file,
                                                                monkeypatch):
    out = tmp_path / "run"
    args = ["train", str(profile_file), "-e", "high", *TINY, "--out", str(out)]
    monkeypatch.setattr(sys, "argv", ["/usr/bin/pwdsim", *args])  # CliRunner leaves it alone
    result = run(*args)
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["metrics.csv", "policy.csv", "run.json",
                                                     "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(run("train", profile_file, "-e", "high", *TINY, "--json").stdout)
    record = json.loads((out / "run.json").read_text())
    assert record["argv"] == ["pwdsim", *args]
    assert set(record["versions"]) >= {"pwdsim", "python", "numpy", "numba"}
    assert record["settings"]["seeds"] == 2 and record["settings"]["episodes_per_epoch"] == 5
    assert record["seed"] == {"entropy": 0, "replicas": 2, "spawn_keys": "replica k: [k]"}
    (profile,) = record["profiles"]
    assert profile["content"] == profile_file.read_text()
    assert profile["path"] == str(profile_file.resolve()) and len(profile["sha256"]) == 64
    assert record["started"] <= record["finished"] and record["finished"].endswith("Z")
    assert set(record["files"]) == {"metrics.csv", "policy.csv", "summary.json"}


def test_an_existing_results_folder_is_refused_before_the_run_unless_forced(run, tmp_path):
    out = tmp_path / "run"
    assert run("train", "severe", "-e", "low", *TINY, "--out", out).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    again = run("train", "severe", "-e", "low", *TINY, "--seed", "1", "--out", out)
    assert again.exit_code == 1
    assert "already holds files" in again.stderr and "--force" in again.stderr
    assert again.stdout == "", "refused before training"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    forced = run("train", "severe", "-e", "low", *TINY, "--seed", "1", "--out", out, "--force")
    assert forced.exit_code == 0
    assert json.loads((out / "run.json").read_text())["settings"]["seed"] == 1


def test_ctrl_c_while_writing_is_exit_130_and_leaves_nothing(run, tmp_path, monkeypatch,
                                                             tiny_table):
    out = tmp_path / "run"
    _interrupt_on(monkeypatch, "replace", 2)
    result = run("table", "severe", *tiny_table, "--out", out)
    assert result.exit_code == 130
    assert result.stderr.strip().splitlines()[-1] == "interrupted"
    assert not out.exists() and _leftovers(tmp_path) == []


def test_ctrl_c_during_the_run_is_exit_130(run, tmp_path, monkeypatch):
    import pwdsim.sim.experiment

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pwdsim.sim.experiment, "train", interrupted)
    result = run("train", "severe", *TINY, "--out", tmp_path / "run")
    assert result.exit_code == 130 and "interrupted" in result.stderr
    assert not (tmp_path / "run").exists()


def test_rerun_is_identical_also_after_the_profile_changed_or_moved(run, tmp_path, profile_file,
                                                                    tiny_table):
    out = tmp_path / "run"
    assert run("table", profile_file, "severe", *tiny_table, "--out", out).exit_code == 0
    same = run("rerun", out, "--quiet")
    assert same.exit_code == 0, same.output
    numbers = 2 * 3 * 2 * 3 * len(METRICS)  # profiles x levels x replicas x epochs x metrics
    assert f"identical: all {numbers:,} numbers" in same.stdout
    assert same.stderr == ""

    profile_file.write_text(profile_file.read_text().replace("relevant: 0.5", "relevant: 0.4"))
    changed = run("rerun", out, "--quiet")
    assert changed.exit_code == 0, changed.output
    assert f"{profile_file.resolve()} has changed since the run" in changed.stderr
    assert "identical" in changed.stdout

    profile_file.rename(tmp_path / "elsewhere.yaml")
    moved = run("rerun", out, "--quiet")
    assert moved.exit_code == 0, moved.output
    assert "is no longer there" in moved.stderr and "identical" in moved.stdout


def test_rerun_sees_one_altered_number(run, tmp_path):
    out = tmp_path / "run"
    assert run("train", "mci", "-e", "medium", *TINY, "--out", out).exit_code == 0
    lines = (out / "metrics.csv").read_text().splitlines(keepends=True)
    cells = lines[4].rstrip("\n").split(",")
    original = cells[6]  # v_question of the 4th data row: replica 1, epoch 1
    cells[6] = repr(float(original) + 1e-12)
    lines[4] = ",".join(cells) + "\n"
    (out / "metrics.csv").write_text("".join(lines))
    result = run("rerun", out, "--quiet")
    assert result.exit_code == 1
    assert f"different: 1 of {2 * 3 * len(METRICS)} numbers" in result.stdout
    assert f"line 5 (mci, medium, q-learning, replica {cells[3]}, epoch {cells[4]})" in result.stdout
    assert f"v_question: recorded {cells[6]}, replayed {original}" in result.stdout
    doc = json.loads(run("rerun", out, "--quiet", "--json").stdout)
    assert doc["identical"] is False and doc["differences"][0]["replayed"] == original


@pytest.mark.parametrize(
    "edit, fragment",
    [
        (lambda text: text[: len(text) // 2], "run.json:"),
        (lambda text: text.replace('"alpha": 0.03', '"alpha": "fast"'), "settings.alpha"),
        (lambda text: text.replace('"format_version": 3', '"format_version": 7'), "format_version"),
        (lambda text: text.replace('"replica k: [k]"', '"replica k: [k + 1]"'), "seed.spawn_keys"),
        (lambda text: text.replace('"spawn_keys": "replica k: [k]"', '"spawn_keys": [[0], [1]]'),
         "seed.spawn_keys"),
        (lambda text: text.replace('"replicas": 2', '"replicas": 3'), "seed.replicas"),
        (lambda text: text.replace("relevant: 0.5", "relevant: 0.4"), "does not match its sha256"),
        (lambda text: text.replace('"agents": [\n    "q-learning"', '"agents": [\n    "sarsa"'),
         "agents[0]"),
    ],
)
def test_a_damaged_or_hand_edited_record_is_a_clear_error(run, tmp_path, edit, fragment):
    out = tmp_path / "run"
    assert run("train", "moderate", "-e", "high", *TINY, "--out", out).exit_code == 0
    record = out / "run.json"
    edited = edit(record.read_text())
    assert edited != record.read_text(), "the edit must change the record"
    record.write_text(edited)
    result = run("rerun", out, "--quiet")
    assert result.exit_code == 1
    assert fragment in result.stderr and str(record) in result.stderr
    assert isinstance(result.exception, SystemExit), repr(result.exception)  # not a crash
    assert result.stderr.count("\n") == 1, result.stderr


def _as_version_1(record: dict, keys: list[list[int]] | None = None) -> dict:
    """``record`` (version 3, without a target) as version 1 wrote it: every replica's spawn
    key listed."""
    seed = record["seed"]
    listed = [[k] for k in range(seed["replicas"])] if keys is None else keys
    return {**record, "format_version": 1, "seed": {"entropy": seed["entropy"], "spawn_keys": listed}}


def test_a_version_1_record_with_its_list_of_spawn_keys_still_reruns(run, tmp_path):
    out = tmp_path / "run"
    assert run("train", "moderate", "-e", "high", *TINY, "--out", out).exit_code == 0
    path = out / "run.json"
    record = json.loads(path.read_text())
    path.write_text(json.dumps(_as_version_1(record), indent=2))
    same = run("rerun", out, "--quiet")
    assert same.exit_code == 0, same.output
    assert "identical: all" in same.stdout
    path.write_text(json.dumps(_as_version_1(record, [[0], [2]]), indent=2))
    tampered = run("rerun", out, "--quiet")
    assert tampered.exit_code == 1 and "seed.spawn_keys: they must be [0], [1], ..., [1]" in tampered.stderr


def test_a_record_stays_small_at_100_000_replicas(tiny_run):
    from dataclasses import replace

    from pwdsim.results.record import RunRecordV3, run_record

    def size(seeds: int) -> int:
        settings = tiny_run.settings.model_copy(update={"seeds": seeds})
        document = run_record(replace(tiny_run, settings=settings), {})
        RunRecordV3.model_validate(document)  # what read_record accepts
        return len(json.dumps(document, indent=2))

    assert tiny_run.settings.seeds == 3
    # settings.seeds and seed.replicas are the only numbers that grow: 5 more digits each
    assert size(100_000) - size(3) == 2 * 5


def test_rerun_of_a_folder_that_is_not_a_run(run, tmp_path):
    missing = run("rerun", tmp_path / "nope")
    assert missing.exit_code == 1 and "no such folder" in missing.stderr
    empty = run("rerun", tmp_path)
    assert empty.exit_code == 1 and "run.json: no such file" in empty.stderr


def test_a_profile_made_in_python_is_recorded_as_yaml_and_replays(tmp_path):
    from pwdsim.results.folder import result_files, write_results
    from pwdsim.results.rerun import replay

    profile = pwdsim.load_profile("unimpaired")
    settings = pwdsim.Settings(seeds=2, epochs=2, episodes_per_epoch=3)
    ran = run_experiment([profile_source(profile)], settings, engagement="high", keep_curves=True)
    write_results(tmp_path / "r", result_files(ran, {}))
    replayable = read_record(tmp_path / "r")
    assert replayable.sources[0].profile == profile and replayable.sources[0].path is None
    assert metrics_csv(replay(replayable)) == (tmp_path / "r" / "metrics.csv").read_text()
    assert np.isfinite(ran.results[0].levels[0].per_replica["average_return"]).all()


def test_compare_metrics_counts_rows_and_cells_once():
    """Numbers compared are the metric cells of every row either file has; a missing, extra or
    re-keyed row counts its numbers once; key cells are never counted as numbers."""
    from pwdsim.results.rerun import compare_metrics
    from pwdsim.results.tables import METRICS_KEYS

    header = ",".join([*METRICS_KEYS, "m1", "m2"])
    rows = [f"p,high,q-learning,{r},{e},0.{r}{e},1.{r}{e}" for r in range(2) for e in (1, 2)]
    text = "\n".join([header, *rows]) + "\n"
    assert compare_metrics(text, text) == (8, 0, [])
    one = text.replace("0.01,", "0.5,", 1)
    compared, different, diffs = compare_metrics(one, text)
    assert (compared, different) == (8, 1) and diffs[0].column == "m1"
    extra = text + "p,high,q-learning,9,9,1.0,2.0\n"
    assert compare_metrics(extra, text)[:2] == (10, 2)
    swapped = "\n".join([header, rows[1], rows[0], *rows[2:]]) + "\n"
    assert compare_metrics(swapped, text)[:2] == (8, 4)
    assert compare_metrics("", text)[:2] == (8, 8)
    assert compare_metrics("\x00binary", text)[1] == 8


def test_an_out_folder_under_a_file_is_refused_before_the_run(run, tmp_path):
    (tmp_path / "afile").write_text("x")
    result = run("train", "moderate", "--seeds", "2", "--epochs", "2", "--quiet",
                 "--out", tmp_path / "afile" / "run")
    assert result.exit_code == 1
    assert "is a file, not a folder" in result.stderr
    assert result.stdout == "", "refused before training, so nothing was printed"


def test_huge_settings_are_refused_with_the_bound(run):
    result = run("train", "moderate", "--seeds", "99999999999999999999999", "--quiet")
    assert result.exit_code == 1
    assert result.stderr == ("error: --seeds: 99999999999999999999999 is out of range: it must be "
                             "from 1 to 10,000,000\n")
