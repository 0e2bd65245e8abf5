"""The seeding helper against its specification: replica k of root seed s draws from
``PCG64(SeedSequence(s).spawn(n)[k])``, whatever n, and only plain non-negative integers are
seeds."""

from __future__ import annotations

import numpy as np
import pytest

from pwdsim.sim.engine.seeding import check_seed, replica_generator


@pytest.mark.parametrize("seed", [0, 1, 2024, 2**64 + 5])
def test_replica_k_draws_the_kth_spawned_childs_stream(seed):
    children = np.random.SeedSequence(seed).spawn(6)
    for k in (0, 1, 5):
        expected = np.random.Generator(np.random.PCG64(children[k])).random(5)
        assert replica_generator(seed, k).random(5).tolist() == expected.tolist()


def test_neighbouring_seeds_and_replicas_share_no_stream():
    """Replica 1 of seed 0 is not replica 0 of seed 1 (as it would be were the index added to
    the seed), and no two of these streams start alike."""
    firsts = {(s, k): replica_generator(s, k).random() for s in range(3) for k in range(3)}
    assert len(set(firsts.values())) == len(firsts)


@pytest.mark.parametrize("seed", [0, 7, np.int64(7), 2**100])
def test_a_non_negative_integer_is_a_seed(seed):
    assert check_seed(seed) == int(seed) and type(check_seed(seed)) is int


@pytest.mark.parametrize("seed", [True, False, -1, 1.0, "1", None, np.float64(2)])
def test_anything_else_is_refused(seed):
    with pytest.raises(ValueError, match="a seed must be a non-negative integer"):
        check_seed(seed)
    with pytest.raises(ValueError, match="a seed must be a non-negative integer"):
        replica_generator(seed, 0)
