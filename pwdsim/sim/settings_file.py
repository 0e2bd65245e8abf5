"""The settings of a run: defaults, an experiment file (YAML, read with the line of every
mistake) and command-line overrides, validated into one ``Settings``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pwdsim.errors import ProfileError, SettingsError
from pwdsim.profiles.diagnostics import Positions, from_validation_error
from pwdsim.sim.settings import Settings

EMPTY_EXPERIMENT = "an experiment file holds settings such as 'epochs: 100' (see experiments/paper.yaml)"


def read_experiment_file(path: Path) -> tuple[dict[str, Any], Positions]:
    """The settings an experiment file gives, and their positions; ``SettingsError`` if the
    file cannot be read or is not a mapping."""
    from pwdsim.profiles.yamlio import read_yaml

    try:
        data, positions = read_yaml(path, empty=EMPTY_EXPERIMENT)
    except ProfileError as exc:
        raise SettingsError(problems=exc.lines()) from None
    if not isinstance(data, dict):
        raise SettingsError(problems=[
            f"{path}:1:1: error: the top level must be a mapping of settings such as 'epochs: 100'"
        ])
    return data, positions


def settings_from(
    data: dict[str, Any],
    *,
    source: Path | None = None,
    positions: Positions | None = None,
    cli: set[str] = frozenset(),
) -> Settings:
    """Validate settings; every mistake is one line of the ``SettingsError``. A mistake in a
    value the command line gave is named as its option (``--epsilon``), else by file and line."""
    from pydantic import ValidationError

    try:
        return Settings.model_validate(data)
    except ValidationError as exc:
        diagnostics = from_validation_error(
            exc, file=str(source or "<options>"), data=data,
            positions=positions or Positions(), model=Settings,
        )
    lines = []
    for diag in diagnostics:
        top = diag.where.split(".")[0].split("[")[0]
        if top in cli or source is None:
            option = "--" + top.replace("_", "-")
            lines.append(f"error: {option}: {diag.message}")
        else:
            lines.append(diag.format())
    raise SettingsError(problems=lines)


def load_settings(experiment: Path | None = None, **overrides: Any) -> Settings:
    """The settings of a run: defaults, overlaid by an experiment file, overlaid by the given
    overrides (options a command line gave; ``None`` means "not given").

    Raises ``SettingsError`` naming the file, line and field of each mistake.
    """
    data: dict[str, Any] = {}
    positions = None
    if experiment is not None:
        data, positions = read_experiment_file(experiment)
    given = {k: v for k, v in overrides.items() if v is not None}
    return settings_from({**data, **given}, source=experiment, positions=positions, cli=set(given))
