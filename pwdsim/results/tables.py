"""The CSV files of a results folder, written from a ``pwdsim.sim.run.Run``.

- ``metrics.csv``: tidy, one row per (profile, engagement, agent, replica, epoch), every
  per-epoch metric a column, each number written as Python's ``repr`` of the float (the
  shortest text that reads back to the same bits), so equal text means bit-identical numbers;
- ``policy.csv``: per (profile, engagement, agent, action): the share of replicas whose final
  greedy action it is, its exact value Q* and whether it is optimal.

Replicas are numbered from 0 (replica k is spawn key (k,) of the root seed), epochs from 1.
"""

from __future__ import annotations

from typing import Any

from pwdsim.errors import ResultsError

METRICS_FILE = "metrics.csv"
POLICY_FILE = "policy.csv"

#: The key columns of ``metrics.csv``, before one column per metric.
METRICS_KEYS: tuple[str, ...] = ("profile", "engagement", "agent", "replica", "epoch")

#: The columns of ``policy.csv``.
POLICY_COLUMNS: tuple[str, ...] = (
    "profile", "engagement", "agent", "action", "rate", "difficulty", "share", "replicas",
    "q_star", "optimal", "regret",
)


def metric_names(run: Any) -> tuple[str, ...]:
    """The per-epoch metrics of the run, in ``pwdsim.sim.experiment.METRICS`` order."""
    from pwdsim.sim.experiment import METRICS

    first = run.results[0].levels[0] if run.results and run.results[0].levels else None
    if first is None or first.per_replica is None:
        raise ResultsError("metrics.csv needs every replica's curves: train with keep_curves=True")
    return tuple(m for m in METRICS if m in first.per_replica)


def metrics_csv(run: Any) -> str:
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


def policy_csv(run: Any) -> str:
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
