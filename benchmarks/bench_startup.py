"""``pwdsim train``'s start-up, what it is made of, and the 60 M-episode run on one core and
on two, start-up included.

Run: ``python benchmarks/bench_startup.py [--repeat R] [--replicas N] [--quick]``.

Every figure is the median of ``--repeat`` timings, each in a new process, and the timings
alternate between the rows (one of each per round), so that a burst of other load on the
machine falls on every row alike. Each is given twice: the wall-clock time, and the CPU time
the process used (user + system, from ``getrusage``), which is what a start-up costs on an
idle machine and is far less moved by other work on a loaded one (at a load average of 14
on 2 cores, ``python -c pass`` took 0.63 s of wall time for 0.06 s of CPU). The two-core
ratio needs wall time: it is meaningful on an idle machine only.

Every process runs as after ``pip install .``, which compiles each module to bytecode: the
children write and read their bytecode in a folder of their own (``PYTHONPYCACHEPREFIX``),
whatever ``PYTHONDONTWRITEBYTECODE`` says (this project's machine sets it, which would add
the compiling of pwdsim's sources, 0.07 s, to every row). Rows:

- ``python -c pass``: the interpreter and its site packages, what no command can save;
- the libraries a run needs, each imported alone: numpy; numba (numpy included); numba as a
  run uses it (``FLOOR_CODE``: ``pwdsim.sim.jit`` imported and one cached function that
  makes an array loaded and called: numba's runtime set up), the least any process running
  cached numba code pays;
- ``pwdsim --help``: the command line (typer, rich, the commands' definitions);
- ``pwdsim train`` start-up: ``pwdsim train moderate -e medium --seeds 1 --epochs 1
  --episodes-per-epoch 1 --quiet --workers 1``, the whole command around one episode: the
  command line, the settings, the profile and its exact solution, numba and the cached
  kernel, the report;
- its parts, in one process, CPU time (``STEPS``, each step importing what it needs that
  the ones before did not);
- the 60 M-episode run, README's ``pwdsim train moderate -e medium --seeds 4000 --quiet``
  (4,000 replicas x 100 epochs x 150 episodes of the paper's Q-learning), with
  ``--workers 1`` and with the default (a thread per core), and the ratio of their times:
  what a second core gives a user, start-up included; then the most that ratio can be with
  this start-up (Amdahl: the start-up S does not divide, the rest C of the one-core time
  halves at best: (S + C) / (S + C / 2)), and the start-up that 1.8x would need (S <= C / 8);
- the same run in one process after its start-up (``pwdsim.train`` twice, timed the second
  time), one thread and two: what the compute itself gains from the second core.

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
import tempfile
import time
from pathlib import Path

#: The in-process steps of a ``train`` start-up, in its order, timed (CPU) by ``_STEPS_CODE``.
STEPS = ("command line: typer, rich and the commands", "numpy", "pydantic and the settings",
         "the profile read and checked", "the run's modules (orchestration, engine)",
         "the model and its exact solution", "numba imported (pwdsim.sim.jit)",
         "the job (learner, kernel modules)", "the kernel loaded from numba's cache, run once",
         "the report rendered")

_STEPS_CODE = """
import io, json, time
t = [time.process_time()]
import pwdsim.cli
t.append(time.process_time())
import numpy
t.append(time.process_time())
from pwdsim.sim.settings_file import load_settings
settings = load_settings(seeds=1, epochs=1, episodes_per_epoch=1)
t.append(time.process_time())
from pwdsim.sim.run import profile_source
source = profile_source("moderate")
t.append(time.process_time())
from pwdsim.sim import experiment, compare
from pwdsim.sim.engine import replicas, threads, pool
t.append(time.process_time())
from pwdsim.sim.model.mdp import compile_model
from pwdsim.sim.exact.solve import solution_of
model = compile_model(source.profile, "medium", settings)
solution_of(model, float(settings.gamma))
t.append(time.process_time())
import pwdsim.sim.jit
t.append(time.process_time())
from pwdsim.sim.jobs import make_job
job = make_job(model, settings)
t.append(time.process_time())
from pwdsim.sim.engine.replicas import prepare
prepare(job)
t.append(time.process_time())
result = experiment.train(source.profile, settings, "medium", workers=1)
from rich.console import Console
from pwdsim.report.runs import training_view
t0 = time.process_time()
Console(file=io.StringIO(), width=80).print(training_view(result))
t.append(t[-1] + time.process_time() - t0)
print(json.dumps([b - a for a, b in zip(t, t[1:])]))
"""

#: numba as a run uses it: ``pwdsim.sim.jit`` imported, one cached function that makes an
#: array (numba's runtime) declared through it, loaded and called (``floor_module``).
FLOOR_CODE = "import pwdsim.sim.jit, startup_floor; startup_floor.ones(3)"


def floor_module(folder: Path) -> None:
    """Write ``startup_floor.py`` (one cached function) into ``folder`` and compile it once."""
    (folder / "startup_floor.py").write_text(
        "import numpy as np\n\nfrom pwdsim.sim.jit import njit\n\n\n@njit(cache=True)\n"
        "def ones(n):\n    return np.ones(n)\n", encoding="utf-8")


def _pwdsim(*args: str) -> list[str]:
    return [sys.executable, "-m", "pwdsim", *args]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def child_env(bytecode: Path, *paths: Path) -> dict[str, str]:
    """The environment of every timed process: bytecode written and read in ``bytecode``
    (as after ``pip install .``), ``paths`` first on the import path."""
    env = dict(os.environ, PYTHONPYCACHEPREFIX=str(bytecode))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPATH"] = os.pathsep.join([*map(str, paths), *filter(None, [env.get("PYTHONPATH")])])
    return env


def timed(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``argv`` in a new process, its output discarded."""
    cpu = _children_cpu()
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env)
    return time.perf_counter() - start, _children_cpu() - cpu


