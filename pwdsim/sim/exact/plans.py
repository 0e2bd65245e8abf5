"""The inner loop of point-based backups, compiled: the best next plan for each successor.

Self-contained (it calls no other compiled function of pwdsim), so numba's own check of this
file's timestamp is all its on-disk cache needs.
"""

from __future__ import annotations

import numpy as np

from pwdsim.sim.jit import njit


@njit(cache=True)
def best_plans(successors: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """For unnormalised successor beliefs ``successors`` (N, E) and alpha-vectors ``alphas``
    (I, E): the index of the vector of highest value at each, (N,) int64 (the lowest index
    among exact ties, as ``numpy.argmax``)."""
    n, n_e = successors.shape
    n_i = alphas.shape[0]
    out = np.zeros(n, dtype=np.int64)
    for k in range(n):
        best = -np.inf
        arg = 0
        for i in range(n_i):
            v = 0.0
            for e in range(n_e):
                v += successors[k, e] * alphas[i, e]
            if v > best:
                best = v
                arg = i
        out[k] = arg
    return out
