"""Q-learning's own kernel (``pwdsim.sim.engine.q_kernel``) and its inlined generator
(``pwdsim.sim.engine.pcg64``): the general kernel's numbers bit for bit, numpy's draws bit for bit.

The general kernel is itself held to a plain-Python scalar reference (``test_engine.py``), so
equality with it carries that guarantee over; the generator and the seeding are compared with
numpy's own, value for value.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

import pwdsim
from pwdsim.profiles.model import Profile
from pwdsim.sim.experiment import session_model
from pwdsim.sim.model.mdp import DialogueModel, check_model, compile_model, cumulative
from pwdsim.sim.engine.pcg64 import fill, replica_states
from pwdsim.sim.engine.q_kernel import outcome_tables
from pwdsim.sim.engine.replicas import KERNEL_METRICS, run_replica, run_replicas
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import (
    entropy_words,
    pcg64_state,
    replica_generator,
    set_pcg64_state,
)
from pwdsim.sim.settings import Settings

# ---- the generator and the seeding -----------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 20240611, 2**64 + 3])
def test_the_inlined_pcg64_draws_numpys_doubles_and_leaves_the_same_state(seed):
    rng, twin = np.random.default_rng(seed), np.random.default_rng(seed)
    twin.random(17)  # a state that is not a fresh seeding's
    rng.random(17)
    state = pcg64_state(rng)
    out = np.empty(100_000)
    fill(state, out)
    set_pcg64_state(rng, state)
    assert out.tolist() == twin.random(100_000).tolist()
    assert rng.random() == twin.random() and rng.standard_normal() == twin.standard_normal()


def test_a_generator_that_is_not_pcg64_has_no_state_to_inline():
    assert pcg64_state(np.random.Generator(np.random.MT19937(3))) is None


@pytest.mark.parametrize("seed", [0, 5, 2**32 - 1, 2**32, 2**40 + 7, 2**130 + 11])
@pytest.mark.parametrize("first", [0, 125, 2**32 - 2])
def test_compiled_seeding_is_numpys_seed_sequence_and_pcg64(seed, first):
    """Replica k's state as the kernel seeds it equals numpy's PCG64 of SeedSequence(seed,
    spawn_key=(k,)): root seeds of one to five 32-bit words, replica indices of one and two."""
    out = np.empty((4, 4), dtype=np.uint64)
    replica_states(entropy_words(seed), first, out)
    for i in range(4):
        assert out[i].tolist() == pcg64_state(replica_generator(seed, first + i)).tolist()


# ---- outcome tables --------------------------------------------------------------------------


@hsettings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([0.0, 0.0, 0.1, 0.25, 1 / 3, 0.5, 1.0]), min_size=1,
                max_size=7).filter(lambda w: sum(w) > 0),
       st.lists(st.floats(0, 1, exclude_max=True), min_size=1, max_size=30))
def test_outcome_tables_sample_what_the_cumulative_scan_samples(weights, draws):
    """For any row (zeros anywhere) and any draw, also a draw equal to a threshold: the
    table's outcome (thresholds at or below the draw, counted) is the scan's (the first index
    whose cumulative value exceeds the draw), and never an outcome of probability 0."""
    p = np.array(weights) / sum(weights)
    cum = cumulative(p)
    thresholds, following, rewards = outcome_tables(cum[None, None, None], np.arange(
        p.size, dtype=np.float64)[None, None, :])
    for u in [*draws, *cum[cum < 1.0]]:
        j = 0
        while u >= cum[j]:
            j += 1
        table = int((thresholds[0, 0, 0] <= u).sum())
        assert following[0, 0, 0, table] == j and rewards[0, 0, 0, table] == j
        assert p[j] > 0


# ---- Q-learning's kernel against the general kernel ------------------------------------------


def _same_as_general(job, seed=3, k=1):
    """Q-learning's kernel and the general kernel give the same replica bit for bit and leave
    the generator in the same state."""
    fast_rng, general_rng = replica_generator(seed, k), replica_generator(seed, k)
    fast = run_replica(job, fast_rng)
    general = run_replica(job, general_rng, general=True)
    for m in KERNEL_METRICS:
        assert fast.curves[m].tolist() == general.curves[m].tolist(), m
    assert fast.greedy.tolist() == general.greedy.tolist()
    assert fast.q.tolist() == general.q.tolist()
    assert fast_rng.random() == general_rng.random()


@pytest.mark.parametrize("user", ["unimpaired", "mci", "moderate", "severe"])
def test_one_step_paper_models_equal_the_general_kernel(user):
    profile = pwdsim.load_profile(user)
    settings = Settings(epochs=8)
    for level in profile.levels:
        _same_as_general(make_job(compile_model(profile, level, settings), settings))


@st.composite
def _one_step_cases(draw):
    probability = st.floats(0, 1, allow_nan=False)
    reward = st.floats(-5, 5, allow_nan=False).map(lambda x: round(x, 1))  # ties likely
    rows = {}
    for d in ("easy", "moderate", "difficult"):
        rel = draw(probability)
        rows[d] = {"relevant": rel, "irrelevant": (1 - rel) * draw(probability)}
    profile = Profile.model_validate({"name": "h", "cognition": "mci", "responses": {"high": rows}})
    outcome = st.fixed_dictionaries({"base": reward, "per_difficulty": reward})
    settings = Settings(
        alpha=draw(st.sampled_from([0.03, 0.5, 1.0, draw(st.floats(0.001, 1.0))])),
        epsilon=draw(st.sampled_from([0.0, 0.1, 1.0, draw(st.floats(0, 1))])),
        epochs=3,
        episodes_per_epoch=draw(st.integers(1, 60)),
        rewards=draw(st.fixed_dictionaries({k: outcome for k in (
            "no_follow_up", "relevant", "irrelevant", "none")})),
    )
    return profile, settings, draw(st.integers(0, 2**32))


@hsettings(max_examples=80, deadline=None)
@given(_one_step_cases())
def test_any_one_step_model_equals_the_general_kernel(case):
    """Random persons and rewards rounded to 0.1 (so that values tie, and ties are broken by
    a draw), epsilon 0 (greedy only, where a tie decides everything) to 1."""
    profile, settings, seed = case
    job = make_job(compile_model(profile, "high", settings), settings)
    _same_as_general(job, seed)


def _two_step(start) -> DialogueModel:
    """Three states: s0 and s1 each lead to s1 or the end, by action, with rewards that
    differ; the start is ``start``."""
    p = np.zeros((3, 3, 3))
    p[0, 0, 1], p[0, 0, 2] = 0.7, 0.3
    p[0, 1, 2] = 1.0
    p[0, 2, 1] = 1.0
    p[1, :, 2] = 1.0
    p[2, :, 2] = 1.0
    r = np.zeros((3, 3, 3))
    r[0, 0, 1], r[0, 1, 2], r[0, 2, 1] = 0.5, 1.0, 0.2
    r[1, 0, 2], r[1, 1, 2], r[1, 2, 2] = 1.0, 1.0, 0.8  # a tie in s1
    model = DialogueModel(
        states=("s0", "s1", "end"), actions=tuple((1.0, "easy") for _ in range(3)),
        transition=p, reward=r, terminal=np.array([False, False, True]),
        start=np.array(start, dtype=np.float64), start_state=0, max_steps=2,
        engagement="high", profile_name="two steps",
    )
    check_model(model)
    return model


@pytest.mark.parametrize("start", [[1.0, 0.0, 0.0], [0.4, 0.6, 0.0]])
@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_longer_episodes_and_random_starts_equal_the_general_kernel(start, gamma):
    settings = Settings(gamma=gamma, epsilon=0.2, alpha=0.1, epochs=6, episodes_per_epoch=40)
    _same_as_general(make_job(_two_step(start), settings))


@pytest.mark.parametrize("name", ["moderate-sessions", "moderate-declining"])
@pytest.mark.parametrize("observe", ["outcome", "engagement"])
def test_sessions_equal_the_general_kernel(name, observe):
    settings = Settings(epochs=4, episodes_per_epoch=60, observe=observe)
    session, _ = session_model(pwdsim.load_profile(name), settings)
    _same_as_general(make_job(session, settings))


@pytest.mark.parametrize("which", ["one-step", "sessions"])
def test_batched_replicas_equal_each_replica_on_its_own_generator(which):
    """``run_replicas`` seeds Q-learning's replicas in compiled code and runs them in batches;
    each equals ``run_replica`` on ``replica_generator(seed, k)``, batches and their edges
    included (20 replicas from 14: batches of 16 split at 16 and 32)."""
    settings = Settings(seed=9, epochs=3, episodes_per_epoch=30)
    if which == "one-step":
        model = compile_model(pwdsim.load_profile("moderate"), "high", settings)
    else:
        model, _ = session_model(pwdsim.load_profile("moderate-sessions"), settings)
    job = make_job(model, settings)
    batch = run_replicas(job, 14, 34)
    for i, k in enumerate(range(14, 34)):
        alone = run_replica(job, replica_generator(9, k), general=True)
        for m in KERNEL_METRICS:
            assert batch.curves[m][i].tolist() == alone.curves[m].tolist(), (k, m)
        assert batch.greedy[i].tolist() == alone.greedy.tolist()
        assert batch.final_v[i] == job.final_value(alone.q)