def steps(env: dict[str, str]) -> list[float]:
    """Seconds of each of ``STEPS`` in a new process."""
    out = subprocess.run([sys.executable, "-c", _STEPS_CODE], check=True, capture_output=True,
                         text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


_IN_PROCESS_CODE = """
import json, time, pwdsim
settings = pwdsim.load_settings(seeds={replicas})
profile = pwdsim.load_profile("moderate")
times = []
for workers in (1, None, 1, None):
    start = time.perf_counter()
    pwdsim.train(profile, settings, "medium", workers=workers)
    times.append(time.perf_counter() - start)
print(json.dumps(times[2:]))
"""


def in_process(replicas: int, env: dict[str, str]) -> tuple[float, float]:
    """Wall seconds of the long run in one process after its start-up and a first run:
    one thread, then a thread per core."""
    out = subprocess.run([sys.executable, "-c", _IN_PROCESS_CODE.format(replicas=replicas)],
                         check=True, capture_output=True, text=True, env=env).stdout
    one, default = json.loads(out.strip().splitlines()[-1])
    return one, default


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings of each row")
    parser.add_argument("--replicas", type=int, default=4000, help="replicas of the long run")
    parser.add_argument("--quick", action="store_true", help="400 replicas, 3 timings")
    args = parser.parse_args()
    if args.quick:
        args.replicas, args.repeat = 400, 3
    work = Path(tempfile.mkdtemp(prefix="pwdsim-startup-"))
    floor_module(work)
    package = Path(__file__).resolve().parent.parent
    env = child_env(work / "bytecode", package, work)
    long_run = ("train", "moderate", "-e", "medium", "--seeds", str(args.replicas), "--quiet")
    start_up = "pwdsim train start-up (1 episode, --workers 1)"
    rows = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
        "python -c 'import numba'": [sys.executable, "-c", "import numba"],
        "numba as a run uses it (one cached function)": [sys.executable, "-c", FLOOR_CODE],
        "pwdsim --help": _pwdsim("--help"),
        start_up: _pwdsim("train", "moderate", "-e", "medium", "--seeds", "1", "--epochs", "1",
                          "--episodes-per-epoch", "1", "--quiet", "--workers", "1"),
        f"60 M-episode run{'' if args.replicas == 4000 else ' (scaled)'}, --workers 1":
            _pwdsim(*long_run, "--workers", "1"),
        "the same, default (a thread per core)": _pwdsim(*long_run),
    }
    for argv in (rows[start_up], [sys.executable, "-c", FLOOR_CODE]):
        timed(argv, env)  # bytecode written, numba's cache filled
    wall: dict[str, list[float]] = {name: [] for name in rows}
    cpu: dict[str, list[float]] = {name: [] for name in rows}
    parts: list[list[float]] = []
    compute: list[tuple[float, float]] = []
    for _ in range(args.repeat):
        for name, argv in rows.items():
            w, c = timed(argv, env)
            wall[name].append(w)
            cpu[name].append(c)
        parts.append(steps(env))
        compute.append(in_process(args.replicas, env))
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
    print(f"| in one process: the steps' sum | | {med([sum(p) for p in parts]):.3f} |")
    one, two = list(rows)[-2:]
    episodes = args.replicas * 100 * 150
    t1, t2, s = med(wall[one]), med(wall[two]), med(wall[start_up])
    c = t1 - s
    print(f"\n{episodes / 1e6:.0f} M episodes: {episodes / t1 / 1e6:.1f} M/s on one core, "
          f"{episodes / t2 / 1e6:.1f} M/s by default; two cores against one, start-up "
          f"included (wall): {t1 / t2:.2f}x (per round: "
          + ", ".join(f"{a / b:.2f}" for a, b in zip(wall[one], wall[two], strict=True)) + ")")
    print(f"Amdahl: start-up S = {s:.3f} s, the rest of the one-core run C = {t1:.3f} - "
          f"{s:.3f} = {c:.3f} s; at most (S + C) / (S + C/2) = {t1:.3f} / {s + c / 2:.3f} = "
          f"{t1 / (s + c / 2):.2f}x; 1.8x needs S <= C/8 = {c / 8:.3f} s")
    ones = [a for a, _ in compute]
    defaults = [b for _, b in compute]
    print(f"In one process after its start-up: {med(ones):.3f} s on one thread, "
          f"{med(defaults):.3f} s on a thread per core: {med(ones) / med(defaults):.2f}x "
          "(per round: " + ", ".join(f"{a / b:.2f}" for a, b in compute) + ")")


if __name__ == "__main__":
    main()
