"""Result files of a run: what was trained, and the files a results folder holds.

A ``Run`` is everything one command trained: profiles (with the text they were read from),
the settings, the learners, and one ``TrainResult`` per (profile, agent), profile-major. From
it come the files of a results folder (``pwdsim train/table/plot --out DIR``):

- ``metrics.csv``: tidy, one row per (profile, engagement, agent, replica, epoch), every
  per-epoch metric a column, each number written as Python's ``repr`` of the float (the
  shortest text that reads back to the same bits), so equal text means bit-identical numbers;
- ``policy.csv``: per (profile, engagement, agent, action): the share of replicas whose final
  greedy action it is, its exact value Q* and whether it is optimal;
- ``summary.json``: what the command's ``--json`` prints;
- ``run.json``: the record that replays the run anywhere (``pwdsim.record``).

Replicas are numbered from 0 (replica k is spawn key (k,) of the root seed), epochs from 1.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from pwdsim.errors import ResultsError

#: The files of a results folder, in the order they are listed.
METRICS_FILE = "metrics.csv"
POLICY_FILE = "policy.csv"
SUMMARY_FILE = "summary.json"
RECORD_FILE = "run.json"

#: The key columns of ``metrics.csv``, before one column per metric.
METRICS_KEYS: tuple[str, ...] = ("profile", "engagement", "agent", "replica", "epoch")

#: The columns of ``policy.csv``.
POLICY_COLUMNS: tuple[str, ...] = (
    "profile", "engagement", "agent", "action", "rate", "difficulty", "share", "replicas",
    "q_star", "optimal", "regret",
)


@dataclass(frozen=True, eq=False)
class ProfileSource:
    """A profile and the text it was built from: ``spec`` what the user gave (a path or a
    built-in name), ``path`` the file it resolved to (absolute; ``None`` for a profile made in
    Python), ``content`` its text and ``sha256`` the hash of that text in UTF-8."""

    spec: str
    path: str | None
    content: str
    sha256: str
    profile: Any

    @property
    def name(self) -> str:
        return self.profile.name


def text_hash(text: str) -> str:
    """The sha256 of ``text`` in UTF-8, as hex."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def profile_from_content(content: str, display: str):
    """The validated ``Profile`` in ``content`` (YAML text); ``ProfileError`` with every
    diagnostic, named ``display``, when it is invalid."""
    from pwdsim.check import check_data
    from pwdsim.errors import ProfileError
    from pwdsim.yamlio import parse_yaml

    data, positions = parse_yaml(content, display)
    report = check_data(data, positions, display)
    if report.errors:
        raise ProfileError(report.errors)
    return report.profile


def profile_source(spec: Any) -> ProfileSource:
    """Load a profile (a path, a built-in name, or a ``Profile``) with the text it comes from.

    The profile trained is the one parsed from the recorded text, so that the record and the
    run cannot disagree. A ``Profile`` made in Python is recorded as its YAML dump.
    """
    import yaml

    from pwdsim.builtin import resolve_profile
    from pwdsim.check import load_profile
    from pwdsim.profile import Profile

    if isinstance(spec, Profile):
        content = yaml.safe_dump(spec.model_dump(mode="json", exclude_none=True), sort_keys=False)
        return ProfileSource(spec.name, None, content, text_hash(content),
                             profile_from_content(content, spec.name))
    loaded = load_profile(spec)  # every problem reported as the other commands report it
    path = resolve_profile(spec)
    try:
        content = path.read_bytes().decode("utf-8-sig")
    except (OSError, UnicodeDecodeError):  # it just read; a race with an editor at most
        raise ResultsError(f"{path}: cannot be read again to record it; try again") from None
    profile = profile_from_content(content, str(spec))
    if profile != loaded:
        raise ResultsError(f"{path} changed while it was read; try again")
    return ProfileSource(str(spec), str(path.resolve()), content, text_hash(content), profile)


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


def settings_for(settings: Any, agent: str):
    """``settings`` with ``agent`` as the learner, validated."""
    from pwdsim.settings_file import settings_from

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
) -> Run:
    """Train every profile of ``sources`` with every learner of ``agents`` (default: the
    settings' one) at ``engagement`` (``None``: every level each has).

    ``progress(done, total)`` counts replica-epochs over the whole run. ``keep_curves`` keeps
    the per-replica curves that ``metrics.csv`` needs. ``command`` and ``argv`` are recorded.
    """
    from pwdsim.experiment import CHUNK_SIZE, train
    from pwdsim.mdp import check_engagement

    agents = tuple(agents or (settings.agent,))
    per_agent = [settings_for(settings, a) for a in agents]
    chunk_size = CHUNK_SIZE if chunk_size is None else chunk_size
    levels = []
    for source in sources:
        if engagement is not None:
            check_engagement(source.profile, engagement)
        levels.append(len(source.profile.levels) if engagement is None else 1)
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


