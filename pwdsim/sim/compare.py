"""Comparing learners on the same simulated people: which finds the right follow-up, how fast.

``compare`` trains every learner asked for on every profile and engagement level, with the
same settings and the same replica seeds (replica k of each learner meets the same person
with the same root seed; the learners draw differently, so their outcomes are not coupled
draw by draw), and summarises each run by the four numbers of ``LearnerSummary``.
Nothing here imports numba: training does, when it runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pwdsim.errors import SettingsError
from pwdsim.sim.experiment import LevelResult, train
from pwdsim.sim.learners import LEARNER_NAMES

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class LearnerSummary:
    """One learner's run at one level, in the numbers ``pwdsim compare`` prints.

    ``correct_rate``: the share of replicas whose recommended action at the end is exactly
    optimal; ``regret_mean`` and ``regret_ci``: the cumulative regret over the whole run
    (mean over replicas, 95% Student t interval, ``None`` for one replica); ``last_return``:
    the mean return of the last epoch; ``median_epoch_optimal``: the median first epoch from
    which the recommended action stays optimal (``inf``: fewer than half the replicas end
    optimal); ``hidden_gap``, on sessions, the belief-space optimum (the best a robot that
    cannot see engagement can expect) minus ``last_return``, and its 95% interval
    ``hidden_gap_ci`` (None elsewhere).
    """

    agent: str
    correct_rate: float
    regret_mean: float
    regret_ci: tuple[float, float] | None
    last_return: float
    median_epoch_optimal: float
    hidden_gap: float | None = None
    hidden_gap_ci: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class CompareRow:
    """One profile at one engagement level: each learner's ``LevelResult``, in the order
    asked for; ``hidden``, for a profile with sessions, the belief-space optimum of its
    session as the person is at the end of training (``hidden_value``: the certified lower
    bound, the value of a policy a blind robot can play), else None."""

    profile_name: str
    cognition: str
    engagement: str
    results: dict[str, LevelResult]
    hidden: float | None = None

    @property
    def solution(self):
        return next(iter(self.results.values())).solution

    def summaries(self) -> list[LearnerSummary]:
        return [summarise(agent, level, self.hidden) for agent, level in self.results.items()]


@dataclass(frozen=True, eq=False)
class Comparison:
    """A comparison: its settings (``agent`` aside), the learners, and one row per profile
    and level, profiles in the order given, levels most engaged first."""

    settings: object
    agents: tuple[str, ...]
    rows: list[CompareRow]


def summarise(agent: str, level: LevelResult, hidden: float | None = None) -> LearnerSummary:
    """The ``LearnerSummary`` of one learner's ``LevelResult`` (``hidden``: the belief-space
    optimum of a session row)."""
    regret = level.curves["cumulative_regret"]
    low, high = float(regret.low[-1]), float(regret.high[-1])
    ret = level.curves["average_return"]
    gap = gap_ci = None
    if hidden is not None:
        gap = hidden - float(ret.mean[-1])
        if not math.isnan(float(ret.low[-1])):
            gap_ci = (hidden - float(ret.high[-1]), hidden - float(ret.low[-1]))
    return LearnerSummary(
        agent=agent,
        correct_rate=level.correct_rate(),
        regret_mean=float(regret.mean[-1]),
        regret_ci=None if math.isnan(low) else (low, high),
        last_return=float(level.curves["average_return"].mean[-1]),
        median_epoch_optimal=level.median_optimal_epoch(),
        hidden_gap=gap,
        hidden_gap_ci=gap_ci,
    )


def hidden_value(profile, settings) -> float | None:
    """The belief-space optimum under ``settings`` of ``profile``'s session as the person is
    at the end of training (the last session's, for a person who declines: what the last
    epoch's return is compared with, as the oracle's is); None for a profile without
    sessions."""
    if profile.dynamics is None:
        return None
    from pwdsim.sim.exact.oracle import hidden_solution, session_references
    from pwdsim.sim.model.session import final_session

    session, _ = session_references(profile, settings, "outcome")
    return float(hidden_solution(session, final_session(session, settings))[1].lower)


def parse_agents(given: str | Sequence[str] | None,
                 default: Sequence[str] = LEARNER_NAMES) -> tuple[str, ...]:
    """Learners as a command line names them, ``--agent`` repeated or comma-separated:
    ``["ucb1,thompson", "sarsa"]`` (or ``"ucb1,thompson,sarsa"``) -> ``("ucb1", "thompson",
    "sarsa")``, each once, in the order given; ``None`` or ``[]`` -> ``default``. Raises
    ``SettingsError`` naming each unknown learner (with the closest name) and the known ones."""
    from pwdsim.profiles.diagnostics import did_you_mean

    if not given:
        return tuple(default)
    parts = [given] if isinstance(given, str) else list(given)
    names = tuple(dict.fromkeys(n.strip() for part in parts for n in part.split(",") if n.strip()))
    unknown = [n for n in names if n not in LEARNER_NAMES]
    if unknown or not names:
        named = "; ".join(f"'{n[:40]}' is not a learner{did_you_mean(n, list(LEARNER_NAMES))}"
                          for n in unknown)
        raise SettingsError(
            f"--agent: {named or 'no learner given'}; give one or more of "
            f"{', '.join(LEARNER_NAMES)} (repeat --agent, or separate the names with commas)"
        )
    return names


def default_agents(profiles: Sequence) -> tuple[str, ...]:
    """The learners ``compare`` runs when none is named: every registered learner that runs
    on each of ``profiles`` (one-step ones, or ones with sessions; ``LearnerSpec.models``)."""
    from pwdsim.sim.learners import LEARNERS

    kinds = {"one-step" if p.dynamics is None else "sessions" for p in profiles}
    return tuple(n for n, spec in LEARNERS.items() if kinds <= set(spec.models))


def compare(
    profiles: Sequence,
    settings,
    agents: Sequence[str] | None = None,
    engagement: str | None = None,
    *,
    workers: int | None = None,
    progress: Progress | None = None,
) -> Comparison:
    """Train each of ``agents`` on each profile at ``engagement`` (every level when ``None``)
    with ``settings`` (its ``agent`` replaced). ``profiles``: paths, built-in names or
    ``Profile`` objects. ``agents`` None: every learner that runs on all the profiles
    (``default_agents``), as ``pwdsim compare`` runs. ``progress(agent, done, total)`` follows each training run. Raises
    ``SettingsError`` as ``train`` does, and ``ProfileError`` naming both when two profiles
    share a name (their rows could not be told apart)."""
    from pwdsim.sim.run import profile_source, refuse_duplicate_names

    sources = [profile_source(p) for p in profiles]
    refuse_duplicate_names(sources)
    profiles = [s.profile for s in sources]
    if agents is None:
        agents = default_agents(profiles)
    runs = {}
    for agent in agents:
        learner_settings = settings.model_copy(update={"agent": agent})
        for j, profile in enumerate(profiles):
            report = None if progress is None else (lambda d, t, a=agent: progress(a, d, t))
            runs[agent, j] = train(profile, learner_settings, engagement,
                                   workers=workers, progress=report)
    rows = []
    for j, profile in enumerate(profiles):
        hidden = hidden_value(profile, settings)
        for i, level in enumerate(runs[agents[0], j].levels):
            rows.append(CompareRow(profile.name, profile.cognition, level.engagement,
                                   {a: runs[a, j].levels[i] for a in agents}, hidden))
    return Comparison(settings, tuple(agents), rows)


def comparison_of(run) -> Comparison:
    """The ``Comparison`` of a ``pwdsim.sim.run.Run`` that trained several learners (its
    results profile-major, learners in ``run.agents`` order), as ``pwdsim compare`` does."""
    rows = []
    for source in run.sources:
        per_agent = {a: run.result(source.name, a) for a in run.agents}
        first = per_agent[run.agents[0]]
        hidden = hidden_value(source.profile, run.settings)
        for i, level in enumerate(first.levels):
            rows.append(CompareRow(source.name, source.profile.cognition, level.engagement,
                                   {a: per_agent[a].levels[i] for a in run.agents}, hidden))
    return Comparison(run.settings, tuple(run.agents), rows)
