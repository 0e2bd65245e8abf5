"""Replicas: seeding, determinism, and results independent of batch, chunk and worker count."""

from __future__ import annotations

import numpy as np
import pytest

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim.experiment import CHUNKS_IN_FLIGHT_PER_WORKER, METRICS, train
from pwdsim.sim.engine.seeding import replica_sequence
from pwdsim.sim.settings import Settings

SMALL = dict(epochs=12, episodes_per_epoch=50)


def _train(seeds, seed=0, **kwargs):
    settings = Settings(seeds=seeds, seed=seed, **SMALL)
    return train(pwdsim.load_profile("moderate"), settings, "high", keep_curves=True, **kwargs)


def _same(a, b, n):
    """Replicas 0..n-1 of level results ``a`` and ``b`` are identical."""
    assert np.array_equal(a.final_action[:n], b.final_action[:n])
    assert np.array_equal(a.final_v[:n], b.final_v[:n])
    assert np.array_equal(a.converged_epoch[:n], b.converged_epoch[:n])
    for m in METRICS:
        assert np.array_equal(a.per_replica[m][:n], b.per_replica[m][:n]), m


def test_replica_seed_is_the_spawned_child():
    root = np.random.SeedSequence(12345)
    children = root.spawn(20)
    for k in (0, 7, 19):
        assert replica_sequence(12345, k).generate_state(4).tolist() == (
            children[k].generate_state(4).tolist()
        )


def test_same_seed_same_results_different_seed_different():
    a, b, c = _train(6).levels[0], _train(6).levels[0], _train(6, seed=1).levels[0]
    _same(a, b, 6)
    for m in METRICS:
        assert np.array_equal(a.curves[m].mean, b.curves[m].mean)
    assert not np.array_equal(a.per_replica["average_return"], c.per_replica["average_return"])


def test_prefix_property_across_batch_and_chunk_sizes():
    alone = _train(10).levels[0]
    for n, chunk in ((10, 3), (25, 4), (25, 7), (1, 1)):
        big = _train(n, chunk_size=chunk).levels[0]
        _same(big, alone, min(n, 10))
    # a different chunking changes aggregates in the last bits at most
    a, b = _train(25, chunk_size=4).levels[0], _train(25, chunk_size=7).levels[0]
    for m in METRICS:
        np.testing.assert_allclose(a.curves[m].mean, b.curves[m].mean, rtol=1e-12, atol=1e-12)


