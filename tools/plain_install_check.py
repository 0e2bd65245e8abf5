"""The plain-install check: pwdsim in a fresh virtual environment after `pip install .` alone.

CI's other stage installs the test extra, which brings every optional package, so it cannot
see a command that needs one it does not declare. This check builds a new virtual environment,
installs the source tree with no extra, and runs, in a scratch folder holding copies of
``users/``, ``experiments/`` and ``benchmarks/``:

- every command of the README's ``sh`` blocks and its ``python`` block, as written but at small
  sizes (fewer seeds, epochs, sessions and draws; the sweep files' copies cut to a few cells);
- every command of the installed ``pwdsim`` once on a built-in profile, once on a profile with
  a range in a cell (``0.6..0.8``) and, where it reads one, on a small simulated session log;
- the commands whose extra is not installed (``plot``, ``serve``, ``sweep --executor dask``,
  ``import pwdsim.gym``): each must exit 1 after one line naming the extra to install.

A step fails on "Traceback (most recent call last)" in its output or an exit status other than
the one expected; the check exits 1 if any step failed, after running them all. A command of
the installed ``pwdsim`` that ``COMMANDS`` below does not cover fails the check too: a new
command gets its steps here (docs/architecture.md, "A command").

Run: ``python tools/plain_install_check.py [--source DIR] [--venv DIR] [--keep]``. ``--source``
installs another tree (a scratch copy with a dependency removed shows that the check fails);
``--venv`` reuses (or creates there) an environment instead of a temporary one, to iterate.
Standard library only: it runs before anything is installed.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

TRACEBACK = "Traceback (most recent call last)"

#: Options of the README's commands replaced by smaller values, and the options added to a
#: command (where it takes them and the README gives none), so the whole check takes minutes.
SMALLER = {"--seeds": "3", "--epochs": "3", "--draws": "50"}
ADDED = {
    "train": ["--epochs", "3", "--seeds", "3"],
    "table": ["--seeds", "3"],
    "compare": ["--epochs", "3", "--seeds", "3"],
    "plot": ["--epochs", "3", "--seeds", "3"],
    "recommend": ["--draws", "50"],
}

#: The profile with a range: the built-in moderate's high-engagement easy row, relevant
#: 0.6..0.8 (a number a clinician is unsure of) and irrelevant 0.1..0.2, none left to the rest.
RANGE_ROW = ("    easy:      {relevant: 0.7, irrelevant: 0.2, none: 0.1}",
             "    easy:      {relevant: 0.6..0.8, irrelevant: 0.1..0.2}")

#: A sweep of four cells of three replicas, the plain install's own.
SMALL_SWEEP = """\
description: the plain-install check's small sweep
settings: {agent: q-learning, seeds: 3, epochs: 3}
cells:
  - {profile: moderate, engagement: high}
  - {profile: range.yaml, engagement: high}
axes:
  alpha: {from: 0.03, to: 0.1, steps: 2}
