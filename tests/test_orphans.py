"""No orphans: SIGTERM or SIGKILL to the main process of a local sweep or of `train --workers 2`
(that process alone, as a service manager or `kill` sends it) leaves no worker and no resource
tracker alive 5 seconds later; after SIGTERM the sweep's run.json says "interrupted" and the
command ends with one line, no traceback; after SIGKILL it says "interrupted" from the next
open of the folder on (docs/results.md)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="lists processes from Linux's /proc")

#: Seconds any one wait may take before the test fails instead of hanging.
LIMIT = 120
#: Seconds after the main process ends by which every process it started must be gone.
GRACE = 5

SWEEP = """\
description: long enough to be killed while its cells run
settings: {seeds: 20000}
cells:
  - {profile: moderate, engagement: high}
  - {profile: moderate, engagement: low}
  - {profile: mci, engagement: high}
  - {profile: mci, engagement: low}
"""
TRAIN = ("train", "moderate", "--seeds", "20000", "--workers", "2", "--quiet")


def _group(pgid: int) -> list[int]:
    """The live processes (not zombies) of process group ``pgid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def _kill_main(args: list[str], cwd: Path, signum: int) -> tuple[int, str, list[int]]:
    """Start ``python -m pwdsim *args`` in a new process group; once two of its processes
    have loaded numba's compiler (the workers, training), send ``signum`` to the main process
    only; return (its exit status, its stderr, the group's processes GRACE s after it ended)."""
    process = subprocess.Popen([sys.executable, "-m", "pwdsim", *args], cwd=cwd,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + LIMIT
        while sum(_loaded(p, "llvmlite") for p in _group(process.pid) if p != process.pid) < 2:
            assert process.poll() is None, f"ended before its workers ran: {process.stderr.read()}"
            assert time.monotonic() < deadline, "its workers never started"
            time.sleep(0.05)  # polling /proc, not timing the test
        os.kill(process.pid, signum)
        _, stderr = process.communicate(timeout=LIMIT)
        deadline = time.monotonic() + GRACE
        while _group(process.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = _group(process.pid)
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # whatever is left, so the suite goes on
        except ProcessLookupError:
            pass
        if process.poll() is None:
            process.communicate()
    return process.returncode, stderr, left


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_killing_a_local_sweep_leaves_no_worker(tmp_path, signum):
    (tmp_path / "long.yaml").write_text(SWEEP)
    status, stderr, left = _kill_main(["sweep", "long.yaml", "--out", "out", "--workers", "2",
                                       "--quiet"], tmp_path, signum)
    assert left == [], f"alive {GRACE} s after the sweep ended: {left}"
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    if signum == signal.SIGTERM:
        assert "Traceback" not in stderr, stderr
        assert status == 130 and stderr.startswith("interrupted; the finished cells are in")
        assert record["status"] == "interrupted"
    else:
        assert status == -signal.SIGKILL
        # nothing could write the record; the next open, by any command, says what happened
        assert record["status"] == "running"
        from pwdsim.sweep.store import settle

        settle(tmp_path / "out")
        record = json.loads((tmp_path / "out" / "run.json").read_text())
        assert record["status"] == "interrupted" and "--resume" in record["interrupted"]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_killing_train_with_workers_leaves_no_worker(tmp_path, signum):
    status, stderr, left = _kill_main([*TRAIN, "--out", "out"], tmp_path, signum)
    assert left == [], f"alive {GRACE} s after train ended: {left}"
    if signum == signal.SIGTERM:
        assert (status, stderr) == (143, "terminated\n")
    assert not (tmp_path / "out").exists()
