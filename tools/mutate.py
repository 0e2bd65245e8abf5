"""The mutation check: does the suite fail when the core code is subtly wrong?

Each mutant in ``tools/mutants.py`` is one small, realistic edit (a flipped comparison, an
off-by-one, a dropped branch, a wrong constant, swapped arguments) of one core module. This
script copies the working tree into a temporary folder (one copy per job, ``--jobs``), then,
one mutant at a time in each copy, writes the edit into it, runs the mutant's tests there in one
process (``-n 0``: a kernel mutant is compiled once, not once per xdist worker) with a timeout,
and puts the file back. A mutant is *killed* when the tests fail (or hang past the timeout), and
*survives* when they pass: then either a test is missing, or the mutant is equivalent (it
cannot change what the code does; ``tools/mutants.py`` says why).

    python tools/mutate.py                 # every mutant; exit 1 if one survives unexplained
    python tools/mutate.py --list          # the mutants, whether each still applies; exit 2
                                           # if one is stale (CI runs this: it only reads)
    python tools/mutate.py --only ID ...   # some of them
    python tools/mutate.py --report FILE   # also write the results as a Markdown table
    python tools/mutate.py --jobs 3        # three mutants at a time, each in its own copy

The working tree is never edited. The copy leaves out ``.git`` and every ``__pycache__``
except numba's cached machine code (``*.nbi``, ``*.nbc`` and pwdsim's fingerprint of the
compiled sources), which numba checks against each source file's time stamp and pwdsim
against the sources' bytes, so an unchanged kernel is not compiled again. A mutant of a
compiled source (``pwdsim.sim.jit.compiled_sources``, asked of the copy's own ``jit`` in a
child process, so that this script never imports numba) runs with a fresh, empty
``NUMBA_CACHE_DIR`` and costs a compilation of its own (seconds for one learner, a minute
for all of them: give such mutants few tests). The tests run with
the copy as the working folder and first on ``PYTHONPATH``; a small pytest plugin stops the
run if ``pwdsim`` is imported from anywhere else.

Exit status: 0 when every mutant is killed or declared equivalent; 1 when one survives
unexplained; 2 when the check could not be made (a mutant's original text is no longer in
its file, or its tests fail without any mutant).
"""

from __future__ import annotations

import argparse
import os
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from mutants import MUTANTS, Mutant

#: Left out of the copy: version control, caches, virtual environments, build output.
SKIPPED = {".git", ".hypothesis", ".pytest_cache", ".ruff_cache", ".benchmarks", ".ci-venv",
           ".venv", "build", "dist"}

#: The parts of a ``__pycache__`` that are copied: numba's cache and pwdsim's fingerprint.
NUMBA_FILES = (".nbi", ".nbc", ".sha256")

#: Seconds a mutant's tests may take (a kernel mutant's include its compilation).
DEFAULT_TIMEOUT = 300

PLUGIN = '''\
"""Loaded with -p mutation_guard: stops a mutation run whose pwdsim is not the copy's, and
gives hypothesis the "mutation" profile: the ci profile's examples, without shrinking a
failure (a killed mutant needs no minimal example, and shrinking takes most of the time)."""
import os
from pathlib import Path

from hypothesis import Phase, settings

settings.register_profile("mutation", derandomize=True, deadline=None,
                          phases=(Phase.explicit, Phase.generate))


def pytest_configure(config):
    import pwdsim

    copy = Path(os.environ["PWDSIM_MUTATION_COPY"]).resolve()
    where = Path(pwdsim.__file__).resolve()
    if copy not in where.parents:
        raise SystemExit(f"pwdsim was imported from {where}, not from the copy {copy}")
'''


@dataclass
class Outcome:
    """What running one mutant's tests gave: ``status`` is killed, survived, equivalent (a
    declared equivalent that survived), stale (its original text is gone) or untested (its
    tests fail without the mutant)."""

    mutant: Mutant
    status: str
    seconds: float = 0.0
    detail: str = ""


def copy_tree(source: Path, target: Path) -> None:
    """``source`` copied into ``target`` (which must not exist), time stamps kept."""

    def ignore(folder: str, names: list[str]) -> set[str]:
        if Path(folder).name == "__pycache__":
            return {n for n in names if not n.endswith(NUMBA_FILES)}
        return {n for n in names if n in SKIPPED or n.endswith((".egg-info", ".whl"))}

    shutil.copytree(source, target, ignore=ignore, symlinks=True)




