"""Experiment files: the settings of a run written as YAML, read with the line of every mistake."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pwdsim.diagnostics import Positions, from_validation_error
from pwdsim.errors import ProfileError, SettingsError

EMPTY_EXPERIMENT = "an experiment file holds settings such as 'epochs: 100' (see experiments/paper.yaml)"


def read_experiment_file(path: Path) -> tuple[dict[str, Any], Positions]:
    """The settings an experiment file gives, and their positions; ``SettingsError`` if the
    file cannot be read or is not a mapping."""
    from pwdsim.yamlio import read_yaml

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
):
    """Validate settings; every mistake is one line of the ``SettingsError``. A mistake in a
    value the command line gave is named as its option (``--epsilon``), else by file and line."""
    from pydantic import ValidationError

    from pwdsim.settings import Settings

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
