"""A results folder whose writer was killed (SIGKILL: no cleanup ran) at any step of its swap is,
at its next open, the old run or the new one, each file the one its record lists, never a
folder without its record; the killed run's temporaries (``.NAME.*.tmp``, ``.NAME.*.old``, the
staging folder ``.DIR.*.tmp`` beside a new folder) are gone after the next run in it
(docs/results.md)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pwdsim.results.atomic import write_folder
from pwdsim.results.reading import RECORD_FILE, folder_text

#: A writer killed at its N-th rename: os._exit, the nearest Python has to SIGKILL (no
#: finally, no except, no atexit).
KILLED_AT = """
import json, os, sys
from pathlib import Path
import pwdsim.results.atomic as atomic

folder, files, kill_at = Path(sys.argv[1]), json.loads(sys.argv[2]), int(sys.argv[3])
calls = [0]
real_replace, real_rename = os.replace, os.rename

def counted(real):
    def rename(a, b):
        calls[0] += 1
        if calls[0] == kill_at:
            os._exit(9)
        return real(a, b)
    return rename

atomic.os.replace = counted(real_replace)
atomic.os.rename = counted(real_rename)
atomic.write_folder(folder, {k: v.encode() for k, v in files.items()}, overwrite=True,
                    last="run.json", replaces=tuple(json.loads(sys.argv[4])))
"""


def _run_files(tag: str, names: tuple[str, ...]) -> dict[str, str]:
    files = {name: f"{tag} {name}\n" * 50 for name in names}
    record = {"run": tag, "files": {n: hashlib.sha256(t.encode()).hexdigest()
                                    for n, t in files.items()}}
    return {**files, RECORD_FILE: json.dumps(record)}


OLD = _run_files("old", ("metrics.csv", "policy.csv", "summary.json", "figure.png"))
NEW = _run_files("new", ("metrics.csv", "policy.csv", "summary.json"))


def _kill_writer(folder: Path, files: dict[str, str], at: int, replaces=()) -> int:
    done = subprocess.run([sys.executable, "-c", KILLED_AT, str(folder), json.dumps(files),
                           str(at), json.dumps(list(replaces))], capture_output=True, text=True)
    assert done.returncode in (0, 9), done.stderr
    return done.returncode


def _described(folder: Path) -> str:
    """Which run the folder holds ("old" or "new"), after checking that every file its record
    lists is there with the listed hash."""
    record = json.loads(folder_text(folder, RECORD_FILE, give="a folder", not_one="a record"))
    for name, digest in record["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest, name
    return record["run"]


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_a_swap_killed_at_any_rename_opens_as_the_old_run_or_the_new(tmp_path):
    """The old run has four files, the new three (its figure goes in the swap): kill the
    writer at each of its renames in turn, then at none."""
    outcomes = []
    for at in range(1, 20):
        folder = tmp_path / f"run{at:02d}"
        write_folder(folder, {k: v.encode() for k, v in OLD.items()}, last=RECORD_FILE)
        status = _kill_writer(folder, NEW, at, replaces=("figure.png",))
        outcomes.append(_described(folder))  # never "no such file: run.json"
        if status == 0:
            break
    assert outcomes[-1] == "new" and "old" in outcomes, outcomes
    assert len(outcomes) > 5  # the kill reached into the swap, not only the staging


def test_the_next_run_in_a_killed_folder_leaves_no_temporaries(tmp_path):
    folder = tmp_path / "out"
    write_folder(folder, {k: v.encode() for k, v in OLD.items()}, last=RECORD_FILE)
    for at in (2, 5, 7):
        _kill_writer(folder, NEW, at)
    assert _leftovers(folder), "the kills left temporaries to clean"
    write_folder(folder, {k: v.encode() for k, v in NEW.items()}, overwrite=True,
                 last=RECORD_FILE)
    assert _leftovers(folder) == [] and _described(folder) == "new"


def test_a_new_folder_killed_while_staged_leaves_nothing_after_the_next_run(tmp_path):
    folder = tmp_path / "run07"
    _kill_writer(folder, NEW, 3)  # the staging folder filled halfway, never renamed
    assert not folder.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".run07.")], \
        "a staging folder was left"
    write_folder(folder, {k: v.encode() for k, v in NEW.items()}, last=RECORD_FILE)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run07"]
    assert _described(folder) == "new"


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs a second process")
def test_rerun_finds_its_record_after_a_killed_swap(tmp_path, run):
    """The issue's case through the command: `train --out` killed as its record is moved
    aside; `rerun` then replays the old run instead of saying "not a results folder"."""
    out = tmp_path / "out"
    args = ("moderate", "--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "3", "--quiet")
    assert run("train", *args, "--out", out).exit_code == 0
    before = (out / RECORD_FILE).read_text()
    record = json.loads(before)
    files = {name: (out / name).read_text() for name in record["files"]}
    _kill_writer(out, {**files, RECORD_FILE: before.replace('"seeds": 2', '"seeds": 3')},
                 len(files) + 2)  # staged all, moved the old record aside, then killed
    assert not (out / RECORD_FILE).exists()
    replay = run("rerun", out)
    assert replay.exit_code == 0, replay.stderr
    assert (out / RECORD_FILE).read_text() == before
