"""The one seeding helper: replica ``k`` of a run gets its own generator, whatever else runs.

Replica ``k`` of root seed ``seed`` uses ``SeedSequence(entropy=seed, spawn_key=(k,))``, which
is ``SeedSequence(seed).spawn(n)[k]`` for every ``n > k``. So a replica's stream depends only on
the root seed and its index: not on how many replicas run, nor how they are split into chunks
or across processes.
"""

from __future__ import annotations

import numpy as np


def check_seed(seed: int) -> int:
    """``seed`` if it is a non-negative int; ``ValueError`` otherwise."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"a seed must be a non-negative integer, not {seed!r}")
    return int(seed)


def replica_sequence(seed: int, k: int) -> np.random.SeedSequence:
    """The seed sequence of replica ``k`` (0-based) of root seed ``seed``."""
    return np.random.SeedSequence(entropy=check_seed(seed), spawn_key=(int(k),))


def replica_generator(seed: int, k: int) -> np.random.Generator:
    """The generator (PCG64) of replica ``k`` of root seed ``seed``."""
    return np.random.Generator(np.random.PCG64(replica_sequence(seed, k)))


_LOW = (1 << 64) - 1

def entropy_words(seed: int) -> np.ndarray:
    """The root seed's 32-bit words, least significant first, padded with zeros to at least
    4 (SeedSequence's pool size), as uint64: what ``pwdsim.sim.engine.pcg64.replica_states`` reads
    (SeedSequence pads the run entropy so when there is a spawn key)."""
    seed = check_seed(seed)
    words = []
    while seed:
        words.append(seed & 0xFFFFFFFF)
        seed >>= 32
    return np.array(words + [0] * max(4 - len(words), 0), dtype=np.uint64)


def pcg64_state(rng: np.random.Generator) -> np.ndarray | None:
    """``(state_hi, state_lo, inc_hi, inc_lo)`` (4,) uint64 of ``rng``'s PCG64, for
    ``pwdsim.sim.engine.pcg64``; None when its bit generator is not numpy's ``PCG64``."""
    if type(rng.bit_generator) is not np.random.PCG64:
        return None
    s = rng.bit_generator.state["state"]
    return np.array([s["state"] >> 64, s["state"] & _LOW, s["inc"] >> 64, s["inc"] & _LOW],
                    dtype=np.uint64)


def set_pcg64_state(rng: np.random.Generator, state: np.ndarray) -> None:
    """Set ``rng``'s PCG64 to ``state`` (as ``pcg64_state`` gives it), its other fields kept."""
    full = rng.bit_generator.state
    hi, lo, inc_hi, inc_lo = (int(x) for x in state)
    full["state"] = {"state": (hi << 64) | lo, "inc": (inc_hi << 64) | inc_lo}
    rng.bit_generator.state = full
