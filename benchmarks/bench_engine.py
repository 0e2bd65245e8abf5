"""Episodes per second of pwdsim's engine against a plain-Python reference, and peak memory.

Run: ``python benchmarks/bench_engine.py [--replicas N] [--reference-replicas M]
[--memory-replicas K] [--learner-replicas L] [--only-learners]``. Both sides train Q-learning (epsilon 0.1, alpha 0.03, the paper's
100 epochs x 150 episodes) on user "moderate" at high engagement. The reference is the loop
such an experiment is usually written as: one Python iteration per episode, drawing with
``random.random()``; it runs fewer replicas and is scaled to episodes per second. The engine's
compile (or cache load) is excluded by a warm-up run; each figure is the best of
``--repeat`` timings, so that a burst of other load on the machine does not set it. The memory figure is the peak of Python
and numpy allocations (tracemalloc) during a large run in one process, and the process's peak
resident size. Every one-step learner of ``pwdsim.sim.learners`` is then timed on one core
(``--learner-replicas`` replicas each) in timings alternating with Q-learning's, and reported
with the median ratio of the pairs (``bench_learners`` says why).
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import resource
import time
import tracemalloc

import numba
import numpy as np

import pwdsim
from pwdsim.sim.experiment import train
from pwdsim.sim.mdp import QUESTION, compile_model
from pwdsim.sim.settings import Settings

USER, LEVEL = "moderate", "high"


def reference_replica(outcomes, rewards, settings, seed):
    """Q-learning on one-step episodes, the plain way. ``outcomes[a]``: cumulative
    probabilities of NF, RR, IR, NR; ``rewards[a]``: their rewards. Returns the average
    return of the last epoch."""
    rng = random.Random(seed)
    n_a = len(outcomes)
    q = [0.0] * n_a
    eps, alpha = settings.epsilon, settings.alpha
    last = 0.0
    for _ in range(settings.epochs):
        total = 0.0
        for _ in range(settings.episodes_per_epoch):
            if rng.random() < eps:
                a = int(rng.random() * n_a)
            else:
                best = max(q)
                a = rng.choice([i for i in range(n_a) if q[i] == best])
            u = rng.random()
            cum = outcomes[a]
            j = 0
            while u >= cum[j]:
                j += 1
            r = rewards[a][j]
            q[a] += alpha * (r - q[a])
            total += r
        last = total / settings.episodes_per_epoch
    return last


def bench_reference(settings, replicas):
    model = compile_model(pwdsim.load_profile(USER), LEVEL, settings)
    p = model.transition[QUESTION][:, 1:]  # NF, RR, IR, NR
    cum = np.cumsum(p, axis=1)
    cum[:, -1] = 1.0
    outcomes, rewards = cum.tolist(), model.reward[QUESTION][:, 1:].tolist()
    start = time.perf_counter()
    for k in range(replicas):
        reference_replica(outcomes, rewards, settings, k)
    elapsed = time.perf_counter() - start
    return replicas * settings.epochs * settings.episodes_per_epoch / elapsed


def bench_engine(settings, workers):
    profile = pwdsim.load_profile(USER)
    start = time.perf_counter()
    train(profile, settings, LEVEL, workers=workers)
    elapsed = time.perf_counter() - start
    return settings.seeds * settings.epochs * settings.episodes_per_epoch / elapsed


def bench_learners(settings, replicas, repeat):
    """Every registered learner's episodes per second on one core, against Q-learning's.

    The machine's speed drifts (here, Q-learning's rate has varied twofold between one
    minute and the next), so each learner's timings alternate with Q-learning's, ``repeat``
    pairs in a row, and its ratio is the median of the pairs' ratios: a pair shares the
    machine's state of the moment. Returns ``(agent, best episodes/s, Q-learning's best in
    the same pairs, median ratio)`` per learner."""
    from pwdsim.sim.learners import names_for

    profile = pwdsim.load_profile(USER)
    paper = settings.model_copy(update={"agent": "q-learning", "seeds": replicas})
    rows = []
    for agent in names_for("one-step"):  # the session learners: bench_belief.py
        per = settings.model_copy(update={"agent": agent, "seeds": replicas})
        train(profile, per.model_copy(update={"seeds": 2, "epochs": 2}), LEVEL,
              workers=1)  # compile or load the cache
        pairs = [(bench_engine(paper, 1), bench_engine(per, 1)) for _ in range(repeat)]
        ratios = sorted(q / mine for q, mine in pairs)
        rows.append((agent, max(m for _, m in pairs), max(q for q, _ in pairs),
                     ratios[len(ratios) // 2]))
    return rows


def peak_memory(settings):
    tracemalloc.start()
    start = time.perf_counter()
    result = train(pwdsim.load_profile(USER), settings, LEVEL, workers=1)
    elapsed = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    maxrss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    shares = result.levels[0].policy_shares()[:2]
    return peak / 2**20, maxrss_mb, elapsed, shares


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicas", type=int, default=4000)
    parser.add_argument("--reference-replicas", type=int, default=20)
    parser.add_argument("--memory-replicas", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3, help="best of this many timings")
    parser.add_argument("--learner-replicas", type=int, default=1000)
    parser.add_argument("--only-learners", action="store_true", help="time the learners only")
    args = parser.parse_args()
    paper = Settings()
    print(f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
          f"{os.cpu_count()} cores")
    train(pwdsim.load_profile(USER), Settings(seeds=4, epochs=2), LEVEL, workers=1)  # warm-up
    if args.only_learners:
        args.memory_replicas = 0
    else:
        engine_figures(args, paper)
    if args.learner_replicas:
        print(f"learners, 1 core, {args.learner_replicas} replicas each, {args.repeat} timings "
              "alternating with q-learning's (best episodes/s; median of the pairs' ratios):")
        for agent, eps, q, ratio in bench_learners(paper, args.learner_replicas, args.repeat):
            print(f"  {agent:20s} {eps:>12,.0f} episodes/s; q-learning {q:>12,.0f}; "
                  f"{ratio:.2f}x its time per episode")
    if args.memory_replicas:
        traced, rss, elapsed, shares = peak_memory(
            paper.model_copy(update={"seeds": args.memory_replicas})
        )
        print(f"memory, {args.memory_replicas:,} replicas, 1 worker, {elapsed:.0f} s: "
              f"peak traced allocations {traced:.1f} MiB, peak resident size {rss:.0f} MiB "
              f"(top policies {shares})")


def engine_figures(args, paper):
    """The engine against the plain-Python reference, on one core and on all."""
    best = lambda f, *a: max(f(*a) for _ in range(args.repeat))  # noqa: E731
    ref = best(bench_reference, paper, args.reference_replicas)
    print(f"reference (plain Python, {args.reference_replicas} replicas): {ref:,.0f} episodes/s")
    one = best(bench_engine, paper.model_copy(update={"seeds": args.replicas}), 1)
    print(f"pwdsim, 1 core ({args.replicas} replicas): {one:,.0f} episodes/s, {one / ref:.1f}x")
    cores = os.cpu_count() or 1
    if cores > 1:
        train(pwdsim.load_profile(USER), Settings(seeds=4, epochs=2), LEVEL, workers=cores)
        many = best(bench_engine, paper.model_copy(update={"seeds": args.replicas}), cores)
        print(f"pwdsim, {cores} cores ({args.replicas} replicas, worker start-up included): "
              f"{many:,.0f} episodes/s, {many / ref:.1f}x")


if __name__ == "__main__":
    main()
