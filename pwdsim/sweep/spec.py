"""The sweep file: what it may say, read strictly, every mistake with its file, line and column.

A sweep file is YAML (read by ``pwdsim.profiles.yamlio``, as profiles and experiment files
are)::

    description: Q-learning's alpha x epsilon on the paper's two "D or M" cells
    experiment: paper            # optional: an experiment file or built-in name, the base
    settings: {seeds: 1000}      # optional: settings every cell shares, over the experiment
    cells:                       # optional: an explicit list of cells, crossed with the axes
      - {profile: mci, engagement: low}
      - {profile: moderate, engagement: high}
    axes:                        # the grid: every combination of these values
      alpha: [0.01, 0.03, 0.1]
      epsilon: {from: 0.01, to: 0.3, steps: 8, scale: log}

Axes: ``profiles`` (files, folders of them, built-in names, and perturbed copies
``{profile: mci, perturb: {spread: 0.05, copies: 100, seed: 1}}``), ``engagement`` (high,
medium, low, session, or all: each level the profile has), ``learners``, and any field of
``pwdsim.sim.settings.Settings`` (``seed`` is the root seed, ``seeds`` the replicas), as a
list, a single value or a range ``{from, to, steps, scale: lin|log}``. A cell of ``cells:``
gives one value of each axis it names (``profile``, ``engagement``, ``learner`` or a setting);
an axis is named in ``cells:`` or in ``axes:``, not both.

``parse_sweep`` checks the file's shape and each value on its own; ``pwdsim.sweep.cells``
loads the profiles and expands the cells.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, model_validator

from pwdsim.errors import ProfileError, SettingsError
from pwdsim.profiles.diagnostics import Diagnostic, Positions, did_you_mean, dotted, short

#: A sweep of more cells than this runs only with ``--yes`` (``confirm=True``): a typo in a
#: range can ask for a day of computing.
MAX_CELLS = 1000

#: Values a range may produce, and copies a perturbation may make: far beyond any real sweep,
#: so that a typo fails at once instead of filling the memory.
MAX_STEPS = 10_000
MAX_COPIES = 100_000

#: The axes that are not settings, as ``axes:`` names them and as a cell of ``cells:`` does.
SPECIAL_AXES = {"profiles": "profile", "engagement": "engagement", "learners": "learner"}

#: The engagement values an axis may give: a level, ``session`` (a profile with dynamics), or
#: ``all`` (every level each profile has).
ENGAGEMENT_VALUES = ("high", "medium", "low", "session", "all")

EMPTY_SWEEP = ("a sweep file names its axes, such as 'axes: {profiles: [mci], alpha: [0.01, "
               "0.1]}' (see experiments/sweep-alpha-epsilon.yaml)")

Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Strict):
    """``{from, to, steps, scale}``: ``steps`` values from ``from`` to ``to``, both included,
    evenly spaced (``lin``) or evenly spaced in logarithm (``log``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    start: Number = Field(alias="from", description="The first value.")
    to: Number = Field(description="The last value.")
    steps: Annotated[StrictInt, Field(ge=2, le=MAX_STEPS)] = Field(
        description="How many values, the first and last included.")
    scale: Literal["lin", "log"] = Field(default="lin", description="lin or log spacing.")

    @model_validator(mode="after")
    def _positive_for_log(self) -> Range:
        if self.scale == "log" and (self.start <= 0 or self.to <= 0):
            raise ValueError("a log scale needs from and to above 0; use scale: lin")
        return self

    def values(self) -> list[float]:
        """The values, each rounded to 6 significant digits (so that a file and a table show
        the number a cell ran with: 0.0234 rather than 0.023396847...)."""
        import numpy as np

        space = np.geomspace if self.scale == "log" else np.linspace
        return [float(f"{x:.6g}") for x in space(self.start, self.to, self.steps)]


class Perturb(_Strict):
    """Perturbed copies of a profile (``pwdsim.sweep.perturb``)."""

    spread: Annotated[Number, Field(gt=0, le=0.5)] = Field(
        description="Each relevant and irrelevant rate moves by a uniform draw in [-spread, "
        "spread].")
    copies: Annotated[StrictInt, Field(ge=1, le=MAX_COPIES)] = Field(description="How many copies.")
    seed: Annotated[StrictInt, Field(ge=0, lt=2**128)] = Field(
        default=0, description="Copy i draws from SeedSequence(seed, spawn_key=(i,)).")


class PerturbedProfile(_Strict):
    """An entry of ``profiles``: copies of a profile (a file, built-in name or folder)."""

    profile: StrictStr = Field(description="The profile copied: a file, folder or built-in name.")
    perturb: Perturb


class SweepFile(_Strict):
    """The top level of a sweep file."""

    description: StrictStr | None = Field(default=None, description="One line about the sweep.")
    experiment: StrictStr | None = Field(
        default=None, description="An experiment file (relative to this file) or built-in name: "
        "the settings every cell starts from.")
    settings: dict[StrictStr, Any] = Field(
        default_factory=dict, description="Settings every cell shares, over the experiment's.")
    axes: dict[StrictStr, Any] = Field(default_factory=dict, description="The grid's axes.")
    cells: list[dict[StrictStr, Any]] | None = Field(
        default=None, description="An explicit list of cells, each crossed with the axes' grid.")


@dataclass(frozen=True)
class Value:
    """One value of an axis, and where the file gives it (``path`` into the document)."""

    value: Any
    path: tuple


@dataclass(frozen=True)
class Spec:
    """A parsed sweep file. ``axes``: name -> its values, in file order (names as in a cell:
    ``profile``, ``engagement``, ``learner``, or a setting); ``cells``: the explicit cells,
    each ``{name: Value}``, or ``[{}]`` (one empty cell: the grid alone)."""

    path: Path
    text: str
    document: SweepFile
    positions: Positions
    settings: Any
    axes: dict[str, list[Value]]
    cells: list[dict[str, Value]]

    def at(self, path: tuple, message: str) -> Diagnostic:
        """An error at ``path`` of this file."""
        return at(self.path, self.positions, path, message)


def at(file: Path, positions: Positions, path: tuple, message: str, *, key: bool = False) -> Diagnostic:
    line, col = positions.of_key(path) if key else positions.of_value(path)
    return Diagnostic(str(file), line, col, "error", dotted(path), message)


def fail(diagnostics: list[Diagnostic]) -> None:
    """Raise the ``SettingsError`` of ``diagnostics``, in file order."""
    diagnostics = sorted(diagnostics, key=lambda d: (d.line, d.col))
    raise SettingsError(problems=[d.format() for d in diagnostics])


def setting_names() -> list[str]:
    from pwdsim.sim.settings import Settings

    return list(Settings.model_fields)


def parse_sweep(path: Path | str) -> Spec:
    """Read and check a sweep file. Raises ``SettingsError`` with one ``FILE:LINE:COL`` line
    per mistake: the YAML, the shape, an unknown axis or setting (with the names allowed), a
    value no cell could run with, an axis named twice."""
    # the text is kept (sweep.yaml in the results folder), so it is read here and parsed
    # apart, with the reader's own checks (size, binary content, UTF-8)
    from pwdsim.profiles.yamlio import MAX_SWEEP_NODES, _read_text, parse_yaml

    path = Path(path)
    try:
        text = _read_text(path, str(path))
        data, positions = parse_yaml(text, str(path), empty=EMPTY_SWEEP, spreadsheet=None,
                                      max_nodes=MAX_SWEEP_NODES)
    except ProfileError as exc:
        raise SettingsError(problems=exc.lines()) from None
    if not isinstance(data, dict):
        fail([at(path, positions, (), "the top level must be a mapping: description:, "
                 "settings:, cells: and axes:")])
    document = _validated(SweepFile, data, (), path, positions)
    settings = _base_settings(document, path, positions)
    problems: list[Diagnostic] = []
    axes: dict[str, list[Value]] = {}
    for name, given in document.axes.items():
        values = _axis(name, given, ("axes", name), path, positions, settings, problems)
        if values is not None:
            axes[_cell_name(name)] = values
    cells: list[dict[str, Value]] = []
    for i, entry in enumerate(document.cells if document.cells is not None else [{}]):
        cell = {}
        for name, given in entry.items():
            where = ("cells", i, name)
            axis = _cell_axis(name)
            if axis is None:
                problems.append(at(path, positions, where, _unknown(name, cell=True), key=True))
                continue
            if axis in axes:
                problems.append(at(path, positions, where, f"'{axis}' is an axis under axes: too; "
                                   "name it in cells: or in axes:, not both", key=True))
                continue
            if isinstance(given, list):
                problems.append(at(path, positions, where, "a cell gives one value of each axis; "
                                   "to sweep several, put them under axes:"))
                continue
            values = _axis(axis, given, where, path, positions, settings, problems)
            if values is not None:
                (cell[axis],) = values if len(values) == 1 else (None,)
                if cell[axis] is None:  # a range in a cell
                    problems.append(at(path, positions, where, "a cell gives one value of each "
                                       "axis; to sweep a range, put it under axes:"))
        cells.append(cell)
    if document.cells is not None and not document.cells:
        problems.append(at(path, positions, ("cells",), "cells: is empty; list cells, or leave "
                           "it out to run the grid of axes:"))
    if "profile" not in axes and not all("profile" in c for c in cells) and not problems:
        problems.append(at(path, positions, ("axes",) if "axes" in data else (),
                           "no profiles: name them under axes: (profiles: [mci, moderate]) or "
                           "give each cell its profile:"))
    if problems:
        fail(problems)
    return Spec(path, text, document, positions, settings, axes, cells)


def _validated(model: type, data: Any, prefix: tuple, file: Path, positions: Positions, *,
               settings: bool = False):
    """``model.model_validate(data)``; ``SettingsError`` with every mistake, at its line."""
    problems: list[Diagnostic] = []
    result = validate_at(model, data, prefix, file, positions, problems, settings=settings)
    if problems:
        fail(problems)
    return result


def validate_at(model: type, data: Any, prefix: tuple, file: Path, positions: Positions,
                problems: list[Diagnostic], *, settings: bool = False):
    """``model.model_validate(data)`` for the part of a document at ``prefix``; on failure
    ``None``, and each mistake appended to ``problems`` with its position in the file."""
    from pydantic import ValidationError

    from pwdsim.profiles.diagnostics import from_validation_error

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        n = len(prefix)
        below = Positions({k[n:]: v for k, v in positions.keys.items() if k[:n] == prefix},
                          {k[n:]: v for k, v in positions.values.items() if k[:n] == prefix})
        for d in from_validation_error(exc, file=str(file), data=data, positions=below,
                                       model=model, settings=settings):
            head = dotted(prefix)
            where = head + ("" if not d.where or d.where.startswith("[") or not head else ".") + d.where
            problems.append(replace(d, where=where))
        return None


def _base_settings(document: SweepFile, file: Path, positions: Positions):
    """The settings every cell starts from: defaults, the experiment, ``settings:``."""
    from pwdsim.sim.settings import Settings
    from pwdsim.sim.settings_file import load_settings

    base: dict[str, Any] = {}
    if document.experiment is not None:
        spec = document.experiment
        beside = file.parent / spec
        base = load_settings(beside if beside.is_file() else spec).model_dump()
    problems: list[Diagnostic] = []
    for name in document.settings:
        if name not in Settings.model_fields:
            problems.append(at(file, positions, ("settings", name), _unknown(name, setting=True),
                               key=True))
    if problems:
        fail(problems)
    merged = {**base, **document.settings}
    # a mistake can only be in settings: (the experiment's values were checked as it was read)
    return _validated(Settings, merged, ("settings",), file, positions, settings=True)


def setting_error(name: str, value: Any, settings) -> str | None:
    """What is wrong with ``value`` as setting ``name`` over ``settings``, or ``None``: the
    message ``pwdsim train`` would give, without its place (the caller knows it)."""
    from pydantic import ValidationError

    from pwdsim.profiles.diagnostics import from_validation_error
    from pwdsim.sim.settings import Settings

    data = {**settings.model_dump(), name: value}
    try:
        Settings.model_validate(data)
    except ValidationError as exc:
        found = from_validation_error(exc, file="", data=data, positions=Positions(),
                                      model=Settings, settings=True)
        return "; ".join(f"{d.where.removeprefix(name + '.')}: {d.message}"
                         if d.where not in ("", name) else d.message for d in found[:3]) \
            if found else str(exc)
    return None


def _cell_name(axis: str) -> str:
    return SPECIAL_AXES.get(axis, axis)


def _cell_axis(name: str) -> str | None:
    """The axis a cell's key names: ``profile``, ``engagement``, ``learner`` or a setting."""
    if name in SPECIAL_AXES.values() or name in setting_names():
        return "learner" if name == "agent" else name
    return None


def _unknown(name: str, *, cell: bool = False, setting: bool = False) -> str:
    settings = setting_names()
    special = [] if setting else (list(SPECIAL_AXES.values()) if cell else list(SPECIAL_AXES))
    kind = "a setting" if setting else ("a cell's axis" if cell else "an axis")
    return (f"'{name[:40]}' is not {kind}{did_you_mean(name, special + settings)}; "
            + (f"the axes are {', '.join(special)}, or a setting: " if special else "the settings are ")
            + ", ".join(settings))


def _axis(name: str, given: Any, where: tuple, file: Path, positions: Positions, settings,
          problems: list[Diagnostic]) -> list[Value] | None:
    """The values of one axis (a list, one value, or a range), each checked on its own."""
    axis = _cell_name(name)
    if axis == "agent":
        axis = "learner"
    if axis not in ("profile", "engagement", "learner") and axis not in setting_names():
        problems.append(at(file, positions, where, _unknown(name), key=True))
        return None
    if isinstance(given, dict) and axis not in ("profile",):
        if axis in ("engagement", "learner"):
            problems.append(at(file, positions, where, f"expected a list of {axis} names"))
            return None
        rng = validate_at(Range, given, where, file, positions, problems)
        if rng is None:
            return None
        values = [Value(v, where) for v in rng.values()]
        if len(set(v.value for v in values)) < len(values):
            problems.append(at(file, positions, where, "the range repeats values at 6 significant "
                               "digits; use fewer steps"))
            return None
    elif isinstance(given, list):
        if not given:
            problems.append(at(file, positions, where, "an axis needs at least one value"))
            return None
        values = [Value(v, (*where, i)) for i, v in enumerate(given)]
    else:
        values = [Value(given, where)]
    ok = True
    for v in values:
        message = _check_value(axis, v.value, settings)
        if message is not None:
            problems.append(at(file, positions, v.path, message))
            ok = False
        elif axis == "profile" and isinstance(v.value, dict):
            if validate_at(PerturbedProfile, v.value, v.path, file, positions, problems) is None:
                ok = False
        elif axis not in ("profile", "engagement", "learner"):
            message = setting_error(axis, v.value, settings)
            if message is not None:
                problems.append(at(file, positions, v.path, message))
                ok = False
    seen: dict[str, tuple] = {}
    for v in values:
        text = repr(v.value)
        if text in seen and not isinstance(v.value, dict):
            problems.append(at(file, positions, v.path, f"{short(v.value)} is given twice in "
                               "this axis"))
            ok = False
        seen[text] = v.path
    return values if ok else None


def _check_value(axis: str, value: Any, settings) -> str | None:
    """What is wrong with one value of a special axis, or ``None``."""
    from pwdsim.sim.learners import LEARNER_NAMES

    if axis == "engagement":
        if value not in ENGAGEMENT_VALUES:
            return (f"{short(value)} is not an engagement level"
                    f"{did_you_mean(str(value), list(ENGAGEMENT_VALUES))}; use "
                    f"{', '.join(ENGAGEMENT_VALUES)}")
    elif axis == "learner":
        if value not in LEARNER_NAMES:
            return (f"{short(value)} is not a learner{did_you_mean(str(value), list(LEARNER_NAMES))}"
                    f"; use one of {', '.join(LEARNER_NAMES)}")
    elif axis == "profile":
        if not isinstance(value, (str, dict)):
            return (f"expected a profile (a file, folder or built-in name) or {{profile: NAME, "
                    f"perturb: {{spread, copies, seed}}}}, found {short(value)}")
    return None

