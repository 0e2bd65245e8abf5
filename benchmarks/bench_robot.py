"""Start-up and step time of the robot runtime (``pwdsim.robot``), against references in the
same run.

Run: ``python benchmarks/bench_robot.py [--repeat R] [--turns N]``.

- **start-up**: a fresh ``python`` process that imports ``pwdsim.robot``, loads a policy file
  (``Robot.load``, with the general question bank and a log) and plays its first turn, timed
  from outside (wall time of the whole process), for the belief policy of moderate-sessions
  (the largest shipped: 20 turns of about 140 alpha-vectors) and a last-outcome one; beside
  it the reference ``python -c "import numpy"`` (the floor: the runtime needs numpy) and
  ``python -c pass``. Best of ``--repeat`` runs each, as a burst of other load must not set it;
  beside the wall time, the process's CPU time, which waiting for a core on a loaded machine
  does not count.
- **step**: ``session.next()`` (choose: the belief's alpha-vectors, the draws, a question),
  and ``session.record()`` without a log, with one (a line appended), and with ``fsync`` (the
  line forced to the disk: the disk's time), median over ``--turns`` turns (a tenth of them
  with fsync), in sessions of 20 turns.

The machine's load average is printed beside the figures: on a shared machine they are not
the idle ones.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def wall(code: str, repeat: int) -> tuple[float, float]:
    """The best wall time of ``python -c code`` over ``repeat`` runs, and the best CPU time
    (user + system) of the process: on a loaded machine the wall time includes waiting for a
    core, the CPU time much less so."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, env=env)
        best = min(best, time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        best_cpu = min(best_cpu, after.ru_utime - before.ru_utime + after.ru_stime
                       - before.ru_stime)
    return best, best_cpu


def steps(path: Path, log: Path | None, turns: int, fsync: bool) -> tuple[float, float]:
    """Median seconds of ``next`` and of ``record`` over ``turns`` turns."""
    from pwdsim.robot import Robot

    robot = Robot.load(path, seed=1, log=log, questions=["general"], fsync=fsync)
    chosen, recorded = [], []
    responses = ("relevant", "irrelevant", "none")
    while len(chosen) < turns:
        session = robot.start_session("bench")
        for t in range(20):
            a = time.perf_counter()
            step = session.next()
            b = time.perf_counter()
            session.record(responses[t % 3] if step.ask else None)
            c = time.perf_counter()
            chosen.append(b - a)
            recorded.append(c - b)
        session.close()
    robot.close()
    return statistics.median(chosen), statistics.median(recorded)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--turns", type=int, default=2000)
    args = parser.parse_args()
    import pwdsim
    from pwdsim.policy.export import export_policy
    from pwdsim.policy.format import policy_text

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}; load average {os.getloadavg()[0]:.1f} at the start")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = {}
        for kind in ("belief", "last-outcome"):
            files[kind] = tmp / f"{kind}.policy.json"
            files[kind].write_text(policy_text(export_policy(
                "moderate-sessions", pwdsim.Settings(), kind, explore=0.05)), encoding="utf-8")
        bare, bare_cpu = wall("pass", args.repeat)
        numpy, numpy_cpu = wall("import numpy", args.repeat)
        print(f"start-up, best of {args.repeat} processes (wall time of the whole process; its "
              "CPU time):")
        print(f"  python -c pass                 {bare * 1000:7.1f} ms  "
              f"cpu {bare_cpu * 1000:6.1f} ms")
        print(f"  python -c 'import numpy'       {numpy * 1000:7.1f} ms  "
              f"cpu {numpy_cpu * 1000:6.1f} ms  (the floor)")
        for kind, path in files.items():
            code = ("from pwdsim.robot import Robot\n"
                    f"r = Robot.load({str(path)!r}, log={str(tmp / 'start.csv')!r}, "
                    "questions=['general'])\n"
                    "s = r.start_session('x'); st = s.next(); s.record(None)\n")
            t, cpu = wall(code, args.repeat)
            print(f"  runtime, {kind:<12} policy    {t * 1000:7.1f} ms  cpu {cpu * 1000:6.1f} ms"
                  f"  ({os.path.getsize(path) / 1000:.0f} kB file)")
        print(f"step, median of {args.turns} turns:")
        for kind, path in files.items():
            for log, fsync in ((None, False), (tmp / f"{kind}.csv", False),
                               (tmp / f"{kind}-sync.csv", True)):
                chose, rec = steps(path, log, args.turns if not fsync else args.turns // 10,
                                   fsync)
                where = "no log" if log is None else "a log, fsync" if fsync else "a log"
                print(f"  {kind:<12} next {chose * 1e6:7.1f} us   record {rec * 1e6:8.1f} us  "
                      f"({where})")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
