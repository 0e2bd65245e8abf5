"""One command's training: the profiles with the text they were read from, and ``run_experiment``.

A ``Run`` is everything one command trained: profiles (with the text they were read from),
the settings, the learners, and one ``TrainResult`` per (profile, agent), profile-major. The
result files of ``pwdsim.results`` are written from it, and ``pwdsim.results.rerun`` replays
one from its record.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from pwdsim.errors import ResultsError


@dataclass(frozen=True, eq=False)
class ProfileSource:
    """A profile and the text it was built from: ``spec`` what the user gave (a path or a
    built-in name), ``path`` the file it resolved to (absolute; ``None`` for a profile made in
    Python), ``content`` its text and ``sha256`` the hash of that text in UTF-8. ``target``:
    for a profile whose cognition declines, the profile it declines toward, recorded the same
    way, so that a replay needs neither file."""

    spec: str
    path: str | None
    content: str
    sha256: str
    profile: Any
    target: ProfileSource | None = None

    @property
    def name(self) -> str:
        return self.profile.name


def text_hash(text: str) -> str:
    """The sha256 of ``text`` in UTF-8, as hex."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def profile_from_content(content: str, display: str, folder: Path | None = None,
                         target: Any = None):
    """The validated ``Profile`` in ``content`` (YAML text); ``ProfileError`` with every
    diagnostic, named ``display``, when it is invalid. ``folder``: where the text's file is (a
    relative progression target is found there); ``target``: the ``Profile`` a progression
    declines toward, instead of loading it (a replay's, from its record)."""
    from pwdsim.errors import ProfileError
    from pwdsim.profiles.check import check_data
    from pwdsim.profiles.yamlio import parse_yaml

    data, positions = parse_yaml(content, display)
    load = None if target is None else (lambda _spec: target)
    report = check_data(data, positions, display, folder, load)
    if report.errors:
        raise ProfileError(report.errors)
    return report.profile


def profile_source(spec: Any) -> ProfileSource:
    """Load a profile (a path, a built-in name, or a ``Profile``) with the text it comes from.

    The profile trained is the one parsed from the recorded text, so that the record and the
    run cannot disagree. A ``Profile`` made in Python is recorded as its YAML dump.
    """
    import yaml

    from pwdsim.profiles.builtin import resolve_profile
    from pwdsim.profiles.check import load_profile
    from pwdsim.profiles.model import Profile

    if isinstance(spec, Profile):
        content = yaml.safe_dump(spec.model_dump(mode="json", exclude_none=True), sort_keys=False)
        target = _target_source(spec, spec.folder)
        return ProfileSource(spec.name, None, content, text_hash(content),
                             profile_from_content(content, spec.name, spec.folder,
                                                  target and target.profile), target)
    loaded = load_profile(spec)  # every problem reported as the other commands report it
    path = resolve_profile(spec)
    try:
        content = path.read_bytes().decode("utf-8-sig")
    except (OSError, UnicodeDecodeError):  # it just read; a race with an editor at most
        raise ResultsError(f"{path}: cannot be read again to record it; try again") from None
    target = _target_source(loaded, path.parent)
    profile = profile_from_content(content, str(spec), path.parent, target and target.profile)
    if profile != loaded:
        raise ResultsError(f"{path} changed while it was read; try again")
    return ProfileSource(str(spec), str(path.resolve()), content, text_hash(content), profile,
                         target)


def _target_source(profile: Any, folder: Path | None) -> ProfileSource | None:
    """The recorded source of the profile ``profile``'s progression declines toward (None
    without one): a built-in name or a path relative to ``folder``, as the checker finds it."""
    from pwdsim.profiles.builtin import builtin_profiles

    dynamics = profile.dynamics
    if dynamics is None or dynamics.progression is None:
        return None
    toward = dynamics.progression.toward
    if toward in builtin_profiles() or folder is None or Path(toward).is_absolute():
        found = profile_source(toward)
    else:
        found = profile_source(str(folder / toward))
    return ProfileSource(toward, found.path, found.content, found.sha256, found.profile)


