"""What a command imports: numba only when it simulates, and scipy.linalg never for a run.

Each case runs the command in a new interpreter (``runpy``, as ``python -m pwdsim``) and reads
``sys.modules`` at its end: an import made by any module on the way counts. The times
themselves are measured by ``benchmarks/bench_startup.py``, not asserted here.
"""

from __future__ import annotations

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
    hides BLAS while numba's array functions import), and the probe sees numba itself, so
    that the check above cannot pass by never importing anything."""
    status, found = imported(
        ["train", "moderate", "-e", "medium", "--seeds", "1", "--epochs", "1",
         "--episodes-per-epoch", "1", "--quiet", "--workers", "1"],
        ("numba", "numba.np.arraymath", "scipy.linalg", "scipy.linalg.cython_blas"))
    assert status == 0
    assert found == {"numba", "numba.np.arraymath"}


def test_scipy_linalg_imports_as_usual_after_numba_is_ready():
    """Hiding BLAS is undone at once: scipy.linalg and its BLAS import afterwards."""
    code = ("import sys, pwdsim.sim.jit, scipy.linalg, scipy.linalg.cython_blas as b;"
            "print(b is not None and sys.modules['scipy.linalg.cython_blas'] is b)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert out.stdout.strip() == "True", out.stderr