def test_one_and_two_workers_agree_exactly_with_more_chunks_than_in_flight():
    # 10 chunks, at most 4 in flight: the pool is refilled as chunks come back, and every
    # chunk must arrive (a missing one leaves replicas read from uninitialised arrays)
    n, chunk = 30, 3
    assert -(-n // chunk) > 2 * CHUNKS_IN_FLIGHT_PER_WORKER  # two workers
    calls = []
    one = _train(n, workers=1, chunk_size=chunk).levels[0]
    two = _train(n, workers=2, chunk_size=chunk,
                 progress=lambda done, total: calls.append(done)).levels[0]
    assert len(calls) == -(-n // chunk) and calls[-1] == n * SMALL["epochs"]
    _same(one, two, n)
    for m in METRICS:
        for part in ("mean", "low", "high"):
            assert np.array_equal(getattr(one.curves[m], part), getattr(two.curves[m], part))


@pytest.mark.parametrize("agent", ["q-learning", "ucb1"])
@pytest.mark.parametrize("n, chunk", [(30, 3), (7, 128), (2, 1)])
def test_threads_agree_exactly_with_one_thread(monkeypatch, agent, n, chunk):
    """The default, a thread per core, gives one thread's numbers exactly: with more chunks
    than in flight, with one chunk split among the threads, and with chunks of a replica
    (a part empty); for Q-learning's batched kernel and for the general kernel. Three threads
    even on a machine with fewer cores, so that the split is uneven."""
    monkeypatch.setattr("pwdsim.sim.experiment.os.cpu_count", lambda: 3)
    settings = {"agent": agent, "chunk_size": chunk}
    one = _train_agent(n, workers=1, **settings).levels[0]
    threads = _train_agent(n, **settings).levels[0]
    _same(one, threads, n)
    for m in METRICS:
        for part in ("mean", "low", "high"):
            assert np.array_equal(getattr(one.curves[m], part), getattr(threads.curves[m], part))


def _train_agent(seeds, agent, **kwargs):
    settings = Settings(seeds=seeds, agent=agent, **SMALL)
    return train(pwdsim.load_profile("moderate"), settings, "high", keep_curves=True, **kwargs)


def test_a_thread_pool_stops_before_the_next_batch_once_closed():
    """``close`` makes a running part stop before its next batch of replicas (``Cancelled``)
    and cancels the parts not started, so the chunk has no result, and no thread is left
    running."""
    import threading
    from concurrent.futures import CancelledError

    from pwdsim.sim.model.mdp import compile_model
    from pwdsim.sim.engine.replicas import Cancelled
    from pwdsim.sim.jobs import make_job
    from pwdsim.sim.engine.threads import ThreadPool

    settings = Settings(seeds=4000, epochs=2, episodes_per_epoch=200)  # 1.6 M episodes
    job = make_job(compile_model(pwdsim.load_profile("moderate"), "high", settings), settings)
    pool = ThreadPool(2)
    chunk = pool.submit(job, 0, 4000)
    pool.close()
    with pytest.raises((Cancelled, CancelledError)):
        chunk.result()
    assert not any(t.name.startswith("pwdsim-replicas") for t in threading.enumerate())


def test_progress_reaches_the_total():
    calls = []
    _train(9, chunk_size=4, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(48, 108), (96, 108), (108, 108)]


def test_all_levels_and_summaries():
    settings = Settings(seeds=8, **SMALL)
    result = train(pwdsim.load_profile("severe"), settings)
    assert [lv.engagement for lv in result.levels] == ["high", "medium", "low"]
    assert result.profile_name == "severe" and result.agent == "q-learning"
    level = result.levels[0]
    shares = level.policy_shares()
    assert sum(s for _, s in shares) == pytest.approx(1.0)
    assert [s for _, s in shares] == sorted((s for _, s in shares), reverse=True)
    median, q1, q3 = level.convergence_summary()
    assert 1 <= q1 <= median <= q3 <= settings.epochs
    assert level.per_replica is None
    assert set(level.curves) == set(METRICS)
    for curve in level.curves.values():
        assert curve.mean.shape == curve.low.shape == curve.high.shape == (settings.epochs,)
    solution = level.solution
    assert level.final_regret.tolist() == (solution.q.max() - solution.q[level.final_action]).tolist()
    np.testing.assert_allclose(
        level.curves["regret"].mean, level.solution.v_star - level.curves["average_return"].mean,
        atol=1e-12,
    )


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_workers_are_a_settings_error(workers):
    with pytest.raises(SettingsError, match="workers must be a whole number of at least 1"):
        _train(2, workers=workers)


def test_missing_level_is_a_settings_error():
    moderate = pwdsim.load_profile("moderate")
    profile = moderate.model_copy(
        update={"responses": moderate.responses.model_copy(update={"low": None})}
    )
    with pytest.raises(SettingsError, match="has no 'low' engagement level"):
        train(profile, Settings(seeds=2, **SMALL), "low")


def test_a_general_kernel_learners_final_v_is_its_greedy_value_at_the_start():
    """For a learner of the general kernel (SARSA; Q-learning's own kernel reports its final V
    itself, held to the general kernel in test_q_kernel.py), each replica's final V in a chunk
    is max_a Q(start, a) of that replica trained alone on its own generator, exactly; the
    values differ across actions, so the mean (or any other summary) would not pass."""
    from pwdsim.sim.engine.replicas import run_replica, run_replicas
    from pwdsim.sim.engine.seeding import replica_generator
    from pwdsim.sim.jobs import make_job
    from pwdsim.sim.model.mdp import compile_model

    settings = Settings(agent="sarsa", seeds=5, epochs=3, episodes_per_epoch=40)
    model = compile_model(pwdsim.load_profile("moderate"), "high", settings)
    job = make_job(model, settings)
    chunk = run_replicas(job, 2, 5)
    for i, k in enumerate(range(2, 5)):
        q = run_replica(job, replica_generator(settings.seed, k)).q[model.start_state]
        assert q.max() > q.mean()
        assert chunk.final_v[i] == q.max()
