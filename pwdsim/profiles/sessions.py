"""The rules of a profile's ``dynamics`` section that compare it with the rest of the profile.

The pydantic models (``pwdsim.profiles.model``) check each row alone: its keys, its numbers,
its sum. These rules need the whole profile: every engagement level the dynamics name must be
one the profile has responses for, and every level it has needs its rows; a progression's
target must exist, be valid, have the same levels, and should not be of higher cognition.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from pwdsim.profiles.diagnostics import Diagnostic, Positions, dotted
from pwdsim.vocab import COGNITION_LEVELS, DIFFICULTIES, ENGAGEMENT_LEVELS

#: The outcome rows of each level, as the format names them.
ROWS = ("no_follow_up", "relevant", "irrelevant", "none")


def dynamics_rules(profile: Any, positions: Positions, file: str, folder: Path | None,
                   load: Callable[[Any], Any]) -> list[Diagnostic]:
    """Every problem of ``profile.dynamics`` against the rest of ``profile`` (none without
    dynamics). ``folder``: where the profile's file is, for a progression target's path;
    ``load``: ``pwdsim.profiles.check.load_profile`` (passed in, not imported: the checker
    imports this module)."""
    dynamics = profile.dynamics
    if dynamics is None:
        return []
    found: list[Diagnostic] = []

    def error(path: tuple, message: str, *, at_key: bool = True) -> None:
        line, col = positions.of_key(path) if at_key else positions.of_value(path)
        found.append(Diagnostic(file, line, col, "error", dotted(path), message))

    have = set(profile.levels)
    levels_text = ", ".join(profile.levels)
    for level in ENGAGEMENT_LEVELS:
        rows = getattr(dynamics.engagement, level)
        if rows is None and level in have:
            error(("dynamics", "engagement"), f"missing the rows of the {level} level; every level "
                  f"of responses ({levels_text}) needs its rows (no_follow_up, relevant, "
                  "irrelevant, none)", at_key=False)
        elif rows is not None and level not in have:
            error(("dynamics", "engagement", level), f"the profile has no {level} responses; "
                  f"remove these rows or add responses.{level}")
    for level, p in dynamics.start.given().items():
        if p > 0 and level not in have:
            error(("dynamics", "start", level), f"a session cannot start at {level} engagement: "
                  f"the profile has no {level} responses (it has {levels_text})")
    for level in profile.levels:
        rows = getattr(dynamics.engagement, level)
        if rows is None:
            continue
        for row in ROWS:
            outcome = getattr(rows, row)
            forms = [((), outcome)] if outcome.easy is None else [
                ((d,), getattr(outcome, d)) for d in DIFFICULTIES]
            for extra, dist in forms:
                for target, p in dist.given().items():
                    if p > 0 and target not in have:
                        error(("dynamics", "engagement", level, row, *extra, target),
                              f"leads to {target} engagement, which the profile has no responses "
                              f"for (it has {levels_text}); set it to 0 or add responses.{target}")
    if dynamics.progression is not None:
        found += _progression_rules(profile, positions, file, folder, load)
    return found


def _progression_rules(profile: Any, positions: Positions, file: str, folder: Path | None,
                       load: Callable[[Any], Any]) -> list[Diagnostic]:
    from pwdsim.errors import ProfileError

    path = ("dynamics", "progression", "toward")
    line, col = positions.of_value(path)
    toward = profile.dynamics.progression.toward
    try:
        target = load_target(toward, folder, load)
    except ProfileError as exc:
        first = exc.lines()[0] if exc.lines() else "it cannot be read"
        return [Diagnostic(file, line, col, "error", dotted(path),
                           f"the profile to decline toward, {toward!r}, is not usable: {first}")]
    profile.set_target(target)
    problems = []
    missing = [lvl for lvl in profile.levels if lvl not in target.levels]
    if missing:
        problems.append(Diagnostic(file, line, col, "error", dotted(path),
                                   f"{target.name!r} lacks the {', '.join(missing)} engagement "
                                   "level(s) this profile has; both need the same levels"))
    if COGNITION_LEVELS.index(target.cognition) < COGNITION_LEVELS.index(profile.cognition):
        problems.append(Diagnostic(file, line, col, "warning", dotted(path),
                                   f"{target.name!r} has higher cognition "
                                   f"({target.cognition}) than "
                                   f"this profile ({profile.cognition}): this describes an "
                                   "improvement, not a decline"))
    return problems


def load_target(toward: str, folder: Path | None, load: Callable[[Any], Any]):
    """The profile a progression declines toward, read with ``load``: a built-in name, or a
    path (relative to ``folder``, the declining profile's own folder, when known).
    ``ProfileError`` if it cannot be loaded."""
    from pwdsim.profiles.builtin import builtin_profiles

    if toward in builtin_profiles():
        return load(toward)
    path = Path(toward)
    if folder is not None and not path.is_absolute():
        path = folder / path
    return load(path)
