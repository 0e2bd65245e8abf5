"""Per-replica metrics computed from what the kernel records: convergence and regret."""

from __future__ import annotations

import numpy as np


def convergence_epoch(greedy: np.ndarray) -> np.ndarray:
    """The first epoch (1-based) from which the greedy action never changes again.

    ``greedy``: (n, E) the greedy action at the end of each epoch; returns (n,) int64 in
    1..E (1 when it never changes; E when it changed in the last epoch).
    """
    greedy = np.asarray(greedy)
    n, epochs = greedy.shape
    changed = greedy[:, 1:] != greedy[:, :-1]  # changed[:, j]: epoch j+2 differs from j+1
    any_change = changed.any(axis=1)
    last = epochs - 2 - np.argmax(changed[:, ::-1], axis=1)  # last j with a change
    return np.where(any_change, last + 2, 1).astype(np.int64)


def return_regret(v_star: float, average_return: np.ndarray) -> np.ndarray:
    """Per-epoch regret of the behaviour: ``V*(start) - average return``; any shape."""
    return v_star - average_return


def policy_regret(q_star: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Regret of acting greedily on what was learned: ``max q* - q*[action]``.

    ``q_star``: (A,) the exact action values in the start state; ``actions``: (n,) ints.
    """
    return q_star.max() - q_star[actions]
