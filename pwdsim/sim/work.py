"""How much a command will compute, estimated before it starts, and the consent it needs above
``pwdsim.sim.defaults.WORK_LIMIT`` turns (as ``pwdsim sweep`` asks above 1,000 cells).

The unit is the turn: one decision of a learner and one answer of the simulated person. A
training run makes ``replicas x epochs x episodes_per_epoch x turns`` of them per level and
learner (``turns`` is 1 for the paper's one-step episodes, a session's length with dynamics),
and its time is close to proportional to that number (docs/performance.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pwdsim.errors import SettingsError
from pwdsim.sim.defaults import CONSENT_KEY, WORK_LIMIT


@dataclass(frozen=True)
class Work:
    """The factors of a run's size; ``turns`` is their product."""

    replicas: int
    epochs: int
    episodes: int
    turns_per_episode: int
    levels: int
    learners: int = 1

    @property
    def turns(self) -> int:
        return math.prod((self.replicas, self.epochs, self.episodes, self.turns_per_episode,
                          self.levels, self.learners))

    def text(self) -> str:
        """``100 replicas x 100 epochs x 150 episodes x 1 turn x 3 levels x 1 learner =
        4,500,000 turns``."""
        def n(count: int, word: str) -> str:
            return f"{count:,} {word}{'' if count == 1 else 's'}"

        return (f"{n(self.replicas, 'replica')} x {n(self.epochs, 'epoch')} x "
                f"{n(self.episodes, 'episode')} x {n(self.turns_per_episode, 'turn')} x "
                f"{n(self.levels, 'level')} x {n(self.learners, 'learner')} = "
                f"{self.turns:,} turns")


def training_work(profiles: Sequence[Any], settings: Any, *, engagement: str | None = None,
                  learners: int = 1, replicas: int | None = None,
                  epochs: int | None = None) -> Work:
    """The ``Work`` of training each of ``profiles`` with ``learners`` learners at
    ``engagement`` (None: every level each has; a profile with dynamics has one). The
    largest profile's turns and levels stand for all (an upper bound, by the factors)."""
    turns = max((p.dynamics.turns if p.dynamics is not None else 1) for p in profiles)
    levels = sum(1 if (p.dynamics is not None or engagement is not None) else len(p.levels)
                 for p in profiles)
    return Work(settings.seeds if replicas is None else replicas,
                settings.epochs if epochs is None else epochs, settings.episodes_per_epoch,
                turns, levels, learners)


def check_work(work: Work, confirm: bool) -> None:
    """``SettingsError`` with the estimate when ``work`` is over ``WORK_LIMIT`` turns and the
    run was not confirmed (``--yes``, or ``large_run: true`` in the experiment file)."""
    if work.turns > WORK_LIMIT and not confirm:
        raise SettingsError(
            f"this run would compute {work.text()}, more than {WORK_LIMIT:,} (minutes to "
            "hours, or more); check --seeds, --epochs, --episodes-per-epoch and the profile's "
            f"turns, then run it again with --yes (or '{CONSENT_KEY}: true' in the experiment "
            "file)")


def consented(experiment: Any) -> bool:
    """Whether the experiment file ``experiment`` (a path, a built-in name, or None) says
    ``large_run: true``."""
    if experiment is None:
        return False
    from pwdsim.sim.settings_file import read_experiment_file, resolve_experiment

    data, _ = read_experiment_file(resolve_experiment(experiment))
    return data.get(CONSENT_KEY) is True
