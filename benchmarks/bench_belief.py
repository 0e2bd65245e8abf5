"""Time of psrl-belief (and belief) on the paper's budget for one 20-turn session profile.

Run: ``python benchmarks/bench_belief.py [--profile NAME] [--replicas N] [--repeat R]``.
Trains ``psrl-belief`` with the default settings (100 epochs x 150 sessions of 20 turns, its
posterior swept twice before each of its draws, made when the turns seen or the turns asking
some difficulty have doubled) for ``--replicas``
replicas (100: the issue's target is under 2 minutes on one core) in this process, one core,
after a one-replica warm-up that loads or compiles the kernel; then ``belief``, the reference
that knows the numbers, for the same replicas. Each figure is the best of ``--repeat``
timings, so that a burst of other load does not set it; the machine's load average is printed
beside it, since the figure on a shared machine is not the idle one.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numba

import pwdsim
from pwdsim.sim.experiment import train
from pwdsim.sim.settings import Settings


def best_time(profile, settings, repeat: int) -> tuple[float, float]:
    """The best of ``repeat`` wall times of ``train`` in one process, and the last epoch's
    mean return."""
    best, last = float("inf"), float("nan")
    for _ in range(repeat):
        start = time.perf_counter()
        run = train(profile, settings, workers=1)
        best = min(best, time.perf_counter() - start)
        last = float(run.levels[0].curves["average_return"].mean[-1])
    return best, last


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="moderate-sessions")
    parser.add_argument("--replicas", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    profile = pwdsim.load_profile(args.profile)
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, numba "
          f"{numba.__version__}; load average {os.getloadavg()[0]:.1f} at the start")
    for agent in ("psrl-belief", "belief"):
        train(profile, Settings(agent=agent, seeds=1, epochs=1), workers=1)  # warm-up
        settings = Settings(agent=agent, seeds=args.replicas)
        seconds, last = best_time(profile, settings, args.repeat)
        turns = args.replicas * settings.epochs * settings.episodes_per_epoch * 20
        print(f"{agent:12s} {args.profile}: {args.replicas} replicas x {settings.epochs} epochs x "
              f"{settings.episodes_per_epoch} sessions in {seconds:.1f} s on one core "
              f"({turns / seconds / 1e6:.2f} M turns/s); last epoch's return {last:.3f}; "
              f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
