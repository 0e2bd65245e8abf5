"""``pwdsim train``'s start-up, and the 60 M-episode run on one core and on two, start-up included.

Run: ``python benchmarks/bench_startup.py [--repeat R] [--replicas N] [--quick]``.

Every figure is the median of ``--repeat`` timings, each in a new process, and the timings
alternate between the rows (one of each per round), so that a burst of other load on the
machine falls on every row alike. Each is given twice: the wall-clock time, and the CPU time
the process used (user + system, from ``getrusage``), which is what a start-up costs on an
idle machine and is far less moved by other work on a loaded one (at a load average of 14
on 2 cores, ``python -c pass`` took 0.63 s of wall time for 0.06 s of CPU). The two-core
ratio needs wall time: it is meaningful on an idle machine only. Rows:

- ``python -c pass``: the interpreter and its site packages, what no command can save;
- ``pwdsim --help``: the command line (typer, rich, the commands' definitions);
- ``pwdsim train`` start-up: ``pwdsim train moderate -e medium --seeds 1 --epochs 1
  --episodes-per-epoch 1 --quiet --workers 1``, the whole command around one episode: the
  command line, the settings, the profile and its exact solution, numba and the cached kernel;
- its parts, in one process, CPU time (``STEPS``): the command line's modules imported; the
  settings, the profile and its model; numba imported (``pwdsim.sim.jit``); the job made
  (the exact references) and the kernel loaded from numba's cache and run once
  (``pwdsim.sim.engine.replicas.prepare``, which is where numba sets up its compiler);
- the 60 M-episode run, README's ``pwdsim train moderate -e medium --seeds 4000 --quiet``
  (4,000 replicas x 100 epochs x 150 episodes of the paper's Q-learning), with
  ``--workers 1`` and with the default (a thread per core), and the ratio of their times:
  what a second core gives a user, start-up included.

``--quick`` runs 400 replicas and 3 timings.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

#: The in-process steps of a ``train`` start-up, timed (CPU) by ``_STEPS_CODE``.
STEPS = ("command line imported", "settings, profile and model", "numba imported (jit)",
         "job made, kernel loaded and run once")

_STEPS_CODE = """
import json, time
t = [time.process_time()]
import pwdsim.cli
t.append(time.process_time())
import pwdsim
from pwdsim.sim.model.mdp import compile_model
from pwdsim.sim.settings_file import load_settings
settings = load_settings(seeds=1, epochs=1, episodes_per_epoch=1)
model = compile_model(pwdsim.load_profile("moderate"), "medium", settings)
t.append(time.process_time())
import pwdsim.sim.jit
t.append(time.process_time())
from pwdsim.sim.jobs import make_job
from pwdsim.sim.engine.replicas import prepare
prepare(make_job(model, settings))
t.append(time.process_time())
print(json.dumps([b - a for a, b in zip(t, t[1:])]))
"""


def _pwdsim(*args: str) -> list[str]:
    return [sys.executable, "-m", "pwdsim", *args]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``argv`` in a new process, its output discarded."""
    cpu = _children_cpu()
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start, _children_cpu() - cpu


def steps() -> list[float]:
    """Seconds of each of ``STEPS`` in a new process."""
    out = subprocess.run([sys.executable, "-c", _STEPS_CODE], check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings of each row")
    parser.add_argument("--replicas", type=int, default=4000, help="replicas of the long run")
    parser.add_argument("--quick", action="store_true", help="400 replicas, 3 timings")
    args = parser.parse_args()
    if args.quick:
        args.replicas, args.repeat = 400, 3
    long_run = ("train", "moderate", "-e", "medium", "--seeds", str(args.replicas), "--quiet")
    rows = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "pwdsim --help": _pwdsim("--help"),
        "pwdsim train start-up (1 episode, --workers 1)": _pwdsim(
            "train", "moderate", "-e", "medium", "--seeds", "1", "--epochs", "1",
            "--episodes-per-epoch", "1", "--quiet", "--workers", "1"),
        f"60 M-episode run{'' if args.replicas == 4000 else ' (scaled)'}, --workers 1":
            _pwdsim(*long_run, "--workers", "1"),
        "the same, default (a thread per core)": _pwdsim(*long_run),
    }
    timed(rows["pwdsim train start-up (1 episode, --workers 1)"])  # numba's cache, warm
    wall: dict[str, list[float]] = {name: [] for name in rows}
    cpu: dict[str, list[float]] = {name: [] for name in rows}
    parts: list[list[float]] = []
    for _ in range(args.repeat):
        for name, argv in rows.items():
            w, c = timed(argv)
            wall[name].append(w)
            cpu[name].append(c)
        parts.append(steps())
    med = statistics.median
    print(f"python {platform.python_version()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f} at the end; medians of {args.repeat} timings, "
          "alternating\n")
    print("| what | wall s | CPU s |")
    print("| --- | ---: | ---: |")
    for name in rows:
        print(f"| {name} | {med(wall[name]):.3f} | {med(cpu[name]):.3f} |")
    for i, name in enumerate(STEPS):
        print(f"| in one process: {name} | | {med([p[i] for p in parts]):.3f} |")
    one, two = list(rows)[-2:]
    episodes = args.replicas * 100 * 150
    print(f"\n{episodes / 1e6:.0f} M episodes: {episodes / med(wall[one]) / 1e6:.1f} M/s on "
          f"one core, {episodes / med(wall[two]) / 1e6:.1f} M/s by default; two cores against "
          f"one, start-up included (wall): {med(wall[one]) / med(wall[two]):.2f}x (per round: "
          + ", ".join(f"{a / b:.2f}" for a, b in zip(wall[one], wall[two], strict=True)) + ")")


if __name__ == "__main__":
    main()
