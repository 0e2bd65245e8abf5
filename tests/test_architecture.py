"""The package's stages and the one direction its imports run (docs/architecture.md).

Every ``import`` of a pwdsim module, at the top of a file or inside a function, is read from
the sources; a module may import its own stage and the stages before it, never a later one,
and no two modules import each other, directly or around a circle."""

from __future__ import annotations

import ast
from pathlib import Path

import pwdsim

PACKAGE = Path(pwdsim.__file__).parent

#: The stages, in the order the data goes through them; the faces come last.
STAGES = ("base", "profiles", "sim", "policy", "data", "offline", "results", "report", "faces")
STAGE_OF_TOP = {"errors": "base", "vocab": "base", "locks": "base", "cli": "faces", "gym": "faces",
                "serve": "faces", "sweep": "faces", "robot": "faces", "console": "faces",
                "__main__": "faces"}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def stage(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "base"  # pwdsim itself: the version, and the API named by strings, imported lazily
    return STAGE_OF_TOP.get(parts[1], parts[1])


def imports_of(path: Path) -> set[str]:
    """The pwdsim modules ``path`` imports (``from pwdsim.x import y`` counts as pwdsim.x,
    or pwdsim.x.y where that is a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("pwdsim")}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pwdsim"):
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                found.add(candidate if candidate in MODULES else node.module)
    return found


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}
GRAPH = {name: imports_of(path) - {name} for name, path in MODULES.items()}


def test_every_module_belongs_to_a_stage():
    for name in MODULES:
        assert stage(name) in STAGES, f"{name}: not in a stage folder (docs/architecture.md)"


def test_imports_run_one_way():
    wrong = []
    for name, imported in GRAPH.items():
        for other in imported:
            if STAGES.index(stage(other)) > STAGES.index(stage(name)):
                wrong.append(f"{name} ({stage(name)}) imports {other} ({stage(other)})")
    assert not wrong, "\n".join(wrong)


#: The sub-stages of ``sim``; ``base`` (``jit``, how every compiled function is declared,
#: and ``defaults``, the plain default values, a learner's included) is their common base,
#: and the modules at ``sim``'s top are the orchestration.
SIM_STAGES = ("base", "model", "exact", "learners", "engine", "orchestration")
SIM_BASE = ("jit", "defaults")

#: What each sub-stage may import besides itself: a partial order, not a chain. The engine
#: runs learners on a model's arrays and is handed its exact references in the job
#: (``pwdsim.sim.jobs``), so it never imports an exact solver; a learner may (the belief
#: robot plays the certified solution).
SIM_MAY_IMPORT = {
    "base": set(),
    "model": {"base"},
    "exact": {"base", "model"},
    "learners": {"base", "model", "exact"},
    "engine": {"base", "model", "learners"},
    "orchestration": {"base", "model", "exact", "learners", "engine"},
}


def sim_stage(module: str) -> str | None:
    """The sub-stage of a module of ``pwdsim.sim``, or None for another stage's module."""
    parts = module.split(".")
    if parts[:2] != ["pwdsim", "sim"]:
        return None
    if len(parts) == 2:
        return "orchestration"
    if parts[2] in SIM_BASE:
        return "base"
    return parts[2] if parts[2] in SIM_STAGES else "orchestration"


def test_sim_sub_stages_run_one_way():
    """model → exact → learners → engine → orchestration, and the engine never asks an
    exact solver: a setting followed from ``experiment.train`` goes down and never returns."""
    wrong = []
    for name, imported in GRAPH.items():
        mine = sim_stage(name)
        if mine is None:
            continue
        for other in imported:
            theirs = sim_stage(other)
            if theirs is not None and theirs != mine and theirs not in SIM_MAY_IMPORT[mine]:
                wrong.append(f"{name} ({mine}) imports {other} ({theirs})")
    assert not wrong, "\n".join(wrong)


def test_every_sim_sub_stage_is_a_folder():
    for sub in SIM_STAGES[1:-1]:
        assert (PACKAGE / "sim" / sub / "__init__.py").is_file(), sub


def test_no_import_circles():
    """Depth-first search for a cycle over every import, lazy ones included."""
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(GRAPH.get(node, ())):
            if nxt not in GRAPH or nxt == "pwdsim":
                continue
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*trail[trail.index(nxt):], nxt]))
            elif nxt not in state:
                visit(nxt, [*trail, nxt])
        state[node] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])
    assert not cycles, "\n".join(cycles)


def test_the_checker_finds_a_circle(tmp_path, monkeypatch):
    """The circle test is not vacuous: a two-module circle is found."""
    monkeypatch.setitem(GRAPH, "pwdsim.sim.fake_a", {"pwdsim.sim.fake_b"})
    monkeypatch.setitem(GRAPH, "pwdsim.sim.fake_b", {"pwdsim.sim.fake_a"})
    try:
        test_no_import_circles()
    except AssertionError as exc:
        assert "pwdsim.sim.fake_a -> pwdsim.sim.fake_b -> pwdsim.sim.fake_a" in str(exc)
    else:
        raise AssertionError("a circle of two modules was not found")


def test_only_the_command_line_imports_typer():
    users = [name for name, path in MODULES.items()
             if any(a == "typer" or a.startswith("typer.") for a in _all_imports(path))]
    assert users and all(name == "pwdsim.cli" or name.startswith("pwdsim.cli.") for name in users), users


def _all_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
    return found


def test_dir_lists_the_api():
    names = dir(pwdsim)
    for name in ("load_profile", "Settings", "load_settings", "train", "compare", "solve",
                 "check_paths", "Profile", "PwdsimError", "__version__"):
        assert name in names
        assert getattr(pwdsim, name) is not None
    assert "importlib" not in names and "Any" not in names


def test_the_sub_stage_check_finds_a_wrong_way_import(monkeypatch):
    """Not vacuous: the engine asking an exact solver (as ``make_job`` did before the
    references moved into the job) is found."""
    monkeypatch.setitem(GRAPH, "pwdsim.sim.engine.fake", {"pwdsim.sim.exact.solve"})
    try:
        test_sim_sub_stages_run_one_way()
    except AssertionError as exc:
        assert "pwdsim.sim.engine.fake (engine) imports pwdsim.sim.exact.solve (exact)" in str(exc)
    else:
        raise AssertionError("an engine module importing an exact solver was not found")
