"""The recipes of docs/architecture.md ("Where to add"), followed on a copy of the package.

Each test copies ``pwdsim/`` into a temporary folder, makes the change the recipe says, in
the place it says, and runs the copy's command line in a subprocess (the copy's registry and
app, not this process's): a learner registered so appears in ``pwdsim compare --help`` and
runs, with the exact regret of what it does; a command added so appears in ``pwdsim --help``,
runs, reports a bad profile in one line, and is flagged by the docs check and the plain-install
check until it is documented and given its steps.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "tools"))
import plain_install_check  # noqa: E402 - a script of tools/, not a package

#: The recipe's toy learner: always the first action, learning Q with Q-learning's update
#: (copied from ``uniform.py``, as the recipe says, with ``select`` changed).
TOY_LEARNER = '''"""A toy learner (docs/architecture.md's recipe): always the first action."""

from __future__ import annotations

from typing import NamedTuple

from pwdsim.sim.jit import njit
from pwdsim.sim.learners.tabular import q_update

N_STATS = 0


class Params(NamedTuple):
    """The hyperparameters of its Q update."""

    alpha: float
    gamma: float


def params(settings, model=None) -> Params:
    return Params(float(settings.alpha), float(settings.gamma))


@njit(cache=True, inline="always")
def select(q, stats, s, params, rng):
    """Action 0, whatever it has learnt."""
    return 0


@njit(cache=True, inline="always")
def update(q, stats, s, a, r, s2, done, params):
    return q_update(q, s, a, r, s2, done, params.alpha, params.gamma)
'''

TOY_SPEC = ('        LearnerSpec("toy-first", "pwdsim.sim.learners.toy_first", '
            '"Always the first action (the recipe\'s toy).", models=("one-step",)),\n')

#: The recipe's toy command, in a module of its own (a new face).
TOY_COMMAND = '''"""``pwdsim toy``: the recipe's command (docs/architecture.md)."""

from __future__ import annotations

from pwdsim.cli.app import JsonOption, ProfileArgument, _print_json, _reports_errors, app, stdout


@app.command(short_help="The recipe's toy: a profile's name and cognition.")
@_reports_errors
def toy(profile: ProfileArgument, as_json: JsonOption = False) -> None:
    """Print a profile's name and cognition: the recipe's example of a command."""
    from pwdsim.profiles.check import load_profile

    loaded = load_profile(profile)
    if as_json:
        _print_json({"name": loaded.name, "cognition": loaded.cognition})
    else:
        stdout.print(f"{loaded.name}: {loaded.cognition}")
'''


def package_copy(tmp_path: Path) -> Path:
    """A copy of the package (with the built-in users it reads) to change; its folder."""
    shutil.copytree(ROOT / "pwdsim", tmp_path / "pwdsim",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("users", "experiments"):
        shutil.copytree(ROOT / name, tmp_path / name)
    return tmp_path


def pwdsim(copy: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(copy), "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "pwdsim", *args], cwd=copy, env=env,
                          capture_output=True, text=True, timeout=900)


def register_learner(copy: Path) -> None:
    """The learner recipe: its module, and its LearnerSpec in the registry's tuple."""
    learners = copy / "pwdsim" / "sim" / "learners"
    (learners / "toy_first.py").write_text(TOY_LEARNER, encoding="utf-8")
    registry = learners / "__init__.py"
    text = registry.read_text(encoding="utf-8")
    opening = "    for spec in (\n"
    assert text.count(opening) == 1, "the registry's tuple of LearnerSpecs moved: update the recipe"
    registry.write_text(text.replace(opening, opening + TOY_SPEC), encoding="utf-8")


def test_a_learner_added_as_the_recipe_says_is_offered_and_runs(tmp_path):
    """Its exact regret: a learner that always takes action 0 loses V* - Q*(0) at each of
    the epochs x episodes one-step decisions, in every replica, so the mean cumulative
    pseudo-regret is exactly that product (no sampling error at all)."""
    copy = package_copy(tmp_path)
    register_learner(copy)
    shown = pwdsim(copy, "compare", "--help")
    assert shown.returncode == 0, shown.stderr
    assert "toy-first" in " ".join(shown.stdout.split())
    ran = pwdsim(copy, "compare", "moderate", "-e", "high", "--agent", "toy-first,q-learning",
                 "--seeds", "3", "--epochs", "2", "--episodes-per-epoch", "50", "--json")
    assert ran.returncode == 0, ran.stderr
    (row,) = json.loads(ran.stdout)["rows"]
    toy = next(s for s in row["learners"] if s["agent"] == "toy-first")
    solved = json.loads(pwdsim(copy, "solve", "moderate", "-e", "high", "--json").stdout)
    values = [a["value"] for a in solved["levels"][0]["actions"]]
    assert values[0] < max(values)  # so the regret is not trivially 0
    assert toy["regret_mean"] == pytest.approx(2 * 50 * (max(values) - values[0]), rel=1e-9)


def test_a_command_added_as_the_recipe_says_is_listed_runs_and_is_checked(tmp_path):
    copy = package_copy(tmp_path)
    cli = copy / "pwdsim" / "cli"
    (cli / "toy.py").write_text(TOY_COMMAND, encoding="utf-8")
    init = cli / "__init__.py"
    text = init.read_text(encoding="utf-8")
    faces = re.search(r"^from pwdsim\.cli import ([a-z_, ]+)", text, re.M)
    assert faces, "cli/__init__.py no longer imports the faces in one line: update the recipe"
    init.write_text(text.replace(faces.group(0), faces.group(0) + ", toy"), encoding="utf-8")

    listed = pwdsim(copy, "--help")
    assert listed.returncode == 0 and re.search(r"^\s+toy\s+The recipe's toy", listed.stdout, re.M)
    ran = pwdsim(copy, "toy", "moderate", "--json")
    assert ran.returncode == 0 and json.loads(ran.stdout) == {"name": "moderate",
                                                               "cognition": "moderate"}
    bad = pwdsim(copy, "toy", "nobody")
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1
    assert "Traceback" not in bad.stderr

    # Until step 2 and 3 are done, the docs check and the plain-install stage name it.
    code = ("from pwdsim.cli import app; print(' '.join(sorted(i.name or i.callback.__name__ "
            "for i in app.registered_commands)))")
    env = {**os.environ, "PYTHONPATH": str(copy)}
    commands = subprocess.run([sys.executable, "-c", code], cwd=copy, env=env,
                              capture_output=True, text=True, check=True).stdout.split()
    docs = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "docs").glob("*.md"))
    undocumented = [c for c in commands if not re.search(rf"`pwdsim {c}\b", docs)]
    assert undocumented == ["toy"]
    assert [c for c in commands if c not in plain_install_check.COMMANDS] == ["toy"]


def test_an_exact_solver_that_asks_the_engine_is_refused():
    """The exact-solver recipe's rule, on the real checker: a module of sim/exact/ importing
    sim/engine/ (or a learner) is a wrong-way import."""
    import test_architecture as arch

    saved = dict(arch.GRAPH)
    try:
        arch.GRAPH["pwdsim.sim.exact.toy"] = {"pwdsim.sim.model.mdp"}
        arch.test_sim_sub_stages_run_one_way()  # the recipe's way: passes
        arch.GRAPH["pwdsim.sim.exact.toy"] = {"pwdsim.sim.engine.replicas"}
        with pytest.raises(AssertionError, match=r"pwdsim\.sim\.exact\.toy \(exact\) imports "
                           r"pwdsim\.sim\.engine\.replicas \(engine\)"):
            arch.test_sim_sub_stages_run_one_way()
    finally:
        arch.GRAPH.clear()
        arch.GRAPH.update(saved)