"""

SMALL = ["--seeds", "3", "--epochs", "3", "--quiet"]

#: What ``import pwdsim.gym`` prints without gymnasium: the message of its ImportError.
GYM_IMPORT = "import pwdsim.gym"


@dataclass
class Step:
    """One command to run: its words, the exit status expected, and for ``extra`` the extra
    whose absence it must name in one line; ``stdout_to`` keeps its output in a file."""

    words: list[str]
    expect: int = 0
    extra: str | None = None
    stdout_to: str | None = None
    origin: str = ""


def extra_step(words: list[str], extra: str, origin: str) -> Step:
    return Step(words, expect=1, extra=extra, origin=origin)


#: Each command of the installed pwdsim on a built-in profile, a range profile and a log,
#: in an order where each step finds the files the ones before it wrote.
COMMANDS: dict[str, list[Step]] = {
    "validate": [Step(["validate", "moderate"]), Step(["validate", "range.yaml"]),
                 Step(["validate", "--all", "range.yaml"])],
    "show": [Step(["show", "moderate"]), Step(["show", "range.yaml", "--json"]),
             Step(["show", "range.yaml", "--csv"], stdout_to="range.csv")],
    "import": [Step(["import", "range.csv", "--name", "ranged", "--cognition", "moderate",
                     "--out", "imported.yaml"]), Step(["validate", "imported.yaml"])],
    "schema": [Step(["schema"], stdout_to="schema.json")],
    "new": [Step(["new", "bob", "--from", "range.yaml", "--out", "bob.yaml"]),
            Step(["new", "carol", "--dynamics", "--out", "carol.yaml"]),
            Step(["new", "dave", "--caregiver", "--out", "dave.yaml"])],
    "solve": [Step(["solve", "moderate"]), Step(["solve", "range.yaml", "--json"]),
              Step(["solve", "moderate-sessions", "--export-pomdp", "s.pomdp"]),
              Step(["solve", "moderate-caregiver", "--json"])],
    "train": [Step(["train", "moderate", *SMALL, "--out", "run-a"]),
              Step(["train", "range.yaml", *SMALL, "--json"])],
    "table": [Step(["table", "moderate", "range.yaml", "--seeds", "3", "--quiet"])],
    "rerun": [Step(["rerun", "run-a", "--quiet"])],
    "compare": [Step(["compare", "moderate", "range.yaml", "--agent", "q-learning,thompson",
                      *SMALL])],
    "plot": [extra_step(["plot", "moderate", "--out", "fig.png", *SMALL], "plot", "plot"),
             extra_step(["plot", "--sweep", "sweep-small", "--x", "alpha", "--out", "h.png"],
                        "plot", "plot")],
    "session": [Step(["session", "moderate-sessions", "--policy", "oracle"]),
                Step(["session", "moderate-sessions", "--trained-for", "3", "--json"])],
    "simulate": [Step(["simulate", "moderate", "--sessions", "2000", "--out", "log.csv"]),
                 Step(["simulate", "range.yaml", "--sessions", "60", "--out", "log.jsonl"])],
    "fit": [Step(["fit", "log.csv", "--name", "fitted", "--cognition", "moderate",
                  "--out", "fitted.yaml"]),
            Step(["fit", "log.jsonl", "--name", "fitted-j", "--cognition", "moderate",
                  "--out", "fitted-j.yaml", "--json"])],
    "recommend": [Step(["recommend", "moderate", "--draws", "50"]),
                  Step(["recommend", "range.yaml", "--draws", "50"]),
                  Step(["recommend", "fitted.yaml", "--draws", "50", "--json"])],
    "sweep": [Step(["sweep", "sweep-small.yaml", "--workers", "1", "--quiet"]),
              extra_step(["sweep", "sweep-small.yaml", "--out", "sweep-dask", "--executor",
                          "dask"], "dask", "sweep")],
    "serve": [extra_step(["serve", "users", "--no-browser"], "serve", "serve")],
    "sensors": [Step(["sensors", "moderate-sessions", "--steps", "3"]),
                Step(["solve", "moderate-camera", "--json"])],
    "export": [Step(["export", "moderate-sessions", "--policy", "myopic", "--explore", "0.1",
                     "--out", "myopic.policy.json"]),
               Step(["export", "moderate-sessions", "--policy", "belief",
                     "--out", "belief.policy.json"]),
               Step(["show", "myopic.policy.json"])],
    "robot": [Step(["robot", "myopic.policy.json"])],  # stdin at its end: no session, exit 0
    "talk": [Step(["talk", "myopic.policy.json"])],
    "evaluate": [Step(["simulate", "moderate-sessions", "--policy", "myopic.policy.json",
                       "--sessions", "60", "--seed", "1", "--out", "deployment.csv"]),
                 Step(["evaluate", "deployment.csv", "--policy", "belief.policy.json",
                       "--logged", "myopic.policy.json"])],
    "report": [Step(["report", "moderate", "--out", "moderate-plan.html"]),
               Step(["report", "range.yaml", "--out", "range-plan.html"]),
               Step(["report", "moderate-sessions", "--out", "sessions-plan.html"])],
    "improve": [Step(["improve", "deployment.csv", "--baseline", "myopic.policy.json",
                      "--out", "improved.policy.json"])],
}


def readme_steps(readme: str) -> tuple[list[Step], list[str]]:
    """The README's ``sh`` commands at small sizes (``pwdsim ...``, ``python benchmarks/...``),
    and its ``python`` blocks; ``pip install`` lines are what this check does itself."""
    steps: list[Step] = []
    blocks = re.findall(r"```(\w+)\n(.*?)```", readme, re.S)
    for kind, body in blocks:
        if kind not in ("sh", "console"):
            continue
        for line in body.splitlines():
            line = re.sub(r"^pip install \S+ && ", "", line.strip())
            words = shlex.split(line, comments=True)  # as a shell reads it: '# ...' a comment
            if not words or words[0] == "pip":
                continue
            line = shlex.join(words)
            stdout_to = None
            if len(words) > 2 and words[-2] == ">":
                words, stdout_to = words[:-2], words[-1]
            if words[0] == "pwdsim":
                steps.append(readme_step(words[1:], line))
                steps[-1].stdout_to = stdout_to
            elif words[:2] == ["python", "benchmarks/bench_engine.py"]:
                steps.append(Step(["python", *words[1:]], origin=f"README: {line}"))
    pythons = [body for kind, body in blocks if kind == "python"]
    return steps, pythons


def readme_step(words: list[str], line: str) -> Step:
    """``pwdsim`` + ``words`` at small sizes; the commands of an extra expect its message."""
    words = list(words)
    for i, word in enumerate(words[:-1]):
        if word in SMALLER:
            words[i + 1] = SMALLER[word]
    command = words[0]
    for option, value in zip(ADDED.get(command, [])[::2], ADDED.get(command, [])[1::2],
                             strict=True):
        if option not in words and not (command == "plot" and "--sweep" in words):
            words += [option, value]
    origin = f"README: {line}"
    if command == "plot":
        return extra_step(words, "plot", origin)
    if command == "serve":
        return extra_step(words + ["--no-browser"], "serve", origin)
    if command in ("train", "table", "compare"):
        words.append("--quiet")
    return Step(words, origin=origin)


def make_venv(venv: Path, source: Path) -> Path:
    """A virtual environment at ``venv`` with ``pip install source`` alone; its bin folder."""
    if not (venv / "bin" / "python").exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    bin_dir = venv / "bin"
    subprocess.run([str(bin_dir / "python"), "-m", "pip", "install", "--quiet",
                    "--disable-pip-version-check", str(source)], check=True)
    return bin_dir


def scratch(work: Path, source: Path) -> None:
    """The folder the commands run in: users/, experiments/ (sweeps cut small), benchmarks/,
    the range profile and the small sweep file."""
    for name in ("users", "experiments", "benchmarks"):
        shutil.copytree(source / name, work / name)
    for sweep in (work / "experiments").glob("sweep-*.yaml"):
        text = sweep.read_text(encoding="utf-8")
        text = re.sub(r"seeds: \d+", "seeds: 3", text)
        text = re.sub(r"steps: \d+", "steps: 2", text)
        sweep.write_text(text, encoding="utf-8")
    moderate = (source / "users" / "moderate.yaml").read_text(encoding="utf-8")
    assert RANGE_ROW[0] in moderate, "users/moderate.yaml changed: update RANGE_ROW"
    ranged = moderate.replace(RANGE_ROW[0], RANGE_ROW[1]).replace("name: moderate",
                                                                   "name: ranged")
    (work / "range.yaml").write_text(ranged, encoding="utf-8")
    (work / "sweep-small.yaml").write_text(SMALL_SWEEP, encoding="utf-8")


def installed_commands(bin_dir: Path, env: dict[str, str]) -> list[str]:
    """The commands of the installed pwdsim, from its typer app."""
    code = ("from pwdsim.cli import app\n"
            "print('\\n'.join(i.name or i.callback.__name__ for i in app.registered_commands))")
    done = subprocess.run([str(bin_dir / "python"), "-c", code], capture_output=True, text=True,
                          env=env, check=True)
    return done.stdout.split()


def run_step(step: Step, bin_dir: Path, work: Path, env: dict[str, str]) -> str | None:
    """Run one step; ``None`` if it behaved, else what was wrong (with its output's tail)."""
    if step.words[0] == "python":
        argv = [str(bin_dir / "python"), *step.words[1:]]
    else:
        argv = [str(bin_dir / "pwdsim"), *step.words]
    try:
        done = subprocess.run(argv, cwd=work, env=env, capture_output=True, text=True,
                              timeout=900, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return "did not finish in 900 s"
    if step.stdout_to:
        (work / step.stdout_to).write_text(done.stdout, encoding="utf-8")
    output = done.stdout + done.stderr
    tail = "\n".join("    | " + line for line in output.strip().splitlines()[-12:])
    if TRACEBACK in output:
        return f"printed a traceback (exit {done.returncode}):\n{tail}"
    if done.returncode != step.expect:
        return f"exit {done.returncode}, expected {step.expect}:\n{tail}"
    if step.extra is not None:
        lines = done.stderr.strip().splitlines()
        if len(lines) != 1 or not re.search(rf"pip install \S*\[{step.extra}\]", lines[0]):
            return (f"should say in one line to install the '{step.extra}' extra; "
                    f"it said:\n{tail}")
    return None


def python_steps(pythons: list[str], work: Path) -> list[Step]:
    """The README's python blocks, seeds cut small, each run as a script."""
    steps = []
    for i, body in enumerate(pythons):
        script = work / f"readme_{i}.py"
        script.write_text(re.sub(r"seeds=\d+", "seeds=3", body), encoding="utf-8")
        steps.append(Step(["python", script.name], origin="README: its python block"))
    return steps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", type=Path, default=ROOT, help="the tree to install")
    parser.add_argument("--venv", type=Path, help="the environment (default: a new temporary one)")
    parser.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = parser.parse_args(argv)
    source = args.source.resolve()
    started = time.monotonic()
    temp = Path(tempfile.mkdtemp(prefix="pwdsim-plain-"))
    try:
        venv = args.venv.resolve() if args.venv else temp / "venv"
        print(f"plain install: pip install {source} (no extras) into {venv}", flush=True)
        bin_dir = make_venv(venv, source)
        work = temp / "work"
        work.mkdir()
        scratch(work, source)
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
        env["COLUMNS"] = "100"
        readme, pythons = readme_steps((source / "README.md").read_text(encoding="utf-8"))
        failures = []
        missing = [c for c in installed_commands(bin_dir, env) if c not in COMMANDS]
        for command in missing:
            failures.append(f"pwdsim {command}: no steps in COMMANDS of tools/"
                            "plain_install_check.py; add its steps there")
        steps = [*readme, *python_steps(pythons, work),
                 *(s for command in COMMANDS for s in COMMANDS[command])]
        for step in steps:
            began = time.monotonic()
            problem = run_step(step, bin_dir, work, env)
            shown = " ".join(step.words) if step.words[0] == "python" else (
                "pwdsim " + " ".join(step.words))
            print(f"{'ok  ' if problem is None else 'FAIL'} {time.monotonic() - began:6.1f} s  "
                  f"{shown}", flush=True)
            if problem is not None:
                failures.append(f"{shown} ({step.origin or 'command check'}): {problem}")
                print(f"     {problem}", flush=True)
        problem = gym_hint_problem(bin_dir, work, env)
        print(f"{'ok  ' if problem is None else 'FAIL'}           python -c '{GYM_IMPORT}'")
        if problem is not None:
            failures.append(problem)
        minutes = (time.monotonic() - started) / 60
        if failures:
            print(f"\nplain install: {len(failures)} of {len(steps)} steps failed "
                  f"({minutes:.1f} min):", flush=True)
            for failure in failures:
                print(f"- {failure.splitlines()[0]}")
            return 1
        print(f"\nplain install: all {len(steps)} steps behaved ({minutes:.1f} min)")
        return 0
    finally:
        if args.keep:
            print(f"kept {temp}")
        else:
            shutil.rmtree(temp, ignore_errors=True)


def gym_hint_problem(bin_dir: Path, work: Path, env: dict[str, str]) -> str | None:
    """``import pwdsim.gym`` without gymnasium: Python's ImportError, whose message (its
    traceback's last line, as for any missing import) must name the gym extra."""
    done = subprocess.run([str(bin_dir / "python"), "-c", GYM_IMPORT], cwd=work, env=env,
                          capture_output=True, text=True)
    last = (done.stderr.strip().splitlines() or [""])[-1]
    if done.returncode == 1 and last.startswith("ImportError") and re.search(r"\[gym\]", last):
        return None
    return f"{GYM_IMPORT}: its ImportError should name the gym extra; it said: {last[:200]}"


if __name__ == "__main__":
    sys.exit(main())