@dataclass(frozen=True, eq=False)
class Run:
    """One command's training: ``results`` holds one ``TrainResult`` per (profile, agent),
    profile-major in the order of ``sources`` and ``agents``. ``settings`` are the settings of
    ``agents[0]``; each agent's differ only in ``agent``. ``engagement`` is the level trained,
    ``None`` for every level each profile has. Times are UTC."""

    command: str
    argv: tuple[str, ...]
    settings: Any
    agents: tuple[str, ...]
    engagement: str | None
    chunk_size: int
    sources: tuple[ProfileSource, ...]
    results: tuple[Any, ...]
    started: datetime
    finished: datetime

    def result(self, profile: str, agent: str):
        """The ``TrainResult`` of one profile (by name) and agent."""
        for result in self.results:
            if result.profile_name == profile and result.agent == agent:
                return result
        raise KeyError((profile, agent))


def refuse_duplicate_names(sources: Sequence[ProfileSource]) -> None:
    """``ProfileError`` naming both files, and the line of each ``name:``, when two profiles
    share a name: their table columns and result rows could not be told apart."""
    if len({s.name for s in sources}) == len(sources):
        return
    from pathlib import Path

    from pwdsim.errors import ProfileError
    from pwdsim.profiles.check import duplicate_names
    from pwdsim.profiles.yamlio import parse_yaml

    entries, shown = [], {}
    for k, source in enumerate(sources):
        if source.path is None:
            file = f"profile {k + 1} (made in Python)"
        else:  # one file, however it was given: its path, or the built-in it is
            file = shown.setdefault(source.path, source.spec if Path(source.spec).exists()
                                    else source.path)
        _, positions = parse_yaml(source.content, file)
        entries.append((file, source.name, positions.of_value(("name",))))
    raise ProfileError([diagnostic for _, diagnostic in duplicate_names(entries)])


def settings_for(settings: Any, agent: str):
    """``settings`` with ``agent`` as the learner, validated."""
    from pwdsim.sim.settings_file import settings_from

    return settings_from({**settings.model_dump(), "agent": agent}, cli={"agent"})


def run_experiment(
    sources: Sequence[ProfileSource],
    settings: Any,
    *,
    agents: Sequence[str] | None = None,
    engagement: str | None = None,
    command: str = "python",
    argv: Sequence[str] = (),
    workers: int | None = None,
    keep_curves: bool = False,
    progress: Callable[[int, int], None] | None = None,
    chunk_size: int | None = None,
    confirm: bool = True,
) -> Run:
    """Train every profile of ``sources`` with every learner of ``agents`` (default: the
    settings' one) at ``engagement`` (``None``: every level each has).

    ``progress(done, total)`` counts replica-epochs over the whole run. ``keep_curves`` keeps
    the per-replica curves that ``metrics.csv`` needs. ``command`` and ``argv`` are recorded.
    Without ``confirm``, a run over ``WORK_LIMIT`` turns is refused before it starts
    (``pwdsim.sim.work.check_work``: ``SettingsError`` with the estimate).
    """
    from pwdsim.sim.experiment import CHUNK_SIZE, train
    from pwdsim.sim.model.mdp import check_engagement

    refuse_duplicate_names(sources)
    agents = tuple(agents or (settings.agent,))
    per_agent = [settings_for(settings, a) for a in agents]
    chunk_size = CHUNK_SIZE if chunk_size is None else chunk_size
    levels = []
    for source in sources:
        if engagement is not None:
            check_engagement(source.profile, engagement)
        levels.append(len(source.profile.levels) if engagement is None else 1)
    from pwdsim.sim.work import check_work, training_work

    check_work(training_work([s.profile for s in sources], settings, engagement=engagement,
                             learners=len(agents)), confirm)
    total = sum(levels) * len(agents) * settings.seeds * settings.epochs
    done_before = 0

    def advance(done: int, _total: int) -> None:
        if progress is not None:
            progress(done_before + done, total)

    started = _now()
    results = []
    for source, n_levels in zip(sources, levels):
        for agent_settings in per_agent:
            results.append(train(source.profile, agent_settings, engagement, workers=workers,
                                 keep_curves=keep_curves, progress=advance, chunk_size=chunk_size))
            done_before += n_levels * settings.seeds * settings.epochs
    return Run(command, tuple(argv), per_agent[0], agents, engagement, chunk_size,
               tuple(sources), tuple(results), started, _now())


def _now() -> datetime:
    return datetime.now(timezone.utc)
