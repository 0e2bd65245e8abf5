"""A sweep's cells: the grid (or the list) of a sweep file, expanded, each with a stable key.

A ``Cell`` is one ``pwdsim train`` run: one profile at one engagement level with one set of
settings (the learner among them). Its ``key`` is the first 16 hex digits of the sha256 of
the profile's text hash, the level and every setting: the same experiment has the same key in
any sweep, on any machine. Cells are numbered in the order of the file: the explicit cells of
``cells:`` in turn, each crossed with the grid of ``axes:`` (the product of their values in
the order written, the last axis varying fastest); a folder of profiles, perturbed copies and
the levels of ``engagement: all`` expand in place. That order is the order of ``cells.csv``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pwdsim.errors import SettingsError
from pwdsim.profiles.diagnostics import Diagnostic
from pwdsim.sweep.spec import MAX_CELLS, PerturbedProfile, Spec, Value, fail, parse_sweep


@dataclass(frozen=True, eq=False)
class Choice:
    """One profile a sweep trains: its source (``pwdsim.sim.run.ProfileSource``), the profile
    it is a perturbed copy of (``None`` for a profile as given) and the copy's number (1-based)."""

    source: Any
    base: Any = None
    copy: int | None = None

    @property
    def name(self) -> str:
        return self.source.name


@dataclass(frozen=True, eq=False)
class Cell:
    """One cell: ``index`` its place in the sweep (0-based), ``key`` its stable id, ``axes``
    its value of each axis column (``profile``, ``base`` and ``copy`` for perturbed copies,
    ``engagement``, ``learner``, each swept setting), and what ``pwdsim train`` needs."""

    index: int
    key: str
    axes: dict[str, Any]
    profile: Any
    engagement: str
    settings: Any
    base_profile: Any = None


@dataclass(frozen=True, eq=False)
class Sweep:
    """An expanded sweep file: its spec, cells in order, the axis columns of ``cells.csv`` and
    every distinct profile trained (for the record)."""

    spec: Spec
    cells: tuple[Cell, ...]
    columns: tuple[str, ...]
    sources: tuple[Any, ...]

    @property
    def path(self) -> Path:
        return self.spec.path