def utc_text(moment: datetime) -> str:
    """``2025-01-31T12:00:00.123Z``."""
    return moment.astimezone(timezone.utc).isoformat(timespec="milliseconds").replace("+00:00", "Z")


# ---- the CSV files ---------------------------------------------------------------------------


def metric_names(run: Run) -> tuple[str, ...]:
    """The per-epoch metrics of the run, in ``pwdsim.experiment.METRICS`` order."""
    from pwdsim.experiment import METRICS

    first = run.results[0].levels[0] if run.results and run.results[0].levels else None
    if first is None or first.per_replica is None:
        raise ResultsError("metrics.csv needs every replica's curves: train with keep_curves=True")
    return tuple(m for m in METRICS if m in first.per_replica)


def metrics_csv(run: Run) -> str:
    """``metrics.csv``: header ``METRICS_KEYS`` + metrics, then one row per (profile,
    engagement, agent, replica, epoch) in run order, replica-major within a level."""
    import numpy as np

    metrics = metric_names(run)
    lines = [",".join((*METRICS_KEYS, *metrics))]
    for result in run.results:
        for level in result.levels:
            if level.per_replica is None:
                raise ResultsError("metrics.csv needs every replica's curves: train with "
                                   "keep_curves=True")
            n, epochs = level.per_replica[metrics[0]].shape
            values = np.stack([level.per_replica[m] for m in metrics], axis=-1).reshape(n * epochs, -1)
            prefix = f"{_cell(result.profile_name)},{level.engagement},{result.agent},"
            rows = values.tolist()
            for i, row in enumerate(rows):
                lines.append(f"{prefix}{i // epochs},{i % epochs + 1},{','.join(map(repr, row))}")
    return "\n".join(lines) + "\n"


def policy_csv(run: Run) -> str:
    """``policy.csv``: per (profile, engagement, agent), every action with the share of
    replicas that learned it (its final greedy action), ``q_star``, ``optimal`` and
    ``regret`` (V* - Q*)."""
    import numpy as np

    lines = [",".join(POLICY_COLUMNS)]
    for result in run.results:
        for level in result.levels:
            solution = level.solution
            counts = np.bincount(level.final_action, minlength=len(solution.actions))
            for a, (rate, difficulty) in enumerate(solution.actions):
                share = float(counts[a]) / level.n_replicas
                lines.append(",".join((
                    _cell(result.profile_name), level.engagement, result.agent, str(a),
                    repr(float(rate)), difficulty, repr(share), str(int(counts[a])),
                    repr(float(solution.q[a])), "true" if a in solution.optimal else "false",
                    repr(solution.regret_of(a)),
                )))
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    """A CSV cell; profile names are letters, digits, '-', '_' and '.', so never quoted."""
    return text


# ---- the folder ------------------------------------------------------------------------------


def result_files(run: Run, summary: Any, extra: dict[str, bytes] | None = None) -> dict[str, bytes]:
    """Every file of the run's results folder, name -> bytes: ``metrics.csv``,
    ``policy.csv``, ``summary.json`` (``summary``, the command's ``--json`` document),
    ``extra`` files (a figure), and ``run.json``, which lists the others' hashes."""
    from pwdsim.record import run_record

    files = {
        METRICS_FILE: metrics_csv(run).encode("utf-8"),
        POLICY_FILE: policy_csv(run).encode("utf-8"),
        SUMMARY_FILE: (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode("utf-8"),
        **(extra or {}),
    }
    record = run_record(run, {name: hashlib.sha256(data).hexdigest() for name, data in files.items()})
    files[RECORD_FILE] = (json.dumps(record, indent=2, allow_nan=False) + "\n").encode("utf-8")
    return files


def check_results_folder(folder: Path, *, force: bool = False) -> None:
    """Refuse, before a run, a folder that holds files (unless ``force``): ``ResultsError``."""
    from pwdsim.atomic import check_folder

    check_folder(Path(folder), overwrite=force)


def write_results(folder: Path, files: dict[str, bytes], *, force: bool = False) -> None:
    """Write a results folder safely (``pwdsim.atomic.write_folder``): a new folder appears
    complete or not at all; an existing one is replaced only with ``force``, its record last."""
    from pwdsim.atomic import write_folder

    write_folder(Path(folder), files, overwrite=force, last=RECORD_FILE)
