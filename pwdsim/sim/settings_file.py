"""The settings of a run: defaults, an experiment file (YAML, read with the line of every
mistake) and command-line overrides, validated into one ``Settings``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pwdsim.errors import ProfileError, SettingsError
from pwdsim.profiles.diagnostics import Positions, did_you_mean, from_validation_error
from pwdsim.sim.settings import Settings

EMPTY_EXPERIMENT = "an experiment file holds settings such as 'epochs: 100' (see experiments/paper.yaml)"


def builtin_experiments() -> dict[str, Path]:
    """Built-in experiment names -> their files (``paper``: the paper's settings). The
    ``sweep-*.yaml`` files beside them are sweeps (``pwdsim sweep``), not experiments."""
    from pwdsim.profiles.builtin import data_dir

    return {p.stem: p for p in sorted(data_dir("experiments").glob("*.yaml"))
            if not p.stem.startswith("sweep-")}


def resolve_experiment(spec: str | Path) -> Path:
    """The file an ``--experiment`` argument means: a path, else a built-in experiment's name,
    as a profile argument is a path or a built-in user. ``SettingsError`` for a name that is
    neither, listing the built-in experiments; a path that does not exist is returned, so that
    reading it reports the file."""
    path = Path(spec)
    try:
        exists = path.exists()
    except (OSError, ValueError):  # a name the system refuses to look up (too long, a NUL)
        exists = False
    if path.suffix in (".yaml", ".yml") or len(path.parts) > 1 or exists:
        return path
    builtin = builtin_experiments()
    if str(spec) in builtin:
        return builtin[str(spec)]
    raise SettingsError(
        f"--experiment: '{str(spec)[:60]}' is neither a file nor a built-in experiment"
        f"{did_you_mean(str(spec), list(builtin))}; give the path of an experiment file, or "
        f"one of: {', '.join(builtin) or '(none installed)'}"
    )


def read_experiment_file(path: Path) -> tuple[dict[str, Any], Positions]:
    """The settings an experiment file gives, and their positions; ``SettingsError`` if the
    file cannot be read or is not a mapping."""
    from pwdsim.profiles.yamlio import read_yaml

    try:
        data, positions = read_yaml(path, empty=EMPTY_EXPERIMENT, spreadsheet=None, profile=False)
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
            positions=positions or Positions(), model=Settings, settings=True,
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


def load_settings(experiment: str | Path | None = None, **overrides: Any) -> Settings:
    """The settings of a run: defaults, overlaid by an experiment (a file, or the name of a
    built-in one such as ``"paper"``), overlaid by the given overrides (options a command line
    gave; ``None`` means "not given").

    Raises ``SettingsError`` naming the file, line and field of each mistake.
    """
    from pwdsim.sim.defaults import CONSENT_KEY

    data: dict[str, Any] = {}
    positions = None
    if experiment is not None:
        experiment = resolve_experiment(experiment)
        data, positions = read_experiment_file(experiment)
        consent = data.pop(CONSENT_KEY, False)  # read by pwdsim.sim.work.consented
        if not isinstance(consent, bool):
            line, col = positions.of_value((CONSENT_KEY,))
            raise SettingsError(problems=[f"{experiment}:{line}:{col}: error: {CONSENT_KEY}: "
                                          "write true or false"])
    given = {k: v for k, v in overrides.items() if v is not None}
    return settings_from({**data, **given}, source=experiment, positions=positions, cli=set(given))
