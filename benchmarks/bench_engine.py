"""The engine's pace against plain-Python loops and against the generator's own limit.

Run: ``python benchmarks/bench_engine.py [--quick] [--replicas N] [--reference-replicas M]
[--repeat R] [--learner-replicas L] [--memory-replicas K] [--only-learners]``.

Every rate is Q-learning (epsilon 0.1, alpha 0.03, the paper's 100 epochs x 150 episodes) on
user "moderate" at medium engagement, and every ratio is taken between figures of this one
run, each the best of ``--repeat`` timings (a burst of other load on the machine should not
set it). One table holds:

- three plain-Python loops, one iteration per episode, drawing with ``random.random()``:
  the tight one (``a = Q.index(max(Q))``, ties to the first index), the one with random
  tie-breaking done well (``Q.count(m) == 1`` first, a list of the tied actions only when
  several tie), and the benchmark's earlier reference (a list of the tied actions at
  every greedy step); each runs ``--reference-replicas`` replicas, scaled to episodes per
  second;
- the general kernel (every learner's but Q-learning's; Q-learning through it,
  ``run_replica(..., general=True)``, one core, no aggregation), for the speed-up;
- the engine, ``train`` in this process: on one core (``workers=1``) and on every core (the
  default, threads), ``--replicas`` replicas;
- the whole command, ``pwdsim train moderate --engagement medium --seeds N --quiet`` in a
  new process (start-up, imports and the cache load included), with ``--workers 1`` and with
  the default, and, for comparison, with worker processes (``--workers`` = cores);
- sessions: ``moderate-sessions`` (20 turns) on one core, in turns per second;
- the generator's own rate: numpy's PCG64 ``rng.random(n)`` into a reused array, in doubles
  per second, and the episodes per second it would allow at two draws per episode (the
  epsilon coin and the outcome; exploring adds a third one step in ten); the engine's one-core
  rate is reported as a share of that limit.

Then, unless ``--quick``: every one-step learner of ``pwdsim.sim.learners`` on one core in timings
alternating with Q-learning's (``bench_learners`` says why), and the peak memory of a large
run. ``--quick`` runs a tenth of the replicas, one timing each, and skips both.
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import resource
import subprocess
import sys
import time
import tracemalloc

import numba
import numpy as np

import pwdsim
from pwdsim.sim.experiment import train
from pwdsim.sim.model.mdp import QUESTION, compile_model
from pwdsim.sim.engine.replicas import run_replica
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.seeding import replica_generator
from pwdsim.sim.settings import Settings

USER, LEVEL, SESSIONS = "moderate", "medium", "moderate-sessions"

#: Uniform draws per Q-learning episode the generator's limit is counted at.
DRAWS_PER_EPISODE = 2


def _tables(settings):
    """The one-step model as plain lists: ``outcomes[a]`` cumulative probabilities of NF, RR,
    IR, NR (the last exactly 1.0), ``rewards[a]`` their rewards."""
    model = compile_model(pwdsim.load_profile(USER), LEVEL, settings)
    cum = np.cumsum(model.transition[QUESTION][:, 1:], axis=1)
    cum[:, -1] = 1.0
    return cum.tolist(), model.reward[QUESTION][:, 1:].tolist()


def tight_replica(outcomes, rewards, settings, seed):
    """The tightest plain loop: the greedy action is ``Q.index(max(Q))`` (ties to the first
    index). Returns the average return of the last epoch."""
    rand = random.Random(seed).random
    n_a = len(outcomes)
    q = [0.0] * n_a
    eps, alpha = settings.epsilon, settings.alpha
    last = 0.0
    for _ in range(settings.epochs):
        total = 0.0
        for _ in range(settings.episodes_per_epoch):
            if rand() < eps:
                a = int(rand() * n_a)
            else:
                a = q.index(max(q))
            u = rand()
            cum = outcomes[a]
            j = 0
            while u >= cum[j]:
                j += 1
            r = rewards[a][j]
            q[a] += alpha * (r - q[a])
            total += r
        last = total / settings.episodes_per_epoch
    return last


def random_tie_replica(outcomes, rewards, settings, seed):
    """The plain loop with random tie-breaking written well: one ``Q.count(m)``, and a list of
    the tied actions only when there are several."""
    rng = random.Random(seed)
    rand = rng.random
    n_a = len(outcomes)
    q = [0.0] * n_a
    eps, alpha = settings.epsilon, settings.alpha
    last = 0.0
    for _ in range(settings.epochs):
        total = 0.0
        for _ in range(settings.episodes_per_epoch):
            if rand() < eps:
                a = int(rand() * n_a)
            else:
                m = max(q)
                if q.count(m) == 1:
                    a = q.index(m)
                else:
                    a = rng.choice([i for i in range(n_a) if q[i] == m])
            u = rand()
            cum = outcomes[a]
            j = 0
            while u >= cum[j]:
                j += 1
            r = rewards[a][j]
            q[a] += alpha * (r - q[a])
            total += r
        last = total / settings.episodes_per_epoch
    return last


def reference_replica(outcomes, rewards, settings, seed):
    """The benchmark's earlier reference: a list of the tied actions at every greedy
    step (3-4 times slower than either loop above, so ratios to it overstate the margin)."""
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


def plain_rate(loop, settings, replicas):
    """Episodes per second of ``loop`` over ``replicas`` replicas."""
    outcomes, rewards = _tables(settings)
    start = time.perf_counter()
    for k in range(replicas):
        loop(outcomes, rewards, settings, k)
    return replicas * settings.epochs * settings.episodes_per_epoch / (time.perf_counter() - start)


def general_kernel_rate(settings, replicas):
    """Episodes per second of Q-learning through the general kernel, one replica per call
    (every other learner's inner loop, without aggregation)."""
    job = make_job(compile_model(pwdsim.load_profile(USER), LEVEL, settings), settings)
    run_replica(job, replica_generator(0, 0), general=True)  # compile or load the cache
    start = time.perf_counter()
    for k in range(replicas):
        run_replica(job, replica_generator(0, k), general=True)
    return replicas * settings.epochs * settings.episodes_per_epoch / (time.perf_counter() - start)


def train_rate(settings, workers, profile=USER, engagement=LEVEL, steps=1):
    """Episodes (or turns, ``steps`` per episode) per second of ``train`` in this process."""
    start = time.perf_counter()
    train(pwdsim.load_profile(profile), settings, engagement, workers=workers)
    elapsed = time.perf_counter() - start
    return settings.seeds * settings.epochs * settings.episodes_per_epoch * steps / elapsed


def command_rate(replicas, workers):
    """Episodes per second of the whole command in a new process, start-up included."""
    argv = [sys.executable, "-m", "pwdsim", "train", USER, "--engagement", LEVEL, "--seeds",
            str(replicas), "--quiet"]
    if workers is not None:
        argv += ["--workers", str(workers)]
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return replicas * Settings().epochs * Settings().episodes_per_epoch / (
        time.perf_counter() - start)


def generator_rate(repeat):
    """Doubles per second of numpy's PCG64 ``rng.random(out=...)`` into a reused array."""
    rng = np.random.default_rng(0)
    buf = np.empty(1 << 16)
    rates = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(100):
            rng.random(out=buf)
        rates.append(100 * buf.size / (time.perf_counter() - start))
    return max(rates)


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
        pairs = [(train_rate(paper, 1), train_rate(per, 1)) for _ in range(repeat)]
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


def engine_table(args, paper):
    """Measure every row, then print them as one table with the ratios between them."""
    best = lambda f, *a, **k: max(f(*a, **k) for _ in range(args.repeat))
    cores = os.cpu_count() or 1
    n = args.replicas
    many = paper.model_copy(update={"seeds": n})
    sessions = Settings(seeds=max(n // 20, 2))
    train(pwdsim.load_profile(SESSIONS), Settings(seeds=2, epochs=2), workers=1)  # compile
    rows = {}
    rows["tight"] = best(plain_rate, tight_replica, paper, args.reference_replicas)
    rows["random-tie"] = best(plain_rate, random_tie_replica, paper, args.reference_replicas)
    rows["reference"] = best(plain_rate, reference_replica, paper, args.reference_replicas)
    rows["general"] = best(general_kernel_rate, paper, max(n // 4, 1))
    rows["one"] = best(train_rate, many, 1)
    rows["threads"] = best(train_rate, many, None)
    rows["sessions"] = best(train_rate, sessions, 1, SESSIONS, None, 20)
    rows["command-one"] = best(command_rate, n, 1)
    rows["command"] = best(command_rate, n, None)
    if cores > 1:
        rows["command-processes"] = best(command_rate, n, cores)
    doubles = generator_rate(max(args.repeat, 3))
    limit = doubles / DRAWS_PER_EPISODE
    labels = {
        "tight": f"plain Python, tight loop: Q.index(max(Q)) ({args.reference_replicas} replicas)",
        "random-tie": "plain Python, random ties: Q.count(m) == 1 fast path",
        "reference": "plain Python, the earlier reference: tied list every step",
        "general": f"engine: general kernel (as every learner but Q-learning), 1 core ({max(n // 4, 1)} replicas)",
        "one": f"engine: train, 1 core ({n} replicas)",
        "threads": f"engine: train, {cores} threads (the default)",
        "sessions": f"engine: {SESSIONS}, 20 turns, 1 core, turns/s ({sessions.seeds} replicas)",
        "command-one": f"command: pwdsim train --seeds {n} --workers 1, start-up included",
        "command": "command: pwdsim train, default (threads), start-up included",
        "command-processes": f"command: pwdsim train --workers {cores} (processes), start-up "
                             "included",
    }
    print(f"\n{n * paper.epochs * paper.episodes_per_epoch / 1e6:.0f} M episodes per engine "
          f"run; each figure the best of {args.repeat}\n")
    print("| run | per second | x tight loop | x random-tie loop | x reference |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for key, rate in rows.items():
        print(f"| {labels[key]} | {rate / 1e6:,.2f} M | {rate / rows['tight']:.1f} | "
              f"{rate / rows['random-tie']:.1f} | {rate / rows['reference']:.1f} |")
    print(f"| generator: PCG64 rng.random(n), doubles/s | {doubles / 1e6:,.0f} M | | | |")
    print(f"| generator's limit: episodes/s at {DRAWS_PER_EPISODE} doubles each | "
          f"{limit / 1e6:,.0f} M | {limit / rows['tight']:.0f} | "
          f"{limit / rows['random-tie']:.0f} | {limit / rows['reference']:.0f} |")
    print()
    print("engine, 1 core, against the general kernel: "
          f"{rows['one'] / rows['general']:.2f}x")
    print(f"engine, {cores} threads against 1 core: {rows['threads'] / rows['one']:.2f}x; "
          f"the command's: {rows['command'] / rows['command-one']:.2f}x")
    print(f"engine's share of the generator's limit: 1 core {rows['one'] / limit:.1%}, "
          f"{cores} threads {rows['threads'] / limit:.1%}")
    print(f"sessions' turns/s against one-step episodes/s: {rows['sessions'] / rows['one']:.2f} "
          f"(against the general kernel's one-step rate: {rows['sessions'] / rows['general']:.2f})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="a tenth of the replicas, one timing each, no learners or memory")
    parser.add_argument("--replicas", type=int, default=4000)
    parser.add_argument("--reference-replicas", type=int, default=20)
    parser.add_argument("--memory-replicas", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3, help="best of this many timings")
    parser.add_argument("--learner-replicas", type=int, default=1000)
    parser.add_argument("--only-learners", action="store_true", help="time the learners only")
    args = parser.parse_args()
    if args.quick:
        args.replicas = max(args.replicas // 10, 2)
        args.reference_replicas = max(args.reference_replicas // 10, 1)
        args.repeat = 1
        args.learner_replicas = args.memory_replicas = 0
    paper = Settings()
    print(f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
          f"{os.cpu_count()} cores; Q-learning on {USER}/{LEVEL}, epsilon {paper.epsilon}, "
          f"alpha {paper.alpha}, {paper.epochs} x {paper.episodes_per_epoch} episodes")
    train(pwdsim.load_profile(USER), Settings(seeds=4, epochs=2), LEVEL, workers=1)  # warm-up
    if args.only_learners:
        args.memory_replicas = 0
    else:
        engine_table(args, paper)
    if args.learner_replicas:
        print(f"\nlearners, 1 core, {args.learner_replicas} replicas each, {args.repeat} timings "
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


if __name__ == "__main__":
    main()
