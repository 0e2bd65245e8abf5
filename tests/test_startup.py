"""What a command imports: numba only when it simulates, scipy.linalg never for a run, and
numba's compiler set-up only when it compiles.

Each case runs the command in a new interpreter (``runpy``, as ``python -m pwdsim``) and reads
``sys.modules`` at its end: an import made by any module on the way counts. The times
themselves are measured by ``benchmarks/bench_startup.py``, not asserted here.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

_PROBE = """
import runpy, sys
sys.argv = ["pwdsim", *{args!r}]
status = 0
try:
    runpy.run_module("pwdsim", run_name="__main__", alter_sys=True)
except SystemExit as exc:
    status = exc.code or 0
print()
print(status, *(m for m in {modules!r} if m in sys.modules))
"""


def imported(args: list[str], modules: tuple[str, ...]) -> tuple[int, set[str]]:
    """The exit status of ``pwdsim *args`` and which of ``modules`` it imported."""
    code = _PROBE.format(args=list(args), modules=modules)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600).stdout
    status, *found = out.strip().splitlines()[-1].split()
    return int(status), set(found)


@pytest.mark.parametrize("args", [["-h"], ["--help"], ["validate", "moderate"],
                                  ["train", "--help"]])
def test_help_and_validate_do_not_import_numba(args):
    """Reading help or checking a profile never pays numba's import (half a second)."""
    status, found = imported(args, ("numba", "llvmlite", "pwdsim.sim.jit"))
    assert status == 0
    assert found == set()


def test_a_run_imports_numba_without_scipy_linalg():
    """``pwdsim train`` loads its kernel without ``scipy.linalg`` (``pwdsim.sim.jit``
    hides BLAS while numba's array functions import), nor, without ``--out``, the results
    stage's record models; and the probe sees numba itself, so that the check above cannot
    pass by never importing anything."""
    status, found = imported(
        ["train", "moderate", "-e", "medium", "--seeds", "1", "--epochs", "1",
         "--episodes-per-epoch", "1", "--quiet", "--workers", "1"],
        ("numba", "numba.np.arraymath", "scipy.linalg", "scipy.linalg.cython_blas",
         "pwdsim.results.record"))
    assert status == 0
    assert found == {"numba", "numba.np.arraymath"}


def test_scipy_linalg_imports_as_usual_after_numba_is_ready():
    """Hiding BLAS is undone at once: scipy.linalg and its BLAS import afterwards."""
    code = ("import sys, pwdsim.sim.jit, scipy.linalg, scipy.linalg.cython_blas as b;"
            "print(b is not None and sys.modules['scipy.linalg.cython_blas'] is b)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert out.stdout.strip() == "True", out.stderr


#: Modules numba imports only to set up its compiler (its typing and lowering registries,
#: cffi's C parser among them), never to load cached machine code.
COMPILER_ONLY = ("cffi", "numba.typed.dictimpl", "numba.np.polynomial.polynomial_functions")

_LOADED = """
import contextlib, io, json, runpy, sys
import pwdsim.sim.jit as jit
if {numba_way!r}:
    jit.load_without_compiler = lambda dispatcher: None  # numba's own load, registries first
sys.argv = ["pwdsim", *{args!r}]
out = io.StringIO()
with contextlib.redirect_stdout(out):
    try:
        runpy.run_module("pwdsim", run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        assert not exc.code, exc.code
from pwdsim.sim.engine import kernel, q_kernel
hits = sum(sum(d.stats.cache_hits.values())
           for d in (kernel.run_epochs, q_kernel.run_q_learning_replicas))
print()
print(json.dumps([out.getvalue(), hits, [m for m in {modules!r} if m in sys.modules]]))
"""


def loaded(args: list[str], numba_way: bool) -> tuple[str, int, set[str]]:
    """``pwdsim *args``'s stdout in a new interpreter, how many kernels it loaded from numba's
    cache, and which of ``COMPILER_ONLY`` it imported; ``numba_way``: with numba's own cache
    load (``pwdsim.sim.jit.load_without_compiler`` switched off)."""
    code = _LOADED.format(args=list(args), numba_way=numba_way, modules=COMPILER_ONLY)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stderr
    out, hits, found = json.loads(run.stdout.strip().splitlines()[-1])
    return out, hits, set(found)


#: A Q-learning run (its own kernel) and a Thompson-sampling run (the general kernel, with
#: numpy's Generator and helpers called from Python), small, as JSON.
RUNS = [["train", "moderate", "-e", "medium", "--seeds", "3", "--epochs", "2",
         "--episodes-per-epoch", "40", "--quiet", "--workers", "1", "--json", *agent]
        for agent in ([], ["--agent", "thompson"])]


@pytest.mark.parametrize("args", RUNS, ids=["q-learning", "thompson"])
def test_a_cached_kernel_loads_without_the_compiler_and_computes_the_same(args):
    """A run whose kernel is in numba's cache loads it without numba's compiler set-up
    (none of ``COMPILER_ONLY`` imported), and its numbers are those of the same run loaded
    numba's own way, digit for digit. The first run fills the cache if it is empty (a new
    worktree compiles here), so that the second surely loads from it; the probe counts the
    cache's hits, so that the check cannot pass by compiling."""
    loaded(args, numba_way=True)
    lean, hits, found = loaded(args, numba_way=False)
    assert hits == 1
    assert found == set()
    full, hits, found = loaded(args, numba_way=True)
    assert hits == 1
    assert found == set(COMPILER_ONLY)  # the probe sees them when numba does set up
    assert json.loads(lean) == json.loads(full)


def _command_names() -> list[str]:
    from typer.main import get_command_name

    from pwdsim.cli import app

    return [c.name or get_command_name(c.callback.__name__) for c in app.registered_commands]


def test_the_command_line_builds_the_called_command_alone():
    """``pwdsim COMMAND`` builds COMMAND's parser only, and ``pwdsim`` without one, or with
    an unknown one, every parser (the full help, typer's "did you mean")."""
    from pwdsim.cli import _only, app

    names = _command_names()
    assert len(names) > 20 and "train" in names
    for name in ("train", "validate", names[-1]):
        (only,) = _only(name).registered_commands
        assert only in app.registered_commands
        assert (only.name or only.callback.__name__.replace("_", "-")) == name
    assert _only("trian") is app and _only("-h") is app


@pytest.mark.parametrize("name", _command_names())
def test_a_command_built_alone_reads_its_line_as_with_every_command(name):
    """The help of each command, and a usage error, are the same from the app of that
    command alone (what ``pwdsim COMMAND`` runs) as from the whole app, word for word."""
    from typer.testing import CliRunner

    from pwdsim.cli import _only, app

    for args in ([name, "--help"], [name, "--no-such-option"]):
        alone = CliRunner().invoke(_only(name), args, prog_name="pwdsim")
        whole = CliRunner().invoke(app, args, prog_name="pwdsim")
        assert (alone.exit_code, alone.output) == (whole.exit_code, whole.output)
        assert whole.exit_code in (0, 2) and name in whole.output
