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
    if epochs < 2:  # one epoch: nothing can change after it
        return np.ones(n, dtype=np.int64)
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


def cumulative_regret(choice_regret: np.ndarray, episodes_per_epoch: int) -> np.ndarray:
    """Regret summed over every episode so far, at the end of each epoch.

    ``choice_regret``: (..., E) the per-episode mean, per epoch, of ``sum_t gamma^t (V*(s_t) -
    Q*(s_t, a_t))`` (what the choices forgo against the exact optimum; the kernel's
    ``choice_regret``). Returns the same shape: ``episodes_per_epoch * cumsum`` over epochs.
    """
    return episodes_per_epoch * np.cumsum(choice_regret, axis=-1)


def optimal_from_epoch(correct: np.ndarray) -> np.ndarray:
    """The first epoch (1-based) from which a replica's greedy action is optimal and stays so.

    ``correct``: (n, E) bool, whether the greedy action at the end of each epoch is exactly
    optimal. Returns (n,) float: in 1..E, or ``inf`` for a replica whose greedy action is not
    optimal at the end (it never settled on the optimum within the run).
    """
    correct = np.asarray(correct, dtype=bool)
    n, epochs = correct.shape
    wrong = ~correct
    any_wrong = wrong.any(axis=1)
    last_wrong = epochs - 1 - np.argmax(wrong[:, ::-1], axis=1)  # 0-based index of the last miss
    first = np.where(any_wrong, last_wrong + 2, 1).astype(np.float64)
    first[~correct[:, -1]] = np.inf
    return first


def median_epoch(optimal_epoch: np.ndarray) -> float:
    """The median of ``optimal_epoch`` (n,), a replica that never settles counting as
    infinitely late: ``inf`` when fewer than half the replicas settle on the optimum.

    For an even ``n`` the two middle values are averaged (``inf`` if one of them is).
    """
    return float(np.median(np.asarray(optimal_epoch, dtype=np.float64)))


def wilson_interval(successes: np.ndarray, n: int, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Wilson's score interval for a proportion: ``successes`` (E,) of ``n`` trials each, at
    the normal quantile ``z``. Returns ``(low, high)``, each (E,), inside [0, 1].

    Unlike the normal (Wald) interval it does not collapse to a point at a share of 0 or 1:
    1,000 replicas all correct give [0.9962, 1].
    """
    p = np.asarray(successes, dtype=np.float64) / n
    denominator = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denominator
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator
    low = np.where(p == 0, 0.0, np.clip(centre - half, 0.0, 1.0))  # exact ends, not rounding's
    high = np.where(p == 1, 1.0, np.clip(centre + half, 0.0, 1.0))
    return low, high