def environment(copy: Path, plugin_dir: Path, cache: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(copy), str(plugin_dir)])
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # no .pyc of one mutant is ever read for another
    env["PWDSIM_MUTATION_COPY"] = str(copy)
    env["HYPOTHESIS_PROFILE"] = "mutation"  # registered by the plugin
    env.pop("NUMBA_CACHE_DIR", None)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def run_tests(copy: Path, plugin_dir: Path, tests: tuple[str, ...], timeout: float,
              cache: Path | None = None) -> tuple[str, float, str]:
    """Run ``tests`` in ``copy``: ("passed" | "failed" | "timeout", seconds, last lines)."""
    command = [sys.executable, "-m", "pytest", "-q", "-x", "-n", "0", "-p", "no:cacheprovider",
               "-p", "mutation_guard", *tests]
    started = time.monotonic()
    process = subprocess.Popen(command, cwd=copy, env=environment(copy, plugin_dir, cache),
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # pytest and any worker it started
        process.communicate()
        return "timeout", time.monotonic() - started, ""
    seconds = time.monotonic() - started
    lines = output.strip().splitlines()
    if process.returncode == 0:
        return "passed", seconds, ""
    if process.returncode == 5:  # nothing collected: a mistake in the mutant's test list
        return "error", seconds, "\n".join(lines[-3:])
    failed = [line.split(" ", 1)[1].split(" - ")[0] for line in lines
              if line.startswith(("FAILED ", "ERROR "))]
    return "failed", seconds, failed[0] if failed else "\n".join(lines[-3:])


#: Run in the copy: where pwdsim is imported from, then the files numba compiles or freezes
#: constants from, one a line. Asked of ``pwdsim.sim.jit`` itself (so the list is never a
#: hand copy of it), in a child process: this script never imports numba.
WHERE_AND_COMPILED = (
    "import pwdsim, pwdsim.sim.jit as jit; print(pwdsim.__file__); "
    "print(*jit.compiled_sources(), sep=chr(10))"
)


def compiled_sources_of(copy: Path, plugin_dir: Path) -> frozenset[str]:
    """The copy's compiled sources (``pwdsim.sim.jit.compiled_sources``), as paths relative
    to it, after checking that ``pwdsim`` is imported from the copy: a mutant of one of them
    needs a fresh numba cache."""
    out = subprocess.run([sys.executable, "-c", WHERE_AND_COMPILED], cwd=copy,
                         env=environment(copy, plugin_dir, None), capture_output=True,
                         text=True, timeout=300, check=False)
    if out.returncode != 0:
        sys.exit(f"pwdsim cannot be imported from the copy {copy}:\n{out.stderr}")
    where, *sources = out.stdout.strip().splitlines()
    if copy.resolve() not in Path(where).resolve().parents:
        sys.exit(f"pwdsim is imported from {where}, not from the copy {copy}")
    return frozenset(Path(s).resolve().relative_to(copy.resolve()).as_posix() for s in sources)


def run_mutant(mutant: Mutant, copy: Path, plugin_dir: Path, timeout: float,
               compiled: frozenset[str]) -> Outcome:
    """Apply ``mutant`` to the copy, run its tests, and put the pristine file back (its bytes
    and its time stamp, which numba's cache checks). A mutant of a file in ``compiled`` runs
    with a fresh numba cache."""
    path = copy / mutant.file
    pristine = path.read_bytes()
    stamp = path.stat()
    mutated = pristine.replace(mutant.original.encode(), mutant.replacement.encode(), 1)
    cache = Path(tempfile.mkdtemp(prefix="pwdsim-numba-")) if mutant.file in compiled else None
    try:
        path.write_bytes(mutated)
        result, seconds, tail = run_tests(copy, plugin_dir, mutant.tests,
                                          mutant.timeout or timeout, cache)
    finally:
        path.write_bytes(pristine)
        os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
        if cache is not None:
            shutil.rmtree(cache, ignore_errors=True)
    if result == "error":
        return Outcome(mutant, "error", seconds, tail)
    if result in ("failed", "timeout"):
        return Outcome(mutant, "killed", seconds, tail if result == "failed" else "a hang")
    return Outcome(mutant, "equivalent" if mutant.equivalent else "survived", seconds,
                   mutant.equivalent or "")


def applies(mutant: Mutant, root: Path) -> bool:
    """Whether the mutant's original text occurs exactly once in its file under ``root``."""
    try:
        text = (root / mutant.file).read_text(encoding="utf-8")
    except OSError:
        return False
    return text.count(mutant.original) == 1 and mutant.original != mutant.replacement


def markdown(outcomes: list[Outcome]) -> str:
    rows = ["| mutant | the edit | result | killed by, or why it survives |", "|---|---|---|---|"]
    for o in outcomes:
        why = f"`{o.detail}`" if o.status == "killed" and "::" in o.detail else o.detail
        rows.append(f"| `{o.mutant.id}` | {o.mutant.description} | {o.status} | {why} |")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="ID", help="run these mutants only")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    parser.add_argument("--source", type=Path, default=HERE.parent,
                        help="the working tree to copy (default: this repository)")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT,
                        help=f"seconds per mutant (default {DEFAULT_TIMEOUT})")
    parser.add_argument("--report", type=Path, help="write the results as a Markdown table")
    parser.add_argument("--keep", action="store_true", help="keep the copies and say where")
    parser.add_argument("--jobs", type=int, default=1,
                        help="mutants run at a time, each in a copy of its own (default 1)")
    args = parser.parse_args(argv)

    ids = [m.id for m in MUTANTS]
    if len(set(ids)) != len(ids):
        sys.exit("tools/mutants.py: two mutants share an id")
    chosen = [m for m in MUTANTS if not args.only or m.id in args.only]
    if args.only and len(chosen) != len(set(args.only)):
        sys.exit(f"unknown mutant: {', '.join(sorted(set(args.only) - set(ids)))}")
    if args.list:
        stale = [m for m in chosen if not applies(m, args.source)]
        for m in chosen:
            state = "  [STALE: original text not found once]" if m in stale else ""
            print(f"{m.id:34} {m.file:28} {m.description}{state}")
        print(f"{len(chosen)} mutants, {len(stale)} stale")
        for m in stale:  # on stderr too, so that `--list >/dev/null` (CI) still names them
            print(f"tools/mutants.py: {m.id}: its original text is not in {m.file} exactly once; "
                  "update it to the file's text", file=sys.stderr)
        return 2 if stale else 0

    work = Path(tempfile.mkdtemp(prefix="pwdsim-mutation-"))
    copies, plugin_dir = [work / f"pwdsim-{i}" for i in range(args.jobs)], work / "plugin"
    plugin_dir.mkdir()
    (plugin_dir / "mutation_guard.py").write_text(PLUGIN, encoding="utf-8")
    started, clock = datetime.now(timezone.utc), time.monotonic()
    try:
        for copy in copies:
            copy_tree(args.source, copy)
            compiled = compiled_sources_of(copy, plugin_dir)
            print(f"copied {args.source} to {copy}", flush=True)
        outcomes = run_all(chosen, copies, plugin_dir, args.timeout, compiled)
    finally:
        if args.keep:
            print(f"the copies are kept in {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    minutes = (time.monotonic() - clock) / 60

    counts = {s: sum(o.status == s for o in outcomes)
              for s in ("killed", "equivalent", "survived", "stale", "untested", "error")}
    print("\n" + ", ".join(f"{n} {s}" for s, n in counts.items() if n) + f" of {len(outcomes)}")
    for o in outcomes:
        if o.status not in ("killed", "equivalent"):
            print(f"  {o.status}: {o.mutant.id} ({o.mutant.file}): {o.mutant.description}"
                  + (f"\n    {o.detail}" if o.detail else ""))
    print(f"{minutes:.0f} minutes, {args.jobs} at a time")
    if args.report:
        args.report.write_text(f"Run {started:%Y-%m-%d %H:%M} UTC: {len(outcomes)} mutants in "
                               f"{minutes:.0f} minutes, {args.jobs} at a time.\n\n"
                               + markdown(outcomes), encoding="utf-8")
    if counts["stale"] or counts["untested"] or counts["error"]:
        return 2
    return 1 if counts["survived"] else 0


def run_all(chosen: list[Mutant], copies: list[Path], plugin_dir: Path, timeout: float,
            compiled: frozenset[str]) -> list[Outcome]:
    """Run the mutants' test lists once unmutated (a list that fails then proves nothing),
    then every mutant; printing each result as it comes. ``len(copies)`` run at a time, each
    in a copy no other is using."""
    free: queue.Queue[Path] = queue.Queue()
    for copy in copies:
        free.put(copy)

    def in_a_copy(work, *args):
        copy = free.get()
        try:
            return work(copy, *args)
        finally:
            free.put(copy)

    def baseline_of(copy: Path, tests: tuple[str, ...]) -> str:
        result, seconds, tail = run_tests(copy, plugin_dir, tests, timeout)
        print(f"baseline  {result:8} {seconds:5.0f}s  {' '.join(tests)}"
              + ("" if result == "passed" else f"\n{tail}"), flush=True)
        return result

    def outcome_of(copy: Path, mutant: Mutant) -> Outcome:
        if not applies(mutant, copy):
            outcome = Outcome(mutant, "stale", detail="its original text is not in the file once")
        elif baseline[mutant.tests] != "passed":
            outcome = Outcome(mutant, "untested", detail="its tests fail without the mutant")
        else:
            outcome = run_mutant(mutant, copy, plugin_dir, timeout, compiled)
        done.append(outcome)
        print(f"[{len(done):3}/{len(chosen)}] {outcome.status:10} {outcome.seconds:5.0f}s  "
              f"{mutant.id}: {mutant.description}"
              + (f"\n{'':20}by {outcome.detail}" if outcome.status == "killed" else ""),
              flush=True)
        return outcome

    done: list[Outcome] = []
    with ThreadPoolExecutor(max_workers=len(copies)) as pool:
        lists = list(dict.fromkeys(m.tests for m in chosen))
        baseline = dict(zip(lists, pool.map(lambda tests: in_a_copy(baseline_of, tests), lists),
                            strict=True))
        return list(pool.map(lambda mutant: in_a_copy(outcome_of, mutant), chosen))


if __name__ == "__main__":
    sys.exit(main())