def cell_key(profile_sha256: str, engagement: str, settings) -> str:
    """The stable id of a cell (see the module docstring)."""
    text = json.dumps({"profile": profile_sha256, "engagement": engagement,
                       "settings": settings.model_dump(mode="json")}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def load_sweep(path: Path | str, *, confirm: bool = False, max_cells: int = MAX_CELLS) -> Sweep:
    """Read a sweep file and expand its cells. ``SettingsError`` for any mistake (with its
    line), and for more than ``max_cells`` cells unless ``confirm`` (``--yes``): the count is
    known before any perturbed copy is drawn."""
    spec = parse_sweep(path)
    groups: dict[tuple, list] = {}  # a profile value's path -> its (lazy) choices
    problems: list[Diagnostic] = []
    for value in _profile_values(spec):
        groups[value.path] = _resolve(spec, value, problems)
    if problems:
        fail(problems)
    count = sum(_count(spec, cell, groups) for cell in spec.cells)
    if count > max_cells and not confirm:
        raise SettingsError(f"{spec.path}: the sweep has {count:,} cells, more than "
                            f"{max_cells:,}; check its axes, then run it again with --yes")
    if count == 0:
        fail([spec.at(("axes",), "the sweep has no cells")])
    for path, group in groups.items():
        groups[path] = _materialise(group)
    return _expand(spec, groups)


def _profile_values(spec: Spec) -> list[Value]:
    values = list(spec.axes.get("profile", []))
    values += [c["profile"] for c in spec.cells if "profile" in c]
    return values


def _walk(spec: Spec, groups: dict[tuple, list]):
    """Every cell's choices, in order: ``{axis: (Value, what it stands for)}``, where a
    profile stands for a ``Choice`` and ``engagement: all`` for each level of the profile
    chosen (so that a folder, the copies and the levels expand in place)."""
    names_of_axes = list(spec.axes)

    def walk(names: list[str], values: dict, chosen: dict):
        if not names:
            yield chosen
            return
        name, rest = names[0], names[1:]
        for value in values[name]:
            if name == "profile":
                for choice in groups[value.path]:
                    yield from walk(rest, values, {**chosen, name: (value, choice)})
            elif name == "engagement" and value.value == "all":
                levels = _levels(chosen["profile"][1].source.profile) if "profile" in chosen \
                    else [None]
                for level in levels:
                    yield from walk(rest, values, {**chosen, name: (value, level)})
            else:
                yield from walk(rest, values, {**chosen, name: (value, value.value)})

    for cell in spec.cells:
        names = [n for n in cell] + [n for n in names_of_axes if n not in cell]
        if "profile" in names:  # first, so that engagement: all knows its levels
            names.remove("profile")
            names.insert(0, "profile")
        values = {**{n: [v] for n, v in cell.items()}, **spec.axes}
        yield from walk(names, values, {})


def _count(spec: Spec, cell: dict, groups: dict[tuple, list]) -> int:
    """The cells an explicit cell (crossed with the axes) expands into, copies not drawn."""
    values = {**{n: [v] for n, v in cell.items()}, **spec.axes}
    others = 1
    for name, given in values.items():
        if name not in ("profile", "engagement"):
            others *= len(given)
    total = 0
    for value in values["profile"]:
        for entry in groups[value.path]:
            choice, copies = (entry, 1) if isinstance(entry, Choice) else (entry[0],
                                                                            entry[1].copies)
            levels = len(_levels(choice.source.profile))
            engagement = sum(levels if v.value == "all" else 1
                             for v in values.get("engagement", [Value("all", ())]))
            total += copies * engagement * others
    return total


def _resolve(spec: Spec, value: Value, problems: list[Diagnostic]) -> list:
    """A profile value's choices: a file, built-in name or folder as given (``Choice``), or a
    perturbation still to draw (``(base Choice, PerturbedProfile)``)."""
    from pwdsim.profiles.builtin import missing_profile, resolve_profile
    from pwdsim.profiles.check import expand
    from pwdsim.sim.run import profile_source

    perturb = None
    given = value.value
    if isinstance(given, dict):
        perturb = PerturbedProfile.model_validate(given)
        given = perturb.profile
    beside = spec.path.parent / given
    path = beside if _exists(beside) else resolve_profile(given)
    if not _exists(path):
        problems.append(spec.at(value.path + (("profile",) if perturb else ()),
                                f"'{str(given)[:60]}': {missing_profile(path)}"))
        return []
    if path.is_dir():
        files = [p for p, _ in expand([path])]
        if not files:
            problems.append(spec.at(value.path, f"{path} holds no *.yaml or *.yml profiles"))
            return []
        specs = [str(p) for p in files]
    else:
        specs = [given if path != beside and not Path(given).exists() else str(path)]
    choices = [Choice(profile_source(s)) for s in specs]
    if perturb is None:
        return choices
    return [(c, perturb.perturb) for c in choices]


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except (OSError, ValueError):
        return False


def _levels(profile) -> list[str]:
    from pwdsim.sim.model.session import SESSION_LEVEL

    return [SESSION_LEVEL] if profile.dynamics is not None else list(profile.levels)


def _materialise(group: list) -> list[Choice]:
    """The group's choices, each perturbation drawn into its copies."""
    from pwdsim.sim.run import profile_from_content, text_hash
    from pwdsim.sim.run import ProfileSource
    from pwdsim.sweep.perturb import copy_text, perturbed_copy

    out = []
    for entry in group:
        if isinstance(entry, Choice):
            out.append(entry)
            continue
        base, perturb = entry
        width = len(str(perturb.copies))
        for i in range(perturb.copies):
            name = f"{base.name}-{i + 1:0{width}d}"
            data, _ = perturbed_copy(base.source.profile, name, perturb.spread, perturb.seed, i)
            content = copy_text(data)
            profile = profile_from_content(content, name)
            profile.set_folder(base.source.profile.folder)
            source = ProfileSource(name, None, content, text_hash(content), profile)
            out.append(Choice(source, base=base.source, copy=i + 1))
    return out


def _expand(spec: Spec, groups: dict[tuple, list]) -> Sweep:
    from pwdsim.sim.model.session import SESSION_LEVEL
    from pwdsim.sim.settings import Settings

    perturbed = any(c.copy is not None for g in groups.values() for c in g)
    names = dict.fromkeys([*(n for cell in spec.cells for n in cell), *spec.axes])
    settings_axes = [n for n in names if n not in ("profile", "engagement", "learner")]
    columns = ("profile", *(("base", "copy") if perturbed else ()), "engagement", "learner",
               *settings_axes)
    base = spec.settings.model_dump()
    cells: list[Cell] = []
    problems: list[Diagnostic] = []
    seen: dict[str, int] = {}
    sources: dict[str, Any] = {}
    validated: dict[tuple, Any] = {}
    for chosen in _walk(spec, groups):
        learner = chosen["learner"][1] if "learner" in chosen else spec.settings.agent
        updates = tuple((n, chosen[n][1]) for n in settings_axes if n in chosen)
        settings = validated.get((learner, updates))
        if settings is None:
            try:
                settings = Settings.model_validate({**base, **dict(updates), "agent": learner})
            except Exception as exc:  # a combination no value alone shows (pydantic's message)
                where = chosen[settings_axes[0]][0].path if settings_axes else ("axes",)
                problems.append(spec.at(where, "this combination of settings is invalid: "
                                        f"{str(exc).splitlines()[-1].strip()[:200]}"))
                continue
            validated[learner, updates] = settings
        value, choice = chosen["profile"]
        profile = choice.source.profile
        sources.setdefault(choice.source.sha256 + choice.name, choice.source)
        have = _levels(profile)
        level = chosen["engagement"][1] if "engagement" in chosen else None
        if level is None:  # no engagement axis: every level, here
            levels = have
        elif level in have:
            levels = [level]
        else:
            if profile.dynamics is not None:
                message = (f"profile '{choice.name}' has sessions, in which engagement changes "
                           f"from turn to turn: its one level is '{SESSION_LEVEL}'; use "
                           "engagement: all or session for it")
            else:
                message = (f"profile '{choice.name}' has no '{level}' level (it has "
                           f"{', '.join(have)})")
            problems.append(spec.at(chosen["engagement"][0].path, message))
            levels = []
        for level in levels:
            key = cell_key(choice.source.sha256, level, settings)
            if key in seen:
                problems.append(spec.at(value.path, f"cell {len(cells) + 1} ({choice.name}, "
                                        f"{level}) is cell {seen[key] + 1} again: the same "
                                        "experiment twice"))
                continue
            seen[key] = len(cells)
            axes = {"profile": choice.name}
            if perturbed:
                axes["base"] = choice.base.name if choice.base is not None else choice.name
                axes["copy"] = choice.copy
            axes["engagement"] = level
            axes["learner"] = learner
            for n in settings_axes:
                axes[n] = getattr(settings, n)
            cells.append(Cell(len(cells), key, axes, profile, level, settings,
                              choice.base.profile if choice.base is not None else None))
        if len(problems) >= 20:
            break
    if problems:
        fail(problems[:20])
    return Sweep(spec, tuple(cells), columns, tuple(sources.values()))
