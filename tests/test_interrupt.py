"""Ctrl-C while worker processes start (issue 11): the real command, in its own process group,
gets SIGINT as a terminal sends it (to every process of the command, workers included).
The promise: one line, "interrupted", exit status 130, no worker's traceback, no worker left
running, and the results folder either absent or its old complete self."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/maps").exists() or not hasattr(os, "killpg"),
                                reason="reads worker processes from Linux's /proc")

#: A run long enough that it is still training when interrupted (minutes on one core).
COMMAND = ("train", "moderate", "--seeds", "20000", "--workers", "2", "--quiet")

#: Seconds any one wait may take before the test fails instead of hanging.
LIMIT = 120


def _workers(pid: int) -> list[int]:
    """The spawned worker processes of ``pid`` (its children running multiprocessing's spawn)."""
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            children = (task / "children").read_text().split()
        except OSError:
            continue
        for child in children:
            try:
                if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                    found.append(int(child))
            except OSError:
                pass
    return found


def _has_loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"


def _interrupt(args: list[str], cwd: Path, when) -> tuple[int, str, list[int]]:
    """Start ``python -m pwdsim *args``, wait until ``when(workers)`` holds for its worker
    pids, send SIGINT to its whole process group, and return (exit status, stderr, workers)."""
    process = subprocess.Popen([sys.executable, "-m", "pwdsim", *args], cwd=cwd,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + LIMIT
        while not (workers := _workers(process.pid)) or not when(workers):
            assert process.poll() is None, f"ended before its workers started: {process.stderr.read()}"
            assert time.monotonic() < deadline, "its workers never started"
            time.sleep(0.002)  # polling /proc, not timing the test
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=LIMIT)
    except BaseException:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    return process.returncode, stderr, workers


# The worker's start-up, at two moments: as soon as it exists (the interpreter starting), and
# once it maps numba's compiler library (importing numba to unpickle its first chunk, where
# the tracebacks came from); then once it is training.
MOMENTS = {
    "as it starts": lambda workers: True,
    "importing numba": lambda workers: any(_has_loaded(w, "llvmlite") for w in workers),
    "training": lambda workers: all(_has_loaded(w, "llvmlite") for w in workers) and len(workers) == 2,
}


@pytest.mark.parametrize("moment", MOMENTS)
def test_ctrl_c_while_workers_start_is_one_line_and_exit_130(tmp_path, moment):
    out = tmp_path / "results"
    status, stderr, workers = _interrupt([*COMMAND, "--out", str(out)], tmp_path, MOMENTS[moment])
    assert "Traceback" not in stderr and "SpawnProcess" not in stderr, stderr
    assert (status, stderr) == (130, "interrupted\n")
    assert not any(_alive(w) for w in workers), "a worker outlived the command"
    assert not out.exists(), "nothing written"
    assert sorted(p.name for p in tmp_path.iterdir()) == [], "no half-written folder left"


def test_ctrl_c_leaves_an_existing_results_folder_as_it_was(tmp_path, run):
    out = tmp_path / "results"
    done = run("train", "moderate", "--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "3",
               "--quiet", "--out", out)
    assert done.exit_code == 0, done.stderr
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    status, stderr, _ = _interrupt([*COMMAND, "--out", str(out), "--force"], tmp_path,
                                   MOMENTS["importing numba"])
    assert (status, stderr) == (130, "interrupted\n")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_ctrl_c_while_the_command_line_loads_is_one_line_and_exit_130(monkeypatch, capsys):
    """A Ctrl-C while ``pwdsim.cli`` imports typer and rich (before any command's own guard)
    ends as one during a command does, not in the traceback of an import."""
    import importlib.abc

    from pwdsim import console

    class Interrupting(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "pwdsim.cli":
                raise KeyboardInterrupt
            return None

    monkeypatch.delitem(sys.modules, "pwdsim.cli", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Interrupting(), *sys.meta_path])
    with pytest.raises(SystemExit) as stopped:
        console.main()
    assert stopped.value.code == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_the_console_script_and_python_m_run_the_guarded_entry_point():
    import tomllib

    from conftest import ROOT

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"pwdsim": "pwdsim.console:main"}
    assert "from pwdsim.console import main" in (ROOT / "pwdsim" / "__main__.py").read_text()


def _threads(pid: int) -> int:
    try:
        return len(list(Path(f"/proc/{pid}/task").iterdir()))
    except OSError:
        return 0


def test_ctrl_c_while_threads_train_is_one_line_and_exit_130(tmp_path):
    """The default runs replicas in threads (``pwdsim.sim.engine.threads``): Ctrl-C once they train
    (numba loaded, two more threads than the main one) is the same one line and status 130,
    and the command ends (its threads stop before their next batch) with nothing written."""
    out = tmp_path / "results"
    process = subprocess.Popen([sys.executable, "-m", "pwdsim", "train", "moderate", "--seeds",
                                "20000", "--quiet", "--out", str(out)], cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + LIMIT
        while not (_has_loaded(process.pid, "llvmlite") and _threads(process.pid) >= 3):
            assert process.poll() is None, f"ended before training: {process.stderr.read()}"
            assert time.monotonic() < deadline, "it never started its threads"
            time.sleep(0.002)  # polling /proc, not timing the test
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=LIMIT)
    except BaseException:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    assert (process.returncode, stderr) == (130, "interrupted\n")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []
